//! The Pioneer's onboard velocity controller, as ARCOS/P2OS run it.
//!
//! ```text
//! (V, W) from the host ─latency─▶ ramps (TransAcc/RotAcc, top speeds) ─▶ setpoints v_sp, w_sp
//!   every servo cycle Tc:  translation s and rotation ψ from the encoders
//!                          PID on each mode ─▶ wheel torques  τR = κ(u_t + u_r), τL = κ(u_t − u_r)
//! ```
//!
//! **How the firmware gains map onto torques.** ARCOS runs one PID for translation and
//! one for rotation, on encoder counts, once per servo cycle, in the style of the LM629
//! motion controllers the Pioneer line started with: P on the *position* error (the
//! integrated setpoint minus the encoder position), "Kv" on the *velocity* error (the
//! change of position error per cycle), I on the accumulated position error. We keep that
//! structure and the gains as the manual gives them, with the errors in counts:
//!
//! ```text
//! u = Kp·E + Kv·ΔE + Ki·ΣE,   E = e·TicksPerM,  ΔE = ė·Tc·TicksPerM,  ΣE = Σ E over cycles
//! ```
//!
//! where for rotation e is the wheel-arc difference ψ·track/2. Two scales are not
//! published, and are assumptions:
//!
//! - κ, the wheel torque per firmware output unit: 2.5e-4 N·m. The servo samples at
//!   Tc = 5 ms and differentiates the encoder, so the velocity loop must stay well below
//!   1/Tc; at κ = 1e-3 it does not, and the wheels chatter (a test would see slip of
//!   30 mm/s at constant speed); at 2.5e-4 the fast pole sits near 65 rad/s.
//! - the integral sum is scaled by 1/16 ([`INTEGRAL_SCALE`]). Applied literally, TransKi = 4
//!   per 5 ms cycle leaves the translational loop a pair of poles at 19 rad/s with
//!   damping 0.04, ringing for seconds, which the robot does not do; 1/16 (a power of two,
//!   as fixed-point firmware scales) gives damping 0.7.
//!
//! With these the rotational loop (RotKi = 0) has poles at −15 ± 26j rad/s and the
//! translational loop −64, −3.5 ± 3.5j rad/s. A P term on position makes both loops reach
//! the commanded *velocity* exactly in steady state, integral term or not. The
//! calibration (`study/calibrate.rs`) can fit κ and RotKv to Table 1 too; from the
//! defaults it finds nothing better (README, "Calibration").
//!
//! As servo firmware does, the position error is held within a following-error limit
//! (here: the error at which the P term alone saturates the motor, twice over), so a robot
//! pushed against a wall does not build up a debt of position that it would pay back with
//! a lurch once free; the integral does not accumulate while the output saturates.

use crate::robot::{DynamicsSpec, RobotSpec};
use std::collections::VecDeque;

/// The scale of the accumulated position error before Ki applies (see the module docs).
pub const INTEGRAL_SCALE: f64 = 1.0 / 16.0;

/// What the firmware asks of the wheels this cycle: (right, left).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WheelDemand {
    /// Motor torques, N·m (PID on).
    Torque([f64; 2]),
    /// Wheel spin speeds to hold exactly, rad/s (PID off: ideal velocity tracking).
    Speed([f64; 2]),
}

/// One PID on one mode (translation or rotation), in firmware counts.
#[derive(Debug, Clone, Copy, Default)]
struct ModePid {
    kp: f64,
    kv: f64,
    ki: f64,
    /// Integrated setpoint, m (translation) or wheel-arc m (rotation).
    target: f64,
    /// Σ E over cycles, counts.
    integral: f64,
    /// Encoder position at the last cycle, same unit as `target`.
    last_measured: Option<f64>,
}

impl ModePid {
    /// One servo cycle. `setpoint_rate` is the setpoint speed (m/s of the mode), `measured`
    /// the encoder position; returns the output in firmware units.
    fn cycle(
        &mut self,
        setpoint_rate: f64,
        measured: f64,
        tc: f64,
        per_m: f64,
        max_error: f64,
        saturated: bool,
    ) -> f64 {
        self.target += setpoint_rate * tc;
        // Following-error limit.
        self.target = measured + (self.target - measured).clamp(-max_error, max_error);
        let rate = self
            .last_measured
            .map_or(0.0, |last| (measured - last) / tc);
        self.last_measured = Some(measured);
        let e = (self.target - measured) * per_m;
        let de = (setpoint_rate - rate) * tc * per_m;
        if !saturated {
            self.integral += e;
        }
        self.kp * e + self.kv * de + self.ki * INTEGRAL_SCALE * self.integral
    }
}

