//! The final approach the three baselines share once the reference has stopped.
//!
//! None of their papers says what to do when the reference stops with the robot off it,
//! and each then stalls: Kanayama's ω = ωref + vref·(…) is zero at vref = 0 (its Lyapunov
//! function still decreases in xe, so the robot stops beside the goal, not on it); the
//! point-ahead law's heading dynamics run at vref/a, frozen at rest; pure pursuit's speed
//! law closes only the along-track error. Brockett's condition says no smooth
//! time-invariant law can do better at a fixed posture, so this is a switch, like the
//! paper's own step 5 (PAPER.md):
//! - farther than ε from the end point, each tracker drives its own law at a virtual
//!   reference that faces the end point from the robot (in its file);
//! - with the end point well off the heading (bearing beyond ±[`TURN_FIRST_RAD`]), it
//!   turns in place to face it first: the three approach laws drive at a point ahead, and
//!   at ±90° pure pursuit's would ask for v = ω = 0 and stall there;
//! - within ε it turns in place to θf, as step 5 does.
//!
//! A pose target is a reference that has always stopped.

use super::TrackerInput;
use crate::pose::{wrap_to_pi, Vec2};

/// The cap on the approach's speed, m/s: Kanayama's v and its virtual vref*, pure
/// pursuit's v (the point-ahead law is bounded by its own saturation, l·√2). The paper's experiment-1
/// speed: a finishing move, not a race; Kanayama's lateral poles scale with vref*, and at
/// the 1.5 m/s a 2 m approach would ask for they ring on the physics robot.
pub const APPROACH_SPEED_M_S: f64 = 0.3;

/// Beyond this bearing error the robot turns in place before it approaches, rad (80°):
/// short of 90°, where a forward approach closes nothing and pure pursuit's v = ks·d·cos
/// is zero, with a margin larger than one step's turn at RotVelMax and To = 0.1 s (10°).
pub const TURN_FIRST_RAD: f64 = 80.0 * std::f64::consts::PI / 180.0;

/// Turn-in-place gain, s⁻¹: heading error halves in ≈ 0.35 s, slower than the servo's lag.
pub const TURN_GAIN: f64 = 2.0;

/// A stopped reference as the final approach sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stop {
    /// Where the reference stopped, world frame.
    pub goal: Vec2,
    /// ‖goal − p‖, m.
    pub distance: f64,
    /// The bearing of the goal from the robot, rad (θ when on it).
    pub bearing: f64,
    /// The bearing less the heading, in (−π, π].
    pub bearing_error: f64,
    /// θf of the reference: the heading to end at, rad.
    pub theta_f: f64,
    /// ε of the reference: within this distance of the goal the robot turns to θf, m.
    pub epsilon: f64,
}

/// The stop, if the reference has stopped (it asks for a final heading and stands still).
pub fn stopped(input: &TrackerInput) -> Option<Stop> {
    let fh = input.final_heading?;
    if input.reference.v != 0.0 {
        return None;
    }
    let goal = input.reference.position;
    let to_goal = goal - input.pose.position();
    let distance = to_goal.norm();
    let bearing = if distance > 0.0 {
        to_goal.y.atan2(to_goal.x)
    } else {
        input.pose.theta
    };
    Some(Stop {
        goal,
        distance,
        bearing,
        bearing_error: wrap_to_pi(bearing - input.pose.theta),
        theta_f: fh.theta_f,
        epsilon: fh.epsilon,
    })
}

/// The turn-in-place command towards heading `target`, bounded by `w_max`.
pub fn turn_to(target: f64, theta: f64, w_max: f64) -> f64 {
    (TURN_GAIN * wrap_to_pi(target - theta)).clamp(-w_max, w_max)
}

/// A turn-in-place phase: the command, and whether it is the last one (within ε, turning
/// to θf: what the avoider leaves to the tracker, as for the paper's step 5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Turn {
    /// Forward speed: 0 (a turn in place), m/s.
    pub v: f64,
    /// Turn rate, rad/s, within ±`w_max`.
    pub w: f64,
    /// Whether it is the turn to θf within ε of the goal (the last phase).
    pub at_goal: bool,
}

/// The command of the two turn-in-place phases, or `None` when the tracker should drive
/// its own approach.
pub fn settle(stop: &Stop, theta: f64, w_max: f64) -> Option<Turn> {
    let (target, at_goal) = if stop.distance <= stop.epsilon {
        (stop.theta_f, true)
    } else if stop.bearing_error.abs() > TURN_FIRST_RAD {
        (stop.bearing, false)
    } else {
        return None;
    };
    Some(Turn {
        v: 0.0,
        w: turn_to(target, theta, w_max),
        at_goal,
    })
}
