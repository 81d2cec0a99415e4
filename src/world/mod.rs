//! Worlds: what one run simulates, loaded from TOML (or built in Rust) and checked before
//! anything runs.
//!
//! A [`Loader`] turns a path, a built-in name or text into a [`World`], reading names
//! (trackers, plants, sensors) through its [`Registry`]; every problem comes back as one
//! [`WorldError`] naming file, line:column and field. Each component checks its own spec
//! beside its type (`LaserSpec::check`, `LinkSpec::resolve`, …); this module reads the
//! file with spans (`load.rs`), and checks what involves several components (`check.rs`:
//! a start inside a wall, a chained link against To, an avoider without a laser).
//! Nothing downstream re-checks: a `World` is always a checked one, its fields read
//! through accessors.

mod builtin;
mod check;
mod error;
pub mod file;
pub mod geometry;
pub mod limits;
mod load;
pub mod named_file;
pub mod occupancy;
mod span;

pub use builtin::{builtin_names, builtin_text, BUILTINS, DEFAULT_WORLD};
pub use error::{FieldError, WorldError};
pub use file::{Criteria, SettleRule, WorldFile};

pub use crate::control::PoseSource;
pub use crate::names::{PlantName, TrackerName};
pub use crate::spec::ticks::whole_ticks;

use crate::avoid::AvoidSpec;
use crate::control::{ControllerSpec, LicGains};
use crate::plant::{Clock, PlantCapabilities};
use crate::pose::Pose;
use crate::reference::Reference;
use crate::registry::Registry;
use crate::robot::{DynamicsSpec, RobotSpec};
use crate::scene::Obstacle;
use crate::sensors::laser::LaserSpec;
use crate::spec::identified::IdentifiedSpec;
use crate::spec::link::Link;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A checked world, ready to simulate: the model of a run, never changed by it.
#[derive(Debug, Clone)]
pub struct World {
    pub(crate) name: String,
    pub(crate) description: String,
    pub(crate) start: Pose,
    pub(crate) reference: Reference,
    pub(crate) tracker: TrackerName,
    pub(crate) paper_gains: LicGains,
    pub(crate) to: f64,
    pub(crate) plant: PlantName,
    pub(crate) capabilities: PlantCapabilities,
    pub(crate) pose_source: PoseSource,
    pub(crate) robot: RobotSpec,
    pub(crate) dynamics: DynamicsSpec,
    pub(crate) obstacles: Vec<Obstacle>,
    pub(crate) dt: f64,
    pub(crate) rigid_body_ticks: u64,
    pub(crate) pid_ticks: u64,
    pub(crate) link: Link,
    pub(crate) identified: IdentifiedSpec,
    pub(crate) laser: Option<LaserSpec>,
    pub(crate) laser_ticks: u64,
    pub(crate) avoid: Option<AvoidSpec>,
    pub(crate) duration: f64,
    pub(crate) seed: u64,
    pub(crate) criteria: Criteria,
    pub(crate) settle: SettleRule,
    pub(crate) file: WorldFile,
    pub(crate) registry: Arc<Registry>,
    pub(crate) names: Names,
    pub(crate) base_dir: PathBuf,
}

/// Whether a world's names must be in its registry. A log's world may name a tracker
/// or plant of another program (a user's crate): it is still read, judged and replayed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Names {
    /// Every name must be registered (a world that is to run).
    #[default]
    Registered,
    /// A name the registry does not have is kept (a log's world, to replay).
    Open,
}

impl World {
    /// Checks a world written in Rust against the built-in registry: the same checks,
    /// and the same messages, as the loader's, but for file positions. Relative paths
    /// (a CSV reference, a map) must already be resolved, as the loader does.
    ///
    /// ```
    /// use tracksim::prelude::*;
    /// use tracksim::reference::ReferenceFile;
    ///
    /// let mut spec = WorldFile::new(
    ///     10.0,
    ///     ReferenceFile::Line { a: [0.0, 0.0], b: [2.0, 0.0], vref: 0.2, freeze_at: None, epsilon: 0.01 },
    ///     TrackerFile::paper(0.1),
    /// );
    /// let world = World::from_spec("my_line", spec.clone()).unwrap();
    /// assert_eq!(world.to(), 0.1);
    /// spec.tracker.to = 0.0015; // not a whole number of 1 ms ticks
    /// let err = World::from_spec("my_line", spec).unwrap_err();
    /// assert!(err.to_string().contains("tracker.to"), "{err}");
    /// ```
    pub fn from_spec(name: &str, spec: WorldFile) -> Result<World, WorldError> {
        Loader::builtin().check(name, spec)
    }

