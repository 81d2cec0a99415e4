//! The ROS 2 profile: logs that `ros2 bag` plays, checked with a decoder that shares no
//! code with the writer (`common::ros2msg`, written from the CDR spec and the .msg syntax).

mod common;

use common::ros2msg::{self, f, s, Value};
use common::{assert_exit, scratch, tracksim};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use tracksim::record::export::export_ros2;
use tracksim::record::foxglove::Foxglove;
use tracksim::record::read::{read_from, read_log, LogContents};
use tracksim::record::ros2::Ros2;
use tracksim::record::sink::LogWrite;
use tracksim::record::topic::{Period, Topics};
use tracksim::record::{Profile, Recorder};
use tracksim::sim::{Observer, Sample, SimState};

fn dir(name: &str) -> PathBuf {
    scratch("ros2", name)
}

/// `tracksim run WORLD --plant PLANT --out OUT [extra]`, which must pass.
fn record(world: &str, plant: &str, out: &Path, extra: &[&str]) -> LogContents {
    let mut args = vec![
        "run",
        world,
        "--plant",
        plant,
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    assert_exit(&tracksim(&args), 0);
    let contents = read_log(out).unwrap();
    assert!(contents.damage.is_empty(), "{:?}", contents.damage);
    contents
}

/// Every message of every channel decoded against the schema stored with it, exactly:
/// every byte consumed, padding zero. Returns the decoded messages per topic, with their
/// log times.
fn decode_all(contents: &LogContents) -> BTreeMap<String, Vec<(u64, Value)>> {
    let mut parsed = BTreeMap::new();
    for (id, channel) in &contents.channels {
        let schema = &contents.schemas[&channel.schema_id];
        // rosbag2 opens a file only if every channel is CDR (sequential_reader.cpp), and
        // plays a topic only with its QoS.
        assert_eq!(channel.message_encoding, "cdr", "{}", channel.topic);
        assert_eq!(schema.encoding, "ros2msg", "{}", channel.topic);
        assert!(channel.metadata.contains_key("offered_qos_profiles"));
        let text = std::str::from_utf8(&schema.data).unwrap();
        let decoder = ros2msg::parse(&schema.name, text)
            .unwrap_or_else(|e| panic!("{}: {} does not parse: {e}", channel.topic, schema.name));
        parsed.insert(*id, decoder);
    }
    let mut out: BTreeMap<String, Vec<(u64, Value)>> = BTreeMap::new();
    for m in &contents.messages {
        let topic = contents.topic(m.channel_id).unwrap();
        let decoded = parsed[&m.channel_id]
            .decode(&m.data)
            .unwrap_or_else(|e| panic!("{topic} at {} ns: {e}", m.log_time));
        assert!(decoded.exact(), "{topic} at {} ns: {decoded:?}", m.log_time);
        out.entry(topic.to_string())
            .or_default()
            .push((m.log_time, decoded.value));
    }
    out
}

/// A header's stamp in ns.
fn stamp(v: &Value, path: &str) -> u64 {
    let sec = f(v, &format!("{path}.sec")) as u64;
    let nanosec = f(v, &format!("{path}.nanosec")) as u64;
    sec * 1_000_000_000 + nanosec
}

#[test]
fn a_lab_log_in_the_ros2_profile_decodes_every_message_against_its_schema() {
    let d = dir("lab");
    let log = d.join("lab.mcap");
    let contents = record("lab", "physics", &log, &["--profile", "ros2"]);
    assert_eq!(contents.profile, "ros2");
    let topics = decode_all(&contents);
    let count = |t: &str| topics.get(t).map_or(0, Vec::len);
    let counts: BTreeMap<&str, usize> = topics.keys().map(|t| (t.as_str(), count(t))).collect();
    eprintln!("messages per topic: {counts:?}");
    for channel in tracksim::record::topic::Topics::builtin().ros2() {
        assert!(count(channel.name()) > 0, "{} is empty", channel.name());
    }
    // One of each per control sample; the clock every 10 ms from 0 to 50 s.
    let samples = count("/control");
    assert_eq!(samples, 501);
    for t in ["/tf", "/odom", "/ground_truth", "/cmd_vel", "/scan"] {
        assert_eq!(count(t), samples, "{t}");
    }
    assert_eq!(count("/clock"), 5001);

    // Stamps are the log times (simulated time), and the clock steps by 10 ms.
    for (t, m) in &topics["/odom"] {
        assert_eq!(stamp(m, "header.stamp"), *t);
    }
    let clock: Vec<u64> = topics["/clock"]
        .iter()
        .map(|(_, m)| stamp(m, "clock"))
        .collect();
    assert!(clock.windows(2).all(|w| w[1] - w[0] == 10_000_000));

    // REP-105: map → odom → base_link each sample, base_link → laser once, latched.
    for (_, m) in &topics["/tf"] {
        let frames: Vec<(&str, &str)> = (0..2)
            .map(|i| {
                (
                    s(m, &format!("transforms[{i}].header.frame_id")),
                    s(m, &format!("transforms[{i}].child_frame_id")),
                )
            })
            .collect();
        assert_eq!(frames, [("map", "odom"), ("odom", "base_link")]);
    }
    let (_, tf_static) = &topics["/tf_static"][0];
    assert_eq!(s(tf_static, "transforms[0].header.frame_id"), "base_link");
    assert_eq!(s(tf_static, "transforms[0].child_frame_id"), "laser");
    assert!((f(tf_static, "transforms[0].transform.translation.x") - 0.13).abs() < 1e-12);
    let qos = |topic: &str| {
        let c = contents
            .channels
            .values()
            .find(|c| c.topic == topic)
            .unwrap();
        c.metadata["offered_qos_profiles"].clone()
    };
    assert!(
        qos("/tf_static").contains("durability: 1"),
        "transient local"
    );
    assert!(qos("/tf").contains("durability: 2"), "volatile");

    // map → odom ∘ odom → base_link is the truth, as /ground_truth has it.
    let truth = &topics["/ground_truth"];
    for (k, (_, m)) in topics["/tf"].iter().enumerate() {
        let yaw = |p: &str| 2.0 * f(m, &format!("{p}.z")).atan2(f(m, &format!("{p}.w")));
        let (a, b) = ("transforms[0].transform", "transforms[1].transform");
        let th = yaw(&format!("{a}.rotation"));
        let (bx, by) = (
            f(m, &format!("{b}.translation.x")),
            f(m, &format!("{b}.translation.y")),
        );
        let x = f(m, &format!("{a}.translation.x")) + th.cos() * bx - th.sin() * by;
        let y = f(m, &format!("{a}.translation.y")) + th.sin() * bx + th.cos() * by;
        let g = &truth[k].1;
        assert!((x - f(g, "pose.pose.position.x")).abs() < 1e-9);
        assert!((y - f(g, "pose.pose.position.y")).abs() < 1e-9);
        assert_eq!(s(g, "header.frame_id"), "map");
        assert_eq!(s(g, "child_frame_id"), "base_link");
    }
    let (_, odom) = &topics["/odom"][0];
    assert_eq!(s(odom, "header.frame_id"), "odom");
    assert_eq!(s(odom, "child_frame_id"), "base_link");

    // REP-117: no return is +inf, and no range equals range_max.
    let mut no_return = 0;
    for (_, scan) in &topics["/scan"] {
        assert_eq!(s(scan, "header.frame_id"), "laser");
        assert_eq!(f(scan, "range_min"), 0.0);
        let max = f(scan, "range_max");
        assert_eq!(max, 8.0);
        let ranges = scan.get("ranges").and_then(Value::f64s).unwrap();
        assert_eq!(ranges.len(), 181);
        for r in ranges {
            assert!(r != max && !r.is_nan() && r >= 0.0, "range {r}");
            no_return += usize::from(r == f64::INFINITY);
        }
    }
    assert!(no_return > 1000, "the lab's open side has no returns");

    // The plan starts where the reference starts and ends where it ends.
    let (_, plan) = &topics["/plan"][0];
    let poses = plan.get("poses").and_then(Value::as_array).unwrap();
    let (first, last) = (&poses[0], poses.last().unwrap());
    assert_eq!(
        (f(first, "pose.position.x"), f(first, "pose.position.y")),
        (-2.0, -5.0)
    );
    assert!((f(last, "pose.position.x") - 4.75).abs() < 0.01);
    assert!((f(last, "pose.position.y") - 3.25).abs() < 0.01);

    // The obstacle map: occupied 100, the rest unknown, sized as its header says.
    let (_, map) = topics["/map"].last().unwrap();
    let cells = map.get("data").and_then(Value::i64s).unwrap();
    let (w, h) = (f(map, "info.width"), f(map, "info.height"));
    assert_eq!(cells.len(), (w * h) as usize);
    assert!(cells.iter().all(|&c| c == 100 || c == -1));
    assert!(cells.contains(&100));

    // The verdicts on /rosout; the telemetry is JSON that its channel's schema accepts.
    let verdicts = topics["/rosout"]
        .iter()
        .filter(|(_, m)| s(m, "msg").starts_with("criterion"))
        .count();
    assert_eq!(verdicts, 3);
    for topic in ["/control", "/wheels", "/run/summary"] {
        let channel = contents
            .channels
            .values()
            .find(|c| c.topic == topic)
            .unwrap();
        let schema: serde_json::Value =
            serde_json::from_str(&channel.metadata["json_schema"]).unwrap();
        let validator = jsonschema::validator_for(&schema).unwrap();
        for (_, m) in &topics[topic] {
            let json: serde_json::Value = serde_json::from_str(s(m, "data")).unwrap();
            assert!(validator.is_valid(&json), "{topic}");
        }
    }
}

/// `tracksim replay FROM --export-ros2 TO`.
fn export(from: &Path, to: &Path) -> std::process::Output {
    tracksim(&[
        "replay",
        from.to_str().unwrap(),
        "--export-ros2",
        to.to_str().unwrap(),
    ])
}

/// Per topic, its messages' (log time, payload), in order.
fn streams(contents: &LogContents) -> BTreeMap<String, Vec<(u64, Vec<u8>)>> {
    let mut out: BTreeMap<String, Vec<_>> = BTreeMap::new();
    for m in &contents.messages {
        out.entry(contents.topic(m.channel_id).unwrap().to_string())
            .or_default()
            .push((m.log_time, m.data.clone()));
    }
    out
}

#[test]
fn an_exported_log_equals_the_run_recorded_in_the_ros2_profile() {
    let d = dir("export");
    let (foxglove, live, exported) = (d.join("f.mcap"), d.join("r.mcap"), d.join("e.mcap"));
    record("lab", "kinematic", &foxglove, &[]);
    let live = record("lab", "kinematic", &live, &["--profile", "ros2"]);
    let out = export(&foxglove, &exported);
    assert_exit(&out, 0);
    let exported = read_log(&exported).unwrap();
    assert!(exported.damage.is_empty());
    assert_eq!(exported.profile, "ros2");
    // Every topic's messages byte for byte, and every channel with the same schema.
    assert_eq!(streams(&exported), streams(&live));
    // (topic, schema name, channel metadata, schema text) of every channel.
    let channels = |c: &LogContents| {
        let mut all: Vec<_> = c
            .channels
            .values()
            .map(|ch| {
                let schema = &c.schemas[&ch.schema_id];
                let data = schema.data.clone();
                (
                    ch.topic.clone(),
                    schema.name.clone(),
                    ch.metadata.clone(),
                    data,
                )
            })
            .collect();
        all.sort();
        all
    };
    assert_eq!(channels(&exported), channels(&live));
    assert_eq!(exported.metadata, live.metadata);
    decode_all(&exported);
    // And it verifies against a re-run, topic by topic.
    let e = d.join("e.mcap");
    assert_exit(&tracksim(&["replay", e.to_str().unwrap(), "--verify"]), 0);
}

#[test]
fn a_ros2_log_replays_to_the_same_report_and_verifies() {
    let d = dir("replay");
    let (foxglove, ros2) = (d.join("f.mcap"), d.join("r.mcap"));
    record("corridor", "physics", &foxglove, &[]);
    record("corridor", "physics", &ros2, &["--profile", "ros2"]);
    let report = |log: &Path| {
        let out = tracksim(&["replay", log.to_str().unwrap(), "--json"]);
        assert_exit(&out, 0);
        let mut v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        v.as_object_mut().unwrap().remove("log");
        v
    };
    assert_eq!(report(&foxglove), report(&ros2));
    let out = tracksim(&["replay", ros2.to_str().unwrap(), "--verify"]);
    assert_exit(&out, 0);
    assert!(String::from_utf8_lossy(&out.stdout).contains("identical to a re-run"));
    // Its CSV has the samples, unwrapped from their std_msgs/String.
    let csv = d.join("csv");
    assert_exit(
        &tracksim(&[
            "replay",
            ros2.to_str().unwrap(),
            "--csv",
            csv.to_str().unwrap(),
        ]),
        0,
    );
    let control = std::fs::read_to_string(csv.join("control.csv")).unwrap();
    assert!(control.lines().count() > 100);
}

#[test]
fn export_refuses_a_ros2_log_and_its_own_input() {
    let d = dir("refuse");
    let ros2 = d.join("r.mcap");
    record("circle", "kinematic", &ros2, &["--profile", "ros2"]);
    let r = ros2.to_str().unwrap();
    let out = tracksim(&[
        "replay",
        r,
        "--export-ros2",
        d.join("x.mcap").to_str().unwrap(),
    ]);
    assert_exit(&out, 2);
    assert!(String::from_utf8_lossy(&out.stderr).contains("already a ros2-profile log"));
    assert!(!d.join("x.mcap").exists() && !d.join("x.mcap.part").exists());
    let foxglove = d.join("f.mcap");
    record("circle", "kinematic", &foxglove, &[]);
    let before = std::fs::read(&foxglove).unwrap();
    let f = foxglove.to_str().unwrap();
    assert_exit(&tracksim(&["replay", f, "--export-ros2", f]), 2);
    assert_eq!(
        std::fs::read(&foxglove).unwrap(),
        before,
        "the input is untouched"
    );
    let out = tracksim(&["run", "circle", "--profile", "ros1", "--no-log"]);
    assert_exit(&out, 2);
}

#[test]
fn a_sweep_keeps_ros2_logs_when_asked() {
    let d = dir("sweep");
    sweep_with_logs("circle", &d, &["--profile", "ros2"]);
    let logs = mcap_files(&d.join("logs"));
    assert_eq!(logs.len(), 1);
    let contents = read_log(&logs[0]).unwrap();
    assert_eq!(contents.profile, "ros2");
    decode_all(&contents);
}

/// `tracksim sweep WORLD --out OUT` over one kinematic point with `--logs` and `extra`,
/// which must finish.
fn sweep_with_logs(world: &str, out: &Path, extra: &[&str]) {
    let mut args = vec![
        "sweep",
        world,
        "--out",
        out.to_str().unwrap(),
        "--vref",
        "0.3",
        "--to",
        "0.1",
        "--plant",
        "kinematic",
        "--logs",
    ];
    args.extend_from_slice(extra);
    assert_exit(&tracksim(&args), 0);
}

/// The `.mcap` files in `dir`.
fn mcap_files(dir: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "mcap"))
        .collect()
}

