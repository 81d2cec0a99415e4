//! The dynamic Pioneer: velocity-loop step responses, the ideal limit, walls, determinism.

use tracksim::plant::{IdentifiedPlant, PhysicsPlant, Plant};
use tracksim::robot::DynamicsSpec;
use tracksim::run::run;
use tracksim::spec::identified::IdentifiedSet;
use tracksim::world::{self, Overrides, World};

/// The built-in `name` world on the physics plant, with `edit` applied to its text.
fn physics_world(name: &str, edit: impl Fn(String) -> String) -> World {
    let text = edit(world::builtin_text(name).unwrap().to_string());
    world::parse(name, "<test>", &text)
        .unwrap()
        .with_overrides(&Overrides {
            plant: Some(tracksim::world::PlantName::PHYSICS),
            ..Overrides::default()
        })
        .unwrap()
}

/// What a step response showed.
#[derive(Debug)]
#[allow(dead_code)] // `rise_time` is read through Debug, in the printed table.
struct Step {
    /// Mean acceleration between 10 % and 90 % of the steady value.
    accel: f64,
    /// Time from 10 % to 90 % of the steady value, s.
    rise_time: f64,
    /// Time to 63 % of the steady value, s: a first-order lag's time constant.
    tau: f64,
    /// Mean over the last second, as a fraction of the command.
    gain: f64,
}

/// The response `series` (one value per tick of `dt`) to a step of size `command`.
fn step_of(series: &[f64], command: f64, dt: f64) -> Step {
    let last_second = &series[series.len() - (1.0 / dt) as usize..];
    let steady = last_second.iter().sum::<f64>() / last_second.len() as f64;
    let crossing = |frac: f64| {
        series
            .iter()
            .position(|&x| x >= frac * steady)
            .expect("reaches") as f64
            * dt
    };
    let (t10, t90) = (crossing(0.1), crossing(0.9));
    Step {
        accel: 0.8 * steady / (t90 - t10),
        rise_time: t90 - t10,
        tau: crossing(1.0 - (-1.0f64).exp()),
        gain: steady / command,
    }
}

/// Commands (v, w) from rest to `plant` for `seconds` of ticks of `dt`, reading the
/// forward speed and yaw rate with `velocity`, and measures the forward (`rotation`
/// false) or turning response.
fn step_on<P: Plant>(
    world: &World,
    mut plant: P,
    velocity: impl Fn(&P) -> (f64, f64),
    (v, w): (f64, f64),
    rotation: bool,
    seconds: f64,
) -> Step {
    let dt = world.dt();
    let mut scene = tracksim::sim::build_scene(world);
    plant.command(v, w);
    let ticks = (seconds / dt).round() as usize;
    let series: Vec<f64> = (0..ticks)
        .map(|_| {
            plant.step(dt, scene.as_mut());
            let (fwd, yaw) = velocity(&plant);
            if rotation {
                yaw
            } else {
                fwd
            }
        })
        .collect();
    step_of(&series, if rotation { w } else { v }, dt)
}

/// The step on the physics plant of `world`.
fn step_response(world: &World, v: f64, w: f64, rotation: bool, seconds: f64) -> Step {
    let plant = PhysicsPlant::new(
        world.robot(),
        world.dynamics(),
        world.start(),
        world.clock(),
    );
    step_on(
        world,
        plant,
        PhysicsPlant::velocity_in_base,
        (v, w),
        rotation,
        seconds,
    )
}

/// The circle world on the identified plant of `set`.
fn identified_world(set: &str) -> World {
    let text = format!(
        "{}\n[plant]\nkind = \"identified\"\n[identified]\nset = \"{set}\"\n",
        world::builtin_text("circle").unwrap()
    );
    world::parse("circle", "<test>", &text).unwrap()
}

/// The same step on the identified plant of `set`.
fn identified_step(set: &str, v: f64, w: f64, rotation: bool, seconds: f64) -> Step {
    let world = identified_world(set);
    let plant = IdentifiedPlant::new(
        world.identified(),
        world.robot(),
        world.dynamics(),
        world.start(),
        world.clock(),
    );
    step_on(
        &world,
        plant,
        IdentifiedPlant::velocity,
        (v, w),
        rotation,
        seconds,
    )
}

