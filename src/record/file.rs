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

#[derive(Debug, thiserror::Error)]
pub enum ClaimError {
    #[error("{path}: another run is writing this log ({part})")]
    InUse { path: String, part: String },
    #[error(
        "{path}: a run that was killed left {part}; recover what it recorded with \
         `tracksim replay {part} --recover OUT`, or remove it"
    )]
    Stale { path: String, part: String },
    #[error("{path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("{dir}: no free log name for `{stem}` after {MAX_SUFFIX} tries")]
    NoFreeName { dir: String, stem: String },
}

/// A log claimed for writing.
#[derive(Debug)]
pub struct LogFile {
    /// The finished log's name.
    path: PathBuf,
    /// Where it is written until then.
    part: PathBuf,
}

/// `name.mcap` → `name.mcap.part`.
fn part_of(path: &Path) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(".part");
    PathBuf::from(name)
}

impl LogFile {
    /// Claims `path`: a finished log there is replaced when this one finishes; one being
    /// written, or left by a killed run, is refused.
    pub fn claim(path: &Path) -> Result<(Self, File), ClaimError> {
        Self::claim_with(path, false)
    }

    /// As [`LogFile::claim`], but a `.part` left by a killed run is taken over: for a
    /// sweep resumed after a kill, which records that point again from the start.
    pub fn claim_over_killed(path: &Path) -> Result<(Self, File), ClaimError> {
        Self::claim_with(path, true)
    }

    fn claim_with(path: &Path, over_killed: bool) -> Result<(Self, File), ClaimError> {
        let part = part_of(path);
        let names = || (path.display().to_string(), part.display().to_string());
        let io = |source| ClaimError::Io {
            path: part.display().to_string(),
            source,
        };
        let file = match OpenOptions::new().write(true).create_new(true).open(&part) {
            Ok(file) => {
                // Fresh, so no one else holds it; held until the file is closed.
                file.try_lock().map_err(|e| io(e.into()))?;
                file
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                let file = OpenOptions::new().write(true).open(&part).map_err(io)?;
                match file.try_lock() {
                    Err(std::fs::TryLockError::WouldBlock) => {
                        let (path, part) = names();
                        return Err(ClaimError::InUse { path, part });
                    }
                    Err(std::fs::TryLockError::Error(e)) => return Err(io(e)),
                    Ok(()) if over_killed => {
                        file.set_len(0).map_err(io)?;
                        file
                    }
                    Ok(()) => {
                        let (path, part) = names();
                        return Err(ClaimError::Stale { path, part });
                    }
                }
            }
            Err(source) => return Err(io(source)),
        };
        Ok((
            Self {
                path: path.to_owned(),
                part,
            },
            file,
        ))
    }

    /// Claims the first free name of `dir/stem.mcap`, `dir/stem-2.mcap`, …: free when
    /// neither it nor its `.part` exists.
    pub fn claim_unique(dir: &Path, stem: &str) -> Result<(Self, File), ClaimError> {
        for k in 1..=MAX_SUFFIX {
            let name = if k == 1 {
                format!("{stem}.mcap")
            } else {
                format!("{stem}-{k}.mcap")
            };
            let path = dir.join(name);
            if path.exists() {
                continue;
            }
            match Self::claim(&path) {
                Err(ClaimError::InUse { .. } | ClaimError::Stale { .. }) => continue,
                other => return other,
            }
        }
        Err(ClaimError::NoFreeName {
            dir: dir.display().to_string(),
            stem: stem.into(),
        })
    }

    /// The finished log's name.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Where the log is being written.
    pub fn part(&self) -> &Path {
        &self.part
    }

    /// The log is finished and closed: it takes its name.
    pub fn finish(self) -> std::io::Result<PathBuf> {
        std::fs::rename(&self.part, &self.path)?;
        Ok(self.path)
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
        let (a, _fa) = LogFile::claim_unique(&dir, "lab").unwrap();
        let (b, _fb) = LogFile::claim_unique(&dir, "lab").unwrap();
        assert_eq!(a.path(), dir.join("lab.mcap"));
        assert_eq!(b.path(), dir.join("lab-2.mcap"));
        assert!(matches!(
            LogFile::claim(&dir.join("lab.mcap")),
            Err(ClaimError::InUse { .. })
        ));
        drop(_fa);
        let finished = a.finish().unwrap();
        assert!(finished.is_file() && !part_of(&finished).exists());
        // Finished, the name is taken still for a default name, free for an explicit one.
        let (c, _fc) = LogFile::claim_unique(&dir, "lab").unwrap();
        assert_eq!(c.path(), dir.join("lab-3.mcap"));
        assert!(LogFile::claim(&finished).is_ok());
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
        let (log, file) = LogFile::claim_over_killed(&path).unwrap();
        assert_eq!(std::fs::metadata(log.part()).unwrap().len(), 0);
        // Held now: a second claimant, even over killed runs, is refused.
        assert!(matches!(
            LogFile::claim_over_killed(&path),
            Err(ClaimError::InUse { .. })
        ));
        drop(file);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
