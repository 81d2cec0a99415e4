//! The Pioneer 2DX as numbers, each with where it comes from.
//!
//! [`RobotSpec`] is the body (world file table `[robot]`); [`DynamicsSpec`] is the
//! drive train and firmware, with a switch for each unmodelled effect of the paper
//! (table `[dynamics]`). Both default to the Pioneer 2DX; a world file overrides any field.
//!
//! Frames: `base_link` is the midpoint between the drive wheels, x forward, y left.

use crate::spec::check::{non_negative, positive, range, within, SpecError};

use serde::{Deserialize, Serialize};

/// PWM pulse width for 100 % duty: "pulse-width is proportional 0-500 for 0-100% of the
/// duty cycle" (Pioneer 2/3 AROS manual, "PID Controls").
pub const PWM_FULL_SCALE: f64 = 500.0;

/// Standard gravity, m/s².
pub const GRAVITY: f64 = 9.80665;

/// The world file's `[robot]` table: the robot's body, the Pioneer 2DX by default.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct RobotSpec {
    /// Total mass, kg. The maker gives 9 kg for the Pioneer 2DX base (Stage's model
    /// uses an estimated 15 kg); the paper's robot also carries a SICK LMS200, 4.5 kg by
    /// SICK's data sheet. We take 9 + 4.5 = 13.5 kg: the robot the paper drove.
    #[schemars(range(min = crate::spec::check::range::MASS_KG.0, max = crate::spec::check::range::MASS_KG.1))]
    pub mass_kg: f64,
    /// Yaw inertia about the centre of mass, kg·m². `None`: a uniform plate of the
    /// chassis footprint, m(l² + w²)/12.
    #[schemars(range(min = crate::spec::check::range::INERTIA_KG_M2.0, max = crate::spec::check::range::INERTIA_KG_M2.1))]
    pub inertia_kg_m2: Option<f64>,
    /// Chassis footprint, m: 0.44 × 0.38 (Stage `pioneer2dx` model, from the maker).
    #[schemars(range(min = crate::spec::check::range::BODY_M.0, max = crate::spec::check::range::BODY_M.1))]
    pub length_m: f64,
    /// Chassis width, across base_link's y, m (see `length_m`).
    #[schemars(range(min = crate::spec::check::range::BODY_M.0, max = crate::spec::check::range::BODY_M.1))]
    pub width_m: f64,
    /// Chassis centre ahead of base_link, m: −0.04 (Stage's `origin [-0.04 0 0 0]`).
    #[schemars(range(min = crate::spec::check::range::OFFSET_M.0, max = crate::spec::check::range::OFFSET_M.1))]
    pub body_offset_x_m: f64,
    /// Centre of mass ahead of base_link, m. Estimate: a little behind the axle so the
    /// rear caster carries load (−0.03 m puts 15 % of the weight on it).
    #[schemars(range(min = crate::spec::check::range::OFFSET_M.0, max = crate::spec::check::range::OFFSET_M.1))]
    pub com_x_m: f64,
    /// Drive wheel radius, m: 16.5 cm diameter tyres (maker).
    #[schemars(range(min = crate::spec::check::range::WHEEL_RADIUS_M.0, max = crate::spec::check::range::WHEEL_RADIUS_M.1))]
    pub wheel_radius_m: f64,
    /// Distance between the wheels' contact points, m: 330 mm (the paper).
    #[schemars(range(min = crate::spec::check::range::BODY_M.0, max = crate::spec::check::range::BODY_M.1))]
    pub track_m: f64,
    /// Rear caster contact ahead of base_link, m: −0.20 (estimate from the chassis
    /// outline: the caster sits near the rear edge, −0.04 − 0.22 + 0.06).
    #[schemars(extend("minimum" = crate::spec::check::range::OFFSET_M.0, "exclusiveMaximum" = 0))]
    pub caster_x_m: f64,
    /// Spin inertia of one wheel as the motor sees it at the wheel, kg·m²: the tyre and
    /// hub (≈ 0.3 kg, ½ m r² ≈ 1.0e-3) plus the motor rotor through the gearbox (a
    /// Pittman GM9236-class rotor ≈ 7e-6 kg·m² × 19.7² ≈ 2.7e-3). Total ≈ 3.7e-3.
    #[schemars(range(min = crate::spec::check::range::WHEEL_INERTIA_KG_M2.0, max = crate::spec::check::range::WHEEL_INERTIA_KG_M2.1))]
    pub wheel_inertia_kg_m2: f64,
    /// Encoder ticks per wheel revolution: 500-line encoders, ×4 quadrature, 19.7:1
    /// gearbox ⇒ 39 400 (≈ 76 ticks/mm at the rim; ARCOS's TicksMM for the P2DX).
    #[schemars(range(min = 1))]
    pub encoder_ticks_per_rev: u32,
}

