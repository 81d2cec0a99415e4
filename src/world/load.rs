//! Reading a world file: the text parsed once with spans, the open tables (each
//! tracker's `[tracker.NAME]`, each sensor's `[sensors.NAME]`) read through the registry
//! with their own spans, the files it names (a CSV reference, a map) read in, and every
//! error placed at its line and column.

use super::error::{FieldError, WorldError};
use super::file::{MapFile, WorldFile};
use super::span::{key_on_line, line_col, SpanIndex};
use super::{builtin, check, occupancy, Loader, Names, World};
use crate::control::ControllerSpec;
use crate::names::TrackerName;
use crate::reference::ReferenceFile;
use crate::spec::check::SpecError;
use crate::spec::settings::SettingsError;
use serde::Deserialize;
use std::path::Path;
use toml::de::{DeTable, DeValue, ValueDeserializer};
use toml::Spanned;

/// The fixed keys of `[tracker]`; any other key names a tracker's own table.
const TRACKER_KEYS: [&str; 6] = ["kind", "kx", "ky", "ktheta", "to", "pose_source"];

pub(super) fn load(loader: &Loader, name_or_path: &str) -> Result<World, WorldError> {
    let path = Path::new(name_or_path);
    if path.is_file() {
        let bytes =
            super::named_file::read_bounded(path, super::limits::MAX_WORLD_BYTES).map_err(|e| {
                WorldError::Read {
                    path: path.to_owned(),
                    source: e.into_io(),
                }
            })?;
        let text = utf8(path, bytes)?;
        let name = path
            .file_stem()
            .map_or_else(|| name_or_path.to_string(), |s| s.to_string_lossy().into());
        let base = path.parent().unwrap_or(Path::new("."));
        return parse_in(loader, &name, &path.display().to_string(), &text, base);
    }
    if let Some(text) = builtin::builtin_text(name_or_path) {
        return parse_in(
            loader,
            name_or_path,
            &format!("<builtin {name_or_path}>"),
            text,
            Path::new("."),
        );
    }
    let looks_like_path = name_or_path.contains(['/', '\\']) || name_or_path.ends_with(".toml");
    if looks_like_path || path.exists() {
        // Let the OS say why (missing, a directory, no permission).
        let source = std::fs::read_to_string(path)
            .err()
            .unwrap_or_else(|| std::io::Error::other("not a regular file"));
        return Err(WorldError::Read {
            path: path.to_owned(),
            source,
        });
    }
    Err(WorldError::UnknownBuiltin {
        name: name_or_path.into(),
        known: builtin::builtin_names().join(", "),
    })
}

/// A world file's text, or where it stops being UTF-8 (TOML is UTF-8).
fn utf8(path: &Path, bytes: Vec<u8>) -> Result<String, WorldError> {
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let valid = std::str::from_utf8(&e.as_bytes()[..at]).unwrap_or_default();
        WorldError::Bad(FieldError {
            origin: path.display().to_string(),
            location: Some(line_col(valid, at)),
            field: None,
            message: format!("not UTF-8 text (byte {at}); a world file is TOML, which is UTF-8"),
        })
    })
}

/// The file's text and how its messages name it.
struct Source<'a> {
    origin: &'a str,
    text: &'a str,
    index: SpanIndex<'a>,
}

impl Source<'_> {
    /// A TOML error, at its span, naming the field it is in.
    fn toml_error(&self, e: &toml::de::Error) -> WorldError {
        let text = self.text;
        let offset = e.span().map(|s| s.start);
        // An empty span at 0, or one over the whole file, is the top-level table: no key
        // names it (toml gives 0..0 for a missing top-level field).
        let whole_file = e
            .span()
            .is_some_and(|s| s.start == 0 && (s.end == 0 || s.end >= text.len()));
        let mut field = offset
            .filter(|_| !whole_file)
            .and_then(|o| self.index.path_at(o).or_else(|| key_on_line(text, o)));
        // "missing field `kx`" points at the table; name the field itself.
        if let Some(missing) = backticked(e.message(), "missing field `") {
            field = Some(match field {
                Some(table) => format!("{table}.{missing}"),
                None => missing.to_string(),
            });
        }
        let mut message = e.message().trim().to_string();
        if message.contains("wanted exactly 1 element") {
            field = Some("reference".into());
            message = "give exactly one of [reference.line], [reference.circle], \
                       [reference.waypoints], [reference.csv], [reference.pose]"
                .into();
        }
        self.bad(offset, field, message)
    }

    /// A check's error, at the first of its fields that the text writes (else at its
    /// own field, placed where the text has it or a table on the way to it).
    fn at_spec_error(&self, e: SpecError) -> WorldError {
        let field = std::iter::once(&e.field)
            .chain(&e.also)
            .find(|f| self.index.writes(f))
            .unwrap_or(&e.field)
            .clone();
        self.at_field(field, e.message)
    }

    /// A check's error at `field`, placed where the text has it.
    fn at_field(&self, field: String, message: String) -> WorldError {
        let offset = self.index.offset_of(&field);
        self.bad(offset, Some(field), message)
    }

    fn bad(&self, offset: Option<usize>, field: Option<String>, message: String) -> WorldError {
        WorldError::Bad(FieldError {
            origin: self.origin.into(),
            location: offset.map(|o| line_col(self.text, o)),
            field,
            message,
        })
    }

    /// An open table's error: a parse error at its own span, a check's at its field.
    fn settings_error(&self, table: &str, e: SettingsError) -> WorldError {
        match e {
            SettingsError::Parse(e) => self.toml_error(&e),
            SettingsError::Check(e) => {
                let e = e.under(table);
                self.at_field(e.field, e.message)
            }
        }
    }
}

