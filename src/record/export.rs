//! `replay LOG --export-ros2 OUT`: a Foxglove-profile log rewritten in the ROS 2 profile,
//! from the log alone.
//!
//! Each topic is rebuilt from what the log holds: the poses, twists and commands from
//! `/control` (the samples, logged exactly), the scans from `/scan` (already on the logged
//! range grid, so both profiles' ranges agree), the map from `/map`, the events from
//! `/events`, the telemetry as it is; the plan and the static transform from the world in
//! the metadata. Every topic's messages then equal, byte for byte, those of the same run
//! recorded with `--profile ros2`; only their interleaving in the file differs, since the
//! samples (`/control`) are logged a control period after their time.

use super::control::{SummaryMessage, WheelsMessage};
use super::error::RecordError;
use super::profile::{Level, Profile};
use super::read::{LogContents, LoggedMessage};
use super::ros2::{self, Ros2};
use super::sink::{LogWrite, Sink};
use super::topic::{Topics, CONTROL, EVENTS, MAP, SCAN, SUMMARY, WHEELS};
use crate::map::MapGrid;
use crate::pose::Vec2;
use crate::sim::Sample;
use crate::world::World;
use prost::Message;
use std::collections::BTreeMap;

/// Why a log cannot be exported.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    #[error("already a ros2-profile log: nothing to export")]
    AlreadyRos2,
    #[error("{0}; export a whole log (`--recover OUT` first keeps what is readable)")]
    Damaged(String),
    #[error("{topic} message at {t_s} s does not decode: {reason}")]
    BadMessage {
        topic: &'static str,
        t_s: f64,
        reason: String,
    },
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
    if contents.profile == Ros2::MCAP_PROFILE {
        return Err(ExportError::AlreadyRos2);
    }
    if let Some(damage) = contents.damage_text() {
        return Err(ExportError::Damaged(damage));
    }
    let mut sink = Sink::open(out, Ros2::MCAP_PROFILE)?;
    let mut profile = Ros2::new(world);
    profile.declare(&mut sink, &Topics::builtin())?;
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
    for m in &contents.messages {
        let Some(name) = contents.topic(m.channel_id) else {
            continue;
        };
        let ns = m.log_time;
        let bad = |topic: &'static str, reason: String| ExportError::BadMessage {
            topic,
            t_s: ns as f64 * 1e-9,
            reason,
        };
        if ns > last_tick * dt_ns {
            return Err(bad("log time", "after the run's end".into()));
        }
        // The clock as the live recorder ticks it: every clock period up to this time.
        while next_clock <= last_tick && next_clock * dt_ns <= ns {
            profile.tick(&mut sink, next_clock, next_clock * dt_ns)?;
            next_clock += clock_ticks;
        }
        match name {
            CONTROL => {
                let sample: Sample = telemetry(m, CONTROL, &bad)?;
                profile.sample(&mut sink, ns, &sample)?;
                profile.telemetry(&mut sink, CONTROL, ns, utf8(m, CONTROL, &bad)?)?;
            }
            WHEELS => {
                telemetry::<WheelsMessage>(m, WHEELS, &bad)?;
                profile.telemetry(&mut sink, WHEELS, ns, utf8(m, WHEELS, &bad)?)?;
            }
            SUMMARY => {
                telemetry::<SummaryMessage>(m, SUMMARY, &bad)?;
                let json = utf8(m, SUMMARY, &bad)?;
                profile.telemetry(&mut sink, SUMMARY, ns, json)?;
            }
            SCAN => {
                let scan = foxglove::messages::LaserScan::decode(m.data.as_slice())
                    .map_err(|e| bad(SCAN, e.to_string()))?;
                // Foxglove's NaN (no return) is REP-117's +inf.
                let ranges = scan
                    .ranges
                    .iter()
                    .map(|&r| if r.is_nan() { f32::INFINITY } else { r as f32 })
                    .collect();
                ros2::cdr::write(&mut sink, SCAN, ns, &ros2::laser_scan(ns, world, ranges))?;
            }
            EVENTS => {
                let log = foxglove::messages::Log::decode(m.data.as_slice())
                    .map_err(|e| bad(EVENTS, e.to_string()))?;
                let level = Level::try_from(log.level).unwrap_or(Level::Info);
                profile.event(&mut sink, ns, level, log.message)?;
            }
            MAP => {
                let grid = foxglove::messages::Grid::decode(m.data.as_slice())
                    .map_err(|e| bad(MAP, e.to_string()))?;
                let grid = map_of_grid(&grid).ok_or_else(|| bad(MAP, "malformed".into()))?;
                profile.map(&mut sink, ns, &grid)?;
            }
            // Rebuilt from the samples (/tf, poses) or Foxglove's alone (/scene).
            _ => {}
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
    Ok(sink.finish::<W>()?)
}

/// A telemetry message of the log decoded as a `T`, to refuse one that is not.
fn telemetry<T: serde::de::DeserializeOwned>(
    m: &LoggedMessage,
    topic: &'static str,
    bad: &impl Fn(&'static str, String) -> ExportError,
) -> Result<T, ExportError> {
    serde_json::from_slice(&m.data).map_err(|e| bad(topic, e.to_string()))
}

fn utf8<'a>(
    m: &'a LoggedMessage,
    topic: &'static str,
    bad: &impl Fn(&'static str, String) -> ExportError,
) -> Result<&'a str, ExportError> {
    std::str::from_utf8(&m.data).map_err(|e| bad(topic, e.to_string()))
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
