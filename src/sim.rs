//! The multi-rate simulation loop on an integer tick clock, as model plus state.
//!
//! The [`World`] is the model: checked, never changed by a run. A [`SimState`] holds
//! everything that changes: the plant, the scene of walls and boxes (owned here and lent
//! to the plant and the sensors), the tracker, the link, the sensors, the avoider, the map
//! and the samples so far. [`step`]`(&world, &mut state, observer)` advances one tick, as
//! rapier's pipeline steps its sets. [`Sim`] is a whole run: built only from a checked
//! world, stepped tick by tick or run to its end (the end-of-run calls included).
//!
//! Time is `tick · dt`, never an accumulated float. Every other rate is a whole number of
//! ticks. One tick:
//!
//! ```text
//! at tick k (plant state at t = k·dt)
//!   laser due?               scan = laser.read(scene, pose_in_world); map.add(scan, odometry)
//!   k % to_ticks == 0:       link pose → tracker.step(ref\[n\], ref\[n+1\]) → avoider(scan) → link
//!   link delivers a command: plant.command
//!   plant.step(dt, scene)    → state at (k+1)·dt, inter-sample error checked there
//!   observer.on_tick         (the recorder)
//! ```

use crate::avoid::{Avoidance, Avoider};
use crate::control::{
    ExternalTracker, PoseSource, ReplyTimes, RunEnd, Tracker, TrackerContext, TrackerFault,
    TrackerInput, TrackerOutput,
};
use crate::map::ObstacleMap;
use crate::names::{SensorName, UnknownName};
use crate::plant::link::LinkState;
use crate::plant::{Plant, PlantContext, PlantStats};
use crate::pose::{Pose, Vec2};
use crate::reference::RefState;
use crate::scene::{ChassisBody, Scene};
use crate::sensors::laser::{Laser, Scan};
use crate::sensors::sip::in_sip_units;
use crate::sensors::{AnySensor, Sensor, SensorContext, SensorView};
use crate::world::World;

/// Cell size of the obstacle map, m.
pub const MAP_CELL_M: f64 = 0.05;

/// What the loop saw at sampling instant n; in a log, one `/control` message.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct Sample {
    /// The physics tick the sample was taken at (t = tick · dt).
    pub tick: u64,
    /// nTo, s.
    pub t: f64,
    /// The pose the tracker used.
    pub pose: Pose,
    /// The true pose.
    pub pose_in_world: Pose,
    /// The pose by odometry.
    pub pose_in_odom: Pose,
    /// The reference at nTo: (xref, yref, θref)\[n\], its velocity and acceleration.
    pub reference: RefState,
    /// (xref, yref)\[n+1\].
    #[schemars(with = "[f64; 2]")]
    pub ref_next: Vec2,
    /// The tracker's output: its command (v, w), aim, and its diagnostics under its name.
    #[serde(flatten)]
    pub out: TrackerOutput,
    /// What was sent to the robot, after the avoider (= the tracker's without one).
    pub v_out: f64,
    /// The turn rate sent to the robot, after the avoider, rad/s.
    pub w_out: f64,
    /// The avoider's view, if there is one.
    pub avoidance: Option<Avoidance>,
    /// Distance from the chassis to the nearest wall or box, by truth, m.
    pub clearance_m: Option<f64>,
    /// e\[n\] = ‖ref\[n\] − pose‖ with the tracker's pose (the paper's error), m.
    pub error_m: f64,
    /// The same with the true pose, m.
    pub error_truth_m: f64,
    /// Largest true error over the ticks of (nTo, (n+1)To]; `None` for a last sample
    /// whose interval the run did not complete.
    pub inter_sample_max_m: Option<f64>,
}

