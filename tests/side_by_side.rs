//! Every tracker on the same robots: the paper's circle on the ideal and the physics
//! plant, and the lab run through the door, as the issue that added the baselines asks.

use rayon::prelude::*;
use tracksim::control::TrackerName;
use tracksim::report::Status;
use tracksim::run::run;
use tracksim::world::{self, Overrides, PlantName};

fn circle(tracker: &TrackerName, plant: &PlantName, vref: f64) -> Option<f64> {
    let world = world::load("circle")
        .unwrap()
        .with_overrides(&Overrides {
            tracker: Some(tracker.clone()),
            plant: Some(plant.clone()),
            vref: Some(vref),
            to: Some(0.1),
            ..Overrides::default()
        })
        .unwrap();
    run(&world).unwrap().report.metrics.max_error_m
}

#[test]
fn every_tracker_holds_the_circle_on_both_plants_at_every_vref() {
    // Table 1's speeds; "holds" is a settled max error under 0.1 m (the paper's robot
    // stays under 54 mm; a tracker that loses the circle is off by metres).
    let cases: Vec<(TrackerName, PlantName, f64)> = tracksim::registry::Registry::builtin()
        .tracker_names()
        .into_iter()
        .flat_map(|t| {
            [PlantName::KINEMATIC, PlantName::PHYSICS]
                .into_iter()
                .flat_map(move |p| {
                    let t = t.clone();
                    (1..=8).map(move |k| (t.clone(), p.clone(), 0.1 * f64::from(k)))
                })
        })
        .collect();
    let lost: Vec<String> = cases
        .par_iter()
        .filter_map(|(t, p, v)| match circle(t, p, *v) {
            Some(e) if e < 0.1 => None,
            other => Some(format!("{t} on {p} at {v:.1} m/s: {other:?}")),
        })
        .collect();
    assert!(lost.is_empty(), "lost the circle: {lost:#?}");
}

#[test]
fn the_baselines_track_the_ideal_circle_to_round_off_once_settled() {
    // On the ideal unicycle the circle is an equilibrium of every law (each has the
    // reference's own velocity as feedforward), so the settled error is what the approach
    // from the centre left; at 0.5 m/s that is gone within the settle window.
    for t in tracksim::registry::Registry::builtin().tracker_names() {
        let e = circle(&t, &PlantName::KINEMATIC, 0.5).unwrap();
        assert!(e < 1e-4, "{t}: {e} m");
    }
}

#[test]
fn every_tracker_passes_the_lab_on_the_physics_robot() {
    let cases: Vec<(TrackerName, u64)> = tracksim::registry::Registry::builtin()
        .tracker_names()
        .into_iter()
        .flat_map(|t| (0..4).map(move |s| (t.clone(), s)))
        .collect();
    let failed: Vec<String> = cases
        .par_iter()
        .filter_map(|(tracker, seed)| {
            let world = world::load("lab")
                .unwrap()
                .with_overrides(&Overrides {
                    tracker: Some(tracker.clone()),
                    plant: Some(PlantName::PHYSICS),
                    seed: Some(*seed),
                    ..Overrides::default()
                })
                .unwrap();
            let report = run(&world).unwrap().report;
            (report.status != Status::Pass)
                .then(|| format!("{tracker} seed {seed}: {:?}", report.failure_reasons))
        })
        .collect();
    assert!(failed.is_empty(), "{failed:#?}");
}

#[test]
fn the_tracker_is_named_in_the_report_and_the_log() {
    let world = world::load("circle")
        .unwrap()
        .with_overrides(&Overrides {
            tracker: Some(TrackerName::PURE_PURSUIT),
            ..Overrides::default()
        })
        .unwrap();
    let outcome = run(&world).unwrap();
    assert_eq!(outcome.report.tracker, TrackerName::PURE_PURSUIT);
    let sample = serde_json::to_value(&outcome.trace.samples[10]).unwrap();
    assert_eq!(sample["tracker"], "pure_pursuit");
    let curvature = &sample["pure_pursuit"]["curvature"];
    assert!(curvature.is_number(), "{sample:#}");
    // Read back from the bytes a log holds, diagnostics in the tracker's own order.
    let text = serde_json::to_string(&outcome.trace.samples[10]).unwrap();
    let back: tracksim::sim::Sample = serde_json::from_str(&text).unwrap();
    assert_eq!(back, outcome.trace.samples[10]);
}