#[test]
fn translation_step_ramps_at_trans_acc_and_settles_short_of_the_command() {
    let spec = DynamicsSpec::pioneer_2dx();
    let s = step_response(&physics_world("circle", |t| t), 0.5, 0.0, false, 5.0);
    eprintln!("0 → 0.5 m/s: {s:?}");
    // The ramp, less the servo's steady shortfall behind it.
    assert!((s.accel / spec.trans_acc_m_s2 - 1.0).abs() < 0.1, "{s:?}");
    // The servo holds only what its velocity term can pull against the back-EMF and
    // the friction (firmware.rs): a few per cent short.
    assert!((0.9..0.98).contains(&s.gain), "{s:?}");
}

#[test]
fn rotation_step_ramps_at_rot_acc_and_settles_short_of_the_command() {
    let spec = DynamicsSpec::pioneer_2dx();
    let w = 90f64.to_radians();
    let s = step_response(&physics_world("circle", |t| t), 0.0, w, true, 4.0);
    eprintln!("0 → 90 °/s: {s:?}");
    // The setpoint ramps at RotAcc; the wheels follow it a steady fraction behind.
    assert!((s.accel / spec.rot_acc_rad_s2 - 1.0).abs() < 0.2, "{s:?}");
    // RotKi = 0: nothing integrates the turn rate's error away; spinning in place, the
    // caster's drag and the drivetrain's friction take a larger share than on the move.
    assert!((0.8..0.95).contains(&s.gain), "{s:?}");
}

/// Our velocity loop beside the identified models' (Martins et al. 2008): the steps of
/// the README's table, 0.3 m/s forward and 30 °/s turning from rest, ramps on.
#[test]
fn the_velocity_loop_beside_the_identified_models() {
    let (v, w) = (0.3, 30f64.to_radians());
    let world = physics_world("circle", |t| t);
    let ours = (
        step_response(&world, v, 0.0, false, 5.0),
        step_response(&world, 0.0, w, true, 5.0),
    );
    eprintln!("| model | forward τ63 (s) | forward gain | turning τ63 (s) | turning gain |");
    eprintln!(
        "| physics | {:.3} | {:.3} | {:.3} | {:.3} |",
        ours.0.tau, ours.0.gain, ours.1.tau, ours.1.gain
    );
    for (_, name, theta) in IdentifiedSet::PUBLISHED {
        let (fwd, turn) = (
            identified_step(name, v, 0.0, false, 5.0),
            identified_step(name, 0.0, w, true, 5.0),
        );
        eprintln!(
            "| {name} | {:.3} | {:.3} | {:.3} | {:.3} |",
            fwd.tau, fwd.gain, turn.tau, turn.gain
        );
        // Unramped, the identified steps are their own lags: τ63 = θ1/θ4 and θ2/θ6,
        // gains 1/θ4 and 1/θ6 (to the tick, and θ3, θ5 aside).
        assert!(
            (fwd.tau - theta[0] / theta[3]).abs() < 2e-3,
            "{name} {fwd:?}"
        );
        assert!((fwd.gain - 1.0 / theta[3]).abs() < 1e-3, "{name} {fwd:?}");
        assert!((turn.gain * theta[5] - 1.0).abs() < 0.01, "{name} {turn:?}");
        assert!(
            (turn.tau - theta[1] / theta[5]).abs() < 2e-3,
            "{name} {turn:?}"
        );
    }
    // Nothing in our servo was fitted to these models. Its turning lag lies in their range
    // (0.14–0.26 s); both its gains fall short of the command, the turning one by more,
    // as in three of the four sets, but by more than theirs (README).
    let lags: Vec<f64> = IdentifiedSet::PUBLISHED
        .iter()
        .map(|(_, _, t)| t[1] / t[5])
        .collect();
    let (lo, hi) = (
        lags.iter().cloned().fold(f64::INFINITY, f64::min),
        lags.iter().cloned().fold(0.0, f64::max),
    );
    assert!((0.9 * lo..1.1 * hi).contains(&ours.1.tau), "{ours:?}");
    assert!(ours.1.gain < ours.0.gain && ours.0.gain < 1.0, "{ours:?}");
}

fn circle_physics(vref: f64, edit: impl Fn(String) -> String) -> World {
    physics_world("circle", edit)
        .with_overrides(&Overrides {
            vref: Some(vref),
            ..Overrides::default()
        })
        .unwrap()
}

