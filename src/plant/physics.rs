//! The Pioneer 2DX on rapier2d: a dynamic chassis in a world of walls and boxes, two
//! driven wheels with tyres, a rear caster, motors under the onboard firmware, encoders.
//!
//! Top-down, so gravity is zero in rapier; the weight only sets the tyres' normal loads.
//! rapier owns the chassis pose, contacts and collisions. The hand-written physics is
//! the wheel and tyre model (`tyre.rs`), the caster's rolling resistance and the floor
//! friction of movable boxes.
//!
//! **Two rates.** The wheel, tyre, motor and firmware model runs every tick (`dt`, 1 ms);
//! rapier steps every `rigid_body_ticks` ticks. Between rapier steps the chassis' free
//! motion under the tyre forces is integrated here the way rapier itself would (symplectic
//! Euler on the centre of mass), so the tyres see a moving chassis at every tick. At the
//! rapier step the chassis is handed the velocity that carries it along the path just
//! integrated (displacement / step), rapier resolves contacts, and whatever velocity the
//! contacts took away is taken away from the integrated state too. With one tick per rapier
//! step this is exactly rapier driven by forces; with more, it saves rapier steps without
//! changing the free motion (a test holds the tracking errors to within 1 %).
//!
//! **Slip off** replaces the tyres by the rolling constraint: the chassis moves as the
//! wheels roll (the nonholonomic dynamics of a differential drive with its centre of mass
//! off the axle), and traction is unlimited.

use super::firmware::{drivetrain_friction, motor_torque, wheel_speeds, Firmware, WheelDemand};
use super::tyre::{slip_speed, within, Tyre};
use super::{Clock, Plant, PlantCapabilities, PlantContext, PlantEntry, WheelTelemetry};
use crate::names::PlantName;
use crate::pose::{arc_step, cross, rotate, Pose, Rotation, Vec2};
use crate::robot::{DynamicsSpec, RobotSpec};
use crate::scene::Scene;
use crate::sensors::odometry::{Encoder, Odometry};

/// Wheel inertia used when `wheel_inertia` is off and the tyres slip: the spin state
/// needs some, and 1e-4 kg·m² (3 % of the Pioneer's) leaves no dynamic trace at 1 ms.
const NEGLIGIBLE_WHEEL_INERTIA: f64 = 1e-4;
/// Below this speed (m/s) the caster's rolling resistance fades in linearly, so that a
/// robot at rest feels no force.
const CASTER_DRAG_FADE: f64 = 0.01;

/// The chassis as the wheel model integrates it between rapier steps (f64, world frame).
#[derive(Debug, Clone, Copy)]
struct Chassis {
    /// base_link pose, θ unwrapped.
    pose: Pose,
    /// Velocity of the centre of mass, m/s.
    com_velocity: Vec2,
    /// Yaw rate, rad/s.
    omega: f64,
}

#[derive(Debug, Clone, Copy, Default)]
struct Wheel {
    /// Spin, rad/s.
    omega: f64,
    /// True angle turned since the start, rad.
    angle: f64,
    /// Torque on the wheel (motor less drivetrain friction), N·m.
    torque: f64,
    /// Slip velocity (along, across), m/s: its length is taken only where it is read.
    slip_velocity: [f64; 2],
}

/// The Pioneer 2DX on rapier2d in a registry.
pub fn entry() -> PlantEntry {
    PlantEntry::new(
        PlantName::PHYSICS,
        "The Pioneer 2DX on rapier2d: chassis, tyres, motors, firmware, encoders",
        PlantCapabilities::ROBOT,
        |c: &PlantContext<'_>| Box::new(PhysicsPlant::new(c.robot, c.dynamics, c.start, c.clock)),
    )
}

/// The Pioneer 2DX: wheels, tyres, motors and firmware here, its chassis in the scene.
pub struct PhysicsPlant {
    robot: RobotSpec,
    spec: DynamicsSpec,
    dt: f64,
    rigid_body_ticks: u64,
    pid_ticks: u64,
    tick: u64,
    chassis: Chassis,
    /// The chassis at the last rapier step, to form the step's displacement.
    chassis_at_step: Chassis,
    wheels: [Wheel; 2],
    tyres: [Tyre; 2],
    caster_load: f64,
    firmware: Firmware,
    demand: WheelDemand,
    encoder: Encoder,
    odometry: Odometry,
    max_slip_m_per_s: f64,
    /// The chassis' heading at the end of the last slipping tick and its turn, which the
    /// next tick starts from (one sine and cosine a tick, not two).
    turn_at: (f64, Rotation),
}

