//! Reference trajectories (xref, yref)(t) and their heading θref(t).
//!
//! Every reference is a function of simulated time only, so the tracker can ask for
//! ref\[n\] and ref\[n+1\] at the sampling instants without any state. A reference may
//! *freeze* (PAPER.md experiment 1): from `freeze_at` on, (xref, yref) stay where they were.

pub mod csv;
mod file;

pub use file::{ReferenceFile, MAX_WAYPOINTS, MIN_SEGMENT_M};

use crate::pose::Vec2;
use std::f64::consts::FRAC_PI_2;

/// Direction of travel round a circle.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, serde::Serialize, schemars::JsonSchema,
)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    /// Counter-clockwise, the paper's experiment 1.
    Ccw,
    /// Clockwise.
    Cw,
}

impl Direction {
    fn sign(self) -> f64 {
        match self {
            Direction::Ccw => 1.0,
            Direction::Cw => -1.0,
        }
    }
}

/// The geometric path and how it is traversed.
#[derive(Debug, Clone, PartialEq)]
pub enum Path {
    /// From `a` to `b` at constant speed `vref`, then holding at `b`.
    Line {
        /// Start, world frame, m.
        a: Vec2,
        /// End, world frame, m.
        b: Vec2,
        /// Speed along the line, m/s.
        vref: f64,
    },
    /// Round `center` at constant speed `vref` (so Wref = vref / radius), starting at
    /// polar angle `start_angle`.
    Circle {
        /// Centre, world frame, m.
        center: Vec2,
        /// Radius, m.
        radius: f64,
        /// Speed along the circle, m/s.
        vref: f64,
        /// Polar angle of the start round `center`, rad.
        start_angle: f64,
        /// Which way round.
        direction: Direction,
    },
    /// Through `points` in turn at constant speed `vref` along the path, then holding at
    /// the last. Corners are not rounded: the reference turns on the spot at each
    /// waypoint (its heading jumps; its position is continuous), as a polyline is.
    Polyline {
        /// The waypoints, world frame, m.
        points: Vec<Vec2>,
        /// Speed along the path, m/s.
        vref: f64,
        /// Path length to each point from the first (0 first), m.
        lengths: Vec<f64>,
        /// Each segment's heading, unwrapped along the path, rad.
        headings: Vec<f64>,
    },
    /// Timed positions (a CSV of t, x, y), straight between samples, holding at the last.
    /// Between samples the reference moves at the samples' speed along the chord; its
    /// heading is the chord's (the last moving chord's while it waits).
    Timed {
        /// Strictly increasing, s.
        times: Vec<f64>,
        /// The positions at `times`, world frame, m.
        points: Vec<Vec2>,
        /// Per segment k (points\[k\] → points\[k+1\]): heading, rad, and path length to its
        /// start, m.
        headings: Vec<f64>,
        /// Path length to each segment's start, m (see `headings`).
        lengths: Vec<f64>,
    },
    /// A fixed point to reach, then turn to `theta_f` once within `epsilon` (PAPER.md step 5).
    PoseTarget {
        /// The point to reach, world frame, m.
        target: Vec2,
        /// θf: the heading to turn to there, rad.
        theta_f: f64,
        /// ε: within this distance of the target the robot turns to θf, m.
        epsilon: f64,
    },
}

/// The final-orientation request of PAPER.md step 5: use θez = θf once
/// ‖e\[n\]‖ + To·|V\[n\]| ≤ ε.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FinalHeading {
    /// θf, rad.
    pub theta_f: f64,
    /// ε, m.
    pub epsilon: f64,
}

/// The reference at one instant: where it is, which way it points, how it moves.
#[derive(
    Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema,
)]
pub struct RefState {
    /// (xref, yref), m.
    #[schemars(with = "[f64; 2]")]
    pub position: Vec2,
    /// θref, rad (unwrapped).
    pub heading: f64,
    /// vref, m/s; zero once the reference has stopped.
    pub v: f64,
    /// ωref, rad/s.
    pub w: f64,
    /// dvref/dt, m/s².
    pub accel: f64,
    /// dωref/dt, rad/s².
    pub alpha: f64,
}