/// A run's counters at its end: with the samples, all a report needs. A log keeps them as
/// its `/run/summary` message, so that a replay judges the run as the run did.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[schemars(rename = "SummaryMessage")]
pub struct RunCounters {
    /// The plant's counters at the end of the run.
    pub stats: PlantStats,
    /// ‖odometry − truth‖ at the end, m.
    pub odometry_drift_m: f64,
    /// Path length driven, by truth, m.
    pub distance_driven_m: f64,
    /// Occupied cells of the obstacle map at the end (what the report keeps of it).
    pub map_cells: usize,
    /// Scans taken.
    pub scans: u64,
    /// Ticks simulated (less than the world's if an observer stopped the run).
    pub ticks: u64,
    /// Whether an observer stopped the run early.
    pub interrupted: bool,
    /// What the tracker's fault was, if it ended the run (an external controller's):
    /// in the log too, so that a replay judges the run as an error, as the run did.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller_fault: Option<String>,
}

/// Everything a run produced, sample by sample.
#[derive(Debug, Clone)]
pub struct Trace {
    /// Every control sample.
    pub samples: Vec<Sample>,
    /// The counters at the end.
    pub counters: RunCounters,
    /// The tick, s.
    pub dt: f64,
    /// Ticks per control step.
    pub to_ticks: u64,
    /// How long an external controller took to reply (wall time: never logged).
    pub controller: Option<ReplyTimes>,
}

impl Trace {
    /// Simulated time, s.
    pub fn sim_time(&self) -> f64 {
        self.counters.ticks as f64 * self.dt
    }
}

/// Watches a run as it goes (the recorder is one). Every method has a default that does
/// nothing; each is given the state to read.
pub trait Observer {
    /// A control step was taken.
    fn on_sample(&mut self, _sample: &Sample, _state: &SimState) {}
    /// A sample is complete: its interval to the next one is done (or the run ended), so
    /// its inter-sample error is known.
    fn on_sample_complete(&mut self, _sample: &Sample) {}
    /// A scan was taken (and added to `state.map`).
    fn on_scan(&mut self, _scan: &Scan, _state: &SimState) {}
    /// A sensor of the registry read `reading` at `t` (logged on `/sensors/NAME`).
    fn on_reading(
        &mut self,
        _sensor: &SensorName,
        _t: f64,
        _reading: &serde_json::Value,
        _state: &SimState,
    ) {
    }
    /// A tick has ended; the plant is at `(tick + 1)·dt`.
    fn on_tick(&mut self, _tick: u64, _state: &SimState) {}
    /// The run has ended (every tick taken, or stopped); the state is final.
    fn on_end(&mut self, _state: &SimState) {}
    /// Asked after every tick: stop the run now (Ctrl-C, say).
    fn should_stop(&self) -> bool {
        false
    }
}

/// An observer that watches nothing.
pub struct NoObserver;
impl Observer for NoObserver {}

/// A borrowed observer watches as the observer itself, so one can go into a pair.
impl<O: Observer + ?Sized> Observer for &mut O {
    fn on_sample(&mut self, sample: &Sample, state: &SimState) {
        (**self).on_sample(sample, state)
    }
    fn on_sample_complete(&mut self, sample: &Sample) {
        (**self).on_sample_complete(sample)
    }
    fn on_scan(&mut self, scan: &Scan, state: &SimState) {
        (**self).on_scan(scan, state)
    }
    fn on_reading(
        &mut self,
        sensor: &SensorName,
        t: f64,
        reading: &serde_json::Value,
        state: &SimState,
    ) {
        (**self).on_reading(sensor, t, reading, state)
    }
    fn on_tick(&mut self, tick: u64, state: &SimState) {
        (**self).on_tick(tick, state)
    }
    fn on_end(&mut self, state: &SimState) {
        (**self).on_end(state)
    }
    fn should_stop(&self) -> bool {
        (**self).should_stop()
    }
}

/// Two observers of one run (the recorder and a progress display, say): each is told
/// everything, the first before the second; the run stops if either asks. Observers only
/// read the state, so adding one changes nothing the other sees.
impl<A: Observer, B: Observer> Observer for (A, B) {
    fn on_sample(&mut self, sample: &Sample, state: &SimState) {
        self.0.on_sample(sample, state);
        self.1.on_sample(sample, state);
    }
    fn on_sample_complete(&mut self, sample: &Sample) {
        self.0.on_sample_complete(sample);
        self.1.on_sample_complete(sample);
    }
    fn on_scan(&mut self, scan: &Scan, state: &SimState) {
        self.0.on_scan(scan, state);
        self.1.on_scan(scan, state);
    }
    fn on_reading(
        &mut self,
        sensor: &SensorName,
        t: f64,
        reading: &serde_json::Value,
        state: &SimState,
    ) {
        self.0.on_reading(sensor, t, reading, state);
        self.1.on_reading(sensor, t, reading, state);
    }
    fn on_tick(&mut self, tick: u64, state: &SimState) {
        self.0.on_tick(tick, state);
        self.1.on_tick(tick, state);
    }
    fn on_end(&mut self, state: &SimState) {
        self.0.on_end(state);
        self.1.on_end(state);
    }
    fn should_stop(&self) -> bool {
        self.0.should_stop() || self.1.should_stop()
    }
}