/// A copy of the Foxglove log at `from`, as `to`, with `alter` applied to its messages.
fn altered(from: &Path, to: &Path, alter: impl Fn(&mut LogContents)) {
    let mut contents = read_log(from).unwrap();
    alter(&mut contents);
    tracksim::record::read::recover(&contents, to).unwrap();
}

#[test]
fn export_refuses_damaged_or_altered_logs_and_leaves_nothing_behind() {
    let d = dir("altered");
    let good = d.join("good.mcap");
    record("lab", "physics", &good, &[]);
    // (name, topic, alteration of that topic's first message)
    let cases = [
        ("wheels", "/wheels", "not JSON"),
        ("far_future", "/events", "at 2^62 ns"),
        ("scan", "/scan", "cut to 7 bytes"),
    ];
    for (name, topic, how) in cases {
        let bad = d.join(format!("{name}.mcap"));
        altered(&good, &bad, |c| {
            let k = (0..c.messages.len())
                .find(|&k| c.topic(c.messages[k].channel_id) == Some(topic))
                .unwrap();
            let m = &mut c.messages[k];
            match name {
                "wheels" => m.data = vec![0xff],
                "far_future" => m.log_time = 1 << 62,
                _ => m.data.truncate(7),
            }
        });
        let out_path = d.join(format!("{name}-ros2.mcap"));
        let started = Instant::now();
        let out = export(&bad, &out_path);
        let what = format!("{topic} {how}");
        assert_exit(&out, 2);
        assert!(started.elapsed() < Duration::from_secs(30), "{what}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked"), "{what}: {err}");
        let part = out_path.with_extension("mcap.part");
        assert!(!out_path.exists() && !part.exists(), "{what} left a file");
    }
    // A truncated log is refused too (recover it first), and so is an existing OUT.
    let bytes = std::fs::read(&good).unwrap();
    let cut = d.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let out_path = d.join("cut-ros2.mcap");
    let out = export(&cut, &out_path);
    assert_exit(&out, 2);
    assert!(String::from_utf8_lossy(&out.stderr).contains("--recover OUT"));
    assert!(!out_path.exists());
    let other = d.join("other.mcap");
    std::fs::write(&other, b"a log of someone's").unwrap();
    let o = other.to_str().unwrap();
    let out = tracksim(&["replay", good.to_str().unwrap(), "--export-ros2", o]);
    assert_exit(&out, 2);
    assert_eq!(std::fs::read(&other).unwrap(), b"a log of someone's");
    let out = tracksim(&["replay", cut.to_str().unwrap(), "--recover", o]);
    assert_exit(&out, 2);
    assert_eq!(std::fs::read(&other).unwrap(), b"a log of someone's");
    let same = d.join("same.mcap");
    let sm = same.to_str().unwrap();
    let out = tracksim(&[
        "replay",
        cut.to_str().unwrap(),
        "--recover",
        sm,
        "--export-ros2",
        sm,
    ]);
    assert_exit(&out, 2);
    assert!(!same.exists());
}

