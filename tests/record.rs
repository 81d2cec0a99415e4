//! Logs: written, replayed to the same report, verified, and read safely when damaged.

mod common;

use common::{assert_exit, tracksim};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;
use tracksim::record::foxglove::Foxglove;
use tracksim::record::read::{read_log, recover};
use tracksim::record::Recorder;
use tracksim::world::{self, Overrides, World};

fn scratch(name: &str) -> PathBuf {
    common::scratch("record", name)
}

fn lab_physics() -> World {
    world::load("lab")
        .unwrap()
        .with_overrides(&Overrides {
            plant: Some(tracksim::world::PlantName::PHYSICS),
            ..Overrides::default()
        })
        .unwrap()
}

/// Records `world` to `path` through the library, returning the run and its counters.
fn record(
    world: &World,
    path: &Path,
) -> (
    tracksim::run::RunOutcome,
    std::collections::BTreeMap<String, u64>,
) {
    let file = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut recorder = Recorder::<_, Foxglove>::start(world, file, None).unwrap();
    let outcome = tracksim::run::run_with(world, &mut recorder).unwrap();
    let (_, counts) = recorder.finish(&outcome.trace, &outcome.report).unwrap();
    (outcome, counts)
}

#[test]
fn the_identified_plant_writes_the_same_bytes_for_the_same_seed_only() {
    let dir = scratch("identified");
    let world = world::load("lab")
        .unwrap()
        .with_overrides(&Overrides {
            plant: Some(tracksim::world::PlantName::IDENTIFIED),
            ..Overrides::default()
        })
        .unwrap();
    let logs: Vec<Vec<u8>> = [3, 3, 4]
        .into_iter()
        .enumerate()
        .map(|(k, seed)| {
            let world = world
                .with_overrides(&tracksim::world::Overrides {
                    seed: Some(seed),
                    ..Default::default()
                })
                .unwrap();
            let path = dir.join(format!("lab-{k}.mcap"));
            record(&world, &path);
            std::fs::read(&path).unwrap()
        })
        .collect();
    assert!(logs[0] == logs[1], "the same seed wrote different logs");
    // The seed moves the laser's noise and the link's jitter.
    assert!(logs[0] != logs[2], "another seed wrote the same log");
}

#[test]
fn a_run_replays_to_the_same_report_and_counts() {
    let dir = scratch("same");
    let path = dir.join("lab.mcap");
    let world = lab_physics();
    let (outcome, counts) = record(&world, &path);
    let replay = tracksim::replay::load(&path).unwrap();
    assert!(replay.contents.damage.is_empty());
    // Equal in every field; the wall time is not in the log (it would break byte identity),
    // and the replay's `log` is the file it read.
    let mut printed = outcome.report.clone();
    printed.wall_time_s = 0.0;
    printed.log = Some(path.display().to_string());
    assert_eq!(replay.outcome.report.to_json(), printed.to_json());
    // Every topic's count is the run's own counter, and those follow from the run.
    let logged = replay.contents.counts();
    for (topic, n) in &counts {
        assert_eq!(logged.get(topic).copied().unwrap_or(0), *n, "{topic}");
    }
    let trace = &outcome.trace;
    assert_eq!(counts["/control"], trace.samples.len() as u64);
    assert_eq!(counts["/tf"], trace.samples.len() as u64);
    assert_eq!(counts["/scan"], trace.counters.scans);
    assert_eq!(
        counts["/wheels"],
        trace.counters.ticks / (world.pid_ticks() * tracksim::record::WHEELS_EVERY_CYCLES)
    );
    assert_eq!(counts["/run/summary"], 1);
    // Verdicts (3 criteria) plus the goal event, and no collision events.
    assert_eq!(counts["/events"], 4, "{counts:?}");
    // The same world and seed write the same bytes.
    let again = dir.join("again.mcap");
    record(&world, &again);
    assert!(
        std::fs::read(&path).unwrap() == std::fs::read(&again).unwrap(),
        "logs differ"
    );
}

