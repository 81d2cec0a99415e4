//! A tracker's own quantities at one step, named as in its paper, under the tracker's
//! name: in `/control` they read `"tracker": "scaglia2010", "scaglia2010": {"xd": …,
//! "theta_ez": …}`, so a plot path names whose quantity it is. The name is open (any
//! tracker a user registers or runs as an external controller logs its own), so the
//! JSON is read back in its own order rather than into a fixed struct.

use crate::names::TrackerName;

/// The fields of a `/control` sample beside a tracker's quantities: a tracker named like
/// one would make its quantities a second field of that name (a log no reader could
/// read), so no controller may be (a test holds this list to the sample's fields).
pub const SAMPLE_FIELDS: [&str; 19] = [
    "tick",
    "t",
    "pose",
    "pose_in_world",
    "pose_in_odom",
    "reference",
    "ref_next",
    "v",
    "w",
    "aim",
    "finishing",
    "tracker",
    "v_out",
    "w_out",
    "avoidance",
    "clearance_m",
    "error_m",
    "error_truth_m",
    "inter_sample_max_m",
];
use serde::{Deserialize, Serialize};
use std::borrow::Cow;

/// A tracker's own quantities at one step, with the tracker's name.
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnostics {
    /// The tracker that computed them.
    pub tracker: TrackerName,
    /// (name, value), in the tracker's order.
    pub values: Vec<(Cow<'static, str>, f64)>,
}

impl Diagnostics {
    /// `tracker`'s quantities, named at compile time.
    pub fn new<const N: usize>(tracker: TrackerName, values: [(&'static str, f64); N]) -> Self {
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
        map.serialize_entry(self.tracker.as_str(), &Values(&self.values))?;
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
            Name(String),
            Values(Ordered<f64>),
            Other(serde::de::IgnoredAny),
        }
        let Ordered(mut entries) = Ordered::<Entry>::deserialize(deserializer)?;
        let tracker = entries
            .iter()
            .find_map(|(k, e)| match e {
                Entry::Name(name) if k == "tracker" => Some(name.clone()),
                _ => None,
            })
            .ok_or_else(|| serde::de::Error::missing_field("tracker"))?;
        let tracker = TrackerName::new(tracker).map_err(serde::de::Error::custom)?;
        let values = match entries.iter().position(|(k, _)| tracker == k.as_str()) {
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

/// The built-in trackers' names, for the schema's properties and examples.
const BUILT_IN: [TrackerName; 4] = [
    TrackerName::SCAGLIA2010,
    TrackerName::KANAYAMA1990,
    TrackerName::POINTAHEAD,
    TrackerName::PURE_PURSUIT,
];

impl schemars::JsonSchema for Diagnostics {
    fn schema_name() -> Cow<'static, str> {
        "Diagnostics".into()
    }

    /// `tracker`, the tracker's name, and under that name an object of numbers. The
    /// built-in trackers' entries are named; any other tracker's is an extra property.
    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        let mut properties = serde_json::Map::new();
        properties.insert("tracker".into(), tracker_names_schema());
        for name in BUILT_IN {
            properties.insert(
                name.as_str().into(),
                serde_json::json!({
                    "type": "object",
                    "additionalProperties": { "type": "number" },
                    "description": format!("{name}'s own quantities, when it is the tracker"),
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

/// A tracker's name in a schema: any name, the built-in ones as examples (a user's crate
/// and external controllers bring their own).
pub fn tracker_names_schema() -> serde_json::Value {
    let names: Vec<String> = BUILT_IN.iter().map(|k| k.to_string()).collect();
    serde_json::json!({
        "type": "string",
        "pattern": "^[A-Za-z0-9_-]{1,64}$",
        "examples": names,
    })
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn any_trackers_quantities_read_back_under_its_name() {
        let name = TrackerName::new("my_law").unwrap();
        let d = Diagnostics {
            tracker: name.clone(),
            values: vec![("gain".into(), 2.5), ("phase".into(), -1.0)],
        };
        let json = serde_json::to_string(&d).unwrap();
        assert_eq!(
            json,
            r#"{"tracker":"my_law","my_law":{"gain":2.5,"phase":-1.0}}"#
        );
        let back: Diagnostics = serde_json::from_str(&json).unwrap();
        assert_eq!(back, d);
    }
}