/// Tells `on_time` the simulated time, s, every `every_s` of it (every tick if a tick is
/// longer): for a progress display, which then costs the loop one integer test a tick.
pub struct SimClock<F: FnMut(f64)> {
    dt: f64,
    every_ticks: u64,
    on_time: F,
}

impl<F: FnMut(f64)> SimClock<F> {
    /// A clock for runs of `world`.
    pub fn new(world: &World, every_s: f64, on_time: F) -> Self {
        Self {
            dt: world.dt,
            every_ticks: ((every_s / world.dt).round() as u64).max(1),
            on_time,
        }
    }
}

impl<F: FnMut(f64)> Observer for SimClock<F> {
    fn on_tick(&mut self, tick: u64, _state: &SimState) {
        // The plant is now at (tick + 1)·dt; computed from the tick, as the loop's time is.
        let done = tick + 1;
        if done.is_multiple_of(self.every_ticks) {
            (self.on_time)(done as f64 * self.dt);
        }
    }
}

/// Why a run could not be set up: a name this registry does not have (a log's world
/// re-run by another program), or a tracker that could not start.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// The world names a tracker, plant or sensor the registry does not have.
    #[error("{0}")]
    Unknown(#[from] UnknownName),
    /// The tracker could not be built (an external controller that would not start).
    #[error("the tracker could not start: {0}")]
    Tracker(#[from] TrackerFault),
}

/// The plant of `world`, built through its registry from its own spec.
pub fn build_plant(world: &World) -> Result<Box<dyn Plant>, SimError> {
    let entry = world.registry().find_plant(world.plant())?;
    Ok(entry.build(&PlantContext {
        start: world.start(),
        clock: world.clock(),
        robot: world.robot(),
        dynamics: world.dynamics(),
        identified: world.identified(),
    }))
}

/// How a run is set up beyond its world: where an external controller's stderr goes,
/// or a tracker given in code in place of the world's.
#[derive(Default)]
pub struct SimOptions {
    /// The file an external controller's stderr is written to (beside the run's log);
    /// `None`: a temporary file, removed after a clean end.
    pub controller_stderr: Option<std::path::PathBuf>,
    /// A tracker to run in place of the one the world names (a log's commands played
    /// back by `replay --verify`; a user's own in a test).
    pub tracker: Option<Box<dyn Tracker>>,
    /// The Ctrl-C flag, for a tracker that waits on another process.
    pub stop: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
    /// Take every rapier step, skipping none that could change nothing (scene/free_step.rs):
    /// what tests/free_steps.rs compares the skipping scene with.
    #[doc(hidden)]
    pub every_rigid_body_step: bool,
}

impl std::fmt::Debug for SimOptions {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SimOptions")
            .field("controller_stderr", &self.controller_stderr)
            .field("tracker", &self.tracker.is_some())
            .finish()
    }
}

/// The tracker of `world`, built through its registry with its resolved settings.
pub fn build_tracker(world: &World) -> Result<Box<dyn Tracker>, SimError> {
    build_tracker_with(world, &SimOptions::default())
}

