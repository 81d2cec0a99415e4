//! Pure pursuit (Coulter 1992, "Implementation of the Pure Pursuit Path Tracking
//! Algorithm", CMU-RI-TR-92-01), with a speed law that makes it a trajectory tracker.
//!
//! The goal is the first point of the reference path, from the reference's present point
//! on, at distance L from the robot (the present point itself if it is already farther,
//! the path's end if the path ends sooner). The command steers the arc that leaves the
//! robot along its heading and passes through the goal (Coulter's eq. for γ):
//!
//! ```text
//! κ = 2·yg / d²     (xg, yg) the goal in the robot's frame, d its distance
//! ```
//!
//! Pure pursuit is a path follower and says nothing of speed. To follow a timed reference
//! the speed closes the along-track error, measured along the reference's own tangent t̂:
//! v = vref + ks·(pref − p)·t̂, bounded to [0, v_max] (pure pursuit drives forward only),
//! and ω = κ·v, bounded by w_max. A robot ahead of its reference waits for it; measured
//! along the robot's heading instead (Kanayama's xe), a robot that overshot facing away
//! would be told v = 0 for ever, and with v = 0 pure pursuit cannot turn.
//!
//! Once the reference stops, the approach is [`super::finish`]'s: the goal is the end
//! point and v = ks·d·cos(bearing error), at most `finish::APPROACH_SPEED_M_S`, so the
//! robot closes the distance whatever side of the end point it is on.
//!
//! Linearised about a straight path at speed v, the lateral offset y and heading error
//! obey ẏ = v·θ, θ̇ = −2v·(y + L·θ)/L²: poles (v/L)·(−1 ± i), damping 1/√2 whatever L,
//! settling in time ∝ L/v. On a circle of radius R > L the arc through a goal on the path
//! is the path itself, so a robot on the circle stays on it: no offset in steady state.
//!
//! Defaults: L = 0.4 m (inside the paper's 1 m circle's diameter, so the goal is on the
//! path ahead; at 0.1 m/s the lateral time constant L/v is 4 s); ks = 1 s⁻¹ (at 2 s⁻¹ the physics robot, caught
//! up after the lab's crate at TransVelMax, ran into the door frame: 3 collisions, seed 0,
//! measured); the bounds are the Pioneer's TransVelMax and RotVelMax.

use super::{
    finish, Diagnostics, Tracker, TrackerEntry, TrackerFault, TrackerInput, TrackerOutput,
    TrackerSettings,
};
use crate::names::TrackerName;
use crate::pose::Vec2;
use crate::reference::Reference;
use serde::{Deserialize, Serialize};

/// `[tracker.pure_pursuit]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct PurePursuitGains {
    /// L: the lookahead distance, m.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub lookahead: f64,
    /// ks: the along-track speed gain, s⁻¹.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub ks: f64,
    /// v bound, m/s.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub v_max: f64,
    /// |ω| bound, rad/s.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub w_max: f64,
}

impl Default for PurePursuitGains {
    fn default() -> Self {
        Self {
            lookahead: 0.4,
            ks: 1.0,
            v_max: 1.5,
            w_max: 100f64.to_radians(),
        }
    }
}

/// Every gain and bound finite and > 0 (the default check).
impl TrackerSettings for PurePursuitGains {}

/// Pure pursuit on the world's reference path.
#[derive(Debug, Clone)]
pub struct PurePursuitTracker {
    gains: PurePursuitGains,
    reference: Reference,
}

/// Pure pursuit in a registry, its gains in `[tracker.pure_pursuit]`; it follows the
/// world's reference path.
pub fn entry() -> TrackerEntry {
    TrackerEntry::with_settings(
        TrackerName::PURE_PURSUIT,
        "Pure pursuit (Coulter 1992) with a speed law on the along-track error",
        |gains: &PurePursuitGains, context| {
            Ok(Box::new(PurePursuitTracker::new(
                *gains,
                context.reference.clone(),
            )))
        },
    )
    .seedless()
}

impl PurePursuitTracker {
    /// Pure pursuit with `gains` along `reference`'s path.
    pub fn new(gains: PurePursuitGains, reference: Reference) -> Self {
        Self { gains, reference }
    }

