//! The identified plant (Martins et al. 2008): its step responses against the closed form
//! of its ODE, and the circle at both of the paper's sample times for every published set.

use tracksim::plant::{IdentifiedPlant, Plant};
use tracksim::run::run;
use tracksim::spec::identified::IdentifiedSet;
use tracksim::world::{self, Overrides, World};

/// The circle world on the identified plant with `extra` appended to its text.
fn identified_world(extra: &str) -> World {
    let text = format!("{}\n{extra}", world::builtin_text("circle").unwrap());
    world::parse("circle", "<test>", &text)
        .unwrap()
        .with_overrides(&Overrides {
            plant: Some(tracksim::world::PlantName::IDENTIFIED),
            ..Overrides::default()
        })
        .unwrap()
}

/// Commands (v, w) from rest and returns (u, ω) after each tick.
fn step_response(world: &World, v: f64, w: f64, seconds: f64) -> Vec<(f64, f64)> {
    let mut plant = IdentifiedPlant::new(
        world.identified(),
        world.robot(),
        world.dynamics(),
        world.start(),
        world.clock(),
    );
    let mut scene = tracksim::sim::build_scene(world);
    plant.command(v, w);
    let ticks = (seconds / world.dt()).round() as usize;
    (0..ticks)
        .map(|_| {
            plant.step(world.dt(), scene.as_mut());
            plant.velocity()
        })
        .collect()
}

#[test]
fn with_the_ramps_off_a_forward_step_is_the_closed_form_of_the_ode() {
    for (_, name, theta) in IdentifiedSet::PUBLISHED {
        let world = identified_world(&format!(
            "[identified]\nset = \"{name}\"\n[dynamics]\naccel_limits = false\n"
        ));
        // 0.5 m/s is a whole number of mm/s: the command arrives as sent.
        let series = step_response(&world, 0.5, 0.0, 3.0);
        for (k, (u, w)) in series.iter().enumerate() {
            let t = (k + 1) as f64 * world.dt();
            // u(t) = (u_ref/θ4)(1 − exp(−θ4 t/θ1)) at ω = 0.
            let exact = 0.5 / theta[3] * (1.0 - (-theta[3] * t / theta[0]).exp());
            assert!((u - exact).abs() < 1e-6, "{name} at {t} s: {u} vs {exact}");
            assert_eq!(*w, 0.0, "{name}");
        }
    }
}

#[test]
fn with_the_ramps_off_a_turning_step_is_the_closed_form_of_the_ode() {
    // With θ3 = θ5 = 0 the turn rate's ODE is linear: ω(t) = (ω_ref/θ6)(1 − exp(−θ6 t/θ2)).
    let theta = [0.3037, 0.2768, 0.0, 0.9835, 0.0, 1.0725];
    let world = identified_world(&format!(
        "[identified]\nset = \"custom\"\ntheta = {theta:?}\n[dynamics]\naccel_limits = false\n"
    ));
    let w_ref = 30f64.to_radians();
    let series = step_response(&world, 0.0, w_ref, 3.0);
    for (k, (u, w)) in series.iter().enumerate() {
        let t = (k + 1) as f64 * world.dt();
        let exact = w_ref / theta[5] * (1.0 - (-theta[5] * t / theta[1]).exp());
        assert!((w - exact).abs() < 1e-6, "at {t} s: {w} vs {exact}");
        assert_eq!(*u, 0.0);
    }
}

/// The model's right-hand side: (u̇, ω̇).
fn rhs(theta: &[f64; 6], u: f64, w: f64, u_ref: f64, w_ref: f64) -> (f64, f64) {
    let [t1, t2, t3, t4, t5, t6] = *theta;
    (
        (t3 * w * w - t4 * u + u_ref) / t1,
        (-t5 * u * w - t6 * w + w_ref) / t2,
    )
}

