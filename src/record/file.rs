//! Where a log is written, so that two runs never write one file and a finished name is
//! only ever a finished log.
//!
//! A log is written to `<name>.part`, created with `create_new` (which the OS grants to
//! one process only) and held under an exclusive lock while it is written, and renamed to
//! `<name>` when it is finished. A default name that is taken (finished, being written, or
//! left by a killed run) gets a suffix (`-2`, `-3`, …); an explicit name that another
//! process is writing is refused, and so is one a killed run left, whose `.part` holds what
//! it recorded (`tracksim replay --recover` reads it like any truncated log): nothing
//! recorded is overwritten. The lock tells the two apart: a live writer holds it, the OS
//! drops a killed one's.

use std::fs::{File, OpenOptions};
use std::path::{Path, PathBuf};

/// The most suffixes tried for a default name before giving up.
const MAX_SUFFIX: u32 = 10_000;

/// Why a log's name cannot be claimed for writing.
#[derive(Debug, thiserror::Error)]
pub enum ClaimError {
    /// Another live run holds the lock on the name's `.part`.
    #[error("{path}: another run is writing this log ({part})")]
    InUse {
        /// The log's name.
        path: String,
        /// Its `.part`, being written.
        part: String,
    },
    /// A run that was killed left the name's `.part`, which holds what it recorded.
    #[error(
        "{path}: a run that was killed left {part}; recover what it recorded with \
         `tracksim replay {part} --recover OUT`, or remove it"
    )]
    Stale {
        /// The log's name.
        path: String,
        /// The `.part` the killed run left.
        part: String,
    },
    /// Creating, locking or linking a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file it failed on.
        path: String,
        /// What the OS said.
        source: std::io::Error,
    },
    /// Every name `stem.mcap`, `stem-2.mcap`, … up to the last suffix tried is taken.
    #[error("{dir}: no free log name for `{stem}` after {MAX_SUFFIX} tries")]
    NoFreeName {
        /// The folder of the logs.
        dir: String,
        /// The name the suffixes were tried on.
        stem: String,
    },
    /// The name is not a regular file (a device, a pipe, a folder), which the finished log
    /// would replace.
    #[error(
        "{path}: not a regular file (a device, a pipe or a folder); a log is written beside \
         it and renamed over it, which would replace it"
    )]
    NotAFile {
        /// The log's name (what is there is not a file).
        path: String,
    },
}

/// A log claimed for writing: its `.part`, open and locked until [`LogFile::finish`].
#[derive(Debug)]
pub struct LogFile {
    /// The finished log's name.
    path: PathBuf,
    /// Where it is written until then.
    part: PathBuf,
    /// The `.part`, open: it holds the lock, for as long as the log is being written.
    file: File,
    /// A default name: taken at finish if someone took it meanwhile, the next free one is.
    unique: Option<(PathBuf, String, u32)>,
}

/// `name.mcap` → `name.mcap` + `suffix`.
fn with_suffix(path: &Path, suffix: &str) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(suffix);
    PathBuf::from(name)
}

/// `name.mcap` → `name.mcap.part`.
fn part_of(path: &Path) -> PathBuf {
    with_suffix(path, ".part")
}

/// The `k`-th name for `stem` in `dir`: `stem.mcap`, `stem-2.mcap`, ….
fn nth_name(dir: &Path, stem: &str, k: u32) -> PathBuf {
    if k == 1 {
        dir.join(format!("{stem}.mcap"))
    } else {
        dir.join(format!("{stem}-{k}.mcap"))
    }
}

impl LogFile {
    /// Claims `path`: a finished log there is replaced when this one finishes; one being
    /// written, or left by a killed run, is refused.
    pub fn claim(path: &Path) -> Result<Self, ClaimError> {
        Self::claim_with(path, false)
    }

    /// As [`LogFile::claim`], but a `.part` left by a killed run is taken over: for a
    /// sweep resumed after a kill, which records that point again from the start.
    pub fn claim_over_killed(path: &Path) -> Result<Self, ClaimError> {
        Self::claim_with(path, true)
    }

    fn claim_with(path: &Path, over_killed: bool) -> Result<Self, ClaimError> {
        Self::claim_attempt(path, over_killed, 8)
    }

