//! Files that a world names (a CSV reference, a map's YAML and its image) and the world
//! file itself, read only if they are regular files, and only up to a size bound
//! ([`super::limits`]): a FIFO would block the run for ever, and a device such as
//! `/dev/zero` would be read until memory runs out.
//!
//! The check is made on the opened file, not only on its name, so a name swapped for a
//! FIFO between the check and the open is caught too; the open itself does not block
//! (`O_NONBLOCK`, which a regular file ignores).

use std::io::Read;
use std::path::Path;

/// Why a named file is not read.
#[derive(Debug, thiserror::Error)]
pub enum NamedFileError {
    /// The name is empty.
    #[error("must name a file, got an empty name")]
    Empty,
    /// It is a FIFO, a device, a socket or a folder.
    #[error("{path}: is {kind}, not a regular file")]
    NotAFile {
        /// The path.
        path: String,
        /// What it is instead ("a FIFO", "a character device", …).
        kind: &'static str,
    },
    /// It is larger than the bound.
    #[error("{path}: {bytes} bytes; at most {max} are read")]
    TooLarge {
        /// The path.
        path: String,
        /// Its size (at least this many).
        bytes: u64,
        /// The bound.
        max: u64,
    },
    /// Opening or reading it failed.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The path.
        path: String,
        /// What the OS said.
        source: std::io::Error,
    },
}

impl NamedFileError {
    /// What went wrong as an I/O error, its path left out (for a message that names it).
    pub fn into_io(self) -> std::io::Error {
        match self {
            NamedFileError::Io { source, .. } => source,
            NamedFileError::Empty => std::io::Error::other("an empty name"),
            NamedFileError::NotAFile { kind, .. } => {
                std::io::Error::other(format!("is {kind}, not a regular file"))
            }
            NamedFileError::TooLarge { bytes, max, .. } => {
                std::io::Error::other(format!("{bytes} bytes; at most {max} are read"))
            }
        }
    }
}

fn kind_of(file_type: std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if file_type.is_fifo() {
            return "a FIFO";
        }
        if file_type.is_char_device() {
            return "a character device";
        }
        if file_type.is_block_device() {
            return "a block device";
        }
        if file_type.is_socket() {
            return "a socket";
        }
    }
    if file_type.is_dir() {
        "a folder"
    } else {
        "not a regular file"
    }
}

/// The bytes of `path`, a regular file of at most `max` bytes.
pub fn read_bounded(path: &Path, max: u64) -> Result<Vec<u8>, NamedFileError> {
    let name = || path.display().to_string();
    if path.as_os_str().is_empty() {
        return Err(NamedFileError::Empty);
    }
    let io = |source| NamedFileError::Io {
        path: name(),
        source,
    };
    let check = |meta: &std::fs::Metadata| {
        if !meta.is_file() {
            return Err(NamedFileError::NotAFile {
                path: name(),
                kind: kind_of(meta.file_type()),
            });
        }
        if meta.len() > max {
            return Err(NamedFileError::TooLarge {
                path: name(),
                bytes: meta.len(),
                max,
            });
        }
        Ok(())
    };
    check(&std::fs::metadata(path).map_err(io)?)?;
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NONBLOCK);
    }
    let file = options.open(path).map_err(io)?;
    check(&file.metadata().map_err(io)?)?;
    let mut bytes = Vec::new();
    file.take(max + 1).read_to_end(&mut bytes).map_err(io)?;
    if bytes.len() as u64 > max {
        return Err(NamedFileError::TooLarge {
            path: name(),
            bytes: bytes.len() as u64,
            max,
        });
    }
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fifo_a_device_a_folder_and_a_large_file_are_refused_without_blocking() {
        let dir = std::env::temp_dir().join(format!("tracksim-named-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let fifo = dir.join("fifo.csv");
        let made = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
        // SAFETY: a valid NUL-terminated path; mkfifo only creates a node.
        assert_eq!(unsafe { libc::mkfifo(made.as_ptr(), 0o600) }, 0);
        assert!(matches!(
            read_bounded(&fifo, 1 << 20),
            Err(NamedFileError::NotAFile { kind: "a FIFO", .. })
        ));
        assert!(matches!(
            read_bounded(Path::new("/dev/zero"), 1 << 20),
            Err(NamedFileError::NotAFile {
                kind: "a character device",
                ..
            })
        ));
        assert!(matches!(
            read_bounded(&dir, 1 << 20),
            Err(NamedFileError::NotAFile {
                kind: "a folder",
                ..
            })
        ));
        let big = dir.join("big.csv");
        std::fs::write(&big, vec![b'1'; 101]).unwrap();
        assert!(matches!(
            read_bounded(&big, 100),
            Err(NamedFileError::TooLarge { bytes: 101, .. })
        ));
        assert_eq!(read_bounded(&big, 101).unwrap().len(), 101);
        assert!(matches!(
            read_bounded(Path::new(""), 100),
            Err(NamedFileError::Empty)
        ));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