/// The recorder, and beside it the plant's own wheel telemetry at the ticks it logs.
struct WheelsBeside<O> {
    recorder: O,
    every: u64,
    seen: Vec<[tracksim::plant::WheelTelemetry; 2]>,
}

impl<O: tracksim::sim::Observer> tracksim::sim::Observer for WheelsBeside<O> {
    fn on_sample(&mut self, s: &tracksim::sim::Sample, state: &tracksim::sim::SimState) {
        self.recorder.on_sample(s, state)
    }
    fn on_sample_complete(&mut self, s: &tracksim::sim::Sample) {
        self.recorder.on_sample_complete(s)
    }
    fn on_scan(&mut self, scan: &tracksim::sensors::laser::Scan, state: &tracksim::sim::SimState) {
        self.recorder.on_scan(scan, state)
    }
    fn on_tick(&mut self, tick: u64, state: &tracksim::sim::SimState) {
        self.recorder.on_tick(tick, state);
        if (tick + 1).is_multiple_of(self.every) {
            self.seen.extend(state.plant.wheels());
        }
    }
    fn on_end(&mut self, state: &tracksim::sim::SimState) {
        self.recorder.on_end(state)
    }
    fn should_stop(&self) -> bool {
        self.recorder.should_stop()
    }
}

/// `/wheels` holds each logged servo cycle's telemetry in single precision: the plant's
/// value rounded to the nearest f32, written as the shortest text that reads back to it.
#[test]
fn wheels_are_logged_in_single_precision() {
    let world = lab_physics();
    let sink = std::io::Cursor::new(Vec::new());
    let mut observer = WheelsBeside {
        recorder: Recorder::<_, Foxglove>::start(&world, sink, None).unwrap(),
        every: world.pid_ticks() * tracksim::record::WHEELS_EVERY_CYCLES,
        seen: Vec::new(),
    };
    let outcome = tracksim::run::run_with(&world, &mut observer).unwrap();
    let (sink, _) = observer
        .recorder
        .finish(&outcome.trace, &outcome.report)
        .unwrap();
    let bytes = sink.into_inner();
    let contents =
        tracksim::record::read::read_from(std::io::Cursor::new(&bytes), bytes.len() as u64)
            .unwrap();
    let logged: Vec<serde_json::Value> = contents
        .on("/wheels")
        .map(|m| serde_json::from_slice(&m.data).unwrap())
        .collect();
    assert_eq!(logged.len(), observer.seen.len());
    assert!(logged.len() > 2000, "{}", logged.len());
    let mut moving = 0;
    for (json, plant) in logged.iter().zip(&observer.seen) {
        for (side, w) in [("right", plant[0]), ("left", plant[1])] {
            for (field, value) in [
                ("target_omega", w.target_omega),
                ("omega", w.omega),
                ("torque", w.torque),
                ("slip", w.slip),
            ] {
                let text = json[side][field].to_string();
                let read: f32 = text.parse().unwrap();
                assert_eq!(read, value as f32, "{side}.{field}: {text} for {value}");
                // The shortest text for an f32: at most 9 significant digits.
                let digits = text.trim_start_matches('-').replace(['.'], "");
                let digits = digits
                    .split(['e', 'E'])
                    .next()
                    .unwrap()
                    .trim_start_matches('0');
                assert!(digits.len() <= 9, "{text}");
                moving += usize::from(value != 0.0);
            }
        }
    }
    assert!(moving > 10_000, "the wheels hardly moved: {moving}");
}

