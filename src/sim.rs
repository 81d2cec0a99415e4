//! The multi-rate simulation loop on an integer tick clock, as model plus state.
//!
//! The [`World`] is the model: checked, never changed by a run. A [`SimState`] holds
//! everything that changes: the plant, the scene of walls and boxes (owned here and lent
//! to the plant and the sensors), the tracker, the link, the sensors, the avoider, the map
//! and the samples so far. [`step`]`(&world, &mut state, observer)` advances one tick, as
//! rapier's pipeline steps its sets; [`simulate`] is that in a loop.
//!
//! Time is `tick · dt`, never an accumulated float. Every other rate is a whole number of
//! ticks. One tick:
//!
//! ```text
//! at tick k (plant state at t = k·dt)
//!   laser due?               scan = laser.read(scene, pose_in_world); map.add(scan, odometry)
//!   k % to_ticks == 0:       link pose → tracker.step(ref[n], ref[n+1]) → avoider(scan) → link
//!   link delivers a command: plant.command
//!   plant.step(dt, scene)    → state at (k+1)·dt, inter-sample error checked there
//!   observer.on_tick         (the recorder)
//! ```

use crate::avoid::{Avoidance, Avoider};
use crate::control::{Tracker, TrackerInput, TrackerOutput};
use crate::map::ObstacleMap;
use crate::plant::link::LinkState;
use crate::plant::{IdentifiedPlant, KinematicPlant, PhysicsPlant, Plant, PlantStats};
use crate::pose::{Pose, Vec2};
use crate::reference::RefState;
use crate::scene::{ChassisBody, Scene};
use crate::sensors::laser::{Laser, Scan};
use crate::sensors::sip::in_sip_units;
use crate::sensors::Sensor;
use crate::world::{whole_ticks, PlantKind, PoseSource, World};

/// Cell size of the obstacle map, m.
pub const MAP_CELL_M: f64 = 0.05;

/// What the loop saw at sampling instant n; in a log, one `/control` message.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct Sample {
    pub tick: u64,
    /// nTo, s.
    pub t: f64,
    /// The pose the tracker used.
    pub pose: Pose,
    /// The true pose.
    pub pose_in_world: Pose,
    /// The pose by odometry.
    pub pose_in_odom: Pose,
    /// The reference at nTo: (xref, yref, θref)[n], its velocity and acceleration.
    pub reference: RefState,
    /// (xref, yref)[n+1].
    #[schemars(with = "[f64; 2]")]
    pub ref_next: Vec2,
    /// The tracker's output: its command (v, w), aim, and its diagnostics under its name.
    #[serde(flatten)]
    pub out: TrackerOutput,
    /// What was sent to the robot, after the avoider (= the tracker's without one).
    pub v_out: f64,
    pub w_out: f64,
    /// The avoider's view, if there is one.
    pub avoidance: Option<Avoidance>,
    /// Distance from the chassis to the nearest wall or box, by truth, m.
    pub clearance_m: Option<f64>,
    /// e[n] = ‖ref[n] − pose‖ with the tracker's pose (the paper's error), m.
    pub error_m: f64,
    /// The same with the true pose, m.
    pub error_truth_m: f64,
    /// Largest true error over the ticks of (nTo, (n+1)To]; `None` for a last sample
    /// whose interval the run did not complete.
    pub inter_sample_max_m: Option<f64>,
}

/// Everything a run produced, sample by sample.
#[derive(Debug, Clone)]
pub struct Trace {
    pub samples: Vec<Sample>,
    /// The plant's counters at the end of the run.
    pub stats: PlantStats,
    /// ‖odometry − truth‖ at the end, m.
    pub odometry_drift_m: f64,
    /// Path length driven, by truth, m.
    pub distance_driven_m: f64,
    /// Occupied cells of the obstacle map at the end (what the report keeps of it).
    pub map_cells: usize,
    pub scans: u64,
    /// Ticks simulated (less than the world's if an observer stopped the run).
    pub ticks: u64,
    pub dt: f64,
    pub to_ticks: u64,
    /// Whether an observer stopped the run early.
    pub interrupted: bool,
}

