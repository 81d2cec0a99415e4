//! The linear-interpolation controller of Scaglia et al. 2010 (PAPER.md, steps 1–5).
//!
//! The paper writes each step as a quotient that is singular at some input (Δ = 0,
//! θez = θ). Here each is rewritten in an algebraically identical form that is finite
//! for every finite input; the tests check the rewritten forms against the paper's at
//! ordinary points and against the paper's stated limits at the singular ones.
//!
//! A property worth knowing when reading error figures: once the robot is on the
//! reference at every sample, its heading deviation d from the path tangent obeys
//! d\[n+1\] = −(1 − kθ)·d\[n\] + kθ·d\[n−1\], whose roots are kθ and −1. The −1 mode is not
//! damped: the heading keeps alternating about the tangent by whatever the approach left,
//! the positions at the samples stay exact, and the arcs between samples bulge in and out.
//! That is why the inter-sample error depends on the start, not on Vref·To alone.

use super::gains::LicGains;
use super::{Diagnostics, Tracker, TrackerEntry, TrackerFault, TrackerInput, TrackerOutput};
use crate::names::TrackerName;
use crate::pose::{nearest_branch, wrap_to_pi, Vec2};

/// The paper's controller in a registry: its gains are the top of `[tracker]`.
pub fn entry() -> TrackerEntry {
    TrackerEntry::new(
        TrackerName::SCAGLIA2010,
        "Scaglia et al. 2010, linear interpolation: the paper's controller",
        |context| {
            Ok(Box::new(LinearInterpolationTracker::new(
                context.paper_gains,
            )))
        },
    )
    .seedless()
}

/// The paper's controller, with its one piece of state: θez\[n\] from the previous step.
#[derive(Debug, Clone)]
pub struct LinearInterpolationTracker {
    gains: LicGains,
    /// θez\[n\]; `None` before the first step, when θez[0] = θ[0] is taken (no heading error).
    theta_ez_prev: Option<f64>,
}

impl LinearInterpolationTracker {
    /// The controller with gains kx, ky, kθ, before its first step.
    pub fn new(gains: LicGains) -> Self {
        Self {
            gains,
            theta_ez_prev: None,
        }
    }
}

/// Below this |Δ| (1 nm) the step is the paper's Δ = 0 case. The direction of a smaller
/// Δ is round-off, and θez = 2·atan2(Δy, Δx) − θ would follow it: a robot at rest on a
/// frozen reference would spin in place on noise. 1 nm is far above the round-off of
/// coordinates below 10⁶ m (≈ 2e-10 m) and far below any step a robot takes.
pub const STANDSTILL_M: f64 = 1e-9;

/// θez\[n+1\] of step 2: the end heading of the arc that leaves (x, y) with heading θ and
/// passes through (x + Δx, y + Δy), on the branch nearest θ.
///
/// The paper's W/V = 2(Δy cos θ − Δx sin θ)/(Δx² + Δy²) is evaluated with the unit
/// direction of Δ, so (W/V)·Δx stays finite however small or large Δ is. The paper's
/// case Δx = Δy = 0 gives θez = θ; it is taken for any |Δ| below [`STANDSTILL_M`].
pub fn arc_end_heading(theta: f64, dx: f64, dy: f64) -> f64 {
    let dist = dx.hypot(dy);
    if dist < STANDSTILL_M {
        return theta;
    }
    let (ux, uy) = (dx / dist, dy / dist);
    let (sin_t, cos_t) = theta.sin_cos();
    // (W/V)·|Δ|, so that (W/V)·Δx = curvature_dist·ux.
    let curvature_dist = 2.0 * (uy * cos_t - ux * sin_t);
    let raw = (curvature_dist * ux + sin_t).atan2(-curvature_dist * uy + cos_t);
    nearest_branch(raw, theta)
}

/// V\[n\] of step 4, the least-squares speed along the arc from θ to θez.
///
/// With δ = θez − θ and μ = (θ + θez)/2, a = 2 cos μ sin(δ/2) and b = 2 sin μ sin(δ/2),
/// so δ/(a² + b²)·(aΔx + bΔy)/To = (δ/2)/sin(δ/2) · (Δx cos μ + Δy sin μ)/To.
/// At δ → 0 this is the paper's limit (Δx cos θ + Δy sin θ)/To; δ is kept in (−π, π]
/// by the branch choice, where sin(δ/2) vanishes only at δ = 0.
pub fn least_squares_speed(theta: f64, theta_ez: f64, dx: f64, dy: f64, to: f64) -> f64 {
    let half = 0.5 * (theta_ez - theta);
    let mid = theta + half;
    let along = dx * mid.cos() + dy * mid.sin();
    let arc_over_chord = 1.0 / crate::pose::sinc(half);
    arc_over_chord * along / to
}

impl Tracker for LinearInterpolationTracker {
    fn step(&mut self, input: &TrackerInput<'_>) -> Result<TrackerOutput, TrackerFault> {
        let LicGains { kx, ky, ktheta } = self.gains;
        let to = input.to;
        let pose = input.pose;
        let theta = pose.theta;

        // Step 1: desired next position, errors decaying by kx, ky per step.
        let ref_now = input.reference.position;
        let xd = input.ref_next.x - kx * (ref_now.x - pose.x);
        let yd = input.ref_next.y - ky * (ref_now.y - pose.y);
        let (dx, dy) = (xd - pose.x, yd - pose.y);

        // Step 2: the heading that makes the arc pass through (xd, yd).
        let mut theta_ez = arc_end_heading(theta, dx, dy);
        let mut v = least_squares_speed(theta, theta_ez, dx, dy, to);

        // Step 5: near a fixed target, turn to θf instead.
        let mut final_heading_active = false;
        if let Some(fh) = input.final_heading {
            let error = (ref_now - pose.position()).norm();
            if error + to * v.abs() <= fh.epsilon {
                theta_ez = nearest_branch(fh.theta_f, theta);
                v = least_squares_speed(theta, theta_ez, dx, dy, to);
                final_heading_active = true;
            }
        }

        // Step 3: heading error decaying by kθ. The previous θez is compared with θ
        // through wrap_to_pi so that a pose source that wraps θ does not inject 2π.
        let theta_ez_prev = self.theta_ez_prev.unwrap_or(theta);
        let theta_d = theta_ez - ktheta * wrap_to_pi(theta_ez_prev - theta);

        // Step 4: the angular speed that reaches θd in one step.
        let w = (theta_d - theta) / to;

        self.theta_ez_prev = Some(theta_ez);
        Ok(TrackerOutput {
            v,
            w,
            aim: Vec2::new(xd, yd),
            finishing: final_heading_active,
            diagnostics: Diagnostics::new(
                TrackerName::SCAGLIA2010,
                [
                    ("xd", xd),
                    ("yd", yd),
                    ("theta_ez", theta_ez),
                    ("theta_d", theta_d),
                ],
            ),
        })
    }
}
