//! The Pioneer as its makers' users identified it: the velocity-input dynamic model of
//! Martins et al. 2008 (*Control Engineering Practice* 16, 1354) and De La Cruz & Carelli
//! 2008 (*Robotica* 26, 345), from the paper's own research group.
//!
//! ```text
//! u̇ = (θ3/θ1)·ω² − (θ4/θ1)·u + u_ref/θ1
//! ω̇ = −(θ5/θ2)·u·ω − (θ6/θ2)·ω + ω_ref/θ2
//! ```
//!
//! u and ω are the robot's forward speed and turn rate; u_ref and ω_ref the commands its
//! onboard velocity controller was given. The model lumps the chassis, the motors and
//! that controller into six numbers fitted to the real robot, so it is a second dynamic
//! model beside `physics.rs` that shares none of its assumptions, behind the same
//! host–robot link, and, like it, taking each command at the firmware's next 5 ms servo
//! cycle ("the drive servers recalculate … every five milliseconds", AROS manual).
//!
//! **The firmware's ramps.** The identification excited the robot through its firmware,
//! ramps included, so the model's lags already hold them: a 0.1 m/s step through
//! TransAcc's 0.3 m/s² takes 0.33 s, the size of the fitted lags (0.14–0.56 s). Ramping
//! the model's *input* as well counts them twice; at To = 0.05 s that throws the paper's
//! controller into a growing heading oscillation on every set (measured: the README). So
//! by default the firmware's top speeds (TransVelMax, RotVelMax) bound the command and
//! nothing more. `[identified] accel_bound = true` adds TransAcc/TransDecel and
//! RotAcc/RotDecel as a bound on the model's own acceleration, as Martins' DiffSteer
//! block does.
//!
//! **Integration.** Over one tick each equation is linear in its own variable with the
//! other one frozen: u̇ = a − b·u with b = θ4/θ1, ω̇ = c − d·ω with d = (θ5·u + θ6)/θ2.
//! Each is stepped by its exact exponential solution, so a step of u_ref at ω = 0 (or of
//! ω_ref on a set with θ3 = θ5 = 0 at u = 0) follows the closed form to round-off at any
//! tick, and a step of both follows the coupled ODE to first order in the tick (a test
//! holds it to a fine-stepped Runge–Kutta reference).
//!
//! The model has no tyres, so the plant reports no slip, and its odometry does not drift
//! except where a wall holds the chassis while the model's wheels turn on.
//!
//! **In the room.** The chassis is the same dynamic rapier body as the physics plant's:
//! it is carried along the model's path, and a wall or box it meets stops it; the model's
//! (u, ω) then become what the contact left. The wheels turn as (u, ω) say (no slip:
//! the model has no tyres), and the firmware's quantised encoders feed the odometry.

use super::firmware::{accelerate, as_received, wheel_speeds, within_top_speeds};
use super::{Clock, Plant, PlantCapabilities, PlantContext, PlantEntry};
use crate::names::PlantName;
use crate::pose::{arc_step, cross, rotate, Pose, Vec2};
use crate::robot::{DynamicsSpec, RobotSpec};
use crate::scene::Scene;
use crate::sensors::odometry::{Encoder, Odometry};
use crate::spec::identified::IdentifiedSpec;

/// One step of `h` of the model from (u, ω) under (u_ref, ω_ref), each equation by its
/// exact solution with the other variable frozen (module docs). Returns the new (u, ω).
pub fn model_step(theta: &[f64; 6], u: f64, w: f64, u_ref: f64, w_ref: f64, h: f64) -> (f64, f64) {
    let [t1, t2, t3, t4, t5, t6] = *theta;
    // u̇ = a − b·u, ω frozen; ω̇ = c − d·ω, u frozen.
    let (a, b) = ((t3 * w * w + u_ref) / t1, t4 / t1);
    let (c, d) = (w_ref / t2, (t5 * u + t6) / t2);
    (exp_step(u, a, b, h), exp_step(w, c, d, h))
}

/// x after `h` of ẋ = a − b·x: x·e^(−bh) + a·h·φ(bh), φ(z) = (1 − e^(−z))/z. Written with
/// φ rather than the steady state a/b, it loses no precision as b → 0 (φ → 1).
fn exp_step(x: f64, a: f64, b: f64, h: f64) -> f64 {
    let z = b * h;
    let phi = if z.abs() < 1e-8 {
        1.0 - 0.5 * z
    } else {
        -(-z).exp_m1() / z
    };
    x * (-z).exp() + a * h * phi
}

/// The identified Pioneer in a registry: a robot like the physics plant, behind the
/// same link, moving the same dynamic chassis.
pub fn entry() -> PlantEntry {
    PlantEntry::new(
        PlantName::IDENTIFIED,
        "The identified velocity-input model of Martins et al. 2008, in the same scene",
        PlantCapabilities::ROBOT,
        |c: &PlantContext<'_>| {
            Box::new(IdentifiedPlant::new(
                c.identified,
                c.robot,
                c.dynamics,
                c.start,
                c.clock,
            ))
        },
    )
}

/// The identified model's state, its wheels and odometry, its chassis in the scene.
pub struct IdentifiedPlant {
    theta: [f64; 6],
    accel_bound: bool,
    spec: DynamicsSpec,
    robot: RobotSpec,
    /// The last command to arrive, and the one the firmware is acting on.
    arrived: (f64, f64),
    command: (f64, f64),
    /// u, m/s, and ω, rad/s.
    u: f64,
    w: f64,
    pose: Pose,
    pose_at_step: Pose,
    wheel_angles: [f64; 2],
    encoder: Encoder,
    odometry: Odometry,
    dt: f64,
    pid_ticks: u64,
    rigid_body_ticks: u64,
    tick: u64,
}