/// A reference trajectory: a path, traversed in simulated time, that may freeze.
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    /// The path, and how it is traversed.
    pub path: Path,
    /// Time (s) from which (xref, yref) stay fixed.
    pub freeze_at: Option<f64>,
    /// Once a line or circle has stopped (frozen, or at the end of the line), the robot
    /// finishes as at a pose target: within this ε (m) it turns to the reference's last
    /// heading (PAPER.md step 5). Without it, a robot at rest a millimetre beside the
    /// point would be asked to drive a half-circle to reach it, and would spin in place.
    pub stop_epsilon: f64,
}

/// The default `stop_epsilon`: the paper's ε of the positioning experiment.
pub const DEFAULT_STOP_EPSILON: f64 = 0.01;

impl Path {
    /// A polyline through `points` at `vref` (at least two points, no two in a row equal:
    /// checked when a world loads).
    pub fn polyline(points: Vec<Vec2>, vref: f64) -> Path {
        let mut lengths = Vec::with_capacity(points.len());
        let mut headings: Vec<f64> = Vec::with_capacity(points.len());
        let mut total = 0.0;
        for (i, p) in points.iter().enumerate() {
            if i > 0 {
                let d = p - points[i - 1];
                total += d.norm();
                let raw = d.y.atan2(d.x);
                // Unwrapped, so θref is continuous across ±π as the circle's is.
                headings.push(
                    headings
                        .last()
                        .map_or(raw, |&h| crate::pose::nearest_branch(raw, h)),
                );
            }
            lengths.push(total);
        }
        Path::Polyline {
            points,
            vref,
            lengths,
            headings,
        }
    }
}

impl Path {
    /// Timed positions (at least two, times strictly increasing: checked when a world
    /// loads).
    pub fn timed(times: Vec<f64>, points: Vec<Vec2>) -> Path {
        let segments = points.len() - 1;
        let mut headings = Vec::with_capacity(segments);
        let mut lengths = Vec::with_capacity(segments + 1);
        let mut total = 0.0;
        lengths.push(0.0);
        for k in 0..segments {
            let d = points[k + 1] - points[k];
            headings.push(d.y.atan2(d.x));
            total += d.norm();
            lengths.push(total);
        }
        // A segment that does not move takes the heading of the last one that did (or the
        // first that will).
        let moving = |k: usize| points[k + 1] != points[k];
        if let Some(first) = (0..segments).find(|&k| moving(k)) {
            let mut carry = headings[first];
            for (k, heading) in headings.iter_mut().enumerate() {
                if moving(k) {
                    // Unwrapped: the nearest branch to the heading before, so θref is
                    // continuous across ±π as the circle's is.
                    carry = crate::pose::nearest_branch(*heading, carry);
                }
                *heading = carry;
            }
        }
        Path::Timed {
            times,
            points,
            headings,
            lengths,
        }
    }
}

/// The segment of timed samples at time `t` (clamped): its index k and the fraction of
/// it done.
fn timed_segment(times: &[f64], t: f64) -> (usize, f64) {
    let last = times.len() - 2;
    let k = times
        .partition_point(|&s| s <= t)
        .saturating_sub(1)
        .min(last);
    let f = ((t - times[k]) / (times[k + 1] - times[k])).clamp(0.0, 1.0);
    (k, f)
}

/// The segment of a polyline at path length `s` (clamped to the path): its index k (from
/// points\[k\] to points\[k+1\]) and how far along it, m.
fn segment_at(lengths: &[f64], s: f64) -> (usize, f64) {
    let last = lengths.len() - 2;
    // The first point whose length exceeds s, less one; s at or past the end is on the last.
    let k = lengths
        .partition_point(|&l| l <= s)
        .saturating_sub(1)
        .min(last);
    (k, (s - lengths[k]).max(0.0))
}

impl Reference {
    /// Reference speed Vref (0 for a pose target).
    pub fn vref(&self) -> f64 {
        match &self.path {
            &Path::Line { vref, .. }
            | &Path::Circle { vref, .. }
            | &Path::Polyline { vref, .. } => vref,
            // The mean speed over the samples.
            Path::Timed { times, lengths, .. } => {
                lengths.last().unwrap_or(&0.0) / (times[times.len() - 1] - times[0])
            }
            Path::PoseTarget { .. } => 0.0,
        }
    }

    fn path_time(&self, t: f64) -> f64 {
        match self.freeze_at {
            Some(freeze) if t > freeze => freeze,
            _ => t,
        }
    }

