//! Whether the onboard servo can hold the wheels of this robot at this tick: the load-time
//! bound that keeps a world the wheel model cannot run from running.
//!
//! The firmware's PID (`firmware.rs`) is a sampled controller: it reads the encoders every
//! servo period T, and its torque then holds for T. Such a loop has a gain beyond which it
//! rings and grows, on a real robot as in the model, until the motor's torque limit turns
//! the growth into a chatter: the wheel torque flips between ±τ_stall every cycle and the
//! robot drifts off the line (issue 27, `servo-chatter.toml`). Two loops matter:
//!
//! - **Gripping**: the wheel is tied to the floor by the tyre's slip stiffness C and
//!   through it to the chassis. Linearised, one servo period is a linear map of the state
//!   (wheel spin, chassis speed, wheel angle, the servo's last reading, its integral); it
//!   is computed here by running the plant's own ticks (backward Euler in the tyre, as
//!   [`super::tyre::Tyre::step`] steps a tick that grips) on each unit state, and the loop is stable
//!   if the map's spectral radius ρ is at most 1. One map per mode: translation (the
//!   chassis' mass, shared by the wheels) and rotation (its yaw inertia about the axle).
//! - **Sliding**: a wheel whose motor can out-pull its tyre (τ_stall > r·μN) can slide,
//!   and a sliding wheel is decoupled from the chassis (the floor's force is μN whatever
//!   it spins at). The same map with the wheel alone must then be stable too, or a slide
//!   locks into the chatter. For a bare P loop on the speed this is the explicit step's
//!   bound G·T/J < 2 (G: torque per rad/s of the servo, J: the wheel's spin inertia).
//!
//! The spectral radius is Gelfand's ρ = lim ‖Aⁿ‖^(1/n), by repeated squaring: a fixed
//! number of 6 × 6 products, which always ends (an eigenvalue solver iterates to
//! convergence, and on a user's numbers that is not a promise). Modes exactly at ρ = 1
//! are neutral, not unstable: with Kp = Ki = 0 nothing holds the wheel's position, and
//! with Ki = 0 the integral is carried but never used.
//!
//! Left out of the linearisation: the clamps (torque, PWM, following error), which only
//! bound a growth that has started; Coulomb friction, which is linearised at cruise
//! (where its slope is zero); the caster's drag, a small constant force.

use super::physics::PhysicsPlant;
use crate::robot::{DynamicsSpec, RobotSpec, PWM_FULL_SCALE};
use crate::spec::check::SpecError;
use nalgebra::Matrix6;

/// The largest spectral radius of a servo period that is taken as stable: 1 and the
/// round-off of 2⁴⁰ products.
const NEUTRAL: f64 = 1.0 + 1e-9;

/// How the wheel meets the floor in a linearised servo loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Contact {
    /// The tyre grips with slip stiffness C, N·s/m.
    Tyre(f64),
    /// Rolling without slip (`slip` off): the wheel and the chassis move as one.
    Rolling,
    /// The tyre slides: its force is μN whatever the spin, so the wheel is alone.
    Sliding,
}

/// One mode of the servo (translation or rotation) on one wheel, linearised.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServoLoop {
    /// Wheel radius r, m.
    pub radius: f64,
    /// The wheel's spin inertia J, kg·m².
    pub wheel_inertia: f64,
    /// The chassis' share of this mode at one wheel, kg: m/2 for translation,
    /// I_axle/(2h²) for rotation.
    pub chassis_mass: f64,
    /// The contact.
    pub contact: Contact,
    /// The mode's Kp, Kv, Ki (firmware units).
    pub gains: [f64; 3],
    /// Wheel torque per firmware output unit, N·m: τ_stall · pwm_per_unit / 500.
    pub torque_per_unit: f64,
    /// The motor's and drivetrain's damping of the spin, N·m per rad/s: back-EMF
    /// τ_stall/ω₀ and viscous friction.
    pub damping: f64,
    /// Encoder counts per metre of rim travel.
    pub counts_per_m: f64,
    /// Servo period T, s.
    pub period: f64,
    /// Physics tick dt, s (T is a whole number of them).
    pub dt: f64,
}