impl Trace {
    pub fn sim_time(&self) -> f64 {
        self.ticks as f64 * self.dt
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

/// The registry of plants: the one place that turns a plant kind into a plant.
pub fn build_plant(world: &World) -> Box<dyn Plant> {
    match world.plant {
        PlantKind::Kinematic => Box::new(KinematicPlant::new(world)),
        PlantKind::Physics => Box::new(PhysicsPlant::new(world)),
        PlantKind::Identified => Box::new(IdentifiedPlant::new(world)),
    }
}

/// The walls, boxes and chassis body of `world`: for every plant with wheels on the floor
/// (they move a dynamic chassis), and for the ideal unicycle only in a world with
/// something to see or hit (a kinematic body that counts its contacts).
pub fn build_scene(world: &World) -> Option<Scene> {
    let chassis = if world.plant.has_firmware() {
        ChassisBody::Dynamic
    } else if !world.obstacles.is_empty() {
        ChassisBody::Kinematic
    } else {
        return None;
    };
    let step_s = world.dt * world.rigid_body_ticks as f64;
    Some(Scene::new(
        &world.robot,
        world.start,
        &world.obstacles,
        chassis,
        step_s,
    ))
}

/// Everything a run changes, tick by tick; the world is the model it runs.
pub struct SimState {
    /// The next tick to take: the plant is at `tick · dt`.
    pub tick: u64,
    pub plant: Box<dyn Plant>,
    pub scene: Option<Scene>,
    pub tracker: Box<dyn Tracker>,
    /// The host–robot link (ideal on the kinematic plant, the paper's ideal robot).
    pub link: LinkState,
    pub laser: Option<Laser>,
    pub avoider: Option<Avoider>,
    /// The last scan, for the avoider.
    pub scan: Option<Scan>,
    pub map: ObstacleMap,
    pub scans: u64,
    pub samples: Vec<Sample>,
    /// Largest true error since the last sample.
    interval_max: f64,
    pub distance_driven_m: f64,
    /// Set when an observer stopped the run.
    pub interrupted: bool,
    /// Ticks in the run, and per control step.
    ticks: u64,
    to_ticks: u64,
}

impl SimState {
    /// The state at t = 0 of a run of `world`.
    pub fn new(world: &World) -> Self {
        // Checked at load time; a world always has a whole number of ticks per To.
        let to_ticks = whole_ticks(world.to, world.dt).expect("validated world");
        let ticks = (world.duration / world.dt).round() as u64;
        Self {
            tick: 0,
            plant: build_plant(world),
            scene: build_scene(world),
            tracker: world.tracker.build(&world.gains, &world.reference),
            link: LinkState::new(world.link, world.seed),
            laser: world
                .laser
                .map(|spec| Laser::new(spec, world.seed).every(world.laser_ticks)),
            avoider: world.avoid.map(Avoider::new),
            scan: None,
            map: ObstacleMap::new(MAP_CELL_M),
            scans: 0,
            // Reserve for the run, but not beyond a million samples: a very long run grows
            // as it goes.
            samples: Vec::with_capacity((ticks / to_ticks + 1).min(1 << 20) as usize),
            interval_max: 0.0,
            distance_driven_m: 0.0,
            interrupted: false,
            ticks,
            to_ticks,
        }
    }

    /// Whether the run is over: every tick taken, or an observer stopped it.
    pub fn done(&self) -> bool {
        self.interrupted || self.tick > self.ticks
    }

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
            stats: self.stats(),
            samples: self.samples,
            odometry_drift_m,
            distance_driven_m: self.distance_driven_m,
            map_cells: self.map.len(),
            scans: self.scans,
            ticks: self.tick.min(self.ticks),
            dt: world.dt,
            to_ticks: self.to_ticks,
            interrupted: self.interrupted,
        }
    }
}

/// Runs `world` to the end of its duration.
pub fn simulate(world: &World) -> Trace {
    simulate_with(world, &mut NoObserver)
}

/// Runs `world` to the end of its duration, or until `observer` asks to stop.
pub fn simulate_with(world: &World, observer: &mut dyn Observer) -> Trace {
    let mut state = SimState::new(world);
    while !state.done() {
        step(world, &mut state, observer);
    }
    if let Some(last) = state.samples.last() {
        observer.on_sample_complete(last);
    }
    observer.on_end(&state);
    state.into_trace(world)
}

/// Takes tick `state.tick`: senses and controls at its instant, then (unless it is the
/// run's last instant) advances the plant to the next one.
pub fn step(world: &World, state: &mut SimState, observer: &mut dyn Observer) {
    let tick = state.tick;
    let dt = world.dt;
    let t = tick as f64 * dt;
    let reference = &world.reference;
    let truth = state.plant.pose_in_world();
    let ref_at_t = reference.position(t);
    let error_truth_m = (ref_at_t - truth.position()).norm();
    state.link.push(state.plant.pose_in_odom());
    if tick > 0 {
        state.interval_max = state.interval_max.max(error_truth_m);
    }
    if let Some(laser) = &mut state.laser {
        if let Some(s) = laser.poll(tick, state.scene.as_ref(), truth, t) {
            // The odometry of the scan's own instant, not the link's delayed SIP pose: ARIA
            // stamps each laser reading with its pose history interpolated to the
            // reading's time.
            state.map.add(&s, &laser.spec, state.plant.pose_in_odom());
            state.scans += 1;
            observer.on_scan(&s, state);
            state.scan = Some(s);
        }
    }
    if tick.is_multiple_of(state.to_ticks) {
        control(world, state, observer, t, truth, error_truth_m);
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
    let reference = &world.reference;
    if let Some(last) = state.samples.last_mut() {
        last.inter_sample_max_m = Some(state.interval_max);
        observer.on_sample_complete(last);
    }
    state.interval_max = 0.0;
    let pose_in_odom = state.plant.pose_in_odom();
    let sip_units = world.plant.has_firmware() && world.dynamics.sip_resolution;
    let pose = match world.pose_source {
        PoseSource::Odometry => {
            let read = state.link.read(tick).unwrap_or(pose_in_odom);
            if sip_units {
                in_sip_units(read, world.start)
            } else {
                read
            }
        }
        PoseSource::Truth => truth,
    };
    let ref_state = reference.state(t);
    let ref_next = reference.position((tick + state.to_ticks) as f64 * world.dt);
    let out = state.tracker.step(&TrackerInput {
        t,
        pose,
        reference: ref_state,
        ref_next,
        final_heading: reference.final_heading(t),
        to: world.to,
    });
    let avoidance = match (&mut state.avoider, &world.laser, &state.scan) {
        (Some(avoider), Some(laser), Some(scan)) => {
            let aim_in_base = pose.inverse_transform_point(out.aim);
            let to_goal_m = reference
                .destination()
                .map(|goal| (goal - pose.position()).norm());
            Some(avoider.adjust(
                &world.robot,
                laser,
                scan,
                world.to,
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
        clearance_m: state.scene().and_then(|s| s.clearance()),
        error_m: (ref_state.position - pose.position()).norm(),
        error_truth_m,
        inter_sample_max_m: None,
    };
    observer.on_sample(&sample, state);
    state.samples.push(sample);
}
