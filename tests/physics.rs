//! The dynamic Pioneer: velocity-loop step responses, the ideal limit, walls, determinism.

use tracksim::plant::{PhysicsPlant, Plant};
use tracksim::robot::DynamicsSpec;
use tracksim::run::run;
use tracksim::world::{self, Overrides, World};

/// The built-in `name` world on the physics plant, with `edit` applied to its text.
fn physics_world(name: &str, edit: impl Fn(String) -> String) -> World {
    let text = edit(world::builtin_text(name).unwrap().to_string());
    world::parse(name, "<test>", &text)
        .unwrap()
        .with_overrides(&Overrides {
            plant: Some("physics".into()),
            ..Overrides::default()
        })
        .unwrap()
}

/// What a step response showed.
#[derive(Debug)]
struct Step {
    /// Mean acceleration between 10 % and 90 % of the command.
    accel: f64,
    /// Time from 10 % to 90 %, s.
    rise_time: f64,
    /// Mean over the last second.
    steady: f64,
}

/// Commands (v, w) from rest for `seconds` and measures the forward (`rotation` false)
/// or turning response.
fn step_response(v: f64, w: f64, rotation: bool, seconds: f64) -> Step {
    let world = physics_world("circle", |t| t);
    let mut plant = PhysicsPlant::new(&world);
    plant.command(v, w);
    let target = if rotation { w } else { v };
    let ticks = (seconds / world.dt).round() as usize;
    let mut series = Vec::with_capacity(ticks);
    for _ in 0..ticks {
        plant.step(world.dt);
        let (fwd, yaw) = plant.velocity_in_base();
        series.push(if rotation { yaw } else { fwd });
    }
    let crossing = |frac: f64| {
        series
            .iter()
            .position(|&x| x >= frac * target)
            .expect("reaches") as f64
            * world.dt
    };
    let (t10, t90) = (crossing(0.1), crossing(0.9));
    let last_second = &series[ticks - (1.0 / world.dt) as usize..];
    Step {
        accel: 0.8 * target / (t90 - t10),
        rise_time: t90 - t10,
        steady: last_second.iter().sum::<f64>() / last_second.len() as f64,
    }
}

#[test]
fn translation_step_ramps_at_trans_acc_and_settles_on_the_command() {
    let spec = DynamicsSpec::pioneer_2dx();
    let s = step_response(0.5, 0.0, false, 5.0);
    eprintln!(
        "0 → 0.5 m/s: rise time (10–90 %) {:.3} s, {s:?}",
        s.rise_time
    );
    assert!((s.accel / spec.trans_acc_m_s2 - 1.0).abs() < 0.05, "{s:?}");
    assert!((s.steady / 0.5 - 1.0).abs() < 0.01, "{s:?}");
}

#[test]
fn rotation_step_ramps_at_rot_acc_and_settles_on_the_command() {
    let spec = DynamicsSpec::pioneer_2dx();
    let w = 100f64.to_radians();
    let s = step_response(0.0, w, true, 4.0);
    eprintln!(
        "0 → 100 °/s: rise time (10–90 %) {:.3} s, {s:?}",
        s.rise_time
    );
    assert!((s.accel / spec.rot_acc_rad_s2 - 1.0).abs() < 0.05, "{s:?}");
    // RotKi = 0, but the P term acts on position, so the rate still settles exactly.
    assert!((s.steady / w - 1.0).abs() < 0.01, "{s:?}");
}

fn circle_physics(vref: f64, edit: impl Fn(String) -> String) -> World {
    physics_world("circle", edit)
        .with_overrides(&Overrides {
            vref: Some(vref),
            ..Overrides::default()
        })
        .unwrap()
}

/// Appends a `[dynamics]` table with every effect switched off.
fn all_effects_off(text: String) -> String {
    let mut text = text;
    text.push_str("\n[dynamics]\n");
    for (name, _) in DynamicsSpec::pioneer_2dx().switches() {
        text.push_str(&format!("{name} = false\n"));
    }
    text
}