/// The tracker of `world`; an external controller started with its stderr into
/// `options.controller_stderr` (a temporary file if `None`), stopped by `options.stop`.
pub fn build_tracker_with(
    world: &World,
    options: &SimOptions,
) -> Result<Box<dyn Tracker>, SimError> {
    let controller_stderr = options.controller_stderr.as_deref();
    let context = TrackerContext {
        world: world.name(),
        reference: world.reference(),
        paper_gains: world.paper_gains(),
        to: world.to(),
        seed: world.seed(),
        pose_source: world.pose_source(),
        robot: world.robot(),
        laser: world.laser(),
        base_dir: world.base_dir(),
        stop: options.stop.as_ref(),
    };
    if let Some(spec) = world.controller(world.tracker()) {
        if !world.may_start_controllers() {
            return Err(SimError::Tracker(TrackerFault {
                message: format!(
                    "the world was read from a log: its controller `{}` (`{}`) is not \
                     started (replay --verify plays back the logged commands)",
                    world.tracker(),
                    spec.command_line()
                ),
            }));
        }
        // A controller that will not start is a run that ends at its first step with the
        // controller's fault: its log is written, its report says so.
        return Ok(
            match ExternalTracker::start(world.tracker().clone(), spec, &context, controller_stderr)
            {
                Ok(tracker) => Box::new(tracker),
                Err(fault) => Box::new(crate::control::FaultedTracker(fault)),
            },
        );
    }
    let entry = world.registry().find_tracker(world.tracker())?;
    Ok(entry.build(&context, &world.tracker_settings())?)
}

/// The sensors of `world`'s `[sensors.NAME]` tables, built through its registry.
fn build_sensors(world: &World) -> Result<Vec<NamedSensor>, SimError> {
    let context = SensorContext {
        dt: world.dt(),
        seed: world.seed(),
        robot: world.robot(),
    };
    let registry = world.registry();
    world
        .file()
        .sensors
        .iter()
        .map(|(name, table)| {
            let entry = registry.sensor(name).ok_or_else(|| {
                UnknownName::new(
                    "sensor",
                    name,
                    registry.sensor_names().iter().map(|n| n.to_string()),
                )
            })?;
            Ok((entry.name().clone(), entry.build(table, &context)))
        })
        .collect()
}

/// A sensor of the registry in a run, with its name (its topic's).
pub type NamedSensor = (SensorName, Box<dyn AnySensor>);

/// The walls, boxes and chassis body of `world`: for every plant that moves a dynamic
/// chassis, and for the ideal unicycle only in a world with something to see or hit (a
/// kinematic body that counts its contacts).
pub fn build_scene(world: &World) -> Option<Scene> {
    let chassis = if world.capabilities().has_dynamic_chassis {
        ChassisBody::Dynamic
    } else if !world.obstacles().is_empty() {
        ChassisBody::Kinematic
    } else {
        return None;
    };
    let step_s = world.dt() * world.rigid_body_ticks as f64;
    Some(Scene::new(
        world.robot(),
        world.start(),
        world.obstacles(),
        chassis,
        step_s,
    ))
}

/// Everything a run changes, tick by tick; the world is the model it runs.
pub struct SimState {
    /// The next tick to take: the plant is at `tick · dt`.
    pub tick: u64,
    /// The plant.
    pub plant: Box<dyn Plant>,
    /// The walls, boxes and chassis, if the world has them.
    pub scene: Option<Scene>,
    /// The tracker.
    pub tracker: Box<dyn Tracker>,
    /// The host–robot link (ideal on the kinematic plant, the paper's ideal robot).
    pub link: LinkState,
    /// The laser, if the robot carries one.
    pub laser: Option<Laser>,
    /// The registry's sensors of the world, by name.
    pub sensors: Vec<NamedSensor>,
    /// The avoider, if on.
    pub avoider: Option<Avoider>,
    /// The last scan, for the avoider.
    pub scan: Option<Scan>,
    /// Whether `scan` was taken at this tick (what a tracker that asks for it is given).
    fresh_scan: bool,
    /// The obstacle map built from the scans.
    pub map: ObstacleMap,
    /// Scans taken.
    pub scans: u64,
    /// The samples so far.
    pub samples: Vec<Sample>,
    /// Largest true error since the last sample.
    interval_max: f64,
    /// Whether the last sample was handed to the observer complete already.
    last_completed: bool,
    /// Path length driven so far, by truth, m.
    pub distance_driven_m: f64,
    /// Set when an observer stopped the run.
    pub interrupted: bool,
    /// Set when the tracker stopped the run.
    pub fault: Option<TrackerFault>,
    /// Ticks in the run, and per control step.
    ticks: u64,
    to_ticks: u64,
}

