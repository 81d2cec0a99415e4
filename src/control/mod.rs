//! Trajectory-tracking controllers, side by side.
//!
//! A [`Tracker`] sees only poses, the reference and its own state, all in f64; it never
//! sees the plant or the physics engine, so the same controller drives the ideal unicycle
//! and the simulated Pioneer alike. Each tracker is one file here, written from its paper;
//! [`TrackerKind`] is the registry that names them and builds one for a world.
//!
//! Adding a tracker: write `control/mine.rs` with its gains (serde, with defaults and a
//! `check`) and a `Tracker` impl; here, a variant of [`TrackerKind`] (in `ALL`, `name`,
//! `build`) and its gains in [`TrackerGains`] (and its `check_baselines`); in the world
//! file's `TrackerFile`, the gains' table. Nothing else in the crate names a tracker.

pub mod finish;
pub mod kanayama;
pub mod lic;
pub mod pointahead;
pub mod pure_pursuit;

pub use kanayama::{KanayamaGains, KanayamaTracker};
pub use lic::{LicGains, LinearInterpolationTracker};
pub use pointahead::{PointAheadGains, PointAheadTracker};
pub use pure_pursuit::{PurePursuitGains, PurePursuitTracker};

use crate::pose::{Pose, Vec2};
use crate::reference::{FinalHeading, RefState, Reference};
use serde::{Deserialize, Serialize};
use std::borrow::Cow;

/// What a tracker is given at sampling instant n.
#[derive(Debug, Clone, Copy)]
pub struct TrackerInput {
    /// nTo, s.
    pub t: f64,
    /// (x, y, θ)[n], the pose the tracker believes (odometry or truth).
    pub pose: Pose,
    /// The reference at nTo: (xref, yref, θref)[n], its velocity and acceleration.
    pub reference: RefState,
    /// (xref, yref)[n+1].
    pub ref_next: Vec2,
    /// A final orientation to take near a fixed target, if the reference asks for one.
    pub final_heading: Option<FinalHeading>,
    /// To, s.
    pub to: f64,
}

/// A tracker's own quantities at one step, named as in its paper, with the tracker's name.
///
/// In `/control` they are logged under that name: `"tracker": "scaglia2010",
/// "scaglia2010": {"xd": …, "theta_ez": …}`, so a plot path names whose quantity it is.
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnostics {
    pub tracker: TrackerKind,
    pub values: Vec<(Cow<'static, str>, f64)>,
}

impl Diagnostics {
    pub fn new<const N: usize>(tracker: TrackerKind, values: [(&'static str, f64); N]) -> Self {
        Self {
            tracker,
            values: values
                .into_iter()
                .map(|(n, v)| (Cow::Borrowed(n), v))
                .collect(),
        }
    }

    /// A quantity by name, if this tracker has it.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.values.iter().find(|(n, _)| n == name).map(|&(_, v)| v)
    }
}

impl Serialize for Diagnostics {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        struct Values<'a>(&'a [(Cow<'static, str>, f64)]);
        impl Serialize for Values<'_> {
            fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                s.collect_map(self.0.iter().map(|(n, v)| (n.as_ref(), v)))
            }
        }
        let mut map = serializer.serialize_map(Some(2))?;
        map.serialize_entry("tracker", &self.tracker)?;
        map.serialize_entry(self.tracker.name(), &Values(&self.values))?;
        map.end()
    }
}

impl<'de> Deserialize<'de> for Diagnostics {
    /// Reads what [`Serialize`] wrote, also when flattened into a larger message: the
    /// `tracker` entry, then the entry under its name; any other entry is not ours.
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Entry {
            Name(TrackerKind),
            Values(Ordered<f64>),
            Other(serde::de::IgnoredAny),
        }
        let Ordered(mut entries) = Ordered::<Entry>::deserialize(deserializer)?;
        let tracker = entries
            .iter()
            .find_map(|(k, e)| match e {
                Entry::Name(kind) if k == "tracker" => Some(*kind),
                _ => None,
            })
            .ok_or_else(|| serde::de::Error::missing_field("tracker"))?;
        let values = match entries.iter().position(|(k, _)| k == tracker.name()) {
            Some(i) => match entries.swap_remove(i).1 {
                Entry::Values(Ordered(v)) => v,
                _ => {
                    return Err(serde::de::Error::custom(
                        "a tracker's diagnostics are numbers",
                    ))
                }
            },
            None => Vec::new(),
        };
        Ok(Self {
            tracker,
            values: values
                .into_iter()
                .map(|(n, v)| (Cow::Owned(n), v))
                .collect(),
        })
    }
}

