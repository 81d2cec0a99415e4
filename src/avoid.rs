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
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub influence_m: f64,
    /// R: distance from base_link to the chassis' front corners, m (Pioneer: 0.26).
    #[schemars(range(min = 0.0))]
    pub robot_radius_m: f64,
    /// k: weight of the repulsion against the tracker's unit direction.
    #[schemars(range(min = 0.0))]
    pub repulsion_gain: f64,
    /// Most turn the avoider asks for, rad/s.
    #[schemars(range(min = 0.0))]
    pub max_turn_rad_s: f64,
    /// Time in which the avoider turns the heading onto the field's direction, s: W = δ/T.
    /// Well above To, because a real robot's heading lags its command (the firmware ramps
    /// the turn rate at RotAcc); at To a dynamic robot overshoots and weaves.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub heading_time_s: f64,
    /// Path ahead at which slowing starts, m.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub slow_m: f64,
    /// Path ahead at which V reaches zero, m (below `slow_m`).
    #[schemars(range(min = 0.0))]
    pub stop_m: f64,
    /// Added to the chassis' half width for the corridor ahead, m.
    #[schemars(range(min = 0.0))]
    pub corridor_margin_m: f64,
    /// Cap on V, m/s: the catch-up speed after a detour.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub max_speed_m_s: f64,
    /// Cap on V at full activation (a = 1), m/s; the cap falls linearly in a from
    /// `max_speed_m_s`, so the robot slows as obstacles close in on any side.
    #[schemars(range(min = 0.0))]
    pub near_speed_m_s: f64,
    /// b: the deceleration the robot is asked to stop at its goal with, m/s²: V is capped
    /// at √(2·b·g), g the distance to the reference's end. The tracker's approach asks
    /// for V ≈ g per second, 1.2 m/s² from the catch-up speed, which the firmware's
    /// TransDecel (0.3 m/s²) cannot give: without the cap the robot overshoots its goal
    /// by more than a metre. 0.25 leaves room for the command's latency. 0: no cap.
    #[schemars(range(min = 0.0))]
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
    /// V after the avoider: the forward speed sent to the robot, m/s.
    pub v: f64,
    /// W after the avoider: the turn rate sent to the robot, rad/s.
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
    /// The `[avoid]` table it was built from.
    pub spec: AvoidSpec,
    side: f64,
}

impl Avoider {
    /// An avoider of `spec`, on no side yet.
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
        let aim = Aim::of(aim_in_base);
        let seen = Surroundings::of(&self.spec, robot, laser, scan, &aim);
        if seen.activation == 0.0 {
            self.side = 0.0;
        }
        if finishing {
            // At its goal, turning to its final heading (PAPER.md step 5): the tracker's.
            return seen.avoidance(v, w, self.side);
        }
        if self.side == 0.0 && aim.far && (v < 0.0 || aim.behind()) {
            // Forward only: turn towards the aim point instead of reversing blind.
            let turn = aim.turn_in_place(to, self.spec.max_turn_rad_s);
            return seen.avoidance(0.0, turn, 0.0);
        }
        self.choose_side(&seen, &aim);
        let drive = Drive::of(&self.spec, &seen, &aim, self.side, to_goal_m);
        let (v, w) = self.command(v, w, &aim, &seen, &drive);
        seen.avoidance(v, w, self.side)
    }

    /// The side to go round what is in the way, chosen when it first appears and kept
    /// until nothing is near: the side the walls push to, else the roomier one. Kept, so
    /// that the robot does not dither in front of a crate.
    fn choose_side(&mut self, seen: &Surroundings, aim: &Aim) {
        if self.side == 0.0 && seen.in_the_way > 0.0 {
            let lateral = seen.side_push.dot(&aim.left);
            self.side = if lateral.abs() > 1e-9 {
                lateral.signum()
            } else if seen.room_left >= seen.room_right {
                1.0
            } else {
                -1.0
            };
        }
    }

    /// (V', W') for a command that is not the tracker's final turn nor a turn in place:
    /// the tracker's own where nothing is near, the field's blend where something is.
    fn command(&self, v: f64, w: f64, aim: &Aim, seen: &Surroundings, drive: &Drive) -> (f64, f64) {
        if v > 0.0 && aim.ahead() && seen.activation == 0.0 && seen.path_ahead > self.spec.slow_m {
            // Nothing near and nothing ahead: the tracker's command, only capped.
            (v.min(drive.top), w)
        } else if v > 0.0 && aim.ahead() {
            let a = seen.activation;
            (drive.speed(v), (1.0 - a) * w + a * drive.steer)
        } else if aim.far {
            // Going round an obstacle with the aim point behind: the tracker's own (V, W)
            // would reverse; follow the field at the tracker's speed instead.
            (drive.speed(v.abs()), drive.steer)
        } else {
            // A small reverse close to the aim is the tracker's to make.
            (v.min(drive.top), w)
        }
    }
}

