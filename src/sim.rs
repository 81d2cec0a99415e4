//! The multi-rate simulation loop on an integer tick clock.
//!
//! Time is `tick · dt`, never an accumulated float. Every other rate is a whole number of
//! ticks. One tick:
//!
//! ```text
//! at tick k (plant state at t = k·dt)
//!   if k % laser_ticks == 0:  scan = laser.scan(scene, pose_in_world); map.add(scan, odometry)
//!   if k % to_ticks == 0:     link pose → tracker.step(ref[n], ref[n+1]) → avoider(scan) → link
//!   link delivers a command:  plant.command
//!   plant.step(dt)            → state at (k+1)·dt, inter-sample error checked there
//!   observer.on_tick          (the recorder)
//! ```

use crate::avoid::{Avoidance, Avoider};
use crate::control::{TrackerInput, TrackerOutput};
use crate::map::ObstacleMap;
use crate::plant::link::LinkState;
use crate::plant::{IdentifiedPlant, KinematicPlant, PhysicsPlant, Plant, PlantStats};
use crate::pose::{Pose, Vec2};
use crate::reference::RefState;
use crate::sensors::laser::{Laser, Scan};
use crate::sensors::sip::in_sip_units;
use crate::world::{whole_ticks, PlantKind, PoseSource, World};

/// Cell size of the obstacle map, m.
pub const MAP_CELL_M: f64 = 0.05;

/// What the loop saw at sampling instant n; in a log, one `/control` message.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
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
/// nothing.
pub trait Observer {
    /// A control step was taken.
    fn on_sample(&mut self, _sample: &Sample, _plant: &dyn Plant) {}
    /// A sample is complete: its interval to the next one is done (or the run ended), so
    /// its inter-sample error is known.
    fn on_sample_complete(&mut self, _sample: &Sample) {}
    /// A scan was taken; `new_cells` are the map cells it added (odometry frame).
    fn on_scan(&mut self, _scan: &Scan, _plant: &dyn Plant, _new_cells: &[Vec2]) {}
    /// A tick has ended; the plant is at `(tick + 1)·dt`.
    fn on_tick(&mut self, _tick: u64, _plant: &dyn Plant) {}
    /// Asked after every tick: stop the run now (Ctrl-C, say).
    fn should_stop(&self) -> bool {
        false
    }
}

/// An observer that watches nothing.
pub struct NoObserver;
impl Observer for NoObserver {}

pub fn build_plant(world: &World) -> Box<dyn Plant> {
    match world.plant {
        PlantKind::Kinematic => Box::new(KinematicPlant::new(world)),
        PlantKind::Physics => Box::new(PhysicsPlant::new(world)),
        PlantKind::Identified => Box::new(IdentifiedPlant::new(world)),
    }
}

/// Runs `world` to the end of its duration.
pub fn simulate(world: &World) -> Trace {
    simulate_with(world, &mut NoObserver)
}