/// A log holding a topic that tracksim does not declare, or one only the ROS 2 profile
/// has, is refused with the topic named, rather than exported without it.
#[test]
fn export_refuses_a_topic_it_does_not_declare_rather_than_drop_it() {
    let d = dir("undeclared");
    let good = d.join("good.mcap");
    record("lab", "kinematic", &good, &[]);
    for (name, topic) in [("extra", "/extra"), ("clock", "/clock")] {
        let bad = d.join(format!("{name}.mcap"));
        // A second event log under `topic`: foxglove.Log in protobuf, one message.
        altered(&good, &bad, |c| {
            let (&events, channel) = c
                .channels
                .iter()
                .find(|(_, ch)| ch.topic == "/events")
                .unwrap();
            let mut channel = channel.clone();
            channel.topic = topic.into();
            let id = c.channels.keys().max().unwrap() + 1;
            c.channels.insert(id, channel);
            let k = (0..c.messages.len())
                .find(|&k| c.messages[k].channel_id == events)
                .unwrap();
            let mut message = c.messages[k].clone();
            message.channel_id = id;
            c.messages.push(message);
        });
        assert_eq!(read_log(&bad).unwrap().counts()[topic], 1, "{topic}");
        let out_path = d.join(format!("{name}-ros2.mcap"));
        let out = export(&bad, &out_path);
        assert_exit(&out, 2);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(&format!("topic {topic} ")), "{topic}: {err}");
        let part = out_path.with_extension("mcap.part");
        assert!(!out_path.exists() && !part.exists(), "{topic} left a file");
    }
}

