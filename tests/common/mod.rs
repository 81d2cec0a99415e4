//! Helpers the integration tests share: the real binary, scratch directories, exit codes.
// Each test crate uses its own subset.
#![allow(dead_code)]

pub mod ros2msg;

use std::path::PathBuf;
use std::process::{Command, Output};
use tracksim::record::foxglove::Foxglove;
use tracksim::record::Recorder;

/// A fresh directory for one test of `suite`, unique to this process.
pub fn scratch(suite: &str, name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tracksim-{suite}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs the tracksim binary and waits for it.
pub fn tracksim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tracksim"))
        .args(args)
        .output()
        .unwrap()
}

/// The command ended with `code`; its stderr is shown if not.
pub fn assert_exit(o: &Output, code: i32) {
    assert_eq!(
        o.status.code(),
        Some(code),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// `world` recorded in memory: the log's bytes and what they hold.
pub fn record_in_memory(
    world: &tracksim::world::World,
) -> (Vec<u8>, tracksim::record::read::LogContents) {
    let sink = std::io::Cursor::new(Vec::new());
    let mut recorder = Recorder::<_, Foxglove>::start(world, sink, None).unwrap();
    let outcome = tracksim::run::run_with(world, &mut recorder).unwrap();
    let bytes = recorder
        .finish(&outcome.trace, &outcome.report)
        .unwrap()
        .0
        .into_inner();
    let contents =
        tracksim::record::read::read_from(std::io::Cursor::new(&bytes), bytes.len() as u64)
            .unwrap();
    (bytes, contents)
}
