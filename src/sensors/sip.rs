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

use crate::pose::Pose;
use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Uniform};
use std::collections::VecDeque;

/// The RNG stream of the SIP ages (the laser's noise is stream 1).
const SIP_STREAM: u64 = 2;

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
