//! The real binary on real inputs: exit codes, JSON, and one clear message per bad input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs the binary in a scratch directory (so default logs land there), with `run`s
/// unrecorded unless the test asks for a log.
fn tracksim(args: &[&str]) -> Output {
    let mut args: Vec<String> = args.iter().map(|a| a.to_string()).collect();
    let here = std::env::current_dir().unwrap();
    for a in args.iter_mut().skip(1) {
        if a.starts_with("tests/") {
            *a = here.join(&a).display().to_string();
        }
    }
    if args.first().map(String::as_str) == Some("run") && !args.iter().any(|a| a == "--out") {
        args.push("--no-log".into());
    }
    let scratch = std::env::temp_dir().join(format!("tracksim-cli-cwd-{}", std::process::id()));
    std::fs::create_dir_all(&scratch).unwrap();
    Command::new(env!("CARGO_BIN_EXE_tracksim"))
        .args(&args)
        .current_dir(&scratch)
        .output()
        .expect("the binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A world file in a fresh temporary directory: the built-in `base` with `edit` applied.
fn world_file(name: &str, base: &str, edit: impl Fn(String) -> String) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tracksim-cli-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{name}.toml"));
    let text = tracksim::world::builtin_text(base).unwrap().to_string();
    std::fs::write(&path, edit(text)).unwrap();
    path
}

/// Runs a bad world and checks: exit 2, one line on stderr naming file, line:col and
/// field, nothing on stdout, no panic.
fn assert_bad(path: &Path, line_col: Option<&str>, field: &str, says: &str) {
    let o = tracksim(&["run", path.to_str().unwrap()]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        o.stdout.is_empty(),
        "stdout: {}",
        String::from_utf8_lossy(&o.stdout)
    );
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "not one message: {err}");
    let mut prefix = path.display().to_string();
    if let Some(lc) = line_col {
        prefix = format!("{prefix}:{lc}");
    }
    assert!(
        err.starts_with(&format!("error: {prefix}: {field}: ")),
        "{err}"
    );
    assert!(err.contains(says), "{err}");
}

#[test]
fn malformed_toml() {
    let p = world_file("malformed", "circle", |t| {
        t.replace("radius = 1.0", "radius = 1..0")
    });
    assert_bad(
        &p,
        Some("11:12"),
        "reference.circle.radius",
        "invalid fraction",
    );
}

#[test]
fn unknown_field() {
    let p = world_file("unknown", "circle", |t| {
        t.replace("kx = 0.9", "kx = 0.9\nkz = 0.5")
    });
    assert_bad(&p, Some("19:1"), "tracker.kz", "unknown field `kz`");
}

#[test]
fn unknown_field_in_the_reference() {
    let p = world_file("unknown_ref", "circle", |t| {
        t.replace("radius = 1.0", "radius = 1.0\nspeed = 2")
    });
    assert_bad(&p, Some("12:1"), "reference.circle.speed", "speed");
}

#[test]
fn missing_field() {
    let p = world_file("missing", "circle", |t| t.replace("ky = 0.9\n", ""));
    assert_bad(&p, Some("17:1"), "tracker.ky", "missing field `ky`");
}

#[test]
fn gain_outside_the_unit_interval() {
    for (i, bad) in ["1.0", "0.0", "-0.2", "1.5"].iter().enumerate() {
        let p = world_file(&format!("gain{i}"), "circle", |t| {
            t.replace("ktheta = 0.9", &format!("ktheta = {bad}"))
        });
        assert_bad(&p, Some("20:10"), "tracker.ktheta", "must be in (0, 1)");
    }
}