impl Default for RobotSpec {
    fn default() -> Self {
        Self::pioneer_2dx()
    }
}

impl RobotSpec {
    /// The Pioneer 2DX carrying the paper's SICK LMS200 (each value's source on its field).
    pub const fn pioneer_2dx() -> Self {
        Self {
            mass_kg: 13.5,
            inertia_kg_m2: None,
            length_m: 0.44,
            width_m: 0.38,
            body_offset_x_m: -0.04,
            com_x_m: -0.03,
            wheel_radius_m: 0.0825,
            track_m: 0.33,
            caster_x_m: -0.20,
            wheel_inertia_kg_m2: 3.7e-3,
            encoder_ticks_per_rev: 39_400,
        }
    }

    /// Yaw inertia about the centre of mass, kg·m².
    pub fn inertia(&self) -> f64 {
        self.inertia_kg_m2
            .unwrap_or(self.mass_kg * (self.length_m.powi(2) + self.width_m.powi(2)) / 12.0)
    }

    /// Static normal loads (N): (each drive wheel, caster), from the moment balance of
    /// the weight about the axle. No load transfer (the model is planar).
    pub fn normal_loads(&self) -> (f64, f64) {
        let weight = self.mass_kg * GRAVITY;
        let caster = (weight * self.com_x_m / self.caster_x_m).clamp(0.0, weight);
        ((weight - caster) / 2.0, caster)
    }

    /// Encoder ticks per metre of rim travel.
    pub fn ticks_per_m(&self) -> f64 {
        f64::from(self.encoder_ticks_per_rev) / (std::f64::consts::TAU * self.wheel_radius_m)
    }
}

