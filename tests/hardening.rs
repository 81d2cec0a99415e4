//! Hostile worlds: what used to exhaust memory, run for minutes, compute NaN or be read
//! wrongly is refused when the world loads, with exit 2 and one message naming the field
//! and the limit, before the run allocates anything.

mod common;

use common::{scratch, tracksim};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// `base` (a built-in) with `edit` applied, written to a scratch file.
fn world(name: &str, base: &str, edit: impl Fn(&str) -> String) -> PathBuf {
    let dir = scratch("hardening", name);
    let path = dir.join(format!("{name}.toml"));
    let text = tracksim::world::builtin_text(base).unwrap();
    std::fs::write(&path, edit(text)).unwrap();
    path
}

/// The world at `path` is refused: exit 2, one line naming `field` and saying `says`,
/// nothing on stdout, and quickly (nothing ran).
fn refused(path: &Path, field: &str, says: &str) {
    let started = Instant::now();
    let out = tracksim(&["run", path.to_str().unwrap(), "--no-log"]);
    let elapsed = started.elapsed();
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(out.stdout.is_empty());
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains(&format!(": {field}: ")), "{err}");
    assert!(err.contains(says), "{err}");
    // Generous: a refusal reads a file; a run that started would take far longer.
    assert!(elapsed < Duration::from_secs(20), "{elapsed:?}");
}

#[test]
fn a_tick_of_a_microsecond_is_refused() {
    let p = world("dt", "circle", |t| {
        t.replace("to = 0.1", "to = 1e-6") + "\n[sim]\ndt = 1e-6\nrigid_body_dt = 1e-6\n"
    });
    refused(&p, "sim.dt", "must be at least 0.00001 s");
}

#[test]
fn too_many_samples_are_refused_with_the_limit() {
    let p = world("samples", "circle", |t| {
        t.replace("to = 0.1", "to = 0.001")
            .replace("duration = 35.0", "duration = 1000.0")
    });
    refused(&p, "tracker.to", "at most 200000");
}

#[test]
fn a_billion_seconds_is_refused() {
    let p = world("duration", "circle", |t| {
        t.replace("duration = 35.0", "duration = 1e9")
    });
    refused(&p, "duration", "at most 1e8");
}

#[test]
fn a_million_beams_are_refused() {
    let p = world("beams", "lab", |t| {
        t.replace("beams = 181", "beams = 1000000")
    });
    refused(&p, "laser.beams", "at most 3601");
}

#[test]
fn a_run_of_no_sample_is_refused() {
    let p = world("short", "circle", |t| {
        t.replace("duration = 35.0", "duration = 1e-9")
    });
    refused(&p, "duration", "at least one sample time");
}

#[test]
fn a_line_of_no_length_is_refused() {
    let p = world("line", "line", |t| {
        let a = t.lines().find(|l| l.starts_with("a = ")).unwrap();
        let b = t.lines().find(|l| l.starts_with("b = ")).unwrap();
        t.replace(b, &a.replacen("a = ", "b = ", 1).replace(']', " ]"))
            .replace("b = [-2.0", "b = [-1.9999999999999998")
    });
    refused(&p, "reference.line.b", "at least 0.001 m from a");
}

#[test]
fn masses_and_sizes_out_of_physical_range_are_refused() {
    for (name, extra, field, says) in [
        (
            "inertia",
            "[robot]\ninertia_kg_m2 = 1e-300\n",
            "robot.inertia_kg_m2",
            "must be in [0.0001, 100000] kg·m²",
        ),
        (
            "mass",
            "[robot]\nmass_kg = 1e30\n",
            "robot.mass_kg",
            "physically meaningful",
        ),
        (
            "box",
            "[[boxes]]\ncenter = [3.0, 3.0]\nsize = [1e300, 1.0]\n",
            "boxes[0].size[0]",
            "must be in [0.001, 10000] m",
        ),
    ] {
        let p = world(name, "circle", |t| format!("{t}\n{extra}"));
        refused(&p, field, says);
    }
    let p = world("radius", "circle", |t| {
        t.replace("radius = 1.0", "radius = 1e300")
    });
    refused(&p, "reference.circle.radius", "must be in [0.001, 10000] m");
    let p = world("far", "circle", |t| t.replace("x = 0.0", "x = 1e12"));
    refused(&p, "start.x", "must be in [-100000, 100000] m");
}

