//! The host–robot link: when the host reads the robot's pose, and when its commands reach
//! the firmware.
//!
//! ARIA talks to the Pioneer's firmware (P2OS / ARCOS) over a serial line. The robot
//! sends a server information packet (SIP) with its odometry pose once every SIP cycle;
//! the host sends motion commands back. Three ways to run the host, `[link] mode`:
//!
//! - **`chained`** (the default, as ARIA runs): "reception of this SIP triggers a new
//!   iteration of ArRobot's synchronized task processing cycle … each SIP is handled as
//!   soon as possible after the robot sends it" (ARIA, `docs/overview.dox`; `ArRobot.cpp`:
//!   `myCycleChained = true`). The control step therefore *is* the SIP cycle, and the pose
//!   the tracker reads (`getPose()`, the last SIP's pose, not extrapolated) is always the
//!   same age: the SIP's time on the wire. The host's scheduling jitter delays only the
//!   command it sends back. The SIP cycle is a firmware setting (SipCycle in the CONFIG
//!   packet), so a To = 0.05 s controller runs with a 50 ms SIP; a world that asks for a
//!   chained link with `sip_cycle_s` ≠ To is refused.
//! - **`timer`**: the host runs its cycle on its own timer at To ("the robot's cycle will
//!   only be run every ArRobot::getCycleTime() milliseconds, and each time only the most
//!   recently read (oldest) SIP is used", ARIA `docs/overview.dox`, on
//!   `ArRobot::setCycleChained(false)`), while the firmware sends SIPs on its own clock. The pose's age is the deterministic beat of the two clocks, set by the
//!   timer's phase and the clocks' relative drift.
//! - **`ideal`**: the pose of the sampling instant and no delay on the command.
//!
//! **Wire times.** A byte is 10 bits on the line (8N1). P2OS runs at 9600 baud; AROS
//! ≥ 1.9 and ARCOS can switch to 38400 (ARIA's `SwitchToBaudRate` robot parameter). The
//! motion commands VEL and RVEL go out in the same cycle (`ArRobot::stateReflector`),
//! each a 9-byte packet (header 0xFA 0xFB, count, command, argument type, 2-byte argument,
//! 2-byte checksum: `ArRobotPacket`), 18 bytes in all.
//!
//! The link knows nothing of plants: the loop gives it the odometry every tick, asks it
//! for the pose at each control step, hands it the command, and takes delivery of the
//! command when the link says it has arrived.

use crate::pose::Pose;
use crate::spec::link::{Link, LinkMode};
use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Uniform};
use std::collections::VecDeque;

/// The RNG stream of the host's scheduling jitter (the laser's noise is stream 1).
const JITTER_STREAM: u64 = 2;

/// The link's state over a run: the recent odometry and the commands in flight.
#[derive(Debug, Clone)]
pub struct LinkState {
    link: Link,
    /// `link.max_age_ticks()`, kept: the history is trimmed to it every tick.
    max_age: u64,
    /// Odometry at the last `max_age + 1` ticks, newest last.
    history: VecDeque<Pose>,
    /// Commands on their way: (tick due at the firmware, V, W).
    in_flight: VecDeque<(u64, f64, f64)>,
    jitter: Uniform<u64>,
    rng: ChaCha8Rng,
}

impl LinkState {
    /// The link's state at the run's start: no odometry yet, nothing in flight, its
    /// scheduling jitter seeded by `seed`.
    pub fn new(link: Link, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(JITTER_STREAM);
        let max_age = link.max_age_ticks();
        Self {
            link,
            max_age,
            history: VecDeque::with_capacity(max_age as usize + 1),
            in_flight: VecDeque::new(),
            jitter: Uniform::new_inclusive(0, link.jitter_ticks).expect("a non-empty range"),
            rng,
        }
    }

    /// The robot's odometry at this tick (every tick, before any read at that tick).
    pub fn push(&mut self, pose_in_odom: Pose) {
        if self.history.len() as u64 > self.max_age {
            self.history.pop_front();
        }
        self.history.push_back(pose_in_odom);
    }