/// The drive train, the firmware, and a switch for each effect the paper's controller
/// ignores. Off means ideal: no torque limit, no slip (rolling without slipping),
/// massless wheels, no firmware ramps or speed limits, ideal velocity tracking in place of
/// the PID, exact encoders, no caster drag. (The host–robot link has its own table,
/// `[link]`: `spec/link.rs`.) All off is the unicycle.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct DynamicsSpec {
    /// Motor torque saturates at the wheel.
    pub torque_limit: bool,
    /// Stall torque at the wheel, N·m: a Pittman GM9236-class 12 V motor stalls near
    /// 0.2 N·m; × 19.7 gearbox × ≈ 70 % efficiency ⇒ ≈ 2.8 N·m.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub stall_torque_nm: f64,
    /// Wheel speed at which the available torque falls to zero, rad/s (the motor's
    /// no-load speed through the gearbox, ≈ 6000 rpm / 19.7 ≈ 32 rad/s, 2.6 m/s at the
    /// rim). 0 keeps the limit flat.
    #[schemars(range(min = 0.0))]
    pub no_load_speed_rad_s: f64,

    /// Tyres slip: forces from slip velocities inside the friction circle. Off: the
    /// wheels roll without slipping and traction is unlimited.
    pub slip: bool,
    /// Tyre–floor friction coefficient: rubber on vinyl or sealed concrete, 0.6–0.8.
    #[schemars(range(min = 0.0))]
    pub mu: f64,
    /// Slip stiffness, N per m/s of slip velocity, longitudinal and lateral: the
    /// force-dependent-slip model of ODE/Gazebo (slip = 1/stiffness). 1000 N·s/m gives
    /// 1 cm/s of slip under 10 N of traction.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub tyre_stiffness_n_s_per_m: f64,

    /// Wheels have spin inertia (`RobotSpec::wheel_inertia_kg_m2`).
    pub wheel_inertia: bool,

    /// The firmware's ramps and top speeds.
    pub accel_limits: bool,
    /// TransAcc = TransDecel = 300 mm/s²: the AROS manual's FLASH defaults (Pioneer 2/3
    /// H8-series manual, "Updating and Reconfiguring AROS").
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub trans_acc_m_s2: f64,
    /// TransDecel, m/s² (see `trans_acc_m_s2`).
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub trans_decel_m_s2: f64,
    /// RotAcc = RotDecel = 100 °/s²: the firmware default as Pioneer users' configurations
    /// report it (no vendor table at hand), and the acceleration bound of Martins'
    /// DiffSteer model of the Pioneer.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub rot_acc_rad_s2: f64,
    /// RotDecel, rad/s² (see `rot_acc_rad_s2`).
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub rot_decel_rad_s2: f64,
    /// Top speeds. RotVelMax = 100 °/s: the firmware default as Pioneer users'
    /// configurations and the ROS p2os driver report it, and the turn-rate bound of
    /// Martins' DiffSteer model. TransVelMax = 1500 mm/s: the firmware's default (750 by
    /// the same reports) is below the 800 mm/s the paper drove and the 1.2 m/s of its
    /// catch-up, so its robot had it raised (SETV); the P2DX's rated top speed is 1.6 m/s.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub trans_vel_max_m_s: f64,
    /// RotVelMax, rad/s (see `trans_vel_max_m_s`).
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub rot_vel_max_rad_s: f64,

    /// The onboard PID. Off: the wheels turn at exactly the speeds asked of them.
    pub pid: bool,
    /// Servo period, s (must be a whole number of physics ticks). ARCOS servos the
    /// motors every 5 ms (assumed; not in the sources at hand).
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub pid_period_s: f64,
    /// The firmware gains (Pioneer 3 manual defaults) in firmware units; see
    /// `plant/firmware.rs` for how they map onto torques.
    #[schemars(range(min = 0.0))]
    pub trans_kp: f64,
    /// TransKv: the translation PID's gain on the speed error (its D term).
    #[schemars(range(min = 0.0))]
    pub trans_kv: f64,
    /// TransKi: the translation PID's gain on the accumulated position error (its I term).
    #[schemars(range(min = 0.0))]
    pub trans_ki: f64,
    /// RotKp: the rotation PID's gain on the position error (its P term).
    #[schemars(range(min = 0.0))]
    pub rot_kp: f64,
    /// RotKv: the rotation PID's gain on the speed error (its D term).
    #[schemars(range(min = 0.0))]
    pub rot_kv: f64,
    /// RotKi: the rotation PID's gain on the accumulated position error (its I term).
    #[schemars(range(min = 0.0))]
    pub rot_ki: f64,
    /// PWM counts (of the 500 of full duty) per firmware output unit. Not published:
    /// fitted to Table 1 (README, "Calibration"), 0.016; see `plant/firmware.rs`.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub pwm_per_unit: f64,
    /// The firmware's PwmMax: the largest pulse width it drives, counts of 500 (the
    /// default is not in the sources at hand: full duty).
    #[schemars(extend("exclusiveMinimum" = 0, "maximum" = PWM_FULL_SCALE))]
    pub pwm_max: f64,
    /// The firmware's clamp on each mode's position error, encoder counts. Not
    /// published: fitted to Table 1, 21 counts (0.28 mm of wheel travel); see
    /// `plant/firmware.rs`.
    #[schemars(range(min = 0.0))]
    pub following_error_limit_counts: f64,
    /// The firmware's clamp on each mode's accumulated position error, counts (not
    /// published). Unset: the I term is held within what the P term can give at the
    /// following-error limit (`plant/firmware.rs`).
    #[schemars(range(min = 0.0))]
    pub integral_limit_counts: Option<f64>,

    /// The motors are voltage-driven: the back-EMF takes its share of the duty. Off: a
    /// current-driven motor, torque proportional to duty.
    pub back_emf: bool,
    /// Drivetrain friction in each wheel's motor and gearbox.
    pub drivetrain_friction: bool,
    /// Coulomb friction at the wheel, N·m. Estimate: a Pittman GM9236-class motor's
    /// no-load current (≈ 0.25 A) times its torque constant (≈ 0.02 N·m/A), through the
    /// 19.7:1 gearbox, ≈ 0.1 N·m; fitted to Table 1, 0.05 N·m.
    #[schemars(range(min = 0.0))]
    pub coulomb_friction_nm: f64,
    /// Viscous friction at the wheel, N·m per rad/s (estimate: 2 % of the back-EMF's own
    /// drag, stall torque / no-load speed).
    #[schemars(range(min = 0.0))]
    pub viscous_friction_nm_s: f64,

    /// Commands arrive in the firmware's units: V in whole mm/s, W in whole °/s (the
    /// ARCOS VEL and RVEL commands take integer arguments).
    pub command_resolution: bool,

    /// Encoders count whole ticks; off: exact wheel angles.
    pub encoder_quantisation: bool,

    /// The host reads the pose in the SIP's integer units (0.84 mm, 2π/4096 rad on a P2DX:
    /// `sensors/sip.rs`); off: in full precision.
    pub sip_resolution: bool,
    /// Rolling resistance of the rear caster.
    pub caster_drag: bool,
    /// Rolling-resistance coefficient of a small hard caster on a hard floor, 0.02–0.05.
    #[schemars(range(min = 0.0))]
    pub caster_rolling_coeff: f64,
}

