//! The three baseline trackers against their papers' linearised results, derived here
//! independently of the code: Kanayama et al. 1990, the point-ahead linearisation of
//! Martins et al. 2008, pure pursuit (Coulter 1992), their shared final approach at a
//! stopped reference (control::finish), and the registry that names them.
//!
//! Every closed loop here runs on the ideal unicycle: at n·To the tracker is given the
//! reference's state, the command is held over To and `arc_step` is the exact plant.
//!
//! The linearisations are checked on the one-step closed-loop map of the error
//! d = (along, lateral, heading) of the robot's pose in the reference's frame, whose
//! Jacobian about d = 0 is taken by central differences. Two checks per tracker:
//! - against the exact zero-order-hold discretisation of the linearised loop, derived
//!   by hand below (tight: only the finite difference's error is allowed);
//! - against the paper's continuous poles, through ln(z)/To (loose by O(λ·To), the
//!   sampling's own effect, so To is small there).

use nalgebra::Matrix3;
use std::f64::consts::{FRAC_PI_2, PI, SQRT_2};
use tracksim::control::{
    finish, KanayamaGains, KanayamaTracker, LicGains, PointAheadGains, PointAheadTracker,
    PurePursuitGains, PurePursuitTracker, Tracker, TrackerContext, TrackerInput, TrackerName,
    TrackerOutput,
};
use tracksim::pose::{arc_step, rotate, wrap_to_pi, Pose, Vec2};
use tracksim::reference::{Direction, Path, Reference, DEFAULT_STOP_EPSILON};

// ---------------------------------------------------------------------------------------
// Shared helpers.

fn unit(theta: f64) -> Vec2 {
    Vec2::new(theta.cos(), theta.sin())
}

/// A straight reference from `a` along `heading` at `vref`, 1 km long: it does not end
/// within any test here.
fn line(a: Vec2, heading: f64, vref: f64) -> Reference {
    Reference {
        path: Path::Line {
            a,
            b: a + 1000.0 * unit(heading),
            vref,
        },
        freeze_at: None,
        stop_epsilon: DEFAULT_STOP_EPSILON,
    }
}

fn circle(center: Vec2, radius: f64, vref: f64, direction: Direction) -> Reference {
    Reference {
        path: Path::Circle {
            center,
            radius,
            vref,
            start_angle: 0.4,
            direction,
        },
        freeze_at: None,
        stop_epsilon: DEFAULT_STOP_EPSILON,
    }
}

/// What the host gives a tracker at time t.
fn input(reference: &Reference, t: f64, pose: Pose, to: f64) -> TrackerInput<'static> {
    TrackerInput {
        step: (t / to).round() as u64,
        tick: 0,
        scan: None,
        t,
        pose,
        reference: reference.state(t),
        ref_next: reference.position(t + to),
        final_heading: reference.final_heading(t),
        to,
    }
}

/// `steps` steps of the closed loop on the ideal unicycle from `start`; `each` sees every
/// step's input and output. Returns the final pose (at steps·To).
fn closed_loop(
    tracker: &mut dyn Tracker,
    reference: &Reference,
    start: Pose,
    to: f64,
    steps: usize,
    mut each: impl FnMut(&TrackerInput, &TrackerOutput),
) -> Pose {
    let mut pose = start;
    for n in 0..steps {
        let inp = input(reference, n as f64 * to, pose, to);
        let out = tracker.step(&inp).unwrap();
        each(&inp, &out);
        pose = arc_step(pose, out.v, out.w, to);
    }
    pose
}

/// The pose whose error from the reference at t, in the reference's frame, is d.
fn pose_at_error(reference: &Reference, t: f64, d: [f64; 3]) -> Pose {
    let s = reference.state(t);
    let p = s.position + rotate(s.heading, Vec2::new(d[0], d[1]));
    Pose::new(p.x, p.y, s.heading + d[2])
}

/// (along, lateral, heading) error of `pose` from the reference at t, reference frame.
fn error_of(reference: &Reference, t: f64, pose: Pose) -> [f64; 3] {
    let s = reference.state(t);
    let e = rotate(-s.heading, pose.position() - s.position);
    [e.x, e.y, wrap_to_pi(pose.theta - s.heading)]
}

/// The Jacobian about d = 0 of the one-step map d[n] → d[n+1] of a fresh tracker, by
/// central differences of half-width `eps`.
fn one_step_jacobian(
    make: &dyn Fn() -> Box<dyn Tracker>,
    reference: &Reference,
    t0: f64,
    to: f64,
    eps: f64,
) -> Matrix3<f64> {
    let map = |d: [f64; 3]| {
        let pose = pose_at_error(reference, t0, d);
        let out = make().step(&input(reference, t0, pose, to)).unwrap();
        error_of(reference, t0 + to, arc_step(pose, out.v, out.w, to))
    };
    let columns: Vec<_> = (0..3)
        .map(|j| {
            let (mut plus, mut minus) = ([0.0; 3], [0.0; 3]);
            plus[j] = eps;
            minus[j] = -eps;
            (map(plus), map(minus))
        })
        .collect();
    Matrix3::from_fn(|i, j| (columns[j].0[i] - columns[j].1[i]) / (2.0 * eps))
}

/// A linear map given as a function, as its matrix.
fn matrix_of(f: impl Fn([f64; 3]) -> [f64; 3]) -> Matrix3<f64> {
    let columns: Vec<_> = (0..3)
        .map(|j| {
            let mut e = [0.0; 3];
            e[j] = 1.0;
            f(e)
        })
        .collect();
    Matrix3::from_fn(|i, j| columns[j][i])
}

/// The continuous-time poles a one-step map stands for (s = ln z / To), for a map whose
/// along-track error is decoupled from the lateral pair at first order.
#[derive(Debug, Clone, Copy)]
struct Poles {
    /// ln J₀₀ / To: the along-track pole.
    along: f64,
    /// s₁ + s₂ of the lateral pair (lateral, heading).
    sum: f64,
    /// s₁·s₂ of the lateral pair.
    product: f64,
    /// The largest entry coupling along-track and lateral errors.
    coupling: f64,
}

impl Poles {
    /// The lateral block's eigenvalues z = m ± √q give s₁ + s₂ = ln(det)/To exactly, and
    /// (s₁ − s₂)·To = ln(z₁/z₂) = 2·atanh(√q/m) (2i·atan(√−q/m) if q < 0): both smooth in
    /// the entries, so a double pole, which the eigenvalues themselves would split by
    /// √(noise), costs nothing here.
    fn of(j: &Matrix3<f64>, to: f64) -> Self {
        let (a, b, c, d) = (j[(1, 1)], j[(1, 2)], j[(2, 1)], j[(2, 2)]);
        let m = 0.5 * (a + d);
        let det = a * d - b * c;
        let r = (m * m - det) / (m * m);
        let diff_sq = if r >= 0.0 {
            4.0 * r.sqrt().atanh().powi(2)
        } else {
            -4.0 * (-r).sqrt().atan().powi(2)
        } / (to * to);
        let sum = det.ln() / to;
        Poles {
            along: j[(0, 0)].ln() / to,
            sum,
            product: 0.25 * (sum * sum - diff_sq),
            coupling: [j[(0, 1)], j[(0, 2)], j[(1, 0)], j[(2, 0)]]
                .iter()
                .fold(0.0, |m: f64, x| m.max(x.abs())),
        }
    }