#[test]
fn with_every_effect_off_the_physics_plant_is_the_unicycle() {
    for vref in [0.2, 0.5, 0.8] {
        let physics = run(&circle_physics(vref, all_effects_off));
        let kinematic = run(&world::load("circle")
            .unwrap()
            .with_overrides(&Overrides {
                vref: Some(vref),
                ..Overrides::default()
            })
            .unwrap());
        assert_eq!(physics.trace.samples.len(), kinematic.trace.samples.len());
        let worst = physics
            .trace
            .samples
            .iter()
            .zip(&kinematic.trace.samples)
            .map(|(p, k)| {
                (
                    (p.pose_in_world.position() - k.pose_in_world.position()).norm(),
                    p.t,
                )
            })
            .fold((0.0, 0.0), |a, b| if b.0 > a.0 { b } else { a }); // (metres, when)

        // The issue asks for 1 mm; free motion keeps f64, so it is round-off.
        assert!(
            worst.0 < 1e-6,
            "Vref {vref}: trajectories differ by {worst:?} m"
        );
        let (p, k) = (physics.report, kinematic.report);
        assert!((p.max_error_truth_m.unwrap() - k.max_error_truth_m.unwrap()).abs() < 1e-3);
        assert_eq!(p.max_slip_m_per_s, 0.0);
    }
}

#[test]
fn with_every_effect_on_the_true_error_rises_with_vref() {
    let truth: Vec<f64> = (1..=8)
        .map(|i| {
            let r = run(&circle_physics(0.1 * i as f64, |t| t)).report;
            r.max_error_truth_m.unwrap()
        })
        .collect();
    eprintln!(
        "max error by truth, mm: {:?}",
        truth.iter().map(|e| e * 1e3).collect::<Vec<_>>()
    );
    // From 0.2 m/s on, each step of Vref adds error (lateral tyre slip grows as v²/R);
    // at 0.1 m/s the drift of the approach from the centre dominates.
    for pair in truth[1..].windows(2) {
        assert!(pair[1] > pair[0], "{truth:?}");
    }
    assert!(truth[7] > 5.0 * truth[0], "{truth:?}");
}

/// The error the paper measured (by odometry) has Table 1's size and trend with the
/// default Pioneer: within ×1.6 of every entry (mean of 3 seeds), and larger at 0.8 m/s
/// than at 0.1 m/s by more than ×4 (Table 1: ×6). The stale odometry makes it
/// (`sensors/sip.rs`); without it the same runs give about 2 mm (the SIP's grid and the
/// PID), under a millimetre with the grid off too.
#[test]
fn by_odometry_the_error_has_the_size_of_table_1() {
    let mut ours = Vec::new();
    for (vref, paper) in tracksim::study::paper::TABLE_1 {
        let mean = (0..3)
            .map(|seed| {
                let mut w = circle_physics(vref, |t| t);
                w.seed = seed;
                run(&w).report.max_error_m.unwrap()
            })
            .sum::<f64>()
            / 3.0;
        let ratio = mean / paper;
        eprintln!(
            "Vref {vref}: {:.1} mm, Table 1 {:.0} mm, ratio {ratio:.2}",
            mean * 1e3,
            paper * 1e3
        );
        assert!(
            (1.0 / 1.6..=1.6).contains(&ratio),
            "Vref {vref}: ratio {ratio}"
        );
        ours.push(mean);
    }
    assert!(ours[7] > 4.0 * ours[0], "{ours:?}");
    // A fresh pose in full precision: the PID holds constant commands to within a mm.
    let fresh = run(&circle_physics(0.8, |t| {
        format!("{t}\n[dynamics]\nodometry_age = false\nsip_resolution = false\n")
    }));
    assert!(fresh.report.max_error_m.unwrap() < 1e-3);
    // A fresh pose on the SIP's grid: within about a unit more.
    let on_grid = run(&circle_physics(0.8, |t| {
        format!("{t}\n[dynamics]\nodometry_age = false\n")
    }));
    let on_grid = on_grid.report.max_error_m.unwrap();
    eprintln!(
        "fresh pose on the SIP grid at 0.8 m/s: {:.2} mm",
        on_grid * 1e3
    );
    let fresh = fresh.report.max_error_m.unwrap();
    assert!(
        on_grid > fresh && on_grid < fresh + 2e-3,
        "{on_grid} vs {fresh}"
    );
}