/// A JSON topic of a sensor's own, declared when the recorder starts.
const BUMPER: &str = "/sensors/bumper";

fn bumper_schema() -> serde_json::Value {
    serde_json::json!({
        "title": "Bumper",
        "type": "object",
        "properties": {"t": {"type": "number"}, "pressed": {"type": "boolean"}},
        "required": ["t", "pressed"]
    })
}

/// The recorder, and beside it a sensor that logs its [`BUMPER`] reading every sample.
struct WithBumper<W: LogWrite, P: Profile>(Recorder<W, P>);

impl<W: LogWrite, P: Profile> Observer for WithBumper<W, P> {
    fn on_sample(&mut self, s: &Sample, state: &SimState) {
        self.0.on_sample(s, state);
        let reading = serde_json::json!({"t": s.t, "pressed": s.t > 10.0});
        self.0.json(BUMPER, s.tick, &reading);
    }
    fn on_sample_complete(&mut self, s: &Sample) {
        self.0.on_sample_complete(s)
    }
    fn on_scan(&mut self, scan: &tracksim::sensors::laser::Scan, state: &SimState) {
        self.0.on_scan(scan, state)
    }
    fn on_tick(&mut self, tick: u64, state: &SimState) {
        self.0.on_tick(tick, state)
    }
    fn on_end(&mut self, state: &SimState) {
        self.0.on_end(state)
    }
    fn should_stop(&self) -> bool {
        self.0.should_stop()
    }
}