impl Default for DynamicsSpec {
    fn default() -> Self {
        Self::pioneer_2dx()
    }
}

impl DynamicsSpec {
    /// The Pioneer 2DX's drive train and firmware, every effect on (each value's source on
    /// its field).
    pub const fn pioneer_2dx() -> Self {
        Self {
            torque_limit: true,
            stall_torque_nm: 2.8,
            no_load_speed_rad_s: 32.0,
            slip: true,
            mu: 0.7,
            tyre_stiffness_n_s_per_m: 1000.0,
            wheel_inertia: true,
            accel_limits: true,
            trans_acc_m_s2: 0.3,
            trans_decel_m_s2: 0.3,
            rot_acc_rad_s2: 100.0 * std::f64::consts::PI / 180.0,
            rot_decel_rad_s2: 100.0 * std::f64::consts::PI / 180.0,
            trans_vel_max_m_s: 1.5,
            rot_vel_max_rad_s: 100.0 * std::f64::consts::PI / 180.0,
            pid: true,
            pid_period_s: 0.005,
            trans_kp: 15.0,
            trans_kv: 450.0,
            trans_ki: 4.0,
            rot_kp: 30.0,
            rot_kv: 200.0,
            rot_ki: 0.0,
            // Fitted to Table 1 by `tracksim calibrate` (README, "Calibration").
            pwm_per_unit: 0.016,
            pwm_max: 500.0,
            following_error_limit_counts: 21.0,
            integral_limit_counts: None,
            back_emf: true,
            drivetrain_friction: true,
            coulomb_friction_nm: 0.05,
            viscous_friction_nm_s: 0.002,
            command_resolution: true,
            encoder_quantisation: true,
            sip_resolution: true,
            caster_drag: true,
            caster_rolling_coeff: 0.03,
        }
    }

    /// Every effect off: the physics plant becomes the ideal unicycle.
    pub fn ideal() -> Self {
        Self {
            torque_limit: false,
            slip: false,
            wheel_inertia: false,
            accel_limits: false,
            pid: false,
            back_emf: false,
            drivetrain_friction: false,
            command_resolution: false,
            encoder_quantisation: false,
            sip_resolution: false,
            caster_drag: false,
            ..Self::pioneer_2dx()
        }
    }

