//! A tracker as a registry knows it: its name, its settings table, and how to build one
//! for a world. The world loader reads and checks each tracker's `[tracker.NAME]` table
//! through its entry, so a new tracker brings its own table without a line in `world/`.

use super::gains::LicGains;
use super::{PoseSource, Tracker, TrackerFault};
use crate::names::TrackerName;
use crate::reference::Reference;
use crate::robot::RobotSpec;
use crate::sensors::laser::LaserSpec;
use crate::spec::check::{all_positive, SpecError};
use crate::spec::settings::{self, Settings, SettingsError, TableCodec};
use serde::de::DeserializeOwned;
use serde::Serialize;
use std::panic::RefUnwindSafe;
use std::path::Path;
use std::sync::Arc;

/// A tracker's own settings, its `[tracker.NAME]` table: serde with defaults for every
/// field (`#[serde(default, deny_unknown_fields)]`), a schema, and a check.
pub trait TrackerSettings:
    Serialize + DeserializeOwned + schemars::JsonSchema + Default + 'static
{
    /// Checks the settings, naming a field as its table does (`ky`). The default holds
    /// every number finite and > 0: a tracker's gains are rates, lengths and bounds.
    fn check(&self) -> Result<(), SpecError> {
        all_positive(self)
    }
}

/// A tracker's settings as a table codec carries them: its own check.
#[derive(Default, serde::Serialize, serde::Deserialize)]
#[serde(transparent)]
struct Gains<G>(G);

impl<G: TrackerSettings> schemars::JsonSchema for Gains<G> {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        G::schema_name()
    }
    fn schema_id() -> std::borrow::Cow<'static, str> {
        G::schema_id()
    }
    fn json_schema(generator: &mut schemars::SchemaGenerator) -> schemars::Schema {
        G::json_schema(generator)
    }
}

impl<G: TrackerSettings> Settings for Gains<G> {
    fn check_settings(&self) -> Result<(), SpecError> {
        self.0.check()
    }
}

/// What of the world a tracker is built from: the reference it tracks, the paper's
/// gains (at the top of every `[tracker]` table), To, and what a controller outside
/// the process is told about the robot.
#[derive(Debug, Clone, Copy)]
pub struct TrackerContext<'a> {
    /// The world's name.
    pub world: &'a str,
    /// The reference trajectory.
    pub reference: &'a Reference,
    /// kx, ky, kθ of `[tracker]`.
    pub paper_gains: LicGains,
    /// To, s.
    pub to: f64,
    /// The run's seed.
    pub seed: u64,
    /// The pose the tracker is given.
    pub pose_source: PoseSource,
    /// The robot's body: its track and wheel radius.
    pub robot: &'a RobotSpec,
    /// The laser, if the robot carries one.
    pub laser: Option<&'a LaserSpec>,
    /// The directory relative paths in the tracker's settings are taken from (the world
    /// file's).
    pub base_dir: &'a Path,
    /// Set by Ctrl-C: a tracker that waits on something outside the process (an external
    /// controller's reply) stops waiting.
    pub stop: Option<&'a Arc<std::sync::atomic::AtomicBool>>,
}

type Build = dyn Fn(&TrackerContext<'_>, &toml::Value) -> Result<Box<dyn Tracker>, TrackerFault>
    + Send
    + Sync
    + RefUnwindSafe;

/// One tracker of a registry.
#[derive(Clone)]
pub struct TrackerEntry {
    name: TrackerName,
    about: String,
    settings: Option<TableCodec>,
    build: Arc<Build>,
    seedless: bool,
}

impl std::fmt::Debug for TrackerEntry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TrackerEntry")
            .field("name", &self.name)
            .field("about", &self.about)
            .field("settings", &self.settings.is_some())
            .finish()
    }
}

impl TrackerEntry {
    /// A tracker with no table of its own (it may read the context: the paper's gains,
    /// the robot): `build` makes one for a world.
    pub fn new(
        name: TrackerName,
        about: impl Into<String>,
        build: impl Fn(&TrackerContext<'_>) -> Result<Box<dyn Tracker>, TrackerFault>
            + Send
            + Sync
            + RefUnwindSafe
            + 'static,
    ) -> Self {
        Self {
            name,
            about: about.into(),
            settings: None,
            build: Arc::new(move |context, _| build(context)),
            seedless: false,
        }
    }

    /// A tracker with its own settings `G`, the table `[tracker.NAME]` (defaulted when a
    /// world leaves it out): `build` makes one from them for a world.
    pub fn with_settings<G: TrackerSettings>(
        name: TrackerName,
        about: impl Into<String>,
        build: impl Fn(&G, &TrackerContext<'_>) -> Result<Box<dyn Tracker>, TrackerFault>
            + Send
            + Sync
            + RefUnwindSafe
            + 'static,
    ) -> Self {
        let build = move |context: &TrackerContext<'_>, table: &toml::Value| {
            let settings = settings::read::<G>(table).map_err(|e| TrackerFault {
                message: format!("settings: {e}"),
            })?;
            build(&settings, context)
        };
        Self {
            name,
            about: about.into(),
            settings: Some(TableCodec::of::<Gains<G>>()),
            build: Arc::new(build),
            seedless: false,
        }
    }

    /// This entry, declared to draw no random number: its trackers never read the
    /// context's seed, so a run's figures cannot depend on it through them, and a sweep
    /// may share one run between seeds (`World::draws_from_seed`). Undeclared, a tracker
    /// is taken to draw.
    pub fn seedless(self) -> Self {
        Self {
            seedless: true,
            ..self
        }
    }

    /// Whether it was declared to draw no random number ([`TrackerEntry::seedless`]).
    pub fn is_seedless(&self) -> bool {
        self.seedless
    }

    /// The tracker's name.
    pub fn name(&self) -> &TrackerName {
        &self.name
    }

    /// One line on what it is (its paper).
    pub fn about(&self) -> &str {
        &self.about
    }

    /// Whether it has a `[tracker.NAME]` table.
    pub fn has_settings(&self) -> bool {
        self.settings.is_some()
    }

    /// Its settings read from a world file's table (errors with their spans), checked,
    /// with every default filled in; `None` if it has no settings.
    pub fn resolve_text(
        &self,
        table: toml::de::ValueDeserializer<'_>,
    ) -> Option<Result<toml::Value, SettingsError>> {
        self.settings.map(|s| s.resolve_text(table))
    }

    /// Its settings read from a table built in code, checked, defaults filled in.
    pub fn resolve_value(&self, table: toml::Value) -> Option<Result<toml::Value, SettingsError>> {
        self.settings.map(|s| s.resolve_value(table))
    }

    /// Its settings when a world gives no table: the defaults.
    pub fn default_settings(&self) -> Option<toml::Value> {
        self.settings.map(|s| s.default_table())
    }

    /// The JSON Schema of its table, if it has one.
    pub fn settings_schema(
        &self,
        generator: &mut schemars::SchemaGenerator,
    ) -> Option<schemars::Schema> {
        self.settings.map(|s| s.schema(generator))
    }

    /// A tracker for the world of `context`, with its resolved settings `table` (any
    /// table for a tracker without settings).
    pub fn build(
        &self,
        context: &TrackerContext<'_>,
        table: &toml::Value,
    ) -> Result<Box<dyn Tracker>, TrackerFault> {
        (self.build)(context, table)
    }
}
