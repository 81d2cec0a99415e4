//! The world file as written: TOML, SI units, unknown fields rejected.
//!
//! These types mirror the file one-to-one; [`super::World`] is what the simulation uses,
//! built from them by validation. Keeping the two apart lets the file stay friendly
//! (optional tables, defaults) while the simulation sees only checked values.

use super::geometry::{BoxSpec, WallSpec};
use crate::avoid::AvoidSpec;
use crate::control::{KanayamaGains, PointAheadGains, PurePursuitGains, TrackerKind};
use crate::reference::Direction;
use crate::robot::{DynamicsSpec, RobotSpec};
use crate::sensors::laser::LaserSpec;
use crate::spec::identified::IdentifiedSpec;
use crate::spec::link::LinkSpec;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Deserialize, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct WorldFile {
    /// One line shown by `tracksim worlds`.
    #[serde(default)]
    pub description: String,
    /// Simulated time, s.
    pub duration: f64,
    /// Seed for everything random in the run.
    #[serde(default)]
    pub seed: u64,
    pub start: StartFile,
    pub reference: ReferenceFile,
    pub tracker: TrackerFile,
    #[serde(default)]
    pub plant: PlantFile,
    /// The robot's body; defaults to the Pioneer 2DX.
    #[serde(default)]
    pub robot: RobotSpec,
    /// Drive train, firmware and the switch of each effect; defaults to the Pioneer 2DX.
    #[serde(default)]
    pub dynamics: DynamicsSpec,
    /// The host–robot link (`spec/link.rs`; the model: `plant/link.rs`); defaults to ARIA's
    /// chained cycle at 38400 baud.
    #[serde(default)]
    pub link: LinkSpec,
    /// The identified plant's parameter set (`spec/identified.rs`).
    #[serde(default)]
    pub identified: IdentifiedSpec,
    /// A map_server map (`world/occupancy.rs`), with walls and boxes or without.
    pub map: Option<MapFile>,
    #[serde(default)]
    pub walls: Vec<WallSpec>,
    #[serde(default)]
    pub boxes: Vec<BoxSpec>,
    /// The LMS200, if the robot carries one.
    pub laser: Option<LaserSpec>,
    /// The field-force avoider on the laser's scans, if on.
    pub avoid: Option<AvoidSpec>,
    #[serde(default)]
    pub sim: SimFile,
    #[serde(default)]
    pub criteria: Criteria,
    #[serde(default)]
    pub metrics: SettleRule,
    /// The suite `tracksim check` runs of this world, when no flag says otherwise.
    #[serde(default, skip_serializing_if = "CheckFile::is_empty")]
    pub check: CheckFile,
}

/// `[check]`: the runs of this world that `tracksim check` makes, every seed on every
/// plant with every tracker; an empty list means the world's own value. `--seeds`,
/// `--plant` and `--tracker` replace these.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CheckFile {
    #[serde(default)]
    pub seeds: Vec<u64>,
    #[serde(default)]
    pub plants: Vec<PlantKind>,
    #[serde(default)]
    pub trackers: Vec<crate::control::TrackerKind>,
}

impl CheckFile {
    pub fn is_empty(&self) -> bool {
        self.seeds.is_empty() && self.plants.is_empty() && self.trackers.is_empty()
    }
}

/// `[map] yaml = "…"`: a map_server YAML, relative to the world file.
#[derive(Debug, Clone, Deserialize, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MapFile {
    pub yaml: String,
    /// The map's occupied cells merged into rectangles, read from `yaml` when the world
    /// loads and kept here, so that the resolved world needs no file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub loaded: Option<super::occupancy::MapRects>,
}

/// Robot start pose in the world frame: m, m, rad.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct StartFile {
    pub x: f64,
    pub y: f64,
    pub theta: f64,
}

