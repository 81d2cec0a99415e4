//! The paper's controller against hand-computed cases, the paper's own quotient forms,
//! its stated limits, and property tests over random poses and references.

use proptest::prelude::*;
use std::f64::consts::{FRAC_PI_2, PI};
use tracksim::control::{
    LicGains, LinearInterpolationTracker, Tracker, TrackerInput, TrackerName, TrackerOutput,
};
use tracksim::pose::arc_step;
use tracksim::pose::{Pose, Vec2};
use tracksim::reference::{FinalHeading, RefState};

/// The paper's gains with the sample time they run at.
#[derive(Debug, Clone, Copy)]
struct G {
    kx: f64,
    ky: f64,
    ktheta: f64,
    to: f64,
}

fn gains(k: f64, to: f64) -> G {
    G {
        kx: k,
        ky: k,
        ktheta: k,
        to,
    }
}

/// The tracker's input, with the reference moving from `ref_now` towards `ref_next` (the
/// paper's controller reads only the two positions).
fn input(pose: Pose, ref_now: Vec2, ref_next: Vec2) -> TrackerInput<'static> {
    TrackerInput {
        step: 0,
        tick: 0,
        scan: None,
        t: 0.0,
        pose,
        reference: RefState {
            position: ref_now,
            heading: 0.0,
            v: 0.0,
            w: 0.0,
            accel: 0.0,
            alpha: 0.0,
        },
        ref_next,
        final_heading: None,
        to: f64::NAN,
    }
}

/// What the paper's step gives, read from the output and its diagnostics.
#[derive(Debug, Clone, Copy)]
struct Out {
    v: f64,
    w: f64,
    xd: f64,
    yd: f64,
    theta_ez: f64,
    theta_d: f64,
    final_heading_active: bool,
}

impl From<TrackerOutput> for Out {
    fn from(o: TrackerOutput) -> Self {
        assert_eq!(o.diagnostics.tracker, TrackerName::SCAGLIA2010);
        let d = |n: &str| {
            o.diagnostics
                .get(n)
                .expect("the paper's quantities are logged")
        };
        assert_eq!(
            (d("xd"), d("yd")),
            (o.aim.x, o.aim.y),
            "the aim is (xd, yd)"
        );
        Out {
            v: o.v,
            w: o.w,
            xd: d("xd"),
            yd: d("yd"),
            theta_ez: d("theta_ez"),
            theta_d: d("theta_d"),
            final_heading_active: o.finishing,
        }
    }
}

/// The paper's tracker at the gains' To.
struct Lic {
    tracker: LinearInterpolationTracker,
    to: f64,
}

impl Lic {
    fn new(g: G) -> Self {
        Self {
            tracker: LinearInterpolationTracker::new(LicGains {
                kx: g.kx,
                ky: g.ky,
                ktheta: g.ktheta,
            }),
            to: g.to,
        }
    }

    fn step(&mut self, input: &TrackerInput) -> Out {
        self.tracker
            .step(&TrackerInput {
                to: self.to,
                ..*input
            })
            .unwrap()
            .into()
    }
}

/// PAPER.md steps 1–4 written literally, quotients and all (valid away from the
/// singular points).
fn paper_step(g: G, theta_ez_prev: f64, inp: &TrackerInput) -> (f64, f64, f64) {
    let (x, y, th) = (inp.pose.x, inp.pose.y, inp.pose.theta);
    let xd = inp.ref_next.x - g.kx * (inp.reference.position.x - x);
    let yd = inp.ref_next.y - g.ky * (inp.reference.position.y - y);
    let (dx, dy) = (xd - x, yd - y);
    let w_over_v = 2.0 * (dy * th.cos() - dx * th.sin()) / (dx * dx + dy * dy);
    let raw = (w_over_v * dx + th.sin()).atan2(-w_over_v * dy + th.cos());
    let mut theta_ez = raw;
    while theta_ez - th > PI {
        theta_ez -= 2.0 * PI;
    }
    while theta_ez - th <= -PI {
        theta_ez += 2.0 * PI;
    }
    let theta_d = theta_ez - g.ktheta * (theta_ez_prev - th);
    let w = (theta_d - th) / g.to;
    let a = theta_ez.sin() - th.sin();
    let b = th.cos() - theta_ez.cos();
    let v = (theta_ez - th) / (a * a + b * b) * (a * dx / g.to + b * dy / g.to);
    (v, w, theta_ez)
}

