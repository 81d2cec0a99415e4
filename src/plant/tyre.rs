//! The wheel and its tyre: a spin state driven by the motor, and the force the floor
//! exerts where the tyre touches it.
//!
//! The tyre force is the force-dependent-slip model of ODE/Gazebo: proportional to the
//! slip velocity (rim speed minus ground speed along the wheel; ground speed across it),
//! with stiffness C, inside the friction circle μN. The spin ODE J ω̇ = τ − r F is stiff
//! (the rim's effective mass J/r² is small next to C·dt), so it is integrated implicitly
//! while the tyre grips and explicitly once it slides at μN.

/// One tick of one wheel: the new spin, and the floor's force on the robot at the
/// contact, in the wheel's frame (along, across), N.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelStep {
    /// The wheel's spin after the tick, rad/s.
    pub omega: f64,
    /// The floor's force along the wheel (forward positive), N.
    pub force_along: f64,
    /// The floor's force across the wheel (leftward positive), N.
    pub force_across: f64,
    /// The slip velocity (along, across), m/s: its length is [`WheelStep::slip`].
    pub slip_velocity: [f64; 2],
}

impl WheelStep {
    /// |slip velocity|, m/s.
    pub fn slip(&self) -> f64 {
        slip_speed(self.slip_velocity)
    }
}

/// The length of a slip velocity (along, across), m/s.
pub fn slip_speed([along, across]: [f64; 2]) -> f64 {
    along.hypot(across)
}

/// Whether `a.hypot(b) <= limit`, as that comparison would say, mostly without the
/// hypot: the squares' sum, within 10⁻⁹ of the squared limit or not finite, leaves it to
/// the hypot (whose error is an ulp, 10⁻¹⁶), and decides every other case alone.
pub fn within(a: f64, b: f64, limit: f64) -> bool {
    let (squared, bound) = (a * a + b * b, limit * limit);
    if squared.is_finite() && bound.is_finite() && squared > f64::MIN_POSITIVE {
        if squared < bound * (1.0 - 1e-9) {
            return true;
        }
        if squared > bound * (1.0 + 1e-9) {
            return false;
        }
    }
    a.hypot(b) <= limit
}

/// Parameters of one wheel's contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tyre {
    /// Wheel radius r, m.
    pub radius: f64,
    /// Spin inertia J, kg·m² (> 0).
    pub inertia: f64,
    /// Slip stiffness C, N·s/m.
    pub stiffness: f64,
    /// μN, N: the friction circle's radius.
    pub max_force: f64,
}

impl Tyre {
    /// The force of a wheel held at spin `omega` whatever the load (ideal velocity
    /// tracking): the slip force, inside the friction circle.
    pub fn held(&self, omega: f64, ground_along: f64, ground_across: f64) -> WheelStep {
        let slip_along = omega * self.radius - ground_along;
        let (along, across) = (self.stiffness * slip_along, -self.stiffness * ground_across);
        let scale = if within(along, across, self.max_force) {
            1.0
        } else {
            self.max_force / along.hypot(across)
        };
        WheelStep {
            omega,
            force_along: along * scale,
            force_across: across * scale,
            slip_velocity: [slip_along, ground_across],
        }
    }