#[test]
fn sample_time_not_positive() {
    for (i, bad) in ["0.0", "-0.1"].iter().enumerate() {
        let p = world_file(&format!("to{i}"), "circle", |t| {
            t.replace("to = 0.1", &format!("to = {bad}"))
        });
        assert_bad(&p, Some("21:6"), "tracker.to", "must be > 0");
    }
    let o = tracksim(&["run", "circle", "--to=-1"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--to: must be > 0"), "{}", stderr(&o));
}

#[test]
fn not_a_number_or_infinite() {
    for (i, bad) in ["nan", "inf", "-inf"].iter().enumerate() {
        let p = world_file(&format!("nan{i}"), "circle", |t| {
            t.replace("vref = 0.3", &format!("vref = {bad}"))
        });
        assert_bad(&p, Some("12:8"), "reference.circle.vref", "finite");
    }
    let p = world_file("nan_start", "circle", |t| t.replace("x = 0.0", "x = nan"));
    assert_bad(&p, Some("5:5"), "start.x", "finite");
}

#[test]
fn unknown_builtin() {
    let o = tracksim(&["run", "cirlce"]);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert!(err.contains("`cirlce`") && err.contains("circle"), "{err}");
}

#[test]
fn unreadable_file() {
    let missing = std::env::temp_dir().join("tracksim-no-such-dir/world.toml");
    let o = tracksim(&["run", missing.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert!(err.contains("world.toml: cannot read world file"), "{err}");
    // A directory is not a world file either.
    let o = tracksim(&["run", std::env::temp_dir().to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

#[test]
fn json_is_one_object_with_the_promised_fields() {
    let o = tracksim(&[
        "run",
        "circle",
        "--json",
        "--vref",
        "0.5",
        "--to",
        "0.05",
        "--plant",
        "kinematic",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
    for key in [
        "status",
        "world",
        "plant",
        "max_error_m",
        "rms_error_m",
        "final_error_m",
        "settle_time_s",
        "sim_time_s",
        "wall_time_s",
        "steps",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["status"], "pass");
    assert_eq!(v["world"], "circle");
    assert_eq!(v["plant"], "kinematic");
    assert_eq!(v["vref_m_per_s"], 0.5);
    assert_eq!(v["to_s"], 0.05);
    assert_eq!(v["steps"], 701);
}

#[test]
fn failing_criteria_exit_1() {
    let p = world_file("strict", "circle", |t| {
        t.replace("max_error_m = 0.06", "inter_sample_max_error_m = 1e-9")
    });
    let o = tracksim(&["run", p.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("[FAIL] inter_sample_max_error_m"), "{out}");
    assert!(out.trim_end().ends_with("FAIL"));
}

#[test]
fn no_arguments_runs_the_default_world() {
    let o = tracksim(&[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains(&format!("world `{}`", tracksim::world::DEFAULT_WORLD)),
        "{out}"
    );
    assert!(out.contains("max error") && out.contains("PASS"));
    // The testbed's run: the physics Pioneer, named on the summary's first line.
    let first = out.lines().next().unwrap_or_default();
    assert!(first.contains("plant physics"), "{first}");
}

#[test]
fn run_json_alone_runs_the_lab_on_the_physics_plant() {
    let dir = std::env::temp_dir().join(format!("tracksim-cli-json-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // Run where its default log may go (logs/ of the directory it runs in).
    let o = Command::new(env!("CARGO_BIN_EXE_tracksim"))
        .args(["run", "--json"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
    assert_eq!(v["world"], tracksim::world::DEFAULT_WORLD);
    assert_eq!(v["plant"], "physics");
    // The Pioneer's drivetrain was there: its tyres slipped, its odometry drifted.
    assert!(v["max_slip_m_per_s"].as_f64().unwrap() > 0.0, "{v}");
    assert!(v["odometry_drift_m"].as_f64().unwrap() > 0.0, "{v}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn worlds_lists_every_builtin_on_one_line() {
    let o = tracksim(&["worlds"]);
    assert_eq!(o.status.code(), Some(0));
    let out = String::from_utf8_lossy(&o.stdout);
    let names = tracksim::world::builtin_names();
    assert_eq!(out.lines().count(), names.len());
    for name in names {
        assert!(
            out.lines().any(|l| l.starts_with(name)),
            "{name} missing: {out}"
        );
    }
}

/// The built-in `base` with `extra` appended; returns the path and the 1-based line
/// number of `extra`'s first line.
fn appended(name: &str, base: &str, extra: &str) -> (PathBuf, usize) {
    let text = tracksim::world::builtin_text(base).unwrap();
    let line = text.lines().count() + 2;
    let path = world_file(name, base, |t| format!("{t}\n{extra}"));
    (path, line)
}

#[test]
fn physics_bad_values_name_their_field() {
    let cases = [
        (
            "mass",
            "[robot]\nmass_kg = -9.0\n",
            "robot.mass_kg",
            11,
            "must be in [0.1, 10000] kg",
        ),
        (
            "mu",
            "[dynamics]\nmu = -0.1\n",
            "dynamics.mu",
            6,
            "must be >= 0",
        ),
        (
            "radius",
            "[robot]\nwheel_radius_m = 0.0\n",
            "robot.wheel_radius_m",
            18,
            "must be in [0.005, 2] m",
        ),
        (
            "pid",
            "[dynamics]\npid_period_s = 0.0025\n",
            "dynamics.pid_period_s",
            16,
            "whole number of physics ticks",
        ),
        (
            "pwm_max",
            "[dynamics]\npwm_max = 1e9\n",
            "dynamics.pwm_max",
            11,
            "at most 500",
        ),
        (
            "baud",
            "[link]\nbaud = 1200\n",
            "link.baud",
            8,
            "one of ARIA's rates",
        ),
    ];
    for (name, extra, field, col, says) in cases {
        let (p, line) = appended(name, "circle", extra);
        assert_bad(&p, Some(&format!("{}:{col}", line + 1)), field, says);
    }
}

/// Values that are each allowed but meet at the edge of the arithmetic (an integral gain
/// that underflows, no position error at all) run to a verdict; they never panic.
#[test]
fn extreme_servo_values_run_to_a_verdict() {
    for (name, extra) in [
        (
            "tiny_ki",
            "[dynamics]\ntrans_ki = 5e-324\nfollowing_error_limit_counts = 0.0\n",
        ),
        ("no_kp", "[dynamics]\ntrans_kp = 0.0\nrot_kp = 0.0\n"),
    ] {
        let (p, _) = appended(name, "circle", extra);
        let o = tracksim(&["run", p.to_str().unwrap(), "--plant", "physics"]);
        let code = o.status.code();
        assert!(code == Some(0) || code == Some(1), "{name}: {}", stderr(&o));
    }
}

#[test]
fn robot_spawned_inside_a_wall_or_box() {
    let wall = "[[walls]]\nfrom = [-1.0, 0.1]\nto = [1.0, 0.1]\n";
    let (p, _) = appended("in_wall", "circle", wall);
    assert_bad(&p, Some("4:1"), "start", "overlaps walls[0]");
    let boxed = "[[boxes]]\ncenter = [0.1, 0.0]\nsize = [0.2, 0.2]\n";
    let (p, _) = appended("in_box", "circle", boxed);
    assert_bad(&p, Some("4:1"), "start", "overlaps boxes[0]");
}

#[test]
fn unknown_pose_source_or_plant_is_bad_input() {
    let o = tracksim(&["run", "circle", "--pose-source", "gps"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("--pose-source") && stderr(&o).contains("unknown pose source `gps`"),
        "{}",
        stderr(&o)
    );
    let o = tracksim(&["run", "circle", "--plant", "hovercraft"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("--plant") && stderr(&o).contains("known: kinematic, physics"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn physics_run_reports_its_counters() {
    let o = tracksim(&["run", "tests/worlds/into_wall.toml", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
    assert_eq!(v["plant"], "physics");
    assert_eq!(v["pose_source"], "odometry");
    assert!(v["collisions"].as_u64().unwrap() >= 1);
    for key in [
        "max_slip_m_per_s",
        "odometry_drift_m",
        "max_error_truth_m",
        "peak_impulse_n_s",
    ] {
        assert!(v[key].is_number(), "{key}: {}", v[key]);
    }
}

#[test]
fn a_baselines_bad_gain_or_unknown_tracker_is_bad_input() {
    let (p, line) = appended("kgain", "circle", "[tracker.kanayama1990]\nky = -64.0\n");
    assert_bad(
        &p,
        Some(&format!("{}:6", line + 1)),
        "tracker.kanayama1990.ky",
        "must be a finite number > 0",
    );
    let (p, line) = appended("pgain", "circle", "[tracker.pointahead]\nalpha = 1.0\n");
    assert_bad(
        &p,
        Some(&format!("{}:1", line + 1)),
        "tracker.pointahead.alpha",
        "unknown field `alpha`",
    );
    let p = world_file("kind", "circle", |t| {
        t.replace("ktheta = 0.9", "ktheta = 0.9\nkind = \"lqr\"")
    });
    assert_bad(
        &p,
        Some("21:8"),
        "tracker.kind",
        "unknown tracker `lqr` (known: ",
    );
    for args in [
        &["run", "circle", "--tracker", "lqr"][..],
        &["sweep", "circle", "--tracker", "scaglia2010,lqr"][..],
    ] {
        let o = tracksim(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(
            stderr(&o).contains("unknown tracker `lqr` (known: scaglia2010, kanayama1990"),
            "{}",
            stderr(&o)
        );
    }
}

#[test]
fn run_takes_the_tracker_from_the_command_line_or_the_file() {
    let o = tracksim(&["run", "circle", "--tracker", "kanayama1990", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["tracker"], "kanayama1990");
    let p = world_file("kindpp", "circle", |t| {
        t.replace("ktheta = 0.9", "ktheta = 0.9\nkind = \"pure_pursuit\"")
    });
    let o = tracksim(&["run", p.to_str().unwrap(), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["tracker"], "pure_pursuit");
    // A different tracker drives differently: the figures differ from the paper's.
    let paper = tracksim(&["run", "circle", "--json"]);
    let paper: serde_json::Value = serde_json::from_slice(&paper.stdout).unwrap();
    assert_eq!(paper["tracker"], "scaglia2010");
    assert_ne!(v["rms_error_m"], paper["rms_error_m"]);
}

#[test]
fn worlds_json_lists_every_builtin_with_its_default_plant_and_tracker() {
    let o = tracksim(&["worlds", "--json"]);
    assert_eq!(o.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let names: Vec<&str> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, tracksim::world::builtin_names());
    let defaults: Vec<_> = v
        .as_array()
        .unwrap()
        .iter()
        .filter(|w| w["default"] == true)
        .collect();
    assert_eq!(defaults.len(), 1);
    assert_eq!(defaults[0]["name"], tracksim::world::DEFAULT_WORLD);
    assert!(v[0]["tracker"].is_string() && v[0]["plant"].is_string());
}

#[test]
fn completions_name_the_subcommands_and_their_flags() {
    for shell in ["bash", "zsh", "fish", "powershell", "elvish"] {
        let o = tracksim(&["completions", shell]);
        assert_eq!(o.status.code(), Some(0), "{shell}");
        let script = String::from_utf8_lossy(&o.stdout);
        // Long flags by name (fish writes `-l tracker`).
        for word in ["sweep", "replay", "tracker", "pose-source"] {
            assert!(script.contains(word), "{shell} lacks {word}");
        }
    }
    let o = tracksim(&["completions", "tcsh"]);
    assert_eq!(o.status.code(), Some(2));
}

/// `text` without its `simulated … s wall` line, the one line that differs run to run.
fn without_wall_time(text: &str) -> String {
    text.lines()
        .filter(|l| !l.contains(" s wall "))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn a_long_run_off_a_terminal_prints_no_progress() {
    // Long enough in wall time (seconds) that a terminal would have shown the bar; here
    // stderr is a pipe, as in CI, so nothing at all may appear on it.
    let p = world_file("long", "lab", |t| {
        assert!(t.contains("duration = 50.0"), "lab's duration moved");
        t.replace("duration = 50.0", "duration = 10000.0")
    });
    let o = tracksim(&["run", p.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(o.stderr.is_empty(), "stderr: {:?}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    let wall_s: f64 = out
        .split(" s wall ")
        .next()
        .and_then(|head| head.rsplit(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no wall time in {out}"));
    assert!(wall_s > 2.0, "the run took only {wall_s} s: make it longer");
    // No bar drawn on stdout either: no carriage returns, no escape sequences.
    assert!(!out.contains(['\r', '\x1b']), "{out:?}");
    assert!(out.trim_end().ends_with("PASS"), "{out}");

    // And stdout is the summary as it was, word for word (its wall time aside).
    let o = tracksim(&["run", "lab"]);
    assert!(o.stderr.is_empty(), "stderr: {:?}", stderr(&o));
    let world = tracksim::world::load("lab").unwrap();
    let summary = tracksim::run::run(&world).unwrap().report.summary();
    assert_eq!(
        without_wall_time(&String::from_utf8_lossy(&o.stdout)),
        without_wall_time(&summary),
    );
}

/// What bash offers for the last of `words` (the word being typed, possibly empty),
/// with tracksim's completion script loaded, in the folder of the script (which holds
/// nothing else unless a test puts it there).
fn bash_completes(script: &Path, words: &[&str]) -> String {
    let quoted: Vec<String> = words.iter().map(|w| format!("'{w}'")).collect();
    let line = words.join(" ");
    let cword = words.len() - 1;
    let prev = words[cword - 1];
    let cur = words[cword];
    let program = format!(
        "source '{}'\nCOMP_WORDS=({})\nCOMP_CWORD={cword}\nCOMP_LINE='{line}'\n\
         COMP_POINT=${{#COMP_LINE}}\n_tracksim_with_files tracksim '{cur}' '{prev}'\n\
         echo \"${{COMPREPLY[*]}}\"\n",
        script.display(),
        quoted.join(" ")
    );
    let o = Command::new("bash")
        .args(["--norc", "--noprofile", "-c", &program])
        .current_dir(script.parent().unwrap())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).trim().to_string()
}

#[test]
fn bash_completes_the_values_of_plant_tracker_and_schema() {
    let dir = std::env::temp_dir().join(format!("tracksim-cli-complete-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let o = tracksim(&["completions", "bash"]);
    assert_eq!(o.status.code(), Some(0));
    let script = dir.join("tracksim.bash");
    std::fs::write(&script, &o.stdout).unwrap();
    assert_eq!(
        bash_completes(&script, &["tracksim", "run", "--plant", ""]),
        "kinematic physics identified"
    );
    let trackers = tracksim::registry::Registry::builtin()
        .tracker_names()
        .iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join(" ");
    assert_eq!(
        bash_completes(&script, &["tracksim", "sweep", "circle", "--tracker", ""]),
        trackers
    );
    assert_eq!(
        bash_completes(&script, &["tracksim", "run", "--plant", "ph"]),
        "physics"
    );
    // A positional is offered with the command's flags beside it.
    let schemas: Vec<&str> = tracksim::schema::ALL.iter().map(|(n, _)| *n).collect();
    let offered = bash_completes(&script, &["tracksim", "schema", ""]);
    let values: Vec<&str> = offered.split(' ').filter(|w| !w.starts_with('-')).collect();
    assert_eq!(values, schemas, "{offered}");
    assert_eq!(
        bash_completes(&script, &["tracksim", "run", "--profile", ""]),
        "foxglove ros2"
    );
    // A world argument offers the built-in worlds; a path matches none of them, and bash
    // then completes it as a file name (`-o default`).
    let offered = bash_completes(&script, &["tracksim", "run", ""]);
    let values: Vec<&str> = offered.split(' ').filter(|w| !w.starts_with('-')).collect();
    assert_eq!(values, tracksim::world::builtin_names(), "{offered}");
    assert_eq!(
        bash_completes(&script, &["tracksim", "sweep", "ci"]),
        "circle"
    );
    assert_eq!(
        bash_completes(&script, &["tracksim", "run", "worlds/l"]),
        ""
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains("-o default"));
    // World arguments complete .toml files and folders; replay's log .mcap files and
    // folders (bag directories); no other file.
    for file in ["room.toml", "run.mcap", "notes.txt"] {
        std::fs::write(dir.join(file), "").unwrap();
    }
    std::fs::create_dir_all(dir.join("bag")).unwrap();
    let names = |words: &[&str]| -> Vec<String> {
        let offered = bash_completes(&script, words);
        let mut names: Vec<String> = offered
            .split(' ')
            .filter(|w| !w.is_empty() && !w.starts_with('-'))
            .map(str::to_string)
            .collect();
        names.sort();
        names
    };
    assert_eq!(names(&["tracksim", "run", "r"]), ["room.toml"]);
    assert_eq!(names(&["tracksim", "check", "b"]), ["bag"]);
    assert_eq!(names(&["tracksim", "replay", ""]), ["bag", "run.mcap"]);
    assert_eq!(names(&["tracksim", "replay", "n"]), Vec::<String>::new());
    std::fs::remove_dir_all(&dir).unwrap();
}
