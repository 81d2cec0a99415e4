//! The recorder: an [`Observer`] of the simulation loop that writes every run to MCAP.
//!
//! Chunked, zstd-compressed, with CRCs; flushed (the open chunk closed and written) every
//! simulated second, on the log's writer thread ([`super::pipe`]), so a killed run keeps
//! all but its last seconds: the one being simulated, and at most one queued and one
//! being written when the disk is slower than the run (usually none). Time stamps are
//! simulated time (tick · dt in ns), never the wall clock, so the same world and seed give
//! the same bytes. The run's wall time is therefore not in the log at all.

use super::control::{SummaryMessage, WheelsMessage};
use super::error::RecordError;
use super::pipe::{Entry, Pipe};
use super::profile::{Level, Profile};
use super::sink::{LogWrite, Sink};
use super::topic::{Kind, Topics, WHEELS_EVERY_CYCLES};
use crate::report::RunReport;
use crate::sensors::laser::Scan;
use crate::sim::{Observer, Sample, SimState, Trace};
use crate::world::World;
use mcap::records::Metadata;
use std::collections::BTreeMap;
use std::marker::PhantomData;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Writes one run in profile `P`, which the caller names (`Recorder::<_, Foxglove>`): the
/// schedule knows no profile. Create it before the run, hand it to the loop, then
/// [`Recorder::finish`].
pub struct Recorder<W: LogWrite, P: Profile> {
    pipe: Pipe<P>,
    /// What the log is written to, handed back by [`Recorder::finish`].
    out: PhantomData<fn() -> W>,
    world: World,
    dt_ns: u64,
    flush_ticks: u64,
    /// Ticks between hand-overs to the writer for a live view (none without one).
    live_ticks: Option<u64>,
    collisions_logged: usize,
    /// Map cells at the last map sent.
    map_cells_sent: usize,
    goal_logged: bool,
    freeze_logged: bool,
    stop: Option<Arc<AtomicBool>>,
    error: Option<RecordError>,
    /// The log's topics, to take JSON messages only for JSON topics.
    topics: Topics,
    /// The probes among them: name, ticks between messages, what each reads.
    probes: Vec<(super::topic::Name, u64, super::topic::Probe)>,
}

/// The built-in topics and, for each `[sensors.NAME]` of `world`, its `/sensors/NAME`
/// with the JSON Schema of its readings, from the sensor's registry entry.
pub fn sensor_topics(world: &World) -> Result<Topics, RecordError> {
    let mut topics = Topics::builtin();
    for name in world.file().sensors.keys() {
        let Some(entry) = world.registry().sensor(name) else {
            continue;
        };
        topics.declare_json(
            entry.topic(),
            format!("tracksim.sensors.{name}"),
            entry.reading_schema(),
            super::topic::Period::AsRecorded,
        )?;
    }
    Ok(topics)
}

/// The probe topics of `topics` with their periods in ticks of `world`'s clock.
fn probes_of(
    topics: &Topics,
    world: &World,
) -> Vec<(super::topic::Name, u64, super::topic::Probe)> {
    topics
        .iter()
        .filter_map(|t| match &t.kind {
            Kind::Json(json) => {
                let probe = json.probe?;
                Some((
                    t.name.clone(),
                    super::topic::Probe::ticks(t.period, world)?,
                    probe,
                ))
            }
            _ => None,
        })
        .collect()
}

/// Simulated nanoseconds of `tick`.
fn log_time(tick: u64, dt_ns: u64) -> u64 {
    tick * dt_ns
}

impl<W: LogWrite, P: Profile> Recorder<W, P> {
    /// Starts a log of `world` in profile `P` on `sink`, with the built-in topics and one
    /// JSON topic per sensor of the world's registry (`/sensors/NAME`); `stop` (set by
    /// Ctrl-C) ends the run early.
    pub fn start(
        world: &World,
        sink: W,
        stop: Option<Arc<AtomicBool>>,
    ) -> Result<Self, RecordError> {
        Self::start_with(world, sensor_topics(world)?, sink, stop)
    }

    /// [`Recorder::start`] written as `format` says (the ROS 2 distribution's rosbag2),
    /// and published on a live view as it is written, if `live` is given.
    pub fn start_as(
        world: &World,
        sink: W,
        stop: Option<Arc<AtomicBool>>,
        format: &super::LogFormat,
        live: Option<super::live::Mirror>,
    ) -> Result<Self, RecordError> {
        Self::start_formatted(world, sensor_topics(world)?, sink, stop, format, live)
    }

