//! The Pioneer's onboard velocity controller, as P2OS/AROS run it, and the motors it
//! drives.
//!
//! ```text
//! (V, W) from the link ─▶ ramps (TransAcc/RotAcc, top speeds) ─▶ setpoints v_sp, w_sp
//!   every servo cycle Tc = 5 ms:  translation s and rotation ψ from the encoders
//!                                 PID on each mode ─▶ PWM  pR = u_t + u_r, pL = u_t − u_r
//!   every tick:                   motor τ = τ_stall·(p/500 − ω/ω₀) − friction
//! ```
//!
//! **What the sources say.** "The AROS drive servers use a common Proportional-Integral-
//! Derivative (PID) control system to adjust the PWM pulse width at the motor drivers …
//! pulse-width is proportional 0-500 for 0-100% of the duty cycle … recalculate and adjust
//! your robot's trajectory and speed every five milliseconds based on feedback from the
//! wheel encoders" (Pioneer 2/3 H8-series manual, "PID Controls"). "The P term value Kp
//! increases the overall gain of the system by amplifying the position error … The D term
//! Kv provides a PID gain factor that is proportional to the output velocity. It has the
//! greatest effect on system damping … The I Term Ki moderates any steady state errors"
//! (Pioneer 2 / PeopleBot manual, P2OS, "PID Parameters"). The FLASH defaults: TransKP 15,
//! TransKV 450, TransKI 4, RotKP 30, RotKV 200, RotKI 0 (AROS manual).
//!
//! **The servo.** One PID per mode, translation and rotation, on encoder counts, in the
//! style of the LM629 motion controllers the Pioneer line started with: P on the
//! *position* error E (the integrated setpoint less the encoder position), Kv on the
//! velocity error ΔE (the setpoint's travel in one cycle less the encoder's, in counts),
//! I on the accumulated position error:
//!
//! ```text
//! u = Kp·E + Kv·ΔE + Ki·ΣE/16,   |E| ≤ E_max,  |ΣE| ≤ Σ_max,  PWM = u·s within ±PwmMax
//! ```
//!
//! For rotation the position is the wheel-arc difference ψ·track/2. Not published, and
//! so fitted or assumed:
//!
//! - s, PWM counts per firmware unit (`pwm_per_unit`), fitted to Table 1: 0.016.
//! - E_max, how much position error the servo carries (`following_error_limit_counts`),
//!   fitted to Table 1: 21 counts, 0.28 mm of wheel travel. Σ_max is tied to it (the I
//!   term never outgrows what P gives at E_max) unless `integral_limit_counts` is set.
//! - the 1/16 on ΣE ([`INTEGRAL_SCALE`]), as fixed-point firmware scales: applied
//!   literally, TransKi = 4 per 5 ms cycle rings for seconds, which the robot does not.
//!
//! With the position error bounded, the steady state is set by Kv: the servo holds a
//! speed only as far as Kv·ΔE can pull against what the wheels need, the motor's
//! back-EMF (a share of the duty proportional to speed) and the constant loads (the
//! drivetrain's Coulomb friction, the caster's drag). So the robot runs a few per cent
//! slow, by an amount that grows with speed from an offset: Table 1's shape (the README's
//! error budget). The identified Pioneer models point the same way: in two of the four
//! sets the steady turn rate is 0.93 of the command (1/θ6; `identified.rs`), and
//! RotKI = 0 leaves nothing to integrate it away. Unbounded
//! (`following_error_limit_counts` = 10⁴), the P term on position makes the servo hold
//! steady speeds and the error by odometry falls to a few mm (`tests/physics.rs`).
//!
//! **The motor** is a voltage source: the H-bridge's duty d drives τ = τ_stall·(d − ω/ω₀)
//! at the wheel, within the driver's current limit ±τ_stall; the drivetrain takes its
//! Coulomb and viscous friction. The integral does not accumulate in a cycle whose PWM
//! saturates (the firmware sees its own PWM clamp, not the driver's current limit).

use crate::robot::{DynamicsSpec, RobotSpec, PWM_FULL_SCALE};

