//! The paper's law in Python (`examples/controllers/scaglia2010.py`, a port of
//! `control/lic.rs`'s forms, step 5 included), in the loop over protocol v1, against the
//! built-in `scaglia2010`: on the circle (kinematic and physics, Vref 0.1 … 0.8) and the
//! lab (physics, seeds 0–3, avoider on), every RunReport figure equal within 1e-9
//! relative or 1e-12 absolute, and the kinematic circle's `/control` V and W within 1e-12
//! at every step. Then `check` and `sweep` with both as axes.

mod common;

use common::{assert_exit, scratch};
use std::path::{Path, PathBuf};
use std::process::Command;

fn port() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/controllers/scaglia2010.py")
}

fn controller_flag(name: &str) -> String {
    format!("{name}=python3 {}", port().display())
}

/// `tracksim run WORLD ARGS --json --out LOG`: the report.
fn report(world: &str, args: &[&str], log: &Path) -> serde_json::Value {
    let out = Command::new(env!("CARGO_BIN_EXE_tracksim"))
        .args(["run", world])
        .args(args)
        .args(["--json", "--out"])
        .arg(log)
        .output()
        .unwrap();
    assert!(
        matches!(out.status.code(), Some(0 | 1)),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// Every figure of two reports equal within 1e-9 relative or 1e-12 absolute; every other
/// value equal. What differs by nature is left out: the tracker's name, the wall time,
/// the log's path and the controller's reply times.
fn assert_same_figures(what: &str, path: &str, a: &serde_json::Value, b: &serde_json::Value) {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            for key in x.keys().chain(y.keys()) {
                if path.is_empty()
                    && ["tracker", "wall_time_s", "log", "controller"].contains(&key.as_str())
                {
                    continue;
                }
                let (u, v) = (&x.get(key), &y.get(key));
                match (u, v) {
                    (Some(u), Some(v)) => assert_same_figures(what, &format!("{path}.{key}"), u, v),
                    _ => panic!("{what}: {path}.{key} is in one report only"),
                }
            }
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{what}: {path} lengths");
            for (i, (u, v)) in x.iter().zip(y).enumerate() {
                assert_same_figures(what, &format!("{path}[{i}]"), u, v);
            }
        }
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            let close = (x - y).abs() <= 1e-12 || (x - y).abs() <= 1e-9 * x.abs().max(y.abs());
            assert!(close, "{what}: {path} is {x} built in, {y} in Python");
        }
        _ => assert_eq!(a, b, "{what}: {path}"),
    }
}

#[test]
fn the_python_port_equals_the_built_in_on_the_circle_at_every_vref() {
    let dir = scratch("python-port", "circle");
    let flag = controller_flag("pyscaglia");
    for plant in ["kinematic", "physics"] {
        for tenths in 1..=8 {
            let vref = format!("{:.1}", f64::from(tenths) / 10.0);
            let common = ["--plant", plant, "--vref", vref.as_str()];
            let (log_a, log_b) = (
                dir.join(format!("{plant}-{vref}-builtin.mcap")),
                dir.join(format!("{plant}-{vref}-python.mcap")),
            );
            let a = report(
                "circle",
                &[&common[..], &["--tracker", "scaglia2010"]].concat(),
                &log_a,
            );
            let b = report(
                "circle",
                &[
                    &common[..],
                    &["--tracker", "pyscaglia", "--controller", &flag],
                ]
                .concat(),
                &log_b,
            );
            let what = format!("circle {plant} Vref {vref}");
            assert_eq!(b["tracker"], "pyscaglia");
            assert!(
                b["controller"]["steps"].as_u64().unwrap() > 100,
                "{what}: {b}"
            );
            assert_same_figures(&what, "", &a, &b);
            if plant == "kinematic" {
                let (x, y) = (
                    tracksim::replay::load(&log_a).unwrap(),
                    tracksim::replay::load(&log_b).unwrap(),
                );
                let (x, y) = (&x.outcome.trace.samples, &y.outcome.trace.samples);
                assert_eq!(x.len(), y.len(), "{what}: /control samples");
                for (s, t) in x.iter().zip(y) {
                    assert!((s.out.v - t.out.v).abs() <= 1e-12, "{what}: V at {} s", s.t);
                    assert!((s.out.w - t.out.w).abs() <= 1e-12, "{what}: W at {} s", s.t);
                    assert_eq!(t.out.diagnostics.tracker.as_str(), "pyscaglia");
                    assert_eq!(
                        s.out.diagnostics.values.len(),
                        t.out.diagnostics.values.len()
                    );
                }
            }
        }
    }
}

#[test]
fn the_python_port_equals_the_built_in_in_the_lab_with_the_avoider() {
    let lab = tracksim::world::load("lab").unwrap();
    assert!(
        lab.avoid().is_some() && lab.laser().is_some(),
        "the lab avoids by its laser"
    );
    let dir = scratch("python-port", "lab");
    let flag = controller_flag("external");
    for seed in 0..4 {
        let seed = seed.to_string();
        let common = ["--plant", "physics", "--seed", seed.as_str()];
        let a = report("lab", &common, &dir.join(format!("{seed}-a.mcap")));
        let b = report(
            "lab",
            &[
                &common[..],
                &["--tracker", "external", "--controller", &flag],
            ]
            .concat(),
            &dir.join(format!("{seed}-b.mcap")),
        );
        assert_eq!(a["status"], "pass", "the lab passes at seed {seed}");
        assert_same_figures(&format!("lab seed {seed}"), "", &a, &b);
    }
}

