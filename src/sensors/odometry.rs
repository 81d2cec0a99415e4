//! Wheel encoders and the odometry the firmware integrates from them.
//!
//! An encoder reports the wheel angle in whole ticks (or exactly, with quantisation
//! switched off). Odometry turns the change in the two readings since its last update
//! into a distance Δs and a turn Δψ and advances the pose along the arc they describe,
//! the same exact arc step as the kinematic plant, so odometry of an unslipping robot
//! with exact encoders is exact.

use crate::pose::arc_step;
use crate::pose::Pose;
use std::f64::consts::TAU;

/// A wheel encoder: the wheel angle in whole ticks, or exactly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Encoder {
    /// Ticks per wheel revolution (39 400 on the Pioneer 2DX).
    pub ticks_per_rev: u32,
    /// Whether the reading is whole ticks (`encoder_quantisation`); off: the exact angle.
    pub quantised: bool,
}

impl Encoder {
    /// The angle the encoder reports for a true wheel angle, rad.
    pub fn read(&self, wheel_angle: f64) -> f64 {
        if !self.quantised {
            return wheel_angle;
        }
        let per_tick = TAU / f64::from(self.ticks_per_rev);
        (wheel_angle / per_tick).floor() * per_tick
    }
}

/// Dead reckoning from the two wheel angles (right, left).
#[derive(Debug, Clone)]
pub struct Odometry {
    pose_in_odom: Pose,
    last_angles: [f64; 2],
    wheel_radius: f64,
    track: f64,
}

impl Odometry {
    /// Starts at `start` (the odom frame coincides with the world at t = 0).
    pub fn new(start: Pose, wheel_radius: f64, track: f64) -> Self {
        Self {
            pose_in_odom: start,
            last_angles: [0.0, 0.0],
            wheel_radius,
            track,
        }
    }

    /// Advances the pose by the wheel motion since the last update.
    pub fn update(&mut self, angles: [f64; 2]) {
        let right = self.wheel_radius * (angles[0] - self.last_angles[0]);
        let left = self.wheel_radius * (angles[1] - self.last_angles[1]);
        self.last_angles = angles;
        let distance = 0.5 * (right + left);
        let turn = (right - left) / self.track;
        // An arc of length Δs turning Δψ is the unicycle step with V = Δs, W = Δψ, h = 1.
        self.pose_in_odom = arc_step(self.pose_in_odom, distance, turn, 1.0);
    }

    /// The pose by odometry, in the odom frame.
    pub fn pose(&self) -> Pose {
        self.pose_in_odom
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn encoder_counts_whole_ticks() {
        let e = Encoder {
            ticks_per_rev: 4,
            quantised: true,
        };
        assert_eq!(e.read(1.0), std::f64::consts::FRAC_PI_2 * 0.0);
        assert_eq!(e.read(1.6), std::f64::consts::FRAC_PI_2);
        assert_eq!(e.read(-0.1), -std::f64::consts::FRAC_PI_2);
    }

    #[test]
    fn odometry_of_a_spin_in_place_and_a_straight_run() {
        let r = 0.1;
        let mut odo = Odometry::new(Pose::new(0.0, 0.0, 0.0), r, 0.4);
        // Wheels opposite by ±π/2: each rim travels ±0.05π, turn = 0.1π / 0.4.
        odo.update([std::f64::consts::FRAC_PI_2, -std::f64::consts::FRAC_PI_2]);
        let p = odo.pose();
        assert!(p.x.abs() < 1e-15 && p.y.abs() < 1e-15);
        assert!((p.theta - 0.1 * std::f64::consts::PI / 0.4).abs() < 1e-12);
        // Both wheels forward by 10 rad: 1 m along the new heading.
        odo.update([
            std::f64::consts::FRAC_PI_2 + 10.0,
            -std::f64::consts::FRAC_PI_2 + 10.0,
        ]);
        let q = odo.pose();
        assert!((q.x - p.theta.cos()).abs() < 1e-12 && (q.y - p.theta.sin()).abs() < 1e-12);
    }
}
