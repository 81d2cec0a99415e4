//! Input–output linearisation of a point ahead of the axle, with a saturated proportional
//! law: the kinematic controller the paper's research group runs on its Pioneers (Martins,
//! Celeste, Carelli, Sarcinelli-Filho & Bastos-Filho 2008, "An adaptive dynamic controller
//! for autonomous mobile robot trajectory tracking", Control Eng. Practice 16).
//!
//! The point h = p + a·(cos θ, sin θ) has ḣ = A(θ)·(u, ω) with A invertible for a ≠ 0, so
//!
//! ```text
//! (u, ω) = A(θ)⁻¹ · (ḣref + l·tanh(k·h̃ / l)),   h̃ = href − h,
//! A(θ)⁻¹ = [cos θ, sin θ; −sin θ / a, cos θ / a]
//! ```
//!
//! makes the point's error obey h̃̇ = −l·tanh(k·h̃/l): exponential at the rate k below the
//! saturation, at most l m/s of correction above it. What it leaves free is the heading:
//! on a straight reference at vref the internal dynamics θ̇ = −(vref/a)·sin(θ − θref) are
//! stable forward, so θ follows the reference's heading at the rate vref/a.
//!
//! The reference for h is the point a ahead of the reference pose along its heading,
//! href = pref + a·(cos θref, sin θref), with ḣref = vref·t̂ + a·ωref·n̂. A robot on the
//! reference with its heading then has h = href: no offset, on a line or a circle.
//!
//! Once the reference stops, the approach is [`super::finish`]'s: href is the end point
//! plus a along the bearing of the end point from the robot, held still (ḣref = 0), so
//! that h̃ = d·b̂ + a·(b̂ − ê(θ)): driving at it both closes d and turns to face the goal.
//!
//! Defaults, from the robot rather than a paper:
//! - k = 2 s⁻¹, a 0.5 s time constant, slower than the servo's 0.15–0.25 s lag so the
//!   outer loop stays out of the inner one's band;
//! - l = 0.4 m/s keeps vref + l under TransVelMax (1.5 m/s) for the paper's Vref;
//! - a = 0.3 m. The turn command is the lateral correction over a, and the heading
//!   converges at vref/a: a small a turns hard. At a = 0.15 m the physics robot, starting
//!   at the circle's centre a quarter-turn off, lost the circle from Vref = 0.4 m/s on
//!   (measured, 0.6–1.3 m); at 0.3 m it holds it from 0.1 to 0.8 m/s.

use super::{
    finish, Diagnostics, Tracker, TrackerEntry, TrackerFault, TrackerInput, TrackerOutput,
    TrackerSettings,
};
use crate::names::TrackerName;
use crate::pose::{rotate, unit, Vec2};
use serde::{Deserialize, Serialize};

/// `[tracker.pointahead]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct PointAheadGains {
    /// a: how far ahead of the axle the controlled point is, m.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub a: f64,
    /// k: the point error's convergence rate below saturation, s⁻¹ (kx = ky).
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub k: f64,
    /// l: the saturation of the correcting velocity, m/s (lx = ly).
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub l: f64,
}

impl Default for PointAheadGains {
    fn default() -> Self {
        Self {
            a: 0.3,
            k: 2.0,
            l: 0.4,
        }
    }
}

/// Every gain and bound finite and > 0 (the default check).
impl TrackerSettings for PointAheadGains {}

/// The point-ahead (input–output linearisation) tracker with its gains (`[tracker.pointahead]`).
#[derive(Debug, Clone)]
pub struct PointAheadTracker {
    gains: PointAheadGains,
}

/// The point-ahead law in a registry, its gains in `[tracker.pointahead]`.
pub fn entry() -> TrackerEntry {
    TrackerEntry::with_settings(
        TrackerName::POINTAHEAD,
        "Input–output linearisation of a point ahead of the axle (Martins et al. 2008)",
        |gains: &PointAheadGains, _| Ok(Box::new(PointAheadTracker::new(*gains))),
    )
    .seedless()
}

impl PointAheadTracker {
    /// The law with `gains`.
    pub fn new(gains: PointAheadGains) -> Self {
        Self { gains }
    }
}

impl Tracker for PointAheadTracker {
    fn step(&mut self, input: &TrackerInput<'_>) -> Result<TrackerOutput, TrackerFault> {
        let PointAheadGains { a, k, l } = self.gains;
        let r = input.reference;
        let pose = input.pose;
        let h = pose.position() + a * unit(pose.theta);
        let stop = finish::stopped(input);
        // No bound on ω in the law itself (each component of the correction is bounded by
        // l); the turn in place uses l/a, the turn a full lateral correction asks for.
        let turn = stop.and_then(|s| finish::settle(&s, pose.theta, l / a));
        let (h_ref, h_ref_dot) = match stop {
            Some(s) => (s.goal + a * unit(s.bearing), Vec2::zeros()),
            None => {
                let tangent = unit(r.heading);
                let normal = Vec2::new(-tangent.y, tangent.x);
                (r.position + a * tangent, r.v * tangent + a * r.w * normal)
            }
        };
        let h_error = h_ref - h;
        let (v, w) = match turn {
            Some(t) => (t.v, t.w),
            None => {
                let nu = h_ref_dot + h_error.map(|e| l * (k * e / l).tanh());
                // A(θ)⁻¹·ν: ν in the robot's frame, its lateral part divided by a.
                let nu_in_base = rotate(-pose.theta, nu);
                (nu_in_base.x, nu_in_base.y / a)
            }
        };
        Ok(TrackerOutput {
            v,
            w,
            aim: h_ref,
            finishing: turn.is_some_and(|t| t.at_goal),
            diagnostics: Diagnostics::new(
                TrackerName::POINTAHEAD,
                [
                    ("hx", h.x),
                    ("hy", h.y),
                    ("hx_ref", h_ref.x),
                    ("hy_ref", h_ref.y),
                    ("h_error", h_error.norm()),
                ],
            ),
        })
    }
}