    /// The lateral pair's roots when real, slower first.
    fn real_roots(&self) -> (f64, f64) {
        let disc = self.sum * self.sum - 4.0 * self.product;
        assert!(disc > 0.0, "complex pair: {self:?}");
        (
            0.5 * (self.sum + disc.sqrt()),
            0.5 * (self.sum - disc.sqrt()),
        )
    }
}

fn relative(measured: f64, expected: f64) -> f64 {
    (measured - expected).abs() / expected.abs()
}

fn max_abs_diff(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    (a - b).abs().max()
}

// ---------------------------------------------------------------------------------------
// Kanayama 1990.

/// Bounds high enough that no linearisation test is clipped.
fn kanayama(kx: f64, ky: f64, ktheta: f64) -> KanayamaGains {
    KanayamaGains {
        kx,
        ky,
        ktheta,
        v_max: 1e3,
        w_max: 1e3,
    }
}

/// The exact ZOH step of Kanayama's loop linearised on a straight reference.
///
/// In the robot's frame the error obeys (Kanayama's eq.) ẋe = ω·ye − v + vr·cos θe,
/// ẏe = −ω·xe + vr·sin θe, θ̇e = −ω, exactly for any (v, ω). With (v, ω) held over To at
/// v = vr·cos θe + Kx·xe, ω = vr·(Ky·ye + Kθ·sin θe) from the sample, to first order:
///   xe' = (1 − Kx·To)·xe
///   θe' = θe − To·ω
///   ye' = ye + vr·∫θe = ye + vr·To·θe − vr·ω·To²/2
/// Kanayama's error is −d to first order ((xe, ye) = −R(θe)·d), and the Jacobian is the
/// same in both coordinates.
fn kanayama_zoh(g: KanayamaGains, vr: f64, to: f64) -> Matrix3<f64> {
    matrix_of(|d| {
        let e = [-d[0], -d[1], -d[2]];
        let w = vr * (g.ky * e[1] + g.ktheta * e[2]);
        let next = [
            (1.0 - g.kx * to) * e[0],
            e[1] + vr * to * e[2] - vr * w * to * to / 2.0,
            e[2] - to * w,
        ];
        [-next[0], -next[1], -next[2]]
    })
}

/// Linearised on a straight reference at vr (ωr = 0): ẋe = −Kx·xe, ẏe = vr·θe,
/// θ̇e = −vr·(Ky·ye + Kθ·θe). So xe has the pole −Kx and (ye, θe) the characteristic
/// polynomial s² + vr·Kθ·s + vr²·Ky: s₁ + s₂ = −vr·Kθ, s₁·s₂ = vr²·Ky.
///
/// Cases: the paper's gains (10, 64, 16) and the defaults (2, 9, 6), both critically
/// damped (Kθ = 2√Ky: double pole −vr·√Ky, −8·vr and −3·vr), and Ky = 4, Kθ = 6 with
/// distinct real poles vr·(−3 ± √5).
#[test]
fn kanayama_linearised_poles() {
    let to = 1e-3;
    let cases = [
        ("paper", kanayama(10.0, 64.0, 16.0)),
        ("default", {
            let d = KanayamaGains::default();
            kanayama(d.kx, d.ky, d.ktheta)
        }),
        ("overdamped", kanayama(2.0, 4.0, 6.0)),
    ];
    assert_eq!(
        (cases[1].1.kx, cases[1].1.ky, cases[1].1.ktheta),
        (2.0, 9.0, 6.0),
        "the module doc's defaults"
    );
    for (name, g) in cases {
        for vr in [0.1, 0.5] {
            let reference = line(Vec2::new(1.0, -2.0), 0.6, vr);
            let make = || Box::new(KanayamaTracker::new(g)) as Box<dyn Tracker>;
            let j = one_step_jacobian(&make, &reference, 0.5, to, 1e-6);
            let zoh = kanayama_zoh(g, vr, to);
            let miss = max_abs_diff(&j, &zoh);
            let p = Poles::of(&j, to);
            // The largest continuous pole; the ZOH discretisation moves ln(z)/To from the
            // continuous pole by O(λ²·To), i.e. a relative O(λmax·To).
            let lambda = g.kx.max(vr * g.ktheta);
            let tol = lambda * to;
            eprintln!(
                "kanayama {name} vr={vr}: zoh miss {miss:.1e}, along {:.5} (−{}), sum {:.5} \
                 ({}), product {:.5} ({}), coupling {:.1e}",
                p.along,
                g.kx,
                p.sum,
                -vr * g.ktheta,
                p.product,
                vr * vr * g.ky,
                p.coupling
            );
            // Central differences of a smooth map at ε = 1e-6: truncation O(ε²) and
            // round-off 1e-16/ε, both far below 1e-8.
            assert!(miss < 1e-8, "{name} vr={vr}: J = {j}, ZOH = {zoh}");
            assert!(p.coupling < 1e-8, "{name}: along and lateral decouple");
            assert!(relative(p.along, -g.kx) < tol, "{name}: {p:?}");
            assert!(relative(p.sum, -vr * g.ktheta) < tol, "{name}: {p:?}");
            assert!(
                relative(p.product, vr * vr * g.ky) < 2.0 * tol,
                "{name}: {p:?}"
            );
            if name == "overdamped" {
                let (slow, fast) = p.real_roots();
                let root5 = 5f64.sqrt();
                assert!(relative(slow, vr * (-3.0 + root5)) < 2.0 * tol, "{p:?}");
                assert!(relative(fast, vr * (-3.0 - root5)) < 2.0 * tol, "{p:?}");
            } else {
                // Critical damping: (s₁ − s₂)² = sum² − 4·product vanishes, here up to
                // the O(λ·To) of the sampling against λ².
                let disc = p.sum * p.sum - 4.0 * p.product;
                assert!(
                    disc.abs() < 4.0 * tol * p.sum * p.sum,
                    "{name}: a double pole, {p:?}"
                );
            }
        }
    }
}

/// Critically damped (Kθ = 2√Ky), from a lateral offset y0 with the reference's heading
/// and on its along-track point: y(0) = y0, ẏ(0) = vr·θe(0) = 0, so
/// y(t) = y0·(1 + λt)·e^{−λt}, λ = vr·√Ky.
#[test]
fn kanayama_critically_damped_response() {
    let to = 1e-3;
    let y0 = 1e-4;
    for (name, g) in [
        ("paper", kanayama(10.0, 64.0, 16.0)),
        ("default", kanayama(2.0, 9.0, 6.0)),
    ] {
        let vr = 0.3;
        let lambda = vr * g.ky.sqrt();
        let reference = line(Vec2::new(-1.0, 0.5), -0.3, vr);
        let start = pose_at_error(&reference, 0.0, [0.0, y0, 0.0]);
        let steps = (8.0 / lambda / to) as usize;
        let mut worst: f64 = 0.0;
        let mut tracker = KanayamaTracker::new(g);
        let end = closed_loop(&mut tracker, &reference, start, to, steps, |inp, _| {
            let y = error_of(&reference, inp.t, inp.pose)[1];
            let lt = lambda * inp.t;
            worst = worst.max((y - y0 * (1.0 + lt) * (-lt).exp()).abs());
        });
        let final_y = error_of(&reference, steps as f64 * to, end)[1];
        eprintln!(
            "kanayama {name}: worst {:.2e}·y0, final {:.2e}·y0",
            worst / y0,
            final_y / y0
        );
        // The ZOH delays the loop by about To/2: |Δy| ≲ (To/2)·max|ẏ| = (To/2)·λ·y0/e,
        // about 4e-4·y0 at λ = 2.4 s⁻¹; the nonlinearity is O(θe) ~ 1e-3 relative.
        assert!(worst < 3e-3 * y0, "{name}: worst {worst:e}");
        // After 8 time constants: (1 + 8)·e⁻⁸ = 3e-3.
        assert!(final_y.abs() < 4e-3 * y0, "{name}: {final_y:e}");
    }
}

