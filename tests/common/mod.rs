//! Helpers the integration tests share: the real binary, scratch directories, exit codes.
// Each test crate uses its own subset.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Output};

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