#[test]
fn an_array_longer_than_its_type_is_refused_at_its_place() {
    let p = world("array", "circle", |t| {
        t.replace("center = [0.0, 0.0]", "center = [0.0, 0.0, 5.0]")
    });
    refused(
        &p,
        "reference.circle.center",
        "invalid length 3, expected exactly 2",
    );
    let p = world("mount", "lab", |t| {
        t.replace("[laser]\n", "[laser]\nmount = [0.13, 0.0]\n")
    });
    refused(&p, "laser.mount", "invalid length 2, expected exactly 3");
}

#[test]
fn a_file_that_is_not_utf8_is_refused_where_it_stops_being_text() {
    let dir = scratch("hardening", "utf8");
    let path = dir.join("latin1.toml");
    let mut bytes = b"duration = 35.0\n# caf".to_vec();
    bytes.push(0xE9); // é in Latin-1
    bytes.extend_from_slice(b"\n");
    std::fs::write(&path, bytes).unwrap();
    let out = tracksim(&["run", path.to_str().unwrap(), "--no-log"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(&format!("{}:2:6: not UTF-8", path.display())),
        "{err}"
    );
}

#[test]
fn a_tick_that_does_not_divide_a_default_period_blames_the_tick() {
    // The user wrote sim.dt, not the 5 ms rapier step they never saw.
    let p = world("rigid", "circle", |t| format!("{t}\n[sim]\ndt = 0.01\n"));
    refused(
        &p,
        "sim.dt",
        "must divide sim.rigid_body_dt (0.005 s, the default)",
    );
    // A missing top-level field is named as itself, not after the first key in the file.
    let p = world("missing", "circle", |t| {
        t.replacen("duration = 35.0\n", "", 1)
    });
    let out = tracksim(&["run", p.to_str().unwrap(), "--no-log"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(": duration: missing field `duration`"),
        "{err}"
    );
}

#[test]
fn io_failures_exit_74_and_never_1() {
    let dir = scratch("hardening", "io");
    let file = dir.join("a_file");
    std::fs::write(&file, "not a folder").unwrap();
    // A log that cannot be written (its folder is a file).
    let inside = file.join("x.mcap");
    let out = tracksim(&["run", "circle", "--out", inside.to_str().unwrap()]);
    assert_eq!(
        out.status.code(),
        Some(74),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // CSV into a "folder" that is a file.
    let log = dir.join("c.mcap");
    let l = log.to_str().unwrap();
    assert_eq!(
        tracksim(&["run", "circle", "--out", l]).status.code(),
        Some(0)
    );
    let csv = file.join("csv");
    let out = tracksim(&["replay", l, "--csv", csv.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(74));
    // Calibration refuses an --out it cannot write before it fits anything.
    let started = Instant::now();
    let dest = file.join("dynamics.toml");
    let out = tracksim(&["calibrate", "--out", dest.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(74));
    assert!(
        started.elapsed() < Duration::from_secs(20),
        "it fitted first"
    );
}

#[test]
fn empty_study_arguments_are_bad_input() {
    for args in [
        &["calibrate", "--iters", "0"][..],
        &["calibrate", "--seeds", "0"][..],
        &["sweep", "circle", "--seeds", "0"][..],
    ] {
        let out = tracksim(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
    }
}

#[test]
fn a_log_is_never_renamed_over_a_device_a_pipe_or_a_folder() {
    // (A run's finished .part is renamed onto its name: onto /dev/full as root, that
    // replaced the device. A FIFO and a folder stand in for it here.)
    let dir = scratch("hardening", "not_a_file");
    let fifo = dir.join("fifo");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status();
    let folder = dir.join("folder.mcap");
    std::fs::create_dir(&folder).unwrap();
    assert!(
        made.is_ok_and(|s| s.success()),
        "mkfifo (coreutils) makes the pipe"
    );
    for target in [folder, fifo] {
        let out = tracksim(&["run", "circle", "--out", target.to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(2), "{}", target.display());
        assert!(String::from_utf8_lossy(&out.stderr).contains("not a regular file"));
        assert!(!std::fs::symlink_metadata(&target).unwrap().is_file());
    }
}

#[test]
fn replay_refuses_a_pipe_rather_than_wait_for_a_writer() {
    let dir = scratch("hardening", "fifo_replay");
    let fifo = dir.join("log.mcap");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status();
    assert!(
        made.is_ok_and(|s| s.success()),
        "mkfifo (coreutils) makes the pipe"
    );
    let started = Instant::now();
    let out = tracksim(&["replay", fifo.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("not a regular file"));
    assert!(started.elapsed() < Duration::from_secs(20));
}

#[test]
fn a_figure_that_is_not_a_number_fails_the_run_naming_it() {
    let world = tracksim::world::load("circle").unwrap();
    let report = tracksim::run::run(&world).unwrap().report;
    assert!(report.non_finite().is_empty());
    assert_eq!(report.status, tracksim::report::Status::Pass);
    let mut broken = report.clone();
    broken.metrics.final_error_m = f64::NAN;
    broken.metrics.max_error_m = Some(f64::INFINITY);
    let broken = broken.failed_if_not_finite();
    assert_eq!(broken.status, tracksim::report::Status::Fail);
    assert!(
        broken
            .failure_reasons
            .iter()
            .any(|r| r == "not a finite number: max_error_m, final_error_m"),
        "{:?}",
        broken.failure_reasons
    );
}

/// A navigation run's summary leads with its verdicts, goal, collisions and clearance
/// first, counts as integers; the tracking error that holds the avoider's detour says so.
#[test]
fn a_navigation_summary_leads_with_its_criteria_and_labels_the_detour() {
    let o = tracksim(&["run", "lab", "--plant", "physics", "--no-log"]);
    assert_eq!(o.status.code(), Some(0));
    let out = String::from_utf8_lossy(&o.stdout);
    let lines: Vec<&str> = out.lines().collect();
    // The header, the timing, then the three verdicts in that order.
    for (line, starts) in lines[2..5].iter().zip([
        "  [pass] goal_tolerance_m = 0.0",
        "  [pass] max_collisions = 0 (must be ≤ 0)",
        "  [pass] min_clearance_m = 0.0",
    ]) {
        assert!(line.starts_with(starts), "{line:?} in\n{out}");
    }
    assert!(!out.contains("e0"), "a number in exponent form:\n{out}");
    let at = |text: &str| out.find(text).unwrap_or_else(|| panic!("{text}:\n{out}"));
    assert!(at("goal reached") < at("max error"));
    assert!(
        out.contains("tracking (errors include the avoider's detour):"),
        "{out}"
    );
    assert!(out.contains("after settling, detour included)"), "{out}");
    assert!(out.contains("max error away from obstacles"), "{out}");

    // A tracking run's error has no detour to label.
    let o = tracksim(&["run", "circle", "--plant", "physics", "--no-log"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.lines()
            .nth(2)
            .unwrap()
            .starts_with("  [pass] max_error_m = 0.0"),
        "{out}"
    );
    assert!(
        out.contains("  tracking:\n") && !out.contains("detour"),
        "{out}"
    );
    assert!(
        out.contains("freeze_max_v_sign_changes = 1 (must be ≤ 1)"),
        "{out}"
    );
}

/// `tracksim ARGS`, killed if it takes longer than `limit` (a hang fails the test, rather
/// than hanging it): its exit code and stderr.
fn within(limit: Duration, args: &[&str]) -> (Option<i32>, String) {
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_tracksim"))
        .args(args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let started = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
            return (status.code(), err);
        }
        if started.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("tracksim {args:?} still running after {limit:?}: killed");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// `line` with its reference read from the CSV `file`, or with the map `yaml`.
fn naming(name: &str, table: &str) -> PathBuf {
    world(name, "line", |t| {
        let reference = "[reference.line]\na = [-2.0, -5.0]\nb = [4.75, 3.25]\nvref = 0.37";
        assert!(t.contains(reference));
        if table.starts_with("[reference.csv]") {
            t.replace(reference, table)
        } else {
            format!("{t}\n{table}\n")
        }
    })
}

#[test]
fn a_fifo_or_a_device_named_by_a_world_is_refused_at_its_field_not_read() {
    let fifo_dir = scratch("hardening", "named_fifo");
    let fifo = fifo_dir.join("pipe");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status();
    assert!(made.is_ok_and(|s| s.success()));
    let fifo = fifo.display().to_string();
    for (name, table, field, says) in [
        (
            "csv_fifo",
            format!("[reference.csv]\nfile = \"{fifo}\""),
            "reference.csv.file",
            "is a FIFO",
        ),
        (
            "csv_zero",
            "[reference.csv]\nfile = \"/dev/zero\"".into(),
            "reference.csv.file",
            "is a character device",
        ),
        (
            "csv_empty",
            "[reference.csv]\nfile = \"\"".into(),
            "reference.csv.file",
            "must name a file, got an empty name",
        ),
        (
            "map_fifo",
            format!("[map]\nyaml = \"{fifo}\""),
            "map.yaml",
            "is a FIFO",
        ),
        (
            "map_urandom",
            "[map]\nyaml = \"/dev/urandom\"".into(),
            "map.yaml",
            "is a character device",
        ),
    ] {
        let path = naming(name, &table);
        let (code, err) = within(
            Duration::from_secs(20),
            &["run", path.to_str().unwrap(), "--no-log"],
        );
        assert_eq!(code, Some(2), "{name}: {err}");
        // At the field's line:column: `…/csv_fifo.toml:10:8: reference.csv.file: …`.
        let at = format!("{}:", path.display());
        let rest = err
            .trim_end()
            .strip_prefix("error: ")
            .unwrap_or(&err)
            .strip_prefix(&at)
            .unwrap_or("");
        let mut parts = rest.splitn(3, ':');
        assert!(
            parts.next().is_some_and(|l| l.parse::<u32>().is_ok()),
            "{name}: {err}"
        );
        assert!(
            parts.next().is_some_and(|c| c.parse::<u32>().is_ok()),
            "{name}: {err}"
        );
        assert!(
            err.contains(&format!(": {field}: ")) && err.contains(says),
            "{name}: {err}"
        );
    }
    // A CSV past the size bound of world/limits.rs is refused at its field, unread.
    let big = fifo_dir.join("big.csv");
    let file = std::fs::File::create(&big).unwrap();
    file.set_len(tracksim::world::limits::MAX_CSV_BYTES + 1)
        .unwrap();
    let path = naming(
        "csv_big",
        &format!("[reference.csv]\nfile = \"{}\"", big.display()),
    );
    let (code, err) = within(
        Duration::from_secs(20),
        &["run", path.to_str().unwrap(), "--no-log"],
    );
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains(": reference.csv.file: ") && err.contains("at most"),
        "{err}"
    );
}

#[test]
fn a_to_past_the_chained_links_bound_names_tracker_to_where_it_is_written() {
    // The chained link's SIP cycle is To; 12 s is past a link delay's bound (10 s). The
    // refusal named `link.sip_cycle_s`, which the file does not have, with no position.
    let path = world("to_12", "line", |t| {
        t.replace("to = 0.1", "to = 12.0")
            .replace("duration = 32.0", "duration = 40.0")
    });
    let text = std::fs::read_to_string(&path).unwrap();
    let line = text
        .lines()
        .position(|l| l.starts_with("to = 12.0"))
        .unwrap()
        + 1;
    let (code, err) = within(
        Duration::from_secs(20),
        &[
            "run",
            path.to_str().unwrap(),
            "--no-log",
            "--plant",
            "physics",
        ],
    );
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains(&format!("{}:{line}:", path.display())),
        "{err}"
    );
    assert!(err.contains(": tracker.to: must be at most 10 s"), "{err}");
    assert!(!err.contains("sip_cycle_s"), "{err}");
}