    /// Advances the spin `omega` by `dt` under motor torque `torque`, with the ground
    /// moving at `ground_along` and `ground_across` (m/s) at the contact.
    pub fn step(
        &self,
        omega: f64,
        torque: f64,
        ground_along: f64,
        ground_across: f64,
        dt: f64,
    ) -> WheelStep {
        let (r, j, c) = (self.radius, self.inertia, self.stiffness);
        // Gripping: J(ω' − ω)/dt = τ − r·C(ω' r − v), solved for ω'.
        let gripping = (j * omega + dt * (torque + r * c * ground_along)) / (j + dt * c * r * r);
        let along = c * (gripping * r - ground_along);
        let across = -c * ground_across;
        if within(along, across, self.max_force) {
            return WheelStep {
                omega: gripping,
                force_along: along,
                force_across: across,
                slip_velocity: [gripping * r - ground_along, ground_across],
            };
        }
        // Sliding: the force is μN against the slip direction.
        let slip_along = omega * r - ground_along;
        let slip = slip_along.hypot(ground_across);
        let (force_along, force_across) = if slip > 0.0 {
            (
                self.max_force * slip_along / slip,
                -self.max_force * ground_across / slip,
            )
        } else {
            (0.0, 0.0)
        };
        WheelStep {
            omega: omega + dt * (torque - r * force_along) / j,
            force_along,
            force_across,
            slip_velocity: [slip_along, ground_across],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TYRE: Tyre = Tyre {
        radius: 0.1,
        inertia: 1e-3,
        stiffness: 1000.0,
        max_force: 50.0,
    };

    #[test]
    fn within_says_what_the_hypot_would() {
        use rand_chacha::rand_core::SeedableRng;
        use rand_distr::{Distribution, Uniform};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let mut u = |a: f64, b: f64| Uniform::new(a, b).unwrap().sample(&mut rng);
        for k in 0..200_000 {
            let limit = u(0.0, 100.0);
            // On the circle to within round-off, and anywhere around it.
            let angle = u(-4.0, 4.0);
            let r = limit * (1.0 + u(-1.0, 1.0) * [1e-15, 1e-10, 1e-3, 0.5][k % 4]);
            let (a, b) = (r * angle.cos(), r * angle.sin());
            assert_eq!(within(a, b, limit), a.hypot(b) <= limit, "{a} {b} {limit}");
        }
        for (a, b, limit) in [
            (0.0, 0.0, 0.0),
            (1e-200, 0.0, 1e-200),
            (1e300, 1e300, 1e300),
        ] {
            assert_eq!(within(a, b, limit), a.hypot(b) <= limit);
        }
    }

    #[test]
    fn free_rolling_wheel_keeps_rolling() {
        let s = TYRE.step(10.0, 0.0, 1.0, 0.0, 0.001);
        assert!((s.omega - 10.0).abs() < 1e-12);
        assert!(s.force_along.abs() < 1e-9 && s.slip() < 1e-12);
    }

    #[test]
    fn gripping_wheel_settles_where_torque_balances_traction() {
        // Held ground speed 1 m/s, torque 0.5 N·m: steady F = τ/r = 5 N, slip = F/C.
        let mut omega = 10.0;
        for _ in 0..10_000 {
            omega = TYRE.step(omega, 0.5, 1.0, 0.0, 0.001).omega;
        }
        let s = TYRE.step(omega, 0.5, 1.0, 0.0, 0.001);
        assert!((s.force_along - 5.0).abs() < 1e-6, "{s:?}");
        assert!((s.slip() - 5.0 / 1000.0).abs() < 1e-9);
    }

    #[test]
    fn a_held_wheel_pushes_by_its_slip() {
        let s = TYRE.held(10.0, 0.99, 0.0);
        assert!((s.force_along - 1000.0 * 0.01).abs() < 1e-9, "{s:?}");
        assert_eq!(s.omega, 10.0);
        let s = TYRE.held(100.0, 0.0, 0.0);
        assert!((s.force_along - 50.0).abs() < 1e-9);
    }

    #[test]
    fn force_stays_inside_the_friction_circle() {
        for (torque, across) in [(20.0, 0.0), (0.0, 2.0), (20.0, 2.0), (-20.0, -1.0)] {
            let s = TYRE.step(10.0, torque, 0.0, across, 0.001);
            assert!(s.force_along.hypot(s.force_across) <= 50.0 + 1e-9, "{s:?}");
        }
        // A wheel spinning on the spot is sliding, and pushes at μN.
        let s = TYRE.step(100.0, 0.0, 0.0, 0.0, 0.001);
        assert!((s.force_along - 50.0).abs() < 1e-9);
    }
}
