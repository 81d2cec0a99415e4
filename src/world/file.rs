//! The world file as written: TOML, SI units, unknown fields rejected.
//!
//! These types mirror the file one-to-one; [`super::World`] is what the simulation uses,
//! built from them by validation. Keeping the two apart lets the file stay friendly
//! (optional tables, defaults) while the simulation sees only checked values.

use super::geometry::{BoxSpec, WallSpec};
use crate::avoid::AvoidSpec;
use crate::control::ControllerSpec;
use crate::control::PoseSource;
use crate::names::{PlantName, TrackerName};
use crate::reference::ReferenceFile;
use crate::robot::{DynamicsSpec, RobotSpec};
use crate::sensors::laser::LaserSpec;
use crate::spec::check::{finite, non_negative, positive, SpecError};
use crate::spec::identified::IdentifiedSpec;
use crate::spec::link::LinkSpec;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A world file, every table as written (or as built in code).
#[derive(Debug, Clone, Deserialize, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct WorldFile {
    /// One line shown by `tracksim worlds`.
    #[serde(default)]
    pub description: String,
    /// Simulated time, s.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub duration: f64,
    /// Seed for everything random in the run.
    #[serde(default)]
    pub seed: u64,
    /// The robot's start pose in the world frame (the odom frame's origin).
    pub start: StartFile,
    /// The reference trajectory to track.
    pub reference: ReferenceFile,
    /// The tracker, its sample time To, its gains and the pose it is given.
    pub tracker: TrackerFile,
    /// The plant the robot is; physics when absent.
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
    /// Fixed walls, `[[walls]]`: segments with a thickness.
    #[serde(default)]
    pub walls: Vec<WallSpec>,
    /// Boxes, `[[boxes]]`: rectangles, fixed or movable.
    #[serde(default)]
    pub boxes: Vec<BoxSpec>,
    /// The LMS200, if the robot carries one.
    pub laser: Option<LaserSpec>,
    /// Sensors of the registry beside the laser, `[sensors.NAME]`, each table with every
    /// default filled in once the world is checked; each is logged on `/sensors/NAME`.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    #[schemars(skip)]
    pub sensors: BTreeMap<String, toml::Value>,
    /// The field-force avoider on the laser's scans, if on.
    pub avoid: Option<AvoidSpec>,
    /// The simulation's tick and rapier's step.
    #[serde(default)]
    pub sim: SimFile,
    /// What the run must meet to pass; a criterion left out is not checked.
    #[serde(default)]
    pub criteria: Criteria,
    /// When the robot counts as having reached the path, for the error figures.
    #[serde(default)]
    pub metrics: SettleRule,
    /// The suite `tracksim check` runs of this world, when no flag says otherwise.
    #[serde(default, skip_serializing_if = "CheckFile::is_empty")]
    pub check: CheckFile,
    /// External controllers, `[controllers.NAME]`: programs of the user's in the loop over
    /// protocol v1, each then a tracker name of this world (`[tracker.external]` is the
    /// one named `external`). Run only when the command line allows it.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub controllers: BTreeMap<String, ControllerSpec>,
}

impl WorldFile {
    /// A world of `duration` seconds on `reference` with `tracker`, starting at the
    /// origin facing +x, every other table at its default (the Pioneer 2DX, no walls, no
    /// laser, no criteria): a start for a world built in code, checked with
    /// `World::from_spec`.
    pub fn new(duration: f64, reference: ReferenceFile, tracker: TrackerFile) -> Self {
        Self {
            description: String::new(),
            duration,
            seed: 0,
            start: StartFile {
                x: 0.0,
                y: 0.0,
                theta: 0.0,
            },
            reference,
            tracker,
            plant: PlantFile::default(),
            robot: RobotSpec::default(),
            dynamics: DynamicsSpec::default(),
            link: LinkSpec::default(),
            identified: IdentifiedSpec::default(),
            map: None,
            walls: Vec::new(),
            boxes: Vec::new(),
            laser: None,
            sensors: BTreeMap::new(),
            avoid: None,
            sim: SimFile::default(),
            criteria: Criteria::default(),
            metrics: SettleRule::default(),
            check: CheckFile::default(),
            controllers: BTreeMap::new(),
        }
    }
}

/// `[check]`: the runs of this world that `tracksim check` makes, every seed on every
/// plant with every tracker; an empty list means the world's own value. `--seeds`,
/// `--plant` and `--tracker` replace these.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CheckFile {
    /// The seeds to run.
    #[serde(default)]
    pub seeds: Vec<u64>,
    /// The plants to run on.
    #[serde(default)]
    pub plants: Vec<PlantName>,
    /// The trackers to run.
    #[serde(default)]
    pub trackers: Vec<TrackerName>,
}