/// Appends an ideal `[link]` and a `[dynamics]` table with every effect switched off.
fn all_effects_off(text: String) -> String {
    let mut text = text;
    text.push_str("\n[link]\nmode = \"ideal\"\n[dynamics]\n");
    for (name, _) in DynamicsSpec::pioneer_2dx().switches() {
        text.push_str(&format!("{name} = false\n"));
    }
    text
}

#[test]
fn with_every_effect_off_the_physics_plant_is_the_unicycle() {
    for vref in [0.2, 0.5, 0.8] {
        let physics = run(&circle_physics(vref, all_effects_off)).unwrap();
        let kinematic = run(&world::load("circle")
            .unwrap()
            .with_overrides(&Overrides {
                vref: Some(vref),
                plant: Some(tracksim::world::PlantName::KINEMATIC),
                ..Overrides::default()
            })
            .unwrap())
        .unwrap();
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
        assert!(
            (p.metrics.max_error_truth_m.unwrap() - k.metrics.max_error_truth_m.unwrap()).abs()
                < 1e-3
        );
        assert_eq!(p.max_slip_m_per_s, 0.0);
    }
}

#[test]
fn with_every_effect_on_the_true_error_rises_with_vref() {
    let truth: Vec<f64> = (1..=8)
        .map(|i| {
            let r = run(&circle_physics(0.1 * i as f64, |t| t)).unwrap().report;
            r.metrics.max_error_truth_m.unwrap()
        })
        .collect();
    eprintln!(
        "max error by truth, mm: {:?}",
        truth.iter().map(|e| e * 1e3).collect::<Vec<_>>()
    );
    // From 0.2 m/s on, each step of Vref adds error (the servo's shortfall grows with
    // speed, lateral tyre slip as v²/R); at 0.1 m/s the drift of the approach from the
    // centre dominates.
    for pair in truth[1..].windows(2) {
        assert!(pair[1] > pair[0], "{truth:?}");
    }
    assert!(truth[7] > 3.0 * truth[0], "{truth:?}");
}

/// The max error by odometry on the circle at `vref`, `to` and `seed`, m.
fn circle_error(vref: f64, to: f64, seed: u64, edit: impl Fn(String) -> String) -> f64 {
    let w = circle_physics(vref, edit)
        .with_overrides(&Overrides {
            to: Some(to),
            seed: Some(seed),
            ..Overrides::default()
        })
        .unwrap();
    run(&w).unwrap().report.metrics.max_error_m.unwrap()
}

/// Table 1 is what the default Pioneer was calibrated to: every entry within ±20 %, for
/// seed 0 and for the mean of seeds 0–4, by odometry as the paper measured. (The seeds
/// move only the link's jitter, which the 5 ms servo cycle absorbs here: the runs are the
/// same; the loop over seeds guards the day they are not.)
#[test]
fn by_odometry_the_error_is_table_1_within_20_percent() {
    for (vref, paper) in tracksim::study::paper::TABLE_1 {
        let errors: Vec<f64> = (0..5).map(|s| circle_error(vref, 0.1, s, |t| t)).collect();
        let mean = errors.iter().sum::<f64>() / errors.len() as f64;
        eprintln!(
            "Vref {vref}: seed 0 {:.1} mm, mean {:.1} mm, Table 1 {:.0} mm",
            errors[0] * 1e3,
            mean * 1e3,
            paper * 1e3
        );
        for (what, e) in [("seed 0", errors[0]), ("mean", mean)] {
            let ratio = e / paper;
            assert!((0.8..=1.2).contains(&ratio), "Vref {vref} {what}: ×{ratio}");
        }
    }
}

/// The model's prediction at To = 0.05 s, with the parameters fitted at 0.1 s: no run of
/// seeds 0–9 loses the circle, and the mean error is below the To = 0.1 s figure at every
/// Vref, as the paper found on its robot.
#[test]
fn at_to_0_05_the_error_falls_as_on_the_papers_robot() {
    for (vref, _) in tracksim::study::paper::TABLE_1 {
        let errors: Vec<f64> = (0..10)
            .map(|s| circle_error(vref, 0.05, s, |t| t))
            .collect();
        assert!(errors.iter().all(|&e| e < 0.1), "Vref {vref}: {errors:?}");
        let mean = errors.iter().sum::<f64>() / errors.len() as f64;
        let at_0_1 = circle_error(vref, 0.1, 0, |t| t);
        eprintln!(
            "Vref {vref}: To 0.05 {:.1} mm, To 0.1 {:.1} mm",
            mean * 1e3,
            at_0_1 * 1e3
        );
        assert!(mean < at_0_1, "Vref {vref}: {mean} vs {at_0_1}");
    }
}

