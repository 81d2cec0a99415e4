//! The host–robot link as a world file gives it (`[link]`) and as the loop resolves it
//! onto the tick clock. The link itself, its state and its sources: `plant/link.rs`.

use super::check::{finite, non_negative, positive, SpecError};
use super::ticks::whole_ticks;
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
    /// The mode's name, as `[link] mode` spells it (`chained`, `timer`, `ideal`).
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
    /// How the host's cycle is timed against the firmware's SIPs, or `ideal`.
    pub mode: LinkMode,
    /// The firmware's SIP cycle, s. Unset: To in chained mode (the firmware is configured
    /// to the controller's period), ARCOS's default 100 ms in timer mode.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub sip_cycle_s: Option<f64>,
    /// Serial line speed, bit/s. ARIA connects at 9600 and then switches to the robot
    /// type's `SwitchToBaudRate`, 38400 for a P2DX (`params/p2dx.p`), where the firmware
    /// can (AROS ≥ 1.9, ARCOS). At 9600 a 40-byte SIP takes 41.7 ms and its reply 18.8 ms:
    /// at To = 0.05 s the reply lands after the next SIP has left.
    #[schemars(extend("enum" = BAUD_RATES))]
    pub baud: u32,
    /// Length of one SIP on the wire, bytes: a standard motor SIP is 30 bytes with no
    /// sonar reading (header, count, type, XPOS … DIGOUT, checksum: the fields ARIA's
    /// `ArRobot::processMotorPacket` reads) plus 3 per new sonar reading; ≈ 40 with the
    /// few readings a 100 ms cycle carries (more with later firmware's extra fields).
    #[schemars(range(min = 1))]
    pub sip_bytes: u32,
    /// Bytes the host sends per cycle: VEL and RVEL, 9 bytes each.
    #[schemars(range(min = 1))]
    pub command_bytes: u32,
    /// The host's scheduling jitter: each cycle's command leaves up to this much late
    /// (uniform, seeded), s.
    #[schemars(range(min = 0.0, max = MAX_LINK_DELAY_S))]
    pub jitter_s: f64,
    /// The host's time from reading the pose to sending the command (the tracker's own
    /// cycle of work), s.
    #[schemars(range(min = 0.0, max = MAX_LINK_DELAY_S))]
    pub host_compute_s: f64,
    /// Timer mode: the time from the firmware's first SIP to the host's first tick, s.
    #[schemars(range(min = 0.0))]
    pub timer_phase_s: f64,
    /// Timer mode: how much faster the host's clock runs than the firmware's, parts per
    /// million (two quartz clocks: tens of ppm).
    #[schemars(range(min = -MAX_CLOCK_DRIFT_PPM, max = MAX_CLOCK_DRIFT_PPM))]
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
    /// How the host's cycle is timed against the firmware's SIPs.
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
    /// Timer mode: the host's clock rate over the firmware's, 1 + `timer_drift_ppm`·10⁻⁶.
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

/// Longest delay of the link a world may ask for, s: far beyond any robot's, and short
/// enough that its history of poses fits in memory.
pub const MAX_LINK_DELAY_S: f64 = 10.0;

/// The largest clock drift between host and firmware a world may ask for, ppm.
pub const MAX_CLOCK_DRIFT_PPM: f64 = 1000.0;

/// A delay of the link (0 to [`MAX_LINK_DELAY_S`]), in the nearest whole number of ticks.
fn nearest_ticks(field: &str, delay: f64, dt: f64) -> Result<u64, SpecError> {
    if non_negative(field, delay)? > MAX_LINK_DELAY_S {
        return Err(SpecError::new(
            field,
            format!("must be at most {MAX_LINK_DELAY_S} s, got {delay}"),
        ));
    }
    Ok((delay / dt).round() as u64)
}

