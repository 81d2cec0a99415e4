//! A plant as a registry knows it: its name, what it can do, and how to build one from
//! its own spec and the robot's.
//!
//! What a plant can do is said by named capabilities, each asked where it is meant: the
//! world gives a plant with a link its `[link]` (the kinematic plant, the paper's ideal
//! robot, has none), the loop reads the pose in SIP units only through a link, a plant
//! that moves a dynamic chassis gets one in the scene, and a sweep compares a plant's
//! errors with the paper's table for its kind of robot.

use super::Plant;
use crate::names::PlantName;
use crate::pose::Pose;
use crate::robot::{DynamicsSpec, RobotSpec};
use crate::spec::identified::IdentifiedSpec;
use std::panic::RefUnwindSafe;
use std::sync::Arc;

/// Which of the paper's tables a plant's errors compare with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PaperTable {
    /// Table 1: the real Pioneer 2DX on the circle (max error after settling).
    Table1,
    /// Table 2: the paper's simulation of the ideal unicycle (the error between samples).
    Table2,
}

/// What a plant can do, each capability asked where it is meant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct PlantCapabilities {
    /// It sits behind the host–robot link: its pose reaches the tracker in SIPs (in SIP
    /// units, with `sip_resolution`), its commands go over the serial line (`[link]`).
    /// Without one the link is ideal: a fresh pose and no delay.
    pub has_link: bool,
    /// It runs the onboard firmware's servo every `dynamics.pid_period_s`, which must
    /// then be a whole number of ticks.
    pub has_servo: bool,
    /// It moves a dynamic chassis in the scene: it collides, pushes and is pushed, its
    /// tyres slip and its odometry drifts from the truth.
    pub has_dynamic_chassis: bool,
    /// The paper's table its errors compare with.
    pub paper_table: PaperTable,
}

impl PlantCapabilities {
    /// The paper's ideal unicycle: no link, no servo, a kinematic body.
    pub const IDEAL: PlantCapabilities = PlantCapabilities {
        has_link: false,
        has_servo: false,
        has_dynamic_chassis: false,
        paper_table: PaperTable::Table2,
    };

    /// A robot like the paper's: link, servo, a dynamic chassis, compared with Table 1.
    pub const ROBOT: PlantCapabilities = PlantCapabilities {
        has_link: true,
        has_servo: true,
        has_dynamic_chassis: true,
        paper_table: PaperTable::Table1,
    };

    /// The RunReport figure that compares with the paper's table: the max error on a
    /// robot (beside Table 1); on the ideal unicycle, whose error at the sampling
    /// instants is round-off, the error between samples (beside Table 2).
    pub fn compared_field(self) -> &'static str {
        match self.paper_table {
            PaperTable::Table1 => "max_error_m",
            PaperTable::Table2 => "inter_sample_max_error_m",
        }
    }
}

/// The tick clock a plant runs on: the tick and the periods that are whole numbers of it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clock {
    /// The tick, s.
    pub dt: f64,
    /// Ticks per rapier step.
    pub rigid_body_ticks: u64,
    /// Ticks per servo cycle.
    pub pid_ticks: u64,
}

/// What a plant is built from: where it starts, its clock, the robot's body, and the
/// specs of the dynamic plants (each plant reads its own).
#[derive(Debug, Clone, Copy)]
pub struct PlantContext<'a> {
    /// base_link's pose in the world at t = 0.
    pub start: Pose,
    /// The tick clock.
    pub clock: Clock,
    /// The robot's body.
    pub robot: &'a RobotSpec,
    /// Drive train, firmware and the switch of each effect.
    pub dynamics: &'a DynamicsSpec,
    /// The identified plant's parameters.
    pub identified: &'a IdentifiedSpec,
}

type Build = dyn Fn(&PlantContext<'_>) -> Box<dyn Plant> + Send + Sync + RefUnwindSafe;

/// One plant of a registry.
#[derive(Clone)]
pub struct PlantEntry {
    name: PlantName,
    about: String,
    capabilities: PlantCapabilities,
    build: Arc<Build>,
}

impl std::fmt::Debug for PlantEntry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PlantEntry")
            .field("name", &self.name)
            .field("capabilities", &self.capabilities)
            .finish()
    }
}

impl PlantEntry {
    /// A plant named `name` that can do what `capabilities` say; `build` makes one.
    pub fn new(
        name: PlantName,
        about: impl Into<String>,
        capabilities: PlantCapabilities,
        build: impl Fn(&PlantContext<'_>) -> Box<dyn Plant> + Send + Sync + RefUnwindSafe + 'static,
    ) -> Self {
        Self {
            name,
            about: about.into(),
            capabilities,
            build: Arc::new(build),
        }
    }

    /// The plant's name.
    pub fn name(&self) -> &PlantName {
        &self.name
    }

    /// One line on what it is.
    pub fn about(&self) -> &str {
        &self.about
    }

    /// What it can do.
    pub fn capabilities(&self) -> PlantCapabilities {
        self.capabilities
    }

    /// A plant at the start of a run.
    pub fn build(&self, context: &PlantContext<'_>) -> Box<dyn Plant> {
        (self.build)(context)
    }
}