    /// The switches by name, in a fixed order (for tables and `--set`).
    pub fn switches(&self) -> [(&'static str, bool); 11] {
        [
            ("torque_limit", self.torque_limit),
            ("slip", self.slip),
            ("wheel_inertia", self.wheel_inertia),
            ("accel_limits", self.accel_limits),
            ("pid", self.pid),
            ("back_emf", self.back_emf),
            ("drivetrain_friction", self.drivetrain_friction),
            ("command_resolution", self.command_resolution),
            ("encoder_quantisation", self.encoder_quantisation),
            ("sip_resolution", self.sip_resolution),
            ("caster_drag", self.caster_drag),
        ]
    }
}

impl RobotSpec {
    /// Checks that the body means something physically, naming a field as `[robot]` does.
    pub fn check(&self) -> Result<(), SpecError> {
        within("mass_kg", self.mass_kg, range::MASS_KG, "kg")?;
        if let Some(i) = self.inertia_kg_m2 {
            within("inertia_kg_m2", i, range::INERTIA_KG_M2, "kg·m²")?;
        }
        within("length_m", self.length_m, range::BODY_M, "m")?;
        within("width_m", self.width_m, range::BODY_M, "m")?;
        within(
            "body_offset_x_m",
            self.body_offset_x_m,
            range::OFFSET_M,
            "m",
        )?;
        within("com_x_m", self.com_x_m, range::OFFSET_M, "m")?;
        within(
            "wheel_radius_m",
            self.wheel_radius_m,
            range::WHEEL_RADIUS_M,
            "m",
        )?;
        within("track_m", self.track_m, range::BODY_M, "m")?;
        if within("caster_x_m", self.caster_x_m, range::OFFSET_M, "m")? >= 0.0 {
            return Err(SpecError::new(
                "caster_x_m",
                "the rear caster must be behind the axle (< 0)",
            ));
        }
        if self.com_x_m > 0.0 || self.com_x_m < self.caster_x_m {
            return Err(SpecError::new(
                "com_x_m",
                "the centre of mass must lie between the caster and the axle",
            ));
        }
        within(
            "wheel_inertia_kg_m2",
            self.wheel_inertia_kg_m2,
            range::WHEEL_INERTIA_KG_M2,
            "kg·m²",
        )?;
        if self.encoder_ticks_per_rev == 0 {
            return Err(SpecError::new(
                "encoder_ticks_per_rev",
                "must be at least 1",
            ));
        }
        Ok(())
    }
}

impl DynamicsSpec {
    /// Checks every parameter, naming a field as `[dynamics]` does.
    pub fn check(&self) -> Result<(), SpecError> {
        positive("stall_torque_nm", self.stall_torque_nm)?;
        non_negative("no_load_speed_rad_s", self.no_load_speed_rad_s)?;
        non_negative("mu", self.mu)?;
        positive("tyre_stiffness_n_s_per_m", self.tyre_stiffness_n_s_per_m)?;
        positive("trans_acc_m_s2", self.trans_acc_m_s2)?;
        positive("trans_decel_m_s2", self.trans_decel_m_s2)?;
        positive("rot_acc_rad_s2", self.rot_acc_rad_s2)?;
        positive("rot_decel_rad_s2", self.rot_decel_rad_s2)?;
        positive("trans_vel_max_m_s", self.trans_vel_max_m_s)?;
        positive("rot_vel_max_rad_s", self.rot_vel_max_rad_s)?;
        for (field, gain) in [
            ("trans_kp", self.trans_kp),
            ("trans_kv", self.trans_kv),
            ("trans_ki", self.trans_ki),
            ("rot_kp", self.rot_kp),
            ("rot_kv", self.rot_kv),
            ("rot_ki", self.rot_ki),
        ] {
            non_negative(field, gain)?;
        }
        positive("pwm_per_unit", self.pwm_per_unit)?;
        if positive("pwm_max", self.pwm_max)? > PWM_FULL_SCALE {
            return Err(SpecError::new(
                "pwm_max",
                format!(
                    "must be at most {PWM_FULL_SCALE} (full duty), got {}",
                    self.pwm_max
                ),
            ));
        }
        non_negative(
            "following_error_limit_counts",
            self.following_error_limit_counts,
        )?;
        if let Some(limit) = self.integral_limit_counts {
            non_negative("integral_limit_counts", limit)?;
        }
        non_negative("coulomb_friction_nm", self.coulomb_friction_nm)?;
        non_negative("viscous_friction_nm_s", self.viscous_friction_nm_s)?;
        non_negative("caster_rolling_coeff", self.caster_rolling_coeff)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pioneer_has_every_effect_on_and_the_ideal_none() {
        assert!(DynamicsSpec::pioneer_2dx()
            .switches()
            .iter()
            .all(|(_, on)| *on));
        assert!(DynamicsSpec::ideal().switches().iter().all(|(_, on)| !on));
    }
}