    /// (xref, yref) at time `t`.
    pub fn position(&self, t: f64) -> Vec2 {
        let t = self.path_time(t);
        match &self.path {
            &Path::Line { a, b, vref } => {
                let length = (b - a).norm();
                let s = (vref * t).min(length);
                a + (b - a) * (s / length)
            }
            &Path::Circle {
                center,
                radius,
                vref,
                start_angle,
                direction,
            } => {
                let phi = start_angle + direction.sign() * vref * t / radius;
                center + radius * Vec2::new(phi.cos(), phi.sin())
            }
            Path::Polyline {
                points,
                vref,
                lengths,
                ..
            } => {
                let (k, along) = segment_at(lengths, vref * t);
                let (p, q) = (points[k], points[k + 1]);
                let length = lengths[k + 1] - lengths[k];
                p + (q - p) * (along / length).min(1.0)
            }
            Path::Timed { times, points, .. } => {
                let (k, f) = timed_segment(times, t);
                points[k] + (points[k + 1] - points[k]) * f
            }
            &Path::PoseTarget { target, .. } => target,
        }
    }

    /// θref at time `t`: the path's tangent (unwrapped), or θf for a pose target.
    pub fn heading(&self, t: f64) -> f64 {
        let t = self.path_time(t);
        match &self.path {
            &Path::Line { a, b, .. } => (b.y - a.y).atan2(b.x - a.x),
            Path::Polyline {
                vref,
                lengths,
                headings,
                ..
            } => headings[segment_at(lengths, vref * t).0],
            Path::Timed {
                times, headings, ..
            } => headings[timed_segment(times, t).0],
            &Path::Circle {
                radius,
                vref,
                start_angle,
                direction,
                ..
            } => {
                let sign = direction.sign();
                start_angle + sign * (vref * t / radius + FRAC_PI_2)
            }
            &Path::PoseTarget { theta_f, .. } => theta_f,
        }
    }

    /// The final-orientation request for the tracker at time `t`: always for a pose
    /// target, and for a line or circle once it has stopped.
    pub fn final_heading(&self, t: f64) -> Option<FinalHeading> {
        match self.path {
            Path::PoseTarget {
                theta_f, epsilon, ..
            } => Some(FinalHeading { theta_f, epsilon }),
            _ => match self.stops_at() {
                Some(stop) if t >= stop => Some(FinalHeading {
                    theta_f: self.heading(stop),
                    epsilon: self.stop_epsilon,
                }),
                _ => None,
            },
        }
    }

    /// The time from which the reference stops moving: the freeze, or the arrival at the
    /// end of a line. `None` if it moves for ever (a circle without a freeze); a pose
    /// target never moves, so its tracking phase is the whole run.
    pub fn stops_at(&self) -> Option<f64> {
        let arrival = match &self.path {
            &Path::Line { a, b, vref } => Some((b - a).norm() / vref),
            Path::Polyline { vref, lengths, .. } => lengths.last().map(|total| total / vref),
            Path::Timed { times, .. } => times.last().copied(),
            _ => None,
        };
        match (self.freeze_at, arrival) {
            (Some(f), Some(a)) => Some(f.min(a)),
            (f, a) => f.or(a),
        }
    }

    /// Where the reference ends up, if it stops: the end of a line, a pose target, or a
    /// frozen circle's last point.
    pub fn end_point(&self) -> Option<Vec2> {
        match self.path {
            Path::Circle { .. } => self.freeze_at.map(|f| self.position(f)),
            _ => self.destination(),
        }
    }

    /// Where the reference ends by design: the end of a line or a pose target, which
    /// the host may plan its stop for (a line frozen early still names its end). None for
    /// a circle: the paper freezes it at an instant the robot is not told of (the world's
    /// `freeze_at`). [`Reference::end_point`] is where it does stop, freeze included.
    pub fn destination(&self) -> Option<Vec2> {
        match &self.path {
            &Path::Line { b, .. } => Some(b),
            Path::Polyline { points, .. } | Path::Timed { points, .. } => points.last().copied(),
            &Path::PoseTarget { target, .. } => Some(target),
            Path::Circle { .. } => None,
        }
    }