#[test]
fn verify_passes_on_a_fresh_log_and_names_the_first_difference_otherwise() {
    let dir = scratch("verify");
    let path = dir.join("circle.mcap");
    let o = tracksim(&[
        "run",
        "circle",
        "--plant",
        "physics",
        "--out",
        path.to_str().unwrap(),
    ]);
    assert_exit(&o, 0);
    let o = tracksim(&["replay", path.to_str().unwrap(), "--verify"]);
    assert_exit(&o, 0);
    assert!(String::from_utf8_lossy(&o.stdout).contains("every message identical"));

    // The same log with the world in its metadata changed (a faster reference).
    let mut contents = read_log(&path).unwrap();
    let meta = contents
        .metadata
        .iter_mut()
        .find(|(n, _)| n == "tracksim")
        .unwrap();
    let toml = meta.1.get_mut("world").unwrap();
    assert!(toml.contains("vref = 0.3"));
    *toml = toml.replace("vref = 0.3", "vref = 0.31");
    // The attachment that repeats it (and would be read first) left out, as in a log of
    // 0.2.0, which has only the record.
    assert_eq!(contents.attachments.len(), 1);
    contents.attachments.clear();
    let tampered = dir.join("tampered.mcap");
    recover(&contents, &tampered).unwrap();
    let o = tracksim(&["replay", tampered.to_str().unwrap(), "--verify"]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.starts_with("verify: /")
            && err.contains("differs: at ")
            && err.contains(" s in the log"),
        "{err}"
    );
}