/// `world` recorded in profile `P` with the bumper's topic, in memory.
fn record_with_bumper<P: Profile>(world: &tracksim::world::World) -> LogContents {
    let mut topics = Topics::builtin();
    topics
        .declare_json(BUMPER, "Bumper", bumper_schema(), Period::EveryTo)
        .unwrap();
    let sink = std::io::Cursor::new(Vec::new());
    let recorder = Recorder::<_, P>::start_with(world, topics, sink, None).unwrap();
    let mut observer = WithBumper(recorder);
    let outcome = tracksim::run::run_with(world, &mut observer).unwrap();
    let (sink, counts) = observer.0.finish(&outcome.trace, &outcome.report).unwrap();
    assert_eq!(counts[BUMPER], outcome.trace.samples.len() as u64);
    let bytes = sink.into_inner();
    read_from(std::io::Cursor::new(&bytes), bytes.len() as u64).unwrap()
}

/// A JSON topic declared at run time goes out as the built-in telemetry does: `json` with
/// its JSON Schema in the Foxglove profile, a std_msgs/msg/String with the schema in its
/// channel's metadata in the ROS 2 profile; and an export passes it through, equal to
/// the ROS 2 recording's.
#[test]
fn a_json_topic_declared_at_run_time_is_logged_in_both_profiles_and_exported() {
    let world = tracksim::world::load("line").unwrap();
    let foxglove = record_with_bumper::<Foxglove>(&world);
    let ros2 = record_with_bumper::<Ros2>(&world);
    let channel = |c: &LogContents| {
        let ch = c.channels.values().find(|ch| ch.topic == BUMPER).unwrap();
        (ch.clone(), c.schemas[&ch.schema_id].clone())
    };
    let (ch, schema) = channel(&foxglove);
    assert_eq!(
        (ch.message_encoding.as_str(), schema.encoding.as_str()),
        ("json", "jsonschema")
    );
    assert_eq!(schema.name, "Bumper");
    let logged: serde_json::Value = serde_json::from_slice(&schema.data).unwrap();
    assert_eq!(logged, bumper_schema());
    let first: serde_json::Value =
        serde_json::from_slice(&foxglove.on(BUMPER).next().unwrap().data).unwrap();
    assert_eq!(first, serde_json::json!({"t": 0.0, "pressed": false}));

    let (ch, schema) = channel(&ros2);
    assert_eq!(schema.name, "std_msgs/msg/String");
    let in_metadata: serde_json::Value = serde_json::from_str(&ch.metadata["json_schema"]).unwrap();
    assert_eq!(in_metadata, bumper_schema());
    let decoded = decode_all(&ros2);
    assert_eq!(decoded[BUMPER].len(), foxglove.on(BUMPER).count());

    let memory = std::io::Cursor::new(Vec::new());
    let (memory, _) = export_ros2(&foxglove, &world, memory).unwrap();
    let bytes = memory.into_inner();
    let exported = read_from(std::io::Cursor::new(&bytes), bytes.len() as u64).unwrap();
    assert_eq!(streams(&exported), streams(&ros2));
    assert_eq!(channel(&exported), channel(&ros2));
}

#[test]
fn a_sweep_resumed_in_another_profile_records_its_logs_again() {
    let d = dir("resume");
    sweep_with_logs("line", &d, &[]);
    sweep_with_logs("line", &d, &["--profile", "ros2"]);
    let logs = mcap_files(&d.join("logs"));
    assert_eq!(logs.len(), 1);
    assert_eq!(read_log(&logs[0]).unwrap().profile, "ros2");
}
