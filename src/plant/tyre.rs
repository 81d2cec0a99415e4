//! The wheel and its tyre: a spin state driven by the motor, and the force the floor
//! exerts where the tyre touches it.
//!
//! The tyre force is the force-dependent-slip model of ODE/Gazebo: proportional to the
//! slip velocity (rim speed minus ground speed along the wheel; ground speed across it),
//! with stiffness C, inside the friction circle μN. The spin ODE J ω̇ = τ − r F is stiff
//! (the rim's effective mass J/r² is small next to C·dt), so it is integrated implicitly
//! while the tyre grips and explicitly once it slides at μN.

/// The most of the tyre's relaxation time J/(r²C) one substep spans where the tyre
/// reaches its friction circle: at 0.5, backward Euler lags the relaxation by 1.5 at
/// most and the breakaway is placed within half a relaxation time.
pub const MAX_RELAXATION_PER_SUBSTEP: f64 = 0.5;

/// The most substeps of a tick ([`Tyre::substeps`]), which bounds a tick's cost at any
/// stiffness. Past r²C·dt/J = 32 a substep spans more than half a relaxation time: at 500
/// (10⁵ N·s/m on the 9 kg robot's wheel at 1 ms) 7.8 of them, which backward Euler steps
/// stably and all but settled.
pub const MAX_SUBSTEPS: u32 = 64;

