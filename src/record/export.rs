//! `replay LOG --export-ros2 OUT`: a Foxglove-profile log rewritten in the ROS 2 profile,
//! from the log alone.
//!
//! Each topic is rebuilt from what the log holds, as its declaration in [`super::topic`]
//! says: the poses, twists and commands from `/control` (the samples, logged exactly),
//! the scans from `/scan` (already on the logged range grid, so both profiles' ranges
//! agree), the map from `/map`, the events from `/events`, the telemetry as it is; the
//! plan and the static transform from the world in the metadata. Every topic's messages
//! then equal, byte for byte, those of the same run recorded with `--profile ros2`; only
//! their interleaving in the file differs, since the samples (`/control`) are logged a
//! control period after their time. A topic the table does not declare is refused, not
//! dropped: the export would silently lose it.

use super::control::{SummaryMessage, WheelsMessage};
use super::error::RecordError;
use super::profile::{Level, LogFormat, LogProfile, Profile, RosDistro};
use super::read::{LogContents, LoggedMessage};
use super::ros2::{self, Ros2};
use super::sink::{LogWrite, Sink};
use super::topic::{InRos2, Kind, Period, Topics, CONTROL, EVENTS, MAP, SCAN, SUMMARY, WHEELS};
use crate::map::MapGrid;
use crate::pose::Vec2;
use crate::sim::Sample;
use crate::world::World;
use prost::Message;
use std::collections::BTreeMap;

/// Why a log cannot be exported.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The log is in the ROS 2 profile already.
    #[error("already a ros2-profile log: nothing to export")]
    AlreadyRos2,
    /// The log is damaged (what is wrong, in one line): only a whole log is exported.
    #[error("{0}; export a whole log (`--recover OUT` first keeps what is readable)")]
    Damaged(String),
    /// A channel whose topic tracksim does not declare and that is not JSON telemetry with a
    /// JSON Schema.
    #[error("topic {topic} ({encoding}) is not one tracksim declares: the export would drop it")]
    Undeclared {
        /// The channel's topic.
        topic: String,
        /// Its message encoding.
        encoding: String,
    },
    /// A topic that only the ROS 2 profile has, in what should be a Foxglove-profile log.
    #[error("topic {0} is the ROS 2 profile's, not a Foxglove-profile log's")]
    NotFoxglove(String),
    /// A JSON topic declared at run time whose JSON Schema does not parse, or whose name is taken.
    #[error("topic {topic}: its JSON Schema is refused: {reason}")]
    BadSchema {
        /// The topic declared at run time.
        topic: String,
        /// What is wrong with its schema.
        reason: String,
    },
    /// A message that cannot be converted: undecodable, on an undeclared channel, or logged
    /// after the run's end.
    #[error("{topic} message at {t_s} s: {reason}")]
    BadMessage {
        /// The message's topic.
        topic: String,
        /// Its log time, s of simulated time.
        t_s: f64,
        /// What is wrong with it.
        reason: String,
    },
    /// Writing the ROS 2 log failed.
    #[error("{0}")]
    Record(#[from] RecordError),
}

/// Writes `contents` (a whole Foxglove-profile log of `world`) onto `out` in the ROS 2
/// profile. Returns the sink and the messages written per topic.
pub fn export_ros2<W: LogWrite>(
    contents: &LogContents,
    world: &World,
    out: W,
) -> Result<(W, BTreeMap<String, u64>), ExportError> {
    export_ros2_as(contents, world, out, RosDistro::default())
}

