//! A sensor as a registry knows it: its name, its `[sensors.NAME]` table, the JSON Schema
//! of its readings, and how to build one. A sensor of a registry is logged: each
//! reading goes out as JSON on `/sensors/NAME`.

use super::{Sensor, SensorView};
use crate::names::SensorName;
use crate::robot::RobotSpec;
use crate::spec::check::SpecError;
use crate::spec::settings::{self, Settings, SettingsError, TableCodec};
use serde::de::DeserializeOwned;
use serde::Serialize;
use std::panic::RefUnwindSafe;
use std::sync::Arc;

/// What of the world a sensor is built from.
#[derive(Debug, Clone, Copy)]
pub struct SensorContext<'a> {
    /// The tick, s: a period is a whole number of them.
    pub dt: f64,
    /// The run's seed, for the sensor's noise (take a stream of your own).
    pub seed: u64,
    /// The robot's body, where the sensor is mounted.
    pub robot: &'a RobotSpec,
}

/// A sensor's `[sensors.NAME]` table: serde with defaults for every field, a schema, a
/// check and what it builds.
pub trait SensorSpec:
    Serialize + DeserializeOwned + schemars::JsonSchema + Default + 'static
{
    /// The sensor it builds; its readings are logged as JSON.
    type Sensor: Sensor<Reading: Serialize + schemars::JsonSchema> + 'static;

    /// Checks the spec, naming a field as its table does (`rate_hz`).
    fn check(&self, context: &SensorContext<'_>) -> Result<(), SpecError>;

    /// The sensor at the start of a run.
    fn build(&self, context: &SensorContext<'_>) -> Self::Sensor;
}

/// A sensor whose readings are JSON: what the loop polls and the recorder logs.
pub trait AnySensor {
    /// Ticks between readings.
    fn period_ticks(&self) -> u64;
    /// One reading as JSON.
    fn read_json(&mut self, view: &SensorView<'_>) -> serde_json::Value;
}

struct Logged<S>(S);

impl<S: Sensor<Reading: Serialize>> AnySensor for Logged<S> {
    fn period_ticks(&self) -> u64 {
        self.0.period_ticks()
    }

    fn read_json(&mut self, view: &SensorView<'_>) -> serde_json::Value {
        serde_json::to_value(self.0.read(view)).unwrap_or(serde_json::Value::Null)
    }
}

/// A sensor spec as a table codec carries it (the check needs no context: periods are
/// checked against the tick when the sensor is built for a world).
#[derive(Default, serde::Serialize, serde::Deserialize)]
#[serde(transparent)]
struct Table<S>(S);

impl<S: SensorSpec> schemars::JsonSchema for Table<S> {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        S::schema_name()
    }
    fn schema_id() -> std::borrow::Cow<'static, str> {
        S::schema_id()
    }
    fn json_schema(generator: &mut schemars::SchemaGenerator) -> schemars::Schema {
        S::json_schema(generator)
    }
}

impl<S: SensorSpec> Settings for Table<S> {
    fn check_settings(&self) -> Result<(), SpecError> {
        Ok(())
    }
}

type Check =
    dyn Fn(&toml::Value, &SensorContext<'_>) -> Result<(), SpecError> + Send + Sync + RefUnwindSafe;
type Build =
    dyn Fn(&toml::Value, &SensorContext<'_>) -> Box<dyn AnySensor> + Send + Sync + RefUnwindSafe;

/// One sensor of a registry.
#[derive(Clone)]
pub struct SensorEntry {
    name: SensorName,
    about: String,
    table: TableCodec,
    reading_schema: fn() -> serde_json::Value,
    check: Arc<Check>,
    build: Arc<Build>,
}

impl std::fmt::Debug for SensorEntry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SensorEntry")
            .field("name", &self.name)
            .field("about", &self.about)
            .finish()
    }
}

fn spec_of<S: DeserializeOwned>(table: &toml::Value) -> Result<S, SpecError> {
    settings::read::<S>(table).map_err(|e| SpecError::new("", e.message().to_string()))
}

impl SensorEntry {
    /// The sensor whose spec is `S`, named `name`.
    pub fn of<S: SensorSpec>(name: SensorName, about: impl Into<String>) -> Self {
        Self {
            name,
            about: about.into(),
            table: TableCodec::of::<Table<S>>(),
            reading_schema: || schemars::schema_for!(<S::Sensor as Sensor>::Reading).to_value(),
            check: Arc::new(|table, context| spec_of::<S>(table)?.check(context)),
            build: Arc::new(|table, context| {
                let spec = spec_of::<S>(table).unwrap_or_default();
                Box::new(Logged(spec.build(context)))
            }),
        }
    }

    /// The sensor's name: its table's and its topic's.
    pub fn name(&self) -> &SensorName {
        &self.name
    }

    /// One line on what it is.
    pub fn about(&self) -> &str {
        &self.about
    }

    /// Its log topic.
    pub fn topic(&self) -> String {
        format!("/sensors/{}", self.name)
    }

    /// The JSON Schema of one reading (what its topic carries).
    pub fn reading_schema(&self) -> serde_json::Value {
        (self.reading_schema)()
    }

    /// Its table read from a world file (errors with their spans), defaults filled in.
    pub fn resolve_text(
        &self,
        table: toml::de::ValueDeserializer<'_>,
    ) -> Result<toml::Value, SettingsError> {
        self.table.resolve_text(table)
    }

    /// Its table read from one built in code, defaults filled in.
    pub fn resolve_value(&self, table: toml::Value) -> Result<toml::Value, SettingsError> {
        self.table.resolve_value(table)
    }

    /// The JSON Schema of its table.
    pub fn table_schema(&self, generator: &mut schemars::SchemaGenerator) -> schemars::Schema {
        self.table.schema(generator)
    }

    /// Checks a resolved table against the world's clock and robot.
    pub fn check(&self, table: &toml::Value, context: &SensorContext<'_>) -> Result<(), SpecError> {
        (self.check)(table, context)
    }

    /// The sensor for a run, from its resolved (and checked) table.
    pub fn build(&self, table: &toml::Value, context: &SensorContext<'_>) -> Box<dyn AnySensor> {
        (self.build)(table, context)
    }
}