    /// The age, ticks, of the pose the host reads at host cycle start `tick`.
    pub fn age_ticks(&self, tick: u64) -> u64 {
        match self.link.mode {
            LinkMode::Ideal => 0,
            LinkMode::Chained => self.link.sip_wire_ticks,
            LinkMode::Timer => {
                let l = &self.link;
                let dt = l.dt;
                // Host time in the firmware's clock; SIP k leaves at k·cycle and arrives a
                // wire time later. The newest SIP that has arrived is the one read.
                let t_host = tick as f64 * dt * l.timer_rate + l.timer_phase_s;
                let cycle = l.sip_ticks as f64 * dt;
                let wire = l.sip_wire_ticks as f64 * dt;
                // A SIP that arrives at the instant of the host's tick is read (ties go to
                // the newer SIP, whatever the rounding).
                let k = ((t_host - wire) / cycle + 1e-9).floor();
                if k < 0.0 {
                    // No SIP yet: the robot at rest where it started (the oldest pose).
                    return self.max_age;
                }
                let age = ((t_host - k * cycle) / (dt * l.timer_rate)).round();
                (age.max(0.0) as u64).min(self.max_age)
            }
        }
    }

    /// The pose the host reads at `tick`: the odometry `age_ticks` old, never older than
    /// the run.
    pub fn read(&self, tick: u64) -> Option<Pose> {
        let age = self.age_ticks(tick);
        let newest = self.history.len().checked_sub(1)?;
        Some(self.history[newest - (age as usize).min(newest)])
    }

    /// The host sends (V, W) in the cycle that started at `tick`.
    pub fn send(&mut self, tick: u64, v: f64, w: f64) {
        // An ideal link has no jitter (0 ticks), like no delay.
        let due = tick + self.link.command_ticks + self.jitter.sample(&mut self.rng);
        // A command cannot overtake the one before it on a serial line, and takes its own
        // wire time behind it.
        let wire = self.link.command_wire_ticks;
        let due = self
            .in_flight
            .back()
            .map_or(due, |&(last, _, _)| due.max(last + wire));
        self.in_flight.push_back((due, v, w));
    }