impl CheckFile {
    /// Whether it asks for nothing (the world's own seed, plant and tracker).
    pub fn is_empty(&self) -> bool {
        self.seeds.is_empty() && self.plants.is_empty() && self.trackers.is_empty()
    }
}

/// `[map] yaml = "…"`: a map_server YAML, relative to the world file.
#[derive(Debug, Clone, Deserialize, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MapFile {
    /// The map_server YAML, relative to the world file.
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
    /// m.
    #[schemars(range(min = -crate::spec::check::MAX_COORDINATE_M, max = crate::spec::check::MAX_COORDINATE_M))]
    pub x: f64,
    /// m.
    #[schemars(range(min = -crate::spec::check::MAX_COORDINATE_M, max = crate::spec::check::MAX_COORDINATE_M))]
    pub y: f64,
    /// rad.
    pub theta: f64,
}

/// Which tracker runs, at what sample time, on which pose; the paper's gains at the top
/// (each in (0, 1)), every other tracker's gains in its own sub-table, defaulted.
#[derive(Debug, Clone, PartialEq, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TrackerFile {
    /// The tracker that drives the robot: a name of the registry; the paper's by default.
    #[serde(default)]
    pub kind: TrackerName,
    /// The paper's kx, ky, kθ.
    #[schemars(extend("exclusiveMinimum" = 0, "exclusiveMaximum" = 1))]
    pub kx: f64,
    /// ky.
    #[schemars(extend("exclusiveMinimum" = 0, "exclusiveMaximum" = 1))]
    pub ky: f64,
    /// kθ.
    #[schemars(extend("exclusiveMinimum" = 0, "exclusiveMaximum" = 1))]
    pub ktheta: f64,
    /// To, s: the sample time of every tracker.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub to: f64,
    /// Which pose the tracker is given: the robot's odometry (as on the real robot) or
    /// the truth.
    #[serde(default)]
    pub pose_source: PoseSource,
    /// Each tracker's own table, `[tracker.NAME]`, by name: read and checked through the
    /// registry's entry for NAME when the world loads (every registered tracker's, with
    /// its defaults, once the world is checked).
    #[serde(skip)]
    #[schemars(skip)]
    pub tables: BTreeMap<String, toml::Value>,
}

impl TrackerFile {
    /// `[tracker]` with the paper's gains kx = ky = kθ = 0.9 at `to`, the paper's
    /// tracker, on odometry: a start for a world built in code.
    pub fn paper(to: f64) -> Self {
        Self {
            kind: TrackerName::default(),
            kx: 0.9,
            ky: 0.9,
            ktheta: 0.9,
            to,
            pose_source: PoseSource::default(),
            tables: BTreeMap::new(),
        }
    }

    /// The paper's gains of the top of the table.
    pub fn paper_gains(&self) -> crate::control::LicGains {
        crate::control::LicGains {
            kx: self.kx,
            ky: self.ky,
            ktheta: self.ktheta,
        }
    }

    /// The settings of tracker `name` as a caption writes them: "kx = 0.9, ky = 0.9,
    /// kθ = 0.9". The paper's are the top of `[tracker]`; any other's are its table.
    pub fn describe(&self, name: &TrackerName) -> String {
        let value = if *name == TrackerName::SCAGLIA2010 {
            serde_json::to_value(self.paper_gains()).ok()
        } else {
            self.tables
                .get(name.as_str())
                .and_then(|t| serde_json::to_value(t).ok())
        };
        let Some(serde_json::Value::Object(fields)) = value else {
            return String::new();
        };
        fields
            .iter()
            .map(|(name, v)| {
                // Four decimals are a gain's precision in a caption (w_max is π·5/9).
                let value = v.as_f64().map_or_else(
                    || v.to_string(),
                    |x| {
                        let s = format!("{x:.4}");
                        s.trim_end_matches('0').trim_end_matches('.').to_string()
                    },
                );
                format!("{} = {value}", name.replace("theta", "θ"))
            })
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// The fixed fields first, then each tracker's table, as the file has them.
impl Serialize for TrackerFile {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut map = serializer.serialize_map(None)?;
        map.serialize_entry("kind", &self.kind)?;
        map.serialize_entry("kx", &self.kx)?;
        map.serialize_entry("ky", &self.ky)?;
        map.serialize_entry("ktheta", &self.ktheta)?;
        map.serialize_entry("to", &self.to)?;
        map.serialize_entry("pose_source", &self.pose_source)?;
        for (name, table) in &self.tables {
            map.serialize_entry(name, table)?;
        }
        map.end()
    }
}

/// `[plant]`: which plant the robot is.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PlantFile {
    /// A name of the registry: kinematic, physics, identified, or one a user's crate
    /// registers.
    #[serde(default)]
    pub kind: PlantName,
}