/// Starts a long physics run recording to `path` (or, without one, not recording).
fn start_long_run(path: Option<&Path>) -> std::process::Child {
    let mut args = vec!["run".to_string(), "tests/worlds/long_circle.toml".into()];
    match path {
        Some(p) => args.extend(["--out".into(), p.display().to_string()]),
        None => args.push("--no-log".into()),
    }
    Command::new(env!("CARGO_BIN_EXE_tracksim"))
        .args(&args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// SIGINT through the system's kill(1): no unsafe code needed here.
fn sigint(child: &std::process::Child) {
    let pid = child.id().to_string();
    assert!(Command::new("kill")
        .args(["-INT", &pid])
        .status()
        .unwrap()
        .success());
}

/// Waits until the log holds at least a few flushed seconds.
fn wait_for_data(path: &Path) {
    for _ in 0..500 {
        if std::fs::metadata(path).map_or(0, |m| m.len()) > 1_000_000 {
            return;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    panic!("the run wrote nothing");
}

#[test]
fn a_run_killed_part_way_keeps_what_it_recorded() {
    let dir = scratch("kill");
    let out = dir.join("killed.mcap");
    let mut child = start_long_run(Some(&out));
    // Until it is finished a log is written as `.part`: killed, that is what is left.
    let path = dir.join("killed.mcap.part");
    wait_for_data(&path);
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    assert!(
        !out.exists(),
        "a killed run's log never takes the finished name"
    );
    let o = tracksim(&["replay", path.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("truncated"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("DAMAGED: truncated") && out.contains("/control"),
        "{out}"
    );
    let contents = read_log(&path).unwrap();
    assert!(
        contents.on("/control").count() > 100,
        "whole seconds survive"
    );
    // --recover writes a valid file holding all of it.
    let recovered = dir.join("recovered.mcap");
    let o = tracksim(&[
        "replay",
        path.to_str().unwrap(),
        "--recover",
        recovered.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "the original is still damaged");
    let again = read_log(&recovered).unwrap();
    assert!(again.damage.is_empty());
    assert_eq!(again.messages, contents.messages);
    let o = tracksim(&["replay", recovered.to_str().unwrap(), "--json"]);
    assert_eq!(o.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["status"], "interrupted");
}

#[cfg(unix)]
#[test]
fn ctrl_c_finishes_the_log_and_exits_130() {
    let dir = scratch("sigint");
    let path = dir.join("interrupted.mcap");
    let child = start_long_run(Some(&path));
    wait_for_data(&dir.join("interrupted.mcap.part"));
    sigint(&child);
    let out = child.wait_with_output().unwrap();
    assert_exit(&out, 130);
    assert!(String::from_utf8_lossy(&out.stdout).contains("INTERRUPTED"));
    let contents = read_log(&path).unwrap();
    assert!(contents.damage.is_empty(), "{:?}", contents.damage);
    assert!(!dir.join("interrupted.mcap.part").exists());
    let replay = tracksim::replay::load(&path).unwrap();
    assert_eq!(
        replay.outcome.report.status,
        tracksim::report::Status::Interrupted
    );
}

#[cfg(unix)]
#[test]
fn ctrl_c_stops_an_unrecorded_run_too() {
    let child = start_long_run(None);
    // Long enough for the handler to be in place, well short of the run's ~3 s.
    std::thread::sleep(Duration::from_millis(1000));
    sigint(&child);
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(130));
}

fn small_log(dir: &Path) -> (PathBuf, Vec<u8>) {
    let path = dir.join("small.mcap");
    let world = world::load("positioning").unwrap();
    record(&world, &path);
    let bytes = std::fs::read(&path).unwrap();
    (path, bytes)
}

#[test]
fn a_file_truncated_anywhere_is_summarised_up_to_the_cut() {
    let dir = scratch("truncate");
    let (_, bytes) = small_log(&dir);
    let full = read_log(&dir.join("small.mcap")).unwrap();
    let cut_path = dir.join("cut.mcap");
    let mut previous = 0;
    for k in 1..60 {
        let at = bytes.len() * k / 60;
        std::fs::write(&cut_path, &bytes[..at]).unwrap();
        let c = read_log(&cut_path).unwrap();
        assert!(c.is_damaged(), "cut at {at} went unnoticed");
        // What survives is a prefix of the whole, and never shrinks as the cut moves on.
        assert_eq!(&full.messages[..c.messages.len()], &c.messages[..]);
        assert!(c.messages.len() >= previous);
        previous = c.messages.len();
        let o = tracksim(&["replay", cut_path.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "cut at {at}");
        assert!(!String::from_utf8_lossy(&o.stderr).contains("panicked"));
        let recovered = dir.join("cut-recovered.mcap");
        recover(&c, &recovered).unwrap();
        assert!(read_log(&recovered).unwrap().damage.is_empty());
    }
}

#[test]
fn byte_flips_never_crash_the_reader() {
    let dir = scratch("flip");
    let (_, bytes) = small_log(&dir);
    let flipped = dir.join("flipped.mcap");
    let offsets: Vec<usize> = (0..200)
        .map(|k| bytes.len() * k / 200)
        .chain(bytes.len() - 64..bytes.len())
        .collect();
    for at in offsets {
        let mut b = bytes.clone();
        b[at] ^= 0x5a;
        std::fs::write(&flipped, &b).unwrap();
        let o = tracksim(&["replay", flipped.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!err.contains("panicked"), "flip at {at}: {err}");
        assert_eq!(
            o.status.code(),
            Some(2),
            "flip at {at} went unnoticed: {err}"
        );
        assert!(err.starts_with("error: "), "flip at {at}: {err}");
    }
}

#[test]
fn figures_are_svg_with_data() {
    let dir = scratch("plots");
    let path = dir.join("lab.mcap");
    record(&lab_physics(), &path);
    let o = tracksim(&[
        "replay",
        path.to_str().unwrap(),
        "--plots",
        dir.join("fig").to_str().unwrap(),
        "--csv",
        dir.join("csv").to_str().unwrap(),
    ]);
    assert_exit(&o, 0);
    for name in ["xy", "error", "xy_t", "headings", "v_w", "wheels"] {
        let text = std::fs::read_to_string(dir.join("fig").join(format!("{name}.svg"))).unwrap();
        let doc = roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("{name}.svg: {e}"));
        assert_eq!(doc.root_element().tag_name().name(), "svg");
        // A series is a polyline with many points.
        let longest = doc
            .descendants()
            .filter(|n| n.tag_name().name() == "polyline")
            .filter_map(|n| n.attribute("points"))
            .map(|p| p.split_whitespace().count())
            .max()
            .unwrap_or(0);
        assert!(
            longest > 100,
            "{name}.svg: longest series has {longest} points"
        );
    }
    let control = std::fs::read_to_string(dir.join("csv").join("control.csv")).unwrap();
    let mut lines = control.lines();
    let header = lines.next().unwrap();
    for column in [
        "t",
        "pose.x",
        "pose.y",
        "pose.theta",
        "reference.position.0",
        "reference.position.1",
        "tracker",
        "scaglia2010.theta_ez",
        "v",
        "w",
        "v_out",
        "w_out",
        "error_m",
    ] {
        assert!(
            header.split(',').any(|c| c == column),
            "control.csv lacks {column}"
        );
    }
    assert_eq!(lines.count(), 501);
}

#[test]
fn a_missing_or_foreign_file_is_bad_input() {
    let dir = scratch("foreign");
    let junk = dir.join("junk.mcap");
    std::fs::write(&junk, b"not an mcap file at all").unwrap();
    for path in [dir.join("missing.mcap"), junk] {
        let o = tracksim(&["replay", path.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.starts_with(&format!("error: {}: ", path.display())),
            "{err}"
        );
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    }
}

#[test]
fn runs_started_at_once_in_one_folder_write_distinct_valid_logs() {
    let dir = scratch("eight");
    let children: Vec<_> = (0..8)
        .map(|_| {
            Command::new(env!("CARGO_BIN_EXE_tracksim"))
                .args(["run", "line", "--json"])
                .current_dir(&dir)
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    let mut logs = std::collections::BTreeSet::new();
    for child in children {
        let out = child.wait_with_output().unwrap();
        assert_eq!(
            out.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(report["tracksim_version"], env!("CARGO_PKG_VERSION"));
        logs.insert(report["log"].as_str().unwrap().to_string());
    }
    assert_eq!(logs.len(), 8, "{logs:?}");
    let files: Vec<_> = std::fs::read_dir(dir.join("logs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(files.len(), 8, "no .part left behind: {files:?}");
    for log in &logs {
        let o = Command::new(env!("CARGO_BIN_EXE_tracksim"))
            .args(["replay", log, "--verify"])
            .current_dir(&dir)
            .output()
            .unwrap();
        assert_eq!(
            o.status.code(),
            Some(0),
            "{log}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
}

#[test]
fn a_log_another_run_is_writing_is_refused_and_left_alone() {
    let dir = scratch("inuse");
    let out = dir.join("x.mcap");
    // A run writing `x.mcap`, still going.
    let writer = start_long_run(Some(&out));
    let part = dir.join("x.mcap.part");
    wait_for_data(&part);
    // Another run onto the same log: refused, with its message.
    let refused = || {
        let o = tracksim(&["run", "line", "--out", out.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2));
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let err = refused();
    assert!(err.contains("another run is writing this log"), "{err}");
    // Killed, it leaves its .part, which a new run will not overwrite either.
    let mut writer = writer;
    writer.kill().unwrap();
    writer.wait().unwrap();
    let left = std::fs::read(&part).unwrap();
    let err = refused();
    assert!(
        err.contains("was killed") && err.contains("--recover"),
        "{err}"
    );
    assert_eq!(std::fs::read(&part).unwrap(), left);
    assert!(!out.exists());
}

/// The lab on the physics plant recorded in memory: the bytes and what they hold.
fn lab_log() -> (Vec<u8>, tracksim::record::read::LogContents) {
    common::record_in_memory(&lab_physics())
}

#[test]
fn a_50_s_lab_log_on_the_physics_plant_is_at_most_1_2_mb() {
    let (bytes, _) = lab_log();
    assert!(bytes.len() <= 1_200_000, "{} bytes", bytes.len());
}

#[test]
fn no_return_beams_are_nan_so_foxglove_draws_nothing_for_them() {
    use prost::Message;
    let (_, contents) = lab_log();
    let range_max = lab_physics().laser().unwrap().range_m;
    let (mut beams, mut nan) = (0, 0);
    for m in contents.on("/scan") {
        let scan = foxglove::messages::LaserScan::decode(m.data.as_slice()).unwrap();
        for r in scan.ranges {
            beams += 1;
            if r.is_nan() {
                nan += 1;
            } else {
                assert!(r < range_max && r >= 0.0, "range {r}");
                // On the log's 2⁻¹⁰ m grid.
                assert_eq!((r * 1024.0).fract(), 0.0, "{r}");
            }
        }
    }
    assert_eq!(beams, 501 * 181);
    // The lab's open doorway and long diagonals leave some beams without a return.
    assert!(nan > 1000, "{nan} of {beams}");
}

#[test]
fn every_topic_and_field_the_shipped_layout_names_is_in_a_log() {
    let layout: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("foxglove/tracksim-layout.json"),
        )
        .unwrap(),
    )
    .unwrap();
    let (_, contents) = lab_log();
    let mut named = Vec::new();
    for (id, config) in layout["configById"].as_object().unwrap() {
        // Foxglove shows a panel's own title from this key.
        assert!(
            config["foxglovePanelTitle"].is_string(),
            "{id} has no foxglovePanelTitle"
        );
        if let Some(topics) = config["topics"].as_object() {
            named.extend(topics.keys().map(|t| (t.clone(), Vec::new())));
        }
        if let Some(t) = config["topicToRender"].as_str() {
            named.push((t.to_string(), Vec::new()));
        }
        for path in config["paths"].as_array().into_iter().flatten() {
            let value = path["value"].as_str().unwrap();
            let (topic, fields) = value.split_once('.').unwrap_or((value, ""));
            let fields = fields.split('.').map(str::to_string).collect::<Vec<_>>();
            named.push((topic.to_string(), fields));
        }
    }
    assert!(named.len() >= 10, "{named:?}");
    for (topic, fields) in named {
        let mut messages = contents.on(&topic).peekable();
        assert!(messages.peek().is_some(), "no {topic} in a lab log");
        if fields.is_empty() {
            continue;
        }
        // A JSON topic: some message has the field.
        let has = messages.any(|m| {
            let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
            fields.iter().try_fold(&v, |v, f| v.get(f)).is_some()
        });
        assert!(has, "no {topic}.{} in a lab log", fields.join("."));
    }
}

#[test]
fn the_scene_is_resent_each_second_the_path_sent_once_and_the_map_is_a_grid() {
    use foxglove::messages::{Grid, SceneUpdate};
    use prost::Message;
    let world = lab_physics();
    let (_, contents) = lab_log();
    let mut walls_at = Vec::new();
    let mut path_ids = std::collections::BTreeSet::new();
    let mut path_points = 0;
    for m in contents.on("/scene") {
        for e in SceneUpdate::decode(m.data.as_slice()).unwrap().entities {
            if e.id == "walls_and_boxes" {
                assert_eq!(e.cubes.len(), world.obstacles().len());
                walls_at.push(m.log_time);
            }
            if e.id.starts_with("path_driven/") {
                assert!(path_ids.insert(e.id.clone()), "{} sent twice", e.id);
                path_points += e.lines[0].points.len();
            }
        }
    }
    // At the start, after every simulated second (so that a seek shows the walls), and
    // with the last sample's point at the end.
    assert_eq!(walls_at.len(), 1 + 50 + 1);
    assert!(walls_at.windows(2).all(|w| w[1] - w[0] <= 1_000_000_000));
    // Each sample's point once, plus one shared point per update after the first.
    assert_eq!(path_points, 501 + (path_ids.len() - 1));
    let last = contents.on("/map").last().unwrap();
    let grid = Grid::decode(last.data.as_slice()).unwrap();
    let occupied = grid.data.iter().filter(|&&b| b == 100).count();
    let cells = tracksim::run::run(&world).unwrap().trace.counters.map_cells;
    assert_eq!(occupied, cells, "the last grid holds every map cell");
    assert_eq!(grid.data.len() % grid.column_count as usize, 0);
    assert_eq!(grid.frame_id, "odom");
}

#[test]
fn a_run_watched_by_a_clock_records_the_same_log_and_hears_its_time() {
    // What `tracksim run` does for its progress bar: a clock beside the recorder.
    let world = lab_physics();
    let path = scratch("watched").join("watched.mcap");
    let mut heard = Vec::new();
    let mut clock = tracksim::sim::SimClock::new(&world, 0.1, |t| heard.push(t));
    let log = tracksim::record::LogFile::claim(&path).unwrap();
    let watched =
        tracksim::run::run_recorded_with(&world, log, None, Default::default(), &mut clock)
            .unwrap();
    let unwatched = tracksim::run::record_to_memory(&world, Default::default()).unwrap();
    assert!(
        std::fs::read(&path).unwrap() == unwatched,
        "watching changed the log"
    );
    assert_eq!(watched.trace.counters.ticks, 50_000);
    // Every 0.1 s of the 50 s, to the end, from the tick count (no accumulated float).
    assert_eq!(heard.len(), 500);
    assert!((heard[0] - 0.1).abs() < 1e-12 && (heard[499] - 50.0).abs() < 1e-9);
    assert!(heard.windows(2).all(|w| w[0] < w[1]));
}

/// A probe topic, declared with what it reads and how often, is written by the recorder
/// itself: no other code for it, in either profile.
#[test]
fn a_probe_topic_is_one_declaration() {
    use tracksim::record::topic::{Period, Probe, Topics};
    let world = world::load("line").unwrap();
    let declare = || {
        let mut topics = Topics::builtin();
        topics
            .declare_probe(
                "/distance",
                "test.Distance",
                serde_json::json!({"type": "object"}),
                Period::Every(1.0),
                Probe {
                    read: |_, state| serde_json::json!({ "driven_m": state.distance_driven_m }),
                },
            )
            .unwrap();
        topics
    };
    let sink = std::io::Cursor::new(Vec::new());
    let mut recorder = Recorder::<_, Foxglove>::start_with(&world, declare(), sink, None).unwrap();
    let outcome = tracksim::run::run_with(&world, &mut recorder).unwrap();
    let (sink, counts) = recorder.finish(&outcome.trace, &outcome.report).unwrap();
    let bytes = sink.into_inner();
    let log = tracksim::record::read::read_from(std::io::Cursor::new(&bytes), bytes.len() as u64)
        .unwrap();
    // One a second, after the tick that ends each second: 1 … 32 s.
    let seconds = world.duration().floor() as u64;
    assert_eq!(counts["/distance"], seconds);
    let driven: Vec<f64> = log
        .on("/distance")
        .map(|m| {
            serde_json::from_slice::<serde_json::Value>(&m.data).unwrap()["driven_m"]
                .as_f64()
                .unwrap()
        })
        .collect();
    assert!(driven.windows(2).all(|w| w[1] >= w[0]), "{driven:?}");
    assert_eq!(
        *driven.last().unwrap(),
        outcome.trace.counters.distance_driven_m
    );
    let times: Vec<u64> = log.on("/distance").map(|m| m.log_time).collect();
    assert_eq!(times[0], 1_000_000_000);
    // A probe needs a period the recorder can keep.
    let mut topics = Topics::builtin();
    let e = topics.declare_probe(
        "/x",
        "X",
        serde_json::json!({}),
        Period::AsTheyHappen,
        Probe {
            read: |_, _| serde_json::Value::Null,
        },
    );
    assert!(e.is_err());
}