/// Where Table 1's error comes from: a persistent velocity mismatch d makes the
/// controller's step e[n+1] = k·e[n] − d·To, a steady error d·To/(1 − k). The servo's
/// mismatch is its steady velocity error: the back-EMF's share, proportional to speed
/// (the slope), and the constant loads, the drivetrain's Coulomb friction and the
/// caster's drag (the offset).
#[test]
fn the_servos_steady_error_makes_the_offset_and_the_slope() {
    let at = |vref: f64, extra: &str| {
        circle_error(vref, 0.1, 0, |t| format!("{t}\n[dynamics]\n{extra}"))
    };
    // With the position error unbounded the servo holds every speed: the error falls to
    // a few mm, under a third of the calibrated robot's.
    for vref in [0.1, 0.4, 0.8] {
        let e = at(vref, "following_error_limit_counts = 10000.0");
        assert!(e < 0.3 * at(vref, ""), "Vref {vref}: {e}");
    }
    // Without the constant loads there is no offset: error / Vref is no larger at 0.1 m/s
    // than at 0.8 m/s (smaller, as the P and I terms' bounded share of the drive covers
    // more of a small back-EMF)…
    let no_loads = "drivetrain_friction = false\ncaster_drag = false";
    let (low, high) = (at(0.1, no_loads) / 0.1, at(0.8, no_loads) / 0.8);
    assert!(low < high, "{low} vs {high}");
    // …and with them the low speeds gain an offset: error / Vref at 0.1 m/s is larger
    // than at 0.8 m/s by more than a third, as Table 1's (90 vs 68 mm per m/s).
    let (low, high) = (at(0.1, "") / 0.1, at(0.8, "") / 0.8);
    assert!(low > 1.33 * high, "{low} vs {high}");
    // The link's own share is small: with an ideal link the errors stay within 10 %.
    for vref in [0.1, 0.8] {
        let ideal = circle_error(vref, 0.1, 0, |t| format!("{t}\n[link]\nmode = \"ideal\"\n"));
        let chained = at(vref, "");
        assert!(
            (ideal / chained - 1.0).abs() < 0.1,
            "Vref {vref}: {ideal} vs {chained}"
        );
    }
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
        let fine = run(&circle_physics(vref, rigid_every(0.001)))
            .unwrap()
            .report;
        let coarse = run(&circle_physics(vref, rigid_every(0.005)))
            .unwrap()
            .report;
        let (f, c) = (
            fine.metrics.max_error_truth_m.unwrap(),
            coarse.metrics.max_error_truth_m.unwrap(),
        );
        assert!((c / f - 1.0).abs() < 0.01, "Vref {vref}: truth {f} vs {c}");
        // By odometry the error is encoder-tick noise: compare it to a tick, not in %.
        let (f, c) = (
            fine.metrics.max_error_m.unwrap(),
            coarse.metrics.max_error_m.unwrap(),
        );
        assert!((c - f).abs() < tick, "Vref {vref}: odometry {f} vs {c}");
        assert!((coarse.odometry_drift_m / fine.odometry_drift_m - 1.0).abs() < 0.01);
    }
}