impl PhysicsPlant {
    /// The robot `robot` with drive train `spec`, at rest at `start`, on `clock`.
    pub fn new(robot: &RobotSpec, spec: &DynamicsSpec, start: Pose, clock: Clock) -> Self {
        let (robot, spec) = (*robot, *spec);

        let (wheel_load, caster_load) = robot.normal_loads();
        let tyre = Tyre {
            radius: robot.wheel_radius_m,
            inertia: Self::spin_inertia(&robot, &spec),
            stiffness: spec.tyre_stiffness_n_s_per_m,
            max_force: spec.mu * wheel_load,
        };
        let chassis = Chassis {
            pose: start,
            com_velocity: Vec2::zeros(),
            omega: 0.0,
        };
        Self {
            robot,
            spec,
            dt: clock.dt,
            rigid_body_ticks: clock.rigid_body_ticks,
            pid_ticks: clock.pid_ticks,
            tick: 0,
            chassis,
            chassis_at_step: chassis,
            wheels: [Wheel::default(); 2],
            tyres: [tyre; 2],
            caster_load: if spec.caster_drag { caster_load } else { 0.0 },
            firmware: Firmware::new(&robot, &spec),
            demand: WheelDemand::Duty([0.0, 0.0]),
            encoder: Encoder {
                ticks_per_rev: robot.encoder_ticks_per_rev,
                quantised: spec.encoder_quantisation,
            },
            odometry: Odometry::new(start, robot.wheel_radius_m, robot.track_m),
            max_slip_m_per_s: 0.0,
            turn_at: (start.theta, Rotation::of(start.theta)),
        }
    }

    /// The spin inertia a wheel has while its tyre slips, kg·m².
    pub fn spin_inertia(robot: &RobotSpec, spec: &DynamicsSpec) -> f64 {
        if spec.wheel_inertia {
            robot.wheel_inertia_kg_m2.max(NEGLIGIBLE_WHEEL_INERTIA)
        } else {
            NEGLIGIBLE_WHEEL_INERTIA
        }
    }

    /// The true forward speed of base_link (m/s) and yaw rate (rad/s).
    pub fn velocity_in_base(&self) -> (f64, f64) {
        (self.forward_speed(&self.chassis), self.chassis.omega)
    }

    /// base_link's speed along its heading, from the centre of mass' velocity.
    fn forward_speed(&self, c: &Chassis) -> f64 {
        let theta = c.pose.theta;
        (c.com_velocity - cross(c.omega, self.com_offset(theta))).dot(&rotate(theta, Vec2::x()))
    }

    /// The centre of mass relative to base_link, in the world frame.
    fn com_offset(&self, theta: f64) -> Vec2 {
        rotate(theta, Vec2::new(self.robot.com_x_m, 0.0))
    }

    /// The wheels' contact points relative to base_link in the body frame: (right, left).
    fn wheel_offsets(&self) -> [Vec2; 2] {
        let h = self.robot.track_m / 2.0;
        [Vec2::new(0.0, -h), Vec2::new(0.0, h)]
    }

    /// The caster's rolling resistance at velocity `v` of its contact point, N.
    fn caster_force(&self, v: Vec2) -> Vec2 {
        let speed = v.norm();
        if self.caster_load == 0.0 || speed == 0.0 {
            return Vec2::zeros();
        }
        let fade = (speed / CASTER_DRAG_FADE).min(1.0);
        -self.spec.caster_rolling_coeff * self.caster_load * fade * v / speed
    }

    /// The torques on the wheels (motor less drivetrain friction) from the firmware's
    /// duty cycles.
    fn motor_torques(&self) -> [f64; 2] {
        match self.demand {
            WheelDemand::Duty(duty) => [0, 1].map(|i| {
                let omega = self.wheels[i].omega;
                motor_torque(&self.spec, duty[i], omega) + drivetrain_friction(&self.spec, omega)
            }),
            // The wheels are held at speed; no motor model.
            WheelDemand::Speed(_) => [0.0, 0.0],
        }
    }

