//! The error figures of a run, computed from its trace.
//!
//! **Error** is the paper's: e\[n\] = ‖(xref, yref)\[n\] − (x, y)\[n\]‖ at the sampling
//! instants, with the pose the tracker used.
//!
//! **Tracking phase**: the samples before the reference stops moving (its freeze, or the
//! end of a line); the whole run if it never stops.
//!
//! **Settled** ("once the robot has reached the path"): the steady state is the last
//! `tail_fraction` of the tracking phase, and its largest error e_ss sets a band
//! `max(margin · e_ss, floor_m)`. The robot has settled at the first sample from which
//! the error stays inside that band for `hold_s`; everything from there to the end of the
//! tracking phase counts, later excursions included. With the defaults (a quarter, 1.05,
//! 1e-10 m, 1 s), the transient of the approach (or of a start from rest) is excluded
//! and the figure is the steady-state maximum, the one the paper's tables report; on the
//! exact plant, which converges to round-off, the floor takes over.
//!
//! **Inter-sample error**: the largest true error at the physics ticks between the
//! settled samples, the chord-versus-arc size of the paper's Table 2.
//!
//! **Freeze**: from `freeze_at` on, judged apart: the error at the end and how often V
//! changed sign (|V| ≤ 1e-6 m/s counts as no sign).

use crate::pose::wrap_to_pi;
use crate::sim::{Sample, Trace};
use crate::world::World;
use serde::Serialize;

/// Commands this small count as "no sign" when counting reversals of V.
const V_SIGN_DEADBAND: f64 = 1e-6;

/// The error figures of a run, from its trace (each defined in the module docs).
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct Metrics {
    /// Time of the first settled sample, s.
    pub settle_time_s: Option<f64>,
    /// Max error e\[n\] over the settled samples, with the tracker's pose, m; `None` if the
    /// run never settled.
    #[schemars(range(min = 0.0))]
    pub max_error_m: Option<f64>,
    /// RMS of e\[n\] over the settled samples, m.
    #[schemars(range(min = 0.0))]
    pub rms_error_m: Option<f64>,
    /// Max error over the settled samples with the true pose, m.
    #[schemars(range(min = 0.0))]
    pub max_error_truth_m: Option<f64>,
    /// Largest true error at the ticks between the settled samples, m (the paper's Table 2
    /// figure).
    #[schemars(range(min = 0.0))]
    pub inter_sample_max_error_m: Option<f64>,
    /// When the tracking phase ends (reference stops), s; `None` if it never does.
    pub tracking_end_s: Option<f64>,
    /// e\[n\] at the last sample, with the tracker's pose, m; `null` in JSON for a run
    /// that took no sample (its controller never started).
    #[schemars(with = "Option<f64>", range(min = 0.0))]
    pub final_error_m: f64,
    /// The same with the true pose, m (`null` as above).
    #[schemars(with = "Option<f64>", range(min = 0.0))]
    pub final_error_truth_m: f64,
    /// θ − θref at the last sample, wrapped to (−π, π], rad (`null` as above).
    #[schemars(with = "Option<f64>")]
    pub final_heading_error_rad: f64,
    /// The run from the freeze on, if the reference froze within it.
    pub freeze: Option<FreezeMetrics>,
    /// Closest approach of the true pose to the reference's end point, m.
    #[schemars(range(min = 0.0))]
    pub goal_distance_m: Option<f64>,
    /// Smallest chassis–obstacle distance at the sampling instants, by truth, m.
    #[schemars(range(min = 0.0))]
    pub min_clearance_m: Option<f64>,
    /// The path driven beyond the path the reference took (a straight run to a pose
    /// target), m; 0 where the robot drove no more than it (held up, or behind).
    #[schemars(range(min = 0.0))]
    pub detour_length_m: f64,
    /// Max error over the settled samples at which the avoider was idle, m.
    #[schemars(range(min = 0.0))]
    pub max_error_clear_m: Option<f64>,
    /// Whether the avoider changed the command at any settled sample (turned it away,
    /// slowed it for the path ahead, capped its speed): then the errors above include its
    /// detour, and the summary says so. Not in the JSON, whose readers have
    /// `max_error_clear_m` beside `max_error_m`.
    #[serde(skip)]
    pub avoider_acted: bool,
}

/// How the robot stopped on a frozen reference (the paper's experiment 1).
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct FreezeMetrics {
    /// When the reference froze, s.
    pub at_s: f64,
    /// Error at the last sample, m.
    #[schemars(range(min = 0.0))]
    pub final_error_m: f64,
    /// Sign changes of V from the freeze on (|V| ≤ 1e-6 m/s counts as no sign).
    pub v_sign_changes: u32,
    /// |V| of the last command, m/s.
    pub final_speed_m_per_s: f64,
}

fn max_of(values: impl Iterator<Item = f64>) -> Option<f64> {
    values.fold(None, |m, v| Some(m.map_or(v, |m: f64| m.max(v))))
}

fn min_of(values: impl Iterator<Item = f64>) -> Option<f64> {
    values.fold(None, |m, v| Some(m.map_or(v, |m: f64| m.min(v))))
}

/// Counts sign changes of `values`, skipping those inside the dead band.
pub fn sign_changes(values: impl Iterator<Item = f64>) -> u32 {
    let mut last = 0.0f64;
    let mut changes = 0;
    for v in values.filter(|v| v.abs() > V_SIGN_DEADBAND) {
        if last != 0.0 && v.signum() != last {
            changes += 1;
        }
        last = v.signum();
    }
    changes
}