/// Exactly one of `[reference.line]`, `[reference.circle]`, `[reference.waypoints]`,
/// `[reference.csv]`, `[reference.pose]`.
#[derive(Debug, Clone, Deserialize, Serialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ReferenceFile {
    Line {
        /// Start point A, m.
        #[serde(deserialize_with = "crate::spec::exact::array")]
        a: [f64; 2],
        /// End point B, m.
        #[serde(deserialize_with = "crate::spec::exact::array")]
        b: [f64; 2],
        /// Vref, m/s.
        vref: f64,
        freeze_at: Option<f64>,
        /// ε for finishing once the line has stopped, m (see `Reference::stop_epsilon`).
        #[serde(default = "stop_epsilon")]
        epsilon: f64,
    },
    /// A polyline through the points at constant speed; corners are not rounded.
    Waypoints {
        /// At least two, m; no two in a row equal.
        #[serde(deserialize_with = "crate::spec::exact::arrays")]
        points: Vec<[f64; 2]>,
        /// Vref, m/s, along the path.
        vref: f64,
        freeze_at: Option<f64>,
        #[serde(default = "stop_epsilon")]
        epsilon: f64,
    },
    /// Timed positions from a CSV file of `t, x, y` rows (s, m, m), straight between rows.
    Csv {
        /// The CSV, relative to the world file (to the working directory for a world
        /// given as text).
        file: String,
        /// The rows, read from `file` when the world loads and kept here, so that the
        /// resolved world (a log's metadata, a sweep's points) needs no file.
        #[serde(
            default,
            skip_serializing_if = "Option::is_none",
            deserialize_with = "crate::spec::exact::option_arrays"
        )]
        samples: Option<Vec<[f64; 3]>>,
        #[serde(default = "stop_epsilon")]
        epsilon: f64,
    },
    Circle {
        #[serde(deserialize_with = "crate::spec::exact::array")]
        center: [f64; 2],
        radius: f64,
        vref: f64,
        /// Polar angle of the first reference point, rad.
        #[serde(default)]
        start_angle: f64,
        #[serde(default = "ccw")]
        direction: Direction,
        freeze_at: Option<f64>,
        /// ε for finishing once the circle has frozen, m.
        #[serde(default = "stop_epsilon")]
        epsilon: f64,
    },
    Pose {
        x: f64,
        y: f64,
        /// θf, rad.
        theta_f: f64,
        /// ε, m.
        epsilon: f64,
    },
}

fn stop_epsilon() -> f64 {
    crate::reference::DEFAULT_STOP_EPSILON
}

fn ccw() -> Direction {
    Direction::Ccw
}

/// Which tracker runs, at what sample time, on which pose; the paper's gains at the top
/// (each in (0, 1)), every other tracker's gains in its own sub-table, defaulted.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TrackerFile {
    /// The tracker that drives the robot (`control::TrackerKind`); the paper's by default.
    #[serde(default)]
    pub kind: TrackerKind,
    /// The paper's kx, ky, kθ.
    pub kx: f64,
    pub ky: f64,
    pub ktheta: f64,
    /// To, s: the sample time of every tracker.
    pub to: f64,
    /// Which pose the tracker is given: the robot's odometry (as on the real robot) or
    /// the truth.
    #[serde(default)]
    pub pose_source: PoseSource,
    #[serde(default)]
    pub kanayama1990: KanayamaGains,
    #[serde(default)]
    pub pointahead: PointAheadGains,
    #[serde(default)]
    pub pure_pursuit: PurePursuitGains,
}

#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum PoseSource {
    #[default]
    Odometry,
    Truth,
}

impl PoseSource {
    pub fn name(self) -> &'static str {
        match self {
            PoseSource::Odometry => "odometry",
            PoseSource::Truth => "truth",
        }
    }

    fn parse(name: &str) -> Option<Self> {
        match name {
            "odometry" => Some(PoseSource::Odometry),
            "truth" => Some(PoseSource::Truth),
            _ => None,
        }
    }
}

#[derive(
    Debug,
    Clone,
    Copy,
    Default,
    PartialEq,
    Eq,
    PartialOrd,
    Ord,
    Deserialize,
    Serialize,
    schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum PlantKind {
    /// The ideal unicycle, stepped exactly.
    #[default]
    Kinematic,
    /// The Pioneer 2DX on rapier2d: chassis, tyres, motors, firmware, encoders.
    Physics,
    /// The identified velocity-input model of Martins et al. 2008, in the same scene.
    Identified,
}

impl PlantKind {
    pub fn name(self) -> &'static str {
        match self {
            PlantKind::Kinematic => "kinematic",
            PlantKind::Physics => "physics",
            PlantKind::Identified => "identified",
        }
    }

    fn parse(name: &str) -> Option<Self> {
        match name {
            "kinematic" => Some(PlantKind::Kinematic),
            "physics" => Some(PlantKind::Physics),
            "identified" => Some(PlantKind::Identified),
            _ => None,
        }
    }

    pub const NAMES: &'static str = "kinematic, physics, identified";

    /// Every plant, in a fixed order.
    pub const ALL: [PlantKind; 3] = [
        PlantKind::Kinematic,
        PlantKind::Physics,
        PlantKind::Identified,
    ];

    /// Whether the plant is a robot with firmware behind a serial link (the kinematic
    /// plant is the paper's ideal unicycle: no link, no SIP).
    pub fn has_firmware(self) -> bool {
        self != PlantKind::Kinematic
    }
}

