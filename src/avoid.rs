//! A reactive field-force (potential-field) obstacle avoider on the laser scan, between the
//! tracker and the robot.
//!
//! The tracker keeps tracking its time-parameterised reference, which does not wait; the
//! avoider bends and slows the tracker's command near obstacles and leaves it alone
//! elsewhere, so after a detour the tracker, now behind, drives up to `max_speed_m_s` to
//! catch up.
//!
//! The law. Every return p_i of the scan, in base_link, at ρ_i = |p_i| − R from the
//! robot (R: `robot_radius_m`, the reach of the chassis' front corners), pushes with
//! weight w_i = (1/ρ_i − 1/ρ0)/N when ρ_i < ρ0 (`influence_m`; N beams). With â the
//! direction of the tracker's aim point (`TrackerOutput::aim`: the paper's (xd, yd)\[n+1\],
//! Kanayama's next reference sample, the point-ahead reference, pure pursuit's goal;
//! clamped to ±90° of the heading):
//!
//! ```text
//! side push   F⊥ = Σ w_i · (−p̂_i)⊥           its component across â: centres the robot
//!                                              between walls, door posts, crates
//! in the way  B  = Σ w_i over returns inside the corridor along â (half width + margin)
//! field       D  = â + k·(F⊥ + s·B·â⟂)          k = repulsion_gain; â⟂ = â turned +90°;
//!                                              s = ±1, the side taken round what is in
//!                                              the way, chosen when B first appears (the
//!                                              side F⊥ pushes to, else the roomier side)
//!                                              and kept until nothing is within ρ0
//! activation  a  = max_i (1 − ρ_i/ρ0)
//! turn        W' = (1 − a)·W + a·clamp(δ/T, ±max_turn_rad_s),   δ = atan2(Dy, Dx),
//!                                                               T = heading_time_s
//! speed       V' = min(V, c) · clamp((d − stop_m)/(slow_m − stop_m), 0, 1) · max(cos δ, 0),
//!             c  = top − (top − near_speed_m_s)·a,   top = min(max_speed_m_s, √(2·b·g))
//! ```
//!
//! g is the distance to the reference's end (a line's end or a pose target; a circle has
//! none) and b = `brake_m_s2`: the robot is asked to slow at a rate its firmware can give,
//! so it stops at the goal instead of past it. (Without `[avoid]`, as on the circle and the
//! positioning world, the paper's controller drives alone, uncapped.)
//!
//! d is the free path ahead of the chassis' front, in the corridor it sweeps going
//! straight; with nothing ahead within `stop_m` the robot turns in place towards s. The
//! obstacle in the way is circulated (a vortex field, which a plain potential field lacks
//! and so stalls in front of it), the ones beside are only pushed off, so a robot goes
//! through a doorway instead of round its posts. With nothing within ρ0 and none ahead
//! within `slow_m`, (V', W') = (min(V, top), W) for a forward command.
//!
//! The laser sees only ahead, so the avoider drives forward only: where the tracker
//! would reverse (V < 0, or its aim point behind) by more than 0.1 m, the robot turns in
//! place towards the aim point instead, W' = clamp(2φ/To, ±max_turn_rad_s), V' = 0; and
//! while going round an obstacle it follows the field at the tracker's |V|. At the goal,
//! turning to its final heading (step 5), the tracker's command passes unchanged.

use crate::pose::{Pose, Vec2};
use crate::robot::RobotSpec;
use crate::sensors::laser::{LaserSpec, Scan};
use crate::spec::check::{non_negative, positive, SpecError};
use serde::{Deserialize, Serialize};

/// Reversing this little is left to the tracker: the robot has just come from there
/// (and finishing at a goal needs it), m.
const REVERSE_OK_M: f64 = 0.1;

