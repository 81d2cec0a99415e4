//! The ideal unicycle of PAPER.md, stepped exactly by [`arc_step`] (`pose.rs`): composing
//! two arc steps gives the step of their sum exactly (up to round-off), so ticking at dt
//! inside a control step of To changes nothing at the sampling instants and lets the loop
//! look at the arc between them.
//!
//! In a world with walls and boxes the robot is also a kinematic body in a [`Scene`]: it
//! goes where the arc takes it, through walls if need be, but every contact is counted,
//! the laser sees the room, and movable boxes get pushed.

use super::Plant;
use crate::pose::{arc_step, Pose};
use crate::scene::Scene;
use crate::world::World;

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
    pub fn new(world: &World) -> Self {
        Self {
            pose: world.start,
            v: 0.0,
            w: 0.0,
            rigid_body_ticks: world.rigid_body_ticks,
            dt: world.dt,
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
                scene.place_chassis(self.pose);
                scene.step(self.tick as f64 * self.dt);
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