    /// This world with command-line values in place of its own, checked like the file's.
    pub fn with_overrides(&self, o: &Overrides) -> Result<World, WorldError> {
        let mut file = self.file.clone();
        if let Some(vref) = o.vref {
            let Some(v) = file.reference.vref_mut() else {
                let why = match file.reference {
                    crate::reference::ReferenceFile::Csv { .. } => {
                        "this world's reference is timed samples, whose times set its speed"
                    }
                    _ => "this world's reference is a pose target, which has no speed",
                };
                return Err(WorldError::flag("--vref", why));
            };
            *v = vref;
        }
        if let Some(to) = o.to {
            file.tracker.to = to;
        }
        if let Some(plant) = &o.plant {
            file.plant.kind = plant.clone();
        }
        if let Some(seed) = o.seed {
            file.seed = seed;
        }
        if let Some(tracker) = &o.tracker {
            file.tracker.kind = tracker.clone();
        }
        if let Some(source) = o.pose_source {
            file.tracker.pose_source = source;
        }
        let loader = Loader::again(self.registry.clone(), self.names);
        check::world(&self.name, file, &loader, &self.base_dir).map_err(|bad| {
            let flag = match bad.field.as_str() {
                "reference.line.vref" | "reference.circle.vref" | "reference.waypoints.vref" => {
                    "--vref".to_string()
                }
                "tracker.to" => "--to".to_string(),
                "tracker.kind" => "--tracker".to_string(),
                "plant.kind" => "--plant".to_string(),
                other => other.to_string(),
            };
            WorldError::flag(&flag, bad.message)
        })
    }

    /// This world with its spec changed by `edit`, checked again like the file (with the
    /// same registry, and relative paths from the same place).
    pub fn edited(&self, edit: impl FnOnce(&mut WorldFile)) -> Result<World, WorldError> {
        let mut file = self.file.clone();
        edit(&mut file);
        let loader = Loader::again(self.registry.clone(), self.names);
        check::world(&self.name, file, &loader, &self.base_dir).map_err(|bad| {
            WorldError::Bad(FieldError {
                origin: format!("<world {}>", self.name),
                location: None,
                field: Some(bad.field),
                message: bad.message,
            })
        })
    }

    /// The resolved world file, every default filled in, as TOML: what a log's metadata
    /// and a sweep's points keep, enough to run it again anywhere.
    pub fn to_toml(&self) -> String {
        toml::to_string(&self.file).unwrap_or_default()
    }

    /// Built-in name or file stem.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// One line for `tracksim worlds`.
    pub fn description(&self) -> &str {
        &self.description
    }

    /// base_link's pose in the world at t = 0.
    pub fn start(&self) -> Pose {
        self.start
    }

    /// The reference trajectory.
    pub fn reference(&self) -> &Reference {
        &self.reference
    }

    /// The tracker that drives the robot.
    pub fn tracker(&self) -> &TrackerName {
        &self.tracker
    }

    /// The paper's gains kx, ky, kθ (the top of `[tracker]`).
    pub fn paper_gains(&self) -> LicGains {
        self.paper_gains
    }

    /// The sample time To of the tracker, s.
    pub fn to(&self) -> f64 {
        self.to
    }

    /// The plant.
    pub fn plant(&self) -> &PlantName {
        &self.plant
    }

    /// What the plant can do (for a log's plant that this registry does not have: a
    /// robot's, the most it could be).
    pub fn capabilities(&self) -> PlantCapabilities {
        self.capabilities
    }

    /// The pose the tracker is given.
    pub fn pose_source(&self) -> PoseSource {
        self.pose_source
    }

    /// The robot's body.
    pub fn robot(&self) -> &RobotSpec {
        &self.robot
    }

    /// Drive train, firmware and the switch of each effect.
    pub fn dynamics(&self) -> &DynamicsSpec {
        &self.dynamics
    }

