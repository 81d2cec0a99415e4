//! The laser against known geometry, and the paper's navigation experiment.

use tracksim::pose::Pose;
use tracksim::report::Status;
use tracksim::run::run;
use tracksim::sensors::laser::{Laser, LaserSpec};
use tracksim::world::{self, Overrides, World};

/// A robot at the origin facing +x, with one long wall across its way at x = `d` + the
/// laser's mount offset, so that the laser is `d` from the wall.
fn wall_world(d: f64) -> World {
    let mount = LaserSpec::default().mount[0];
    let x = mount + d + 0.05; // the wall is 0.1 m thick: its face is at x − 0.05
    let text = format!(
        "duration = 1.0\n[start]\nx = 0.0\ny = 0.0\ntheta = 0.0\n\
         [reference.pose]\nx = 0.0\ny = 0.0\ntheta_f = 0.0\nepsilon = 0.01\n\
         [tracker]\nkx = 0.9\nky = 0.9\nktheta = 0.9\nto = 0.1\n[laser]\n\
         [[walls]]\nfrom = [{x}, -100.0]\nto = [{x}, 100.0]\n"
    );
    world::parse("wall", "<test>", &text).unwrap()
}

#[test]
fn each_beam_reads_the_distance_to_a_wall_over_cos_alpha() {
    let d = 2.0;
    let world = wall_world(d);
    let scene = tracksim::sim::build_scene(&world);
    for noise in [0.0, 0.005] {
        let spec = LaserSpec {
            noise_m: noise,
            ..LaserSpec::default()
        };
        let scan = Laser::new(spec, 7).scan(scene.as_ref(), world.start(), 0.0);
        assert_eq!(scan.ranges.len(), 181);
        let mut hits = 0;
        for (i, &r) in scan.ranges.iter().enumerate() {
            let alpha = scan.angle_min + i as f64 * scan.angle_increment;
            let expected = d / alpha.cos();
            if alpha.cos() > 0.0 && expected < spec.range_m - 5.0 * noise - 1e-3 {
                // Within five standard deviations of the noise, plus 1 mm (f32 geometry).
                assert!(
                    (r - expected).abs() <= 5.0 * noise + 1e-3,
                    "beam {i} ({alpha} rad): {r} vs {expected}"
                );
                hits += 1;
            } else if expected > spec.range_m + 1e-3 || alpha.cos() <= 0.0 {
                assert_eq!(r, spec.range_m, "beam {i} past the range reads the maximum");
            }
        }
        // |α| < acos(2/8) ≈ 75.5°: about 151 beams see the wall.
        assert!(hits >= 149, "{hits} beams hit");
    }
}

#[test]
fn the_robot_never_sees_itself() {
    // No walls at all: every beam starts inside the chassis and must pass out of it.
    let text = format!(
        "{}\n[laser]\n[[boxes]]\ncenter = [50.0, 50.0]\nsize = [1.0, 1.0]\n",
        world::builtin_text("positioning").unwrap()
    );
    let world = world::parse("empty", "<test>", &text).unwrap();
    let scene = tracksim::sim::build_scene(&world);
    assert!(scene.is_some());
    let scan = Laser::new(LaserSpec::default(), 1).scan(scene.as_ref(), world.start(), 0.0);
    assert!(scan.ranges.iter().all(|&r| r == 8.0), "{:?}", scan.ranges);
}

#[test]
fn same_seed_same_scans_other_seed_other_scans() {
    let world = wall_world(3.0);
    let scene = tracksim::sim::build_scene(&world);
    let scan =
        |seed| Laser::new(LaserSpec::default(), seed).scan(scene.as_ref(), world.start(), 0.0);
    assert_eq!(scan(5).ranges, scan(5).ranges);
    assert_ne!(scan(5).ranges, scan(6).ranges);
}

/// The built-in `name` on `plant`.
fn world_on(name: &str, plant: &str) -> World {
    world::load(name)
        .unwrap()
        .with_overrides(&Overrides {
            plant: Some(plant.parse().unwrap()),
            ..Overrides::default()
        })
        .unwrap()
}

/// The built-in `name` run on `plant`.
fn run_on(name: &str, plant: &str) -> tracksim::run::RunOutcome {
    run(&world_on(name, plant)).unwrap()
}

fn lab(plant: &str) -> tracksim::run::RunOutcome {
    run_on("lab", plant)
}

#[test]
fn the_lab_passes_on_every_plant() {
    for plant in ["kinematic", "physics", "identified"] {
        let r = lab(plant).report;
        assert_eq!(r.status, Status::Pass, "{plant}: {:?}", r.failure_reasons);
        assert_eq!(r.reached_goal, Some(true));
        assert_eq!(r.collisions, 0);
        assert!(r.metrics.min_clearance_m.unwrap() >= 0.05);
        assert!(
            r.metrics.detour_length_m > 0.5,
            "{plant}: the obstacles force detours"
        );
        assert!(r.map_cells > 500);
    }
}

#[test]
fn the_corridor_doorway_is_passed_on_every_plant() {
    for plant in ["kinematic", "physics", "identified"] {
        let r = run_on("corridor", plant).report;
        assert_eq!(r.status, Status::Pass, "{plant}: {:?}", r.failure_reasons);
    }
}