#[test]
fn a_robot_driven_into_a_wall_stops_against_it() {
    let world = world::load("tests/worlds/into_wall.toml").unwrap();
    let out = run(&world).unwrap();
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
    let (a, b) = (run(&world).unwrap(), run(&world).unwrap());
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
    let out = run(&world::load("tests/worlds/push_box.toml").unwrap()).unwrap();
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

/// Issue 28, item 4: why the identified `pioneer2_pc` model and the physics plant
/// disagree by 2–4× on the circle. Measured, nothing fitted: each plant's steady gains
/// under the circle's own command (V, V/R with R = 1 m), and its circle error.
#[test]
fn the_two_models_disagree_by_the_physics_servos_persistent_mismatch() {
    let physics = physics_world("circle", |t| t);
    let identified_circle = |vref: f64| {
        let w = identified_world("pioneer2_pc")
            .with_overrides(&Overrides {
                vref: Some(vref),
                ..Overrides::default()
            })
            .unwrap();
        run(&w).unwrap().report.metrics.max_error_m.unwrap()
    };
    eprintln!("| Vref | physics gain v / w | pioneer2_pc gain v / w | physics error (mm) | pioneer2_pc error (mm) | ratio |");
    let mut rows = Vec::new();
    for vref in [0.1, 0.4, 0.8] {
        let (v, w) = (vref, vref / 1.0);
        let ours = (
            step_response(&physics, v, w, false, 8.0).gain,
            step_response(&physics, v, w, true, 8.0).gain,
        );
        let theirs = (
            identified_step("pioneer2_pc", v, w, false, 8.0).gain,
            identified_step("pioneer2_pc", v, w, true, 8.0).gain,
        );
        let e_ours = circle_error(vref, 0.1, 0, |t| t);
        let e_theirs = identified_circle(vref);
        eprintln!(
            "| {vref} | {:.3} / {:.3} | {:.3} / {:.3} | {:.1} | {:.1} | {:.2} |",
            ours.0,
            ours.1,
            theirs.0,
            theirs.1,
            1e3 * e_ours,
            1e3 * e_theirs,
            e_ours / e_theirs
        );
        // The physics servo's persistent forward mismatch is the larger, by 4× or more
        // (its turning gain under this command is within a few per cent of 1: it is not
        // the turn that differs).
        assert!(
            (1.0 - ours.0).abs() > 4.0 * (1.0 - theirs.0).abs(),
            "{vref}: {ours:?} {theirs:?}"
        );
        rows.push((e_ours, e_theirs));
    }
    // A persistent mismatch makes an error that grows from an offset (Coulomb friction)
    // slower than the speed; a lag's grows faster. So the factor shrinks with speed.
    let growth = |k: usize| {
        let (slow, fast) = (rows[0], rows[2]);
        if k == 0 {
            fast.0 / slow.0
        } else {
            fast.1 / slow.1
        }
    };
    assert!(growth(0) < 8.0 && growth(1) > 8.0, "{rows:?}");
    assert!(rows[0].0 / rows[0].1 > rows[2].0 / rows[2].1, "{rows:?}");
}

/// The identified model linearised at (V₀, 0) is two first-order lags:
/// V/V_ref = 1/(θ1·s + θ4) and W/W_ref = 1/(θ2·s + θ5·V₀ + θ6). Measured through the
/// plant (its 5 ms servo cycle, its command units, its chassis in the scene), the
/// frequency response must be those closed forms.
#[test]
fn the_identified_models_frequency_response_is_its_closed_form() {
    use tracksim::study::frequency_response::{bode_probe, measure, VelocityLoop, BODE_HZ};
    let world = identified_world("pioneer2_pc");
    let [t1, t2, _, t4, t5, t6] = world.identified().resolved_theta();
    let v0 = 0.4;
    // Amplitudes whole in the firmware's units (50 mm/s, 12 °/s): the rounding of a
    // sinusoid then passes its fundamental to within 0.3 % (at 11.46 °/s it is 0.8 % low).
    for (velocity_loop, amplitude, inertia, damping) in [
        (VelocityLoop::Translation, 0.05, t1, t4),
        (VelocityLoop::Rotation, 12f64.to_radians(), t2, t5 * v0 + t6),
    ] {
        for f in BODE_HZ {
            let measured =
                measure(&world, &bode_probe(velocity_loop, (v0, 0.0), amplitude, f)).unwrap();
            let w = std::f64::consts::TAU * f;
            let gain = 1.0 / (inertia * w).hypot(damping);
            let phase = -(inertia * w).atan2(damping).to_degrees();
            // The command waits for the next 5 ms servo cycle (2.5 ms on average) and is
            // read at the next 1 ms tick: 360°·f·3.5 ms more lag at most.
            let servo_lag = 360.0 * f * 0.0035;
            eprintln!("{velocity_loop:?} {f} Hz: {measured:?}, closed form {gain:.4} {phase:.2}°");
            assert!(
                (measured.gain / gain - 1.0).abs() < 0.01,
                "{measured:?} vs {gain}"
            );
            assert!(
                measured.phase_deg <= phase + 0.2 && measured.phase_deg >= phase - servo_lag - 0.2,
                "{measured:?} vs {phase}°"
            );
        }
    }
}

/// The two velocity loops side by side at the circle's operating point (V, V/R) for
/// Vref = 0.4 m/s: the README's table. The physics servo is the faster loop, but its
/// forward loop holds 6–7 % short at low frequency where the identified model's holds
/// its command to within 2 %; both turn loops hold about 7 % short. The circle asks for
/// a steady (V, W), so its error is made by the low-frequency gain, the persistent
/// mismatch d, and that differs in the forward loop alone.
#[test]
fn the_physics_loop_is_faster_but_holds_short_where_the_identified_loop_lags() {
    use tracksim::study::frequency_response::{bode_probe, measure, VelocityLoop, BODE_HZ};
    let physics = physics_world("circle", |t| t);
    let identified = identified_world("pioneer2_pc");
    let spec = DynamicsSpec::pioneer_2dx();
    let operating = (0.4, 0.4);
    eprintln!("| loop | f (Hz) | physics gain | physics phase (°) | distortion | pioneer2_pc gain | pioneer2_pc phase (°) |");
    // Amplitudes inside the firmware's ramps up to 2 Hz (2πf·A < TransAcc, RotAcc) and
    // whole in its units (20 mm/s, 6 °/s).
    for (velocity_loop, amplitude, ramp) in [
        (VelocityLoop::Translation, 0.02, spec.trans_acc_m_s2),
        (
            VelocityLoop::Rotation,
            6f64.to_radians(),
            spec.rot_acc_rad_s2,
        ),
    ] {
        let bode = |world: &World, amplitude: f64| -> Vec<_> {
            BODE_HZ
                .iter()
                .map(|&f| {
                    measure(world, &bode_probe(velocity_loop, operating, amplitude, f)).unwrap()
                })
                .collect()
        };
        let (ours, theirs) = (bode(&physics, amplitude), bode(&identified, amplitude));
        for (p, q) in ours.iter().zip(&theirs) {
            eprintln!(
                "| {velocity_loop:?} | {} | {:.3} | {:.1} | {:.3} | {:.3} | {:.1} |",
                p.frequency_hz, p.gain, p.phase_deg, p.distortion, q.gain, q.phase_deg
            );
        }
        let (low_ours, low_theirs) = (ours[0], theirs[0]);
        assert!((0.88..0.96).contains(&low_ours.gain), "{low_ours:?}");
        match velocity_loop {
            // Forward: the physics loop's shortfall is over 3× the identified one's.
            VelocityLoop::Translation => assert!(
                1.0 - low_ours.gain > 3.0 * (1.0 - low_theirs.gain).abs(),
                "{low_ours:?} {low_theirs:?}"
            ),
            // Turning: both hold short alike (θ6 > 1 is the identified model's drag).
            VelocityLoop::Rotation => assert!(
                (low_ours.gain / low_theirs.gain - 1.0).abs() < 0.03,
                "{low_ours:?} {low_theirs:?}"
            ),
        }
        // At 0.5 Hz the identified model lags by 35–50°, the physics loop by under 15°.
        let (mid_ours, mid_theirs) = (ours[3], theirs[3]);
        assert_eq!(mid_ours.frequency_hz, 0.5);
        assert!(mid_ours.phase_deg > -15.0, "{mid_ours:?}");
        assert!(
            (-50.0..-35.0).contains(&mid_theirs.phase_deg),
            "{mid_theirs:?}"
        );
        // Past the firmware's ramp the physics loop is rate limited: a sinusoid at 2 Hz
        // twice the ramp's amplitude comes out smaller and later (the rate limiter's
        // describing function).
        let linear = ours[5];
        assert_eq!(linear.frequency_hz, 2.0);
        let large = 2.0 * ramp / (std::f64::consts::TAU * 2.0);
        let limited = measure(&physics, &bode_probe(velocity_loop, operating, large, 2.0)).unwrap();
        eprintln!("{velocity_loop:?} at 2 Hz, A = {large:.3}: {limited:?}");
        assert!(
            limited.gain < 0.85 * linear.gain,
            "{limited:?} vs {linear:?}"
        );
        assert!(
            limited.phase_deg < linear.phase_deg - 20.0,
            "{limited:?} vs {linear:?}"
        );
    }
}