/// [`export_ros2`] following `distro`'s rosbag2 (its `rosbag2` record and type hashes).
pub fn export_ros2_as<W: LogWrite>(
    contents: &LogContents,
    world: &World,
    out: W,
    distro: RosDistro,
) -> Result<(W, BTreeMap<String, u64>), ExportError> {
    if contents.profile == Ros2::MCAP_PROFILE {
        return Err(ExportError::AlreadyRos2);
    }
    if let Some(damage) = contents.damage_text() {
        return Err(ExportError::Damaged(damage));
    }
    let topics = declared(contents)?;
    let mut sink = Sink::open(out, Ros2::MCAP_PROFILE)?;
    let format = LogFormat {
        profile: LogProfile::Ros2,
        ros_distro: distro,
    };
    let mut profile = Ros2::new(world, &format);
    profile.declare(&mut sink, &topics)?;
    for (name, metadata) in &contents.metadata {
        let record = mcap::records::Metadata {
            name: name.clone(),
            metadata: metadata.clone(),
        };
        sink.write_metadata(record)?;
    }
    profile.start(&mut sink)?;
    let dt_ns = (world.dt * 1e9).round() as u64;
    // The run's last tick: no message of the log may come after it, and the clock stops
    // there, however the log's times were altered.
    let last_tick = (world.duration / world.dt).round() as u64;
    let clock_ticks = profile.clock_ticks();
    let mut next_clock = clock_ticks;
    let mut export = Export {
        sink: &mut sink,
        profile: &mut profile,
        world,
    };
    for m in &contents.messages {
        let name = contents.topic(m.channel_id).unwrap_or("(no channel)");
        let bad = |reason: String| ExportError::BadMessage {
            topic: name.to_string(),
            t_s: m.log_time as f64 * 1e-9,
            reason,
        };
        if m.log_time > last_tick * dt_ns {
            return Err(bad("logged after the run's end".into()));
        }
        // The clock as the live recorder ticks it: every clock period up to this time.
        while next_clock <= last_tick && next_clock * dt_ns <= m.log_time {
            let ns = next_clock * dt_ns;
            export.profile.tick(export.sink, next_clock, ns)?;
            next_clock += clock_ticks;
        }
        let Some(topic) = topics.get(name) else {
            return Err(bad("on a channel the log does not declare".into()));
        };
        match &topic.kind {
            Kind::Json(_) => export.telemetry(name, m, &bad)?,
            Kind::Foxglove {
                ros2: InRos2::Direct(_) | InRos2::Renamed { .. },
                ..
            } => export.convert(name, m, &bad)?,
            // Rebuilt from other topics (the samples), or left out: the table says which.
            Kind::Foxglove { .. } => {}
            Kind::Ros2Only { .. } => return Err(ExportError::NotFoxglove(name.to_string())),
        }
    }
    // The clock to the run's last tick, as the live recorder wrote it.
    let ticks = contents
        .on(SUMMARY)
        .next()
        .and_then(|m| serde_json::from_slice::<SummaryMessage>(&m.data).ok())
        .map_or(0, |s| s.ticks.min(last_tick));
    while next_clock <= ticks {
        profile.tick(&mut sink, next_clock, next_clock * dt_ns)?;
        next_clock += clock_ticks;
    }
    profile.end(&mut sink)?;
    if let Some(pairs) = contents.run_metadata() {
        sink.attach_run_metadata(&pairs)?;
    }
    Ok(sink.finish::<W>()?)
}

/// The log's topics: the built-in ones, and the JSON topics its recorder declared at run
/// time, which the log's channels hold (JSON with a JSON Schema), declared again in the
/// same order. A channel of any other topic, or of one only the ROS 2 profile has, is
/// refused: its messages would be dropped.
fn declared(contents: &LogContents) -> Result<Topics, ExportError> {
    let mut topics = Topics::builtin();
    for channel in contents.channels.values() {
        let topic = &channel.topic;
        match topics.get(topic) {
            Some(t) if t.in_foxglove() => continue,
            Some(_) => return Err(ExportError::NotFoxglove(topic.clone())),
            None => {}
        }
        let schema = contents.schemas.get(&channel.schema_id);
        let Some(schema) =
            schema.filter(|s| channel.message_encoding == "json" && s.encoding == "jsonschema")
        else {
            return Err(ExportError::Undeclared {
                topic: topic.clone(),
                encoding: channel.message_encoding.clone(),
            });
        };
        let bad_schema = |reason: String| ExportError::BadSchema {
            topic: topic.clone(),
            reason,
        };
        let json = serde_json::from_slice(&schema.data).map_err(|e| bad_schema(e.to_string()))?;
        topics
            .declare_json(topic.clone(), schema.name.clone(), json, Period::AsRecorded)
            .map_err(|e| bad_schema(e.to_string()))?;
    }
    Ok(topics)
}

/// A Foxglove topic that export converts message by message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Conversion {
    Scan,
    Map,
    Event,
}

/// How export converts the messages of `topic`, one the ROS 2 profile writes directly or
/// under another name.
fn conversion(topic: &str) -> Option<Conversion> {
    match topic {
        SCAN => Some(Conversion::Scan),
        MAP => Some(Conversion::Map),
        EVENTS => Some(Conversion::Event),
        _ => None,
    }
}

