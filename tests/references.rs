//! References beyond the paper's: waypoint polylines, tracked by the ideal unicycle to
//! round-off at every sample.

use tracksim::world::{self, Overrides, PlantName};

/// The largest error at the samples of a run, from its first on, m.
fn worst_sample_error(outcome: &tracksim::run::RunOutcome) -> f64 {
    outcome
        .trace
        .samples
        .iter()
        .map(|s| s.error_m)
        .fold(0.0, f64::max)
}

/// `world` on the ideal unicycle.
fn on_kinematic(world: world::World) -> world::World {
    world
        .with_overrides(&Overrides {
            plant: Some(PlantName::KINEMATIC),
            ..Overrides::default()
        })
        .unwrap()
}

#[test]
fn the_exact_plant_tracks_a_waypoint_polyline_to_round_off() {
    let world = on_kinematic(world::load("waypoints").unwrap());
    let outcome = tracksim::run::run(&world).unwrap();
    let e = outcome.report.metrics.max_error_m.unwrap();
    // The paper's step reaches ref[n+1] exactly on the unicycle, corners or not.
    assert!(e < 1e-6, "{e} m");
    // Every sample, corners included, from the first on: no settling needed.
    let worst = worst_sample_error(&outcome);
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
    for plant in [PlantName::PHYSICS, PlantName::IDENTIFIED] {
        let world = world::load("waypoints")
            .unwrap()
            .with_overrides(&Overrides {
                plant: Some(plant.clone()),
                ..Overrides::default()
            })
            .unwrap();
        let report = tracksim::run::run(&world).unwrap().report;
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
        "points = [[0.0, 0.0], [0.0, 0.0005],",
    );
    let err = world::parse("w", "w.toml", &bad).unwrap_err().to_string();
    assert!(
        err.contains("reference.waypoints.points[1]")
            && err.contains("within 0.001 m of the point before it"),
        "{err}"
    );
    let one = base.replace(
        "points = [[0.0, 0.0], [2.0, 0.0], [3.0, 1.0], [3.0, 2.5], [1.5, 3.5]]",
        "points = [[0.0, 0.0]]",
    );
    let err = world::parse("w", "w.toml", &one).unwrap_err().to_string();
    assert!(err.contains("at least two points"), "{err}");
}

fn figure_eight() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples/csv_reference/figure_eight.toml")
}

#[test]
fn the_exact_plant_tracks_csv_samples_to_round_off() {
    let world = on_kinematic(world::load(figure_eight().to_str().unwrap()).unwrap());
    let outcome = tracksim::run::run(&world).unwrap();
    let worst = worst_sample_error(&outcome);
    assert!(worst < 1e-6, "{worst} m");
    // The CSV's last row, (1.5·sin 2π, 0.75·sin 4π) to its 6 decimals, is where it ends.
    let last = outcome.trace.samples.last().unwrap().pose_in_world;
    assert!(last.x.abs() < 1e-6 && last.y.abs() < 1e-6, "{last:?}");
}

#[test]
fn a_csv_reference_is_kept_in_the_resolved_world_so_a_log_needs_no_file() {
    let world = world::load(figure_eight().to_str().unwrap()).unwrap();
    let resolved = world.to_toml();
    assert!(resolved.contains("samples"), "the rows are inline");
    // Parsed where the CSV is not: the rows come from the text, not the file.
    let again = world::parse_in(
        "figure_eight",
        "<resolved>",
        &resolved,
        std::path::Path::new("/nonexistent"),
    )
    .unwrap();
    assert_eq!(again.reference(), world.reference());
}

#[test]
fn a_bad_csv_row_is_named_by_file_line_column_and_field() {
    let dir = std::env::temp_dir().join(format!("tracksim-csv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let toml = |csv: &str| {
        std::fs::write(dir.join("r.csv"), csv).unwrap();
        let text = "duration = 5.0\n[start]\nx = 0.0\ny = 0.0\ntheta = 0.0\n\
                    [reference.csv]\nfile = \"r.csv\"\n\
                    [tracker]\nkx = 0.9\nky = 0.9\nktheta = 0.9\nto = 0.1\n";
        world::parse_in("w", "w.toml", text, &dir).map(|_| ())
    };
    let err = toml("t,x,y\n0.0,0.0,0.0\n0.1, 0.2 ,zero\n")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("r.csv:3:11: y: must be a finite number, got `zero`"),
        "{err}"
    );
    let err = toml("0.0,0.0,0.0\n0.0,1.0,0.0\n").unwrap_err().to_string();
    assert!(err.contains(":2:1: t: times must increase"), "{err}");
    let err = toml("0.0,0.0\n").unwrap_err().to_string();
    assert!(err.contains(":1:1: t, x, y: a row is t, x, y"), "{err}");
    let err = toml("t,x,y\n0.0,0.0,0.0\n").unwrap_err().to_string();
    assert!(err.contains("at least two rows"), "{err}");
    assert!(toml("# a comment\nt,x,y\n\n0.0,0.0,0.0\n1.0,1.0,0.0\n").is_ok());
    let _ = std::fs::remove_dir_all(&dir);
}