/// The stale pose alone (every other effect off) gives an error proportional to Vref:
/// the along-track jitter is Vref × the age, and nothing else moves the pose the tracker
/// reads. This is why no SIP cycle fits Table 1, whose errors have an offset (≈ 3 mm +
/// 64 mm × Vref): error / Vref here is the same at 0.1, 0.4 and 0.8 m/s within 10 %,
/// Table 1's falls from 90 to 68 mm per m/s.
#[test]
fn the_stale_pose_alone_makes_an_error_proportional_to_vref() {
    let only_age =
        |text: String| all_effects_off(text).replace("odometry_age = false", "odometry_age = true");
    let per_speed: Vec<f64> = [0.1, 0.4, 0.8]
        .into_iter()
        .map(|vref| {
            let mean = (0..3)
                .map(|seed| {
                    let mut w = circle_physics(vref, only_age);
                    w.seed = seed;
                    run(&w).report.max_error_m.unwrap()
                })
                .sum::<f64>()
                / 3.0;
            mean / vref
        })
        .collect();
    eprintln!("error / Vref, s: {per_speed:?}");
    let (lo, hi) = per_speed
        .iter()
        .fold((f64::INFINITY, 0.0_f64), |(lo, hi), &x| {
            (lo.min(x), hi.max(x))
        });
    assert!(hi / lo < 1.1, "{per_speed:?}");
    // About 0.6 of a SIP cycle's travel: the tracker compensates the mean age, and the
    // max over a run of the age's spread about it, with the motion it excites, is a bit
    // more than half a cycle.
    assert!((0.04..0.08).contains(&lo), "{per_speed:?}");
}

#[test]
fn sub_stepping_the_wheels_inside_rapier_steps_keeps_the_errors() {
    let rigid_every = |dt: f64| {
        move |t: String| {
            t.replace(
                "[criteria]",
                &format!("[sim]\nrigid_body_dt = {dt}\n\n[criteria]"),
            )
        }
    };
    let tick = 2.0 * std::f64::consts::PI * 0.0825 / 39_400.0;
    for vref in [0.1, 0.37, 0.8] {
        let fine = run(&circle_physics(vref, rigid_every(0.001))).report;
        let coarse = run(&circle_physics(vref, rigid_every(0.005))).report;
        let (f, c) = (
            fine.max_error_truth_m.unwrap(),
            coarse.max_error_truth_m.unwrap(),
        );
        assert!((c / f - 1.0).abs() < 0.01, "Vref {vref}: truth {f} vs {c}");
        // By odometry the error is encoder-tick noise: compare it to a tick, not in %.
        let (f, c) = (fine.max_error_m.unwrap(), coarse.max_error_m.unwrap());
        assert!((c - f).abs() < tick, "Vref {vref}: odometry {f} vs {c}");
        assert!((coarse.odometry_drift_m / fine.odometry_drift_m - 1.0).abs() < 0.01);
    }
}

#[test]
fn a_robot_driven_into_a_wall_stops_against_it() {
    let world = world::load("tests/worlds/into_wall.toml").unwrap();
    let out = run(&world);
    let r = &out.report;
    assert!(r.collisions >= 1, "{r:?}");
    assert_eq!(r.collision_log[0].with, "walls[0]");
    assert!(r.peak_impulse_n_s > 0.0);
    // The chassis' front is 0.18 m ahead of base_link; the wall's face is at x = 1.45.
    let last = out.trace.samples.last().unwrap();
    let x = last.pose_in_world.x;
    assert!((1.25..1.28).contains(&x), "stopped at x = {x}");
    // Pressed against the wall, it is not moving.
    let before = &out.trace.samples[out.trace.samples.len() - 11];
    assert!((last.pose_in_world.position() - before.pose_in_world.position()).norm() < 1e-3);
}

#[test]
fn same_world_and_seed_give_bit_identical_runs() {
    let world = circle_physics(0.6, |t| t);
    let (a, b) = (run(&world), run(&world));
    let mut b_report = b.report.clone();
    b_report.wall_time_s = a.report.wall_time_s;
    assert_eq!(
        serde_json::to_string(&a.report).unwrap(),
        serde_json::to_string(&b_report).unwrap()
    );
    assert_eq!(a.trace.samples.len(), b.trace.samples.len());
    for (x, y) in a.trace.samples.iter().zip(&b.trace.samples) {
        for (u, v) in [
            (x.pose_in_world.x, y.pose_in_world.x),
            (x.pose_in_world.y, y.pose_in_world.y),
            (x.pose_in_world.theta, y.pose_in_world.theta),
            (x.pose.x, y.pose.x),
            (x.out.v, y.out.v),
            (x.out.w, y.out.w),
        ] {
            assert_eq!(u.to_bits(), v.to_bits());
        }
    }
}

#[test]
fn a_movable_box_is_pushed_and_the_contact_counted() {
    let out = run(&world::load("tests/worlds/push_box.toml").unwrap());
    let r = &out.report;
    assert!(
        r.collision_log.iter().any(|c| c.with == "boxes[0]"),
        "{r:?}"
    );
    // The robot gets past where the box stood (x = 1.2 ± 0.2): it pushed it along.
    let last = out.trace.samples.last().unwrap();
    assert!(
        last.pose_in_world.x > 1.5,
        "stuck at {}",
        last.pose_in_world.x
    );
}