#[test]
fn a_step_of_both_follows_the_coupled_ode() {
    // Against classical Runge–Kutta at a hundredth of the tick: the coupling terms
    // (θ3·ω², θ5·u·ω) with their signs, not only each equation alone.
    let (u_ref, w_ref) = (0.6, 45f64.to_radians());
    for (_, name, theta) in IdentifiedSet::PUBLISHED {
        let world = identified_world(&format!(
            "[identified]\nset = \"{name}\"\n[dynamics]\naccel_limits = false\n\
             command_resolution = false\n"
        ));
        let series = step_response(&world, u_ref, w_ref, 3.0);
        let (mut u, mut w) = (0.0f64, 0.0f64);
        let h = world.dt() / 100.0;
        let mut worst = 0.0f64;
        for (plant_u, plant_w) in &series {
            for _ in 0..100 {
                let f = |u: f64, w: f64| rhs(&theta, u, w, u_ref, w_ref);
                let k1 = f(u, w);
                let k2 = f(u + 0.5 * h * k1.0, w + 0.5 * h * k1.1);
                let k3 = f(u + 0.5 * h * k2.0, w + 0.5 * h * k2.1);
                let k4 = f(u + h * k3.0, w + h * k3.1);
                u += h / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
                w += h / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
            }
            worst = worst.max((plant_u - u).abs()).max((plant_w - w).abs());
        }
        // Each equation is exact with the other frozen over a tick: what is left is first
        // order in the tick times the coupling: under 0.1 mm/s (or mrad/s).
        assert!(worst < 1e-4, "{name}: {worst}");
        // And a coupling sign flipped would show: θ5 = +θ5 vs −θ5 differ by far more.
        let mut flipped = theta;
        flipped[4] = -theta[4];
        let (mut u2, mut w2) = (0.0f64, 0.0f64);
        for _ in 0..(3.0 / h) as usize {
            let (du, dw) = rhs(&flipped, u2, w2, u_ref, w_ref);
            u2 += h * du;
            w2 += h * dw;
        }
        let last = series.last().unwrap();
        assert!(
            (last.1 - w2).abs() > 10.0 * worst,
            "{name}: a flipped θ5 is not seen"
        );
    }
}

#[test]
fn a_custom_set_needs_its_theta() {
    // The load error of an `[identified]` table reading `table`.
    let refused = |table: &str| {
        let text = format!(
            "{}\n[plant]\nkind = \"identified\"\n[identified]\n{table}\n",
            world::builtin_text("circle").unwrap()
        );
        world::parse("circle", "<test>", &text)
            .unwrap_err()
            .to_string()
    };
    let err = refused("set = \"custom\"");
    assert!(err.contains("identified.theta"), "{err}");
    let err = refused("set = \"custom\"\ntheta = [0.3, 0.0, 0.0, 1.0, 0.0, 1.0]");
    assert!(err.contains("identified.theta[1]"), "{err}");
    // A turn rate whose damping θ5·u + θ6 goes negative below TransVelMax runs away.
    let err = refused("set = \"custom\"\ntheta = [0.3, 0.3, 0.0, 1.0, -100.0, 1.0]");
    assert!(err.contains("identified.theta[4]"), "{err}");
    // A lag of 1e-310 s is no lag.
    let err = refused("set = \"custom\"\ntheta = [1e-310, 0.3, 0.0, 1.0, 0.0, 1.0]");
    assert!(err.contains("identified.theta[0]"), "{err}");
    // θ goes only with a custom set.
    let err = refused("set = \"pioneer2\"\ntheta = [0.3, 0.3, 0.0, 1.0, 0.0, 1.0]");
    assert!(
        err.contains("identified.theta") && err.contains("custom"),
        "{err}"
    );
}

/// The max error by odometry of the circle at `vref` and `to` for `set`, m.
fn circle_error(set: &str, vref: f64, to: f64) -> f64 {
    let world = identified_world(&format!("[identified]\nset = \"{set}\"\n"))
        .with_overrides(&Overrides {
            vref: Some(vref),
            to: Some(to),
            ..Overrides::default()
        })
        .unwrap();
    run(&world).unwrap().report.metrics.max_error_m.unwrap()
}

#[test]
fn every_published_set_holds_the_circle_at_both_sample_times() {
    for (_, name, _) in IdentifiedSet::PUBLISHED {
        for to in [0.1, 0.05] {
            let errors: Vec<f64> = (1..=8)
                .map(|i| circle_error(name, 0.1 * i as f64, to))
                .collect();
            eprintln!(
                "{name} To {to}: {:?} mm",
                errors
                    .iter()
                    .map(|e| (e * 1e4).round() / 10.0)
                    .collect::<Vec<_>>()
            );
            assert!(
                errors.iter().all(|&e| e < 0.1),
                "{name} To {to}: {errors:?}"
            );
        }
    }
}