/// Runs `world` to the end of its duration, or until `observer` asks to stop.
pub fn simulate_with(world: &World, observer: &mut dyn Observer) -> Trace {
    let dt = world.dt;
    // Checked at load time; a world always has a whole number of ticks per To.
    let to_ticks = whole_ticks(world.to, dt).expect("validated world");
    let ticks = (world.duration / dt).round() as u64;
    let reference = &world.reference;
    let mut plant = build_plant(world);
    let mut tracker = world.tracker.build(&world.gains, reference);
    let mut laser = world.laser.map(|spec| Laser::new(spec, world.seed));
    let mut avoider = world.avoid.map(Avoider::new);
    let mut scan: Option<Scan> = None;
    let mut map = ObstacleMap::new(MAP_CELL_M);
    let mut scans = 0;
    // The host–robot link (ideal on the kinematic plant, the paper's ideal robot).
    let mut link = LinkState::new(world.link, world.seed);
    let sip_units = world.plant.has_firmware() && world.dynamics.sip_resolution;

    // Reserve for the run, but not beyond a million samples: a very long run grows as it goes.
    let mut samples: Vec<Sample> = Vec::with_capacity((ticks / to_ticks + 1).min(1 << 20) as usize);
    let mut interval_max = 0.0f64;
    let mut distance_driven_m = 0.0;
    let mut interrupted = false;
    let mut last_tick = ticks;
    for tick in 0..=ticks {
        let t = tick as f64 * dt;
        let truth = plant.pose_in_world();
        let ref_at_t = reference.position(t);
        let error_truth_m = (ref_at_t - truth.position()).norm();
        link.push(plant.pose_in_odom());
        if tick > 0 {
            interval_max = interval_max.max(error_truth_m);
        }
        if let Some(laser) = &mut laser {
            if tick.is_multiple_of(world.laser_ticks) {
                let s = laser.scan(plant.scene(), truth, t);
                // The odometry of the scan's own instant, not the link's delayed SIP pose: ARIA
                // stamps each laser reading with its pose history interpolated to the
                // reading's time.
                let new_cells = map.add(&s, &laser.spec, plant.pose_in_odom());
                scans += 1;
                observer.on_scan(&s, plant.as_ref(), &new_cells);
                scan = Some(s);
            }
        }
        if tick.is_multiple_of(to_ticks) {
            if let Some(last) = samples.last_mut() {
                last.inter_sample_max_m = Some(interval_max);
                observer.on_sample_complete(last);
            }
            interval_max = 0.0;
            let pose_in_odom = plant.pose_in_odom();
            let pose = match world.pose_source {
                PoseSource::Odometry => {
                    let read = link.read(tick).unwrap_or(pose_in_odom);
                    if sip_units {
                        in_sip_units(read, world.start)
                    } else {
                        read
                    }
                }
                PoseSource::Truth => truth,
            };
            let ref_next = reference.position((tick + to_ticks) as f64 * dt);
            let ref_state = reference.state(t);
            let out = tracker.step(&TrackerInput {
                t,
                pose,
                reference: ref_state,
                ref_next,
                final_heading: reference.final_heading(t),
                to: world.to,
            });
            let avoidance = match (&mut avoider, &world.laser, &scan) {
                (Some(avoider), Some(laser), Some(scan)) => {
                    let aim_in_base = pose.inverse_transform_point(out.aim);
                    let (v, w, to) = (out.v, out.w, world.to);
                    let finishing = out.finishing;
                    let to_goal_m = reference
                        .destination()
                        .map(|goal| (goal - pose.position()).norm());
                    Some(avoider.adjust(
                        &world.robot,
                        laser,
                        scan,
                        to,
                        v,
                        w,
                        aim_in_base,
                        to_goal_m,
                        finishing,
                    ))
                }
                _ => None,
            };
            let (v_out, w_out) = avoidance.map_or((out.v, out.w), |a| (a.v, a.w));
            link.send(tick, v_out, w_out);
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
                clearance_m: plant.scene().map(|s| s.clearance()),
                error_m: (ref_at_t - pose.position()).norm(),
                error_truth_m,
                inter_sample_max_m: None,
            };
            observer.on_sample(&sample, plant.as_ref());
            samples.push(sample);
        }
        if tick == ticks {
            break;
        }
        if let Some((v, w)) = link.deliver(tick) {
            plant.command(v, w);
        }
        plant.step(dt);
        distance_driven_m += (plant.pose_in_world().position() - truth.position()).norm();
        observer.on_tick(tick, plant.as_ref());
        if observer.should_stop() {
            interrupted = true;
            last_tick = tick + 1;
            break;
        }
    }
    if let Some(last) = samples.last() {
        observer.on_sample_complete(last);
    }
    let odometry_drift_m =
        (plant.pose_in_odom().position() - plant.pose_in_world().position()).norm();
    Trace {
        samples,
        stats: plant.stats(),
        odometry_drift_m,
        distance_driven_m,
        map_cells: map.len(),
        scans,
        ticks: last_tick,
        dt,
        to_ticks,
        interrupted,
    }
}
