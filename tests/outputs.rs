//! Outputs are written whole or not at all (`src/output.rs`): a kill or a full disk
//! leaves the previous file, or none, under the final name, never a truncated one.

mod common;

use common::{assert_exit, scratch, tracksim};
use std::process::Command;
use std::time::{Duration, Instant};

/// Whether a `.part` of an output is left in `dir`.
fn part_left(dir: &std::path::Path) -> bool {
    std::fs::read_dir(dir)
        .unwrap()
        .any(|e| e.unwrap().path().extension().is_some_and(|x| x == "part"))
}

/// `tracksim ARGS` with its files capped at `kib` KiB (RLIMIT_FSIZE, as a full disk):
/// SIGXFSZ ignored, so a write past the cap fails with EFBIG instead of killing it.
fn with_file_cap(kib: u64, args: &[&str]) -> std::process::Output {
    let quoted: Vec<String> = args.iter().map(|a| format!("'{a}'")).collect();
    let script = format!(
        "trap '' XFSZ; ulimit -f {}; exec '{}' {}",
        kib * 2, // ulimit -f counts 512-byte blocks
        env!("CARGO_BIN_EXE_tracksim"),
        quoted.join(" ")
    );
    Command::new("sh").args(["-c", &script]).output().unwrap()
}

#[test]
fn a_recovery_that_fails_on_a_full_disk_leaves_no_file_and_can_be_tried_again() {
    let dir = scratch("outputs", "recover");
    let log = dir.join("lab.mcap");
    let args = [
        "run",
        "lab",
        "--plant",
        "kinematic",
        "--out",
        log.to_str().unwrap(),
    ];
    assert_exit(&tracksim(&args), 0);
    // Truncated, as a killed copy would leave it.
    let bytes = std::fs::read(&log).unwrap();
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 3 / 4]).unwrap();
    let out = dir.join("rec.mcap");
    let failed = with_file_cap(
        64,
        &[
            "replay",
            cut.to_str().unwrap(),
            "--recover",
            out.to_str().unwrap(),
        ],
    );
    assert_ne!(
        failed.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&failed.stderr)
    );
    assert!(
        !out.exists(),
        "a failed recovery left {} bytes under its name",
        std::fs::metadata(&out).map_or(0, |m| m.len())
    );
    assert!(!part_left(&dir));
    // Nothing is in the way of trying again.
    let again = tracksim(&[
        "replay",
        cut.to_str().unwrap(),
        "--recover",
        out.to_str().unwrap(),
    ]);
    assert_eq!(
        again.status.code(),
        Some(2),
        "damaged input, recovered: {}",
        String::from_utf8_lossy(&again.stderr)
    );
    let recovered = tracksim::record::read::read_log(&out).unwrap();
    assert!(recovered.damage.is_empty() && !recovered.messages.is_empty());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_killed_check_keeps_the_previous_junit_report() {
    let dir = scratch("outputs", "junit");
    let junit = dir.join("report.xml");
    let previous = "<testsuites><!-- the previous run --></testsuites>";
    std::fs::write(&junit, previous).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_tracksim"))
        .args([
            "check", "lab", "--plant", "physics", "--seeds", "0..200", "--jobs", "1",
        ])
        .arg("--junit")
        .arg(&junit)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Killed mid-suite, once it has begun (the old code had emptied the file by then).
    let started = Instant::now();
    std::thread::sleep(Duration::from_millis(700));
    assert!(
        child.try_wait().unwrap().is_none(),
        "the suite ended before it was killed"
    );
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(started.elapsed() < Duration::from_secs(60));
    assert_eq!(std::fs::read_to_string(&junit).unwrap(), previous);
    // A suite that ends replaces it whole.
    let done = tracksim(&[
        "check",
        "line",
        "--plant",
        "kinematic",
        "--junit",
        junit.to_str().unwrap(),
    ]);
    assert_exit(&done, 0);
    let text = std::fs::read_to_string(&junit).unwrap();
    assert!(
        text.starts_with("<?xml") && text.trim_end().ends_with("</testsuites>"),
        "{text}"
    );
    assert!(!part_left(&dir));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_table_or_figure_that_cannot_be_written_whole_leaves_the_previous_one() {
    let dir = scratch("outputs", "csv");
    let log = dir.join("line.mcap");
    let args = [
        "run",
        "line",
        "--plant",
        "kinematic",
        "--out",
        log.to_str().unwrap(),
    ];
    assert_exit(&tracksim(&args), 0);
    let csv = dir.join("csv");
    std::fs::create_dir_all(&csv).unwrap();
    std::fs::write(csv.join("control.csv"), "previous").unwrap();
    // control.csv of a 32 s line is ~100 KiB: past an 8 KiB cap.
    let failed = with_file_cap(
        8,
        &[
            "replay",
            log.to_str().unwrap(),
            "--csv",
            csv.to_str().unwrap(),
        ],
    );
    assert_ne!(failed.status.code(), Some(0));
    assert_eq!(
        std::fs::read_to_string(csv.join("control.csv")).unwrap(),
        "previous"
    );
    assert!(!part_left(&csv));
    let _ = std::fs::remove_dir_all(&dir);
}