    /// [`Recorder::start`] with `topics`: the built-in ones and the JSON topics declared
    /// at run time ([`Topics::declare_json`]), whose messages [`Recorder::json`] takes.
    pub fn start_with(
        world: &World,
        topics: Topics,
        sink: W,
        stop: Option<Arc<AtomicBool>>,
    ) -> Result<Self, RecordError> {
        Self::start_formatted(world, topics, sink, stop, &Default::default(), None)
    }

    fn start_formatted(
        world: &World,
        topics: Topics,
        sink: W,
        stop: Option<Arc<AtomicBool>>,
        format: &super::LogFormat,
        live: Option<super::live::Mirror>,
    ) -> Result<Self, RecordError> {
        let mut sink = Sink::open(sink, P::MCAP_PROFILE)?;
        // Handed over more often when watched, so the view moves smoothly; what is
        // written, and when a chunk closes, is the same.
        let live_ticks = live
            .is_some()
            .then(|| ((super::live::LIVE_EVERY_S / world.dt).round() as u64).max(1));
        if let Some(live) = live {
            sink.mirror_to(live);
        }
        let mut profile = P::new(world, format);
        profile.declare(&mut sink, &topics)?;
        sink.write_metadata(run_metadata(world))?;
        profile.start(&mut sink)?;
        let dt_ns = (world.dt * 1e9).round() as u64;
        Ok(Self {
            pipe: Pipe::start(sink, profile, dt_ns)?,
            out: PhantomData,
            world: world.clone(),
            dt_ns,
            // Every simulated second, or every tick where a tick is longer than that.
            flush_ticks: ((1.0 / world.dt).round() as u64).max(1),
            live_ticks,
            collisions_logged: 0,
            map_cells_sent: 0,
            goal_logged: false,
            freeze_logged: false,
            stop,
            error: None,
            probes: probes_of(&topics, world),
            topics,
        })
    }

    /// One message of a JSON topic declared at the start, at `tick` · dt: `message` as
    /// JSON. An error (not a JSON topic, not serialisable) is kept, as a write's is: the
    /// run stops, and [`Recorder::finish`] reports it.
    pub fn json(&mut self, topic: &str, tick: u64, message: &impl serde::Serialize) {
        let name = match self.topics.get(topic) {
            Some(t) if matches!(t.kind, Kind::Json(_)) => t.name.clone(),
            _ => return self.keep(Err(RecordError::NotJson(topic.to_string()))),
        };
        match serde_json::to_string(message) {
            Ok(text) => {
                let ns = log_time(tick, self.dt_ns);
                self.pipe.push(Entry::Json(ns, name, text));
            }
            Err(e) => self.keep(Err(e.into())),
        }
    }

    fn event(&mut self, ns: u64, level: Level, text: String) {
        self.pipe.push(Entry::Event(ns, level, text));
    }

    /// Keeps the first error; the run goes on, and `finish` reports it.
    fn keep(&mut self, result: Result<(), RecordError>) {
        if let Err(e) = result {
            self.error.get_or_insert(e);
        }
    }