#[test]
fn speed_drops_near_each_obstacle_then_rises_above_vref_to_catch_up() {
    let vref = 0.37;
    for plant in ["kinematic", "physics"] {
        let out = lab(plant);
        let samples = &out.trace.samples;
        // Episodes where the avoider was engaged, with the samples after each.
        let mut episodes = Vec::new();
        let mut start = None;
        for (i, s) in samples.iter().enumerate() {
            let active = s.avoidance.is_some_and(|a| a.activation > 0.3);
            match (active, start) {
                (true, None) => start = Some(i),
                (false, Some(b)) => {
                    episodes.push((b, i));
                    start = None;
                }
                _ => {}
            }
        }
        assert!(episodes.len() >= 2, "{plant}: {episodes:?}");
        for &(b, e) in &episodes {
            // Near the obstacle the robot goes slower than the tracker asks (which, when
            // it is catching up, can be more than Vref)…
            let slowest = samples[b..e]
                .iter()
                .map(|s| s.v_out / s.out.v.abs().max(vref))
                .fold(f64::INFINITY, f64::min);
            assert!(slowest < 0.8, "{plant}: no slowdown in {b}..{e}");
        }
        // …and after each detour that left it behind the reference, it drives faster
        // than Vref until it is back on it (error under 5 cm).
        let mut caught_up = 0;
        let line_end = out.report.metrics.tracking_end_s.unwrap();
        for &(_, e) in &episodes {
            // Once the reference has stopped at its end there is nothing to catch up with.
            if samples[e].error_m < 0.1 || samples[e].t >= line_end {
                continue;
            }
            let back = samples[e..]
                .iter()
                .position(|s| s.error_m < 0.05)
                .map(|k| e + k);
            let back =
                back.unwrap_or_else(|| panic!("{plant}: never back on the reference after {e}"));
            let fastest = samples[e..=back]
                .iter()
                .map(|s| s.v_out)
                .fold(0.0, f64::max);
            assert!(
                fastest > 1.2 * vref,
                "{plant}: catch-up after {e} at {fastest} m/s"
            );
            caught_up += 1;
        }
        assert!(caught_up >= 1, "{plant}: no detour left the robot behind");
    }
}

#[test]
fn an_unreachable_goal_fails_with_its_reason() {
    for plant in ["kinematic", "physics"] {
        let r = run_on("closed_room", plant).report;
        assert_eq!(r.status, Status::Fail);
        assert_eq!(r.reached_goal, Some(false));
        assert!(
            r.failure_reasons.iter().any(|m| m.contains("not reached")),
            "{:?}",
            r.failure_reasons
        );
        assert_eq!(
            r.collisions, 0,
            "{plant}: it fails by not arriving, not by crashing"
        );
    }
}

#[test]
fn laser_pose_adds_the_mount() {
    let spec = LaserSpec::default();
    let p = spec.laser_pose(Pose::new(1.0, 2.0, std::f64::consts::FRAC_PI_2));
    assert!((p.x - 1.0).abs() < 1e-12 && (p.y - (2.0 + spec.mount[0])).abs() < 1e-12);
}

/// The lab on the physics plant with `brake_m_s2` = `brake`.
fn lab_physics_braking(brake: f64) -> tracksim::report::RunReport {
    let world = world_on("lab", "physics")
        .edited(|file| file.avoid.as_mut().unwrap().brake_m_s2 = brake)
        .unwrap();
    run(&world).unwrap().report
}

/// After the detour the robot catches up at 1.2 m/s; the firmware slows at 0.3 m/s², so a
/// robot asked to stop as the tracker asks runs more than a metre past its goal and back
/// (its path grows by 2–3 m). With the braking cap it stops there, and its path is as
/// long as the ideal robot's.
#[test]
fn the_dynamic_robot_brakes_in_time_to_stop_at_its_goal() {
    let ideal = lab("kinematic").report.metrics.detour_length_m;
    let braking = lab_physics_braking(0.25);
    assert!(
        braking.metrics.detour_length_m < ideal + 0.3,
        "{} vs {ideal}",
        braking.metrics.detour_length_m
    );
    assert!(braking.metrics.goal_distance_m.unwrap() < 0.1);
    let overshooting = lab_physics_braking(0.0).metrics.detour_length_m;
    assert!(overshooting > ideal + 1.5, "{overshooting} vs {ideal}");
}

/// The navigation worlds pass on both dynamic plants for every seed tried. The seed moves
/// the laser noise on both, and the link's jitter on the identified plant (the physics
/// plant's 5 ms servo cycle takes every command at the same cycle, jitter or not).
#[test]
fn lab_and_corridor_pass_on_the_dynamic_plants_for_seeds_0_to_15() {
    for plant in ["physics", "identified"] {
        for name in ["lab", "corridor"] {
            for seed in 0..16 {
                let world = world_on(name, plant)
                    .with_overrides(&Overrides {
                        seed: Some(seed),
                        ..Overrides::default()
                    })
                    .unwrap();
                let r = run(&world).unwrap().report;
                assert_eq!(
                    r.status,
                    Status::Pass,
                    "{plant} {name} seed {seed}: {:?}",
                    r.failure_reasons
                );
            }
        }
    }
}