impl SimState {
    /// The state at t = 0 of a run of `world`.
    pub fn new(world: &World) -> Result<Self, SimError> {
        Self::with_options(world, SimOptions::default())
    }

    /// The state at t = 0 of a run of `world` set up by `options`. The tracker is built
    /// last, so that a controller is not started for a world whose plant cannot be.
    pub fn with_options(world: &World, options: SimOptions) -> Result<Self, SimError> {
        let to_ticks = world.to_ticks();
        let ticks = world.ticks();
        let plant = build_plant(world)?;
        let sensors = build_sensors(world)?;
        let mut options = options;
        let tracker = match options.tracker.take() {
            Some(tracker) => tracker,
            None => build_tracker_with(world, &options)?,
        };
        Ok(Self {
            tick: 0,
            plant,
            scene: build_scene(world).map(|mut scene| {
                if options.every_rigid_body_step {
                    scene.step_every_time();
                }
                scene
            }),
            tracker,
            link: LinkState::new(*world.link(), world.seed()),
            laser: world
                .laser()
                .map(|spec| Laser::new(*spec, world.seed()).every(world.laser_ticks())),
            sensors,
            avoider: world.avoid().copied().map(Avoider::new),
            scan: None,
            fresh_scan: false,
            map: ObstacleMap::new(MAP_CELL_M),
            scans: 0,
            // Reserve for the run, but not beyond a million samples: a very long run grows
            // as it goes.
            samples: Vec::with_capacity((ticks / to_ticks + 1).min(1 << 20) as usize),
            interval_max: 0.0,
            last_completed: false,
            distance_driven_m: 0.0,
            interrupted: false,
            fault: None,
            ticks,
            to_ticks,
        })
    }

    /// Whether the run is over: every tick taken, an observer stopped it, or the tracker.
    pub fn done(&self) -> bool {
        self.interrupted || self.fault.is_some() || self.tick > self.ticks
    }

    /// The scene, if the world has one.
    pub fn scene(&self) -> Option<&Scene> {
        self.scene.as_ref()
    }

    /// The plant's and the scene's counters so far.
    pub fn stats(&self) -> PlantStats {
        PlantStats::of(self.plant.as_ref(), self.scene())
    }

    /// Collisions so far (cheaper than `stats`, for watching every tick).
    pub fn collision_count(&self) -> u32 {
        self.scene().map_or(0, |s| s.collision_count())
    }

    /// The finished run.
    pub fn into_trace(self, world: &World) -> Trace {
        let plant = &self.plant;
        let odometry_drift_m =
            (plant.pose_in_odom().position() - plant.pose_in_world().position()).norm();
        Trace {
            counters: RunCounters {
                stats: self.stats(),
                odometry_drift_m,
                distance_driven_m: self.distance_driven_m,
                map_cells: self.map.len(),
                scans: self.scans,
                ticks: self.tick.min(self.ticks),
                interrupted: self.interrupted,
                controller_fault: self.fault.map(|f| f.message),
            },
            samples: self.samples,
            dt: world.dt(),
            to_ticks: self.to_ticks,
            controller: None,
        }
    }
}

/// A run of a checked world: built from it, stepped tick by tick or run to the end.
pub struct Sim<'w> {
    world: &'w World,
    state: SimState,
}

impl<'w> Sim<'w> {
    /// The run of `world` at t = 0.
    pub fn new(world: &'w World) -> Result<Self, SimError> {
        Self::with_options(world, SimOptions::default())
    }

    /// The run of `world` at t = 0, set up by `options`.
    pub fn with_options(world: &'w World, options: SimOptions) -> Result<Self, SimError> {
        Ok(Self {
            world,
            state: SimState::with_options(world, options)?,
        })
    }

    /// The world it runs.
    pub fn world(&self) -> &World {
        self.world
    }

    /// Everything the run has changed so far.
    pub fn state(&self) -> &SimState {
        &self.state
    }

    /// Whether the run is over.
    pub fn done(&self) -> bool {
        self.state.done()
    }

