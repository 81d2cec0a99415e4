//! An external controller in the loop (protocol v1), through the real binary: a world's
//! program runs only when the command line allows it; each of a controller's faults ends
//! the run with exit 3, a message naming the step and what was received, a log that the
//! official Python `mcap` reader opens with its CRCs checked, and no process left behind
//! (looked for in /proc by a marker in its command line).

mod common;

use common::{assert_exit, scratch};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const CONTROLLER_FAULT: i32 = 3;

/// The processes whose command line holds `marker`: what a test's controller leaves.
fn processes_with(marker: &str) -> Vec<String> {
    let mut found = Vec::new();
    for entry in std::fs::read_dir("/proc").unwrap().flatten() {
        if !entry
            .file_name()
            .to_string_lossy()
            .bytes()
            .all(|b| b.is_ascii_digit())
        {
            continue;
        }
        let Ok(cmdline) = std::fs::read(entry.path().join("cmdline")) else {
            continue;
        };
        // tracksim itself has the marker in its --controller argument: not a child.
        let argv0 = cmdline.split(|&b| b == 0).next().unwrap_or_default();
        if argv0 == env!("CARGO_BIN_EXE_tracksim").as_bytes() {
            continue;
        }
        let cmdline = String::from_utf8_lossy(&cmdline).replace('\0', " ");
        if cmdline.contains(marker) {
            found.push(format!(
                "{}: {cmdline}",
                entry.file_name().to_string_lossy()
            ));
        }
    }
    found
}

