//! The recorder: an [`Observer`] of the simulation loop that writes every run to MCAP.
//!
//! Chunked, zstd-compressed, with CRCs; flushed (the open chunk closed and written) every
//! simulated second, so a killed run keeps all but its last second. Time stamps are
//! simulated time (tick · dt in ns), never the wall clock, so the same world and seed give
//! the same bytes. The run's wall time is therefore not in the log at all.

use super::control::{SummaryMessage, WheelsMessage};
use super::topics;
use crate::pose::Vec2;
use crate::report::RunReport;
use crate::sensors::laser::Scan;
use crate::sim::{Observer, Sample, SimState, Trace};
use crate::world::World;
use foxglove::Encode;
use mcap::records::{MessageHeader, Metadata};
use std::collections::BTreeMap;
use std::io::{Seek, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Everything the recorder can fail at: the file system, or MCAP encoding.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error("writing the log: {0}")]
    Mcap(#[from] mcap::McapError),
    #[error("writing the log: {0}")]
    Io(#[from] std::io::Error),
}

/// The topics, in the order their channels are declared.
pub const TOPICS: &[&str] = &[
    "/tf",
    "/pose/truth",
    "/pose/odom",
    "/pose/reference",
    "/scan",
    "/scene",
    "/map",
    "/control",
    "/wheels",
    "/events",
    "/run/summary",
];

struct Channels {
    ids: BTreeMap<&'static str, u16>,
}

/// Writes one run. Create it before the run, hand it to the loop, then [`Recorder::finish`].
pub struct Recorder<W: Write + Seek> {
    writer: Option<mcap::Writer<W>>,
    channels: Channels,
    sequence: u32,
    /// Messages written per topic.
    pub counts: BTreeMap<&'static str, u64>,
    world: World,
    dt_ns: u64,
    flush_ticks: u64,
    path: Vec<Vec2>,
    /// Points of `path` already sent, and path entities sent.
    path_sent: usize,
    path_updates: u64,
    /// Map cells at the last `/map`.
    map_cells_sent: usize,
    collisions_logged: usize,
    goal_logged: bool,
    freeze_logged: bool,
    stop: Option<Arc<AtomicBool>>,
    error: Option<RecordError>,
    /// Reused for every message's encoding.
    buffer: Vec<u8>,
}

/// Simulated nanoseconds of `tick`.
fn log_time(tick: u64, dt_ns: u64) -> u64 {
    tick * dt_ns
}

impl<W: Write + Seek> Recorder<W> {
    /// Starts a log of `world` on `sink`; `stop` (set by Ctrl-C) ends the run early.
    pub fn new(world: &World, sink: W, stop: Option<Arc<AtomicBool>>) -> Result<Self, RecordError> {
        let options = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .chunk_size(Some(4 * 1024 * 1024))
            // One thread: a run is one core's work, and the bytes must not depend on the
            // machine. Level 1: the logs are small anyway, and time matters more.
            .compression_threads(0)
            .compression_level(1)
            .library(format!("tracksim {}", env!("CARGO_PKG_VERSION")))
            .profile("");
        let mut writer = options.create(sink)?;
        let mut ids = BTreeMap::new();
        fn add_foxglove<W: Write + Seek>(
            writer: &mut mcap::Writer<W>,
            ids: &mut BTreeMap<&'static str, u16>,
            topic: &'static str,
            schema: Option<foxglove::Schema>,
        ) -> Result<(), RecordError> {
            let schema = schema.expect("well-known schemas have one");
            let sid = writer.add_schema(&schema.name, &schema.encoding, &schema.data)?;
            ids.insert(
                topic,
                writer.add_channel(sid, topic, "protobuf", &BTreeMap::new())?,
            );
            Ok(())
        }
        use foxglove::messages::{FrameTransforms, Grid, LaserScan, Log, PoseInFrame, SceneUpdate};
        add_foxglove(&mut writer, &mut ids, "/tf", FrameTransforms::get_schema())?;
        for topic in ["/pose/truth", "/pose/odom", "/pose/reference"] {
            add_foxglove(&mut writer, &mut ids, topic, PoseInFrame::get_schema())?;
        }
        add_foxglove(&mut writer, &mut ids, "/scan", LaserScan::get_schema())?;
        add_foxglove(&mut writer, &mut ids, "/scene", SceneUpdate::get_schema())?;
        add_foxglove(&mut writer, &mut ids, "/map", Grid::get_schema())?;
        for (topic, title, schema) in [
            (
                "/control",
                "tracksim.Control",
                super::control::control_schema(),
            ),
            (
                "/wheels",
                "tracksim.Wheels",
                super::control::wheels_schema(),
            ),
            (
                "/run/summary",
                "tracksim.Summary",
                super::control::summary_schema(),
            ),
        ] {
            let data = serde_json::to_vec(&schema).expect("a schema serialises");
            let sid = writer.add_schema(title, "jsonschema", &data)?;
            ids.insert(
                topic,
                writer.add_channel(sid, topic, "json", &BTreeMap::new())?,
            );
        }
        add_foxglove(&mut writer, &mut ids, "/events", Log::get_schema())?;

        let mut meta = BTreeMap::new();
        meta.insert("world".to_string(), world.to_toml());
        meta.insert("world_name".to_string(), world.name.clone());
        meta.insert("seed".to_string(), world.seed.to_string());
        meta.insert("plant".to_string(), world.plant.name().to_string());
        meta.insert(
            "tracksim_version".to_string(),
            env!("CARGO_PKG_VERSION").to_string(),
        );
        writer.write_metadata(&Metadata {
            name: "tracksim".into(),
            metadata: meta,
        })?;
        let dt_ns = (world.dt * 1e9).round() as u64;
        let mut recorder = Self {
            writer: Some(writer),
            channels: Channels { ids },
            sequence: 0,
            counts: TOPICS.iter().map(|t| (*t, 0)).collect(),
            world: world.clone(),
            dt_ns,
            flush_ticks: (1.0 / world.dt).round() as u64,
            path: Vec::new(),
            path_sent: 0,
            path_updates: 0,
            map_cells_sent: 0,
            collisions_logged: 0,
            goal_logged: false,
            freeze_logged: false,
            stop,
            error: None,
            buffer: Vec::with_capacity(4096),
        };
        recorder.write_proto("/scene", 0, &topics::static_scene(world, 0))?;
        Ok(recorder)
    }

    fn write_raw(
        &mut self,
        topic: &'static str,
        time_ns: u64,
        data: &[u8],
    ) -> Result<(), RecordError> {
        let channel_id = self.channels.ids[topic];
        self.sequence += 1;
        let header = MessageHeader {
            channel_id,
            sequence: self.sequence,
            log_time: time_ns,
            publish_time: time_ns,
        };
        if let Some(w) = self.writer.as_mut() {
            w.write_to_known_channel(&header, data)?;
        }
        *self.counts.get_mut(topic).expect("declared topic") += 1;
        Ok(())
    }

    fn write_proto(
        &mut self,
        topic: &'static str,
        time_ns: u64,
        message: &impl Encode,
    ) -> Result<(), RecordError> {
        let mut buf = std::mem::take(&mut self.buffer);
        buf.clear();
        message.encode(&mut buf).expect("a Vec grows as needed");
        let result = self.write_raw(topic, time_ns, &buf);
        self.buffer = buf;
        result
    }

    fn write_json(
        &mut self,
        topic: &'static str,
        time_ns: u64,
        message: &impl serde::Serialize,
    ) -> Result<(), RecordError> {
        let mut buf = std::mem::take(&mut self.buffer);
        buf.clear();
        serde_json::to_writer(&mut buf, message).expect("telemetry serialises");
        let result = self.write_raw(topic, time_ns, &buf);
        self.buffer = buf;
        result
    }

    fn event(
        &mut self,
        time_ns: u64,
        level: topics::Level,
        text: String,
    ) -> Result<(), RecordError> {
        self.write_proto("/events", time_ns, &topics::log(time_ns, level, text))
    }

    /// Keeps the first error; the run goes on, and `finish` reports it.
    fn keep(&mut self, result: Result<(), RecordError>) {
        if let Err(e) = result {
            self.error.get_or_insert(e);
        }
    }

    fn write_sample(&mut self, s: &Sample) -> Result<(), RecordError> {
        let t = log_time(s.tick, self.dt_ns);
        self.write_json("/control", t, s)
    }

    fn on_sample_inner(&mut self, sample: &Sample) -> Result<(), RecordError> {
        let t = log_time(sample.tick, self.dt_ns);
        let laser = self.world.laser;
        self.write_proto("/tf", t, &topics::transforms(t, sample, laser.as_ref()))?;
        self.write_proto(
            "/pose/truth",
            t,
            &topics::pose_in_frame(t, "world", sample.pose_in_world),
        )?;
        self.write_proto(
            "/pose/odom",
            t,
            &topics::pose_in_frame(t, "odom", sample.pose_in_odom),
        )?;
        let reference = crate::pose::Pose::new(
            sample.reference.position.x,
            sample.reference.position.y,
            sample.reference.heading,
        );
        self.write_proto(
            "/pose/reference",
            t,
            &topics::pose_in_frame(t, "world", reference),
        )?;
        self.path.push(sample.pose_in_world.position());
        let c = &self.world.criteria;
        if let (Some(tol), Some(goal), false) = (
            c.goal_tolerance_m,
            self.world.reference.end_point(),
            self.goal_logged,
        ) {
            if (sample.pose_in_world.position() - goal).norm() <= tol {
                self.goal_logged = true;
                self.event(
                    t,
                    topics::Level::Info,
                    format!("goal reached at t = {:.2} s", sample.t),
                )?;
            }
        }
        if let (Some(at), false) = (self.world.reference.freeze_at, self.freeze_logged) {
            if sample.t >= at {
                self.freeze_logged = true;
                self.event(
                    t,
                    topics::Level::Info,
                    format!("reference frozen at t = {at} s"),
                )?;
            }
        }
        Ok(())
    }

    fn on_tick_inner(&mut self, tick: u64, state: &SimState) -> Result<(), RecordError> {
        let plant = state.plant.as_ref();
        let now = tick + 1;
        let t = log_time(now, self.dt_ns);
        if now.is_multiple_of(self.world.pid_ticks * WHEELS_EVERY_CYCLES) {
            if let Some([right, left]) = plant.wheels() {
                let secs = now as f64 * self.world.dt;
                self.write_json(
                    "/wheels",
                    t,
                    &WheelsMessage {
                        t: secs,
                        right: to_log_resolution(right),
                        left: to_log_resolution(left),
                    },
                )?;
            }
        }
        let collisions = state.collision_count() as usize;
        if collisions > self.collisions_logged {
            let log = state.stats().collision_log;
            for c in &log[self.collisions_logged..] {
                self.event(
                    t,
                    topics::Level::Warning,
                    format!("collision with {} at t = {:.3} s", c.with, c.t),
                )?;
            }
            self.collisions_logged = collisions;
        }
        if now.is_multiple_of(self.flush_ticks) {
            self.write_scene(t, state)?;
            if let Some(w) = self.writer.as_mut() {
                w.flush()?;
            }
        }
        Ok(())
    }

    /// The scene as of `t`: walls and boxes again (a seek shows them), movable boxes where
    /// they are, the path since the last update, and the map if it grew.
    fn write_scene(&mut self, t: u64, state: &SimState) -> Result<(), RecordError> {
        let poses = state.scene().map(|s| s.obstacle_poses());
        let from = self.path_sent.saturating_sub(1);
        // One message: a viewer that seeks shows the latest message of a topic, which
        // then holds the walls and boxes as well as what moved.
        let mut update = topics::static_scene(&self.world, t);
        update.entities.extend(
            topics::moving_scene(
                &self.world,
                t,
                poses.as_deref(),
                self.path_updates,
                &self.path[from..],
            )
            .entities,
        );
        self.write_proto("/scene", t, &update)?;
        self.path_updates += 1;
        self.path_sent = self.path.len();
        if state.map.len() > self.map_cells_sent {
            if let Some(grid) = state.map.grid() {
                self.write_proto("/map", t, &topics::map_grid(t, &grid))?;
            }
            self.map_cells_sent = state.map.len();
        }
        Ok(())
    }

    /// Ends the log: the summary and the verdicts. Returns the sink and the messages
    /// written per topic.
    pub fn finish(
        mut self,
        trace: &Trace,
        report: &RunReport,
    ) -> Result<(W, BTreeMap<&'static str, u64>), RecordError> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        let t = log_time(trace.ticks, self.dt_ns);
        let summary = SummaryMessage {
            stats: trace.stats.clone(),
            odometry_drift_m: trace.odometry_drift_m,
            distance_driven_m: trace.distance_driven_m,
            map_cells: trace.map_cells,
            scans: trace.scans,
            ticks: trace.ticks,
            interrupted: trace.interrupted,
        };
        self.write_json("/run/summary", t, &summary)?;
        for v in &report.criteria {
            let (level, verdict) = if v.pass {
                (topics::Level::Info, "pass")
            } else {
                (topics::Level::Error, "FAIL")
            };
            let value = v
                .value
                .map_or("not measured".to_string(), |x| format!("{x}"));
            self.event(
                t,
                level,
                format!(
                    "criterion {}: {verdict} ({value}, limit {})",
                    v.name, v.limit
                ),
            )?;
        }
        let mut writer = self.writer.take().expect("finished once");
        writer.finish()?;
        Ok((writer.into_inner(), self.counts))
    }
}

impl<W: Write + Seek> Observer for Recorder<W> {
    fn on_sample(&mut self, sample: &Sample, _state: &SimState) {
        let r = self.on_sample_inner(sample);
        self.keep(r);
    }

    fn on_sample_complete(&mut self, sample: &Sample) {
        let r = self.write_sample(sample);
        self.keep(r);
    }

    fn on_scan(&mut self, scan: &Scan, _state: &SimState) {
        let t = (scan.t * 1e9).round() as u64;
        let r = self.write_proto("/scan", t, &topics::laser_scan(t, scan));
        self.keep(r);
    }

    fn on_tick(&mut self, tick: u64, state: &SimState) {
        let r = self.on_tick_inner(tick, state);
        self.keep(r);
    }

    fn on_end(&mut self, state: &SimState) {
        // What the last whole second did not send: the final sample's point (taken after
        // the last tick), the last part-second of path and map.
        if self.path.len() > self.path_sent || state.map.len() > self.map_cells_sent {
            let now = state
                .tick
                .min((self.world.duration / self.world.dt).round() as u64);
            let r = self.write_scene(log_time(now, self.dt_ns), state);
            self.keep(r);
        }
    }

    fn should_stop(&self) -> bool {
        self.stop
            .as_ref()
            .is_some_and(|s| s.load(Ordering::Relaxed))
            || self.error.is_some()
    }
}

/// Servo cycles per `/wheels` message: 4, 20 ms on the Pioneer, still ten samples across
/// the servo's 0.15–0.25 s lag. Every cycle (200 a second) was half a lab log, most of it
/// MCAP's per-message records and index entries rather than data.
pub const WHEELS_EVERY_CYCLES: u64 = 4;

/// Significant digits a wheel's telemetry keeps in the log: 6, finer than an encoder
/// count (1/19 900 of a turn) and far shorter than a full double's 17.
const WHEEL_DIGITS: usize = 6;

/// `w` rounded to [`WHEEL_DIGITS`] significant digits.
fn to_log_resolution(w: crate::plant::WheelTelemetry) -> crate::plant::WheelTelemetry {
    let round = |x: f64| -> f64 { format!("{x:.*e}", WHEEL_DIGITS - 1).parse().unwrap_or(x) };
    crate::plant::WheelTelemetry {
        target_omega: round(w.target_omega),
        omega: round(w.omega),
        torque: round(w.torque),
        slip: round(w.slip),
    }
}