/// The state of a [`ServoLoop`]: wheel spin (rad/s), chassis speed at the wheel (m/s),
/// wheel angle (rad), the servo's last reading (m), its integral (counts), and the drive
/// torque it holds (N·m).
type State = [f64; 6];

impl ServoLoop {
    /// The servo's cycle: it reads the encoder and sets the drive it holds for a period.
    fn servo(&self, x: State) -> State {
        let [spin, v, angle, last, integral, _] = x;
        let [kp, kv, ki] = self.gains;
        let travel = self.radius * angle;
        // Setpoint 0: the loop about any steady motion (`firmware::ModePid::cycle`).
        let e = -travel * self.counts_per_m;
        let de = -(travel - last) * self.counts_per_m;
        let integral = integral + e;
        let u = kp * e + kv * de + ki * super::firmware::INTEGRAL_SCALE * integral;
        [spin, v, angle, travel, integral, u * self.torque_per_unit]
    }

    /// One tick of the wheel under the held drive, as the plant steps it.
    fn tick(&self, x: State) -> State {
        let [mut spin, mut v, angle, last, integral, drive] = x;
        let (r, j, m, dt) = (self.radius, self.wheel_inertia, self.chassis_mass, self.dt);
        let torque = drive - self.damping * spin;
        match self.contact {
            Contact::Tyre(c) => {
                spin = (j * spin + dt * (torque + r * c * v)) / (j + dt * c * r * r);
                v += dt * c * (spin * r - v) / m;
            }
            Contact::Rolling => {
                v += dt * (torque / r) / (m + j / (r * r));
                spin = v / r;
            }
            Contact::Sliding => spin += dt * torque / j,
        }
        [spin, v, angle + spin * dt, last, integral, drive]
    }

    /// The spectral radius of one servo period: above 1 the loop grows.
    ///
    /// The period is the servo's map, then the tick's map raised to the ticks in a
    /// period (by squaring: a period of 10⁹ ticks costs 30 products, not 10⁹ ticks).
    pub fn spectral_radius(&self) -> f64 {
        let ticks = (self.period / self.dt).round().max(1.0) as u64;
        let period = power(matrix_of(|x| self.tick(x)), ticks) * matrix_of(|x| self.servo(x));
        spectral_radius(period)
    }
}

/// The matrix of a linear map of states: its columns are the images of the unit states.
fn matrix_of(map: impl Fn(State) -> State) -> Matrix6<f64> {
    let mut a = Matrix6::zeros();
    for k in 0..6 {
        let mut unit = [0.0; 6];
        unit[k] = 1.0;
        a.set_column(k, &map(unit).into());
    }
    a
}

/// `a` to the power `n`, by squaring.
fn power(mut a: Matrix6<f64>, mut n: u64) -> Matrix6<f64> {
    let mut out = Matrix6::identity();
    while n > 0 {
        if n & 1 == 1 {
            out *= a;
        }
        a = a * a;
        n >>= 1;
    }
    out
}

/// Gelfand's formula by 40 squarings, ‖A^(2⁴⁰)‖^(2⁻⁴⁰), rescaling at each.
fn spectral_radius(mut a: Matrix6<f64>) -> f64 {
    const SQUARINGS: i32 = 40;
    // log ρ as the sum of each rescaling's share.
    let mut log_rho = 0.0;
    for k in 0..SQUARINGS {
        let norm = a.norm();
        if norm == 0.0 || !norm.is_finite() {
            return if norm == 0.0 { 0.0 } else { f64::INFINITY };
        }
        a /= norm;
        log_rho += norm.ln() / 2f64.powi(k);
        a = a * a;
    }
    (log_rho + a.norm().ln() / 2f64.powi(SQUARINGS)).exp()
}