/// Where the tracker wants to go, seen from base_link: the direction the field starts
/// from, clamped to ±90° of the heading because the laser sees only ahead.
struct Aim {
    /// φ: the aim point's bearing, rad (0 for an aim point on the axle).
    phi: f64,
    /// Farther than the tracker may reverse to on its own.
    far: bool,
    /// â, and â⟂ (â turned +90°).
    unit: Vec2,
    left: Vec2,
}

impl Aim {
    fn of(aim_in_base: Vec2) -> Self {
        let half_pi = std::f64::consts::FRAC_PI_2;
        let phi = if aim_in_base.norm() > 0.0 {
            aim_in_base.y.atan2(aim_in_base.x)
        } else {
            0.0
        };
        let unit = Vec2::new(
            phi.clamp(-half_pi, half_pi).cos(),
            phi.clamp(-half_pi, half_pi).sin(),
        );
        Self {
            phi,
            far: aim_in_base.norm() > REVERSE_OK_M,
            unit,
            left: Vec2::new(-unit.y, unit.x),
        }
    }

    fn ahead(&self) -> bool {
        self.phi.abs() <= std::f64::consts::FRAC_PI_2
    }

    fn behind(&self) -> bool {
        self.phi.abs() > std::f64::consts::FRAC_PI_2
    }

    /// W' = clamp(2φ/To, ±max_turn): faces the aim point in about half a sample, as far
    /// as the avoider's turn allows.
    fn turn_in_place(&self, to: f64, max_turn: f64) -> f64 {
        (2.0 * self.phi / to).clamp(-max_turn, max_turn)
    }
}

/// What one scan says around the robot, in the law's terms.
struct Surroundings {
    /// F⊥: the returns' push, across â.
    side_push: Vec2,
    /// B: the weight of the returns in the corridor along â.
    in_the_way: f64,
    /// The ranges summed on each side of the robot: which side has more room.
    room_left: f64,
    room_right: f64,
    /// a: how near the nearest return within ρ0 is, 0 to 1.
    activation: f64,
    /// d: the free path ahead of the chassis' front, in the corridor it sweeps, m.
    path_ahead: f64,
}