/// One tick of one wheel: the new spin, and the floor's force on the robot at the
/// contact, in the wheel's frame (along, across), N.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelStep {
    /// The wheel's spin after the tick, rad/s.
    pub omega: f64,
    /// The wheel's mean spin over the tick, rad/s: the angle it turned, over `dt`. The
    /// spin at the end but for a tick cut into substeps ([`Tyre::step`]).
    pub mean_omega: f64,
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
            mean_omega: omega,
            force_along: along * scale,
            force_across: across * scale,
            slip_velocity: [slip_along, ground_across],
        }
    }

    /// Advances the spin `omega` by `dt` under motor torque `torque`, with the ground
    /// moving at `ground_along` and `ground_across` (m/s) at the contact. The force is the
    /// tick's mean, so the chassis is given the impulse the floor gave the wheel.
    ///
    /// A tick in which the tyre grips from start to end is one backward-Euler step. A
    /// tick that starts sliding, or whose torque would carry the tyre past the friction
    /// circle, is cut into substeps that resolve the tyre's relaxation time J/(r²C)
    /// ([`Tyre::substeps`]): backward Euler, stable at any tick, lags that relaxation by
    /// a factor 1 + r²C·dt/J, and across a whole tick it hides the moment the tyre breaks
    /// away. A stiff servo then finds a tick that grips under a torque the tyre cannot
    /// carry, and locks into a torque chatter that a finer tick does not show (issue 27,
    /// `servo-chatter.toml`: 67 mm off the line at 1 ms, 10⁻¹⁰ m at 0.1 ms).
    pub fn step(
        &self,
        omega: f64,
        torque: f64,
        ground_along: f64,
        ground_across: f64,
        dt: f64,
    ) -> WheelStep {
        if self.grips_throughout(omega, torque, ground_along, ground_across) {
            return self.substep(omega, torque, ground_along, ground_across, dt);
        }
        let n = self.substeps(dt);
        let h = dt / f64::from(n);
        let mut last = self.substep(omega, torque, ground_along, ground_across, h);
        let (mut along, mut across, mut spin) = (last.force_along, last.force_across, last.omega);
        for _ in 1..n {
            last = self.substep(last.omega, torque, ground_along, ground_across, h);
            along += last.force_along;
            across += last.force_across;
            spin += last.omega;
        }
        let n = f64::from(n);
        WheelStep {
            mean_omega: spin / n,
            force_along: along / n,
            force_across: across / n,
            ..last
        }
    }

    /// Whether the tyre grips all through a tick: it grips at the start, and the slip at
    /// which the tyre's force would balance the torque (C·s* = τ/r) is inside the friction
    /// circle too. The spin then relaxes from one to the other, and the slip between
    /// them stays inside (the circle's along-slips are an interval).
    fn grips_throughout(
        &self,
        omega: f64,
        torque: f64,
        ground_along: f64,
        ground_across: f64,
    ) -> bool {
        let c = self.stiffness;
        let across = c * ground_across;
        within(
            c * (omega * self.radius - ground_along),
            across,
            self.max_force,
        ) && within(torque / self.radius, across, self.max_force)
    }

    /// How many substeps a tick of `dt` that reaches the friction circle takes: enough
    /// that each spans at most [`MAX_RELAXATION_PER_SUBSTEP`] of the tyre's relaxation time
    /// J/(r²C), at most [`MAX_SUBSTEPS`].
    pub fn substeps(&self, dt: f64) -> u32 {
        let relaxations = dt * self.radius.powi(2) * self.stiffness / self.inertia;
        let n = (relaxations / MAX_RELAXATION_PER_SUBSTEP).ceil();
        if n.is_finite() {
            n.clamp(1.0, f64::from(MAX_SUBSTEPS)) as u32
        } else {
            MAX_SUBSTEPS
        }
    }

    /// One backward-Euler step of the spin over `dt`: gripping if the tyre's force at the
    /// end is inside the friction circle, else sliding at μN against the slip at the end.
    fn substep(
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
                mean_omega: gripping,
                force_along: along,
                force_across: across,
                slip_velocity: [gripping * r - ground_along, ground_across],
            };
        }
        // Sliding: the force is μN against the slip at the end of the step.
        let omega = self.sliding_spin(omega, torque, ground_along, ground_across, dt);
        let slip_along = omega * r - ground_along;
        let [force_along, force_across] = self.force(slip_along, ground_across);
        WheelStep {
            omega,
            mean_omega: omega,
            force_along,
            force_across,
            slip_velocity: [slip_along, ground_across],
        }
    }

    /// The floor's force (along, across), N, at slip (`slip_along`, `ground_across`)
    /// m/s: C times the slip, inside the friction circle μN.
    fn force(&self, slip_along: f64, ground_across: f64) -> [f64; 2] {
        let c = self.stiffness;
        let (along, across) = (c * slip_along, -c * ground_across);
        if within(along, across, self.max_force) {
            return [along, across];
        }
        let slip = slip_along.hypot(ground_across);
        [
            self.max_force * slip_along / slip,
            -self.max_force * ground_across / slip,
        ]
    }

    /// The spin ω' at the end of a tick in which the tyre slides: the root of
    /// J(ω' − ω)/dt = τ − r·F(ω'r − v), backward Euler in the friction force.
    ///
    /// Why implicit: a sliding wheel is decoupled from the chassis, and the explicit
    /// step (the force at the slip the tick starts with) carries the slip through zero
    /// whenever τ·dt/J outgrows it, so the next tick slides the other way under the wrong
    /// force: a stiff servo (G·dt/J > 2) then locks into a torque chatter that a finer tick
    /// does not show (issue 27, `servo-chatter.toml`). F(ω'r − v) is continuous and
    /// non-decreasing in ω' (the friction circle's along component), so the root is unique
    /// and lies where F spans ±μN: bisection on that bracket, sped up by Newton's steps.
    fn sliding_spin(
        &self,
        omega: f64,
        torque: f64,
        ground_along: f64,
        ground_across: f64,
        dt: f64,
    ) -> f64 {
        let (r, j) = (self.radius, self.inertia);
        let residual = |spin: f64| {
            let [along, _] = self.force(spin * r - ground_along, ground_across);
            j * (spin - omega) - dt * (torque - r * along)
        };
        let reach = dt * r * self.max_force / j;
        let free = omega + dt * torque / j;
        let (mut lo, mut hi) = (free - reach, free + reach);
        // Without a slip across F is ±μN where it slides, and the first Newton step from
        // the middle lands on the root.
        let mut spin = free;
        for _ in 0..100 {
            let h = residual(spin);
            if h == 0.0 {
                return spin;
            }
            if h > 0.0 {
                hi = spin;
            } else {
                lo = spin;
            }
            // Newton's step where F is saturated (dF/ds = μN·v²/|s|³), if it stays inside.
            let slip_along = spin * r - ground_along;
            let slip = slip_along.hypot(ground_across);
            let slope = j + dt * r * r * self.max_force * ground_across.powi(2) / slip.powi(3);
            let newton = spin - h / slope;
            let next = if newton >= lo && newton <= hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
            if next == spin || hi - lo <= f64::EPSILON * spin.abs().max(1.0) {
                return next;
            }
            spin = next;
        }
        spin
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
    fn a_tick_that_reaches_the_circle_is_its_substeps_run_as_ticks() {
        // r²C·dt/J = 10 at dt = 1 ms: 20 substeps, each the tick a 50 µs clock would take.
        let tyre = Tyre {
            stiffness: 1000.0,
            ..TYRE
        };
        let n = tyre.substeps(1e-3);
        assert!((20..=21).contains(&n), "{n}");
        for (omega, torque, across) in [(30.0, -8.0, 0.0), (0.0, 9.0, 0.05), (12.0, 3.0, 0.3)] {
            let tick = tyre.step(omega, torque, 1.0, across, 1e-3);
            let (mut spin, mut along, mut turned) = (omega, 0.0, 0.0);
            for _ in 0..n {
                let s = tyre.step(spin, torque, 1.0, across, 1e-3 / f64::from(n));
                (spin, along, turned) = (s.omega, along + s.force_along, turned + s.omega);
            }
            assert_eq!(tick.omega, spin);
            assert!(
                (tick.force_along - along / f64::from(n)).abs() < 1e-12,
                "{tick:?}"
            );
            assert!((tick.mean_omega - turned / f64::from(n)).abs() < 1e-12);
        }
    }

    #[test]
    fn a_sliding_step_balances_the_force_at_its_own_end() {
        // Backward Euler in the friction force: J(ω' − ω)/dt = τ − r·F(ω'r − v), to
        // round-off, whatever the slip across (F is not constant then).
        for (omega, torque, across) in [(40.0, 2.0, 0.0), (-5.0, 6.0, 0.02), (3.0, -9.0, 0.6)] {
            let spin = TYRE.sliding_spin(omega, torque, 1.0, across, 1e-3);
            let [along, _] = TYRE.force(spin * TYRE.radius - 1.0, across);
            let residual = TYRE.inertia * (spin - omega) / 1e-3 - (torque - TYRE.radius * along);
            assert!(
                residual.abs() < 1e-9,
                "{omega} {torque} {across}: {residual}"
            );
        }
        // A wheel braked hard from a slide forward ends sliding backward, and is pushed
        // backward by the floor: the force of the slip at the end, not at the start.
        let s = TYRE.step(12.0, -40.0, 1.0, 0.0, 1e-3);
        assert!(s.slip_velocity[0] < 0.0 && s.force_along < 0.0, "{s:?}");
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
