//! Outputs written whole or not at all: each file (a JUnit report, a table, a figure, a
//! report page, a recovered log, a calibration) is written to `<name>.<pid>-<n>.part`,
//! synced, and renamed over `<name>`. A kill or a full disk leaves the previous file, or
//! none, under the final name, never a truncated one. The `.part` is the writer's own, so
//! that two processes writing one output (shards of a sweep finishing its tables) each
//! rename a whole file; the last one's stands.
//!
//! The logs of runs have their own, stricter scheme ([`crate::record::LogFile`]): a
//! recording is precious, an output is made again from its inputs.

use std::io::Write;
use std::path::{Path, PathBuf};

/// `name` → `name.<pid>-<n>.part`: a name of this writer's alone.
pub fn part_of(path: &Path) -> PathBuf {
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let mut name = path.as_os_str().to_owned();
    name.push(format!(".{}-{n}.part", std::process::id()));
    PathBuf::from(name)
}

/// Whether `path` is the `.part` of an output being written ([`part_of`]).
pub fn is_part(path: &Path) -> bool {
    path.extension().is_some_and(|e| e == "part")
}

/// Writes `bytes` as `path`, through `path.part`; on an error the `.part` is removed and
/// `path` is as it was.
pub fn write_whole(path: &Path, bytes: impl AsRef<[u8]>) -> std::io::Result<()> {
    write_with(path, |file| file.write_all(bytes.as_ref()))
}

/// Writes `path` by `write` onto its `.part`, then syncs and renames it; on an error the
/// `.part` is removed and `path` is as it was.
pub fn write_with(
    path: &Path,
    write: impl FnOnce(&mut std::fs::File) -> std::io::Result<()>,
) -> std::io::Result<()> {
    let part = part_of(path);
    let written = std::fs::File::create(&part).and_then(|mut file| {
        write(&mut file)?;
        file.sync_all()
    });
    match written.and_then(|()| std::fs::rename(&part, path)) {
        Ok(()) => Ok(()),
        Err(e) => {
            let _ = std::fs::remove_file(&part);
            Err(e)
        }
    }
}

/// Whether `path` could be written, found before the work that makes it: not a folder,
/// device or pipe (which the rename would fail on, or replace), and its `.part` made and
/// removed. `path` itself is not touched.
pub fn check_writable(path: &Path) -> std::io::Result<()> {
    if std::fs::symlink_metadata(path).is_ok_and(|m| !m.is_file()) {
        return Err(std::io::Error::other(
            "not a regular file (a folder, a device or a pipe)",
        ));
    }
    let part = part_of(path);
    std::fs::File::create(&part)?;
    std::fs::remove_file(&part)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failed_write_leaves_the_previous_file_and_no_part() {
        let dir = std::env::temp_dir().join(format!("tracksim-output-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("report.xml");
        write_whole(&path, "first").unwrap();
        let failed = write_with(&path, |file| {
            file.write_all(b"half")?;
            Err(std::io::Error::other("the disk is full"))
        });
        assert!(failed.is_err());
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "first");
        let parts = std::fs::read_dir(&dir)
            .unwrap()
            .filter(|e| is_part(&e.as_ref().unwrap().path()));
        assert_eq!(parts.count(), 0);
        check_writable(&path).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "first");
        assert!(
            check_writable(&dir).is_err(),
            "a folder is not written over"
        );
        write_whole(&path, "second").unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "second");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