    /// One tick of the tyre model: wheels spin, tyres push, the chassis moves freely.
    fn tick_slipping(&mut self, torques: [f64; 2]) {
        let dt = self.dt;
        let c = self.chassis;
        let theta = c.pose.theta;
        // Every vector of this tick turns by the same θ: one sine and cosine.
        let turn = match self.turn_at {
            (at, turn) if at.to_bits() == theta.to_bits() => turn,
            _ => Rotation::of(theta),
        };
        let (along, across) = (turn.apply(Vec2::x()), turn.apply(Vec2::y()));
        let com = turn.apply(Vec2::new(self.robot.com_x_m, 0.0));
        let mut force = Vec2::zeros();
        let mut torque = 0.0;
        for (i, offset) in self.wheel_offsets().into_iter().enumerate() {
            let from_com = turn.apply(offset) - com;
            let ground = c.com_velocity + cross(c.omega, from_com);
            let (g_along, g_across) = (ground.dot(&along), ground.dot(&across));
            let wheel = &mut self.wheels[i];
            let step = match self.demand {
                // Ideal velocity tracking: the wheel turns at the speed asked.
                WheelDemand::Speed(speeds) => self.tyres[i].held(speeds[i], g_along, g_across),
                WheelDemand::Duty(_) => {
                    self.tyres[i].step(wheel.omega, torques[i], g_along, g_across, dt)
                }
            };
            wheel.omega = step.omega;
            wheel.angle += step.mean_omega * dt;
            wheel.torque = torques[i];
            wheel.slip_velocity = step.slip_velocity;
            let [slip_along, slip_across] = step.slip_velocity;
            // The largest slip so far only changes where this one may be larger.
            if !within(slip_along, slip_across, self.max_slip_m_per_s) {
                self.max_slip_m_per_s = self.max_slip_m_per_s.max(step.slip());
            }
            let f = step.force_along * along + step.force_across * across;
            force += f;
            torque += from_com.perp(&f);
        }
        let caster_from_com = turn.apply(Vec2::new(self.robot.caster_x_m, 0.0)) - com;
        let caster_v = c.com_velocity + cross(c.omega, caster_from_com);
        let f = self.caster_force(caster_v);
        force += f;
        torque += caster_from_com.perp(&f);

        // Symplectic Euler, as rapier integrates a free body.
        let com_velocity = c.com_velocity + force * (dt / self.robot.mass_kg);
        let omega = c.omega + torque * (dt / self.robot.inertia());
        let com_position = c.pose.position() + com + com_velocity * dt;
        let theta = theta + omega * dt;
        let turned = Rotation::of(theta);
        let base = com_position - turned.apply(Vec2::new(self.robot.com_x_m, 0.0));
        self.turn_at = (theta, turned);
        self.chassis = Chassis {
            pose: Pose::new(base.x, base.y, theta),
            com_velocity,
            omega,
        };
    }

    /// One tick under the rolling constraint (slip off).
    fn tick_rolling(&mut self, torques: [f64; 2]) {
        let dt = self.dt;
        let r = self.robot.wheel_radius_m;
        let h = self.robot.track_m / 2.0;
        let c = self.chassis;
        let theta = c.pose.theta;
        let turn = Rotation::of(theta);
        let along = turn.apply(Vec2::x());
        let caster_offset = turn.apply(Vec2::new(self.robot.caster_x_m, 0.0));
        // Forward speed of base_link and yaw rate.
        let mut v = self.forward_speed(&c);
        let mut omega = c.omega;
        match self.demand {
            WheelDemand::Speed(speeds) => {
                v = r * (speeds[0] + speeds[1]) / 2.0;
                omega = r * (speeds[0] - speeds[1]) / (2.0 * h);
            }
            WheelDemand::Duty(_) => {
                let m = self.robot.mass_kg;
                let d = self.robot.com_x_m;
                let j = if self.spec.wheel_inertia {
                    self.robot.wheel_inertia_kg_m2
                } else {
                    0.0
                };
                // The caster's drag along the heading, and its moment about the axle.
                let caster_v = v * along + cross(omega, caster_offset);
                let caster = self.caster_force(caster_v);
                let force = (torques[0] + torques[1]) / r + caster.dot(&along);
                let moment = (torques[0] - torques[1]) * h / r + caster_offset.perp(&caster);
                let mass = m + 2.0 * j / (r * r);
                let inertia = self.robot.inertia() + m * d * d + 2.0 * j * h * h / (r * r);
                v += dt * (force + m * d * omega * omega) / mass;
                omega += dt * (moment - m * d * v * omega) / inertia;
            }
        }
        let pose = arc_step(c.pose, v, omega, dt);
        let turned = Rotation::of(pose.theta);
        let com_velocity = v * turned.apply(Vec2::x())
            + cross(omega, turned.apply(Vec2::new(self.robot.com_x_m, 0.0)));
        self.chassis = Chassis {
            pose,
            com_velocity,
            omega,
        };
        let spins = wheel_speeds(v, omega, r, h);
        for (w, (spin, torque)) in self.wheels.iter_mut().zip(spins.into_iter().zip(torques)) {
            w.omega = spin;
            w.angle += spin * dt;
            w.torque = torque;
            w.slip_velocity = [0.0, 0.0];
        }
    }

