//! tracksim as a library: `examples/custom_tracker.rs`, a user's crate with its own
//! tracker registered beside the built-in ones and tracksim's command line on top
//! (`cli::main_with`), run as the program it builds (cargo builds the examples with the
//! tests).

use std::path::PathBuf;
use std::process::Command;

fn example() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let release = exe.parent().and_then(|deps| deps.parent()).unwrap();
    let path = release.join("examples").join("custom_tracker");
    assert!(path.is_file(), "{} is built with the tests", path.display());
    path
}

#[test]
fn a_users_tracker_is_a_name_for_run_and_check() {
    let out = Command::new(example())
        .args([
            "run",
            "line",
            "--tracker",
            "stanley_like",
            "--plant",
            "kinematic",
            "--no-log",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(matches!(out.status.code(), Some(0 | 1)), "{out:?}");
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["tracker"], "stanley_like");
    // It tracks the unicycle: the line's final error is a few centimetres at most.
    assert!(report["final_error_m"].as_f64().unwrap() < 0.05, "{report}");

    let out = Command::new(example())
        .args([
            "check",
            "line",
            "--tracker",
            "scaglia2010,stanley_like",
            "--json",
        ])
        .output()
        .unwrap();
    let cases: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let text = cases.to_string();
    assert!(
        text.contains("stanley_like") && text.contains("scaglia2010"),
        "{text}"
    );
    // The world file schema of this tracksim has the user's table.
    let out = Command::new(example())
        .args(["schema", "world"])
        .output()
        .unwrap();
    let schema = String::from_utf8_lossy(&out.stdout);
    assert!(
        schema.contains("k_offset"),
        "the user's [tracker.stanley_like] table"
    );
}