#[derive(Debug, Clone)]
pub struct Firmware {
    spec: DynamicsSpec,
    wheel_radius: f64,
    half_track: f64,
    ticks_per_m: f64,
    latency_ticks: u64,
    /// Commands in flight on the serial link: (tick due, V, W).
    in_flight: VecDeque<(u64, f64, f64)>,
    /// The last command the firmware received.
    command: (f64, f64),
    /// Ramped setpoints, m/s and rad/s.
    v_sp: f64,
    w_sp: f64,
    trans: ModePid,
    rot: ModePid,
    saturated: bool,
}

/// (V, W) as the ARCOS motion commands carry them: VEL in whole mm/s and RVEL in whole
/// degrees per second (signed 16-bit integer arguments).
pub fn command_in_firmware_units(v: f64, w: f64) -> (f64, f64) {
    let v_mm_s = (v * 1e3).round().clamp(-32768.0, 32767.0);
    let w_deg_s = w.to_degrees().round().clamp(-32768.0, 32767.0);
    (v_mm_s / 1e3, w_deg_s.to_radians())
}

/// Moves `current` towards `target` by at most `up` (speeding up) or `down` (slowing).
fn ramp(current: f64, target: f64, up: f64, down: f64) -> f64 {
    if target * current < 0.0 {
        // Reversing: slow down to rest first, at the deceleration; never cross zero in
        // one step (the other way is speeding up, at the acceleration).
        return if current > 0.0 {
            (current - down).max(0.0)
        } else {
            (current + down).min(0.0)
        };
    }
    let speeding_up = target.abs() > current.abs();
    let step = if speeding_up { up } else { down };
    current + (target - current).clamp(-step, step)
}

impl Firmware {
    pub fn new(robot: &RobotSpec, spec: &DynamicsSpec, latency_ticks: u64) -> Self {
        Self {
            spec: *spec,
            wheel_radius: robot.wheel_radius_m,
            half_track: robot.track_m / 2.0,
            ticks_per_m: robot.ticks_per_m(),
            latency_ticks: if spec.latency { latency_ticks } else { 0 },
            in_flight: VecDeque::new(),
            command: (0.0, 0.0),
            v_sp: 0.0,
            w_sp: 0.0,
            trans: ModePid {
                kp: spec.trans_kp,
                kv: spec.trans_kv,
                ki: spec.trans_ki,
                ..ModePid::default()
            },
            rot: ModePid {
                kp: spec.rot_kp,
                kv: spec.rot_kv,
                ki: spec.rot_ki,
                ..ModePid::default()
            },
            saturated: false,
        }
    }

    /// The host sends (V, W) at `tick`; it arrives `latency` later.
    pub fn send(&mut self, tick: u64, v: f64, w: f64) {
        let (v, w) = if self.spec.command_resolution {
            command_in_firmware_units(v, w)
        } else {
            (v, w)
        };
        self.in_flight.push_back((tick + self.latency_ticks, v, w));
    }

    /// Takes delivery of every command due by `tick`.
    pub fn receive(&mut self, tick: u64) {
        while let Some(&(due, v, w)) = self.in_flight.front() {
            if due > tick {
                break;
            }
            self.command = (v, w);
            self.in_flight.pop_front();
        }
    }

    /// The ramped setpoints (v_sp, w_sp).
    pub fn setpoints(&self) -> (f64, f64) {
        (self.v_sp, self.w_sp)
    }

    /// Tells the PID whether the motors saturated on its last output (anti-windup).
    pub fn set_saturated(&mut self, saturated: bool) {
        self.saturated = saturated;
    }