/// The world file's `[avoid]` table.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct AvoidSpec {
    /// ρ0: returns nearer than this (beyond the robot's reach) repel, m.
    pub influence_m: f64,
    /// R: distance from base_link to the chassis' front corners, m (Pioneer: 0.26).
    pub robot_radius_m: f64,
    /// k: weight of the repulsion against the tracker's unit direction.
    pub repulsion_gain: f64,
    /// Most turn the avoider asks for, rad/s.
    pub max_turn_rad_s: f64,
    /// Time in which the avoider turns the heading onto the field's direction, s: W = δ/T.
    /// Well above To, because a real robot's heading lags its command (the firmware ramps
    /// the turn rate at RotAcc); at To a dynamic robot overshoots and weaves.
    pub heading_time_s: f64,
    /// Path ahead at which slowing starts, and at which V reaches zero, m.
    pub slow_m: f64,
    pub stop_m: f64,
    /// Added to the chassis' half width for the corridor ahead, m.
    pub corridor_margin_m: f64,
    /// Cap on V, m/s: the catch-up speed after a detour.
    pub max_speed_m_s: f64,
    /// Cap on V at full activation (a = 1), m/s; the cap falls linearly in a from
    /// `max_speed_m_s`, so the robot slows as obstacles close in on any side.
    pub near_speed_m_s: f64,
    /// b: the deceleration the robot is asked to stop at its goal with, m/s²: V is capped
    /// at √(2·b·g), g the distance to the reference's end. The tracker's approach asks
    /// for V ≈ g per second, 1.2 m/s² from the catch-up speed, which the firmware's
    /// TransDecel (0.3 m/s²) cannot give: without the cap the robot overshoots its goal
    /// by more than a metre. 0.25 leaves room for the command's latency. 0: no cap.
    pub brake_m_s2: f64,
}

impl Default for AvoidSpec {
    fn default() -> Self {
        Self {
            influence_m: 1.0,
            robot_radius_m: 0.26,
            repulsion_gain: 4.0,
            max_turn_rad_s: 1.5,
            heading_time_s: 1.0,
            slow_m: 1.0,
            stop_m: 0.2,
            corridor_margin_m: 0.1,
            max_speed_m_s: 1.2,
            near_speed_m_s: 0.6,
            brake_m_s2: 0.25,
        }
    }
}

impl AvoidSpec {
    /// Checks every parameter, naming a field as `[avoid]` does.
    pub fn check(&self) -> Result<(), SpecError> {
        positive("influence_m", self.influence_m)?;
        non_negative("robot_radius_m", self.robot_radius_m)?;
        non_negative("repulsion_gain", self.repulsion_gain)?;
        non_negative("max_turn_rad_s", self.max_turn_rad_s)?;
        positive("heading_time_s", self.heading_time_s)?;
        let stop = non_negative("stop_m", self.stop_m)?;
        if positive("slow_m", self.slow_m)? <= stop {
            return Err(SpecError::new("slow_m", "must be greater than stop_m"));
        }
        non_negative("corridor_margin_m", self.corridor_margin_m)?;
        positive("max_speed_m_s", self.max_speed_m_s)?;
        non_negative("near_speed_m_s", self.near_speed_m_s)?;
        non_negative("brake_m_s2", self.brake_m_s2)?;
        Ok(())
    }
}

/// The adjusted command and why.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Avoidance {
    pub v: f64,
    pub w: f64,
    /// a, in [0, 1]: 0 when nothing is within reach.
    pub activation: f64,
    /// Free path ahead of the chassis' front, m (infinite if none seen; null in JSON,
    /// which has no infinity).
    #[serde(with = "infinite_as_null")]
    #[schemars(with = "Option<f64>")]
    pub path_ahead_m: f64,
    /// The side taken round what is in the way: +1 left, −1 right, 0 none.
    pub side: f64,
}

/// The avoider, with its one piece of state: the side it goes round an obstacle.
#[derive(Debug, Clone)]
pub struct Avoider {
    pub spec: AvoidSpec,
    side: f64,
}

impl Avoider {
    pub fn new(spec: AvoidSpec) -> Self {
        Self { spec, side: 0.0 }
    }