/// `[sim]`: the tick and rapier's step.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SimFile {
    /// The tick of the simulation clock, s: the step of the wheel, tyre and motor
    /// model. To and the PID period must be whole numbers of ticks; the link's delays
    /// go to the nearest tick.
    #[serde(default = "default_dt")]
    #[schemars(range(min = super::limits::MIN_DT_S))]
    pub dt: f64,
    /// The step of rapier's rigid-body solver (contacts, collisions), s, a whole number
    /// of ticks; the wheel model is sub-stepped at `dt` inside it.
    #[serde(default = "default_rigid_body_dt")]
    #[schemars(extend("exclusiveMinimum" = 0))]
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
    #[schemars(range(min = 0.0))]
    pub max_error_m: Option<f64>,
    /// RMS of the same samples, m.
    #[schemars(range(min = 0.0))]
    pub rms_error_m: Option<f64>,
    /// Max error between samples over the same interval, m.
    #[schemars(range(min = 0.0))]
    pub inter_sample_max_error_m: Option<f64>,
    /// Error at the last sample, m.
    #[schemars(range(min = 0.0))]
    pub final_error_m: Option<f64>,
    /// |θ − θref| at the last sample (θf for a pose target), rad.
    #[schemars(range(min = 0.0))]
    pub final_heading_error_rad: Option<f64>,
    /// Latest acceptable settle time, s.
    #[schemars(range(min = 0.0))]
    pub settle_time_s: Option<f64>,
    /// Error at the end of the run, once the reference has frozen, m.
    #[schemars(range(min = 0.0))]
    pub freeze_final_error_m: Option<f64>,
    /// Most sign changes of V allowed after the freeze (1 = may reverse once).
    pub freeze_max_v_sign_changes: Option<u32>,
    /// Most collisions (contacts started between the robot and a wall or box) allowed.
    pub max_collisions: Option<u32>,
    /// The robot must come within this distance (m) of the reference's end point, by
    /// truth, at some sampling instant.
    #[schemars(range(min = 0.0))]
    pub goal_tolerance_m: Option<f64>,
    /// The chassis must never come nearer than this to a wall or box, m (by truth).
    #[schemars(range(min = 0.0))]
    pub min_clearance_m: Option<f64>,
}

impl Criteria {
    /// Every limit given is a number ≥ 0, named as `[criteria]` spells it.
    pub fn check(&self) -> Result<(), SpecError> {
        let limits = [
            ("max_error_m", self.max_error_m),
            ("rms_error_m", self.rms_error_m),
            ("inter_sample_max_error_m", self.inter_sample_max_error_m),
            ("final_error_m", self.final_error_m),
            ("final_heading_error_rad", self.final_heading_error_rad),
            ("settle_time_s", self.settle_time_s),
            ("freeze_final_error_m", self.freeze_final_error_m),
            ("goal_tolerance_m", self.goal_tolerance_m),
            ("min_clearance_m", self.min_clearance_m),
        ];
        for (field, limit) in limits {
            if let Some(v) = limit {
                non_negative(field, v)?;
            }
        }
        Ok(())
    }
}

/// When the robot counts as having reached the path ("settled"); see `metrics.rs`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct SettleRule {
    /// The last this fraction of the tracking phase is taken as steady state.
    #[schemars(extend("exclusiveMinimum" = 0, "maximum" = 1))]
    pub tail_fraction: f64,
    /// The steady-state band is this times the steady state's largest error…
    #[schemars(range(min = 1.0))]
    pub margin: f64,
    /// …but never below this many metres (the exact plant settles to round-off).
    #[schemars(range(min = 0.0))]
    pub floor_m: f64,
    /// The error must stay inside the band this long, s, for the robot to count as
    /// settled: a robot that starts on the path at rest first falls behind a moving
    /// reference, and that start-up is a transient too.
    #[schemars(range(min = 0.0))]
    pub hold_s: f64,
}

impl SettleRule {
    /// Checks the rule, naming a field as `[metrics]` spells it.
    pub fn check(&self) -> Result<(), SpecError> {
        let tail = positive("tail_fraction", self.tail_fraction)?;
        if tail > 1.0 {
            return Err(SpecError::new(
                "tail_fraction",
                format!("must be in (0, 1], got {tail}"),
            ));
        }
        if finite("margin", self.margin)? < 1.0 {
            return Err(SpecError::new(
                "margin",
                format!("must be >= 1, got {}", self.margin),
            ));
        }
        non_negative("floor_m", self.floor_m)?;
        non_negative("hold_s", self.hold_s)?;
        Ok(())
    }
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
