//! The host–robot link as a world file gives it (`[link]`) and as the loop resolves it
//! onto the tick clock. The link itself, its state and its sources: `plant/link.rs`.

use serde::{Deserialize, Serialize};

/// Bits per byte on the serial line: a start bit, 8 data bits, a stop bit (8N1).
pub const BITS_PER_BYTE: f64 = 10.0;

/// How the host's cycle is timed.
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum LinkMode {
    /// The host's cycle runs on each SIP's arrival (ARIA's default).
    #[default]
    Chained,
    /// The host's cycle runs on its own timer at To; SIPs on the firmware's clock.
    Timer,
    /// A fresh pose, no delay: the link of the paper's simulations.
    Ideal,
}

impl LinkMode {
    pub fn name(self) -> &'static str {
        match self {
            LinkMode::Chained => "chained",
            LinkMode::Timer => "timer",
            LinkMode::Ideal => "ideal",
        }
    }
}

/// The `[link]` table of a world file.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct LinkSpec {
    pub mode: LinkMode,
    /// The firmware's SIP cycle, s. Unset: To in chained mode (the firmware is configured
    /// to the controller's period), ARCOS's default 100 ms in timer mode.
    pub sip_cycle_s: Option<f64>,
    /// Serial line speed, bit/s. ARIA connects at 9600 and then switches to the robot
    /// type's `SwitchToBaudRate`, 38400 for a P2DX (`params/p2dx.p`), where the firmware
    /// can (AROS ≥ 1.9, ARCOS). At 9600 a 40-byte SIP takes 41.7 ms and its reply 18.8 ms:
    /// at To = 0.05 s the reply lands after the next SIP has left.
    pub baud: u32,
    /// Length of one SIP on the wire, bytes: a standard motor SIP is 30 bytes with no
    /// sonar reading (header, count, type, XPOS … DIGOUT, checksum: the fields ARIA's
    /// `ArRobot::processMotorPacket` reads) plus 3 per new sonar reading; ≈ 40 with the
    /// few readings a 100 ms cycle carries (more with later firmware's extra fields).
    pub sip_bytes: u32,
    /// Bytes the host sends per cycle: VEL and RVEL, 9 bytes each.
    pub command_bytes: u32,
    /// The host's scheduling jitter: each cycle's command leaves up to this much late
    /// (uniform, seeded), s.
    pub jitter_s: f64,
    /// The host's time from reading the pose to sending the command (the tracker's own
    /// cycle of work), s.
    pub host_compute_s: f64,
    /// Timer mode: the time from the firmware's first SIP to the host's first tick, s.
    pub timer_phase_s: f64,
    /// Timer mode: how much faster the host's clock runs than the firmware's, parts per
    /// million (two quartz clocks: tens of ppm).
    pub timer_drift_ppm: f64,
}

impl Default for LinkSpec {
    fn default() -> Self {
        Self::pioneer_2dx()
    }
}

impl LinkSpec {
    /// The link of the paper's Pioneer 2DX: ARIA's chained cycle at 38400 baud.
    pub const fn pioneer_2dx() -> Self {
        Self {
            mode: LinkMode::Chained,
            sip_cycle_s: None,
            baud: 38400,
            sip_bytes: 40,
            command_bytes: 18,
            // An estimate: a desktop OS wakes a thread blocked on a serial read within a
            // few ms.
            jitter_s: 0.002,
            // One step of the paper's controller is a few hundred flops: negligible next
            // to a tick; 1 ms stands for the host's serial write call.
            host_compute_s: 0.001,
            timer_phase_s: 0.0,
            // An estimate: two quartz clocks, each good to tens of ppm.
            timer_drift_ppm: 50.0,
        }
    }

    /// The link with every delay gone.
    pub fn ideal() -> Self {
        Self {
            mode: LinkMode::Ideal,
            ..Self::pioneer_2dx()
        }
    }

    /// Time on the wire of `bytes` bytes, s.
    pub fn wire_s(&self, bytes: u32) -> f64 {
        f64::from(bytes) * BITS_PER_BYTE / f64::from(self.baud)
    }
}

/// The baud rates ARIA can ask the firmware for.
pub const BAUD_RATES: [u32; 5] = [9600, 19200, 38400, 57600, 115200];

/// A link resolved onto the tick clock (see `World`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Link {
    pub mode: LinkMode,
    /// The SIP cycle, ticks.
    pub sip_ticks: u64,
    /// A SIP's time on the wire, ticks: the age of the pose at its arrival.
    pub sip_wire_ticks: u64,
    /// From the host's cycle start to the command's arrival at the firmware, jitter
    /// aside: compute time plus the command's wire time, ticks.
    pub command_ticks: u64,
    /// The command's own time on the wire, ticks: the least gap between two arrivals.
    pub command_wire_ticks: u64,
    /// Largest scheduling jitter, ticks (drawn uniformly from 0..=jitter_ticks).
    pub jitter_ticks: u64,
    /// Timer mode: the host's first tick after the first SIP, s, and its clock's rate.
    pub timer_phase_s: f64,
    pub timer_rate: f64,
    /// The physics tick, s (timer mode computes the beat in seconds).
    pub dt: f64,
}

impl Link {
    /// The ideal link on a clock of `dt`.
    pub fn ideal(dt: f64) -> Self {
        Self {
            mode: LinkMode::Ideal,
            sip_ticks: 1,
            sip_wire_ticks: 0,
            command_ticks: 0,
            command_wire_ticks: 0,
            jitter_ticks: 0,
            timer_phase_s: 0.0,
            timer_rate: 1.0,
            dt,
        }
    }

    /// The oldest pose the host can read, ticks.
    pub fn max_age_ticks(&self) -> u64 {
        match self.mode {
            LinkMode::Ideal => 0,
            LinkMode::Chained => self.sip_wire_ticks,
            // The last SIP received left at most a wire time and a cycle ago, on the
            // firmware's clock; on the host's, a slower firmware stretches that.
            LinkMode::Timer => {
                let firmware_ticks = (self.sip_wire_ticks + self.sip_ticks) as f64;
                (firmware_ticks / self.timer_rate.min(1.0)).ceil() as u64 + 1
            }
        }
    }
}
