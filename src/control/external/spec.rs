//! An external controller as a world or the command line gives it: the program to run,
//! how long each reply may take, whether it wants the laser's scans, and its parameters.
//!
//! `[tracker.external]` runs it as the world's tracker; `[controllers.NAME]` makes NAME a
//! tracker of that world (`--tracker NAME`, a sweep or suite axis). When the world loads,
//! the directory its relative paths are taken from and a digest of the command and of the
//! files it names are filled in: the resolved world (a log's metadata, a sweep point's
//! identity) then says exactly which controller ran, and a changed controller file is a
//! changed point.

use crate::spec::check::{within, SpecError};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The default time a controller has for each reply, s.
pub const DEFAULT_REPLY_TIMEOUT_S: f64 = 5.0;

/// The longest a reply may be given, s: an hour (a debugger attached).
pub const MAX_REPLY_TIMEOUT_S: f64 = 3600.0;

/// `[tracker.external]` or `[controllers.NAME]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ControllerSpec {
    /// The program and its arguments, run without a shell. A relative path is taken from
    /// the world file's directory (from the working directory for `--controller`).
    pub command: Vec<String>,
    /// The most a reply may take, s (per step, and for `ready`).
    #[serde(default = "default_timeout")]
    pub reply_timeout_s: f64,
    /// Send the laser's scan with each step that has a fresh one.
    #[serde(default)]
    pub scan: bool,
    /// Any table, passed through untouched in `hello`.
    #[serde(default)]
    #[schemars(with = "serde_json::Map<String, serde_json::Value>")]
    pub params: toml::Table,
    /// Filled in when the world loads: the absolute directory the command runs in, where
    /// its relative paths are taken from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dir: Option<String>,
    /// Filled in when the world loads: a digest (FNV-1a, 64 bits) of the command and of
    /// every file it names, so that a changed controller is never taken for the old one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub digest: Option<String>,
}

fn default_timeout() -> f64 {
    DEFAULT_REPLY_TIMEOUT_S
}

impl Default for ControllerSpec {
    fn default() -> Self {
        Self {
            command: Vec::new(),
            reply_timeout_s: DEFAULT_REPLY_TIMEOUT_S,
            scan: false,
            params: toml::Table::new(),
            dir: None,
            digest: None,
        }
    }
}

impl ControllerSpec {
    /// A controller that runs `command` (split as a shell would, run without one) from
    /// `dir`, the rest at its defaults.
    pub fn from_command_line(command: &str, dir: &Path) -> Result<Self, SpecError> {
        let words = shell_words::split(command)
            .map_err(|e| SpecError::new("command", format!("cannot split `{command}`: {e}")))?;
        let spec = Self {
            command: words,
            dir: Some(dir.display().to_string()),
            ..Self::default()
        };
        spec.check()?;
        Ok(spec)
    }

    /// Checks the spec, naming a field as its table does.
    pub fn check(&self) -> Result<(), SpecError> {
        match self.command.first() {
            None => {
                return Err(SpecError::new(
                    "command",
                    "give the program and its arguments, e.g. [\"python3\", \"my_law.py\"]",
                ))
            }
            Some(program) if program.is_empty() => {
                return Err(SpecError::new("command[0]", "the program's name is empty"))
            }
            Some(_) => {}
        }
        if let Some(i) = self.command.iter().position(|w| w.contains('\0')) {
            return Err(SpecError::new(
                format!("command[{i}]"),
                "an argument cannot hold a NUL byte",
            ));
        }
        within(
            "reply_timeout_s",
            self.reply_timeout_s,
            (1e-3, MAX_REPLY_TIMEOUT_S),
            "s",
        )?;
        Ok(())
    }

    /// The command as a person would type it (for messages).
    pub fn command_line(&self) -> String {
        shell_words::join(&self.command)
    }

    /// The directory the command runs in: `dir` if set, else `base`.
    pub fn working_dir(&self, base: &Path) -> PathBuf {
        self.dir
            .as_deref()
            .map_or_else(|| base.to_owned(), PathBuf::from)
    }

    /// This spec with `dir` (made absolute from `base`) and `digest` filled in.
    pub fn resolved(mut self, base: &Path) -> Self {
        let dir = self.working_dir(base);
        let dir = std::path::absolute(&dir).unwrap_or(dir);
        self.digest = Some(digest(&self.command, &dir));
        self.dir = Some(dir.display().to_string());
        self
    }
}

/// FNV-1a over the command's words and the bytes of every word that names a regular file
/// (relative to `dir`), each delimited: what identifies the controller that ran. Files
/// are read up to 64 MiB each; a program found on the PATH (`python3`) is named, not read.
fn digest(command: &[String], dir: &Path) -> String {
    const LIMIT: u64 = 64 << 20;
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for &b in bytes {
            hash ^= u64::from(b);
            hash = hash.wrapping_mul(0x0100_0000_01b3);
        }
    };
    for word in command {
        eat(word.as_bytes());
        eat(&[0]);
        let path = dir.join(word);
        if std::fs::metadata(&path).is_ok_and(|m| m.is_file() && m.len() <= LIMIT) {
            if let Ok(bytes) = std::fs::read(&path) {
                eat(&bytes);
                eat(&[1]);
            }
        }
    }
    format!("{hash:016x}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_command_line_is_split_as_a_shell_would_and_checked() {
        let dir = Path::new("/tmp");
        let spec = ControllerSpec::from_command_line("python3 'my law.py' --gain 2", dir).unwrap();
        assert_eq!(spec.command, ["python3", "my law.py", "--gain", "2"]);
        assert_eq!(spec.command_line(), "python3 'my law.py' --gain 2");
        assert!(ControllerSpec::from_command_line("", dir).is_err());
        assert!(ControllerSpec::from_command_line("python3 'unclosed", dir).is_err());
        let e = ControllerSpec {
            reply_timeout_s: 0.0,
            ..spec
        }
        .check()
        .unwrap_err();
        assert_eq!(e.field, "reply_timeout_s");
    }

    #[test]
    fn the_digest_follows_the_files_the_command_names() {
        let dir = std::env::temp_dir().join(format!("tracksim-digest-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("law.py"), "v = 1\n").unwrap();
        let command = vec!["python3".to_string(), "law.py".to_string()];
        let a = digest(&command, &dir);
        assert_eq!(a, digest(&command, &dir));
        std::fs::write(dir.join("law.py"), "v = 2\n").unwrap();
        assert_ne!(a, digest(&command, &dir), "the file changed");
        let other = vec![
            "python3".to_string(),
            "law.py".to_string(),
            "-k".to_string(),
        ];
        assert_ne!(digest(&command, &dir), digest(&other, &dir));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