    /// The goal point: the first point of the path from time `t` on at distance
    /// `lookahead` from `from`, found by marching along the path in steps of a tenth of the
    /// lookahead and bisecting the crossing. A path that stays inside the lookahead (a
    /// circle of radius under L/2) has no such point: the goal is then the farthest point
    /// the march saw, which on such a circle is the opposite point, whose arc is the circle.
    pub fn goal(&self, from: Vec2, t: f64) -> Vec2 {
        let lookahead = self.gains.lookahead;
        let r = &self.reference;
        let distance = |s: f64| (r.position(s) - from).norm();
        if distance(t) >= lookahead {
            return r.position(t);
        }
        let speed = r.vref();
        // A pose target, or a path that has stopped: its end is the goal.
        let end = r.stops_at().map_or(f64::INFINITY, |stop| stop.max(t));
        if speed <= 0.0 || t >= end {
            return r.position(t);
        }
        let step = 0.1 * lookahead / speed;
        // The path cannot be more than a lookahead away after 2·L of arc plus the robot's
        // own offset from it, so a bounded march finds the crossing or the end.
        let mut lo = t;
        let mut farthest = (distance(t), t);
        for _ in 0..MAX_MARCH {
            let hi = (lo + step).min(end);
            if distance(hi) > farthest.0 {
                farthest = (distance(hi), hi);
            }
            if distance(hi) >= lookahead {
                let (mut a, mut b) = (lo, hi);
                for _ in 0..BISECTIONS {
                    let mid = 0.5 * (a + b);
                    if distance(mid) >= lookahead {
                        b = mid;
                    } else {
                        a = mid;
                    }
                }
                return r.position(b);
            }
            if hi >= end {
                return r.position(end);
            }
            lo = hi;
        }
        r.position(farthest.1)
    }
}

/// March steps before giving up on a crossing (a path that circles inside the lookahead).
const MAX_MARCH: usize = 400;
/// Bisections of the crossing's step: 2⁻⁴⁰ of it, far below a micrometre.
const BISECTIONS: usize = 40;

impl Tracker for PurePursuitTracker {
    fn step(&mut self, input: &TrackerInput<'_>) -> Result<TrackerOutput, TrackerFault> {
        let PurePursuitGains {
            ks, v_max, w_max, ..
        } = self.gains;
        let r = input.reference;
        let pose = input.pose;
        let stop = finish::stopped(input);
        if let Some(turn) = stop.and_then(|s| finish::settle(&s, pose.theta, w_max)) {
            return Ok(self.output(turn.v, turn.w, r.position, 0.0, 0.0, turn.at_goal));
        }
        let goal = match stop {
            Some(s) => s.goal,
            None => self.goal(pose.position(), input.t),
        };
        let goal_in_base = pose.inverse_transform_point(goal);
        let d2 = goal_in_base.norm_squared();
        let curvature = if d2 > 0.0 {
            2.0 * goal_in_base.y / d2
        } else {
            0.0
        };
        let along_track = match stop {
            Some(s) => s.distance * s.bearing_error.cos(),
            None => {
                let tangent = crate::pose::unit(r.heading);
                (r.position - pose.position()).dot(&tangent)
            }
        };
        let top = match stop {
            Some(_) => v_max.min(finish::APPROACH_SPEED_M_S),
            None => v_max,
        };
        let v = (r.v + ks * along_track).clamp(0.0, top);
        let w = (curvature * v).clamp(-w_max, w_max);
        Ok(self.output(v, w, goal, curvature, along_track, false))
    }
}

impl PurePursuitTracker {
    fn output(
        &self,
        v: f64,
        w: f64,
        goal: Vec2,
        curvature: f64,
        along_track: f64,
        at_goal: bool,
    ) -> TrackerOutput {
        TrackerOutput {
            v,
            w,
            aim: goal,
            finishing: at_goal,
            diagnostics: Diagnostics::new(
                TrackerName::PURE_PURSUIT,
                [
                    ("goal_x", goal.x),
                    ("goal_y", goal.y),
                    ("curvature", curvature),
                    ("along_track", along_track),
                ],
            ),
        }
    }
}