impl schemars::JsonSchema for Diagnostics {
    fn schema_name() -> Cow<'static, str> {
        "Diagnostics".into()
    }

    /// `tracker`, the tracker's name, and under that name an object of numbers.
    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        let mut properties = serde_json::Map::new();
        properties.insert("tracker".into(), tracker_names_schema());
        for kind in TrackerKind::ALL {
            properties.insert(
                kind.name().into(),
                serde_json::json!({
                    "type": "object",
                    "additionalProperties": { "type": "number" },
                    "description": format!("{kind}'s own quantities, when it is the tracker"),
                }),
            );
        }
        schemars::json_schema!({
            "type": "object",
            "properties": properties,
            "required": ["tracker"],
        })
    }
}

/// Every tracker's name, as a JSON Schema enum.
fn tracker_names_schema() -> serde_json::Value {
    let names: Vec<&str> = TrackerKind::ALL.iter().map(|k| k.name()).collect();
    serde_json::json!({ "type": "string", "enum": names })
}

impl schemars::JsonSchema for TrackerKind {
    fn schema_name() -> Cow<'static, str> {
        "TrackerKind".into()
    }

    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        tracker_names_schema()
            .try_into()
            .expect("an object is a schema")
    }
}

/// A map read in its own order (serde's maps sort or hash).
struct Ordered<T>(Vec<(String, T)>);

impl<'de, T: Deserialize<'de>> Deserialize<'de> for Ordered<T> {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Visit<T>(std::marker::PhantomData<T>);
        impl<'de, T: Deserialize<'de>> serde::de::Visitor<'de> for Visit<T> {
            type Value = Ordered<T>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a map")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut map: A,
            ) -> Result<Ordered<T>, A::Error> {
                let mut out = Vec::new();
                while let Some(entry) = map.next_entry()? {
                    out.push(entry);
                }
                Ok(Ordered(out))
            }
        }
        deserializer.deserialize_map(Visit(std::marker::PhantomData))
    }
}

/// The tracker's output for one step: the command held over [nTo, (n+1)To), where it
/// aims, and its own intermediate quantities.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct TrackerOutput {
    /// V[n], m/s.
    pub v: f64,
    /// W[n], rad/s.
    pub w: f64,
    /// The point this step steers for, world frame (the avoider bends the field towards
    /// it): the paper's (xd, yd)[n+1], Kanayama's reference point, pure pursuit's goal.
    #[schemars(with = "[f64; 2]")]
    pub aim: Vec2,
    /// Whether the tracker is turning to a final heading at a stopped reference.
    pub finishing: bool,
    /// The tracker's own quantities, logged under its name in `/control`.
    #[serde(flatten)]
    pub diagnostics: Diagnostics,
}

/// A discrete-time tracking controller, stepped every To.
pub trait Tracker {
    /// Computes the command for the step that starts now.
    fn step(&mut self, input: &TrackerInput) -> TrackerOutput;
}

/// The registry: every tracker by name, spelled in one place ([`TrackerKind::name`]) for
/// the command line, world files, logs and tables alike.
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize,
)]
#[serde(into = "&'static str", try_from = "String")]
pub enum TrackerKind {
    /// Scaglia et al. 2010, linear interpolation: the paper's controller.
    #[default]
    Scaglia2010,
    /// Kanayama, Kimura, Miyazaki & Noguchi 1990.
    Kanayama1990,
    /// Input–output linearisation of a point ahead of the axle (Martins et al. 2008).
    Pointahead,
    /// Pure pursuit (Coulter 1992) with a speed law on the along-track error.
    PurePursuit,
}

impl TrackerKind {
    /// Every tracker, in a fixed order (tables, plots, ids).
    pub const ALL: [TrackerKind; 4] = [
        TrackerKind::Scaglia2010,
        TrackerKind::Kanayama1990,
        TrackerKind::Pointahead,
        TrackerKind::PurePursuit,
    ];

