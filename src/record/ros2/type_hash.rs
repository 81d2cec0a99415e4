//! Type hashes, `RIHS01_<sha256>` (REP 2011), as ROS 2 from Jazzy on attaches them to
//! every topic: rosbag2 stores them as the channel's `topic_type_hash` and the topic's
//! `type_description_hash` in `metadata.yaml`.
//!
//! The hash is SHA-256 of one JSON text (rosidl_generator_type_description's
//! `hashable_repr`): `{"type_description": T, "referenced_type_descriptions": [R…]}`,
//! T the type's description and R those of every type it refers to, directly or not,
//! sorted by name; each `{"type_name", "fields": [{"name", "type": {"type_id",
//! "capacity", "string_capacity", "nested_type_name"}}]}` in declaration order, no
//! constants and no defaults, written as Python's `json.dumps` writes it (`", "` and
//! `": "` separators). Field type ids are `type_description_interfaces/msg/FieldType`'s.
//!
//! Written here from the REP and the generator, not taken from a crate: none computes it
//! in Rust. The `.msg` texts are those the ROS 2 profile ships ([`super::definitions`]).

use super::definitions;
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;

/// `FieldType` id of a primitive `.msg` type (`type_description_interfaces`); `char` is
/// `uint8` and `byte` is `octet`, as rosidl maps `.msg` types to IDL.
fn primitive_id(base: &str) -> Option<u32> {
    Some(match base {
        "int8" => 2,
        "uint8" | "char" => 3,
        "int16" => 4,
        "uint16" => 5,
        "int32" => 6,
        "uint32" => 7,
        "int64" => 8,
        "uint64" => 9,
        "float32" => 10,
        "float64" => 11,
        "bool" => 15,
        "byte" => 16,
        "string" => 17,
        "wstring" => 18,
        _ => return None,
    })
}

/// `FieldType`'s offsets for a fixed array, a bounded and an unbounded sequence.
const ARRAY: u32 = 48;
const BOUNDED_SEQUENCE: u32 = 96;
const UNBOUNDED_SEQUENCE: u32 = 144;
/// `FieldType` ids of a bounded string and wide string (`string<=N`).
const BOUNDED_STRING: u32 = 21;
const BOUNDED_WSTRING: u32 = 22;

/// One field as the type description holds it.
struct Field {
    name: String,
    type_id: u32,
    capacity: u64,
    string_capacity: u64,
    nested_type_name: String,
}

/// `package/Type` or `package/msg/Type` → `package/msg/Type`.
fn full_name(name: &str, package: &str) -> String {
    let parts: Vec<&str> = name.split('/').collect();
    match parts.as_slice() {
        [ty] => format!("{package}/msg/{ty}"),
        [pkg, ty] => format!("{pkg}/msg/{ty}"),
        _ => name.to_string(),
    }
}

/// The fields of `type_name`'s shipped `.msg` text, constants left out.
fn fields(type_name: &str) -> Vec<Field> {
    let (package, _) = type_name.split_once('/').unwrap_or((type_name, ""));
    let mut out = Vec::new();
    for line in definitions::text_of(type_name).lines() {
        let line = line.split('#').next().unwrap_or("").trim();
        let mut words = line.split_whitespace();
        let (Some(ty), Some(name)) = (words.next(), words.next()) else {
            continue;
        };
        // A constant is `TYPE NAME=VALUE` (or `NAME =VALUE`): not part of the description.
        if name.contains('=') || words.next().is_some_and(|w| w.starts_with('=')) {
            continue;
        }
        let (base, array) = match ty.find('[') {
            Some(i) => (&ty[..i], Some(ty[i + 1..].trim_end_matches(']'))),
            None => (ty, None),
        };
        let (offset, capacity) = match array {
            None => (0, 0),
            Some("") => (UNBOUNDED_SEQUENCE, 0),
            Some(n) => match n.strip_prefix("<=") {
                Some(bound) => (BOUNDED_SEQUENCE, bound.parse().unwrap_or(0)),
                None => (ARRAY, n.parse().unwrap_or(0)),
            },
        };
        let (base, string_capacity) = match base.split_once("<=") {
            Some((b, n)) => (b, n.parse().unwrap_or(0)),
            None => (base, 0),
        };
        let (id, nested) = match primitive_id(base) {
            Some(17) if string_capacity > 0 => (BOUNDED_STRING, String::new()),
            Some(18) if string_capacity > 0 => (BOUNDED_WSTRING, String::new()),
            Some(id) => (id, String::new()),
            None => (1, full_name(base, package)),
        };
        out.push(Field {
            name: name.to_string(),
            type_id: offset + id,
            capacity,
            string_capacity,
            nested_type_name: nested,
        });
    }
    if out.is_empty() {
        // rosidl gives an empty message one member, so that every type has a field.
        out.push(Field {
            name: "structure_needs_at_least_one_member".into(),
            type_id: 3,
            capacity: 0,
            string_capacity: 0,
            nested_type_name: String::new(),
        });
    }
    out
}