    /// The reference at time `t` as a tracker sees it: pose, (vref, ωref) and their rates.
    ///
    /// Every path here moves at constant speed and curvature until it stops, so the
    /// accelerations are zero wherever they are defined; at the stop (an impulse) the
    /// velocities drop to zero and the accelerations are reported as zero too.
    pub fn state(&self, t: f64) -> RefState {
        // Timed samples hold their first point until their first time.
        let started = match &self.path {
            Path::Timed { times, .. } => t >= times[0],
            _ => true,
        };
        let moving = started && self.stops_at().is_none_or(|stop| t < stop);
        let (v, w) = match &self.path {
            // A polyline turns only at its waypoints, on the spot: ωref is zero between.
            &Path::Line { vref, .. } | &Path::Polyline { vref, .. } if moving => (vref, 0.0),
            Path::Timed { times, lengths, .. } if moving => {
                let (k, _) = timed_segment(times, self.path_time(t));
                (
                    (lengths[k + 1] - lengths[k]) / (times[k + 1] - times[k]),
                    0.0,
                )
            }
            Path::Circle {
                vref,
                radius,
                direction,
                ..
            } if moving => (*vref, direction.sign() * vref / radius),
            _ => (0.0, 0.0),
        };
        RefState {
            position: self.position(t),
            heading: self.heading(t),
            v,
            w,
            accel: 0.0,
            alpha: 0.0,
        }
    }