/// The servo's modes on this robot, in one contact.
fn modes(robot: &RobotSpec, spec: &DynamicsSpec, dt: f64, contact: Contact) -> [ServoLoop; 2] {
    let r = robot.wheel_radius_m;
    let h = robot.track_m / 2.0;
    let mut damping = 0.0;
    if spec.back_emf && spec.no_load_speed_rad_s > 0.0 {
        damping += spec.stall_torque_nm / spec.no_load_speed_rad_s;
    }
    if spec.drivetrain_friction {
        damping += spec.viscous_friction_nm_s;
    }
    let wheel_inertia = match contact {
        Contact::Rolling if !spec.wheel_inertia => 0.0,
        _ => PhysicsPlant::spin_inertia(robot, spec),
    };
    let yaw_inertia = robot.inertia() + robot.mass_kg * robot.com_x_m.powi(2);
    let mode = |chassis_mass: f64, gains: [f64; 3]| ServoLoop {
        radius: r,
        wheel_inertia,
        chassis_mass,
        contact,
        gains,
        torque_per_unit: spec.stall_torque_nm * spec.pwm_per_unit / PWM_FULL_SCALE,
        damping,
        counts_per_m: robot.ticks_per_m(),
        period: spec.pid_period_s,
        dt,
    };
    [
        mode(
            robot.mass_kg / 2.0,
            acting_gains(spec, [spec.trans_kp, spec.trans_kv, spec.trans_ki]),
        ),
        mode(
            yaw_inertia / (2.0 * h * h),
            acting_gains(spec, [spec.rot_kp, spec.rot_kv, spec.rot_ki]),
        ),
    ]
}

/// The gains (Kp, Kv, Ki) as they act on a small error: a term whose clamp is zero does
/// nothing. No following error (`following_error_limit_counts` 0) leaves no position
/// error for Kp and Ki; an integral held within 0 (set so, or tied to Kp·E_max with
/// Kp = 0: `firmware::Firmware::cycle`) none for Ki.
fn acting_gains(spec: &DynamicsSpec, [kp, kv, ki]: [f64; 3]) -> [f64; 3] {
    let e_max = spec.following_error_limit_counts;
    if e_max <= 0.0 {
        return [0.0, kv, 0.0];
    }
    let integral_limit = spec.integral_limit_counts.unwrap_or(kp * e_max);
    [kp, kv, if integral_limit > 0.0 { ki } else { 0.0 }]
}

/// Why a servo is refused: the loop that grows, and by how much per cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unstable {
    /// Translation (0) or rotation (1).
    pub mode: usize,
    /// The contact it grows in.
    pub contact: Contact,
    /// Its spectral radius per servo period.
    pub rho: f64,
}

/// The contacts the wheels of this robot can be in: the tyre's grip (or rolling, with
/// slip off), and sliding where the motor can out-pull the tyre.
fn contacts(robot: &RobotSpec, spec: &DynamicsSpec) -> Vec<Contact> {
    if !spec.slip {
        return vec![Contact::Rolling];
    }
    let mut out = vec![Contact::Tyre(spec.tyre_stiffness_n_s_per_m)];
    if can_slide(robot, spec) {
        out.push(Contact::Sliding);
    }
    out
}

/// Whether a wheel's motor can out-pull its tyre on a flat floor: its largest torque
/// (the stall torque at the firmware's PwmMax, from rest) beyond r·μN.
pub fn can_slide(robot: &RobotSpec, spec: &DynamicsSpec) -> bool {
    spec.slip && max_drive_torque(spec) > traction_torque(robot, spec)
}

/// The largest torque the motor gives a wheel at rest, N·m.
fn max_drive_torque(spec: &DynamicsSpec) -> f64 {
    spec.stall_torque_nm * spec.pwm_max / PWM_FULL_SCALE
}

/// r·μN, N·m: the most torque a tyre carries to the floor.
fn traction_torque(robot: &RobotSpec, spec: &DynamicsSpec) -> f64 {
    robot.wheel_radius_m * spec.mu * robot.normal_loads().0
}