    /// Takes one tick, `observer` watching.
    pub fn step(&mut self, observer: &mut dyn Observer) {
        step(self.world, &mut self.state, observer);
    }

    /// Runs to the end (or until `observer` stops it), then makes the end-of-run calls:
    /// the last sample completed, the observer and the tracker are told. The tracker hears
    /// `Pass` unless the run was stopped or faulted; [`Sim::run_judged`] tells it the
    /// world's verdict.
    pub fn run(self, observer: &mut dyn Observer) -> Trace {
        self.run_judged(observer, &|_| RunEnd::Pass)
    }

    /// [`Sim::run`], the tracker told `verdict` of the finished trace (the world's
    /// criteria, as `run::judge` weighs them) when the run was neither stopped nor faulted.
    pub fn run_judged(
        mut self,
        observer: &mut dyn Observer,
        verdict: &dyn Fn(&Trace) -> RunEnd,
    ) -> Trace {
        while !self.state.done() {
            step(self.world, &mut self.state, observer);
        }
        self.finish_judged(observer, verdict)
    }

    /// Ends the run where it is: the last sample completed, `observer.on_end`, the
    /// tracker told. What `run` does after its last tick.
    pub fn finish(self, observer: &mut dyn Observer) -> Trace {
        self.finish_judged(observer, &|_| RunEnd::Pass)
    }

    fn finish_judged(
        mut self,
        observer: &mut dyn Observer,
        verdict: &dyn Fn(&Trace) -> RunEnd,
    ) -> Trace {
        // Unless the run ended at a sampling instant whose tracker failed (the last
        // sample was completed there).
        if let Some(last) = self
            .state
            .samples
            .last()
            .filter(|_| !self.state.last_completed)
        {
            observer.on_sample_complete(last);
        }
        observer.on_end(&self.state);
        let cut_short = self.state.interrupted || self.state.fault.is_some();
        // The tracker outlives the state it was in: it is told how the run was judged.
        let placeholder = Box::new(crate::control::FaultedTracker(TrackerFault {
            message: "the run is over".into(),
        }));
        let mut tracker = std::mem::replace(&mut self.state.tracker, placeholder);
        let mut trace = self.state.into_trace(self.world);
        let how = if cut_short {
            RunEnd::Fail
        } else {
            verdict(&trace)
        };
        tracker.end(how);
        trace.controller = tracker.reply_times();
        trace
    }
}

/// Runs `world` to the end of its duration.
pub fn simulate(world: &World) -> Result<Trace, SimError> {
    simulate_with(world, &mut NoObserver)
}

/// Runs `world` to the end of its duration, or until `observer` asks to stop.
pub fn simulate_with(world: &World, observer: &mut dyn Observer) -> Result<Trace, SimError> {
    Ok(Sim::new(world)?.run(observer))
}

/// Takes tick `state.tick`: senses and controls at its instant, then (unless it is the
/// run's last instant) advances the plant to the next one.
pub fn step(world: &World, state: &mut SimState, observer: &mut dyn Observer) {
    let tick = state.tick;
    let dt = world.dt();
    let t = tick as f64 * dt;
    let reference = world.reference();
    let truth = state.plant.pose_in_world();
    let ref_at_t = reference.position(t);
    let error_truth_m = (ref_at_t - truth.position()).norm();
    state.link.push(state.plant.pose_in_odom());
    if tick > 0 {
        state.interval_max = state.interval_max.max(error_truth_m);
    }
    sense(state, observer, tick, t, truth);
    if tick.is_multiple_of(state.to_ticks) {
        control(world, state, observer, t, truth, error_truth_m);
        if state.fault.is_some() {
            return;
        }
    }
    if tick == state.ticks {
        state.tick += 1;
        return;
    }
    if let Some((v, w)) = state.link.deliver(tick) {
        state.plant.command(v, w);
    }
    state.plant.step(dt, state.scene.as_mut());
    state.distance_driven_m += (state.plant.pose_in_world().position() - truth.position()).norm();
    state.tick += 1;
    observer.on_tick(tick, state);
    if observer.should_stop() {
        state.interrupted = true;
    }
}