    /// How far the reference point has travelled by time `t`, m.
    pub fn travelled(&self, t: f64) -> f64 {
        let t = self.path_time(t);
        match &self.path {
            &Path::Line { a, b, vref } => (vref * t).min((b - a).norm()),
            Path::Polyline { vref, lengths, .. } => (vref * t).min(*lengths.last().unwrap_or(&0.0)),
            &Path::Circle { vref, .. } => vref * t,
            Path::Timed { times, lengths, .. } => {
                let (k, f) = timed_segment(times, t);
                lengths[k] + f * (lengths[k + 1] - lengths[k])
            }
            Path::PoseTarget { .. } => 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn circle(freeze_at: Option<f64>) -> Reference {
        Reference {
            path: Path::Circle {
                center: Vec2::new(0.0, 0.0),
                radius: 1.0,
                vref: 0.5,
                start_angle: 0.0,
                direction: Direction::Ccw,
            },
            freeze_at,
            stop_epsilon: DEFAULT_STOP_EPSILON,
        }
    }

    #[test]
    fn circle_moves_at_vref_counter_clockwise() {
        let r = circle(None);
        assert!((r.position(0.0) - Vec2::new(1.0, 0.0)).norm() < 1e-15);
        // A quarter turn of a 1 m circle at 0.5 m/s takes π s.
        let q = r.position(std::f64::consts::PI);
        assert!((q - Vec2::new(0.0, 1.0)).norm() < 1e-12);
        assert!((r.heading(0.0) - FRAC_PI_2).abs() < 1e-15);
    }

    #[test]
    fn freeze_holds_position() {
        let r = circle(Some(2.0));
        assert_eq!(r.position(2.0), r.position(7.5));
        assert_ne!(r.position(1.9), r.position(2.0));
        assert_eq!(r.stops_at(), Some(2.0));
        assert!(r.final_heading(1.9).is_none());
        let fh = r.final_heading(5.0).unwrap();
        assert_eq!(fh.theta_f, r.heading(2.0));
    }

    #[test]
    fn a_polyline_is_walked_at_vref_corner_to_corner() {
        // An L: 3 m east, then 4 m north, at 0.5 m/s.
        let points = vec![
            Vec2::new(0.0, 0.0),
            Vec2::new(3.0, 0.0),
            Vec2::new(3.0, 4.0),
        ];
        let r = Reference {
            path: Path::polyline(points, 0.5),
            freeze_at: None,
            stop_epsilon: DEFAULT_STOP_EPSILON,
        };
        assert_eq!(r.stops_at(), Some(14.0));
        assert!((r.position(2.0) - Vec2::new(1.0, 0.0)).norm() < 1e-15);
        // The corner at t = 6 s, then 1 m up the second leg at t = 8 s.
        assert!((r.position(6.0) - Vec2::new(3.0, 0.0)).norm() < 1e-15);
        assert!((r.position(8.0) - Vec2::new(3.0, 1.0)).norm() < 1e-15);
        assert_eq!(r.heading(5.9), 0.0);
        assert!((r.heading(6.1) - FRAC_PI_2).abs() < 1e-15);
        assert_eq!(r.position(20.0), Vec2::new(3.0, 4.0));
        assert_eq!(r.destination(), Some(Vec2::new(3.0, 4.0)));
        assert!((r.travelled(100.0) - 7.0).abs() < 1e-15);
        assert_eq!(r.state(3.0).v, 0.5);
        assert_eq!(r.state(15.0).v, 0.0);
    }

    #[test]
    fn timed_samples_are_joined_by_chords_and_a_wait_keeps_its_heading() {
        let times = vec![1.0, 2.0, 3.0, 5.0];
        let points = vec![
            Vec2::new(0.0, 0.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(1.0, 2.0),
        ];
        let r = Reference {
            path: Path::timed(times, points),
            freeze_at: None,
            stop_epsilon: DEFAULT_STOP_EPSILON,
        };
        assert_eq!(r.position(0.0), Vec2::new(0.0, 0.0));
        assert_eq!(r.position(1.5), Vec2::new(0.5, 0.0));
        assert_eq!(r.position(4.0), Vec2::new(1.0, 1.0));
        assert_eq!(r.position(9.0), Vec2::new(1.0, 2.0));
        // Waiting from 2 s to 3 s, it keeps the heading it arrived with.
        assert_eq!(r.heading(2.5), 0.0);
        assert!((r.heading(4.0) - FRAC_PI_2).abs() < 1e-15);
        assert_eq!(
            (r.state(1.5).v, r.state(2.5).v, r.state(4.0).v),
            (1.0, 0.0, 1.0)
        );
        assert_eq!(r.stops_at(), Some(5.0));
        assert_eq!(r.travelled(4.0), 2.0);
        assert!((r.vref() - 0.75).abs() < 1e-15);
    }

    #[test]
    fn timed_samples_stand_still_before_their_first_time_and_headings_unwrap() {
        // Starting at t = 3 s, and going round a square anticlockwise past ±π twice.
        let times = vec![3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0];
        let points = [
            (0.0, 0.0),
            (1.0, 0.0),
            (1.0, 1.0),
            (0.0, 1.0),
            (0.0, 0.0),
            (1.0, 0.0),
            (1.0, 1.0),
        ]
        .map(|(x, y)| Vec2::new(x, y))
        .to_vec();
        let r = Reference {
            path: Path::timed(times, points.clone()),
            freeze_at: None,
            stop_epsilon: DEFAULT_STOP_EPSILON,
        };
        assert_eq!(r.state(2.0).v, 0.0, "not moving before its first time");
        assert_eq!(r.position(2.0), Vec2::new(0.0, 0.0));
        assert_eq!(r.state(3.5).v, 1.0);
        // Headings 0, π/2, π, 3π/2, 2π, 5π/2: continuous, not wrapped to (−π, π].
        for (k, t) in [3.5, 4.5, 5.5, 6.5, 7.5, 8.5].iter().enumerate() {
            assert!(
                (r.heading(*t) - k as f64 * FRAC_PI_2).abs() < 1e-12,
                "{t}: {}",
                r.heading(*t)
            );
        }
        let poly = Reference {
            path: Path::polyline(points, 1.0),
            freeze_at: None,
            stop_epsilon: DEFAULT_STOP_EPSILON,
        };
        assert!((poly.heading(5.5) - 5.0 * FRAC_PI_2).abs() < 1e-12);
    }

    #[test]
    fn line_stops_at_its_end() {
        let r = Reference {
            path: Path::Line {
                a: Vec2::new(-2.0, -5.0),
                b: Vec2::new(4.75, 3.25),
                vref: 0.37,
            },
            freeze_at: None,
            stop_epsilon: DEFAULT_STOP_EPSILON,
        };
        let t_end = r.stops_at().unwrap();
        assert!((t_end - (6.75f64.hypot(8.25) / 0.37)).abs() < 1e-12);
        assert!((r.position(t_end + 10.0) - Vec2::new(4.75, 3.25)).norm() < 1e-12);
        let mid = r.position(t_end / 2.0);
        assert!((mid - Vec2::new(1.375, -0.875)).norm() < 1e-12);
    }
}