    fn sample(&mut self, sample: &Sample) {
        let t = log_time(sample.tick, self.dt_ns);
        self.pipe.push(Entry::Sample(t, Box::new(sample.clone())));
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
                    Level::Info,
                    format!("goal reached at t = {:.2} s", sample.t),
                );
            }
        }
        if let (Some(at), false) = (self.world.reference.freeze_at, self.freeze_logged) {
            if sample.t >= at {
                self.freeze_logged = true;
                self.event(t, Level::Info, format!("reference frozen at t = {at} s"));
            }
        }
    }

    fn on_tick_inner(&mut self, tick: u64, state: &SimState) -> Result<(), RecordError> {
        let plant = state.plant.as_ref();
        let now = tick + 1;
        let t = log_time(now, self.dt_ns);
        for (name, every, probe) in &self.probes {
            if now.is_multiple_of(*every) {
                let json = (probe.read)(&self.world, state).to_string();
                self.pipe.push(Entry::Json(t, name.clone(), json));
            }
        }
        if now.is_multiple_of(self.world.pid_ticks * WHEELS_EVERY_CYCLES) {
            if let Some([right, left]) = plant.wheels() {
                let wheels = WheelsMessage {
                    t: now as f64 * self.world.dt,
                    right: right.into(),
                    left: left.into(),
                };
                self.pipe.push(Entry::Wheels(t, wheels));
            }
        }
        let collisions = state.collision_count() as usize;
        if collisions > self.collisions_logged {
            let log = state.stats().collision_log;
            for c in &log[self.collisions_logged..] {
                let text = format!("collision with {} at t = {:.3} s", c.with, c.t);
                self.event(t, Level::Warning, text);
            }
            self.collisions_logged = collisions;
        }
        self.pipe.tick(now);
        if now.is_multiple_of(self.flush_ticks) {
            self.periodic(t, state, false);
            self.pipe.push(Entry::Flush);
            self.pipe.hand_over()?;
        } else if self.live_ticks.is_some_and(|k| now.is_multiple_of(k)) {
            self.pipe.hand_over()?;
        }
        Ok(())
    }

    /// The profile's slow things, then the obstacle map if it grew.
    fn periodic(&mut self, ns: u64, state: &SimState, last: bool) {
        let map_grew = state.map.len() > self.map_cells_sent;
        self.pipe.push(Entry::Periodic {
            ns,
            obstacles: state.scene().map(|s| s.obstacle_poses()),
            last,
            map_grew,
        });
        if map_grew {
            if let Some(grid) = state.map.grid() {
                self.pipe.push(Entry::Map(ns, Box::new(grid)));
            }
            self.map_cells_sent = state.map.len();
        }
    }

    /// Ends the log: the summary and the verdicts. Returns the sink and the messages
    /// written per topic.
    pub fn finish(
        mut self,
        trace: &Trace,
        report: &RunReport,
    ) -> Result<(W, BTreeMap<String, u64>), RecordError> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        let t = log_time(trace.counters.ticks, self.dt_ns);
        let summary: SummaryMessage = trace.counters.clone();
        self.pipe.push(Entry::Summary(t, Box::new(summary)));
        for v in &report.criteria {
            let (level, verdict) = if v.pass {
                (Level::Info, "pass")
            } else {
                (Level::Error, "FAIL")
            };
            let value = v
                .value
                .map_or("not measured".to_string(), |x| format!("{x}"));
            let text = format!(
                "criterion {}: {verdict} ({value}, limit {})",
                v.name, v.limit
            );
            self.event(t, level, text);
        }
        let (mut sink, mut profile) = self.pipe.finish()?;
        profile.end(&mut sink)?;
        sink.attach_run_metadata(&run_metadata(&self.world).metadata)?;
        sink.finish::<W>()
    }
}

/// The `tracksim` metadata record: the resolved world (all a replay or a re-run needs),
/// its name, seed, plant, and the version that wrote the log.
pub(crate) fn run_metadata(world: &World) -> Metadata {
    let mut meta = BTreeMap::new();
    meta.insert("world".to_string(), world.to_toml());
    meta.insert("world_name".to_string(), world.name.clone());
    meta.insert("seed".to_string(), world.seed.to_string());
    meta.insert("plant".to_string(), world.plant.to_string());
    meta.insert(
        "tracksim_version".to_string(),
        env!("CARGO_PKG_VERSION").to_string(),
    );
    Metadata {
        name: "tracksim".into(),
        metadata: meta,
    }
}

impl<W: LogWrite, P: Profile> Observer for Recorder<W, P> {
    fn on_sample(&mut self, sample: &Sample, _state: &SimState) {
        self.sample(sample);
    }

    fn on_sample_complete(&mut self, sample: &Sample) {
        let t = log_time(sample.tick, self.dt_ns);
        self.pipe.push(Entry::Control(t, Box::new(sample.clone())));
    }

    fn on_reading(
        &mut self,
        sensor: &crate::names::SensorName,
        _t: f64,
        reading: &serde_json::Value,
        state: &SimState,
    ) {
        self.json(&format!("/sensors/{sensor}"), state.tick, reading);
    }

    fn on_scan(&mut self, scan: &Scan, _state: &SimState) {
        let t = (scan.t * 1e9).round() as u64;
        self.pipe.push(Entry::Scan(t, Box::new(scan.clone())));
    }

    fn on_tick(&mut self, tick: u64, state: &SimState) {
        let r = self.on_tick_inner(tick, state);
        self.keep(r);
    }

    fn on_end(&mut self, state: &SimState) {
        let now = state
            .tick
            .min((self.world.duration / self.world.dt).round() as u64);
        self.periodic(log_time(now, self.dt_ns), state, true);
    }

    fn should_stop(&self) -> bool {
        self.stop
            .as_ref()
            .is_some_and(|s| s.load(Ordering::Relaxed))
            || self.error.is_some()
    }
}
