//! Names of trackers and plants: open, so that a user's crate, a world file or the
//! command line can bring new ones, and spelled one way everywhere (world files, the
//! command line, logs, tables, sweep point ids, file names).
//!
//! A name is 1–64 characters of ASCII letters, digits, `_` and `-`: it goes into file
//! names (a sweep point's `<id>.json`) and JSON keys (a tracker's quantities in
//! `/control` sit under its name), so nothing else is allowed.

use std::borrow::Cow;
use std::fmt;

/// Longest name, characters.
pub const MAX_NAME_LEN: usize = 64;

/// Why a text is not a name.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("`{text}` is not a name: use 1 to {MAX_NAME_LEN} ASCII letters, digits, `_` or `-`")]
pub struct BadName {
    /// What was given.
    pub text: String,
}

/// Whether `text` may be a name.
pub fn is_name(text: &str) -> bool {
    !text.is_empty()
        && text.len() <= MAX_NAME_LEN
        && text
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-')
}

macro_rules! name_type {
    ($(#[$doc:meta])* $name:ident, $what:literal) => {
        $(#[$doc])*
        #[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
        pub struct $name(Cow<'static, str>);

        impl $name {
            /// A name known when the program is built.
            pub const fn of_static(name: &'static str) -> Self {
                Self(Cow::Borrowed(name))
            }

            /// A name that arrives at run time (a world file, the command line).
            pub fn new(text: impl Into<String>) -> Result<Self, BadName> {
                let text = text.into();
                if is_name(&text) {
                    Ok(Self(Cow::Owned(text)))
                } else {
                    Err(BadName { text })
                }
            }

            /// The name as text.
            pub fn as_str(&self) -> &str {
                &self.0
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(&self.0)
            }
        }

        impl AsRef<str> for $name {
            fn as_ref(&self) -> &str {
                &self.0
            }
        }

        impl PartialEq<str> for $name {
            fn eq(&self, other: &str) -> bool {
                *self.0 == *other
            }
        }

        impl PartialEq<&str> for $name {
            fn eq(&self, other: &&str) -> bool {
                *self.0 == **other
            }
        }

        impl std::str::FromStr for $name {
            type Err = BadName;
            fn from_str(s: &str) -> Result<Self, BadName> {
                Self::new(s)
            }
        }

        impl serde::Serialize for $name {
            fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                s.serialize_str(&self.0)
            }
        }

        impl<'de> serde::Deserialize<'de> for $name {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                let text = String::deserialize(d)?;
                Self::new(text).map_err(serde::de::Error::custom)
            }
        }

        impl schemars::JsonSchema for $name {
            fn schema_name() -> Cow<'static, str> {
                stringify!($name).into()
            }

            fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
                schemars::json_schema!({
                    "type": "string",
                    "pattern": "^[A-Za-z0-9_-]{1,64}$",
                    "description": concat!(
                        "A ", $what, "'s name: a built-in one or one a user's crate or ",
                        "the world registers"
                    ),
                })
            }
        }
    };
}

name_type!(
    /// A tracker's name: `scaglia2010`, `kanayama1990`, a named external controller, a
    /// tracker a user's crate registers.
    TrackerName,
    "tracker"
);

name_type!(
    /// A plant's name: `kinematic`, `physics`, `identified`, or one a user's crate
    /// registers.
    PlantName,
    "plant"
);

name_type!(
    /// A sensor's name: its `[sensors.NAME]` table and its `/sensors/NAME` topic.
    SensorName,
    "sensor"
);

impl TrackerName {
    /// Scaglia et al. 2010, the paper's controller (the default).
    pub const SCAGLIA2010: TrackerName = TrackerName::of_static("scaglia2010");
    /// Kanayama, Kimura, Miyazaki & Noguchi 1990.
    pub const KANAYAMA1990: TrackerName = TrackerName::of_static("kanayama1990");
    /// Input–output linearisation of a point ahead of the axle (Martins et al. 2008).
    pub const POINTAHEAD: TrackerName = TrackerName::of_static("pointahead");
    /// Pure pursuit (Coulter 1992).
    pub const PURE_PURSUIT: TrackerName = TrackerName::of_static("pure_pursuit");
}

impl Default for TrackerName {
    /// The paper's controller.
    fn default() -> Self {
        Self::SCAGLIA2010
    }
}

impl PlantName {
    /// The ideal unicycle.
    pub const KINEMATIC: PlantName = PlantName::of_static("kinematic");
    /// The Pioneer 2DX on rapier2d.
    pub const PHYSICS: PlantName = PlantName::of_static("physics");
    /// The identified model of Martins et al. 2008.
    pub const IDENTIFIED: PlantName = PlantName::of_static("identified");
}

impl Default for PlantName {
    /// The plant a world that names none runs on: the Pioneer 2DX on rapier2d, the robot
    /// the testbed is for.
    fn default() -> Self {
        Self::PHYSICS
    }
}

/// A name that is not in a registry: what it was, and the names that are.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown {what} `{name}` (known: {known})")]
pub struct UnknownName {
    /// What kind of name: "tracker", "plant", "sensor".
    pub what: &'static str,
    /// The name given.
    pub name: String,
    /// The names known, comma-separated.
    pub known: String,
}

impl UnknownName {
    /// `name`, not among `known`.
    pub fn new<S: AsRef<str>>(
        what: &'static str,
        name: &str,
        known: impl IntoIterator<Item = S>,
    ) -> Self {
        let known: Vec<String> = known.into_iter().map(|k| k.as_ref().to_string()).collect();
        Self {
            what,
            name: name.into(),
            known: known.join(", "),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_name_is_spelled_one_way_everywhere() {
        let name: TrackerName = "pure_pursuit".parse().unwrap();
        assert_eq!(name, TrackerName::PURE_PURSUIT);
        assert_eq!(serde_json::to_string(&name).unwrap(), "\"pure_pursuit\"");
        let back: TrackerName = serde_json::from_str("\"pure_pursuit\"").unwrap();
        assert_eq!(back, name);
        assert_eq!(name.to_string(), "pure_pursuit");
        for bad in ["", "a b", "a/b", "ü", &"x".repeat(65)] {
            assert!(bad.parse::<PlantName>().is_err(), "{bad:?}");
        }
        assert!(serde_json::from_str::<PlantName>("\"../etc\"").is_err());
    }
}
