//! rosbag2 bag directories, read back by an independent reader: rosbags (Ternaris, pip
//! `rosbags`), which shares no code with tracksim, with its own Humble and Jazzy message
//! types and its own RIHS01 hashes (`tests/python/read_bag.py`).

mod common;

use common::{assert_exit, scratch, tracksim};
use serde_json::Value;
use std::path::Path;
use std::process::Command;
use tracksim::record::read::read_log;

/// What rosbags reads of bag `dir` with `distro`'s types.
fn rosbags_read(dir: &Path, distro: &str) -> Value {
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/python/read_bag.py");
    let out = Command::new("python3")
        .arg(script)
        .arg(dir)
        .arg(distro)
        .output()
        .expect("python3 runs (with rosbags: pip install rosbags)");
    assert!(
        out.status.success(),
        "rosbags refused {}: {}",
        dir.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// Every message of bag `dir` deserializes with rosbags' Humble and its Jazzy types and
/// re-encodes to its own bytes; its counts are the log's; a Jazzy bag's type hashes are
/// rosbags' own. Returns what rosbags read (with Jazzy's types).
fn assert_read_by_rosbags(dir: &Path, distro: &str) -> Value {
    let log = read_log(&dir.join(format!(
        "{}_0.mcap",
        dir.file_name().unwrap().to_str().unwrap()
    )))
    .unwrap();
    assert!(log.damage.is_empty());
    let ours: serde_json::Map<String, Value> = log
        .counts()
        .into_iter()
        .filter(|(_, n)| *n > 0)
        .map(|(t, n)| (t, Value::from(n)))
        .collect();
    let mut jazzy = Value::Null;
    for types in ["humble", "jazzy"] {
        let read = rosbags_read(dir, types);
        assert_eq!(read["failures"], 0, "{types} types: {}", read["failed"]);
        assert_eq!(read["counts"], Value::Object(ours.clone()), "{types}");
        assert_eq!(read["message_count"], log.messages.len() as u64);
        assert_eq!(read["hash_mismatch"], serde_json::json!([]));
        if types == "jazzy" {
            jazzy = read;
        }
    }
    let (version, hashes) = match distro {
        "humble" => (5, 0),
        _ => (9, log.channels.len()),
    };
    assert_eq!(jazzy["version"], version);
    assert_eq!(jazzy["hashes"], hashes as u64);
    // Humble's metadata.yaml has no ros_distro; the file's rosbag2 record names it.
    let record = log.metadata("rosbag2").expect("the rosbag2 record");
    match distro {
        "humble" => {
            assert!(jazzy["ros_distro"].is_null());
            assert_eq!(record["ROS_DISTRO"], "humble");
        }
        _ => {
            assert_eq!(jazzy["ros_distro"], "jazzy");
            assert!(record["serialized_metadata"].contains("\nros_distro: jazzy"));
        }
    }
    jazzy
}

#[test]
fn a_run_in_a_bag_directory_is_read_by_rosbags_with_humbles_and_jazzys_types() {
    let dir = scratch("bag", "run");
    for distro in ["jazzy", "humble"] {
        let bag = dir.join(format!("lab-{distro}"));
        let out = tracksim(&[
            "run",
            "lab",
            "--profile",
            "ros2",
            "--ros-distro",
            distro,
            "--json",
            "--out",
            bag.to_str().unwrap(),
        ]);
        assert_exit(&out, 0);
        let report: Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(report["log"], bag.display().to_string());
        assert!(bag.join("metadata.yaml").is_file());
        assert_read_by_rosbags(&bag, distro);
        // replay takes the bag directory as it takes its file.
        assert_exit(&tracksim(&["replay", bag.to_str().unwrap(), "--verify"]), 0);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bag_directorys_file_is_the_bare_log_and_an_existing_directory_is_refused() {
    let dir = scratch("bag", "bare");
    let bag = dir.join("line");
    let bare = dir.join("line.mcap");
    for out in [&bag, &bare] {
        let args = [
            "run",
            "line",
            "--profile",
            "ros2",
            "--out",
            out.to_str().unwrap(),
        ];
        assert_exit(&tracksim(&args), 0);
    }
    // The file in the bag is byte for byte the bare log: the rosbag2 record names no file.
    assert_eq!(
        std::fs::read(bag.join("line_0.mcap")).unwrap(),
        std::fs::read(&bare).unwrap()
    );
    // `ros2 bag record -o` refuses an existing folder; so does tracksim, touching nothing.
    let before = std::fs::read(bag.join("metadata.yaml")).unwrap();
    let again = tracksim(&[
        "run",
        "line",
        "--profile",
        "ros2",
        "--out",
        bag.to_str().unwrap(),
    ]);
    assert_exit(&again, 2);
    assert!(String::from_utf8_lossy(&again.stderr).contains("exists"));
    assert_eq!(std::fs::read(bag.join("metadata.yaml")).unwrap(), before);
    // --ros-distro is the ROS 2 profile's.
    let foxglove = tracksim(&["run", "line", "--ros-distro", "humble", "--no-log"]);
    assert_eq!(foxglove.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_exported_log_is_a_bag_directory_unless_its_name_ends_in_mcap() {
    let dir = scratch("bag", "export");
    let log = dir.join("circle.mcap");
    let args = [
        "run",
        "circle",
        "--plant",
        "kinematic",
        "--out",
        log.to_str().unwrap(),
    ];
    assert_exit(&tracksim(&args), 0);
    let bag = dir.join("circle-ros2");
    let export = tracksim(&[
        "replay",
        log.to_str().unwrap(),
        "--export-ros2",
        bag.to_str().unwrap(),
        "--ros-distro",
        "humble",
    ]);
    assert_exit(&export, 0);
    assert_read_by_rosbags(&bag, "humble");
    let bare = dir.join("circle-ros2.mcap");
    let export = tracksim(&[
        "replay",
        log.to_str().unwrap(),
        "--export-ros2",
        bare.to_str().unwrap(),
    ]);
    assert_exit(&export, 0);
    assert!(bare.is_file());
    // A folder of anything but one log is not read as one.
    let empty = dir.join("empty");
    std::fs::create_dir(&empty).unwrap();
    let refused = tracksim(&["replay", empty.to_str().unwrap()]);
    assert_exit(&refused, 2);
    assert!(String::from_utf8_lossy(&refused.stderr).contains("0 .mcap files"));
    let _ = std::fs::remove_dir_all(&dir);
}