    /// Bends and slows the tracker's (v, w), aimed at `aim_in_base` (the tracker's
    /// (xd, yd) in base_link), by the law in the module docs.
    #[allow(clippy::too_many_arguments)]
    pub fn adjust(
        &mut self,
        robot: &RobotSpec,
        laser: &LaserSpec,
        scan: &Scan,
        to: f64,
        v: f64,
        w: f64,
        aim_in_base: Vec2,
        to_goal_m: Option<f64>,
        finishing: bool,
    ) -> Avoidance {
        let spec = self.spec;
        let half_pi = std::f64::consts::FRAC_PI_2;
        let max_turn = spec.max_turn_rad_s;
        let phi = if aim_in_base.norm() > 0.0 {
            aim_in_base.y.atan2(aim_in_base.x)
        } else {
            0.0
        };
        let far = aim_in_base.norm() > REVERSE_OK_M;
        let aim = Vec2::new(
            phi.clamp(-half_pi, half_pi).cos(),
            phi.clamp(-half_pi, half_pi).sin(),
        );
        let aim_left = Vec2::new(-aim.y, aim.x);

        let mount = laser.laser_pose(Pose::new(0.0, 0.0, 0.0));
        let front = robot.body_offset_x_m + robot.length_m / 2.0;
        let half_corridor = robot.width_m / 2.0 + spec.corridor_margin_m;
        let n = scan.ranges.len().max(1) as f64;
        let mut side_push = Vec2::zeros();
        let mut in_the_way = 0.0;
        let (mut room_left, mut room_right) = (0.0, 0.0);
        let mut activation: f64 = 0.0;
        let mut path_ahead = f64::INFINITY;
        for (i, &r) in scan.ranges.iter().enumerate() {
            let a = mount.theta + scan.angle_min + i as f64 * scan.angle_increment;
            let p = Vec2::new(mount.x + r * a.cos(), mount.y + r * a.sin());
            if p.y >= 0.0 {
                room_left += r;
            } else {
                room_right += r;
            }
            if r >= scan.range_max {
                continue;
            }
            if p.x > front && p.y.abs() < half_corridor {
                path_ahead = path_ahead.min(p.x - front);
            }
            let d = p.norm();
            let rho = (d - spec.robot_radius_m).max(0.01);
            if rho >= spec.influence_m {
                continue;
            }
            let weight = (1.0 / rho - 1.0 / spec.influence_m) / n;
            activation = activation.max(1.0 - rho / spec.influence_m);
            let push = -weight * p / d;
            side_push += push - push.dot(&aim) * aim;
            if p.dot(&aim) > 0.0 && p.dot(&aim_left).abs() < half_corridor {
                in_the_way += weight;
            }
        }
        if activation == 0.0 {
            self.side = 0.0;
        }
        let status = |v, w, side| Avoidance {
            v,
            w,
            activation,
            path_ahead_m: path_ahead,
            side,
        };
        if finishing {
            // At its goal, turning to its final heading (PAPER.md step 5): the tracker's.
            return status(v, w, self.side);
        }
        if self.side == 0.0 && far && (v < 0.0 || phi.abs() > half_pi) {
            // Forward only: turn towards the aim point instead of reversing blind.
            return status(0.0, (2.0 * phi / to).clamp(-max_turn, max_turn), 0.0);
        }
        if self.side == 0.0 && in_the_way > 0.0 {
            let lateral = side_push.dot(&aim_left);
            self.side = if lateral.abs() > 1e-9 {
                lateral.signum()
            } else if room_left >= room_right {
                1.0
            } else {
                -1.0
            };
        }
        let field = aim + spec.repulsion_gain * (side_push + self.side * in_the_way * aim_left);
        let delta = field.y.atan2(field.x);
        // Nowhere to go ahead: turn in place, the way round.
        let steer = if path_ahead <= spec.stop_m {
            self.side * max_turn
        } else {
            (delta / spec.heading_time_s).clamp(-max_turn, max_turn)
        };
        let slow = ((path_ahead - spec.stop_m) / (spec.slow_m - spec.stop_m)).clamp(0.0, 1.0);
        let top = match to_goal_m {
            Some(g) if spec.brake_m_s2 > 0.0 => {
                spec.max_speed_m_s.min((2.0 * spec.brake_m_s2 * g).sqrt())
            }
            _ => spec.max_speed_m_s,
        };
        let cap = top - (top - spec.near_speed_m_s).max(0.0) * activation;
        let speed = |v: f64| v.min(cap) * slow * delta.cos().max(0.0);
        if v > 0.0 && phi.abs() <= half_pi && activation == 0.0 && path_ahead > spec.slow_m {
            // Nothing near and nothing ahead: the tracker's command, only capped.
            status(v.min(top), w, self.side)
        } else if v > 0.0 && phi.abs() <= half_pi {
            status(
                speed(v),
                (1.0 - activation) * w + activation * steer,
                self.side,
            )
        } else if far {
            // Going round an obstacle with the aim point behind: the tracker's own (V, W)
            // would reverse; follow the field at the tracker's speed instead.
            status(speed(v.abs()), steer, self.side)
        } else {
            // A small reverse close to the aim is the tracker's to make.
            status(v.min(top), w, self.side)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A scan in which no beam returned: nothing within range.
    fn empty_scan(laser: &LaserSpec) -> Scan {
        Scan {
            t: 0.0,
            angle_min: laser.angle_min(),
            angle_increment: laser.angle_increment(),
            range_max: laser.range_m,
            ranges: vec![laser.range_m; laser.beams as usize],
        }
    }

    #[test]
    fn near_its_goal_the_speed_is_what_the_brake_can_stop() {
        let (robot, laser) = (RobotSpec::default(), LaserSpec::default());
        let scan = empty_scan(&laser);
        let mut avoider = Avoider::new(AvoidSpec::default());
        let aim = Vec2::new(0.12, 0.0);
        let mut at = |to_goal| {
            avoider
                .adjust(&robot, &laser, &scan, 0.1, 1.2, 0.0, aim, to_goal, false)
                .v
        };
        // √(2 · 0.25 m/s² · 0.5 m) = 0.5 m/s.
        assert!((at(Some(0.5)) - 0.5).abs() < 1e-12);
        // Far from the goal, or with no goal, only the catch-up cap.
        assert_eq!(at(Some(10.0)), 1.2);
        assert_eq!(at(None), 1.2);
        // The cap is on V only; a slower command passes.
        let slow = avoider.adjust(&robot, &laser, &scan, 0.1, 0.2, 0.1, aim, Some(0.5), false);
        assert_eq!((slow.v, slow.w), (0.2, 0.1));
    }

    #[test]
    fn near_an_obstacle_and_its_goal_the_lower_cap_holds() {
        let (robot, laser) = (RobotSpec::default(), LaserSpec::default());
        // A wall across the way 0.8 m ahead of the laser: the avoider is active.
        let mut scan = empty_scan(&laser);
        for (i, r) in scan.ranges.iter_mut().enumerate() {
            let a = scan.angle_min + i as f64 * scan.angle_increment;
            if a.cos() > 0.3 {
                *r = 0.8 / a.cos();
            }
        }
        let mut avoider = Avoider::new(AvoidSpec::default());
        let aim = Vec2::new(0.12, 0.0);
        let near = avoider.adjust(&robot, &laser, &scan, 0.1, 1.2, 0.0, aim, Some(0.02), false);
        assert!(near.activation > 0.0);
        // √(2 · 0.25 · 0.02) = 0.1 m/s, below near_speed_m_s: the brake's cap rules.
        assert!(near.v > 0.0 && near.v <= 0.1 + 1e-12, "{near:?}");
        let far = avoider.adjust(&robot, &laser, &scan, 0.1, 1.2, 0.0, aim, None, false);
        assert!(far.v > near.v, "{far:?} vs {near:?}");
    }
}

/// An f64 that may be +∞, as JSON's null (serde_json would write null and refuse to read it).
mod infinite_as_null {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(value: &f64, s: S) -> Result<S::Ok, S::Error> {
        if value.is_finite() {
            s.serialize_some(value)
        } else {
            s.serialize_none()
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::INFINITY))
    }
}
