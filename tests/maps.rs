//! map_server maps: read into rectangles that the laser sees and the robot hits as it does
//! wall segments.

use std::path::{Path, PathBuf};
use tracksim::pose::Pose;
use tracksim::report::Status;
use tracksim::sensors::laser::Laser;
use tracksim::world::{self, occupancy};

/// A fresh directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tracksim-maps-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A 5 m × 5 m map at 5 cm (100 × 100 px) centred on the origin, occupied where `wall`
/// says, written as map.pgm and map.yaml in `dir`.
fn write_map(dir: &Path, wall: impl Fn(u32, u32) -> bool) {
    write_map_at(dir, "[-2.5, -2.5, 0.0]", wall);
}

/// The same with its lower-left corner at `origin` ("[x, y, yaw]").
fn write_map_at(dir: &Path, origin: &str, wall: impl Fn(u32, u32) -> bool) {
    let (w, h) = (100u32, 100u32);
    let mut pgm = format!("P5\n{w} {h}\n255\n").into_bytes();
    for row in 0..h {
        for col in 0..w {
            pgm.push(if wall(col, row) { 0 } else { 254 });
        }
    }
    std::fs::write(dir.join("map.pgm"), pgm).unwrap();
    std::fs::write(
        dir.join("map.yaml"),
        format!(
            "image: map.pgm\nresolution: 0.05\norigin: {origin}\nnegate: 0\n\
             occupied_thresh: 0.65\nfree_thresh: 0.196\n"
        ),
    )
    .unwrap();
}

/// A world in `dir` on `plant`: the line from (-1.5, 0) to (2.3, 0) at 0.3 m/s, with
/// `extra` (a [map] or [[walls]]) and a noiseless laser.
fn world_in(dir: &Path, plant: &str, extra: &str) -> world::World {
    let text = format!(
        "duration = 20.0\n[start]\nx = -1.5\ny = 0.0\ntheta = 0.0\n\
         [reference.line]\na = [-1.5, 0.0]\nb = [2.3, 0.0]\nvref = 0.3\n\
         [tracker]\nkx = 0.9\nky = 0.9\nktheta = 0.9\nto = 0.1\n\
         [plant]\nkind = \"{plant}\"\n[laser]\nnoise_m = 0.0\n\
         [criteria]\ngoal_tolerance_m = 0.1\nmax_collisions = 0\n{extra}"
    );
    world::parse_in("map_test", "map_test.toml", &text, dir).unwrap()
}

/// Columns 80–89: x from 1.5 m to 2.0 m, the whole height.
fn slab(col: u32, _row: u32) -> bool {
    (80..90).contains(&col)
}

#[test]
fn a_map_walls_scan_matches_the_analytic_ranges_within_a_millimetre() {
    let dir = scratch("scan");
    write_map(&dir, slab);
    let world = world_in(&dir, "kinematic", "[map]\nyaml = \"map.yaml\"\n");
    let scene = tracksim::sim::build_scene(&world);
    let spec = world.laser().unwrap();
    let base = Pose::new(0.0, 0.3, 0.2);
    let scan = Laser::new(*spec, 0).scan(scene.as_ref(), base, 0.0);
    let laser = spec.laser_pose(base);
    let mut checked = 0;
    for (i, &range) in scan.ranges.iter().enumerate() {
        let a = laser.theta + scan.angle_min + i as f64 * scan.angle_increment;
        if a.cos() < 0.2 {
            continue;
        }
        // The slab's face x = 1.5 m, reached at y within the map's ±2.5 m.
        let d = (1.5 - laser.x) / a.cos();
        let y = laser.y + d * a.sin();
        if y.abs() > 2.4 {
            continue;
        }
        assert!((range - d).abs() < 1e-3, "beam {i}: {range} vs {d}");
        checked += 1;
    }
    assert!(checked > 100, "{checked} beams checked");
}

#[test]
fn a_map_turned_by_its_origin_yaw_is_scanned_where_it_turned_to() {
    // Turned a quarter turn about its lower-left corner, put at (2.5, -2.5): the map's x
    // runs along the world's y, so the slab (map x 4.0–4.5 m) lies across the world at
    // y = 1.5–2.0 m, for x from -2.5 to 2.5 m.
    let dir = scratch("yaw");
    write_map_at(&dir, "[2.5, -2.5, 1.5707963267948966]", slab);
    let world = world_in(&dir, "kinematic", "[map]\nyaml = \"map.yaml\"\n");
    let scene = tracksim::sim::build_scene(&world);
    let spec = world.laser().unwrap();
    let base = Pose::new(0.3, 0.5, std::f64::consts::FRAC_PI_2 + 0.2);
    let scan = Laser::new(*spec, 0).scan(scene.as_ref(), base, 0.0);
    let laser = spec.laser_pose(base);
    let mut checked = 0;
    for (i, &range) in scan.ranges.iter().enumerate() {
        let a = laser.theta + scan.angle_min + i as f64 * scan.angle_increment;
        if a.sin() < 0.2 {
            continue;
        }
        // The slab's face y = 1.5 m, reached at x within the map's ±2.5 m.
        let d = (1.5 - laser.y) / a.sin();
        let x = laser.x + d * a.cos();
        if x.abs() > 2.4 || d > spec.range_m {
            continue;
        }
        assert!((range - d).abs() < 1e-3, "beam {i}: {range} vs {d}");
        checked += 1;
    }
    assert!(checked > 100, "{checked} beams checked");
}