/// No process of `marker` is left; a just-killed one gets a moment to be reaped.
fn assert_none_left(marker: &str) {
    for _ in 0..100 {
        if processes_with(marker).is_empty() {
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    panic!("left running: {:?}", processes_with(marker));
}

/// The official Python reader opens `log` with CRCs checked: its message count.
fn python_mcap_count(log: &Path) -> usize {
    let script = "import sys\nfrom mcap.reader import make_reader\n\
                  r = make_reader(open(sys.argv[1], 'rb'), validate_crcs=True)\n\
                  print(sum(1 for _ in r.iter_messages()))\n";
    let out = Command::new("python3")
        .args(["-c", script])
        .arg(log)
        .output()
        .expect("python3 runs (with the mcap package: pip install mcap)");
    assert!(
        out.status.success(),
        "the Python mcap reader refused {}: {}",
        log.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).trim().parse().unwrap()
}

/// A Python controller of the paper's straight line that misbehaves at step `at` as
/// `fault` says (a Python statement), after writing a line to stderr.
fn faulty_controller(dir: &Path, fault: &str, at: u32) -> PathBuf {
    let path = dir.join("faulty.py");
    let script = format!(
        "import json, sys, time\n\
         for line in sys.stdin:\n\
         \x20   msg = json.loads(line)\n\
         \x20   if msg['type'] == 'hello':\n\
         \x20       print(json.dumps({{'type': 'ready'}}), flush=True)\n\
         \x20   elif msg['type'] == 'step':\n\
         \x20       if msg['step'] == {at}:\n\
         \x20           print('about to misbehave at step', msg['step'], file=sys.stderr, flush=True)\n\
         \x20           {fault}\n\
         \x20       print(json.dumps({{'v': 0.2, 'w': 0.0}}), flush=True)\n\
         \x20   else:\n\
         \x20       break\n"
    );
    std::fs::write(&path, script).unwrap();
    path
}

fn run_with_controller(dir: &Path, command: &str, extra: &[&str]) -> Output {
    let mut args = vec![
        "run".to_string(),
        "line".into(),
        "--plant".into(),
        "kinematic".into(),
        "--controller".into(),
        command.into(),
        "--tracker".into(),
        "external".into(),
        "--out".into(),
        dir.join("run.mcap").display().to_string(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    Command::new(env!("CARGO_BIN_EXE_tracksim"))
        .args(&args)
        .current_dir(dir)
        .output()
        .unwrap()
}

/// Each fault: exit 3, the message's parts, a log the Python reader opens, no child left.
fn assert_fault(name: &str, fault: &str, wants: &[&str]) {
    let dir = scratch("external", name);
    let marker = format!("marker-{name}-{}", std::process::id());
    let script = faulty_controller(&dir, fault, 3);
    let command = format!("python3 {} {marker}", script.display());
    let out = run_with_controller(&dir, &command, &["--json"]);
    assert_exit(&out, CONTROLLER_FAULT);
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["status"], "error", "{report}");
    let message = report["controller_fault"].as_str().unwrap().to_string();
    for want in wants
        .iter()
        .chain(&["step 3", "about to misbehave at step 3"])
    {
        assert!(message.contains(want), "{name}: `{want}` not in: {message}");
    }
    let log = dir.join("run.mcap");
    assert!(
        python_mcap_count(&log) > 3,
        "the log holds the steps before the fault"
    );
    assert!(
        dir.join("run.stderr").is_file(),
        "its stderr is kept beside the log"
    );
    assert_none_left(&marker);
    assert_replays_as_the_fault(&log, &message);
}

/// The log of a faulted run replays as an error with the same message, and `--verify`
/// re-runs it to the same bytes without the controller.
fn assert_replays_as_the_fault(log: &Path, message: &str) {
    let out = common::tracksim(&["replay", log.to_str().unwrap(), "--json"]);
    assert_exit(&out, 0);
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["status"], "error");
    assert_eq!(report["controller_fault"], message);
    let out = common::tracksim(&["replay", log.to_str().unwrap(), "--verify"]);
    assert_exit(&out, 0);
}

#[test]
fn a_controller_that_exits_mid_run_is_its_fault() {
    assert_fault("exits", "sys.exit(7)", &["exited (exit status: 7)"]);
}

#[test]
fn a_reply_that_is_not_json_is_its_fault() {
    assert_fault(
        "not-json",
        "print('turning left now', flush=True); time.sleep(30)",
        &["not JSON", "received: turning left now"],
    );
}

#[test]
fn a_reply_without_v_or_w_is_its_fault() {
    assert_fault(
        "no-w",
        "print(json.dumps({'v': 0.2}), flush=True); time.sleep(30)",
        &["must have numbers v and w", "received: {\"v\": 0.2}"],
    );
}

#[test]
fn a_non_finite_reply_is_its_fault() {
    assert_fault(
        "nan",
        "print(json.dumps({'v': float('nan'), 'w': 0.0}), flush=True); time.sleep(30)",
        &["finite", "received: {\"v\": NaN"],
    );
    assert_fault(
        "huge",
        "print('{\"v\": 1e999, \"w\": 0}', flush=True); time.sleep(30)",
        &["finite", "1e999"],
    );
}

/// `tracksim run WORLD --allow-controller --out DIR/run.mcap`.
fn run_allowed(world: &Path, dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tracksim"))
        .arg("run")
        .arg(world)
        .args(["--allow-controller", "--out"])
        .arg(dir.join("run.mcap"))
        .output()
        .unwrap()
}

/// A world of the straight line whose tracker is the world's own controller,
/// `python3 SCRIPT MARKER`, with `reply_timeout_s`.
fn external_world(dir: &Path, name: &str, script: &Path, marker: &str, timeout_s: f64) -> PathBuf {
    let world = dir.join(format!("{name}.toml"));
    std::fs::write(
        &world,
        format!(
            "duration = 5.0\n[start]\nx = 0.0\ny = 0.0\ntheta = 0.0\n\
             [reference.line]\na = [0.0, 0.0]\nb = [1.0, 0.0]\nvref = 0.2\n\
             [tracker]\nkind = \"external\"\nkx = 0.9\nky = 0.9\nktheta = 0.9\nto = 0.1\n\
             [tracker.external]\ncommand = [\"python3\", \"{}\", \"{marker}\"]\n\
             reply_timeout_s = {timeout_s:?}\n",
            script.display()
        ),
    )
    .unwrap();
    world
}

#[test]
fn a_reply_too_late_is_its_fault() {
    let dir = scratch("external", "late");
    let marker = format!("marker-late-{}", std::process::id());
    let script = faulty_controller(&dir, "time.sleep(60)", 3);
    // The world's own controller, with a short timeout, allowed from the command line.
    let world = external_world(&dir, "late", &script, &marker, 0.3);
    let started = std::time::Instant::now();
    let out = run_allowed(&world, &dir);
    assert_exit(&out, CONTROLLER_FAULT);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("did not answer within reply_timeout_s = 0.3 s"),
        "{text}"
    );
    assert!(text.contains("step 3"), "{text}");
    assert!(
        started.elapsed().as_secs() < 30,
        "the controller was not waited for"
    );
    assert!(python_mcap_count(&dir.join("run.mcap")) > 3);
    assert_none_left(&marker);
}

#[test]
fn a_controller_that_cannot_start_is_its_fault() {
    let dir = scratch("external", "no-start");
    let out = run_with_controller(&dir, "/nonexistent/controller-xyz --k 2", &["--json"]);
    assert_exit(&out, CONTROLLER_FAULT);
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let message = report["controller_fault"].as_str().unwrap();
    assert!(
        message.contains("could not start `/nonexistent/controller-xyz --k 2`"),
        "{message}"
    );
    assert_eq!(report["steps"], 0);
    // The log holds the run's metadata and summary: it is finished and valid.
    python_mcap_count(&dir.join("run.mcap"));
    assert_replays_as_the_fault(&dir.join("run.mcap"), message);
}

/// A world whose controller, if it ever ran, would leave a file behind.
fn world_that_runs(dir: &Path, marker: &str) -> PathBuf {
    let script = dir.join("ran.py");
    std::fs::write(
        &script,
        "import sys, pathlib\npathlib.Path(sys.argv[1]).write_text('ran')\n",
    )
    .unwrap();
    let world = dir.join("runs.toml");
    std::fs::write(
        &world,
        format!(
            "duration = 2.0\n[start]\nx = 0.0\ny = 0.0\ntheta = 0.0\n\
             [reference.line]\na = [0.0, 0.0]\nb = [1.0, 0.0]\nvref = 0.2\n\
             [tracker]\nkind = \"scaglia2010\"\nkx = 0.9\nky = 0.9\nktheta = 0.9\nto = 0.1\n\
             [controllers.mine]\ncommand = [\"python3\", \"ran.py\", \"{marker}\"]\n"
        ),
    )
    .unwrap();
    world
}

#[test]
fn a_world_with_a_command_and_no_permission_starts_nothing() {
    let dir = scratch("external", "no-permission");
    let marker = dir.join("it-ran");
    let world = world_that_runs(&dir, marker.to_str().unwrap());
    for args in [
        vec!["run", world.to_str().unwrap(), "--no-log"],
        vec![
            "run",
            world.to_str().unwrap(),
            "--no-log",
            "--tracker",
            "mine",
        ],
        vec!["check", world.to_str().unwrap()],
        vec!["sweep", world.to_str().unwrap(), "--vref", "0.2", "--out"],
    ] {
        let mut args: Vec<String> = args.into_iter().map(String::from).collect();
        if args[0] == "sweep" {
            args.push(dir.join("sweep").display().to_string());
        }
        let out = Command::new(env!("CARGO_BIN_EXE_tracksim"))
            .args(&args)
            .current_dir(&dir)
            .output()
            .unwrap();
        assert_exit(&out, 2);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("controllers.mine.command"), "{err}");
        assert!(
            err.contains(&format!("`python3 ran.py {}`", marker.display())),
            "{err}"
        );
        assert!(err.contains("--allow-controller"), "{err}");
        assert!(!marker.exists(), "{args:?} started the controller");
    }
    // With permission, it runs (and, being no controller, faults at hello).
    let out = Command::new(env!("CARGO_BIN_EXE_tracksim"))
        .args([
            "run",
            world.to_str().unwrap(),
            "--no-log",
            "--tracker",
            "mine",
        ])
        .arg("--allow-controller")
        .current_dir(&dir)
        .output()
        .unwrap();
    assert_exit(&out, CONTROLLER_FAULT);
    assert!(marker.exists(), "allowed, it ran");
}