#[test]
fn check_and_sweep_take_a_controller_as_a_tracker_axis() {
    let dir = scratch("python-port", "check-sweep");
    let flag = controller_flag("pyscaglia");
    let junit = dir.join("junit.xml");
    let out = Command::new(env!("CARGO_BIN_EXE_tracksim"))
        .args(["check", "line", "circle", "--controller", &flag])
        .args(["--tracker", "scaglia2010,pyscaglia", "--junit"])
        .arg(&junit)
        .output()
        .unwrap();
    assert_exit(&out, 0);
    let xml = std::fs::read_to_string(&junit).unwrap();
    for world in ["line", "circle"] {
        for tracker in ["scaglia2010", "pyscaglia"] {
            let case = format!("tracker {tracker}\" classname=\"tracksim.{world}\"");
            assert!(xml.contains(&case), "no case {world} {tracker} in\n{xml}");
        }
    }
    assert!(
        !xml.contains("<failure") && !xml.contains("<error"),
        "{xml}"
    );

    let sweep = dir.join("sweep");
    let out = Command::new(env!("CARGO_BIN_EXE_tracksim"))
        .args([
            "sweep",
            "circle",
            "--plant",
            "kinematic",
            "--vref",
            "0.2,0.5",
        ])
        .args([
            "--to",
            "0.1",
            "--controller",
            &flag,
            "--tracker",
            "scaglia2010,pyscaglia",
        ])
        .arg("--out")
        .arg(&sweep)
        .output()
        .unwrap();
    assert_exit(&out, 0);
    let csv = std::fs::read_to_string(sweep.join("table.csv")).unwrap();
    let mut reader = csv::Reader::from_reader(csv.as_bytes());
    let header = reader.headers().unwrap().clone();
    let column = |name: &str| header.iter().position(|h| h == name);
    let tracker = column("tracker").expect("a tracker column");
    let rows: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
    let of = |name: &str| -> Vec<&csv::StringRecord> {
        rows.iter().filter(|r| &r[tracker] == name).collect()
    };
    let (built_in, python) = (of("scaglia2010"), of("pyscaglia"));
    assert_eq!(built_in.len(), 2, "{csv}");
    assert_eq!(python.len(), 2, "{csv}");
    for (a, b) in built_in.iter().zip(&python) {
        for (i, name) in header.iter().enumerate() {
            if i != tracker {
                assert_eq!(a[i], b[i], "column {name} differs:\n{csv}");
            }
        }
    }
}

#[test]
fn check_exits_1_on_a_failure_before_3_on_a_controller_fault() {
    let dir = scratch("python-port", "precedence");
    let crash = dir.join("crash.py");
    std::fs::write(&crash, "import sys\nsys.exit(1)\n").unwrap();
    let crash = format!("crash=python3 {}", crash.display());
    let junit = dir.join("junit.xml");
    // closed_room fails its criteria by design; line passes.
    let run = |worlds: &[&str], trackers: &str| {
        Command::new(env!("CARGO_BIN_EXE_tracksim"))
            .arg("check")
            .args(worlds)
            .args(["--controller", &crash, "--tracker", trackers, "--junit"])
            .arg(&junit)
            .output()
            .unwrap()
    };
    let out = run(&["line"], "scaglia2010,crash");
    assert_exit(&out, 3);
    let xml = std::fs::read_to_string(&junit).unwrap();
    assert!(
        xml.contains("<error") && xml.contains("type=\"controller\""),
        "{xml}"
    );
    assert!(!xml.contains("<failure"), "{xml}");
    let out = run(&["line", "closed_room"], "scaglia2010,crash");
    assert_exit(&out, 1);
}

#[test]
fn a_sweep_point_whose_controller_faults_is_an_error_run_again_on_resume() {
    let dir = scratch("python-port", "sweep-fault");
    let crash = dir.join("crash.py");
    std::fs::write(&crash, "import sys\nsys.exit(1)\n").unwrap();
    let flag = format!("crash=python3 {}", crash.display());
    let out_dir = dir.join("sweep");
    let sweep = || {
        Command::new(env!("CARGO_BIN_EXE_tracksim"))
            .args([
                "sweep",
                "line",
                "--plant",
                "kinematic",
                "--vref",
                "0.2",
                "--to",
                "0.1",
            ])
            .args([
                "--controller",
                &flag,
                "--tracker",
                "scaglia2010,crash",
                "--out",
            ])
            .arg(&out_dir)
            .output()
            .unwrap()
    };
    let out = sweep();
    assert_exit(&out, 3);
    let points: Vec<serde_json::Value> = std::fs::read_dir(out_dir.join("points"))
        .unwrap()
        .map(|e| serde_json::from_slice(&std::fs::read(e.unwrap().path()).unwrap()).unwrap())
        .collect();
    let status_of = |tracker: &str| {
        points
            .iter()
            .find(|p| p["point"]["tracker"] == tracker)
            .map(|p| p["status"].as_str().unwrap().to_string())
            .unwrap()
    };
    assert_eq!(status_of("scaglia2010"), "done");
    assert_eq!(status_of("crash"), "error");
    // Resumed, the faulted point is run again (and faults again); the done one is not.
    let out = sweep();
    assert_exit(&out, 3);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("1 controller faults, 1 already done"), "{err}");
}