    /// One servo cycle of `tc` seconds, given the encoder wheel angles (right, left).
    pub fn cycle(&mut self, tc: f64, encoder_angles: [f64; 2]) -> WheelDemand {
        let s = &self.spec;
        let (v_cmd, w_cmd) = self.command;
        if s.accel_limits {
            let v_target = v_cmd.clamp(-s.trans_vel_max_m_s, s.trans_vel_max_m_s);
            let w_target = w_cmd.clamp(-s.rot_vel_max_rad_s, s.rot_vel_max_rad_s);
            self.v_sp = ramp(
                self.v_sp,
                v_target,
                s.trans_acc_m_s2 * tc,
                s.trans_decel_m_s2 * tc,
            );
            self.w_sp = ramp(
                self.w_sp,
                w_target,
                s.rot_acc_rad_s2 * tc,
                s.rot_decel_rad_s2 * tc,
            );
        } else {
            (self.v_sp, self.w_sp) = (v_cmd, w_cmd);
        }
        let (r, h) = (self.wheel_radius, self.half_track);
        if !s.pid {
            return WheelDemand::Speed(wheel_speeds(self.v_sp, self.w_sp, r, h));
        }
        let [right, left] = encoder_angles.map(|a| a * r);
        let kappa = s.pid_torque_per_unit_nm;
        // Following-error limit: twice the error at which P alone saturates.
        let max_error = |kp: f64| {
            if kp > 0.0 {
                2.0 * s.stall_torque_nm / (kappa * kp * self.ticks_per_m)
            } else {
                f64::INFINITY
            }
        };
        let (trans_max, rot_max) = (max_error(s.trans_kp), max_error(s.rot_kp));
        let u_t = self.trans.cycle(
            self.v_sp,
            0.5 * (right + left),
            tc,
            self.ticks_per_m,
            trans_max,
            self.saturated,
        );
        // Rotation in wheel-arc metres: ψ·track/2 = (right − left)/2.
        let u_r = self.rot.cycle(
            self.w_sp * h,
            0.5 * (right - left),
            tc,
            self.ticks_per_m,
            rot_max,
            self.saturated,
        );
        WheelDemand::Torque([kappa * (u_t + u_r), kappa * (u_t - u_r)])
    }
}

/// (right, left) wheel spins, rad/s, of a differential drive moving at (v, w) with wheel
/// radius `r` and half track `h`.
pub fn wheel_speeds(v: f64, w: f64, r: f64, h: f64) -> [f64; 2] {
    [(v + w * h) / r, (v - w * h) / r]
}

/// The torque the motor can give at wheel speed `omega`: the stall torque, falling
/// linearly to zero at the no-load speed when driving (braking keeps the stall torque).
pub fn available_torque(spec: &DynamicsSpec, omega: f64, demand: f64) -> f64 {
    if !spec.torque_limit {
        return demand;
    }
    let mut limit = spec.stall_torque_nm;
    if spec.no_load_speed_rad_s > 0.0 && demand * omega > 0.0 {
        limit *= (1.0 - omega.abs() / spec.no_load_speed_rad_s).max(0.0);
    }
    demand.clamp(-limit, limit)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_uses_acceleration_up_and_deceleration_down() {
        assert_eq!(ramp(0.0, 1.0, 0.1, 0.2), 0.1);
        assert_eq!(ramp(0.5, 0.0, 0.1, 0.2), 0.3);
        assert_eq!(ramp(0.05, 0.06, 0.1, 0.2), 0.06);
        // Reversing slows down first, at the deceleration, and stops at rest.
        assert_eq!(ramp(0.5, -1.0, 0.1, 0.2), 0.3);
        assert_eq!(ramp(0.1, -1.0, 0.1, 0.2), 0.0);
        assert_eq!(ramp(0.0, -1.0, 0.1, 0.2), -0.1);
    }

    #[test]
    fn latency_delays_delivery() {
        let robot = RobotSpec::pioneer_2dx();
        let mut fw = Firmware::new(&robot, &DynamicsSpec::pioneer_2dx(), 30);
        // 0.1 rad/s is 5.73 °/s: it arrives as RVEL 6 °/s.
        fw.send(100, 0.5, 0.1);
        fw.receive(129);
        assert_eq!(fw.command, (0.0, 0.0));
        fw.receive(130);
        assert_eq!(fw.command, (0.5, 6f64.to_radians()));
    }

    #[test]
    fn commands_arrive_in_whole_mm_per_s_and_degrees_per_s() {
        let (v, w) = command_in_firmware_units(0.3704, -0.0262);
        assert!((v - 0.370).abs() < 1e-12);
        assert!((w - (-2f64).to_radians()).abs() < 1e-12);
        // Off, they arrive as sent.
        let robot = RobotSpec::pioneer_2dx();
        let spec = DynamicsSpec {
            command_resolution: false,
            ..DynamicsSpec::pioneer_2dx()
        };
        let mut fw = Firmware::new(&robot, &spec, 0);
        fw.send(0, 0.3704, -0.0262);
        fw.receive(0);
        assert_eq!(fw.command, (0.3704, -0.0262));
    }

    #[test]
    fn torque_falls_with_speed_when_driving_only() {
        let spec = DynamicsSpec::pioneer_2dx();
        assert_eq!(available_torque(&spec, 0.0, 10.0), spec.stall_torque_nm);
        let half = available_torque(&spec, spec.no_load_speed_rad_s / 2.0, 10.0);
        assert!((half - spec.stall_torque_nm / 2.0).abs() < 1e-12);
        let braking = available_torque(&spec, spec.no_load_speed_rad_s / 2.0, -10.0);
        assert_eq!(braking, -spec.stall_torque_nm);
    }
}
