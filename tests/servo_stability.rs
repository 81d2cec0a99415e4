//! The wheel model is stable wherever the loader accepts it (issue 27, finding 9): a stiff
//! onboard servo on a wheel that can spin on the floor is refused at load, with the servo
//! period that would hold it; everything the loader accepts runs without a torque chatter.

use tracksim::plant::{PhysicsPlant, Plant};
use tracksim::world::{self, Overrides, World};

/// The gain of the issue's 9 kg diff-drive, TransKv = RotKv: 10 N·m per rad/s at the
/// wheel at a 5 N·m stall torque and a 1 ms servo period.
const KV: f64 = 159.47170830405042;

/// A 9 kg diff-drive on a line (the issue's robot, in a world of this test's own), with a
/// P-only speed servo: `stall` N·m, TransKv = RotKv = `kv`, tyre `stiffness` N·s/m,
/// servo period `period` on ticks of `dt`.
fn text(stall: f64, kv: f64, stiffness: f64, period: f64, dt: f64) -> String {
    format!(
        r#"duration = 12.0
[start]
x = 0.0
y = 0.0
theta = 0.0
[reference.line]
a = [0.0, 0.0]
b = [6.0, 0.0]
vref = 0.37
[tracker]
kind = "kanayama1990"
kx = 0.9
ky = 0.9
ktheta = 0.9
to = 0.1
pose_source = "truth"
[plant]
kind = "physics"
[sim]
dt = {dt}
rigid_body_dt = {period_or_dt}
[robot]
mass_kg = 9.0
inertia_kg_m2 = 0.2554
wheel_radius_m = 0.0825
track_m = 0.33
com_x_m = -0.0364
wheel_inertia_kg_m2 = 0.00136125
[dynamics]
stall_torque_nm = {stall}
back_emf = false
mu = 0.8
tyre_stiffness_n_s_per_m = {stiffness}
accel_limits = false
pid_period_s = {period}
trans_kp = 0.0
trans_kv = {kv}
trans_ki = 0.0
rot_kp = 0.0
rot_kv = {kv}
rot_ki = 0.0
pwm_per_unit = 1.0
drivetrain_friction = false
command_resolution = false
encoder_quantisation = false
sip_resolution = false
caster_drag = false
"#,
        period_or_dt = dt.max(1e-3),
    )
}

fn parse(text: &str) -> Result<World, world::WorldError> {
    world::Loader::builtin().parse("servo", "servo.toml", text)
}

/// What the wheels did over the last second of driving straight at 0.37 m/s from rest
/// for four seconds: the spread of the right wheel's torque (max − min, N·m) and the
/// mean forward speed.
fn drive(world: &World) -> (f64, f64) {
    let dt = world.dt();
    let mut plant = PhysicsPlant::new(
        world.robot(),
        world.dynamics(),
        world.start(),
        world.clock(),
    );
    let mut scene = tracksim::sim::build_scene(world);
    plant.command(0.37, 0.0);
    let ticks = (4.0 / dt).round() as usize;
    let last = (1.0 / dt).round() as usize;
    let (mut lo, mut hi, mut speed) = (f64::INFINITY, f64::NEG_INFINITY, 0.0);
    for k in 0..ticks {
        plant.step(dt, scene.as_mut());
        if k >= ticks - last {
            let torque = plant.wheels().expect("wheels")[0].torque;
            lo = lo.min(torque);
            hi = hi.max(torque);
            speed += plant.velocity_in_base().0 / last as f64;
        }
    }
    (hi - lo, speed)
}

#[test]
fn the_issues_chatter_world_is_refused_with_the_servo_period_that_holds_it() {
    let chatter = text(5.0, KV, 1000.0, 1e-3, 1e-3);
    let e = parse(&chatter).unwrap_err().to_string();
    // At the stall torque as the file writes it, with its line and column.
    let line = chatter
        .lines()
        .position(|l| l.starts_with("stall_torque_nm"))
        .unwrap()
        + 1;
    assert!(
        e.starts_with(&format!("servo.toml:{line}:19: dynamics.stall_torque_nm: ")),
        "{e}"
    );
    assert!(e.contains("out-pulls the tyre's r·μN = 2.382 N·m"), "{e}");
    assert!(
        e.contains("stable at pid_period_s = 0.0005 s with sim.dt = 0.0005 s"),
        "{e}"
    );
    // What the message says holds it does: accepted, and tracks the line.
    let held = parse(&text(5.0, KV, 1000.0, 5e-4, 5e-4)).unwrap();
    let (spread, speed) = drive(&held);
    assert!(
        spread < 0.05 && (speed - 0.37).abs() < 1e-3,
        "{spread} {speed}"
    );
    let report = tracksim::run::run(&held).unwrap().report;
    assert!(
        report.metrics.max_error_m.unwrap() < 1e-3,
        "{:?}",
        report.metrics
    );
    // As the issue's MuJoCo check has it, 1.5 N·m (the tyre holds the motor) runs.
    let low = parse(&text(1.5, KV, 1000.0, 1e-3, 1e-3)).unwrap();
    let report = tracksim::run::run(&low).unwrap().report;
    assert!(
        report.metrics.max_error_m.unwrap() < 1e-3,
        "{:?}",
        report.metrics
    );
}

#[test]
fn nothing_the_loader_accepts_chatters() {
    let (mut accepted, mut refused) = (0, 0);
    for stall in [1.0, 1.5, 2.0, 3.0, 5.0, 10.0] {
        for scale in [0.25, 0.5, 1.0, 2.0, 4.0] {
            for stiffness in [300.0, 1000.0, 1e4, 1e5] {
                let case = format!("stall {stall} N·m, Kv ×{scale}, C {stiffness}");
                let world = match parse(&text(stall, KV * scale, stiffness, 1e-3, 1e-3)) {
                    Ok(world) => world,
                    Err(e) => {
                        let e = e.to_string();
                        assert!(e.starts_with("servo.toml:"), "{case}: {e}");
                        assert!(e.contains("stable at pid_period_s"), "{case}: {e}");
                        refused += 1;
                        continue;
                    }
                };
                accepted += 1;
                let (spread, speed) = drive(&world);
                // A chattering servo flips the torque between ±stall every cycle.
                assert!(spread < 0.02 * stall, "{case}: torque spread {spread} N·m");
                assert!((speed - 0.37).abs() < 1e-3, "{case}: speed {speed} m/s");
            }
        }
    }
    eprintln!("{accepted} accepted, {refused} refused");
    assert!(accepted >= 30 && refused >= 30, "{accepted} / {refused}");
}

#[test]
fn every_shipped_world_stays_accepted_on_the_physics_plant() {
    let physics = Overrides {
        plant: Some(tracksim::world::PlantName::PHYSICS),
        ..Overrides::default()
    };
    for (name, _) in world::BUILTINS {
        let w = world::load(name).unwrap();
        w.with_overrides(&physics)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
    }
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("worlds");
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let w = world::load(path.to_str().unwrap()).unwrap();
            w.with_overrides(&physics)
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        }
    }
}