/// A JSON string as Python's `json.dumps` writes it (`ensure_ascii`): the names here
/// are ASCII identifiers, which serde_json writes the same way.
fn json_string(s: &str) -> String {
    serde_json::to_string(s).expect("a string serialises")
}

fn description_json(type_name: &str, fields: &[Field]) -> String {
    let fields: Vec<String> = fields
        .iter()
        .map(|f| {
            format!(
                "{{\"name\": {}, \"type\": {{\"type_id\": {}, \"capacity\": {}, \
                 \"string_capacity\": {}, \"nested_type_name\": {}}}}}",
                json_string(&f.name),
                f.type_id,
                f.capacity,
                f.string_capacity,
                json_string(&f.nested_type_name)
            )
        })
        .collect();
    format!(
        "{{\"type_name\": {}, \"fields\": [{}]}}",
        json_string(type_name),
        fields.join(", ")
    )
}

/// The hashed JSON text of `type_name` (`nav_msgs/msg/Odometry`).
fn hashable(type_name: &str) -> String {
    let mut referenced: BTreeMap<String, Vec<Field>> = BTreeMap::new();
    let root = fields(type_name);
    let mut pending: Vec<String> = root
        .iter()
        .filter(|f| !f.nested_type_name.is_empty())
        .map(|f| f.nested_type_name.clone())
        .collect();
    while let Some(name) = pending.pop() {
        if name == type_name || referenced.contains_key(&name) {
            continue;
        }
        let nested = fields(&name);
        pending.extend(
            nested
                .iter()
                .filter(|f| !f.nested_type_name.is_empty())
                .map(|f| f.nested_type_name.clone()),
        );
        referenced.insert(name, nested);
    }
    let referenced: Vec<String> = referenced
        .iter()
        .map(|(name, fields)| description_json(name, fields))
        .collect();
    format!(
        "{{\"type_description\": {}, \"referenced_type_descriptions\": [{}]}}",
        description_json(type_name, &root),
        referenced.join(", ")
    )
}

/// The RIHS01 hash of `type_name` (`sensor_msgs/msg/LaserScan`), one of the types the
/// ROS 2 profile ships.
pub fn rihs01(type_name: &str) -> String {
    let digest = Sha256::digest(hashable(type_name).as_bytes());
    let mut out = String::with_capacity(7 + 64);
    out.push_str("RIHS01_");
    for byte in digest {
        out.push_str(&format!("{byte:02x}"));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hashes_of_rep_2011s_examples() {
        // What `ros2 interface` prints on Jazzy for these two (and rosbags computes).
        assert_eq!(
            rihs01("std_msgs/msg/String"),
            "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"
        );
        assert_eq!(
            rihs01("builtin_interfaces/msg/Time"),
            "RIHS01_b106235e25a4c5ed35098aa0a61a3ee9c9b18d197f398b0e4206cea9acf9c197"
        );
    }

    #[test]
    fn constants_are_not_fields_and_arrays_carry_their_kind() {
        let log = fields("rcl_interfaces/msg/Log");
        let names: Vec<&str> = log.iter().map(|f| f.name.as_str()).collect();
        assert_eq!(
            names,
            ["stamp", "level", "name", "msg", "file", "function", "line"]
        );
        let odometry = fields("geometry_msgs/msg/PoseWithCovariance");
        assert_eq!(odometry[1].type_id, ARRAY + 11);
        assert_eq!(odometry[1].capacity, 36);
        let grid = fields("nav_msgs/msg/OccupancyGrid");
        assert_eq!(grid[2].type_id, UNBOUNDED_SEQUENCE + 2);
        assert_eq!(grid[0].nested_type_name, "std_msgs/msg/Header");
    }
}
