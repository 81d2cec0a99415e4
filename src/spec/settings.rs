//! A component's own table of a world file, type-erased: read from a spanned table (a
//! file: errors keep their line and column) or a plain one (a world built in code),
//! checked, and written back with every default filled in, so that the resolved world
//! holds it whole. Trackers' `[tracker.NAME]` and sensors' `[sensors.NAME]` tables go
//! through this, which is what lets a new one bring its table without a line in `world/`.

use super::check::SpecError;
use serde::de::DeserializeOwned;
use serde::Serialize;

/// Why a table was refused: it did not read as the settings (the parse error carries
/// its span where the table came from text), or it read but failed its check.
#[derive(Debug, thiserror::Error)]
pub enum SettingsError {
    /// The table is not the settings (a wrong type, an unknown field).
    #[error("{0}")]
    Parse(#[from] toml::de::Error),
    /// The settings read but are out of range; the field is relative to the table.
    #[error("{0}")]
    Check(#[from] SpecError),
}

/// The settings type of a table, erased: how to read, check, resolve and describe it.
#[derive(Clone, Copy)]
pub struct TableCodec {
    from_text: for<'i> fn(toml::de::ValueDeserializer<'i>) -> Result<toml::Value, SettingsError>,
    from_value: fn(toml::Value) -> Result<toml::Value, SettingsError>,
    schema: fn(&mut schemars::SchemaGenerator) -> schemars::Schema,
    default: fn() -> toml::Value,
}

/// Settings that a [`TableCodec`] can carry: serde with defaults, a schema, a check.
pub trait Settings:
    Serialize + DeserializeOwned + schemars::JsonSchema + Default + 'static
{
    /// Checks the settings, naming a field as its table does (`ky`).
    fn check_settings(&self) -> Result<(), SpecError>;
}

fn resolve<'de, G: Settings, D: serde::Deserializer<'de, Error = toml::de::Error>>(
    d: D,
) -> Result<toml::Value, SettingsError> {
    let settings = G::deserialize(d)?;
    settings.check_settings()?;
    Ok(to_table(&settings))
}

fn to_table<G: Serialize>(settings: &G) -> toml::Value {
    toml::Value::try_from(settings).expect("a spec serialises to TOML")
}

impl TableCodec {
    /// The codec of settings type `G`.
    pub fn of<G: Settings>() -> Self {
        Self {
            from_text: |d| resolve::<G, _>(d),
            from_value: |v| resolve::<G, _>(v),
            schema: |generator| generator.subschema_for::<G>(),
            default: || to_table(&G::default()),
        }
    }

    /// The settings read from a world file's table, checked, every default filled in.
    pub fn resolve_text(
        &self,
        table: toml::de::ValueDeserializer<'_>,
    ) -> Result<toml::Value, SettingsError> {
        (self.from_text)(table)
    }

    /// The settings read from a table built in code, checked, every default filled in.
    pub fn resolve_value(&self, table: toml::Value) -> Result<toml::Value, SettingsError> {
        (self.from_value)(table)
    }

    /// The settings when a world gives no table: the defaults.
    pub fn default_table(&self) -> toml::Value {
        (self.default)()
    }

    /// The JSON Schema of the table.
    pub fn schema(&self, generator: &mut schemars::SchemaGenerator) -> schemars::Schema {
        (self.schema)(generator)
    }
}

/// Settings of type `G` from a resolved table.
pub fn read<G: DeserializeOwned>(table: &toml::Value) -> Result<G, toml::de::Error> {
    G::deserialize(table.clone())
}