/// Parses and checks world text, reading the files it names relative to `base`.
pub(super) fn parse_in(
    loader: &Loader,
    name: &str,
    origin: &str,
    text: &str,
    base: &Path,
) -> Result<World, WorldError> {
    let source = Source {
        origin,
        text,
        index: SpanIndex::new(text),
    };
    let mut root = DeTable::parse(text).map_err(|e| source.toml_error(&e))?;
    let tracker_tables = take_tracker_tables(&mut root);
    let sensor_tables = sensor_tables(&root);
    let mut file = WorldFile::deserialize(toml::de::Deserializer::from(root))
        .map_err(|e| source.toml_error(&e))?;
    let mut external_in_tracker = false;
    for open in tracker_tables {
        if open.key == EXTERNAL {
            external_controller(&mut file, &source, open)?;
            external_in_tracker = true;
            continue;
        }
        let table = resolve_tracker_table(loader, &source, &open)?;
        file.tracker.tables.insert(open.key, table);
    }
    if loader.names == Names::Registered {
        permitted(&file, loader, &source, external_in_tracker)?;
        for (name, spec) in &loader.controllers {
            file.controllers.insert(name.clone(), spec.clone());
        }
    }
    for (key, value) in sensor_tables {
        if let Some(entry) = loader.registry.sensor(&key) {
            let table = entry
                .resolve_text(ValueDeserializer::from(value))
                .map_err(|e| source.settings_error(&format!("sensors.{key}"), e))?;
            file.sensors.insert(key, table);
        }
    }
    read_named_files(&mut file, &source, base)?;
    check::world(name, file, loader, base).map_err(|bad| source.at_spec_error(bad))
}

/// Removes from `[tracker]` every key that is not one of its fixed fields (each tracker's
/// own table), to be read through the registry: the fixed fields are then read by serde
/// with `deny_unknown_fields`.
fn take_tracker_tables<'i>(root: &mut Spanned<DeTable<'i>>) -> Vec<OpenTable<'i>> {
    let Some(tracker) = root.get_mut().get_mut("tracker") else {
        return Vec::new();
    };
    let DeValue::Table(table) = tracker.get_mut() else {
        return Vec::new();
    };
    let open: Vec<String> = table
        .keys()
        .map(|k| k.get_ref().to_string())
        .filter(|k| !TRACKER_KEYS.contains(&k.as_str()))
        .collect();
    open.into_iter()
        .filter_map(|k| {
            let (key, value) = table.remove_entry(k.as_str())?;
            Some(OpenTable {
                key: k,
                key_at: key.span().start,
                value,
            })
        })
        .collect()
}

/// `[tracker.external]`: the controller named `external`, as `[controllers.external]`.
const EXTERNAL: &str = "external";

/// `[tracker.external]` read (with its spans) into the world's controllers.
fn external_controller(
    file: &mut WorldFile,
    source: &Source<'_>,
    open: OpenTable<'_>,
) -> Result<(), WorldError> {
    if file.controllers.contains_key(EXTERNAL) {
        return Err(source.bad(
            Some(open.key_at),
            Some("tracker.external".into()),
            "give the controller `external` once: [tracker.external] or [controllers.external]"
                .into(),
        ));
    }
    let spec = ControllerSpec::deserialize(ValueDeserializer::from(open.value))
        .map_err(|e| source.toml_error(&e))?;
    if let Err(e) = spec.check() {
        let e = e.under("tracker.external");
        return Err(source.at_field(e.field, e.message));
    }
    file.controllers.insert(EXTERNAL.into(), spec);
    Ok(())
}

