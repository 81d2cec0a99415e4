//! Kanayama, Kimura, Miyazaki & Noguchi 1990, "A stable tracking control method for an
//! autonomous mobile robot" (ICRA 1990): the baseline the paper compares itself with.
//!
//! With the error posture in the robot's frame,
//!
//! ```text
//! (xe, ye) = R(−θ)·(pref − p),   θe = θref − θ,
//! v = vref·cos θe + Kx·xe
//! ω = ωref + vref·(Ky·ye + Kθ·sin θe)
//! ```
//!
//! Linearised on a straight reference (ωref = 0) the error decouples: xe has the pole −Kx,
//! and (ye, θe) obey s² + vref·Kθ·s + vref²·Ky = 0, critically damped when Kθ = 2√Ky.
//!
//! The paper's gains, Kx = 10 s⁻¹, Ky = 64 m⁻², Kθ = 16 m⁻¹, are that critical case for a
//! robot that executes its command at once. Here the law is sampled (computed at nTo,
//! held over To, as every tracker in tracksim is) and the Pioneer's servo lags the command
//! by τ ≈ 0.15–0.25 s (tests/physics.rs). A loop pole faster than about 1/(τ + To/2) ≈
//! 3 s⁻¹ then rings: with the paper's gains the physics robot loses the circle at every
//! Vref (measured, 0.4–3.3 m); with Kx = 10 alone (Ky, Kθ the defaults) it is 0.11–0.82 m
//! off at 0.1–0.5 m/s and 3.6 m at 0.8 m/s. The defaults keep the paper's critical
//! damping and put every pole at or below 2.4 s⁻¹ up to Vref = 0.8 m/s:
//! Kx = 2 s⁻¹, Ky = 9 m⁻², Kθ = 2√Ky = 6 m⁻¹ (double pole −3·vref). The paper's own gains
//! are one table away: `[tracker.kanayama1990] kx = 10.0, ky = 64.0, ktheta = 16.0`.
//!
//! Once the reference stops, the approach is [`super::finish`]'s: the law above at a
//! virtual reference posture on the end point facing it from the robot, moving at
//! vref* = Kx·d (d its distance, at most `finish::APPROACH_SPEED_M_S`) and turning as the
//! bearing of the end point does, ωref* = v·sin θe / d, so that ω is not zero.
//!
//! The paper leaves saturation to the vehicle; the command is clipped at `v_max`, `w_max`
//! (the Pioneer's TransVelMax and RotVelMax) so that the ideal plant is not asked for
//! speeds the real robot would clip.

use super::{
    finish, Diagnostics, Tracker, TrackerEntry, TrackerFault, TrackerInput, TrackerOutput,
    TrackerSettings,
};
use crate::names::TrackerName;
use crate::pose::wrap_to_pi;
use serde::{Deserialize, Serialize};

/// `[tracker.kanayama1990]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct KanayamaGains {
    /// Kx, s⁻¹.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub kx: f64,
    /// Ky, m⁻².
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub ky: f64,
    /// Kθ, m⁻¹.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub ktheta: f64,
    /// |v| bound, m/s.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub v_max: f64,
    /// |ω| bound, rad/s.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub w_max: f64,
}

impl Default for KanayamaGains {
    fn default() -> Self {
        Self {
            kx: 2.0,
            ky: 9.0,
            ktheta: 6.0,
            v_max: 1.5,
            w_max: 100f64.to_radians(),
        }
    }
}

/// Every gain and bound finite and > 0 (the default check).
impl TrackerSettings for KanayamaGains {}

/// Kanayama et al. 1990's tracker with its gains (`[tracker.kanayama1990]`).
#[derive(Debug, Clone)]
pub struct KanayamaTracker {
    gains: KanayamaGains,
}

/// Kanayama's law in a registry, its gains in `[tracker.kanayama1990]`.
pub fn entry() -> TrackerEntry {
    TrackerEntry::with_settings(
        TrackerName::KANAYAMA1990,
        "Kanayama, Kimura, Miyazaki & Noguchi 1990: the baseline the paper compares itself with",
        |gains: &KanayamaGains, _| Ok(Box::new(KanayamaTracker::new(*gains))),
    )
    .seedless()
}

impl KanayamaTracker {
    /// The law with `gains`.
    pub fn new(gains: KanayamaGains) -> Self {
        Self { gains }
    }
}

impl Tracker for KanayamaTracker {
    fn step(&mut self, input: &TrackerInput<'_>) -> Result<TrackerOutput, TrackerFault> {
        let KanayamaGains {
            kx,
            ky,
            ktheta,
            w_max,
            ..
        } = self.gains;
        let pose = input.pose;
        let stop = finish::stopped(input);
        if let Some(turn) = stop.and_then(|s| finish::settle(&s, pose.theta, w_max)) {
            return Ok(self.output(input, turn.v, turn.w, [0.0; 3], turn.at_goal));
        }
        // The reference posture and its speed: the reference's own, or while stopped the
        // virtual one facing the end point.
        let (position, heading, vr) = match stop {
            Some(s) => {
                let vr = (kx * s.distance).min(finish::APPROACH_SPEED_M_S);
                (s.goal, s.bearing, vr)
            }
            None => {
                let r = input.reference;
                (r.position, r.heading, r.v)
            }
        };
        let error_in_base = pose.inverse_transform_point(position);
        let (xe, ye) = (error_in_base.x, error_in_base.y);
        let theta_e = wrap_to_pi(heading - pose.theta);
        let v = vr * theta_e.cos() + kx * xe;
        // A finishing move, not a race: at a stop the speed too is capped (Kx·xe alone
        // would ask for TransVelMax two metres out, and the physics robot overshoots).
        let v = match stop {
            Some(_) => v.clamp(-finish::APPROACH_SPEED_M_S, finish::APPROACH_SPEED_M_S),
            None => v,
        };
        // ωref: the reference's own, or the virtual reference's, whose heading is the
        // bearing of the goal and turns at v·sin θe / d as the robot drives at v. Taken as
        // zero, facing the goal is unstable within ≈ 0.4 m of it and the robot orbits.
        let wr = match stop {
            Some(s) => v * theta_e.sin() / s.distance,
            None => input.reference.w,
        };
        let w = wr + vr * (ky * ye + ktheta * theta_e.sin());
        Ok(self.output(input, v, w, [xe, ye, theta_e], false))
    }
}

impl KanayamaTracker {
    fn output(
        &self,
        input: &TrackerInput<'_>,
        v: f64,
        w: f64,
        [xe, ye, theta_e]: [f64; 3],
        at_goal: bool,
    ) -> TrackerOutput {
        let KanayamaGains { v_max, w_max, .. } = self.gains;
        TrackerOutput {
            v: v.clamp(-v_max, v_max),
            w: w.clamp(-w_max, w_max),
            aim: input.ref_next,
            finishing: at_goal,
            diagnostics: Diagnostics::new(
                TrackerName::KANAYAMA1990,
                [("xe", xe), ("ye", ye), ("theta_e", theta_e)],
            ),
        }
    }
}
