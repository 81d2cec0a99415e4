//! Which beams of a fan can meet a box: the laser's culling, so that a scan casts each
//! beam against the few obstacles in its direction rather than walking a tree per beam.
//!
//! Seen from a point outside it, an axis-aligned box covers an angle under π, bounded by
//! the directions of its corners; a beam outside that angle cannot meet anything inside
//! the box. The beams asked for are those whose direction lies within the angle widened
//! by [`SPAN_MARGIN_RAD`] and one beam on each side, so that no beam is lost to round-off
//! (a beam's direction is the f32 cosine and sine of its f64 angle; the box is f32).
//! From a point inside the box (or on it) every beam is asked for.

use std::f64::consts::TAU;
use std::ops::RangeInclusive;

/// How far past a box's corners a beam is still asked for, rad: far above the round-off
/// of an f32 direction (10⁻⁷), far below a beam spacing (0.5° is 8.7·10⁻³).
pub const SPAN_MARGIN_RAD: f64 = 1e-5;

/// A fan of `beams` beams from `origin`, the first at `first_rad` (world frame), then
/// every `step_rad` counter-clockwise.
#[derive(Debug, Clone, Copy)]
pub struct Fan {
    /// Where every beam starts, m.
    pub origin: [f64; 2],
    /// The first beam's direction, rad.
    pub first_rad: f64,
    /// The angle between beams, rad (positive).
    pub step_rad: f64,
    /// How many beams.
    pub beams: usize,
}

impl Fan {
    /// The indices of the beams that may meet the box `[mins, maxs]`: at most two runs
    /// (two when the box straddles the fan's seam at `first_rad` ± 2π).
    pub fn beams_meeting(
        &self,
        mins: [f64; 2],
        maxs: [f64; 2],
    ) -> [Option<RangeInclusive<usize>>; 2] {
        let all = Some(0..=self.beams - 1);
        let [ox, oy] = self.origin;
        let inside = (mins[0]..=maxs[0]).contains(&ox) && (mins[1]..=maxs[1]).contains(&oy);
        if inside || self.step_rad.is_nan() || self.step_rad <= 0.0 {
            return [all, None];
        }
        // Corner angles relative to the direction of the box's centre: all within
        // (−π/2 − …, …) of it, and never across the ±π cut, because the box is convex and
        // the origin is outside.
        let (cx, cy) = (
            (mins[0] + maxs[0]) / 2.0 - ox,
            (mins[1] + maxs[1]) / 2.0 - oy,
        );
        let centre = cy.atan2(cx);
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for (x, y) in [
            (mins[0], mins[1]),
            (maxs[0], mins[1]),
            (mins[0], maxs[1]),
            (maxs[0], maxs[1]),
        ] {
            let (dx, dy) = (x - ox, y - oy);
            let relative = (cx * dy - cy * dx).atan2(cx * dx + cy * dy);
            lo = lo.min(relative);
            hi = hi.max(relative);
        }
        if !(lo.is_finite() && hi.is_finite()) {
            return [all, None];
        }
        // The span's start as an angle past the first beam, in [0, 2π), and its width.
        let start = (centre + lo - SPAN_MARGIN_RAD - self.first_rad).rem_euclid(TAU);
        let width = hi - lo + 2.0 * SPAN_MARGIN_RAD;
        [start, start - TAU].map(|from| self.indices_between(from, from + width))
    }

    /// The beams whose angle past the first lies in `[from, to]`, with one more beam on
    /// each side.
    fn indices_between(&self, from: f64, to: f64) -> Option<RangeInclusive<usize>> {
        let last = (self.beams - 1) as f64;
        let lo = ((from / self.step_rad).floor() - 1.0).max(0.0);
        let hi = ((to / self.step_rad).ceil() + 1.0).min(last);
        (lo <= hi).then_some(lo as usize..=hi as usize)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_chacha::rand_core::SeedableRng;
    use rand_distr::{Distribution, Uniform};

    /// Whether the ray from `o` along `angle` meets the box (slab test, f64, unbounded).
    fn meets(o: [f64; 2], angle: f64, mins: [f64; 2], maxs: [f64; 2]) -> bool {
        let d = [angle.cos(), angle.sin()];
        let (mut t0, mut t1) = (0.0_f64, f64::INFINITY);
        for i in 0..2 {
            if d[i].abs() < 1e-300 {
                if o[i] < mins[i] || o[i] > maxs[i] {
                    return false;
                }
                continue;
            }
            let (a, b) = ((mins[i] - o[i]) / d[i], (maxs[i] - o[i]) / d[i]);
            t0 = t0.max(a.min(b));
            t1 = t1.min(a.max(b));
        }
        t0 <= t1
    }

    #[test]
    fn every_beam_that_meets_a_box_is_among_those_asked_for() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut u = |a: f64, b: f64| Uniform::new(a, b).unwrap().sample(&mut rng);
        let (mut asked_total, mut meeting_total, mut all_total) = (0usize, 0usize, 0usize);
        for _ in 0..3000 {
            let beams = [2, 45, 181, 361, 1081][(u(0.0, 5.0) as usize).min(4)];
            let fov = [std::f64::consts::PI, TAU, 0.3][(u(0.0, 3.0) as usize).min(2)];
            let fan = Fan {
                origin: [u(-3.0, 3.0), u(-3.0, 3.0)],
                first_rad: u(-10.0, 10.0),
                step_rad: fov / (beams - 1) as f64,
                beams,
            };
            let (x, y) = (u(-5.0, 5.0), u(-5.0, 5.0));
            let (w, h) = (u(0.0, 2.0), u(0.0, 2.0));
            let (mins, maxs) = ([x, y], [x + w, y + h]);
            let spans = fan.beams_meeting(mins, maxs);
            let asked = |i: usize| spans.iter().flatten().any(|r| r.contains(&i));
            for i in 0..beams {
                let angle = fan.first_rad + i as f64 * fan.step_rad;
                if meets(fan.origin, angle, mins, maxs) {
                    meeting_total += 1;
                    assert!(asked(i), "beam {i} of {fan:?} meets {mins:?}..{maxs:?}");
                }
                asked_total += usize::from(asked(i));
                all_total += 1;
            }
        }
        // And the culling culls: far fewer beams asked for than there are.
        assert!(meeting_total > 10_000, "{meeting_total}");
        assert!(
            asked_total < all_total / 3,
            "{asked_total} asked, {meeting_total} meeting, of {all_total}"
        );
    }

    #[test]
    fn from_inside_a_box_every_beam_is_asked_for() {
        let fan = Fan {
            origin: [0.5, 0.5],
            first_rad: 0.0,
            step_rad: 0.1,
            beams: 10,
        };
        assert_eq!(
            fan.beams_meeting([0.0, 0.0], [1.0, 1.0]),
            [Some(0..=9), None]
        );
    }
}