/// A world file's own controllers run only when the command line says so: refused,
/// showing the command, unless `--allow-controller` (or the same name given with
/// `--controller`, which replaces it).
fn permitted(
    file: &WorldFile,
    loader: &Loader,
    source: &Source<'_>,
    external_in_tracker: bool,
) -> Result<(), WorldError> {
    if loader.allow_controllers {
        return Ok(());
    }
    let Some((name, spec)) = file
        .controllers
        .iter()
        .find(|(name, _)| !loader.controllers.contains_key(*name))
    else {
        return Ok(());
    };
    let table = if name == EXTERNAL && external_in_tracker {
        "tracker.external".to_string()
    } else {
        format!("controllers.{name}")
    };
    Err(source.at_field(
        format!("{table}.command"),
        format!(
            "this world runs a program, `{}`; a world file's program runs only when you say \
             so: add --allow-controller (or give the same name with --controller)",
            spec.command_line()
        ),
    ))
}

/// A key of `[tracker]` that is not one of its fixed fields: where its key is, and its
/// value with its spans.
struct OpenTable<'i> {
    key: String,
    key_at: usize,
    value: Spanned<DeValue<'i>>,
}

/// Each `[sensors.NAME]` table with its spans (serde reads the tables too, without them).
fn sensor_tables<'i>(root: &Spanned<DeTable<'i>>) -> Vec<(String, Spanned<DeValue<'i>>)> {
    let Some(DeValue::Table(sensors)) = root.get_ref().get("sensors").map(|v| v.get_ref()) else {
        return Vec::new();
    };
    sensors
        .iter()
        .map(|(k, v)| (k.get_ref().to_string(), v.clone()))
        .collect()
}

/// A `[tracker.NAME]` table read through the registry's entry for NAME, with its spans.
fn resolve_tracker_table(
    loader: &Loader,
    source: &Source<'_>,
    open: &OpenTable<'_>,
) -> Result<toml::Value, WorldError> {
    let (key, value) = (open.key.as_str(), &open.value);
    let entry = TrackerName::new(key)
        .ok()
        .and_then(|name| loader.registry.tracker(&name));
    let resolved = entry.and_then(|e| e.resolve_text(ValueDeserializer::from(value.clone())));
    match resolved {
        Some(table) => table.map_err(|e| source.settings_error(&format!("tracker.{key}"), e)),
        None if loader.names == Names::Open => {
            toml::Value::deserialize(ValueDeserializer::from(value.clone()))
                .map_err(|e| source.toml_error(&e))
        }
        None => {
            let mut known: Vec<String> = TRACKER_KEYS.iter().map(|k| format!("`{k}`")).collect();
            known.extend(
                loader
                    .registry
                    .trackers()
                    .iter()
                    .filter(|e| e.has_settings())
                    .map(|e| format!("`{}`", e.name())),
            );
            Err(source.bad(
                Some(open.key_at),
                Some(format!("tracker.{key}")),
                format!(
                    "unknown field `{key}`, expected one of {} (a tracker's own table)",
                    known.join(", ")
                ),
            ))
        }
    }
}

/// Reads what the world names on disk into the world itself (a CSV reference's rows, a
/// map's rectangles), so that the resolved world needs no file.
fn read_named_files(
    file: &mut WorldFile,
    source: &Source<'_>,
    base: &Path,
) -> Result<(), WorldError> {
    if let ReferenceFile::Csv {
        file: csv,
        samples: samples @ None,
        ..
    } = &mut file.reference
    {
        let field = |message: String| source.at_field("reference.csv.file".into(), message);
        if csv.is_empty() {
            return Err(field(super::named_file::NamedFileError::Empty.to_string()));
        }
        let path = base.join(&*csv);
        let bytes = super::named_file::read_bounded(&path, super::limits::MAX_CSV_BYTES)
            .map_err(|e| field(e.to_string()))?;
        let text = String::from_utf8(bytes)
            .map_err(|e| field(format!("{}: not UTF-8 text: {e}", path.display())))?;
        let rows = crate::reference::csv::parse(&path, &text).map_err(|e| {
            WorldError::Bad(FieldError {
                origin: e.path.clone(),
                location: Some((e.line, e.column)),
                field: Some(e.field.clone()),
                message: e.message.clone(),
            })
        })?;
        *samples = Some(rows);
    }
    if let Some(map) = file.map.as_mut().filter(|m| m.loaded.is_none()) {
        map.loaded = Some(read_map(map, source, base)?);
    }
    Ok(())
}

fn read_map(
    map: &MapFile,
    source: &Source<'_>,
    base: &Path,
) -> Result<occupancy::MapRects, WorldError> {
    if map.yaml.is_empty() {
        let empty = super::named_file::NamedFileError::Empty.to_string();
        return Err(source.at_field("map.yaml".into(), empty));
    }
    occupancy::load(&base.join(&map.yaml))
        .map_err(|e| source.at_field("map.yaml".into(), e.to_string()))
}

fn backticked<'m>(message: &'m str, prefix: &str) -> Option<&'m str> {
    let rest = &message[message.find(prefix)? + prefix.len()..];
    rest.split('`').next()
}