// ---------------------------------------------------------------------------------------
// Point ahead (Martins et al. 2008).

/// The exact ZOH step of the point-ahead loop linearised on a straight reference at vr.
///
/// With h̃ = href − h = −(dx, η), η = dy + a·dθ (to first order), and ν = ḣref + k·h̃
/// (tanh linear below saturation), the held command is u = ν·ê, ω = ν·n̂/a =
/// (k·h̃y − vr·dθ)/a. Over the step ḣ(s) = A(θ0 + ωs)·(u, ω) = ν + ω·s·u·n̂ + O(err²), so
/// h gains vr·ω·To²/2 across the path besides To·ν, while href moves by vr·To·t̂:
///   dx' = (1 − k·To)·dx,   η' = (1 − k·To)·η + vr·ω·To²/2,   dθ' = dθ + To·ω.
fn pointahead_zoh(g: PointAheadGains, vr: f64, to: f64) -> Matrix3<f64> {
    let PointAheadGains { a, k, .. } = g;
    matrix_of(|[dx, dy, dth]| {
        let eta = dy + a * dth;
        let w = (-k * eta - vr * dth) / a;
        let eta_next = (1.0 - k * to) * eta + vr * w * to * to / 2.0;
        let th_next = dth + to * w;
        [(1.0 - k * to) * dx, eta_next - a * th_next, th_next]
    })
}

/// Below saturation h̃̇ = −k·h̃ (two poles −k), and with h̃ = 0 the heading obeys
/// θ̇ = −(vr/a)·sin(θ − θref): the loop's poles are −k, −k, −vr/a. In d = (dx, dy, dθ)
/// h̃x = −dx is the along-track error (pole −k) and the lateral pair (dy, dθ) carries
/// −k and −vr/a: s₁ + s₂ = −k − vr/a, s₁·s₂ = k·vr/a.
#[test]
fn pointahead_linearised_poles() {
    let to = 1e-3;
    for (g, vr) in [
        (PointAheadGains::default(), 0.3),
        (PointAheadGains::default(), 0.9),
        (
            PointAheadGains {
                a: 0.15,
                k: 5.0,
                l: 1.0,
            },
            0.3,
        ),
    ] {
        let reference = line(Vec2::new(0.5, 1.0), 2.0, vr);
        let make = || Box::new(PointAheadTracker::new(g)) as Box<dyn Tracker>;
        let j = one_step_jacobian(&make, &reference, 1.0, to, 1e-6);
        let zoh = pointahead_zoh(g, vr, to);
        let miss = max_abs_diff(&j, &zoh);
        let p = Poles::of(&j, to);
        let internal = vr / g.a;
        let (slow, fast) = p.real_roots();
        let (slow_expected, fast_expected) = if internal < g.k {
            (-internal, -g.k)
        } else {
            (-g.k, -internal)
        };
        eprintln!(
            "pointahead a={} k={} vr={vr}: zoh miss {miss:.1e}, along {:.5}, roots {slow:.5} \
             {fast:.5} (expected {slow_expected} {fast_expected}), coupling {:.1e}",
            g.a, g.k, p.along, p.coupling
        );
        // As for Kanayama: central differences at ε = 1e-6.
        assert!(miss < 1e-8, "J = {j}, ZOH = {zoh}");
        assert!(p.coupling < 1e-8);
        // Sampling: a relative O(λmax·To).
        let tol = g.k.max(internal) * to;
        assert!(relative(p.along, -g.k) < tol, "{p:?}");
        assert!(relative(slow, slow_expected) < 2.0 * tol, "{p:?}");
        assert!(relative(fast, fast_expected) < 2.0 * tol, "{p:?}");
    }
}

/// Below saturation ‖h̃‖ decays as e^{−k·t} whatever its direction, so ln‖h̃‖ falls by
/// k·t. Logged as the tracker's `h_error` (checked against ‖href − h‖ recomputed here).
/// Started with the reference's heading (so ω stays of the order of h̃) and
/// k·‖h̃‖/l = 5e-3 (tanh then differs from linear by 1e-5 relative).
///
/// Per step, the ZOH derivation of `pointahead_zoh` gives h̃' = (1 − k·To)·h̃ −
/// (vr·ω·To²/2)·n̂: the ratio ‖h̃'‖/‖h̃‖ is 1 − k·To (= e^{−k·To} − O((k·To)²)) within
/// vr·|ω|·To²/(2‖h̃‖). That term is not small relative to k·To late in the run, where the
/// heading error (pole −vr/a = −1 s⁻¹) outlives h̃ (−k = −2 s⁻¹) and keeps ω ≫ k·h̃/a.
#[test]
fn pointahead_point_error_decays_at_k() {
    let to = 1e-3;
    let g = PointAheadGains::default();
    let vr = 0.3;
    let reference = line(Vec2::new(2.0, -1.0), 0.9, vr);
    for direction in [0.0, 1.0, FRAC_PI_2, 2.5] {
        // h = p + a·ê(θ) with θ = θref: h − href = (dx, dy), so ‖h̃0‖ = 1e-3.
        let d0 = 1e-3 * unit(direction);
        let start = pose_at_error(&reference, 0.0, [d0.x, d0.y, 0.0]);
        let mut logged = Vec::new();
        let mut tracker = PointAheadTracker::new(g);
        closed_loop(&mut tracker, &reference, start, to, 3000, |inp, out| {
            let h = inp.pose.position() + g.a * unit(inp.pose.theta);
            let r = inp.reference;
            let h_ref = r.position + g.a * unit(r.heading);
            let e = out.diagnostics.get("h_error").expect("h_error is logged");
            assert!(
                (e - (h_ref - h).norm()).abs() < 1e-15,
                "h_error is ‖href − h‖"
            );
            logged.push((e, out.w));
        });
        let t_end = (logged.len() - 1) as f64 * to;
        let rate = (logged.last().unwrap().0 / logged[0].0).ln() / t_end;
        let mut worst_excess = f64::MIN;
        let mut worst_ratio: f64 = 0.0;
        for pair in logged.windows(2) {
            let [(e, w), (e_next, _)] = [pair[0], pair[1]];
            let miss = (e_next / e - (1.0 - g.k * to)).abs();
            worst_ratio = worst_ratio.max(miss);
            worst_excess = worst_excess.max(miss - vr * w.abs() * to * to / (2.0 * e));
        }
        eprintln!(
            "pointahead direction {direction}: rate {rate:.5} (−{}), per-step |ratio − (1 − kTo)| \
             ≤ {worst_ratio:.2e}, beyond the across-path bound by ≤ {worst_excess:.2e}",
            g.k
        );
        // ln(1 − k·To)/To = −k·(1 + k·To/2 + …) and the across-path term is relative
        // O(vr·To/a): together under 2·(k + vr/a)·To = 6e-3.
        assert!(relative(rate, -g.k) < 2.0 * (g.k + vr / g.a) * to, "{rate}");
        // What the bound leaves out: tanh's (k‖h̃‖/l)²/3·k·To ≈ 2e-8, and O(To³) terms.
        assert!(worst_excess < 1e-7, "{worst_excess:e}");
    }
}