/// Index of the first settled sample in `tracking`, by the rule in the module docs;
/// `hold` is `hold_s` in samples.
fn settle_index(
    tracking: &[Sample],
    rule: &crate::world::SettleRule,
    hold: usize,
) -> Option<usize> {
    if tracking.is_empty() {
        return None;
    }
    let tail_len = ((tracking.len() as f64 * rule.tail_fraction).ceil() as usize).max(1);
    let tail = &tracking[tracking.len() - tail_len..];
    let steady = max_of(tail.iter().map(|s| s.error_m))?;
    let band = (rule.margin * steady).max(rule.floor_m);
    // The first run of `hold` + 1 consecutive samples inside the band; the tail is inside
    // by construction, so a run that reaches the end of the phase also counts.
    let mut run = 0;
    for (i, s) in tracking.iter().enumerate() {
        if s.error_m <= band {
            run += 1;
            if run > hold || i + 1 == tracking.len() {
                return Some(i + 1 - run);
            }
        } else {
            run = 0;
        }
    }
    None
}

impl Metrics {
    /// The figures of a run that took no sample (its controller failed at the first
    /// step): nothing measured, the final errors not numbers (null in JSON).
    fn unmeasured(world: &World) -> Self {
        Self {
            settle_time_s: None,
            max_error_m: None,
            rms_error_m: None,
            max_error_truth_m: None,
            inter_sample_max_error_m: None,
            tracking_end_s: world.reference.stops_at(),
            final_error_m: f64::NAN,
            final_error_truth_m: f64::NAN,
            final_heading_error_rad: f64::NAN,
            freeze: None,
            goal_distance_m: None,
            min_clearance_m: None,
            detour_length_m: 0.0,
            max_error_clear_m: None,
            avoider_acted: false,
        }
    }
}

/// The figures of `trace`, a run of `world`.
pub fn evaluate(world: &World, trace: &Trace) -> Metrics {
    let samples = &trace.samples;
    if samples.is_empty() {
        return Metrics::unmeasured(world);
    }
    let tracking_end_s = world.reference.stops_at();
    let tracking_len = match tracking_end_s {
        Some(end) => samples.iter().take_while(|s| s.t < end).count(),
        None => samples.len(),
    };
    let tracking = &samples[..tracking_len];
    let hold = (world.settle.hold_s / world.to).round() as usize;
    let settled_from = settle_index(tracking, &world.settle, hold);
    let settled = settled_from.map_or(&[][..], |i| &tracking[i..]);

    let max_error_m = max_of(settled.iter().map(|s| s.error_m));
    let rms_error_m = (!settled.is_empty()).then(|| {
        let sum: f64 = settled.iter().map(|s| s.error_m * s.error_m).sum();
        (sum / settled.len() as f64).sqrt()
    });
    // Interval n runs from sample n to n+1; only those ending inside the settled phase.
    let intervals = settled.len().saturating_sub(1);
    let inter_sample_max_error_m = max_of(
        settled[..intervals]
            .iter()
            .filter_map(|s| s.inter_sample_max_m),
    );

    let last = samples.last().expect("a run has at least one sample");
    let freeze = world
        .reference
        .freeze_at
        .filter(|&at| at <= trace.sim_time())
        .map(|at| {
            let after = samples.iter().filter(|s| s.t >= at);
            FreezeMetrics {
                at_s: at,
                final_error_m: last.error_m,
                v_sign_changes: sign_changes(after.map(|s| s.out.v)),
                final_speed_m_per_s: last.out.v.abs(),
            }
        });

    let goal = world.reference.end_point();
    let goal_distance_m = goal.and_then(|g| {
        min_of(
            samples
                .iter()
                .map(|s| (s.pose_in_world.position() - g).norm()),
        )
    });
    let reference_length = match (&world.reference.path, goal) {
        (crate::reference::Path::PoseTarget { .. }, Some(g)) => (g - world.start.position()).norm(),
        _ => world.reference.travelled(trace.sim_time()),
    };
    let idle = |s: &&Sample| s.avoidance.is_none_or(|a| a.activation == 0.0);

    Metrics {
        goal_distance_m,
        min_clearance_m: min_of(samples.iter().filter_map(|s| s.clearance_m)),
        // A length: a robot that drove less than the reference made no detour.
        detour_length_m: (trace.counters.distance_driven_m - reference_length).max(0.0),
        max_error_clear_m: max_of(settled.iter().filter(idle).map(|s| s.error_m)),
        avoider_acted: settled
            .iter()
            .any(|s| s.v_out != s.out.v || s.w_out != s.out.w),
        settle_time_s: settled.first().map(|s| s.t),
        max_error_m,
        rms_error_m,
        max_error_truth_m: max_of(settled.iter().map(|s| s.error_truth_m)),
        inter_sample_max_error_m,
        tracking_end_s,
        final_error_m: last.error_m,
        final_error_truth_m: last.error_truth_m,
        final_heading_error_rad: wrap_to_pi(last.pose.theta - last.reference.heading),
        freeze,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sign_changes_ignore_the_dead_band() {
        let v = [0.3, 0.1, 1e-9, -1e-9, 0.2, -0.1, -0.2, 0.0, 0.1];
        assert_eq!(sign_changes(v.into_iter()), 2);
        assert_eq!(sign_changes([0.0, 1e-7].into_iter()), 0);
    }
}