impl IdentifiedPlant {
    /// The model `model` on the body `robot` behind firmware `spec`, at rest at
    /// `start`, on `clock`.
    pub fn new(
        model: &IdentifiedSpec,
        robot: &RobotSpec,
        spec: &DynamicsSpec,
        start: Pose,
        clock: Clock,
    ) -> Self {
        let (robot, spec) = (*robot, *spec);
        Self {
            theta: model.resolved_theta(),
            accel_bound: model.accel_bound,
            spec,
            robot,
            arrived: (0.0, 0.0),
            command: (0.0, 0.0),
            u: 0.0,
            w: 0.0,
            pose: start,
            pose_at_step: start,
            wheel_angles: [0.0; 2],
            encoder: Encoder {
                ticks_per_rev: robot.encoder_ticks_per_rev,
                quantised: spec.encoder_quantisation,
            },
            odometry: Odometry::new(start, robot.wheel_radius_m, robot.track_m),
            dt: clock.dt,
            pid_ticks: clock.pid_ticks,
            rigid_body_ticks: clock.rigid_body_ticks,
            tick: 0,
        }
    }

    /// (u, ω): the model's forward speed, m/s, and turn rate, rad/s.
    pub fn velocity(&self) -> (f64, f64) {
        (self.u, self.w)
    }
}

impl Plant for IdentifiedPlant {
    fn command(&mut self, v: f64, w: f64) {
        self.arrived = as_received(&self.spec, v, w);
    }

    fn step(&mut self, _dt: f64, scene: Option<&mut Scene>) {
        let scene = scene.expect("the loop lends a scene to every dynamic plant");
        let dt = self.dt;
        // The firmware takes a command at its next servo cycle, as on the physics plant.
        if self.tick.is_multiple_of(self.pid_ticks) {
            self.command = self.arrived;
        }
        let (u0, w0) = (self.u, self.w);
        let (u_ref, w_ref) = if self.spec.accel_limits {
            within_top_speeds(&self.spec, self.command)
        } else {
            self.command
        };
        let free = model_step(&self.theta, u0, w0, u_ref, w_ref, dt);
        (self.u, self.w) = if self.spec.accel_limits && self.accel_bound {
            accelerate(&self.spec, (u0, w0), free, dt)
        } else {
            free
        };
        // The pose along the tick's mean velocity (second order in dt).
        let (u_mid, w_mid) = (0.5 * (u0 + self.u), 0.5 * (w0 + self.w));
        self.pose = arc_step(self.pose, u_mid, w_mid, dt);
        let (r, h) = (self.robot.wheel_radius_m, self.robot.track_m / 2.0);
        let spins = wheel_speeds(u_mid, w_mid, r, h);
        for (angle, spin) in self.wheel_angles.iter_mut().zip(spins) {
            *angle += spin * dt;
        }
        self.tick += 1;
        if self.tick.is_multiple_of(self.rigid_body_ticks) {
            let t = self.tick as f64 * dt;
            let contact = scene.drive_chassis(self.pose_at_step, self.pose, self.robot.com_x_m, t);
            if let Some(c) = contact {
                // What the contact left of the motion: forward speed of base_link and
                // yaw rate, from the centre of mass' velocity change.
                let heading = rotate(c.pose.theta, Vec2::x());
                let base_dv = c.com_dv - cross(c.dw, self.robot.com_x_m * heading);
                self.u += base_dv.dot(&heading);
                self.w += c.dw;
                self.pose = c.pose;
            }
            self.pose_at_step = self.pose;
        }
        self.odometry
            .update(self.wheel_angles.map(|a| self.encoder.read(a)));
    }

    fn pose_in_world(&self) -> Pose {
        self.pose
    }

    fn pose_in_odom(&self) -> Pose {
        self.odometry.pose()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::identified::IdentifiedSet;

    #[test]
    fn a_forward_step_at_rest_heading_follows_the_closed_form() {
        // At ω = 0: u(t) = (u_ref/θ4)(1 − exp(−θ4 t/θ1)).
        for (_, name, theta) in IdentifiedSet::PUBLISHED {
            let (mut u, mut w) = (0.0, 0.0);
            let h = 0.001;
            for k in 1..=3000 {
                (u, w) = model_step(&theta, u, w, 0.5, 0.0, h);
                let t = k as f64 * h;
                let exact = 0.5 / theta[3] * (1.0 - (-theta[3] * t / theta[0]).exp());
                assert!((u - exact).abs() < 1e-12, "{name} at {t}: {u} vs {exact}");
                assert_eq!(w, 0.0);
            }
        }
    }

    #[test]
    fn every_published_set_has_a_lag_of_a_tenth_to_half_a_second() {
        for (set, name, theta) in IdentifiedSet::PUBLISHED {
            let (tau_u, tau_w) = (theta[0] / theta[3], theta[1] / theta[5]);
            assert!((0.1..0.6).contains(&tau_u), "{name}: τu {tau_u}");
            assert!((0.1..0.6).contains(&tau_w), "{name}: τω {tau_w}");
            assert_eq!(set.theta(), Some(theta));
            assert_eq!(set.name(), name);
        }
        assert_eq!(IdentifiedSet::Custom.theta(), None);
    }
}