/// With h = href from the start (θ0 off the reference's heading by φ0 and p placed so that
/// p + a·ê(θ0) = href), h̃ stays 0 and the internal dynamics φ̇ = −(vr/a)·sin φ have the
/// closed form tan(φ/2) = tan(φ0/2)·e^{−(vr/a)·t}: heading converges at the rate vr/a.
#[test]
fn pointahead_heading_follows_internal_dynamics() {
    let to = 1e-3;
    let g = PointAheadGains::default();
    let vr = 0.3;
    let reference = line(Vec2::new(0.0, 0.0), -1.2, vr);
    for phi0 in [0.3, -1.0, 2.0] {
        let r0 = reference.state(0.0);
        let h_ref = r0.position + g.a * unit(r0.heading);
        let theta0 = r0.heading + phi0;
        let p0 = h_ref - g.a * unit(theta0);
        let start = Pose::new(p0.x, p0.y, theta0);
        let c = vr / g.a;
        let mut worst: f64 = 0.0;
        let mut worst_h: f64 = 0.0;
        let mut tracker = PointAheadTracker::new(g);
        closed_loop(&mut tracker, &reference, start, to, 8000, |inp, out| {
            let phi = wrap_to_pi(inp.pose.theta - inp.reference.heading);
            let expected = 2.0 * ((phi0 / 2.0).tan() * (-c * inp.t).exp()).atan();
            worst = worst.max((phi - expected).abs());
            worst_h = worst_h.max(out.diagnostics.get("h_error").unwrap());
        });
        eprintln!(
            "pointahead φ0={phi0}: worst heading miss {worst:.2e} rad, worst h̃ {worst_h:.2e}"
        );
        // The sampled loop leaves h̃ at O(vr·|ω|·To²/2)/(k·To) = O(vr·|ω|·To/(2k)),
        // |ω| ≤ vr/a: ≲ 2e-5 m, felt by the heading through k·h̃/a ≲ 1e-4 rad/s.
        assert!(worst_h < 1e-4, "h̃ stays near 0: {worst_h:e}");
        assert!(worst < 1e-3 * phi0.abs(), "φ0 = {phi0}: {worst:e}");
    }
}

/// Above saturation the correction is l·tanh(k·h̃/l), componentwise at most l: the point
/// velocity the command produces, A(θ)·(u, ω) = u·ê(θ) + a·ω·n̂(θ), differs from ḣref by
/// at most l·√2 (so ‖A(θ)(u, ω)‖ − ‖ḣref‖ ≤ l·√2 too). From 36 m off, facing away, the
/// correction starts saturated, and h̃ still converges (each component obeys
/// ė = −l·tanh(k·e/l), globally stable).
#[test]
fn pointahead_saturation_bounds_the_correction() {
    let to = 0.1;
    let g = PointAheadGains::default();
    let reference = circle(Vec2::new(0.0, 0.0), 1.0, 0.3, Direction::Ccw);
    let start = Pose::new(20.0, -30.0, 2.0);
    let mut largest: f64 = 0.0;
    let mut largest_component: f64 = 0.0;
    let mut last_h_error = f64::NAN;
    let mut tracker = PointAheadTracker::new(g);
    closed_loop(&mut tracker, &reference, start, to, 3000, |inp, out| {
        let th = inp.pose.theta;
        let r = inp.reference;
        let h_velocity = out.v * unit(th) + g.a * out.w * unit(th + FRAC_PI_2);
        let h_ref_velocity = r.v * unit(r.heading) + g.a * r.w * unit(r.heading + FRAC_PI_2);
        let correction = h_velocity - h_ref_velocity;
        largest = largest.max(correction.norm());
        largest_component = largest_component.max(correction.abs().max());
        assert!(
            h_velocity.norm() - h_ref_velocity.norm() <= g.l * SQRT_2 * (1.0 + 1e-12),
            "t = {}",
            inp.t
        );
        last_h_error = out.diagnostics.get("h_error").unwrap();
    });
    eprintln!(
        "pointahead saturation: largest correction {largest:.12} (l√2 = {:.12}), component \
         {largest_component:.12}, final h̃ {last_h_error:.2e}",
        g.l * SQRT_2
    );
    // Round-off of A(θ)·A(θ)⁻¹·ν only: 1e-12 relative.
    assert!(
        largest_component <= g.l * (1.0 + 1e-12),
        "{largest_component}"
    );
    assert!(largest <= g.l * SQRT_2 * (1.0 + 1e-12), "{largest}");
    // Saturated in both components at the start: tanh(k·20/l) = tanh(100) = 1.
    assert!(largest > g.l * SQRT_2 * (1.0 - 1e-9), "{largest}");
    // 300 s: the saturated approach takes ≈ 36 m / (l√2 ≈ 0.57 m/s) ≈ 65 s, then e^{−k·t}.
    assert!(last_h_error < 1e-6, "{last_h_error:e}");
}

/// On a circle (ωref = vref/R ≠ 0): a robot on the reference with its heading has h = href
/// and the law gives A(θ)⁻¹·ḣref = (vref, ωref) exactly (ḣref = vref·t̂ + a·ωref·n̂ =
/// A(θref)·(vref, ωref)), so the exact arc step keeps it on the reference: no offset, up to
/// round-off. Kanayama's law likewise gives (vr, ωr) at zero error. And from an offset
/// both settle onto the circle (rates k, vref/a ≥ 1 s⁻¹ and Kx, 3·vref = 0.9 s⁻¹ over
/// 90 s: e^{−80} of the start, round-off).
#[test]
fn pointahead_and_kanayama_stay_on_a_circle() {
    let to = 0.1;
    for (radius, direction) in [(1.0, Direction::Ccw), (2.5, Direction::Cw)] {
        let center = Vec2::new(-0.3, 0.8);
        let reference = circle(center, radius, 0.3, direction);
        let r0 = reference.state(0.0);
        let on = Pose::new(r0.position.x, r0.position.y, r0.heading);
        let p_off = r0.position + 0.1 * (r0.position - center);
        let off = Pose::new(p_off.x, p_off.y, r0.heading - 0.3);
        let make = |kind: &TrackerName| -> Box<dyn Tracker> {
            if *kind == TrackerName::POINTAHEAD {
                Box::new(PointAheadTracker::new(Default::default()))
            } else {
                Box::new(KanayamaTracker::new(Default::default()))
            }
        };
        for kind in [TrackerName::POINTAHEAD, TrackerName::KANAYAMA1990] {
            let mut worst: f64 = 0.0;
            closed_loop(make(&kind).as_mut(), &reference, on, to, 2000, |inp, _| {
                worst = worst.max((inp.pose.position() - inp.reference.position).norm());
            });
            let steps = 900;
            let end = closed_loop(make(&kind).as_mut(), &reference, off, to, steps, |_, _| {});
            let t_end = steps as f64 * to;
            let settled = (end.position() - reference.position(t_end)).norm();
            let heading = wrap_to_pi(end.theta - reference.heading(t_end));
            eprintln!(
                "{kind} circle R={radius}: on it {worst:.2e} m; from 10 cm off {settled:.2e} m, \
                 {heading:.1e} rad"
            );
            // Round-off of ≈1e-16 per step at coordinates of order 1 m in a stable loop.
            assert!(worst < 1e-12 * radius, "{kind} R = {radius}: {worst:e}");
            assert!(settled < 1e-12 * radius, "{kind} R = {radius}: {settled:e}");
            assert!(heading.abs() < 1e-12, "{kind} R = {radius}: {heading:e}");
        }
    }
}