#[test]
fn quarter_turn_by_hand() {
    // From (0, 0) heading 0 to xd = (0.1, 0.1): W/V = 2(0.1)/0.02 = 10,
    // θez = atan2(10·0.1, −10·0.1 + 1) = π/2, W = (π/2)/0.1, a = b = 1,
    // V = (π/2)/2 · (0.1 + 0.1)/0.1 = π/2 (a quarter circle of radius 0.1 m in 0.1 s).
    let mut t = Lic::new(gains(0.5, 0.1));
    let out = t.step(&input(
        Pose::new(0.0, 0.0, 0.0),
        Vec2::new(0.0, 0.0),
        Vec2::new(0.1, 0.1),
    ));
    assert!((out.xd - 0.1).abs() < 1e-15 && (out.yd - 0.1).abs() < 1e-15);
    assert!((out.theta_ez - FRAC_PI_2).abs() < 1e-15);
    assert!((out.w - FRAC_PI_2 / 0.1).abs() < 1e-12);
    assert!((out.v - FRAC_PI_2).abs() < 1e-12);
}

#[test]
fn gains_shape_the_desired_point_by_hand() {
    // xd = xref[n+1] − kx(xref[n] − x) = 1.2 − 0.3·(1.0 − 0.4) = 1.02,
    // yd = 0.5 − 0.6·(0.45 − 0.2) = 0.35.
    let g = G {
        kx: 0.3,
        ky: 0.6,
        ktheta: 0.5,
        to: 0.1,
    };
    let mut t = Lic::new(g);
    let out = t.step(&input(
        Pose::new(0.4, 0.2, 0.1),
        Vec2::new(1.0, 0.45),
        Vec2::new(1.2, 0.5),
    ));
    assert!((out.xd - 1.02).abs() < 1e-15);
    assert!((out.yd - 0.35).abs() < 1e-15);
}

#[test]
fn matches_the_papers_quotient_form_over_two_steps() {
    let g = G {
        kx: 0.4,
        ky: 0.7,
        ktheta: 0.3,
        to: 0.05,
    };
    let mut t = Lic::new(g);
    let first = input(
        Pose::new(0.1, -0.3, 0.4),
        Vec2::new(0.5, 0.2),
        Vec2::new(0.52, 0.25),
    );
    let out1 = t.step(&first);
    let (v1, w1, ez1) = paper_step(g, first.pose.theta, &first);
    assert!(
        (out1.v - v1).abs() < 1e-12 * v1.abs().max(1.0),
        "{} vs {v1}",
        out1.v
    );
    assert!((out1.w - w1).abs() < 1e-12 * w1.abs().max(1.0));
    assert!((out1.theta_ez - ez1).abs() < 1e-14);
    // The second step uses θez[n] from the first: the kθ term is live.
    let second = input(
        Pose::new(0.15, -0.28, 0.9),
        Vec2::new(0.52, 0.25),
        Vec2::new(0.55, 0.3),
    );
    let out2 = t.step(&second);
    let (v2, w2, _) = paper_step(g, ez1, &second);
    assert!((out2.v - v2).abs() < 1e-12 * v2.abs().max(1.0));
    assert!((out2.w - w2).abs() < 1e-12 * w2.abs().max(1.0));
}

#[test]
fn straight_ahead_takes_the_papers_limit() {
    // θez → θ: V → (Δx cos θ + Δy sin θ)/To and W = 0.
    let th = 0.3f64;
    let pose = Pose::new(1.0, 2.0, th);
    let ahead = pose.position() + 0.05 * Vec2::new(th.cos(), th.sin());
    let mut t = Lic::new(gains(0.5, 0.1));
    let out = t.step(&input(pose, pose.position(), ahead));
    assert!((out.theta_ez - th).abs() < 1e-12);
    assert!(out.w.abs() < 1e-10);
    assert!((out.v - 0.5).abs() < 1e-12);
}

#[test]
fn straight_behind_reverses() {
    let th = -1.2f64;
    let pose = Pose::new(0.0, 0.0, th);
    let behind = -0.02 * Vec2::new(th.cos(), th.sin());
    let mut t = Lic::new(gains(0.5, 0.1));
    let out = t.step(&input(pose, pose.position(), behind));
    assert!((out.theta_ez - th).abs() < 1e-12, "θez = {}", out.theta_ez);
    assert!((out.v + 0.2).abs() < 1e-12);
}

#[test]
fn zero_displacement_gives_rest() {
    // Δx = Δy = 0: θez = θ, V = 0.
    let pose = Pose::new(3.0, -4.0, 2.0);
    let mut t = Lic::new(gains(0.5, 0.1));
    let out = t.step(&input(pose, pose.position(), pose.position()));
    assert_eq!(out.theta_ez, 2.0);
    assert_eq!(out.v, 0.0);
    assert_eq!(out.w, 0.0);
}

