//! `tracksim calibrate` and `sweep --logs` through the real binary.

mod common;

use common::{assert_exit, tracksim};
use std::path::PathBuf;
use tracksim::study::paper::TABLE_1;

fn scratch(name: &str) -> PathBuf {
    common::scratch("calibrate", name)
}

#[test]
fn calibrate_never_ends_worse_than_it_starts_and_writes_a_fragment_that_loads() {
    let dir = scratch("fit");
    let out = dir.join("dynamics.toml");
    let o = tracksim(&[
        "calibrate",
        "--fit",
        "coulomb_friction_nm",
        "--seeds",
        "1",
        "--iters",
        "3",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    // 0 if every Vref is within ±20 % of Table 1, 1 if not; never bad input.
    let code = o.status.code().unwrap();
    assert!(
        code == 0 || code == 1,
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let fitted: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let cost = fitted["cost"].as_f64().unwrap();
    assert!(cost <= fitted["start_cost"].as_f64().unwrap() + 1e-12);
    // The default 4-level grid over one parameter: 4 points before the simplex.
    assert_eq!(fitted["grid_points"].as_u64(), Some(4));
    let friction = fitted["values"][0][1].as_f64().unwrap();
    assert!((0.0..=0.3).contains(&friction), "{friction}");
    // Table 1 entry by entry, with the paper beside; the prediction at To = 0.05 s.
    let table = fitted["table_1"].as_array().unwrap();
    assert_eq!(table.len(), TABLE_1.len());
    for (row, (vref, paper)) in table.iter().zip(TABLE_1) {
        assert_eq!(row["vref"].as_f64(), Some(vref));
        assert!((row["paper_mm"].as_f64().unwrap() - paper * 1e3).abs() < 1e-9);
        let ours = row["mean_mm"].as_f64().unwrap();
        assert!((row["residual_mm"].as_f64().unwrap() - (ours - paper * 1e3)).abs() < 1e-9);
    }
    let prediction = fitted["prediction"].as_array().unwrap();
    assert!(prediction.iter().all(|r| r["to"].as_f64() == Some(0.05)));
    assert!(prediction.iter().all(|r| r["paper_mm"].is_null()));
    // The fragment goes into a world file as it is, and carries the fitted value.
    let fragment = std::fs::read_to_string(&out).unwrap();
    let world_text = format!(
        "{}\n{fragment}",
        tracksim::world::builtin_text("circle").unwrap()
    );
    let world = tracksim::world::parse("circle", "fragment", &world_text).unwrap();
    assert_eq!(world.dynamics().coulomb_friction_nm, friction);
    assert!(dir.join("calibration.md").is_file());
}

#[test]
fn a_grid_too_large_to_run_is_bad_input() {
    let dir = scratch("big_grid");
    let out = dir.join("dynamics.toml");
    let o = tracksim(&[
        "calibrate",
        "--grid",
        "1000",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_exit(&o, 2);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--grid 1000") && err.contains("1000000000 points"),
        "{err}"
    );
    assert!(!out.exists(), "nothing written");
    let o = tracksim(&[
        "calibrate",
        "--seeds",
        "100000000",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_exit(&o, 2);
    assert!(String::from_utf8_lossy(&o.stderr).contains("--seeds 100000000"));
    assert!(!out.exists(), "nothing written");
}

#[test]
fn calibrate_names_an_unknown_parameter_and_exits_2() {
    let o = tracksim(&[
        "calibrate",
        "--fit",
        "flux_capacitance",
        "--out",
        "/nonexistent/x",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("flux_capacitance") && err.contains("pwm_per_unit"),
        "{err}"
    );
}

#[test]
fn a_sweep_with_logs_keeps_a_log_per_point_that_replays_to_its_result() {
    let dir = scratch("logs");
    let o = tracksim(&[
        "sweep",
        "circle",
        "--vref",
        "0.3",
        "--to",
        "0.1",
        "--plant",
        "kinematic,physics",
        "--logs",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let mut logs = 0;
    for entry in std::fs::read_dir(dir.join("points")).unwrap() {
        let path = entry.unwrap().path();
        let result: serde_json::Value =
            serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
        let id = result["point"]["id"].as_str().unwrap();
        let log = dir.join("logs").join(format!("{id}.mcap"));
        let replay = tracksim::replay::load(&log).unwrap();
        assert!(replay.contents.damage.is_empty());
        assert_eq!(
            replay.outcome.report.metrics.max_error_m,
            result["report"]["max_error_m"].as_f64(),
            "{id}"
        );
        logs += 1;
    }
    assert_eq!(logs, 2);
    // Nothing half-written is left behind.
    for entry in std::fs::read_dir(dir.join("logs")).unwrap() {
        let path = entry.unwrap().path();
        assert_eq!(path.extension().unwrap(), "mcap", "{}", path.display());
    }
}