impl LinkSpec {
    /// The link on the tick clock of `dt`, for a controller stepped at `to`; fields are
    /// named as `[link]` spells them. In chained mode the SIP cycle is To: ARIA runs the
    /// host's cycle on each SIP, so a controller stepped at To needs the firmware's SIP
    /// cycle set to To.
    pub fn resolve(&self, to: f64, dt: f64) -> Result<Link, SpecError> {
        if !BAUD_RATES.contains(&self.baud) {
            return Err(SpecError::new(
                "baud",
                format!(
                    "must be one of ARIA's rates {BAUD_RATES:?}, got {}",
                    self.baud
                ),
            ));
        }
        if self.sip_bytes == 0 {
            return Err(SpecError::new("sip_bytes", "must be at least 1"));
        }
        let sip_cycle_s = self.sip_cycle(to)?;
        self.check_wire(sip_cycle_s, to)?;
        // In chained mode with no cycle set, the SIP cycle is To: a bound on it is a
        // bound on tracker.to, said so.
        let from_to = self.mode == LinkMode::Chained && self.sip_cycle_s.is_none();
        let sip_ticks = nearest_ticks("sip_cycle_s", sip_cycle_s, dt).map_err(|e| {
            if from_to {
                SpecError::of_world(
                    "tracker.to",
                    format!(
                        "must be at most {MAX_LINK_DELAY_S} s with a chained link, whose SIP \
                         cycle is To, got {sip_cycle_s}"
                    ),
                )
            } else {
                e
            }
        })?;
        if sip_ticks == 0 {
            return Err(SpecError::new(
                "sip_cycle_s",
                format!("must be at least one tick (sim.dt = {dt} s), got {sip_cycle_s}"),
            ));
        }
        if self.mode == LinkMode::Chained && whole_ticks(sip_cycle_s, dt) != whole_ticks(to, dt) {
            return Err(SpecError::new(
                "sip_cycle_s",
                format!(
                    "a chained link runs the host's cycle on each SIP, so the SIP cycle is the \
                     control period: {sip_cycle_s} s ≠ tracker.to = {to} s (leave sip_cycle_s \
                     out, or use mode = \"timer\")"
                ),
            ));
        }
        let sip_wire_ticks = nearest_ticks("sip_bytes", self.wire_s(self.sip_bytes), dt)?;
        let command_wire_ticks =
            nearest_ticks("command_bytes", self.wire_s(self.command_bytes), dt)?;
        self.check_reply(to)?;
        // Rounded once, as a sum, so the roundings do not add up.
        let command_ticks = nearest_ticks(
            "host_compute_s",
            self.host_compute_s + self.wire_s(self.command_bytes),
            dt,
        )?;
        let jitter_ticks = nearest_ticks("jitter_s", self.jitter_s, dt)?;
        let (timer_phase_s, timer_rate) = self.timer(sip_cycle_s)?;
        let ideal = self.mode == LinkMode::Ideal;
        let unless_ideal = |ticks: u64| if ideal { 0 } else { ticks };
        Ok(Link {
            mode: self.mode,
            sip_ticks,
            sip_wire_ticks: unless_ideal(sip_wire_ticks),
            command_ticks: unless_ideal(command_ticks),
            command_wire_ticks: unless_ideal(command_wire_ticks),
            jitter_ticks: unless_ideal(jitter_ticks),
            timer_phase_s,
            timer_rate,
            dt,
        })
    }

    /// The SIP cycle, s: as set, or To in chained mode, or ARCOS's default 100 ms.
    fn sip_cycle(&self, to: f64) -> Result<f64, SpecError> {
        Ok(match (self.mode, self.sip_cycle_s) {
            (_, Some(c)) => positive("sip_cycle_s", c)?,
            (LinkMode::Chained, None) => to,
            (_, None) => 0.1,
        })
    }

    /// The line is full duplex: SIPs and commands each need less than a cycle on the
    /// wire, or they queue without end.
    fn check_wire(&self, sip_cycle_s: f64, to: f64) -> Result<(), SpecError> {
        for (field, bytes) in [
            ("sip_bytes", self.sip_bytes),
            ("command_bytes", self.command_bytes),
        ] {
            if self.mode != LinkMode::Ideal && self.wire_s(bytes) >= sip_cycle_s.min(to) {
                return Err(SpecError::new(
                    field,
                    format!(
                        "{bytes} bytes take {:.1} ms on the wire at {} baud, not less than the \
                         {} s cycle",
                        1e3 * self.wire_s(bytes),
                        self.baud,
                        sip_cycle_s.min(to)
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The host must have its reply on the wire before its next cycle.
    fn check_reply(&self, to: f64) -> Result<(), SpecError> {
        non_negative("host_compute_s", self.host_compute_s)?;
        non_negative("jitter_s", self.jitter_s)?;
        let reply_s = self.host_compute_s + self.jitter_s + self.wire_s(self.command_bytes);
        if self.mode != LinkMode::Ideal && reply_s >= to {
            return Err(SpecError::new(
                "host_compute_s",
                format!(
                    "the host's reply (compute {} s + jitter {} s + {:.1} ms on the wire) must \
                     leave within its cycle, tracker.to = {to} s",
                    self.host_compute_s,
                    self.jitter_s,
                    1e3 * self.wire_s(self.command_bytes)
                ),
            ));
        }
        Ok(())
    }

    /// Timer mode's phase (within a SIP cycle) and the host clock's rate.
    fn timer(&self, sip_cycle_s: f64) -> Result<(f64, f64), SpecError> {
        let phase = non_negative("timer_phase_s", self.timer_phase_s)?;
        if phase >= sip_cycle_s {
            return Err(SpecError::new(
                "timer_phase_s",
                format!("must be less than the SIP cycle, {sip_cycle_s} s, got {phase}"),
            ));
        }
        let drift = finite("timer_drift_ppm", self.timer_drift_ppm)?;
        if drift.abs() > MAX_CLOCK_DRIFT_PPM {
            return Err(SpecError::new(
                "timer_drift_ppm",
                format!(
                    "must be within ±{MAX_CLOCK_DRIFT_PPM} ppm (a quartz clock is good to tens), \
                     got {drift}"
                ),
            ));
        }
        Ok((phase, 1.0 + drift * 1e-6))
    }
}