#[test]
fn final_heading_replaces_theta_ez_near_the_target() {
    // Step 5: e = 4 mm, and V would be about 2 mm per step: 6 mm ≤ ε = 10 mm.
    let target = Vec2::new(1.8, 2.5);
    let pose = Pose::new(1.8 - 0.004, 2.5, 0.0);
    let theta_f = 170f64.to_radians();
    let mut t = Lic::new(gains(0.5, 0.1));
    let out = t.step(&TrackerInput {
        final_heading: Some(FinalHeading {
            theta_f,
            epsilon: 0.01,
        }),
        ..input(pose, target, target)
    });
    assert!(out.final_heading_active);
    assert!((out.theta_ez - theta_f).abs() < 1e-12);
    // Far away the ordinary θez is kept.
    let far = Pose::new(0.0, 0.0, 0.0);
    let out = Lic::new(gains(0.5, 0.1)).step(&TrackerInput {
        final_heading: Some(FinalHeading {
            theta_f,
            epsilon: 0.01,
        }),
        ..input(far, target, target)
    });
    assert!(!out.final_heading_active);
}

/// A displacement of a chosen scale: zero, sub-nanometre, ordinary or huge, in a
/// random direction or exactly behind the robot.
fn offset(theta: f64, largest: f64) -> impl Strategy<Value = Vec2> {
    let scale = prop_oneof![
        Just(0.0),
        Just(1e-12),
        Just(1e-6),
        0.001f64..10.0,
        Just(largest),
    ];
    let direction = prop_oneof![
        (-PI..PI).boxed(),
        Just(theta + PI).boxed(),
        Just(theta).boxed(),
        Just(theta + FRAC_PI_2).boxed(),
    ];
    (scale, direction).prop_map(|(s, a)| s * Vec2::new(a.cos(), a.sin()))
}

/// Pose, ref[n], ref[n+1] (offsets up to `largest` metres), gain, kθ, To, step 5 on.
fn case(largest: f64) -> impl Strategy<Value = (Pose, Vec2, Vec2, f64, f64, f64, bool)> {
    (-1e3f64..1e3, -1e3f64..1e3, -20.0f64..20.0)
        .prop_flat_map(move |(x, y, th)| {
            (
                Just(Pose::new(x, y, th)),
                offset(th, largest),
                offset(th, largest),
                0.01f64..0.99,
                0.01f64..0.99,
                0.01f64..1.0,
                any::<bool>(),
            )
        })
        .prop_map(|(p, a, b, k, kth, to, fh)| {
            (p, p.position() + a, p.position() + b, k, kth, to, fh)
        })
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 2000,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn every_output_is_finite((pose, ref_now, ref_next, k, kth, to, fh) in case(1e6)) {
        let g = G { kx: k, ky: 1.0 - k, ktheta: kth, to };
        let mut t = Lic::new(g);
        let final_heading = fh.then_some(FinalHeading { theta_f: 2.9, epsilon: 0.01 });
        let inp = TrackerInput { final_heading, ..input(pose, ref_now, ref_next) };
        // Twice: the second step has a θez[n] of its own (and θez = θ when Δ = 0).
        for _ in 0..2 {
            let out = t.step(&inp);
            for v in [out.v, out.w, out.xd, out.yd, out.theta_ez, out.theta_d] {
                prop_assert!(v.is_finite(), "{out:?}");
            }
            prop_assert!((out.theta_ez - pose.theta).abs() <= PI + 1e-9);
        }
    }

    #[test]
    fn one_step_lands_on_the_desired_point(
        (pose, ref_now, ref_next, k, _kth, to, _fh) in case(100.0),
    ) {
        // θez[n] = θ[n] (a fresh tracker): the kθ term is zero, so θd = θez and the
        // exact arc must end on (xd, yd).
        let g = G { kx: k, ky: k, ktheta: 0.5, to };
        let out = Lic::new(g).step(&input(pose, ref_now, ref_next));
        let landed = arc_step(pose, out.v, out.w, to);
        let miss = (landed.position() - Vec2::new(out.xd, out.yd)).norm();
        prop_assert!(miss < 1e-9, "missed by {miss} m: {out:?}");
        prop_assert!((landed.theta - out.theta_ez).abs() < 1e-9);
    }

    #[test]
    fn straight_ahead_lands_on_the_desired_point(
        x in -10.0f64..10.0, y in -10.0f64..10.0, th in -7.0f64..7.0,
        dist in prop_oneof![Just(1e-12), -5.0f64..5.0], to in 0.01f64..1.0,
    ) {
        // θ[n] = θez[n+1]: the target lies on the robot's heading line.
        let pose = Pose::new(x, y, th);
        let target = pose.position() + dist * Vec2::new(th.cos(), th.sin());
        let out = Lic::new(gains(0.5, to))
            .step(&input(pose, pose.position(), target));
        let landed = arc_step(pose, out.v, out.w, to);
        prop_assert!((landed.position() - Vec2::new(out.xd, out.yd)).norm() < 1e-9);
    }
}