/// The scale of the accumulated position error before Ki applies (see the module docs).
pub const INTEGRAL_SCALE: f64 = 1.0 / 16.0;

/// What the firmware asks of the wheels this cycle: (right, left).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WheelDemand {
    /// Motor duty cycles, −1 to 1 (PID on): the H-bridge's PWM / 500.
    Duty([f64; 2]),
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
    /// the encoder position. Returns the output in firmware units and the integral it
    /// used, which [`ModePid::commit`] keeps once the firmware knows the PWM did not
    /// saturate (conditional integration: no windup while it does).
    fn cycle(
        &mut self,
        setpoint_rate: f64,
        measured: f64,
        tc: f64,
        per_m: f64,
        limits: &ServoLimits,
    ) -> (f64, f64) {
        self.target += setpoint_rate * tc;
        // Following-error limit, in counts.
        let max_error = limits.following_error_counts / per_m;
        self.target = measured + (self.target - measured).max(-max_error).min(max_error);
        let rate = self
            .last_measured
            .map_or(0.0, |last| (measured - last) / tc);
        self.last_measured = Some(measured);
        let e = (self.target - measured) * per_m;
        let de = (setpoint_rate - rate) * tc * per_m;
        let i = limits.integral_counts;
        let integral = (self.integral + e).max(-i).min(i);
        let u = self.kp * e + self.kv * de + self.ki * INTEGRAL_SCALE * integral;
        (u, integral)
    }

    /// Keeps the integral of the last cycle.
    fn commit(&mut self, integral: f64) {
        self.integral = integral;
    }
}

/// The firmware's clamps on one mode's PID state, counts.
#[derive(Debug, Clone, Copy, PartialEq)]
struct ServoLimits {
    following_error_counts: f64,
    integral_counts: f64,
}

/// The onboard velocity controller: the speed ramps, then a PID per mode (translation,
/// rotation) on the encoders every servo cycle, out to each wheel's PWM.
#[derive(Debug, Clone)]
pub struct Firmware {
    spec: DynamicsSpec,
    wheel_radius: f64,
    half_track: f64,
    ticks_per_m: f64,
    /// The last command the firmware received.
    command: (f64, f64),
    ramps: Ramps,
    trans: ModePid,
    rot: ModePid,
}

/// (V, W) as the ARCOS motion commands carry them: VEL in whole mm/s and RVEL in whole
/// degrees per second (signed 16-bit integer arguments).
pub fn command_in_firmware_units(v: f64, w: f64) -> (f64, f64) {
    let v_mm_s = (v * 1e3).round().clamp(-32768.0, 32767.0);
    let w_deg_s = w.to_degrees().round().clamp(-32768.0, 32767.0);
    (v_mm_s / 1e3, w_deg_s.to_radians())
}