    fn claim_attempt(path: &Path, over_killed: bool, attempts: u32) -> Result<Self, ClaimError> {
        // Renaming the finished `.part` onto a device (`--out /dev/full`) or a FIFO would
        // replace the node itself; onto a folder it fails only at the end of the run.
        if std::fs::symlink_metadata(path).is_ok_and(|m| !m.file_type().is_file()) {
            return Err(ClaimError::NotAFile {
                path: path.display().to_string(),
            });
        }
        static PRIVATE: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        let part = part_of(path);
        let names = || (path.display().to_string(), part.display().to_string());
        let io = |at: &Path| {
            let at = at.display().to_string();
            move |source| ClaimError::Io {
                path: at.clone(),
                source,
            }
        };
        // The `.part` must never be seen unlocked while it is being written: it is made
        // under a private name, locked, and only then linked in as the `.part` (a link
        // does not replace, so of two runs one gets the name).
        let n = PRIVATE.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let private = with_suffix(&part, &format!(".{}.{n}", std::process::id()));
        let file = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&private)
            .map_err(io(&private))?;
        let linked = file
            .lock()
            .and_then(|()| std::fs::hard_link(&private, &part));
        let _ = std::fs::remove_file(&private);
        let file = match linked {
            Ok(()) => file,
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                drop(file);
                let existing = match OpenOptions::new().write(true).open(&part) {
                    Ok(existing) => existing,
                    // The run that held it finished between our link and this open: its
                    // `.part` is its log now. Try again, a bounded number of times.
                    Err(e) if e.kind() == std::io::ErrorKind::NotFound && attempts > 0 => {
                        return Self::claim_attempt(path, over_killed, attempts - 1);
                    }
                    Err(e) => return Err(io(&part)(e)),
                };
                match existing.try_lock() {
                    Err(std::fs::TryLockError::WouldBlock) => {
                        let (path, part) = names();
                        return Err(ClaimError::InUse { path, part });
                    }
                    Err(std::fs::TryLockError::Error(e)) => return Err(io(&part)(e)),
                    Ok(()) if over_killed => {
                        existing.set_len(0).map_err(io(&part))?;
                        existing
                    }
                    Ok(()) => {
                        let (path, part) = names();
                        return Err(ClaimError::Stale { path, part });
                    }
                }
            }
            Err(source) => return Err(io(&part)(source)),
        };
        Ok(Self {
            path: path.to_owned(),
            part,
            file,
            unique: None,
        })
    }

    /// Claims the first free name of `dir/stem.mcap`, `dir/stem-2.mcap`, …: free when
    /// neither it nor its `.part` exists. If another run finishes a log under that name
    /// before this one does, this one takes the next free name when it finishes.
    pub fn claim_unique(dir: &Path, stem: &str) -> Result<Self, ClaimError> {
        for k in 1..=MAX_SUFFIX {
            let path = nth_name(dir, stem, k);
            if path.exists() {
                continue;
            }
            match Self::claim(&path) {
                Err(ClaimError::InUse { .. } | ClaimError::Stale { .. }) => continue,
                Ok(log) => {
                    return Ok(Self {
                        unique: Some((dir.to_owned(), stem.to_owned(), k)),
                        ..log
                    })
                }
                Err(e) => return Err(e),
            }
        }
        Err(ClaimError::NoFreeName {
            dir: dir.display().to_string(),
            stem: stem.into(),
        })
    }

    /// The finished log's name (as claimed; see [`LogFile::finish`]).
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Where the log is being written.
    pub fn part(&self) -> &Path {
        &self.part
    }

    /// A handle to write the log through; it shares the lock, which lasts until
    /// [`LogFile::finish`].
    pub fn writer(&self) -> std::io::Result<File> {
        self.file.try_clone()
    }

    /// The log is written and synced: it takes its name, the lock still held. An
    /// explicit name replaces a finished log there; a default name never does, and takes
    /// the next free one if another run got there first. Returns the name it took.
    pub fn finish(self) -> std::io::Result<PathBuf> {
        let Some((dir, stem, first)) = &self.unique else {
            std::fs::rename(&self.part, &self.path)?;
            return Ok(self.path);
        };
        for k in *first..=MAX_SUFFIX {
            let path = nth_name(dir, stem, k);
            match std::fs::hard_link(&self.part, &path) {
                Ok(()) => {
                    std::fs::remove_file(&self.part)?;
                    return Ok(path);
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
                Err(e) => return Err(e),
            }
        }
        Err(std::io::Error::other(format!(
            "{}: no free log name for `{stem}`",
            dir.display()
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_taken_name_gets_a_suffix_and_an_explicit_one_in_use_is_refused() {
        let dir = std::env::temp_dir().join(format!("tracksim-claim-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let a = LogFile::claim_unique(&dir, "lab").unwrap();
        let b = LogFile::claim_unique(&dir, "lab").unwrap();
        assert_eq!(a.path(), dir.join("lab.mcap"));
        assert_eq!(b.path(), dir.join("lab-2.mcap"));
        assert!(matches!(
            LogFile::claim(&dir.join("lab.mcap")),
            Err(ClaimError::InUse { .. })
        ));
        let finished = a.finish().unwrap();
        assert!(finished.is_file() && !part_of(&finished).exists());
        // Finished, the name is taken still for a default name, free for an explicit one.
        let c = LogFile::claim_unique(&dir, "lab").unwrap();
        assert_eq!(c.path(), dir.join("lab-3.mcap"));
        assert!(LogFile::claim(&finished).is_ok());
        // Another run finished `lab-2.mcap` while b was being written: b takes the next
        // free name instead of replacing it.
        std::fs::write(dir.join("lab-2.mcap"), b"another run's log").unwrap();
        drop(c);
        let b_name = b.finish().unwrap();
        assert_eq!(b_name, dir.join("lab-3.mcap"));
        assert_eq!(
            std::fs::read(dir.join("lab-2.mcap")).unwrap(),
            b"another run's log"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_killed_runs_part_is_kept_unless_a_sweep_records_the_point_again() {
        let dir = std::env::temp_dir().join(format!("tracksim-stale-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("p.mcap");
        // What a killed run leaves: a .part no one holds.
        std::fs::write(part_of(&path), b"recorded").unwrap();
        assert!(matches!(
            LogFile::claim(&path),
            Err(ClaimError::Stale { .. })
        ));
        assert_eq!(std::fs::read(part_of(&path)).unwrap(), b"recorded");
        let log = LogFile::claim_over_killed(&path).unwrap();
        assert_eq!(std::fs::metadata(log.part()).unwrap().len(), 0);
        // Held now: a second claimant, even over killed runs, is refused.
        assert!(matches!(
            LogFile::claim_over_killed(&path),
            Err(ClaimError::InUse { .. })
        ));
        drop(log);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
