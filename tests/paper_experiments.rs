//! The paper's experiments 1 and 2 on the exact kinematic plant.

use tracksim::metrics::sign_changes;
use tracksim::run::run;
use tracksim::world::{self, Overrides, PlantName};

fn circle(vref: f64, to: f64) -> tracksim::run::RunOutcome {
    circle_with_position_gain(vref, to, None)
}

/// The circle world, optionally with kx = ky = `gain` in place of the world's.
fn circle_with_position_gain(vref: f64, to: f64, gain: Option<f64>) -> tracksim::run::RunOutcome {
    let mut text = world::builtin_text("circle").unwrap().to_string();
    if let Some(k) = gain {
        text = text
            .replace("kx = 0.9", &format!("kx = {k}"))
            .replace("ky = 0.9", &format!("ky = {k}"));
    }
    let world = world::parse("circle", "<test>", &text)
        .unwrap()
        .with_overrides(&Overrides {
            vref: Some(vref),
            to: Some(to),
            plant: Some(PlantName::KINEMATIC),
            ..Overrides::default()
        })
        .unwrap();
    run(&world).unwrap()
}

/// The inter-sample error is set by the heading mode the approach leaves behind (the
/// controller's −1 root, see `control/lic.rs`), so it depends on the position gains:
/// with kx = ky = 0.5 it has the size of Table 2; with the world's 0.9 (chosen for the
/// dynamic robot) it is about nine times that. The sample-instant error is round-off
/// either way.
#[test]
fn circle_errors_are_round_off_at_samples_and_table_2_between_them() {
    let radius = 1.0;
    for to in [0.1, 0.05] {
        for i in 1..=8 {
            let vref = 0.1 * i as f64;
            for gain in [None, Some(0.5)] {
                let at_samples = circle_with_position_gain(vref, to, gain)
                    .report
                    .metrics
                    .max_error_m;
                let at_samples = at_samples.expect("settled");
                assert!(
                    at_samples < 1e-9,
                    "Vref {vref}, To {to}, kx {gain:?}: sample error {at_samples} m is not round-off"
                );
            }
            let out = circle_with_position_gain(vref, to, Some(0.5));
            let r = &out.report;
            let chord_vs_arc = (vref * to).powi(2) / (4.0 * radius);
            let between = r
                .metrics
                .inter_sample_max_error_m
                .expect("settled intervals");
            let ratio = between / chord_vs_arc;
            assert!(
                (0.5..=2.0).contains(&ratio),
                "Vref {vref}, To {to}: inter-sample {between} m is {ratio}x (VTo)^2/4R"
            );
        }
    }
}

#[test]
fn frozen_reference_brings_the_robot_to_rest_on_it() {
    for vref in [0.1, 0.4, 0.8] {
        let out = circle(vref, 0.1);
        let freeze = out
            .report
            .metrics
            .freeze
            .as_ref()
            .expect("the circle world freezes");
        assert!(freeze.final_error_m < 1e-3, "{vref}: {freeze:?}");
        assert!(
            freeze.final_speed_m_per_s < 1e-6,
            "{vref}: still moving: {freeze:?}"
        );
        let after: Vec<f64> = out
            .trace
            .samples
            .iter()
            .filter(|s| s.t >= freeze.at_s)
            .map(|s| s.out.v)
            .collect();
        assert!(after.len() > 10);
        assert!(
            sign_changes(after.iter().copied()) <= 1,
            "V oscillates: {after:?}"
        );
        // At rest means at rest: the last commands are zero, turning included.
        let last = out.trace.samples.last().unwrap();
        assert!(
            last.out.w.abs() < 1e-6,
            "still turning at {} rad/s",
            last.out.w
        );
    }
}

#[test]
fn positioning_reaches_the_point_then_the_heading() {
    let out = run(&world::load("positioning").unwrap()).unwrap();
    let last = out.trace.samples.last().unwrap();
    let error = (last.pose.position() - nalgebra::Vector2::new(1.8, 2.5)).norm();
    assert!(error <= 0.010, "final position error {error} m");
    let heading = tracksim::pose::wrap_to_pi(last.pose.theta - 170f64.to_radians());
    assert!(
        heading.abs() <= 0.5f64.to_radians(),
        "heading off by {heading} rad"
    );
    assert!(out.trace.samples.iter().any(|s| s.out.finishing));
    assert_eq!(out.report.status, tracksim::report::Status::Pass);
}

#[test]
fn same_world_and_seed_give_the_same_report() {
    let a = circle(0.37, 0.1).report;
    let mut b = circle(0.37, 0.1).report;
    b.wall_time_s = a.wall_time_s;
    assert_eq!(
        serde_json::to_string(&a).unwrap(),
        serde_json::to_string(&b).unwrap()
    );
}