/// (V, W) as the firmware receives them: in its units, unless `command_resolution` is off.
pub fn as_received(spec: &DynamicsSpec, v: f64, w: f64) -> (f64, f64) {
    if spec.command_resolution {
        command_in_firmware_units(v, w)
    } else {
        (v, w)
    }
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

/// (V, W) within the firmware's top speeds, TransVelMax and RotVelMax.
pub fn within_top_speeds(spec: &DynamicsSpec, (v, w): (f64, f64)) -> (f64, f64) {
    (
        v.clamp(-spec.trans_vel_max_m_s, spec.trans_vel_max_m_s),
        w.clamp(-spec.rot_vel_max_rad_s, spec.rot_vel_max_rad_s),
    )
}

/// (V, W) moved from `current` towards `target` over `h` seconds, at most at TransAcc /
/// TransDecel and RotAcc / RotDecel.
pub fn accelerate(
    spec: &DynamicsSpec,
    current: (f64, f64),
    target: (f64, f64),
    h: f64,
) -> (f64, f64) {
    (
        ramp(
            current.0,
            target.0,
            spec.trans_acc_m_s2 * h,
            spec.trans_decel_m_s2 * h,
        ),
        ramp(
            current.1,
            target.1,
            spec.rot_acc_rad_s2 * h,
            spec.rot_decel_rad_s2 * h,
        ),
    )
}

/// The firmware's speed ramps: the setpoints move towards the command at TransAcc /
/// TransDecel and RotAcc / RotDecel, within the top speeds, once per servo cycle
/// (`accel_limits` off: the setpoints are the command).
#[derive(Debug, Clone, Copy)]
pub struct Ramps {
    spec: DynamicsSpec,
    v_sp: f64,
    w_sp: f64,
}

impl Ramps {
    /// Ramps starting from rest, under `spec`'s limits.
    pub fn new(spec: &DynamicsSpec) -> Self {
        Self {
            spec: *spec,
            v_sp: 0.0,
            w_sp: 0.0,
        }
    }

    /// One servo cycle of `tc` seconds towards `command` (V, W); the new setpoints.
    pub fn cycle(&mut self, command: (f64, f64), tc: f64) -> (f64, f64) {
        (self.v_sp, self.w_sp) = if self.spec.accel_limits {
            let target = within_top_speeds(&self.spec, command);
            accelerate(&self.spec, (self.v_sp, self.w_sp), target, tc)
        } else {
            command
        };
        (self.v_sp, self.w_sp)
    }

    /// The setpoints (v_sp, w_sp), m/s and rad/s.
    pub fn setpoints(&self) -> (f64, f64) {
        (self.v_sp, self.w_sp)
    }
}

impl Firmware {
    /// The firmware of a robot with `robot`'s wheels and encoders and `spec`'s ramps and
    /// gains, at rest with no command yet.
    pub fn new(robot: &RobotSpec, spec: &DynamicsSpec) -> Self {
        Self {
            spec: *spec,
            wheel_radius: robot.wheel_radius_m,
            half_track: robot.track_m / 2.0,
            ticks_per_m: robot.ticks_per_m(),
            command: (0.0, 0.0),
            ramps: Ramps::new(spec),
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
        }
    }

    /// A motion command has arrived (VEL and RVEL); it takes effect at the next servo
    /// cycle.
    pub fn set_command(&mut self, v: f64, w: f64) {
        self.command = as_received(&self.spec, v, w);
    }

    /// The ramped setpoints (v_sp, w_sp).
    pub fn setpoints(&self) -> (f64, f64) {
        self.ramps.setpoints()
    }

    /// One servo cycle of `tc` seconds, given the encoder wheel angles (right, left).
    pub fn cycle(&mut self, tc: f64, encoder_angles: [f64; 2]) -> WheelDemand {
        let s = &self.spec;
        let (v_sp, w_sp) = self.ramps.cycle(self.command, tc);
        let (r, h) = (self.wheel_radius, self.half_track);
        if !s.pid {
            return WheelDemand::Speed(wheel_speeds(v_sp, w_sp, r, h));
        }
        let [right, left] = encoder_angles.map(|a| a * r);
        let limits = |kp: f64, ki: f64| ServoLimits {
            following_error_counts: s.following_error_limit_counts,
            integral_counts: s.integral_limit_counts.unwrap_or_else(|| {
                // Ki·ΣE/16 within Kp·E at the following-error limit (ki > 0: the quotient
                // is finite or +∞, never NaN).
                if ki > 0.0 {
                    kp * s.following_error_limit_counts / INTEGRAL_SCALE / ki
                } else {
                    0.0
                }
            }),
        };
        let (u_t, trans_integral) = self.trans.cycle(
            v_sp,
            0.5 * (right + left),
            tc,
            self.ticks_per_m,
            &limits(s.trans_kp, s.trans_ki),
        );
        // Rotation in wheel-arc metres: ψ·track/2 = (right − left)/2.
        let (u_r, rot_integral) = self.rot.cycle(
            w_sp * h,
            0.5 * (right - left),
            tc,
            self.ticks_per_m,
            &limits(s.rot_kp, s.rot_ki),
        );
        let pwm_max = s.pwm_max;
        let pwm = [u_t + u_r, u_t - u_r].map(|u| u * s.pwm_per_unit);
        if pwm.iter().all(|p| p.abs() <= pwm_max) {
            self.trans.commit(trans_integral);
            self.rot.commit(rot_integral);
        }
        WheelDemand::Duty(pwm.map(|p| p.max(-pwm_max).min(pwm_max) / PWM_FULL_SCALE))
    }
}

/// (right, left) wheel spins, rad/s, of a differential drive moving at (v, w) with wheel
/// radius `r` and half track `h`.
pub fn wheel_speeds(v: f64, w: f64, r: f64, h: f64) -> [f64; 2] {
    [(v + w * h) / r, (v - w * h) / r]
}

/// The motor's torque at the wheel, N·m, at duty `duty` (−1 to 1) and wheel speed
/// `omega`: a PWM-driven DC motor is a voltage source, so its torque is the stall torque
/// times duty less the back-EMF's share, τ = τ_stall·(duty − ω/ω₀), within the driver's
/// current limit ±τ_stall. With `back_emf` off the motor is current-driven (τ = τ_stall·
/// duty); with `torque_limit` off nothing clamps it.
pub fn motor_torque(spec: &DynamicsSpec, duty: f64, omega: f64) -> f64 {
    let emf = if spec.back_emf && spec.no_load_speed_rad_s > 0.0 {
        omega / spec.no_load_speed_rad_s
    } else {
        0.0
    };
    let torque = spec.stall_torque_nm * (duty - emf);
    if spec.torque_limit {
        torque.clamp(-spec.stall_torque_nm, spec.stall_torque_nm)
    } else {
        torque
    }
}

/// Wheel speed below which Coulomb friction fades in linearly, rad/s (1 mm/s at the rim):
/// a wheel at rest feels none, and an explicit step cannot make it chatter.
const COULOMB_FADE_RAD_S: f64 = 0.012;

/// The drivetrain's friction torque on a wheel turning at `omega`, N·m (opposing it):
/// Coulomb (gears, brushes, bearings) and viscous.
pub fn drivetrain_friction(spec: &DynamicsSpec, omega: f64) -> f64 {
    if !spec.drivetrain_friction {
        return 0.0;
    }
    let coulomb = spec.coulomb_friction_nm * (omega / COULOMB_FADE_RAD_S).clamp(-1.0, 1.0);
    -(coulomb + spec.viscous_friction_nm_s * omega)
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
        let mut fw = Firmware::new(&robot, &spec);
        fw.set_command(0.3704, -0.0262);
        assert_eq!(fw.command, (0.3704, -0.0262));
        let mut fw = Firmware::new(&robot, &DynamicsSpec::pioneer_2dx());
        // 0.1 rad/s is 5.73 °/s: it arrives as RVEL 6 °/s.
        fw.set_command(0.5, 0.1);
        assert_eq!(fw.command, (0.5, 6f64.to_radians()));
    }

    #[test]
    fn the_motor_loses_torque_to_its_back_emf() {
        let spec = DynamicsSpec::pioneer_2dx();
        assert_eq!(motor_torque(&spec, 1.0, 0.0), spec.stall_torque_nm);
        let half = motor_torque(&spec, 1.0, spec.no_load_speed_rad_s / 2.0);
        assert!((half - spec.stall_torque_nm / 2.0).abs() < 1e-12);
        // Holding a speed takes the duty of its back-EMF.
        assert!(motor_torque(&spec, 0.25, spec.no_load_speed_rad_s / 4.0).abs() < 1e-12);
        // Braking against the motion is clamped at the driver's limit.
        let braking = motor_torque(&spec, -1.0, spec.no_load_speed_rad_s / 2.0);
        assert_eq!(braking, -spec.stall_torque_nm);
        let current_driven = DynamicsSpec {
            back_emf: false,
            ..spec
        };
        assert_eq!(
            motor_torque(&current_driven, 0.5, 30.0),
            0.5 * spec.stall_torque_nm
        );
    }

    #[test]
    fn friction_opposes_the_spin_and_vanishes_at_rest() {
        let spec = DynamicsSpec::pioneer_2dx();
        assert_eq!(drivetrain_friction(&spec, 0.0), 0.0);
        let f = drivetrain_friction(&spec, 5.0);
        assert!((f + spec.coulomb_friction_nm + 5.0 * spec.viscous_friction_nm_s).abs() < 1e-12);
        assert_eq!(drivetrain_friction(&spec, -5.0), -f);
    }
}
