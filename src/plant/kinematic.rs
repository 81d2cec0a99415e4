//! The ideal unicycle of PAPER.md, stepped exactly by [`arc_step`] (`pose.rs`): composing
//! two arc steps gives the step of their sum exactly (up to round-off), so ticking at dt
//! inside a control step of To changes nothing at the sampling instants and lets the loop
//! look at the arc between them.
//!
//! In a world with walls and boxes the robot is also a kinematic body in a [`Scene`]: it
//! goes where the arc takes it, through walls if need be, but every contact is counted,
//! the laser sees the room, and movable boxes get pushed.

use super::{Clock, Plant, PlantCapabilities, PlantContext, PlantEntry};
use crate::names::PlantName;
use crate::pose::{arc_step, Pose};
use crate::scene::Scene;

/// The ideal unicycle in a registry.
pub fn entry() -> PlantEntry {
    PlantEntry::new(
        PlantName::KINEMATIC,
        "The ideal unicycle, stepped exactly",
        PlantCapabilities::IDEAL,
        |context: &PlantContext<'_>| Box::new(KinematicPlant::new(context.start, context.clock)),
    )
}

/// The ideal unicycle at its pose, moving as its last command says.
pub struct KinematicPlant {
    pose: Pose,
    v: f64,
    w: f64,
    /// Ticks between rapier steps of the room, if the world has one.
    rigid_body_ticks: u64,
    dt: f64,
    tick: u64,
}

impl KinematicPlant {
    /// The unicycle at `start`, at rest, on `clock`.
    pub fn new(start: Pose, clock: Clock) -> Self {
        Self {
            pose: start,
            v: 0.0,
            w: 0.0,
            rigid_body_ticks: clock.rigid_body_ticks,
            dt: clock.dt,
            tick: 0,
        }
    }
}

impl Plant for KinematicPlant {
    fn command(&mut self, v: f64, w: f64) {
        self.v = v;
        self.w = w;
    }

    fn step(&mut self, dt: f64, scene: Option<&mut Scene>) {
        self.pose = arc_step(self.pose, self.v, self.w, dt);
        self.tick += 1;
        if let Some(scene) = scene {
            if self.tick.is_multiple_of(self.rigid_body_ticks) {
                scene.carry_kinematic(self.pose, self.tick as f64 * self.dt);
            }
        }
    }

    fn pose_in_world(&self) -> Pose {
        self.pose
    }

    fn pose_in_odom(&self) -> Pose {
        self.pose
    }
}