    /// The newest command that has reached the firmware by `tick`, if any arrived.
    pub fn deliver(&mut self, tick: u64) -> Option<(f64, f64)> {
        let mut arrived = None;
        while let Some(&(due, v, w)) = self.in_flight.front() {
            if due > tick {
                break;
            }
            arrived = Some((v, w));
            self.in_flight.pop_front();
        }
        arrived
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::link::LinkSpec;

    fn link(mode: LinkMode, sip_ticks: u64) -> Link {
        Link {
            mode,
            sip_ticks,
            sip_wire_ticks: 42,
            command_ticks: 20,
            command_wire_ticks: 5,
            jitter_ticks: 2,
            timer_phase_s: 0.0,
            timer_rate: 1.0,
            dt: 0.001,
        }
    }

    fn history_reads(link: Link, ticks: u64, every: u64) -> Vec<u64> {
        let mut state = LinkState::new(link, 0);
        let mut ages = Vec::new();
        for tick in 0..ticks {
            state.push(Pose::new(tick as f64, 0.0, 0.0));
            if tick % every == 0 && tick > 200 {
                ages.push(tick - state.read(tick).unwrap().x as u64);
            }
        }
        ages
    }

    #[test]
    fn a_chained_host_reads_a_pose_one_wire_time_old() {
        let ages = history_reads(link(LinkMode::Chained, 100), 5_000, 100);
        assert!(ages.iter().all(|&a| a == 42), "{ages:?}");
        // 40 bytes at 9600 baud: 41.7 ms on the wire; at 38400, 10.4 ms.
        let spec = LinkSpec {
            baud: 9600,
            ..LinkSpec::pioneer_2dx()
        };
        assert!((spec.wire_s(spec.sip_bytes) - 0.041_667).abs() < 1e-6);
        assert!((spec.wire_s(spec.command_bytes) - 0.018_75).abs() < 1e-9);
        let fast = LinkSpec::pioneer_2dx();
        assert!((fast.wire_s(fast.sip_bytes) - 0.010_417).abs() < 1e-6);
    }

    #[test]
    fn a_timer_host_sees_the_beat_of_two_clocks() {
        // Same period, no drift: a constant age set by the phase.
        let mut l = link(LinkMode::Timer, 100);
        l.timer_phase_s = 0.030;
        let ages = history_reads(l, 5_000, 100);
        assert!(ages.iter().all(|&a| a == ages[0]), "{ages:?}");
        // At a 50 ms host cycle the same SIP is read twice: the age alternates by 50 ms.
        let ages = history_reads(l, 5_000, 50);
        let (lo, hi) = (ages.iter().min().unwrap(), ages.iter().max().unwrap());
        assert_eq!(hi - lo, 50, "{ages:?}");
        // Drift walks the age slowly through the whole cycle and wraps.
        l.timer_rate = 1.0 + 1000e-6;
        let ages = history_reads(l, 200_000, 100);
        let steps: Vec<i64> = ages.windows(2).map(|w| w[1] as i64 - w[0] as i64).collect();
        assert!(
            steps.iter().all(|&s| s.abs() <= 1 || s.abs() >= 98),
            "{steps:?}"
        );
        assert!(*ages.iter().max().unwrap() >= 42 + 98 && *ages.iter().min().unwrap() <= 43);
    }

    #[test]
    fn commands_arrive_in_order_after_the_wire_and_the_jitter() {
        let mut state = LinkState::new(link(LinkMode::Chained, 100), 3);
        state.send(0, 1.0, 0.0);
        assert_eq!(state.deliver(19), None);
        let mut got = None;
        for tick in 20..=22 {
            got = got.or(state.deliver(tick));
        }
        assert_eq!(got, Some((1.0, 0.0)));
        // The ideal link delivers at once.
        let mut ideal = LinkState::new(Link::ideal(0.001), 3);
        ideal.send(5, 0.5, 0.1);
        assert_eq!(ideal.deliver(5), Some((0.5, 0.1)));
    }

    #[test]
    fn a_command_queues_a_wire_time_behind_the_one_before_and_the_newest_wins() {
        // Jitter far beyond the gap between sends: each command still arrives after the
        // one before it, a whole wire time (5 ticks) later.
        let mut l = link(LinkMode::Chained, 100);
        l.jitter_ticks = 50;
        let mut state = LinkState::new(l, 9);
        for n in 0..100u64 {
            state.send(n, n as f64, 0.0);
        }
        let dues: Vec<u64> = state.in_flight.iter().map(|&(due, _, _)| due).collect();
        assert!(dues.windows(2).all(|w| w[1] >= w[0] + 5), "{dues:?}");
        // Taking delivery late, only the newest of those that arrived reaches the firmware.
        let last_due = dues[10];
        assert_eq!(state.deliver(last_due), Some((10.0, 0.0)));
        assert_eq!(state.in_flight.len(), 89);
    }

    #[test]
    fn a_timer_host_reads_the_start_before_the_first_sip_and_ties_go_to_the_newer_sip() {
        // Before the first SIP has arrived the host reads the oldest pose it has.
        let l = link(LinkMode::Timer, 100);
        let mut state = LinkState::new(l, 0);
        for tick in 0..30 {
            state.push(Pose::new(tick as f64, 0.0, 0.0));
        }
        assert_eq!(state.read(29), Some(Pose::new(0.0, 0.0, 0.0)));
        // A SIP that arrives exactly at the host's tick (phase = its wire time) is read:
        // the age is the wire time at every tick, never a cycle more.
        let mut l = link(LinkMode::Timer, 100);
        l.timer_phase_s = 0.042;
        let ages = history_reads(l, 20_000, 100);
        assert!(ages.iter().all(|&a| a == 42), "{ages:?}");
    }

    #[test]
    fn a_slower_firmware_clock_stretches_the_age_and_nothing_is_clamped() {
        // The firmware 5 % slow: the age in host ticks runs past wire + cycle.
        let mut l = link(LinkMode::Timer, 100);
        l.timer_rate = 0.95;
        assert!(l.max_age_ticks() >= ((42.0 + 100.0) / 0.95f64).ceil() as u64);
        let mut state = LinkState::new(l, 0);
        let mut oldest = 0;
        for tick in 0..20_000u64 {
            state.push(Pose::new(tick as f64, 0.0, 0.0));
            if tick > 1_000 {
                let age = state.age_ticks(tick);
                assert!(age < l.max_age_ticks(), "{age} at {tick}");
                oldest = oldest.max(age);
            }
        }
        assert!(oldest > 142, "{oldest}");
    }

    #[test]
    fn the_same_seed_gives_the_same_jitter() {
        let due = |seed| {
            let mut state = LinkState::new(link(LinkMode::Chained, 100), seed);
            (0..200u64)
                .map(|n| {
                    state.send(n * 100, 0.0, 0.0);
                    state.in_flight.back().unwrap().0 - n * 100
                })
                .collect::<Vec<_>>()
        };
        assert_eq!(due(1), due(1));
        assert_ne!(due(1), due(2));
        assert!(due(1).iter().all(|&d| (20..=22).contains(&d)));
    }
}