#[test]
fn replay_and_verify_never_start_the_controller_and_verify_plays_back_its_commands() {
    let dir = scratch("external", "replay");
    let port = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/controllers/scaglia2010.py");
    let out = run_with_controller(&dir, &format!("python3 {}", port.display()), &[]);
    assert_exit(&out, 0);
    let log = dir.join("run.mcap");
    // With no python3 on the PATH, a replay that started the controller could not.
    for verify in [false, true] {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_tracksim"));
        cmd.arg("replay")
            .arg(&log)
            .current_dir(&dir)
            .env("PATH", "/nonexistent");
        if verify {
            cmd.arg("--verify");
        }
        let out = cmd.output().unwrap();
        assert_exit(&out, 0);
        if verify {
            let text = String::from_utf8_lossy(&out.stdout);
            assert!(text.contains("every message identical"), "{text}");
        }
    }
}

#[test]
fn ctrl_c_and_a_killed_tracksim_leave_no_controller() {
    use std::time::Duration;
    let dir = scratch("external", "signals");
    for signal in [libc::SIGINT, libc::SIGKILL] {
        let marker = format!("marker-signal{signal}-{}", std::process::id());
        // A controller that answers slowly, so the run is under way when it is signalled.
        let script = faulty_controller(&dir, "pass", 1_000_000);
        std::fs::write(
            &script,
            std::fs::read_to_string(&script).unwrap().replace(
                "print(json.dumps({'v'",
                "time.sleep(0.05); print(json.dumps({'v'",
            ),
        )
        .unwrap();
        let mut child = Command::new(env!("CARGO_BIN_EXE_tracksim"))
            .args([
                "run",
                "line",
                "--plant",
                "kinematic",
                "--tracker",
                "external",
            ])
            .arg("--controller")
            .arg(format!("python3 {} {marker}", script.display()))
            .arg("--out")
            .arg(dir.join(format!("s{signal}.mcap")))
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let mut seen = false;
        for _ in 0..250 {
            if !processes_with(&marker).is_empty() {
                seen = true;
                break;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        assert!(seen, "the controller started");
        std::thread::sleep(Duration::from_millis(300));
        // SAFETY: kill(2) on our own child's pid.
        unsafe {
            libc::kill(child.id() as i32, signal);
        }
        let status = child.wait().unwrap();
        if signal == libc::SIGINT {
            assert_eq!(status.code(), Some(130));
            python_mcap_count(&dir.join(format!("s{signal}.mcap")));
        }
        assert_none_left(&marker);
    }
}

#[test]
fn a_changed_controller_file_is_a_changed_world() {
    use tracksim::control::ControllerSpec;
    let dir = scratch("external", "digest");
    let law = dir.join("law.py");
    std::fs::write(&law, "# version 1\n").unwrap();
    let world_of = || {
        let spec =
            ControllerSpec::from_command_line(&format!("python3 {}", law.display()), &dir).unwrap();
        tracksim::world::Loader::builtin()
            .with_controller("mine", spec)
            .unwrap()
            .load("line")
            .unwrap()
            .to_toml()
    };
    let before = world_of();
    assert!(
        before.contains("[controllers.mine]") && before.contains("digest"),
        "{before}"
    );
    assert_eq!(before, world_of(), "the same file, the same world");
    std::fs::write(&law, "# version 2\n").unwrap();
    assert_ne!(
        before,
        world_of(),
        "a sweep point's identity follows the file"
    );
}

#[test]
fn a_controller_that_asks_for_scans_gets_them_with_no_return_as_null() {
    let dir = scratch("external", "scans");
    let script = dir.join("scans.py");
    std::fs::write(
        &script,
        "import json, sys\n\
         scans = nulls = 0\n\
         for line in sys.stdin:\n\
         \x20   msg = json.loads(line)\n\
         \x20   if msg['type'] == 'hello':\n\
         \x20       assert msg['laser'] is not None\n\
         \x20       print(json.dumps({'type': 'ready'}), flush=True)\n\
         \x20   elif msg['type'] == 'step':\n\
         \x20       if 'scan' in msg:\n\
         \x20           scans += 1\n\
         \x20           nulls += sum(r is None for r in msg['scan']['ranges'])\n\
         \x20       print(json.dumps({'v': 0.0, 'w': 0.0}), flush=True)\n\
         \x20   else:\n\
         \x20       print('scans', scans, 'nulls', nulls, msg['status'], file=sys.stderr)\n\
         \x20       break\n",
    )
    .unwrap();
    let world = dir.join("scans.toml");
    let lab = tracksim::world::load("lab").unwrap().to_toml();
    let lab = lab.replace("kind = \"scaglia2010\"", "kind = \"external\"");
    std::fs::write(
        &world,
        format!(
            "{lab}\n[controllers.external]\ncommand = [\"python3\", \"scans.py\"]\nscan = true\n"
        ),
    )
    .unwrap();
    let out = run_allowed(&world, &dir);
    // Standing still, it fails the lab's goal.
    assert_exit(&out, 1);
    let stderr = std::fs::read_to_string(dir.join("run.stderr")).unwrap();
    let words: Vec<&str> = stderr.split_whitespace().collect();
    let scans: u64 = words[1].parse().unwrap();
    let nulls: u64 = words[3].parse().unwrap();
    // The lab's laser scans at 5 Hz, its tracker steps at 10 Hz, for 50 s.
    assert!(scans > 200, "{stderr}");
    assert!(
        nulls > 0,
        "a 30 m laser in the lab sees nothing through the door: {stderr}"
    );
    assert_eq!(
        words[4], "fail",
        "the controller is told the run failed its criteria"
    );
}

#[test]
fn a_controller_may_not_be_named_like_a_field_of_control() {
    // Every field of a /control sample is reserved, and nothing else is.
    let world = tracksim::world::load("lab").unwrap();
    let trace = tracksim::sim::simulate(&world).unwrap();
    let sample = serde_json::to_value(&trace.samples[0]).unwrap();
    let mut fields: Vec<&str> = sample
        .as_object()
        .unwrap()
        .keys()
        .map(String::as_str)
        .filter(|k| *k != "scaglia2010")
        .collect();
    fields.sort_unstable();
    let mut reserved = tracksim::control::SAMPLE_FIELDS.to_vec();
    reserved.sort_unstable();
    assert_eq!(fields, reserved);
    let dir = scratch("external", "reserved");
    for name in ["pose", "tick", "tracker", "v_out"] {
        let out = Command::new(env!("CARGO_BIN_EXE_tracksim"))
            .args(["run", "line", "--no-log", "--controller"])
            .arg(format!("{name}=python3 law.py"))
            .current_dir(&dir)
            .output()
            .unwrap();
        assert_exit(&out, 2);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("a field of /control"), "{err}");
    }
}

#[test]
fn ctrl_c_stops_a_wait_for_a_hung_controller_at_once() {
    let dir = scratch("external", "hung");
    let marker = format!("marker-hung-{}", std::process::id());
    let script = faulty_controller(&dir, "time.sleep(3600)", 2);
    let world = external_world(&dir, "hung", &script, &marker, 600.0);
    let mut child = Command::new(env!("CARGO_BIN_EXE_tracksim"))
        .args([
            "run",
            world.to_str().unwrap(),
            "--allow-controller",
            "--out",
        ])
        .arg(dir.join("run.mcap"))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Wait until it hangs: its stderr says so.
    let stderr = dir.join("run.stderr");
    for _ in 0..500 {
        if std::fs::read_to_string(&stderr).is_ok_and(|s| s.contains("misbehave")) {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let signalled = std::time::Instant::now();
    // SAFETY: kill(2) on our own child's pid.
    unsafe {
        libc::kill(child.id() as i32, libc::SIGINT);
    }
    let status = child.wait().unwrap();
    assert!(
        signalled.elapsed().as_secs() < 5,
        "Ctrl-C waited for the reply"
    );
    assert_eq!(
        status.code(),
        Some(130),
        "interrupted, not the controller's fault"
    );
    python_mcap_count(&dir.join("run.mcap"));
    assert_none_left(&marker);
}

#[test]
fn a_line_before_it_is_asked_for_is_its_fault() {
    assert_fault(
        "early",
        "print(json.dumps({'v': 0.2, 'w': 0.0}), flush=True); time.sleep(0.2)",
        &["wrote a line before it was asked for one"],
    );
}

#[test]
fn run_with_a_bare_controller_runs_it() {
    let port = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/controllers/scaglia2010.py");
    let out = common::tracksim(&[
        "run",
        "line",
        "--no-log",
        "--json",
        "--controller",
        &format!("python3 {}", port.display()),
    ]);
    assert_exit(&out, 0);
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["tracker"], "external");
    assert!(report["controller"]["steps"].as_u64().unwrap() > 0);
}