    /// One rapier step: move the chassis along the path integrated since the last step,
    /// let rapier resolve contacts, and take their effect back into the integrated state.
    fn rigid_body_step(&mut self, scene: &mut Scene) {
        let before = self.chassis_at_step;
        let after = self.chassis;
        let t = self.tick as f64 * self.dt;
        let contact = scene.drive_chassis(before.pose, after.pose, self.robot.com_x_m, t);
        let touched = contact.is_some();
        let (pose, contact_dv, contact_dw) = contact
            .map_or((after.pose, Vec2::zeros(), 0.0), |c| {
                (c.pose, c.com_dv, c.dw)
            });
        self.chassis = Chassis {
            pose,
            com_velocity: after.com_velocity + contact_dv,
            omega: after.omega + contact_dw,
        };
        self.chassis_at_step = self.chassis;
        if !self.spec.slip && touched {
            // Rolling constraint: no side slip survives a contact either.
            let theta = pose.theta;
            let v = self.forward_speed(&self.chassis);
            self.chassis.com_velocity =
                v * rotate(theta, Vec2::x()) + cross(self.chassis.omega, self.com_offset(theta));
        }
    }
}

impl Plant for PhysicsPlant {
    fn command(&mut self, v: f64, w: f64) {
        self.firmware.set_command(v, w);
    }

    fn step(&mut self, _dt: f64, scene: Option<&mut Scene>) {
        let scene = scene.expect("the loop lends a scene to every dynamic plant");
        if self.tick.is_multiple_of(self.pid_ticks) {
            let measured = self.wheels.map(|w| self.encoder.read(w.angle));
            self.demand = self
                .firmware
                .cycle(self.dt * self.pid_ticks as f64, measured);
        }
        let torques = self.motor_torques();
        if self.spec.slip {
            self.tick_slipping(torques);
        } else {
            self.tick_rolling(torques);
        }
        self.tick += 1;
        if self.tick.is_multiple_of(self.rigid_body_ticks) {
            self.rigid_body_step(scene);
        }
        // Odometry follows the encoders every tick; how old the pose the host reads is,
        // is the link's business (`link.rs`).
        self.odometry
            .update(self.wheels.map(|w| self.encoder.read(w.angle)));
    }

    fn pose_in_world(&self) -> Pose {
        self.chassis.pose
    }

    fn pose_in_odom(&self) -> Pose {
        self.odometry.pose()
    }

    fn max_slip_m_per_s(&self) -> f64 {
        self.max_slip_m_per_s
    }

    fn wheels(&self) -> Option<[WheelTelemetry; 2]> {
        let (v_sp, w_sp) = self.firmware.setpoints();
        let h = self.robot.track_m / 2.0;
        let r = self.robot.wheel_radius_m;
        let targets = wheel_speeds(v_sp, w_sp, r, h);
        Some([0, 1].map(|i| WheelTelemetry {
            target_omega: targets[i],
            omega: self.wheels[i].omega,
            torque: self.wheels[i].torque,
            slip: slip_speed(self.wheels[i].slip_velocity),
        }))
    }
}