/// The first loop of the servo that grows at tick `dt`, if any.
pub fn unstable(robot: &RobotSpec, spec: &DynamicsSpec, dt: f64) -> Option<Unstable> {
    if !spec.pid {
        return None;
    }
    contacts(robot, spec).into_iter().find_map(|contact| {
        modes(robot, spec, dt, contact)
            .iter()
            .enumerate()
            .map(|(mode, l)| Unstable {
                mode,
                contact,
                rho: l.spectral_radius(),
            })
            // A NaN ρ (no number to judge by) is refused too.
            .find(|u| u.rho.is_nan() || u.rho > NEUTRAL)
    })
}

/// The longest servo period T/k (k = 2, 3, …, 64) at which the servo is stable, with the
/// tick it needs: `dt` if T/k is a whole number of ticks, else T/k itself.
fn stable_period(robot: &RobotSpec, spec: &DynamicsSpec, dt: f64) -> Option<(f64, f64)> {
    let ticks = (spec.pid_period_s / dt).round() as u64;
    (2..=64u64).find_map(|k| {
        let period = spec.pid_period_s / k as f64;
        let tick = if ticks.is_multiple_of(k) { dt } else { period };
        let shorter = DynamicsSpec {
            pid_period_s: period,
            ..*spec
        };
        unstable(robot, &shorter, tick)
            .is_none()
            .then_some((period, tick))
    })
}

/// The world's fields that set a loop, in the order a refusal names them: the first the
/// file writes is the one it is placed at.
fn fields(u: &Unstable) -> Vec<String> {
    let mode = ["trans", "rot"][u.mode];
    let mut out = Vec::new();
    if u.contact == Contact::Sliding {
        out.extend(["dynamics.stall_torque_nm", "dynamics.mu"].map(String::from));
    }
    out.extend(["kv", "kp", "ki"].map(|g| format!("dynamics.{mode}_{g}")));
    out.extend(
        [
            "dynamics.stall_torque_nm",
            "dynamics.pwm_per_unit",
            "dynamics.tyre_stiffness_n_s_per_m",
            "dynamics.pid_period_s",
            "dynamics.pwm_max",
            "dynamics.mu",
            "dynamics.back_emf",
            "dynamics.no_load_speed_rad_s",
            "dynamics.wheel_inertia",
            "dynamics.slip",
            "robot.wheel_inertia_kg_m2",
            "robot.wheel_radius_m",
            "robot.mass_kg",
            "robot.inertia_kg_m2",
            "robot.track_m",
            "robot.com_x_m",
            "robot.caster_x_m",
            "robot.encoder_ticks_per_rev",
            "sim.dt",
        ]
        .map(String::from),
    );
    let mut seen = std::collections::HashSet::new();
    out.retain(|f| seen.insert(f.clone()));
    out
}