// ---------------------------------------------------------------------------------------
// Pure pursuit (Coulter 1992).

fn pure_pursuit(lookahead: f64) -> PurePursuitGains {
    PurePursuitGains {
        lookahead,
        v_max: 1e3,
        w_max: 1e3,
        ..PurePursuitGains::default()
    }
}

/// Coulter's arc: the circle tangent to the robot's heading through the goal (xg, yg)
/// in the robot's frame has its centre at (0, R) with R² = xg² + (yg − R)², so
/// κ = 1/R = 2·yg/(xg² + yg²). Goal at (0.6, 0.8): d = 1, κ = 1.6 m⁻¹. Driving that arc
/// at v for its length 2·atan2(yg, xg)/κ (the chord–tangent angle is half the arc's)
/// ends on the goal.
#[test]
fn pure_pursuit_arc_through_the_goal_by_hand() {
    let pose = Pose::new(1.0, 2.0, 0.7);
    let goal = pose.transform_point(Vec2::new(0.6, 0.8));
    // The reference's present point is the goal, farther than L = 0.5: it is the goal.
    let reference = line(goal, 1.0, 0.3);
    let mut tracker = PurePursuitTracker::new(pure_pursuit(0.5), reference.clone());
    let out = tracker.step(&input(&reference, 0.0, pose, 0.1)).unwrap();
    assert!((out.aim - goal).norm() < 1e-15, "{:?}", out.aim);
    let kappa = out.diagnostics.get("curvature").unwrap();
    assert!((kappa - 1.6).abs() < 1e-14, "κ = {kappa}");
    assert!((out.w - 1.6 * out.v).abs() < 1e-14);
    // v = vref + ks·(pref − p)·t̂ with t̂ = ê(1.0) and ks = 1: along = cos(1.0 − 0.7 −
    // atan2(0.8, 0.6)) = 0.81 m, v = 1.11 m/s.
    let along = (goal - pose.position()).dot(&unit(1.0));
    assert!(along > 0.5, "{along}");
    assert!((out.v - (0.3 + along)).abs() < 1e-14, "v = {}", out.v);
    let arc = 2.0 * 0.8f64.atan2(0.6) / 1.6;
    let landed = arc_step(pose, out.v, out.w, arc / out.v);
    assert!((landed.position() - goal).norm() < 1e-14, "{landed:?}");
}

/// The goal search: on the line y = 0 (heading 0) with its present point at the origin
/// and the robot at (0, −0.3), the path's first point at L = 0.5 from the robot is
/// (0.4, 0): in the robot's frame (0.4, 0.3), κ = 2·0.3/0.25 = 2.4 m⁻¹.
#[test]
fn pure_pursuit_goal_is_a_lookahead_along_the_path() {
    let reference = line(Vec2::new(0.0, 0.0), 0.0, 0.25);
    let tracker_gains = pure_pursuit(0.5);
    let tracker = PurePursuitTracker::new(tracker_gains, reference.clone());
    let goal = tracker.goal(Vec2::new(0.0, -0.3), 0.0);
    // Bisected to 2⁻⁴⁰ of a 0.05 m march step.
    assert!((goal - Vec2::new(0.4, 0.0)).norm() < 1e-12, "{goal:?}");
    let mut tracker = tracker;
    let out = tracker
        .step(&input(&reference, 0.0, Pose::new(0.0, -0.3, 0.0), 0.1))
        .unwrap();
    assert!((out.diagnostics.get("curvature").unwrap() - 2.4).abs() < 1e-11);
    // On the reference's point: no along-track error, v = vref.
    assert!((out.v - 0.25).abs() < 1e-15);
}

/// The exact ZOH step of pure pursuit linearised on a straight path at v.
///
/// The goal is on the path at L from the robot: in the robot's frame yg = −dy − L·dθ to
/// first order, d = L, so ω = v·κ = −2v·(dy + L·dθ)/L². The speed law v = vr − ks·dx
/// closes the along-track error. Held over To, to first order:
///   dx' = (1 − ks·To)·dx,  dθ' = dθ + To·ω,  dy' = dy + v·(To·dθ + ω·To²/2).
fn pure_pursuit_zoh(g: PurePursuitGains, v: f64, to: f64) -> Matrix3<f64> {
    let l = g.lookahead;
    matrix_of(|[dx, dy, dth]| {
        let w = -2.0 * v * (dy + l * dth) / (l * l);
        [
            (1.0 - g.ks * to) * dx,
            dy + v * (to * dth + w * to * to / 2.0),
            dth + to * w,
        ]
    })
}

/// Continuous: ẏ = v·θ, θ̇ = −2v·(y + L·θ)/L², so s² + (2v/L)·s + 2v²/L² = 0:
/// s = (v/L)·(−1 ± i), damping ζ = −(s₁+s₂)/(2√(s₁s₂)) = 1/√2 whatever L; and the
/// along-track pole −ks.
#[test]
fn pure_pursuit_linearised_poles() {
    let to = 1e-3;
    for lookahead in [0.4, 1.0, 2.5] {
        for v in [0.1, 0.6] {
            let g = pure_pursuit(lookahead);
            let reference = line(Vec2::new(-3.0, 2.0), 2.5, v);
            let make =
                || Box::new(PurePursuitTracker::new(g, reference.clone())) as Box<dyn Tracker>;
            let j = one_step_jacobian(&make, &reference, 1.0, to, 1e-6);
            let zoh = pure_pursuit_zoh(g, v, to);
            let miss = max_abs_diff(&j, &zoh);
            let p = Poles::of(&j, to);
            let sigma = v / lookahead;
            let zeta = -p.sum / (2.0 * p.product.sqrt());
            eprintln!(
                "pure pursuit L={lookahead} v={v}: zoh miss {miss:.1e}, along {:.5} (−{}), \
                 sum {:.5} ({}), product {:.6} ({}), ζ {zeta:.6}, coupling {:.1e}",
                p.along,
                g.ks,
                p.sum,
                -2.0 * sigma,
                p.product,
                2.0 * sigma * sigma,
                p.coupling
            );
            // Central differences at ε = 1e-6; the goal's bisection error (≈ 4e-14 m along
            // the path) enters κ multiplied by κ itself, O(ε): negligible.
            assert!(miss < 1e-8, "J = {j}, ZOH = {zoh}");
            assert!(p.coupling < 1e-8);
            // A complex pair: (s₁ − s₂)² = sum² − 4·product = −4σ² < 0.
            assert!(p.sum * p.sum < 4.0 * p.product, "{p:?}");
            let tol = (g.ks).max(2.0 * sigma) * to;
            assert!(relative(p.along, -g.ks) < tol, "{p:?}");
            assert!(relative(p.sum, -2.0 * sigma) < tol, "{p:?}");
            assert!(
                relative(p.product, 2.0 * sigma * sigma) < 2.0 * tol,
                "{p:?}"
            );
            assert!(relative(zeta, 1.0 / SQRT_2) < 2.0 * tol, "ζ = {zeta}");
        }
    }
}

