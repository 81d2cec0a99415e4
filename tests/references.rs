//! References beyond the paper's: waypoint polylines, tracked by the ideal unicycle to
//! round-off at every sample.

use tracksim::world::{self, Overrides, PlantKind};

#[test]
fn the_exact_plant_tracks_a_waypoint_polyline_to_round_off() {
    let world = world::load("waypoints").unwrap();
    assert_eq!(world.plant, PlantKind::Kinematic);
    let outcome = tracksim::run::run(&world);
    let e = outcome.report.metrics.max_error_m.unwrap();
    // The paper's step reaches ref[n+1] exactly on the unicycle, corners or not.
    assert!(e < 1e-6, "{e} m");
    // Every sample, corners included, from the first on: no settling needed.
    let worst = outcome
        .trace
        .samples
        .iter()
        .map(|s| s.error_m)
        .fold(0.0, f64::max);
    assert!(worst < 1e-6, "{worst} m");
    // And it ends on the last waypoint.
    let last = outcome.trace.samples.last().unwrap().pose_in_world;
    assert!(
        (last.x - 1.5).abs() < 1e-6 && (last.y - 3.5).abs() < 1e-6,
        "{last:?}"
    );
}

#[test]
fn the_physics_robot_passes_the_waypoint_tour_within_its_criteria() {
    for plant in [PlantKind::Physics, PlantKind::Identified] {
        let world = world::load("waypoints")
            .unwrap()
            .with_overrides(&Overrides {
                plant: Some(plant),
                ..Overrides::default()
            })
            .unwrap();
        let report = tracksim::run::run(&world).report;
        assert_eq!(
            report.status,
            tracksim::report::Status::Pass,
            "{plant}: {:?}",
            report.failure_reasons
        );
    }
}

#[test]
fn a_waypoint_list_must_have_two_distinct_points_in_a_row() {
    let base = world::builtin_text("waypoints").unwrap();
    let bad = base.replace(
        "points = [[0.0, 0.0], [2.0, 0.0],",
        "points = [[0.0, 0.0], [0.0, 0.0],",
    );
    let err = world::parse("w", "w.toml", &bad).unwrap_err().to_string();
    assert!(
        err.contains("reference.waypoints.points[1]") && err.contains("repeats the point"),
        "{err}"
    );
    let one = base.replace(
        "points = [[0.0, 0.0], [2.0, 0.0], [3.0, 1.0], [3.0, 2.5], [1.5, 3.5]]",
        "points = [[0.0, 0.0]]",
    );
    let err = world::parse("w", "w.toml", &one).unwrap_err().to_string();
    assert!(err.contains("at least two points"), "{err}");
}