/// The sensors due at this tick: the laser (its scan into the map), then the registry's.
fn sense(state: &mut SimState, observer: &mut dyn Observer, tick: u64, t: f64, truth: Pose) {
    let view = SensorView {
        tick,
        t,
        scene: state.scene.as_ref(),
        base_in_world: truth,
    };
    state.fresh_scan = false;
    if let Some(laser) = &mut state.laser {
        if let Some(s) = laser.poll(&view) {
            // The odometry of the scan's own instant, not the link's delayed SIP pose: ARIA
            // stamps each laser reading with its pose history interpolated to the
            // reading's time.
            state.map.add(&s, &laser.spec, state.plant.pose_in_odom());
            state.scans += 1;
            state.fresh_scan = true;
            observer.on_scan(&s, state);
            state.scan = Some(s);
        }
    }
    if state.sensors.is_empty() {
        return;
    }
    let mut readings = Vec::new();
    let view = SensorView {
        scene: state.scene.as_ref(),
        ..view
    };
    for (name, sensor) in &mut state.sensors {
        if tick.is_multiple_of(sensor.period_ticks()) {
            readings.push((name.clone(), sensor.read_json(&view)));
        }
    }
    for (name, reading) in &readings {
        observer.on_reading(name, t, reading, state);
    }
}

/// The control step at sampling instant t = nTo: the tracker, the avoider, the link.
fn control(
    world: &World,
    state: &mut SimState,
    observer: &mut dyn Observer,
    t: f64,
    truth: Pose,
    error_truth_m: f64,
) {
    let tick = state.tick;
    let reference = world.reference();
    if let Some(last) = state.samples.last_mut() {
        last.inter_sample_max_m = Some(state.interval_max);
        observer.on_sample_complete(last);
        state.last_completed = true;
    }
    state.interval_max = 0.0;
    let pose_in_odom = state.plant.pose_in_odom();
    let sip_units = world.capabilities().has_link && world.dynamics().sip_resolution;
    let pose = match world.pose_source() {
        PoseSource::Odometry => {
            let read = state.link.read(tick).unwrap_or(pose_in_odom);
            if sip_units {
                in_sip_units(read, world.start())
            } else {
                read
            }
        }
        PoseSource::Truth => truth,
    };
    let ref_state = reference.state(t);
    let ref_next = reference.position((tick + state.to_ticks) as f64 * world.dt());
    let input = TrackerInput {
        step: tick / state.to_ticks,
        tick,
        t,
        pose,
        reference: ref_state,
        ref_next,
        final_heading: reference.final_heading(t),
        to: world.to(),
        scan: state.scan.as_ref().filter(|_| state.fresh_scan),
    };
    let out = match state.tracker.step(&input) {
        Ok(out) => out,
        Err(fault) => {
            // A wait cut short by Ctrl-C is the user's stop, not the tracker's fault.
            if observer.should_stop() {
                state.interrupted = true;
            } else {
                state.fault = Some(fault);
            }
            return;
        }
    };
    let avoidance = match (&mut state.avoider, world.laser(), &state.scan) {
        (Some(avoider), Some(laser), Some(scan)) => {
            let aim_in_base = pose.inverse_transform_point(out.aim);
            let to_goal_m = reference
                .destination()
                .map(|goal| (goal - pose.position()).norm());
            Some(avoider.adjust(
                world.robot(),
                laser,
                scan,
                world.to(),
                out.v,
                out.w,
                aim_in_base,
                to_goal_m,
                out.finishing,
            ))
        }
        _ => None,
    };
    let (v_out, w_out) = avoidance.map_or((out.v, out.w), |a| (a.v, a.w));
    state.link.send(tick, v_out, w_out);
    let sample = Sample {
        tick,
        t,
        pose,
        pose_in_world: truth,
        pose_in_odom,
        reference: ref_state,
        ref_next,
        out,
        v_out,
        w_out,
        avoidance,
        clearance_m: state.scene.as_mut().and_then(Scene::clearance),
        error_m: (ref_state.position - pose.position()).norm(),
        error_truth_m,
        inter_sample_max_m: None,
    };
    observer.on_sample(&sample, state);
    state.samples.push(sample);
    state.last_completed = false;
}