/// From a lateral offset y0 on the reference's point with its heading: y(0) = y0,
/// ẏ(0) = v·θ(0) = 0, so y(t) = y0·e^{−σt}·(cos σt + sin σt), σ = v/L.
#[test]
fn pure_pursuit_lateral_response() {
    let to = 1e-3;
    let y0 = 1e-4;
    let g = PurePursuitGains::default();
    let v = 0.3;
    let sigma = v / g.lookahead;
    let reference = line(Vec2::new(1.0, 1.0), 0.3, v);
    let start = pose_at_error(&reference, 0.0, [0.0, y0, 0.0]);
    let steps = (10.0 / sigma / to) as usize;
    let mut worst: f64 = 0.0;
    let mut undershoot: f64 = 0.0;
    let mut tracker = PurePursuitTracker::new(g, reference.clone());
    closed_loop(&mut tracker, &reference, start, to, steps, |inp, _| {
        let y = error_of(&reference, inp.t, inp.pose)[1];
        let st = sigma * inp.t;
        worst = worst.max((y - y0 * (-st).exp() * (st.cos() + st.sin())).abs());
        undershoot = undershoot.min(y);
    });
    eprintln!(
        "pure pursuit response: worst {:.2e}·y0, undershoot {:.4}·y0 (−e^−π = {:.4})",
        worst / y0,
        undershoot / y0,
        -(-PI).exp()
    );
    // ZOH delay To/2 against max|ẏ| = σ·y0·√2·e^{−π/4}: |Δy| ≲ 2e-4·y0; nonlinearity of
    // the goal's geometry O(y0/L) = 2.5e-4.
    assert!(worst < 2e-3 * y0, "worst {worst:e}");
    // The one undershoot of ζ = 1/√2, at σt = π: −e^{−π}·y0.
    assert!(
        (undershoot / y0 + (-PI).exp()).abs() < 2e-3,
        "{undershoot:e}"
    );
}

/// On a circle of radius R > L the arc through a goal on the circle, tangent to the
/// robot's heading, is the circle: started on the circle at the reference's point with
/// its heading, v = vref, κ = 1/R and the exact arc step keeps the robot on it.
#[test]
fn pure_pursuit_stays_on_a_circle() {
    let to = 0.1;
    let g = PurePursuitGains::default();
    for (radius, direction) in [(1.0, Direction::Ccw), (2.5, Direction::Cw)] {
        let center = Vec2::new(0.5, -0.7);
        let reference = circle(center, radius, 0.3, direction);
        let r0 = reference.state(0.0);
        let start = Pose::new(r0.position.x, r0.position.y, r0.heading);
        let mut radial: f64 = 0.0;
        let mut behind: f64 = 0.0;
        let mut kappa_miss: f64 = 0.0;
        let mut tracker = PurePursuitTracker::new(g, reference.clone());
        closed_loop(&mut tracker, &reference, start, to, 2000, |inp, out| {
            radial = radial.max(((inp.pose.position() - center).norm() - radius).abs());
            behind = behind.max((inp.pose.position() - inp.reference.position).norm());
            let kappa = out.diagnostics.get("curvature").unwrap();
            kappa_miss = kappa_miss.max((kappa.abs() - 1.0 / radius).abs() * radius);
        });
        eprintln!(
            "pure pursuit circle R={radius}: radial {radial:.2e} m, from reference {behind:.2e} \
             m, κ·R − 1 {kappa_miss:.2e}"
        );
        // Round-off of ≈1e-16 per step at coordinates of order 1 m, over 2000 steps of a
        // stable loop: far below 1e-12·R.
        assert!(radial < 1e-12 * radius, "R = {radius}: {radial:e}");
        assert!(behind < 1e-12 * radius, "R = {radius}: {behind:e}");
        assert!(kappa_miss < 1e-12, "R = {radius}: {kappa_miss:e}");
    }
}

/// No steady-state offset on a circle: the on-circle motion above is also where the loop
/// settles from an offset (a straight-path pole pair at (v/L)·(−1 ± i), σ = 0.75 s⁻¹; 150 s
/// are 110 time constants).
#[test]
fn pure_pursuit_settles_onto_a_circle() {
    let to = 0.1;
    let g = PurePursuitGains::default();
    let center = Vec2::new(0.0, 0.0);
    let reference = circle(center, 1.0, 0.3, Direction::Ccw);
    let r0 = reference.state(0.0);
    // 10 cm outside the circle, 0.2 rad off its tangent, 5 cm behind the reference point.
    let p0 = r0.position + 0.1 * (r0.position - center) - 0.05 * unit(r0.heading);
    let start = Pose::new(p0.x, p0.y, r0.heading + 0.2);
    let steps = 1500;
    let mut tracker = PurePursuitTracker::new(g, reference.clone());
    let end = closed_loop(&mut tracker, &reference, start, to, steps, |_, _| {});
    let radial = ((end.position() - center).norm() - 1.0).abs();
    let from_reference = (end.position() - reference.position(steps as f64 * to)).norm();
    eprintln!("pure pursuit settles: radial {radial:.2e}, from reference {from_reference:.2e}");
    // e^{−0.75·150} ≈ 1e-49 of the start, i.e. round-off.
    assert!(radial < 1e-12, "{radial:e}");
    assert!(from_reference < 1e-12, "{from_reference:e}");
}

// ---------------------------------------------------------------------------------------
// The final approach at a stopped reference (control::finish).

/// A tracker of the built-in registry with its default settings (the paper's gains at
/// 0.9), for `reference`, as a world would build it.
fn build(kind: &TrackerName, reference: &Reference) -> Box<dyn Tracker> {
    let registry = tracksim::registry::Registry::builtin();
    let entry = registry.find_tracker(kind).unwrap();
    let robot = tracksim::robot::RobotSpec::pioneer_2dx();
    let context = TrackerContext {
        world: "test",
        reference,
        paper_gains: LicGains {
            kx: 0.9,
            ky: 0.9,
            ktheta: 0.9,
        },
        to: 0.1,
        seed: 0,
        pose_source: tracksim::control::PoseSource::Odometry,
        robot: &robot,
        laser: None,
        base_dir: std::path::Path::new("."),
        stop: None,
    };
    let settings = entry
        .default_settings()
        .unwrap_or_else(|| toml::Value::Table(Default::default()));
    entry.build(&context, &settings).unwrap()
}

/// The speeds each baseline may command while the reference is stopped and the robot
/// faces its end point (|bearing error| ≤ π/2):
/// - pure pursuit: v = ks·d·cos(bearing error) ∈ [0, APPROACH_SPEED_M_S] (its module doc);
/// - Kanayama: v = (vref* + Kx·d)·cos θe ≥ 0, bounded only by v_max (vref* is capped at
///   APPROACH_SPEED_M_S, Kx·xe is not);
/// - point ahead: u = ν·ê(θ), |u| ≤ ‖ν‖ = ‖l·tanh(k·h̃/l)‖ ≤ l·√2 with ḣref = 0, and it may
///   be negative: h̃·ê = d·cos be − a·(1 − cos be) < 0 with the goal near the side.
fn approach_speeds(kind: &TrackerName) -> (f64, f64) {
    if *kind == TrackerName::PURE_PURSUIT {
        (0.0, finish::APPROACH_SPEED_M_S)
    } else if *kind == TrackerName::POINTAHEAD {
        let l = PointAheadGains::default().l;
        (-l * SQRT_2, l * SQRT_2)
    } else if *kind == TrackerName::KANAYAMA1990 {
        (0.0, KanayamaGains::default().v_max)
    } else {
        unreachable!("not a baseline: {kind}")
    }
}