    /// Walls, then the map's rectangles, then boxes, named as in the file.
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// The physics tick, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The tick clock the plant runs on.
    pub fn clock(&self) -> Clock {
        Clock {
            dt: self.dt,
            rigid_body_ticks: self.rigid_body_ticks,
            pid_ticks: self.pid_ticks,
        }
    }

    /// Ticks per servo cycle.
    pub fn pid_ticks(&self) -> u64 {
        self.pid_ticks
    }

    /// Ticks per control step (To / dt).
    pub fn to_ticks(&self) -> u64 {
        // Checked at load: To is a whole number of ticks.
        whole_ticks(self.to, self.dt).unwrap_or(1)
    }

    /// Ticks in the run (duration / dt).
    pub fn ticks(&self) -> u64 {
        (self.duration / self.dt).round() as u64
    }

    /// The host–robot link on the tick clock (ideal on a plant without one).
    pub fn link(&self) -> &Link {
        &self.link
    }

    /// θ1…θ6 of the identified plant.
    pub fn identified(&self) -> &IdentifiedSpec {
        &self.identified
    }

    /// The laser, if the robot carries one.
    pub fn laser(&self) -> Option<&LaserSpec> {
        self.laser.as_ref()
    }

    /// Ticks between scans (0 without a laser).
    pub fn laser_ticks(&self) -> u64 {
        self.laser_ticks
    }

    /// The avoider, if on.
    pub fn avoid(&self) -> Option<&AvoidSpec> {
        self.avoid.as_ref()
    }

    /// Simulated time, s.
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// The seed of everything random in the run.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The pass criteria.
    pub fn criteria(&self) -> &Criteria {
        &self.criteria
    }

    /// When the robot counts as having reached the path.
    pub fn settle(&self) -> &SettleRule {
        &self.settle
    }

    /// The file as checked, every default filled in.
    pub fn file(&self) -> &WorldFile {
        &self.file
    }

    /// The external controller named `name`, if the world has one (`[controllers.NAME]`,
    /// `[tracker.external]`, `--controller`).
    pub fn controller(&self, name: &TrackerName) -> Option<&ControllerSpec> {
        self.file.controllers.get(name.as_str())
    }

    /// Whether a run of this world may draw a random number from its seed, so that its
    /// figures may depend on it: a tracker not declared seedless (an external controller
    /// is told the seed), the link's scheduling jitter, a laser with range noise, or any
    /// sensor of the registry's. Nothing else draws (the plants, the avoider and the
    /// reference are deterministic). Where this is `false`, every seed gives the same run,
    /// bit for bit, and a sweep runs it once for all of them.
    pub fn draws_from_seed(&self) -> bool {
        let tracker_draws = self.controller(self.tracker()).is_some()
            || self
                .registry
                .tracker(self.tracker())
                .is_none_or(|entry| !entry.is_seedless());
        tracker_draws
            || self.link.jitter_ticks > 0
            || self.laser().is_some_and(|laser| laser.noise_m > 0.0)
            || !self.file().sensors.is_empty()
    }

    /// Whether a run of this world may start its controllers: not for a world read from
    /// a log (replay never starts one).
    pub fn may_start_controllers(&self) -> bool {
        self.names == Names::Registered
    }

    /// The registry its names are read through.
    pub fn registry(&self) -> &Arc<Registry> {
        &self.registry
    }

    /// The directory relative paths of the world are taken from.
    pub fn base_dir(&self) -> &Path {
        &self.base_dir
    }

    /// The settings of tracker `name` as a caption writes them ("kx = 0.9, …").
    pub fn describe_tracker(&self, name: &TrackerName) -> String {
        self.file.tracker.describe(name)
    }

    /// The resolved `[tracker.NAME]` table of the world's tracker (an empty table for a
    /// tracker without one).
    pub fn tracker_settings(&self) -> toml::Value {
        self.file
            .tracker
            .tables
            .get(self.tracker.as_str())
            .cloned()
            .unwrap_or_else(|| toml::Value::Table(toml::Table::new()))
    }
}

/// Values given on the command line that replace the world's own.
#[derive(Debug, Clone, Default)]
pub struct Overrides {
    /// `--vref`, m/s.
    pub vref: Option<f64>,
    /// `--to`, s.
    pub to: Option<f64>,
    /// `--plant`.
    pub plant: Option<PlantName>,
    /// `--seed`.
    pub seed: Option<u64>,
    /// `--pose-source`.
    pub pose_source: Option<PoseSource>,
    /// `--tracker`.
    pub tracker: Option<TrackerName>,
}

