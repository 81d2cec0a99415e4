//! `tracksim replay`: a log read back into a run's report, tables, figures, and checks.
//!
//! The report is recomputed from the log itself: the `/control` messages are the run's
//! samples and `/run/summary` its counters, and the same code that judged the run judges
//! them, so the replayed RunReport equals the printed one in every field but
//! `wall_time_s`, which is 0: the wall clock is kept out of logs so that the same world
//! and seed give byte-identical files.

use crate::record::control::{SummaryMessage, WheelsMessage};
use crate::record::read::{read_from, Damage, LogContents, LoggedMessage};
use crate::record::topic;
use crate::record::LogProfile;
use crate::run::{judge, RunOutcome};
use crate::sim::{Sample, Trace};
use crate::world::{self, World, WorldError};
use std::collections::BTreeMap;
use std::io::Cursor;
use std::path::Path;

/// Why a log cannot be replayed.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The log cannot be opened or read.
    #[error("{path}: cannot read: {source}")]
    Io {
        /// The log's path.
        path: String,
        /// What the OS said.
        source: std::io::Error,
    },
    /// Nothing of a tracksim run survives in the log: no metadata, or no `/control` sample.
    #[error("{path}: {damage}; nothing of a tracksim run is readable")]
    Unreadable {
        /// The log's path.
        path: String,
        /// What is wrong with it, in one line.
        damage: String,
    },
    /// A folder that is not a bag directory of one MCAP file.
    #[error("{0}")]
    Bag(String),
    /// The path is not a regular file (a pipe, a device, a folder).
    #[error(
        "{path}: not a regular file (a pipe, a device or a folder): a log is read from a file"
    )]
    NotAFile {
        /// The path given for the log.
        path: String,
    },
    /// The log has no `tracksim` metadata record.
    #[error("{path}: no `tracksim` metadata: not a tracksim log")]
    NotTracksim {
        /// The log's path.
        path: String,
    },
    /// The world in the log's metadata does not load.
    #[error("{path}: the world in the log's metadata does not load: {source}")]
    BadWorld {
        /// The log's path.
        path: String,
        /// Why the world does not load.
        source: WorldError,
    },
    /// A telemetry message that is not valid JSON of its type.
    #[error("{path}: {topic} message at {t_s} s is not valid JSON for it: {reason}")]
    BadMessage {
        /// The log's path.
        path: String,
        /// Its topic (`/control`, `/run/summary`).
        topic: &'static str,
        /// Its log time, s of simulated time.
        t_s: f64,
        /// What is wrong with it.
        reason: String,
    },
    /// A file of the replay's output cannot be written.
    #[error("writing {path}: {source}")]
    Write {
        /// The file that cannot be written.
        path: String,
        /// What the OS said.
        source: std::io::Error,
    },
    /// Re-recording the run for `verify` failed.
    #[error("{0}")]
    Record(#[from] crate::record::RecordError),
    /// The log's world cannot be run here (a tracker this registry does not have).
    #[error("re-running the log: {0}")]
    Run(#[from] crate::run::RunError),
}

/// A log, read and understood.
pub struct Replay {
    /// Everything readable in the log.
    pub contents: LogContents,
    /// The log's world, from its metadata.
    pub world: World,
    /// The run judged again from the log's samples and counters (`wall_time_s` 0).
    pub outcome: RunOutcome,
}

/// What is lost from the damaged log `contents`.
fn damage_report(contents: &LogContents) -> crate::report::DamageReport {
    use crate::record::read::Damage;
    let found = contents
        .damage
        .iter()
        .map(|d| {
            let (kind, at_byte) = match d {
                Damage::NotMcap => ("not_mcap", 0),
                Damage::Truncated { at_byte } => ("truncated", *at_byte),
                Damage::Corrupt { at_byte, .. } => ("corrupt", *at_byte),
                Damage::TrailingData { at_byte, .. } => ("trailing_data", *at_byte),
            };
            crate::report::DamageFound {
                kind,
                at_byte,
                what: d.to_string(),
            }
        })
        .collect();
    let read = contents.messages.len() as u64;
    crate::report::DamageReport {
        found,
        chunks_read: contents.chunks_read,
        chunks_lost: contents
            .stated
            .map(|(_, chunks)| chunks.saturating_sub(contents.chunks_read)),
        messages_read: read,
        messages_lost: contents
            .stated
            .map(|(messages, _)| messages.saturating_sub(read)),
    }
}

fn secs(ns: u64) -> f64 {
    ns as f64 * 1e-9
}

/// Reads and judges the log at `path`, its world's names read through the built-in
/// registry. Damage after the metadata still gives a replay (of what came before it);
/// see `contents.damage`.
pub fn load(path: &Path) -> Result<Replay, ReplayError> {
    load_with(path, &crate::registry::Registry::shared_builtin())
}

/// [`load`], the world's names read through `registry` (a user's crate's: its trackers
/// can then be re-run by `verify`). A name it does not have is kept: the log is still
/// judged and summarised.
pub fn load_with(
    path: &Path,
    registry: &std::sync::Arc<crate::registry::Registry>,
) -> Result<Replay, ReplayError> {
    let (p, contents) = read(path)?;
    judge_contents(&p, contents, registry)
}

/// What is readable of the log at `path` (a file, or a bag directory's one MCAP), whether
/// or not it is a tracksim run's: what `--recover` writes. Returns the file's name too.
pub fn read(path: &Path) -> Result<(String, LogContents), ReplayError> {
    // A rosbag2 bag directory is read through the one MCAP it holds.
    let path =
        &crate::record::bag_dir::log_in(path).map_err(|e| ReplayError::Bag(e.to_string()))?;
    let p = path.display().to_string();
    // Opening a FIFO with no writer would block for ever; a device could be endless.
    if std::fs::metadata(path).is_ok_and(|m| !m.is_file()) {
        return Err(ReplayError::NotAFile { path: p });
    }
    let contents = crate::record::read::read_log(path).map_err(|source| ReplayError::Io {
        path: p.clone(),
        source,
    })?;
    Ok((p, contents))
}

/// A telemetry message of `topic`, decoded from its JSON.
fn telemetry<T: serde::de::DeserializeOwned>(
    p: &str,
    contents: &LogContents,
    topic: &'static str,
    m: &LoggedMessage,
) -> Result<T, ReplayError> {
    let bad = |reason: String| ReplayError::BadMessage {
        path: p.into(),
        topic,
        t_s: secs(m.log_time),
        reason,
    };
    let json = contents
        .json_of(m)
        .ok_or_else(|| bad("not a CDR std_msgs/msg/String".into()))?;
    serde_json::from_slice(&json).map_err(|e| bad(e.to_string()))
}

/// The replay of `contents`, read from the log named `p`: its world from the run's
/// metadata, its report recomputed from its samples.
pub fn judge_contents(
    p: &str,
    contents: LogContents,
    registry: &std::sync::Arc<crate::registry::Registry>,
) -> Result<Replay, ReplayError> {
    let Some(meta) = contents.run_metadata().map(std::borrow::Cow::into_owned) else {
        return Err(match contents.damage_text() {
            Some(damage) => ReplayError::Unreadable {
                path: p.into(),
                damage,
            },
            None => ReplayError::NotTracksim { path: p.into() },
        });
    };
    let name = meta
        .get("world_name")
        .cloned()
        .unwrap_or_else(|| "log".into());
    let text = meta.get("world").cloned().unwrap_or_default();
    let world = world::Loader::new(registry.clone())
        .for_logs()
        .parse(&name, &format!("{p} (metadata)"), &text)
        .map_err(|source| ReplayError::BadWorld {
            path: p.into(),
            source,
        })?;
    let mut samples: Vec<Sample> = Vec::new();
    for m in contents.on(topic::CONTROL) {
        samples.push(telemetry(p, &contents, topic::CONTROL, m)?);
    }
    let summary: Option<SummaryMessage> = match contents.on(topic::SUMMARY).next() {
        Some(m) => Some(telemetry(p, &contents, topic::SUMMARY, m)?),
        None => None,
    };
    let to_ticks = world::whole_ticks(world.to, world.dt).expect("validated world");
    // A log cut short has no summary: judge what it has, as an interrupted run.
    let summary = summary.unwrap_or_else(|| SummaryMessage {
        stats: Default::default(),
        odometry_drift_m: samples.last().map_or(0.0, |s| {
            (s.pose_in_odom.position() - s.pose_in_world.position()).norm()
        }),
        distance_driven_m: samples
            .windows(2)
            .map(|w| (w[1].pose_in_world.position() - w[0].pose_in_world.position()).norm())
            .sum(),
        map_cells: 0,
        scans: contents.on(topic::SCAN).count() as u64,
        ticks: samples.last().map_or(0, |s| s.tick),
        interrupted: true,
        controller_fault: None,
    });
    // A run whose controller failed before its first step has no sample, and says so.
    if samples.is_empty() && summary.controller_fault.is_none() {
        return Err(ReplayError::Unreadable {
            path: p.into(),
            damage: contents.damage_text().unwrap_or_else(|| {
                Damage::Truncated {
                    at_byte: contents.file_bytes,
                }
                .to_string()
            }),
        });
    }
    let trace = Trace {
        samples,
        counters: summary,
        dt: world.dt,
        to_ticks,
        controller: None,
    };
    let mut outcome = judge(&world, trace, 0.0);
    outcome.report.log = Some(p.to_string());
    // A damaged log's report is of what is intact, and says so in its status.
    if contents.is_damaged() {
        outcome.report.status = crate::report::Status::Damaged;
        outcome.report.damage = Some(damage_report(&contents));
    }
    Ok(Replay {
        contents,
        world,
        outcome,
    })
}

impl Replay {
    /// The human summary: the log, its topics, and the run's report.
    pub fn summary(&self) -> String {
        let c = &self.contents;
        let last = c.messages.iter().map(|m| m.log_time).max().unwrap_or(0);
        let mut s = format!(
            "log: {} bytes, {:.3} s of simulated time, {} messages\n",
            c.file_bytes,
            secs(last),
            c.messages.len()
        );
        if let Some(d) = c.damage_text() {
            s.push_str(&format!("DAMAGED: {d}; what follows is what is intact\n"));
        }
        for (topic, n) in c.counts() {
            s.push_str(&format!("  {topic:<18} {n:>8}\n"));
        }
        s.push_str(&self.outcome.report.summary());
        s
    }

    /// One CSV per telemetry topic (`control.csv`, `wheels.csv`) in `dir`.
    pub fn write_csv(&self, dir: &Path) -> Result<Vec<String>, ReplayError> {
        let werr = |path: &Path| {
            let path = path.display().to_string();
            move |source| ReplayError::Write {
                path: path.clone(),
                source,
            }
        };
        std::fs::create_dir_all(dir).map_err(werr(dir))?;
        let mut written = Vec::new();
        for (name, file) in [
            (topic::CONTROL, "control.csv"),
            (topic::WHEELS, "wheels.csv"),
        ] {
            let rows: Vec<BTreeMap<String, String>> = self
                .contents
                .on(name)
                .filter_map(|m| self.contents.json_of(m))
                .filter_map(|json| serde_json::from_slice::<serde_json::Value>(&json).ok())
                .map(|v| flatten(&v))
                .collect();
            if rows.is_empty() {
                continue;
            }
            let text = csv_of(&rows);
            let path = dir.join(file);
            crate::output::write_whole(&path, text).map_err(werr(&path))?;
            written.push(path.display().to_string());
        }
        Ok(written)
    }

    /// Re-runs the simulation from the log's metadata and compares every message, byte for
    /// byte. `Ok(None)` when identical; otherwise the first difference.
    ///
    /// A run whose tracker was an external controller is re-run open loop: the logged
    /// commands are played back at their steps (`control::PlaybackTracker`), so the
    /// controller is never started and need not be on this machine.
    pub fn verify(&self) -> Result<Option<String>, ReplayError> {
        let profile = LogProfile::of_header(&self.contents.profile);
        let mut options = crate::sim::SimOptions::default();
        if self.world.controller(self.world.tracker()).is_some() {
            let outputs = self
                .outcome
                .trace
                .samples
                .iter()
                .map(|s| (s.tick, s.out.clone()))
                .collect();
            let fault = self.outcome.trace.counters.controller_fault.clone();
            options.tracker = Some(Box::new(crate::control::PlaybackTracker::new(
                outputs, fault,
            )));
        }
        let format = crate::record::LogFormat {
            profile,
            // A ROS 2 log is re-recorded after the rosbag2 its own record names.
            ros_distro: self
                .contents
                .metadata(crate::record::ros2::bag::RECORD_NAME)
                .and_then(crate::record::RosDistro::of_record)
                .unwrap_or_default(),
        };
        let bytes = crate::run::record_to_memory_with(&self.world, options, format)?;
        let fresh =
            read_from(Cursor::new(&bytes), bytes.len() as u64).expect("reading memory cannot fail");
        // Topic by topic, each message in order (time and bytes): what a re-run and an
        // exported log guarantee; how topics interleave in the file is not compared.
        let (logged, rerun) = (per_topic(&self.contents), per_topic(&fresh));
        // The earliest difference over all topics: (time, what).
        let mut first: Option<(u64, String)> = None;
        let mut note = |t: u64, what: String| {
            if first.as_ref().is_none_or(|(t0, _)| t < *t0) {
                first = Some((t, what));
            }
        };
        let topics: std::collections::BTreeSet<&String> =
            logged.keys().chain(rerun.keys()).collect();
        for topic in topics {
            let (x, y) = (
                logged.get(topic).map_or(&[][..], Vec::as_slice),
                rerun.get(topic).map_or(&[][..], Vec::as_slice),
            );
            if let Some(k) = (0..x.len().min(y.len()))
                .find(|&k| x[k].log_time != y[k].log_time || x[k].data != y[k].data)
            {
                note(
                    x[k].log_time.min(y[k].log_time),
                    format!(
                        "{topic} message {k} differs: at {:.3} s in the log, {:.3} s re-run",
                        secs(x[k].log_time),
                        secs(y[k].log_time)
                    ),
                );
            } else if x.len() != y.len() {
                let extra = x.get(y.len()).or(y.get(x.len())).expect("one is longer");
                note(
                    extra.log_time,
                    format!(
                        "{topic}: the log has {} messages, the re-run {}; first unmatched at \
                         {:.3} s",
                        x.len(),
                        y.len(),
                        secs(extra.log_time)
                    ),
                );
            }
        }
        Ok(first.map(|(_, what)| what))
    }

    /// The `/wheels` messages, decoded, for the figures.
    pub fn wheels(&self) -> Vec<WheelsMessage> {
        self.contents
            .on(topic::WHEELS)
            .filter_map(|m| self.contents.json_of(m))
            .filter_map(|json| serde_json::from_slice(&json).ok())
            .collect()
    }
}

/// A log's messages by topic, in order.
fn per_topic(c: &LogContents) -> BTreeMap<String, Vec<&LoggedMessage>> {
    let mut topics: BTreeMap<String, Vec<&LoggedMessage>> = BTreeMap::new();
    for m in &c.messages {
        let topic = c.topic(m.channel_id).unwrap_or("?").to_string();
        topics.entry(topic).or_default().push(m);
    }
    topics
}

/// Flattened messages as CSV (RFC 4180, by the `csv` crate: a cell with a comma, a quote
/// or a line break is quoted), a column for every key any message has (the avoider's
/// appear only once it acts), in key order.
fn csv_of(rows: &[BTreeMap<String, String>]) -> Vec<u8> {
    let columns: std::collections::BTreeSet<&String> = rows.iter().flat_map(|r| r.keys()).collect();
    let write = || -> csv::Result<Vec<u8>> {
        let mut csv = csv::Writer::from_writer(Vec::new());
        csv.write_record(&columns)?;
        for r in rows {
            csv.write_record(columns.iter().map(|c| r.get(*c).map_or("", String::as_str)))?;
        }
        csv.into_inner().map_err(|e| e.into_error().into())
    };
    write().expect("CSV into memory cannot fail")
}

/// `{"a": 1, "b": {"c": 2}, "p": [3, 4]}` → `a = 1, b.c = 2, p.0 = 3, p.1 = 4`, as CSV
/// cells.
fn flatten(v: &serde_json::Value) -> BTreeMap<String, String> {
    fn walk(prefix: &str, v: &serde_json::Value, out: &mut BTreeMap<String, String>) {
        match v {
            serde_json::Value::Array(items) => {
                for (i, v) in items.iter().enumerate() {
                    walk(&format!("{prefix}.{i}"), v, out);
                }
            }
            serde_json::Value::Object(o) => {
                for (k, v) in o {
                    let key = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    walk(&key, v, out);
                }
            }
            serde_json::Value::Null => {
                out.insert(prefix.into(), String::new());
            }
            // Its text, not a JSON literal: the CSV quotes it where it must.
            serde_json::Value::String(text) => {
                out.insert(prefix.into(), text.clone());
            }
            other => {
                out.insert(prefix.into(), other.to_string());
            }
        }
    }
    let mut out = BTreeMap::new();
    walk("", v, &mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_csv_cell_with_a_comma_a_quote_or_a_line_break_reads_back_as_itself() {
        let nasty = "a, \"b\"\nc";
        let messages = [
            serde_json::json!({"t": 0.1, "note": nasty, "p": [1.5, -2]}),
            serde_json::json!({"t": 0.2, "extra": {"k": "x,y"}}),
        ];
        let rows: Vec<_> = messages.iter().map(flatten).collect();
        let bytes = csv_of(&rows);
        let mut reader = csv::Reader::from_reader(bytes.as_slice());
        let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
        assert_eq!(header, ["extra.k", "note", "p.0", "p.1", "t"]);
        let records: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
        assert_eq!(records.len(), 2);
        assert_eq!(&records[0][1], nasty);
        assert_eq!(&records[0][2], "1.5");
        assert_eq!(&records[1][0], "x,y");
        // A cell a message lacks is empty.
        assert_eq!(&records[1][1], "");
        // Plain cells are written as they were: no quotes where none are needed.
        assert!(String::from_utf8(bytes)
            .unwrap()
            .starts_with("extra.k,note,p.0,p.1,t\n"));
    }
}