impl std::fmt::Display for PlantKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The command line's and the sweep's way in: one place that reads a plant's name.
impl std::str::FromStr for PlantKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        PlantKind::parse(s).ok_or_else(|| format!("unknown plant `{s}` (known: {})", Self::NAMES))
    }
}

impl std::fmt::Display for PoseSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for PoseSource {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        PoseSource::parse(s)
            .ok_or_else(|| format!("unknown pose source `{s}` (known: odometry, truth)"))
    }
}

#[derive(Debug, Clone, Copy, Default, Deserialize, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PlantFile {
    #[serde(default)]
    pub kind: PlantKind,
}

#[derive(Debug, Clone, Copy, Deserialize, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SimFile {
    /// The tick of the simulation clock, s: the step of the wheel, tyre and motor
    /// model. To and the PID period must be whole numbers of ticks; the link's delays
    /// go to the nearest tick.
    #[serde(default = "default_dt")]
    pub dt: f64,
    /// The step of rapier's rigid-body solver (contacts, collisions), s, a whole number
    /// of ticks; the wheel model is sub-stepped at `dt` inside it.
    #[serde(default = "default_rigid_body_dt")]
    pub rigid_body_dt: f64,
}

fn default_dt() -> f64 {
    0.001
}

pub(super) fn default_rigid_body_dt() -> f64 {
    0.005
}

impl Default for SimFile {
    fn default() -> Self {
        Self {
            dt: default_dt(),
            rigid_body_dt: default_rigid_body_dt(),
        }
    }
}

/// Pass criteria; each one given is checked, each one left out is not.
#[derive(Debug, Clone, Copy, Default, PartialEq, Deserialize, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Criteria {
    /// Max sample-instant error after settling, before the reference stops, m.
    pub max_error_m: Option<f64>,
    /// RMS of the same samples, m.
    pub rms_error_m: Option<f64>,
    /// Max error between samples over the same interval, m.
    pub inter_sample_max_error_m: Option<f64>,
    /// Error at the last sample, m.
    pub final_error_m: Option<f64>,
    /// |θ − θref| at the last sample (θf for a pose target), rad.
    pub final_heading_error_rad: Option<f64>,
    /// Latest acceptable settle time, s.
    pub settle_time_s: Option<f64>,
    /// Error at the end of the run, once the reference has frozen, m.
    pub freeze_final_error_m: Option<f64>,
    /// Most sign changes of V allowed after the freeze (1 = may reverse once).
    pub freeze_max_v_sign_changes: Option<u32>,
    /// Most collisions (contacts started between the robot and a wall or box) allowed.
    pub max_collisions: Option<u32>,
    /// The robot must come within this distance (m) of the reference's end point, by
    /// truth, at some sampling instant.
    pub goal_tolerance_m: Option<f64>,
    /// The chassis must never come nearer than this to a wall or box, m (by truth).
    pub min_clearance_m: Option<f64>,
}

/// When the robot counts as having reached the path ("settled"); see `metrics.rs`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct SettleRule {
    /// The last this fraction of the tracking phase is taken as steady state.
    pub tail_fraction: f64,
    /// The steady-state band is this times the steady state's largest error…
    pub margin: f64,
    /// …but never below this many metres (the exact plant settles to round-off).
    pub floor_m: f64,
    /// The error must stay inside the band this long, s, for the robot to count as
    /// settled: a robot that starts on the path at rest first falls behind a moving
    /// reference, and that start-up is a transient too.
    pub hold_s: f64,
}

impl Default for SettleRule {
    fn default() -> Self {
        Self {
            tail_fraction: 0.25,
            margin: 1.05,
            floor_m: 1e-10,
            hold_s: 1.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_plants_name_is_one_spelling_everywhere() {
        // Point ids use Display, JSON uses serde, the command line FromStr.
        for kind in PlantKind::ALL {
            let json = serde_json::to_string(&kind).unwrap();
            assert_eq!(json, format!("\"{kind}\""));
            assert_eq!(kind.to_string().parse::<PlantKind>(), Ok(kind));
            assert!(PlantKind::NAMES.contains(kind.name()));
        }
        for source in [PoseSource::Odometry, PoseSource::Truth] {
            let json = serde_json::to_string(&source).unwrap();
            assert_eq!(json, format!("\"{source}\""));
            assert_eq!(source.to_string().parse::<PoseSource>(), Ok(source));
        }
    }
}