/// Refuses a servo that the wheel model cannot hold at tick `dt` (module docs), naming
/// the loop, how fast it grows, and what would hold it.
pub fn check(robot: &RobotSpec, spec: &DynamicsSpec, dt: f64) -> Result<(), SpecError> {
    let Some(u) = unstable(robot, spec, dt) else {
        return Ok(());
    };
    let mode = ["translation", "rotation"][u.mode];
    let mut message = match u.contact {
        Contact::Sliding => format!(
            "the onboard servo cannot hold a sliding wheel: the motor's {:.3} N·m out-pulls \
             the tyre's r·μN = {:.3} N·m, and on a sliding wheel the servo's {mode} loop \
             grows ×{:.3} per {} s cycle, locking into a torque chatter; the tyre holds the \
             motor with stall_torque_nm ≤ {:.3}",
            max_drive_torque(spec),
            traction_torque(robot, spec),
            u.rho,
            spec.pid_period_s,
            traction_torque(robot, spec) * PWM_FULL_SCALE / spec.pwm_max,
        ),
        _ => format!(
            "the onboard servo is unstable on this robot: with the tyres {}, its {mode} loop \
             grows ×{:.3} per {} s cycle (it must not grow), and the wheel torque chatters",
            if u.contact == Contact::Rolling {
                "rolling"
            } else {
                "gripping"
            },
            u.rho,
            spec.pid_period_s,
        ),
    };
    match stable_period(robot, spec, dt) {
        Some((period, tick)) if tick == dt => {
            message += &format!("; it is stable at pid_period_s = {period} s");
        }
        Some((period, tick)) => {
            message +=
                &format!("; it is stable at pid_period_s = {period} s with sim.dt = {tick} s");
        }
        None => message += "; lower the servo's gains",
    }
    let mut fields = fields(&u).into_iter();
    let first = fields.next().unwrap_or_default();
    Err(SpecError::of_world(first, message).or_at(fields))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn free_wheel(kv: f64, period: f64) -> ServoLoop {
        ServoLoop {
            radius: 0.1,
            wheel_inertia: 1e-3,
            chassis_mass: 5.0,
            contact: Contact::Sliding,
            gains: [0.0, kv, 0.0],
            torque_per_unit: 1e-3,
            damping: 0.0,
            counts_per_m: 1e4,
            period,
            dt: period,
        }
    }

    #[test]
    fn a_free_wheel_under_a_p_loop_is_stable_below_g_t_over_j_of_2() {
        // G = Kv·T·counts/m·r·torque/unit, so G·T/J = Kv·T²·1e4·0.1·1e-3/1e-3 = 1e3·Kv·T².
        let period = 1e-3;
        let kv_at = |g: f64| g / (1e3 * period * period);
        assert!(free_wheel(kv_at(1.9), period).spectral_radius() <= NEUTRAL);
        assert!(free_wheel(kv_at(2.1), period).spectral_radius() > 1.01);
    }

    #[test]
    fn gelfand_agrees_with_the_eigenvalues_of_a_known_matrix() {
        // Upper triangular: eigenvalues on the diagonal; a Jordan block at 1 is neutral.
        let mut a = Matrix6::from_diagonal(&nalgebra::Vector6::new(0.5, -1.5, 1.0, 1.0, 0.2, 0.0));
        a[(2, 3)] = 7.0;
        a[(0, 4)] = -3.0;
        assert!((spectral_radius(a) - 1.5).abs() < 1e-9);
        a[(1, 1)] = 0.0;
        assert!((spectral_radius(a) - 1.0).abs() < 1e-9);
        assert_eq!(spectral_radius(Matrix6::zeros()), 0.0);
    }

    #[test]
    fn the_pioneer_is_stable_at_its_defaults_and_cannot_spin_its_wheels() {
        let (robot, spec) = (RobotSpec::pioneer_2dx(), DynamicsSpec::pioneer_2dx());
        assert!(!can_slide(&robot, &spec));
        let [trans, rot] =
            modes(&robot, &spec, 1e-3, Contact::Tyre(1000.0)).map(|l| l.spectral_radius());
        eprintln!(
            "Pioneer: ρ {trans:.4} (translation), {rot:.4} (rotation); r·μN {:.3} N·m",
            traction_torque(&robot, &spec)
        );
        // Translation settles; rotation has a neutral mode (RotKI = 0), nothing grows.
        assert!(trans < 0.99 && (rot - 1.0).abs() < 1e-9, "{trans} {rot}");
        assert_eq!(unstable(&robot, &spec, 1e-3), None);
        assert!(check(&robot, &spec, 1e-3).is_ok());
    }

    #[test]
    fn ten_times_the_pioneers_speed_gain_is_refused_with_a_period_that_holds() {
        let robot = RobotSpec::pioneer_2dx();
        let spec = DynamicsSpec {
            trans_kv: 4500.0,
            ..DynamicsSpec::pioneer_2dx()
        };
        let u = unstable(&robot, &spec, 1e-3).unwrap();
        assert_eq!((u.mode, u.contact), (0, Contact::Tyre(1000.0)));
        let e = check(&robot, &spec, 1e-3).unwrap_err();
        assert_eq!(e.field, "dynamics.trans_kv");
        assert!(e.message.contains("stable at pid_period_s = "), "{e}");
        let (period, tick) = stable_period(&robot, &spec, 1e-3).unwrap();
        let held = DynamicsSpec {
            pid_period_s: period,
            ..spec
        };
        assert_eq!(unstable(&robot, &held, tick), None);
    }
}