    pub fn name(self) -> &'static str {
        match self {
            TrackerKind::Scaglia2010 => "scaglia2010",
            TrackerKind::Kanayama1990 => "kanayama1990",
            TrackerKind::Pointahead => "pointahead",
            TrackerKind::PurePursuit => "pure_pursuit",
        }
    }

    /// A tracker of this kind with the world's gains, for the world's reference.
    pub fn build(self, gains: &TrackerGains, reference: &Reference) -> Box<dyn Tracker> {
        match self {
            TrackerKind::Scaglia2010 => {
                Box::new(LinearInterpolationTracker::new(gains.scaglia2010))
            }
            TrackerKind::Kanayama1990 => Box::new(KanayamaTracker::new(gains.kanayama1990)),
            TrackerKind::Pointahead => Box::new(PointAheadTracker::new(gains.pointahead)),
            TrackerKind::PurePursuit => Box::new(PurePursuitTracker::new(
                gains.pure_pursuit,
                reference.clone(),
            )),
        }
    }
}

impl std::fmt::Display for TrackerKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A name that is not a tracker's.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown tracker `{name}` (known: {known})")]
pub struct UnknownTracker {
    pub name: String,
    pub known: String,
}

/// The command line's, the world file's and the logs' way in: one place that reads a
/// tracker's name.
impl std::str::FromStr for TrackerKind {
    type Err = UnknownTracker;
    fn from_str(s: &str) -> Result<Self, UnknownTracker> {
        TrackerKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                let known: Vec<_> = TrackerKind::ALL.iter().map(|k| k.name()).collect();
                UnknownTracker {
                    name: s.into(),
                    known: known.join(", "),
                }
            })
    }
}

impl From<TrackerKind> for &'static str {
    fn from(kind: TrackerKind) -> Self {
        kind.name()
    }
}

impl TryFrom<String> for TrackerKind {
    type Error = UnknownTracker;
    fn try_from(name: String) -> Result<Self, UnknownTracker> {
        name.parse()
    }
}

/// Every tracker's gains, checked; a world carries all of them so that a sweep can switch
/// the tracker without touching the file.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrackerGains {
    /// kx, ky, kθ (To is the world's, shared by every tracker).
    pub scaglia2010: LicGains,
    pub kanayama1990: KanayamaGains,
    pub pointahead: PointAheadGains,
    pub pure_pursuit: PurePursuitGains,
}

impl TrackerGains {
    /// The gains of `kind` as a caption writes them: "kx = 0.9, ky = 0.9, kθ = 0.9".
    pub fn describe(&self, kind: TrackerKind) -> String {
        let value = match kind {
            TrackerKind::Scaglia2010 => serde_json::to_value(self.scaglia2010),
            TrackerKind::Kanayama1990 => serde_json::to_value(self.kanayama1990),
            TrackerKind::Pointahead => serde_json::to_value(self.pointahead),
            TrackerKind::PurePursuit => serde_json::to_value(self.pure_pursuit),
        };
        let Ok(serde_json::Value::Object(fields)) = value else {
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

    /// Checks every baseline's gains; an error names the field as the world file does
    /// (`tracker.kanayama1990.ky`). The paper's gains are checked with the file's own
    /// (each in (0, 1)).
    pub fn check_baselines(&self) -> Result<(), GainError> {
        let under = |table: &'static str| {
            move |e: GainError| GainError {
                field: format!("tracker.{table}.{}", e.field),
                ..e
            }
        };
        self.kanayama1990.check().map_err(under("kanayama1990"))?;
        self.pointahead.check().map_err(under("pointahead"))?;
        self.pure_pursuit.check().map_err(under("pure_pursuit"))?;
        Ok(())
    }
}

/// A gain that failed its check: its field and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct GainError {
    pub field: String,
    pub message: String,
}

/// Checks that a gain is finite and > 0.
pub(crate) fn positive_gain(field: &'static str, value: f64) -> Result<f64, GainError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(GainError {
            field: field.into(),
            message: format!("must be a finite number > 0, got {value}"),
        })
    }
}