/// The ROS 2 log being written, and what its messages are made from.
struct Export<'a> {
    sink: &'a mut Sink,
    profile: &'a mut Ros2,
    world: &'a World,
}

type Bad<'a> = dyn Fn(String) -> ExportError + 'a;

impl Export<'_> {
    /// A telemetry message, checked and passed through; a sample also makes the topics
    /// rebuilt from it.
    fn telemetry(&mut self, name: &str, m: &LoggedMessage, bad: &Bad) -> Result<(), ExportError> {
        match name {
            CONTROL => {
                let sample: Sample = telemetry(m, bad)?;
                self.profile.sample(self.sink, m.log_time, &sample)?;
            }
            WHEELS => {
                let _: WheelsMessage = telemetry(m, bad)?;
            }
            SUMMARY => {
                let _: SummaryMessage = telemetry(m, bad)?;
            }
            _ => {
                let _: serde_json::Value = telemetry(m, bad)?;
            }
        }
        let json = utf8(m, bad)?;
        Ok(self.profile.telemetry(self.sink, name, m.log_time, json)?)
    }

    /// A message of a topic the ROS 2 profile writes directly or renamed.
    fn convert(&mut self, name: &str, m: &LoggedMessage, bad: &Bad) -> Result<(), ExportError> {
        let ns = m.log_time;
        let data = m.data.as_slice();
        let undecodable = |e: prost::DecodeError| bad(format!("does not decode: {e}"));
        match conversion(name) {
            Some(Conversion::Scan) => {
                let scan = foxglove::messages::LaserScan::decode(data).map_err(undecodable)?;
                // Foxglove's NaN (no return) is REP-117's +inf.
                let ranges = scan
                    .ranges
                    .iter()
                    .map(|&r| if r.is_nan() { f32::INFINITY } else { r as f32 })
                    .collect();
                let scan = ros2::laser_scan(ns, self.world, ranges);
                ros2::cdr::write(self.sink, SCAN, ns, &scan)?;
            }
            Some(Conversion::Event) => {
                let log = foxglove::messages::Log::decode(data).map_err(undecodable)?;
                let level = Level::try_from(log.level).unwrap_or(Level::Info);
                self.profile.event(self.sink, ns, level, log.message)?;
            }
            Some(Conversion::Map) => {
                let grid = foxglove::messages::Grid::decode(data).map_err(undecodable)?;
                let grid = map_of_grid(&grid)
                    .ok_or_else(|| bad("does not decode: not a grid of the obstacle map".into()))?;
                self.profile.map(self.sink, ns, &grid)?;
            }
            None => return Err(bad("no conversion to ROS 2 is written for it".into())),
        }
        Ok(())
    }
}

/// A telemetry message of the log decoded as a `T`, to refuse one that is not.
fn telemetry<T: serde::de::DeserializeOwned>(
    m: &LoggedMessage,
    bad: &Bad,
) -> Result<T, ExportError> {
    serde_json::from_slice(&m.data).map_err(|e| bad(format!("does not decode: {e}")))
}

fn utf8<'a>(m: &'a LoggedMessage, bad: &Bad) -> Result<&'a str, ExportError> {
    std::str::from_utf8(&m.data).map_err(|e| bad(format!("does not decode: {e}")))
}

/// The obstacle map back from its Foxglove Grid (one UINT8 cell a byte, row-major).
fn map_of_grid(grid: &foxglove::messages::Grid) -> Option<MapGrid> {
    let columns = grid.column_count as usize;
    let corner = grid.pose.as_ref()?.position.as_ref()?;
    let cell_m = grid.cell_size.as_ref()?.x;
    if columns == 0 || grid.cell_stride != 1 || grid.row_stride as usize != columns {
        return None;
    }
    if !grid.data.len().is_multiple_of(columns) {
        return None;
    }
    Some(MapGrid {
        corner: Vec2::new(corner.x, corner.y),
        cell_m,
        columns,
        rows: grid.data.len() / columns,
        occupied: grid.data.iter().map(|&v| v != 0).collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_topic_the_ros2_profile_writes_from_its_own_messages_is_converted() {
        for t in Topics::builtin().iter() {
            let converted = matches!(
                t.kind,
                Kind::Foxglove {
                    ros2: InRos2::Direct(_) | InRos2::Renamed { .. },
                    ..
                }
            );
            assert_eq!(conversion(&t.name).is_some(), converted, "{}", t.name);
        }
    }
}
