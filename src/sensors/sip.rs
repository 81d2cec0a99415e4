//! The host's view of the odometry: the robot's last server information packet (SIP).
//!
//! ARCOS sends the odometry pose in a SIP once every SIP cycle (100 ms by default), and
//! the host's control cycle runs on the host's own clock. The two are not synchronised,
//! so the pose the controller reads at its sampling instant was taken some time before:
//! anywhere in [0, one SIP cycle). We draw that age afresh for every control step,
//! uniformly over whole ticks, from the run's seed (its own RNG stream), and hand the
//! tracker the odometry of that age.
//!
//! A constant age would be harmless on the circle (the stale pose follows the same
//! circle, a little behind); it is the *varying* age that the controller sees as a
//! jittering along-track error of up to Vref × one cycle, and reacts to. Of the effects
//! modelled, it is the one that gives the error by odometry Table 1's size (the README's
//! budget): with it off, the PID holds constant commands exactly and the error is < 1 mm.
//!
//! The SIP also carries the pose in the firmware's integer units ([`in_sip_units`]), so the
//! host sees it on a grid: the one effect on the pose the tracker reads that does not grow
//! with Vref.

use crate::pose::Pose;
use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Uniform};
use std::collections::VecDeque;

/// The RNG stream of the SIP ages (the laser's noise is stream 1).
const SIP_STREAM: u64 = 2;

/// The unit of the SIP's XPOS and YPOS on a P2DX, m: ARIA's DistConvFactor for the
/// P2DX (`ArRobotP2DX`, robotParams.cpp) is 0.84 mm per unit.
pub const SIP_DISTANCE_UNIT_M: f64 = 0.84e-3;
/// The unit of the SIP's THPOS, rad: 4096 to the turn (ARIA's AngleConvFactor, 0.001534).
pub const SIP_ANGLE_UNIT_RAD: f64 = std::f64::consts::TAU / 4096.0;

/// The pose as the SIP carries it: position and heading rounded to whole SIP units in the
/// robot's own odometry frame, whose origin is where the firmware started counting (the
/// start pose), then put back into the odometry frame. The heading stays unwrapped, as
/// the host keeps it.
pub fn in_sip_units(pose_in_odom: Pose, start_in_odom: Pose) -> Pose {
    let round = |x: f64, unit: f64| (x / unit).round() * unit;
    let (s, c) = start_in_odom.theta.sin_cos();
    let (dx, dy) = (
        pose_in_odom.x - start_in_odom.x,
        pose_in_odom.y - start_in_odom.y,
    );
    // The position in the firmware's frame (start_from_odom), on its grid.
    let (fx, fy) = (
        round(c * dx + s * dy, SIP_DISTANCE_UNIT_M),
        round(-s * dx + c * dy, SIP_DISTANCE_UNIT_M),
    );
    let heading = round(pose_in_odom.theta - start_in_odom.theta, SIP_ANGLE_UNIT_RAD);
    Pose::new(
        start_in_odom.x + c * fx - s * fy,
        start_in_odom.y + s * fx + c * fy,
        start_in_odom.theta + heading,
    )
}

#[derive(Debug, Clone)]
pub struct SipLink {
    /// Odometry at the last `cycle_ticks` ticks, newest last.
    history: VecDeque<Pose>,
    cycle_ticks: u64,
    age: Uniform<u64>,
    rng: ChaCha8Rng,
}

impl SipLink {
    /// `cycle_ticks`: the SIP cycle in physics ticks (≥ 1).
    pub fn new(cycle_ticks: u64, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(SIP_STREAM);
        let cycle_ticks = cycle_ticks.max(1);
        Self {
            history: VecDeque::with_capacity(cycle_ticks as usize),
            cycle_ticks,
            age: Uniform::new(0, cycle_ticks).expect("a non-empty range"),
            rng,
        }
    }

    /// The odometry at the current tick.
    pub fn push(&mut self, pose_in_odom: Pose) {
        if self.history.len() as u64 == self.cycle_ticks {
            self.history.pop_front();
        }
        self.history.push_back(pose_in_odom);
    }

    /// The pose the host reads now: 0 to `cycle_ticks − 1` ticks old (never older than
    /// the run).
    pub fn read(&mut self) -> Option<Pose> {
        let age = self.age.sample(&mut self.rng) as usize;
        let newest = self.history.len().checked_sub(1)?;
        Some(self.history[newest - age.min(newest)])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sip_pose_lies_on_the_firmware_grid_within_half_a_unit() {
        let start = Pose::new(-2.0, -5.0, 0.885);
        let (s, c) = start.theta.sin_cos();
        for i in 0..500 {
            let f = i as f64;
            let pose = Pose::new(-2.0 + 0.0137 * f, -5.0 + 0.0071 * f, 0.885 + 0.0123 * f);
            let sip = in_sip_units(pose, start);
            // In the firmware's frame: whole units, and within half a unit of the truth.
            let (dx, dy) = (sip.x - start.x, sip.y - start.y);
            let (fx, fy) = (c * dx + s * dy, -s * dx + c * dy);
            let th = sip.theta - start.theta;
            for (v, unit) in [
                (fx, SIP_DISTANCE_UNIT_M),
                (fy, SIP_DISTANCE_UNIT_M),
                (th, SIP_ANGLE_UNIT_RAD),
            ] {
                assert!(
                    ((v / unit) - (v / unit).round()).abs() < 1e-6,
                    "{v} not on the {unit} grid"
                );
            }
            assert!(
                (sip.position() - pose.position()).norm()
                    <= SIP_DISTANCE_UNIT_M / 2f64.sqrt() + 1e-12
            );
            assert!((sip.theta - pose.theta).abs() <= SIP_ANGLE_UNIT_RAD / 2.0 + 1e-12);
        }
        assert_eq!(in_sip_units(start, start), start);
    }

    #[test]
    fn the_pose_read_is_never_older_than_a_cycle_and_the_ages_cover_it() {
        let mut link = SipLink::new(100, 7);
        let mut ages = std::collections::BTreeSet::new();
        for tick in 0..10_000u64 {
            link.push(Pose::new(tick as f64, 0.0, 0.0));
            if tick >= 100 {
                let age = tick as f64 - link.read().expect("history").x;
                assert!((0.0..100.0).contains(&age), "age {age} at {tick}");
                ages.insert(age as u64);
            }
        }
        // 9 900 draws over 100 ages: every age turns up.
        assert_eq!(ages.len(), 100);
    }

    #[test]
    fn the_same_seed_reads_the_same_poses() {
        let reads = |seed| {
            let mut link = SipLink::new(50, seed);
            (0..500)
                .map(|t| {
                    link.push(Pose::new(t as f64, 0.0, 0.0));
                    link.read().expect("history").x
                })
                .collect::<Vec<_>>()
        };
        assert_eq!(reads(3), reads(3));
        assert_ne!(reads(3), reads(4));
        // Early on the age is capped by the run's own length.
        let mut link = SipLink::new(50, 1);
        assert_eq!(link.read(), None);
        link.push(Pose::new(1.0, 2.0, 3.0));
        assert_eq!(link.read(), Some(Pose::new(1.0, 2.0, 3.0)));
    }
}