#[test]
fn the_top_row_of_the_image_is_the_top_of_the_map() {
    let dir = scratch("rows");
    // Occupied: image rows 0–9, the top 0.5 m of the map (y from 2.0 m to 2.5 m).
    write_map(&dir, |_, row| row < 10);
    let world = world_in(&dir, "kinematic", "[map]\nyaml = \"map.yaml\"\n");
    let scene = tracksim::sim::build_scene(&world);
    let spec = world.laser().unwrap();
    let look = |theta: f64| {
        let base = Pose::new(0.0, 0.0, theta);
        let scan = Laser::new(*spec, 0).scan(scene.as_ref(), base, 0.0);
        (spec.laser_pose(base), scan.ranges[scan.ranges.len() / 2])
    };
    // Straight up: the wall's lower face at y = 2.0 m.
    let (laser, up) = look(std::f64::consts::FRAC_PI_2);
    assert!((up - (2.0 - laser.y)).abs() < 1e-3, "{up}");
    // Straight down: nothing.
    let (_, down) = look(-std::f64::consts::FRAC_PI_2);
    assert_eq!(down, spec.range_m);
}

#[test]
fn the_physics_robot_hits_a_map_wall_as_it_hits_a_wall_segment() {
    let dir = scratch("hit");
    write_map(&dir, slab);
    let map =
        tracksim::run::run(&world_in(&dir, "physics", "[map]\nyaml = \"map.yaml\"\n")).unwrap();
    let segment = tracksim::run::run(&world_in(
        &dir,
        "physics",
        "[[walls]]\nfrom = [1.75, -2.5]\nto = [1.75, 2.5]\nthickness = 0.5\n",
    ))
    .unwrap();
    for (what, o) in [("map", &map), ("segment", &segment)] {
        assert!(o.report.collisions >= 1, "{what}: no collision");
        assert_eq!(o.report.status, Status::Fail, "{what}");
    }
    assert!(map.report.collision_log[0].with.starts_with("map["));
    // Stopped by the same face: where the robot ends agrees to a few millimetres.
    let end = |o: &tracksim::run::RunOutcome| o.trace.samples.last().unwrap().pose_in_world;
    let (a, b) = (end(&map), end(&segment));
    assert!((a.x - b.x).abs() < 5e-3, "{a:?} vs {b:?}");
    assert!(a.x < 1.5, "it stays in front of the face: {a:?}");
}

#[test]
fn the_physics_robot_drives_freely_through_free_cells() {
    let dir = scratch("gap");
    // The slab with a 1.2 m gap (rows 38–61, y from −0.60 m to 0.60 m) round the line.
    write_map(&dir, |c, r| slab(c, r) && !(38..62).contains(&r));
    let o = tracksim::run::run(&world_in(&dir, "physics", "[map]\nyaml = \"map.yaml\"\n")).unwrap();
    assert_eq!(o.report.collisions, 0);
    assert_eq!(
        o.report.status,
        Status::Pass,
        "{:?}",
        o.report.failure_reasons
    );
}

#[test]
fn the_shipped_lab_map_loads_merged_and_the_lab_passes_on_it() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/maps/lab.yaml");
    let map = occupancy::load(&path).unwrap();
    assert_eq!((map.width, map.height), (240, 260));
    // Thousands of occupied pixels, a few dozen rectangles.
    assert!(map.occupied > 2000, "{}", map.occupied);
    assert!(map.rects.len() < 100, "{} rectangles", map.rects.len());
    let world_file = path.with_file_name("lab_map.toml");
    for plant in ["kinematic", "physics"] {
        let world = world::load(world_file.to_str().unwrap())
            .unwrap()
            .with_overrides(&world::Overrides {
                plant: Some(plant.parse().unwrap()),
                ..world::Overrides::default()
            })
            .unwrap();
        let report = tracksim::run::run(&world).unwrap().report;
        assert_eq!(
            report.status,
            Status::Pass,
            "{plant}: {:?}",
            report.failure_reasons
        );
    }
}

#[test]
fn a_bad_map_is_named_by_its_file_and_field() {
    let dir = scratch("bad");
    write_map(&dir, slab);
    let yaml = dir.join("map.yaml");
    let good = std::fs::read_to_string(&yaml).unwrap();
    std::fs::write(&yaml, good.replace("resolution: 0.05", "resolution: -1")).unwrap();
    let text = "duration = 5.0\n[start]\nx = 0.0\ny = 0.0\ntheta = 0.0\n\
                [reference.line]\na = [0.0, 0.0]\nb = [1.0, 0.0]\nvref = 0.3\n\
                [tracker]\nkx = 0.9\nky = 0.9\nktheta = 0.9\nto = 0.1\n\
                [map]\nyaml = \"map.yaml\"\n";
    let err = world::parse_in("w", "w.toml", text, &dir)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("w.toml:16:8: map.yaml:") && err.contains("resolution: must be > 0"),
        "{err}"
    );
    std::fs::write(&yaml, good.replace("map.pgm", "missing.pgm")).unwrap();
    let err = world::parse_in("w", "w.toml", text, &dir)
        .unwrap_err()
        .to_string();
    assert!(err.contains("missing.pgm"), "{err}");
}