/// How a run to a stopped reference went.
#[derive(Debug)]
struct Approach {
    /// The first sampling instant within ε of the end point.
    arrival: Option<f64>,
    end: Pose,
    /// |heading turned| summed until arrival, rad.
    turned: f64,
    /// The range of v commanded while driving (beyond ε, goal not behind), if it drove.
    speeds: Option<(f64, f64)>,
}

/// Runs a baseline at To = 0.1 s (the worlds' To) for `steps` steps, checking at every
/// step finish.rs's rules once the reference has stopped:
/// - within ε: turn in place (v = 0) and report `finishing`; beyond ε never `finishing`;
/// - beyond ε with the end point behind (|bearing error| > π/2): turn in place;
/// - otherwise drive within the tracker's own speed range ([`approach_speeds`]).
fn approach(kind: &TrackerName, reference: &Reference, start: Pose, steps: usize) -> Approach {
    let to = 0.1;
    let mut tracker = build(kind, reference);
    let mut arrival = None;
    let mut turned = 0.0;
    let mut speeds: Option<(f64, f64)> = None;
    let (slowest, fastest) = approach_speeds(kind);
    let end = closed_loop(tracker.as_mut(), reference, start, to, steps, |inp, out| {
        assert!(out.v.is_finite() && out.w.is_finite());
        let stopped = inp.reference.v == 0.0;
        let Some(fh) = inp.final_heading.filter(|_| stopped) else {
            assert!(!out.finishing);
            return;
        };
        let to_goal = inp.reference.position - inp.pose.position();
        let d = to_goal.norm();
        let at = |what: &str| format!("{kind} {what} at t = {:.1}, d = {d:e}", inp.t);
        if d <= fh.epsilon {
            arrival.get_or_insert(inp.t);
            assert_eq!(out.v, 0.0, "{}", at("drives within ε"));
            assert!(out.finishing, "{}", at("not finishing within ε"));
        } else {
            turned += (out.w * to).abs();
            assert!(!out.finishing, "{}", at("finishing beyond ε"));
            let bearing_error = wrap_to_pi(to_goal.y.atan2(to_goal.x) - inp.pose.theta);
            if bearing_error.abs() > FRAC_PI_2 {
                assert_eq!(out.v, 0.0, "{}", at("drives with the goal behind"));
            } else {
                let (lo, hi) = speeds.unwrap_or((out.v, out.v));
                speeds = Some((lo.min(out.v), hi.max(out.v)));
                // 1e-12: round-off of the laws' products.
                let ok = slowest - 1e-12 <= out.v && out.v <= fastest + 1e-12;
                assert!(ok, "{}: v = {}", at("out of its speed range"), out.v);
            }
        }
    });
    Approach {
        arrival,
        end,
        turned,
        speeds,
    }
}

/// The pose target every final-approach test drives to: ε = 1 cm, θf = 2.5 rad.
fn pose_target() -> Reference {
    Reference {
        path: Path::PoseTarget {
            target: Vec2::new(1.0, 2.0),
            theta_f: 2.5,
            epsilon: 0.01,
        },
        freeze_at: None,
        stop_epsilon: DEFAULT_STOP_EPSILON,
    }
}

/// A start `distance` from the target with the target at `bearing_error` off the heading
/// `theta`.
fn start_seeing_target(distance: f64, bearing_error: f64, theta: f64) -> Pose {
    let p = Vec2::new(1.0, 2.0) - distance * unit(theta + bearing_error);
    Pose::new(p.x, p.y, theta)
}

