//! Bag directories on disk: what `ros2 bag record -o PATH` makes (`PATH/PATH_0.mcap` and
//! `PATH/metadata.yaml`), created, completed from the finished log, and found again by
//! `replay`. What the metadata holds, per distribution, is [`super::ros2::bag`]'s.

use super::read::LogContents;
use super::ros2::bag::{BagMetadata, BagTopic, RosDistro, METADATA_FILE};
use super::ros2::definitions::Qos;
use std::path::{Path, PathBuf};

/// The bag's metadata from a finished log of the ROS 2 profile: what rosbag2's MCAP
/// reader builds from a file (`read_metadata`): counts and times from the messages,
/// topics from the channels, and `files` as given.
pub fn metadata_of(contents: &LogContents, distro: RosDistro, files: Vec<String>) -> BagMetadata {
    let counts = contents.counts();
    let (first, last) = contents
        .messages
        .iter()
        .fold(None, |span: Option<(u64, u64)>, m| {
            Some(span.map_or((m.log_time, m.log_time), |(a, b)| {
                (a.min(m.log_time), b.max(m.log_time))
            }))
        })
        .unwrap_or((0, 0));
    let topics = contents
        .channels
        .values()
        .map(|c| BagTopic {
            name: c.topic.clone(),
            type_name: contents
                .schemas
                .get(&c.schema_id)
                .map(|s| s.name.clone())
                .unwrap_or_default(),
            qos: Qos {
                latched: c
                    .metadata
                    .get("offered_qos_profiles")
                    .is_some_and(|q| q.contains("durability: 1")),
            },
            message_count: counts.get(&c.topic).copied().unwrap_or(0),
        })
        .collect();
    BagMetadata {
        distro,
        starting_ns: first,
        duration_ns: last - first,
        message_count: contents.messages.len() as u64,
        topics,
        files,
    }
}

/// Whether `--out PATH` of a ros2-profile log names a bag directory: any name that does
/// not end in `.mcap` (as `ros2 bag record -o PATH` takes it).
pub fn names_a_bag(path: &Path) -> bool {
    path.extension().is_none_or(|e| e != "mcap")
}

/// The MCAP of bag directory `dir`: `DIR/<name of DIR>_0.mcap`, as `ros2 bag record`
/// names its first file.
pub fn mcap_of(dir: &Path) -> PathBuf {
    let stem = dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "bag".into());
    dir.join(format!("{stem}_0.mcap"))
}

/// Why a bag directory cannot be read or written.
#[derive(Debug, thiserror::Error)]
pub enum BagError {
    /// `--out DIR` names something that exists: rosbag2 refuses it too.
    #[error("{0}: exists already; a bag directory is written only where nothing is")]
    Exists(String),
    /// The folder holds no `.mcap` file, or several.
    #[error("{dir}: a bag directory with {found} .mcap files; tracksim reads a bag of one")]
    NotOneFile {
        /// The folder.
        dir: String,
        /// How many `.mcap` files it holds.
        found: usize,
    },
    /// Creating, reading or renaming failed.
    #[error("{path}: {source}")]
    Io {
        /// The path it failed on.
        path: String,
        /// What the OS said.
        source: std::io::Error,
    },
}

fn io_at(path: &Path) -> impl FnOnce(std::io::Error) -> BagError + '_ {
    move |source| BagError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// Creates bag directory `dir`, which must not exist (a folder is created once, by one
/// process): its MCAP is then written to [`mcap_of`].
pub fn create(dir: &Path) -> Result<PathBuf, BagError> {
    match std::fs::create_dir(dir) {
        Ok(()) => Ok(mcap_of(dir)),
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
            Err(BagError::Exists(dir.display().to_string()))
        }
        Err(e) => Err(io_at(dir)(e)),
    }
}

/// Creates the first free bag directory of `parent/stem`, `parent/stem-2`, …; its MCAP's
/// path.
pub fn create_unique(parent: &Path, stem: &str) -> Result<PathBuf, BagError> {
    for k in 1..=10_000u32 {
        let name = if k == 1 {
            stem.to_string()
        } else {
            format!("{stem}-{k}")
        };
        match create(&parent.join(name)) {
            Err(BagError::Exists(_)) => continue,
            other => return other,
        }
    }
    Err(BagError::Exists(parent.join(stem).display().to_string()))
}

/// Writes the `metadata.yaml` of the bag directory that holds the finished log `mcap`
/// (whole or not at all, [`crate::output`]), read back from the log itself.
pub fn write_metadata_file(mcap: &Path, distro: RosDistro) -> Result<(), BagError> {
    let contents = crate::record::read::read_log(mcap).map_err(io_at(mcap))?;
    let name = mcap
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let metadata = metadata_of(&contents, distro, vec![name]);
    let path = mcap.parent().unwrap_or(Path::new(".")).join(METADATA_FILE);
    crate::output::write_whole(&path, metadata.metadata_yaml()).map_err(io_at(&path))
}

/// The log a path names: itself, or if it is a folder, the one `.mcap` in it (a bag
/// directory).
pub fn log_in(path: &Path) -> Result<PathBuf, BagError> {
    if !path.is_dir() {
        return Ok(path.to_owned());
    }
    let listed = std::fs::read_dir(path).map_err(io_at(path))?;
    let mut found: Vec<PathBuf> = listed
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "mcap") && p.is_file())
        .collect();
    if found.len() == 1 {
        Ok(found.remove(0))
    } else {
        Err(BagError::NotOneFile {
            dir: path.display().to_string(),
            found: found.len(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bag_is_any_name_but_an_mcap_file_and_holds_its_name_0() {
        assert!(names_a_bag(Path::new("out/lab")) && !names_a_bag(Path::new("lab.mcap")));
        assert_eq!(
            mcap_of(Path::new("out/lab")),
            Path::new("out/lab/lab_0.mcap")
        );
    }
}