impl Surroundings {
    /// Every return of `scan`, in base_link, weighed by its nearness: returns beyond
    /// ρ0 count only for the room on each side and the path ahead.
    fn of(spec: &AvoidSpec, robot: &RobotSpec, laser: &LaserSpec, scan: &Scan, aim: &Aim) -> Self {
        let mount = laser.laser_pose(Pose::new(0.0, 0.0, 0.0));
        let front = robot.body_offset_x_m + robot.length_m / 2.0;
        let half_corridor = robot.width_m / 2.0 + spec.corridor_margin_m;
        let n = scan.ranges.len().max(1) as f64;
        let mut seen = Self {
            side_push: Vec2::zeros(),
            in_the_way: 0.0,
            room_left: 0.0,
            room_right: 0.0,
            activation: 0.0,
            path_ahead: f64::INFINITY,
        };
        for (i, &r) in scan.ranges.iter().enumerate() {
            let a = mount.theta + scan.angle_min + i as f64 * scan.angle_increment;
            let p = Vec2::new(mount.x + r * a.cos(), mount.y + r * a.sin());
            if p.y >= 0.0 {
                seen.room_left += r;
            } else {
                seen.room_right += r;
            }
            if r >= scan.range_max {
                continue;
            }
            if p.x > front && p.y.abs() < half_corridor {
                seen.path_ahead = seen.path_ahead.min(p.x - front);
            }
            let d = p.norm();
            let rho = (d - spec.robot_radius_m).max(0.01);
            if rho >= spec.influence_m {
                continue;
            }
            let weight = (1.0 / rho - 1.0 / spec.influence_m) / n;
            seen.activation = seen.activation.max(1.0 - rho / spec.influence_m);
            let push = -weight * p / d;
            seen.side_push += push - push.dot(&aim.unit) * aim.unit;
            if p.dot(&aim.unit) > 0.0 && p.dot(&aim.left).abs() < half_corridor {
                seen.in_the_way += weight;
            }
        }
        seen
    }

    /// The command sent, with what the avoider saw, for the log.
    fn avoidance(&self, v: f64, w: f64, side: f64) -> Avoidance {
        Avoidance {
            v,
            w,
            activation: self.activation,
            path_ahead_m: self.path_ahead,
            side,
        }
    }
}

/// How the field drives the robot: the turn onto it and the caps on V.
struct Drive {
    /// W that turns the heading onto the field in `heading_time_s`, or in place the way
    /// round when nothing is free ahead.
    steer: f64,
    /// δ: the field's direction off the heading.
    delta: f64,
    /// The free path's factor on V: 0 at `stop_m`, 1 from `slow_m`.
    slow: f64,
    /// top: the catch-up speed, or what the brake can stop at the goal.
    top: f64,
    /// c: top lowered towards `near_speed_m_s` as obstacles close in.
    cap: f64,
}

impl Drive {
    fn of(
        spec: &AvoidSpec,
        seen: &Surroundings,
        aim: &Aim,
        side: f64,
        to_goal_m: Option<f64>,
    ) -> Self {
        let max_turn = spec.max_turn_rad_s;
        let field =
            aim.unit + spec.repulsion_gain * (seen.side_push + side * seen.in_the_way * aim.left);
        let delta = field.y.atan2(field.x);
        // Nowhere to go ahead: turn in place, the way round.
        let steer = if seen.path_ahead <= spec.stop_m {
            side * max_turn
        } else {
            (delta / spec.heading_time_s).clamp(-max_turn, max_turn)
        };
        let top = braking_cap(spec, to_goal_m);
        Self {
            steer,
            delta,
            slow: ((seen.path_ahead - spec.stop_m) / (spec.slow_m - spec.stop_m)).clamp(0.0, 1.0),
            top,
            cap: top - (top - spec.near_speed_m_s).max(0.0) * seen.activation,
        }
    }

    /// V' for a speed v: capped, slowed by the path ahead, and by how far the field
    /// turns away from the heading (nothing while it points sideways or back).
    fn speed(&self, v: f64) -> f64 {
        v.min(self.cap) * self.slow * self.delta.cos().max(0.0)
    }
}

/// top = min(max_speed_m_s, √(2·b·g)): a speed from which the robot, slowing at b, stops
/// at the goal g ahead instead of past it (no cap without a goal, or with b = 0).
fn braking_cap(spec: &AvoidSpec, to_goal_m: Option<f64>) -> f64 {
    match to_goal_m {
        Some(g) if spec.brake_m_s2 > 0.0 => {
            spec.max_speed_m_s.min((2.0 * spec.brake_m_s2 * g).sqrt())
        }
        _ => spec.max_speed_m_s,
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