/// Starts from the goal ahead, to the side, behind (155°, 137.5°), and on it facing wrong.
/// (Not a whole multiple of 10° behind: see `pure_pursuit_finishes_from_exactly_behind`.)
fn starts() -> [(&'static str, Pose); 6] {
    [
        ("ahead", start_seeing_target(2.0, 0.0, 0.3)),
        ("ahead-left", start_seeing_target(1.5, 0.6, -0.2)),
        ("side", start_seeing_target(1.5, 1.4, 0.0)),
        ("behind", start_seeing_target(1.5, 155f64.to_radians(), 0.4)),
        ("diagonal behind", start_seeing_target(1.6, -2.4, -0.5)),
        ("on it", Pose::new(1.0, 2.0, -1.0)),
    ]
}

/// Asserts one run to the pose target: within ε by 30 s, and turned to θf.
///
/// Bound, from finish.rs's laws: at most 2 m at ≥ 0.3 m/s (each law's speed until it
/// slows) is ≤ 7 s; each law slows
/// near the goal exponentially at its gain (Kx = 2, k = 2, ks = 1 s⁻¹), which from
/// 0.3 m/s down to ε adds ln(0.3/(gain·ε))/gain ≤ 3.4 s; a half-turn in place at
/// TURN_GAIN = 2 s⁻¹ (or pointahead's l/a = 1.3 rad/s) takes ≈ 3 s. Asserted: 30 s.
fn assert_finishes(kind: TrackerName, name: &str, start: Pose) {
    let reference = pose_target();
    let Path::PoseTarget {
        target, theta_f, ..
    } = reference.path
    else {
        unreachable!()
    };
    // 60 s: at least 30 s of turning in place after an arrival by 30 s.
    let run = approach(&kind, &reference, start, 600);
    let miss = (run.end.position() - target).norm();
    let heading = wrap_to_pi(run.end.theta - theta_f);
    eprintln!(
        "{kind} from {name}: arrival {:?} s, turned {:.1} rad on the way, v range {:.3?}, \
         final {miss:.2e} m, heading {heading:.1e} rad",
        run.arrival, run.turned, run.speeds
    );
    let arrival = run.arrival.unwrap_or(f64::INFINITY);
    assert!(arrival <= 30.0, "{kind} from {name}: {run:?}");
    assert!(miss <= 0.01, "{kind} from {name}: {miss} m");
    // The turn in place leaves 1 − TURN_GAIN·To = 0.8 of the heading error per step once
    // unclipped: 300 steps after arrival leave far below 1e-9 rad.
    assert!(heading.abs() < 1e-9, "{kind} from {name}: {heading} rad");
}

/// The point-ahead law and pure pursuit reach a pose target from every side and turn to
/// θf in place.
#[test]
fn pointahead_and_pure_pursuit_finish_at_a_pose_target() {
    for kind in [TrackerName::POINTAHEAD, TrackerName::PURE_PURSUIT] {
        for (name, start) in starts() {
            assert_finishes(kind.clone(), name, start);
        }
    }
    // The point-ahead law also from exactly behind (see the pure pursuit case below).
    assert_finishes(
        TrackerName::POINTAHEAD,
        "exactly behind",
        start_seeing_target(1.5, PI, 0.4),
    );
}

/// Kanayama's approach with the goal ahead (straight, and 0.6 rad off at 1.5 m: turned
/// to face it while still farther than 2/Kθ, see below), and on it facing wrong.
#[test]
fn kanayama_finishes_from_ahead() {
    for (name, start) in &starts()[..2] {
        assert_finishes(TrackerName::KANAYAMA1990, name, *start);
    }
    assert_finishes(
        TrackerName::KANAYAMA1990,
        "on it",
        Pose::new(1.0, 2.0, -1.0),
    );
}

/// Kanayama's final approach from the side and from behind: the virtual reference's turn
/// rate must be fed forward (control/kanayama.rs, stopped branch). Without it the robot
/// orbited the goal for ≈ 2 min (≈ 28 rad of turning) before coming within ε = 1 cm:
///
/// The virtual reference sits on the goal facing it from the robot, so its heading is the
/// bearing b, which turns at ḃ = v·sin(be)/d as the robot moves. Given ωref = 0, with xe = d·cos be, ye = d·sin be, θe = be the bearing error obeys
/// ḃe = ḃ − ω = sin be·((vref* + Kx·d)·cos be/d − vref*·(Ky·d + Kθ)); with the defaults
/// and vref* = min(Kx·d, 0.3 m/s), be = 0 is unstable for d < 0.37 m. Below 0.15 m
/// (vref* = Kx·d) ḃe = Kx·sin be·(2·cos be − d·(Ky·d + Kθ)): be settles near ±90°
/// (cos be* = d·(Ky·d + Kθ)/2 ≈ 3d) and ḋ = −2Kx·d·cos² be* ≈ −36·d³, so d ∝ 1/√(72t),
/// arrival ≈ 1/(72·ε²) s: measured 127 s at ε = 1 cm and 1512 s at 3 mm (predicted 139,
/// 1540). Feeding the bearing's rate forward as ωref = v·sin(be)/d leaves
/// ḃe = −vref*·(Ky·d + Kθ)·sin be, stable, and arrival in 2–4 s from the same starts
/// (measured).
#[test]
fn kanayama_finishes_from_the_side_and_from_behind() {
    for (name, start) in &starts()[2..5] {
        assert_finishes(TrackerName::KANAYAMA1990, name, *start);
    }
}

/// Pure pursuit from exactly behind: the turn in place must hand over short of ±90°
/// (`finish::TURN_FIRST_RAD`). When it stopped at the first step with |bearing error| ≤
/// π/2 and handed over to pure pursuit, whose
/// v = ks·d·cos(be) and ω = κ·v both vanish at be = ±π/2: an unstable equilibrium, left
/// only at the rate ks (ḃe = −ks·sin be·cos be), so in ln(1/|π/2 − |be||)/ks. The turn is
/// clipped at w_max·To = 10° per step, so from any bearing error a whole multiple of 10°
/// beyond 90° it lands on π/2 to round-off, with v ≈ 1e-15 and ω ≈ 0: from 180° (9
/// steps) it arrives after 44.7 s, or never (600 s tried) when the same start's position
/// is rounded the other way, the motion then below an ulp of the pose; from 160° after
/// 44.8 s; with the goal at exactly 90° from the start, 0.05 m away, after 41 s. A generic
/// start from behind (155°) arrives in 10.8 s.
#[test]
fn pure_pursuit_finishes_from_exactly_behind() {
    assert_finishes(
        TrackerName::PURE_PURSUIT,
        "exactly behind",
        start_seeing_target(1.5, PI, 0.4),
    );
    // The same start, its position computed as target + 1.5·ê(0.4): stuck for ever.
    let p = Vec2::new(1.0, 2.0) + 1.5 * unit(0.4);
    assert_finishes(
        TrackerName::PURE_PURSUIT,
        "exactly behind, rounded the other way",
        Pose::new(p.x, p.y, 0.4),
    );
    assert_finishes(
        TrackerName::PURE_PURSUIT,
        "160° behind",
        start_seeing_target(1.5, 160f64.to_radians(), 0.4),
    );
    assert_finishes(
        TrackerName::PURE_PURSUIT,
        "exactly to the side, near",
        start_seeing_target(0.05, FRAC_PI_2, 0.0),
    );
}

/// A line that ends is a stopped reference too: started behind and beside the line, a
/// baseline ends on its end point facing along it (θf = the line's heading, ε =
/// DEFAULT_STOP_EPSILON), within 60 s of a 5 s line.
fn assert_finishes_at_line_end(kind: TrackerName) {
    let end_point = Vec2::new(1.2, 0.9);
    let reference = Reference {
        path: Path::Line {
            a: Vec2::new(0.0, 0.0),
            b: end_point,
            vref: 0.3,
        },
        freeze_at: None,
        stop_epsilon: DEFAULT_STOP_EPSILON,
    };
    let run = approach(&kind, &reference, Pose::new(-0.4, 0.3, 1.0), 600);
    let miss = (run.end.position() - end_point).norm();
    let heading_miss = wrap_to_pi(run.end.theta - 0.9f64.atan2(1.2));
    eprintln!(
        "{kind} line end: arrival {:?} s, {miss:.2e} m, {heading_miss:.1e} rad",
        run.arrival
    );
    assert!(run.arrival.is_some_and(|t| t <= 35.0), "{kind}: {run:?}");
    assert!(miss <= DEFAULT_STOP_EPSILON, "{kind}: {miss} m");
    assert!(heading_miss.abs() < 1e-9, "{kind}: {heading_miss} rad");
}

#[test]
fn pointahead_and_pure_pursuit_finish_at_the_end_of_a_line() {
    assert_finishes_at_line_end(TrackerName::POINTAHEAD);
    assert_finishes_at_line_end(TrackerName::PURE_PURSUIT);
}

/// As `kanayama_finishes_from_the_side_and_from_behind`, at a line's end: the line stops
/// with the robot 2.5 cm off its end and the end point just behind its side; without the
/// bearing's rate fed forward, after turning once to bring it to 83° it orbited (1.3 cm
/// away after 55 s).
#[test]
fn kanayama_finishes_at_the_end_of_a_line() {
    assert_finishes_at_line_end(TrackerName::KANAYAMA1990);
}

// ---------------------------------------------------------------------------------------
// The registry.

/// Every registered tracker's name reads back through FromStr and serde, an unknown one
/// is refused with the list, and every one builds a tracker that signs its diagnostics
/// with its name; a whole output survives JSON.
#[test]
fn registry_round_trips_and_builds_each_kind() {
    let reference = circle(Vec2::new(0.0, 0.0), 1.0, 0.3, Direction::Ccw);
    let registry = tracksim::registry::Registry::builtin();
    let mut names = Vec::new();
    for kind in registry.tracker_names() {
        let name = kind.to_string();
        assert_eq!(name, kind.as_str());
        assert_eq!(name.parse::<TrackerName>(), Ok(kind.clone()));
        let json = serde_json::to_string(&kind).unwrap();
        assert_eq!(json, format!("\"{name}\""));
        assert_eq!(serde_json::from_str::<TrackerName>(&json).unwrap(), kind);

        let mut tracker = build(&kind, &reference);
        let r0 = reference.state(0.0);
        let pose = Pose::new(r0.position.x - 0.1, r0.position.y + 0.05, r0.heading + 0.1);
        let out = tracker.step(&input(&reference, 0.0, pose, 0.1)).unwrap();
        assert_eq!(out.diagnostics.tracker, kind);
        assert!(!out.diagnostics.values.is_empty(), "{kind} logs nothing");
        assert!(out.v.is_finite() && out.w.is_finite());
        // Through a string: a serde_json::Value would sort the diagnostics' keys.
        let text = serde_json::to_string(&out).unwrap();
        let value: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(value["tracker"], serde_json::json!(name));
        assert!(value[kind.as_str()].is_object(), "{value}");
        let back: TrackerOutput = serde_json::from_str(&text).unwrap();
        assert_eq!(back, out);
        names.push(name);
    }
    let mut unique = names.clone();
    unique.sort();
    unique.dedup();
    assert_eq!(unique.len(), names.len(), "names are distinct: {names:?}");
    let err = registry
        .find_tracker(&"kanayama".parse().unwrap())
        .unwrap_err()
        .to_string();
    for name in &names {
        assert!(err.contains(name.as_str()), "{err}");
    }
    assert!(serde_json::from_str::<TrackerName>("\"a b\"").is_err());
}