/// Reads worlds through a registry: files, built-in names, text, and worlds built in
/// code.
#[derive(Debug, Clone)]
pub struct Loader {
    registry: Arc<Registry>,
    names: Names,
    /// Controllers given on the command line (`--controller`), put in every world loaded.
    controllers: std::collections::BTreeMap<String, ControllerSpec>,
    /// Whether a world file's own controllers may run (`--allow-controller`).
    allow_controllers: bool,
}

impl Loader {
    /// A loader whose worlds may name what `registry` has.
    pub fn new(registry: Arc<Registry>) -> Self {
        Self::again(registry, Names::Registered)
    }

    /// A loader that checks a world again (an edit, an override): a world file's
    /// controllers were allowed, or refused, when it was loaded.
    fn again(registry: Arc<Registry>, names: Names) -> Self {
        Self {
            registry,
            names,
            controllers: Default::default(),
            allow_controllers: false,
        }
    }

    /// The same loader with controller `name` put in every world it loads, `[controllers.
    /// NAME]` as the command line gives it (and so allowed to run). A name of the
    /// registry's is refused.
    pub fn with_controller(
        mut self,
        name: &str,
        spec: ControllerSpec,
    ) -> Result<Self, crate::spec::check::SpecError> {
        check::controller_name(name, &self.registry)?;
        spec.check()?;
        // Its directory and digest are filled in when a world is loaded with it.
        self.controllers.insert(name.to_string(), spec);
        Ok(self)
    }

    /// The same loader, allowed (or not) to run the programs that world files name
    /// (`[tracker.external]`, `[controllers.NAME]`). Without it such a world is refused,
    /// showing the command: a world file is data, running a program the user's decision.
    pub fn allow_controllers(self, allow: bool) -> Self {
        Self {
            allow_controllers: allow,
            ..self
        }
    }

    /// A loader of the built-in registry.
    pub fn builtin() -> Self {
        Self::new(Registry::shared_builtin())
    }

    /// The same loader for a log's world: names this registry does not have are kept
    /// (the world is judged and replayed, not run).
    pub fn for_logs(self) -> Self {
        Self {
            names: Names::Open,
            ..self
        }
    }

    /// The registry.
    pub fn registry(&self) -> &Arc<Registry> {
        &self.registry
    }

    /// Loads a world from a file path or a built-in name.
    pub fn load(&self, name_or_path: &str) -> Result<World, WorldError> {
        load::load(self, name_or_path)
    }

    /// Parses and checks world text; `origin` is how messages name it. Files it names (a
    /// CSV reference) are read relative to the working directory.
    pub fn parse(&self, name: &str, origin: &str, text: &str) -> Result<World, WorldError> {
        self.parse_in(name, origin, text, Path::new("."))
    }

    /// As [`Loader::parse`], with the files it names read relative to `base`.
    pub fn parse_in(
        &self,
        name: &str,
        origin: &str,
        text: &str,
        base: &Path,
    ) -> Result<World, WorldError> {
        load::parse_in(self, name, origin, text, base)
    }

    /// Checks a world written in Rust (relative paths are taken from the working
    /// directory).
    pub fn check(&self, name: &str, spec: WorldFile) -> Result<World, WorldError> {
        check::world(name, spec, self, Path::new(".")).map_err(|bad| {
            WorldError::Bad(FieldError {
                origin: format!("<world {name}>"),
                location: None,
                field: Some(bad.field),
                message: bad.message,
            })
        })
    }
}

/// Loads a world from a file path or a built-in name, with the built-in registry.
pub fn load(name_or_path: &str) -> Result<World, WorldError> {
    Loader::builtin().load(name_or_path)
}

/// Parses and checks world text with the built-in registry; `origin` is how messages
/// name it.
pub fn parse(name: &str, origin: &str, text: &str) -> Result<World, WorldError> {
    Loader::builtin().parse(name, origin, text)
}

/// As [`parse`], with the files it names read relative to `base`.
pub fn parse_in(name: &str, origin: &str, text: &str, base: &Path) -> Result<World, WorldError> {
    Loader::builtin().parse_in(name, origin, text, base)
}
