//! Plants: what turns a (V, W) command into motion.
//!
//! The simulation loop commands a plant once per control step and steps it once per tick
//! of the physics clock. A plant reports two poses: the truth (for scoring) and what the
//! robot itself believes (odometry), which the tracker uses by default.

mod entry;
pub mod firmware;
pub mod identified;
pub mod kinematic;
pub mod link;
pub mod physics;
pub mod servo_stability;
pub mod tyre;

pub use entry::{Clock, PaperTable, PlantCapabilities, PlantContext, PlantEntry};
pub use identified::IdentifiedPlant;
pub use kinematic::KinematicPlant;
pub use physics::PhysicsPlant;

use crate::pose::Pose;
use crate::scene::{Collision, ContactStats, Scene};
use serde::Serialize;

/// The built-in plants, in a fixed order: the registry's lines.
pub fn builtin_plants() -> Vec<PlantEntry> {
    vec![kinematic::entry(), physics::entry(), identified::entry()]
}

/// What a plant counts over a run.
#[derive(Debug, Clone, Default, PartialEq, Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct PlantStats {
    /// Contacts started between the robot and walls or boxes.
    pub collisions: u32,
    /// Largest contact impulse in one rigid-body step, N·s.
    pub peak_impulse_n_s: f64,
    /// Largest tyre slip speed, m/s.
    pub max_slip_m_per_s: f64,
    /// Each contact that started, in order: when, and with which wall or box.
    pub collision_log: Vec<Collision>,
}

impl From<ContactStats> for PlantStats {
    /// A plant's counters from its scene's contacts (slip left at zero).
    fn from(c: ContactStats) -> Self {
        Self {
            collisions: c.collisions,
            peak_impulse_n_s: c.peak_impulse_n_s,
            max_slip_m_per_s: 0.0,
            collision_log: c.collision_log,
        }
    }
}

/// One wheel, as the onboard firmware sees it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct WheelTelemetry {
    /// From the ramped setpoints, rad/s.
    pub target_omega: f64,
    /// The wheel's spin rate, rad/s.
    pub omega: f64,
    /// Torque on the wheel, N·m: the motor's less the drivetrain's friction.
    pub torque: f64,
    /// Slip speed, m/s.
    pub slip: f64,
}

/// A plant: its own state only. The walls, boxes and its chassis body live in the loop's
/// [`Scene`], lent to `step`; a plant that has wheels on the floor moves its chassis there.
pub trait Plant {
    /// Sets the (V, W) command, m/s and rad/s, held until the next command.
    fn command(&mut self, v: f64, w: f64);
    /// Advances the plant by one tick of `dt` seconds, in `scene` if the world has one (a
    /// dynamic plant is always given one).
    fn step(&mut self, dt: f64, scene: Option<&mut Scene>);
    /// The true pose in the world frame.
    fn pose_in_world(&self) -> Pose;
    /// The pose as the robot's own odometry has it.
    fn pose_in_odom(&self) -> Pose;
    /// The largest tyre slip speed so far, m/s (zero for plants without tyres).
    fn max_slip_m_per_s(&self) -> f64 {
        0.0
    }
    /// (right, left) wheel state, for plants that have wheels.
    fn wheels(&self) -> Option<[WheelTelemetry; 2]> {
        None
    }
}

impl PlantStats {
    /// The counters of a plant and the scene it drove in.
    pub fn of(plant: &dyn Plant, scene: Option<&Scene>) -> Self {
        Self {
            max_slip_m_per_s: plant.max_slip_m_per_s(),
            ..scene.map_or_else(PlantStats::default, |s| s.stats().into())
        }
    }
}
