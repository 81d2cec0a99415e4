//! The `ros2msg` schemas: each type's `.msg` text followed by its dependencies', as
//! rosbag2 concatenates them, and the channels' QoS as rosbag2 records it.
//!
//! The `.msg` files in `interfaces/` are verbatim copies of ROS 2 Humble's (Apache-2.0):
//! common_interfaces 4.2.4, rcl_interfaces 1.2.1, geometry2 0.25.8. Humble's, not a later
//! distribution's: they differ only in comments and in `Log`'s constants (`byte` for
//! `uint8`), and Humble is the oldest distribution that still reads MCAP.
//!
//! The concatenation follows rosbag2's `message_definition_cache.cpp` (Humble;
//! `local_message_definition_source.cpp` from Jazzy on): the root text first; then each
//! dependency, depth-first, each message's dependencies in sorted order, each once, after
//! a newline, a line of 80 `=`, and `MSG: package/Type` (no `/msg/`). Nothing reads the
//! text at playback (the schema name is the type); decoders such as Foxglove's do.

/// Every `.msg` text the ROS 2 profile needs, by `package/Type`.
const DEFINITIONS: &[(&str, &str)] = &[
    (
        "builtin_interfaces/Time",
        include_str!("interfaces/builtin_interfaces__Time.msg"),
    ),
    (
        "geometry_msgs/Point",
        include_str!("interfaces/geometry_msgs__Point.msg"),
    ),
    (
        "geometry_msgs/Pose",
        include_str!("interfaces/geometry_msgs__Pose.msg"),
    ),
    (
        "geometry_msgs/PoseStamped",
        include_str!("interfaces/geometry_msgs__PoseStamped.msg"),
    ),
    (
        "geometry_msgs/PoseWithCovariance",
        include_str!("interfaces/geometry_msgs__PoseWithCovariance.msg"),
    ),
    (
        "geometry_msgs/Quaternion",
        include_str!("interfaces/geometry_msgs__Quaternion.msg"),
    ),
    (
        "geometry_msgs/Transform",
        include_str!("interfaces/geometry_msgs__Transform.msg"),
    ),
    (
        "geometry_msgs/TransformStamped",
        include_str!("interfaces/geometry_msgs__TransformStamped.msg"),
    ),
    (
        "geometry_msgs/Twist",
        include_str!("interfaces/geometry_msgs__Twist.msg"),
    ),
    (
        "geometry_msgs/TwistWithCovariance",
        include_str!("interfaces/geometry_msgs__TwistWithCovariance.msg"),
    ),
    (
        "geometry_msgs/Vector3",
        include_str!("interfaces/geometry_msgs__Vector3.msg"),
    ),
    (
        "nav_msgs/MapMetaData",
        include_str!("interfaces/nav_msgs__MapMetaData.msg"),
    ),
    (
        "nav_msgs/OccupancyGrid",
        include_str!("interfaces/nav_msgs__OccupancyGrid.msg"),
    ),
    (
        "nav_msgs/Odometry",
        include_str!("interfaces/nav_msgs__Odometry.msg"),
    ),
    (
        "nav_msgs/Path",
        include_str!("interfaces/nav_msgs__Path.msg"),
    ),
    (
        "rcl_interfaces/Log",
        include_str!("interfaces/rcl_interfaces__Log.msg"),
    ),
    (
        "rosgraph_msgs/Clock",
        include_str!("interfaces/rosgraph_msgs__Clock.msg"),
    ),
    (
        "sensor_msgs/LaserScan",
        include_str!("interfaces/sensor_msgs__LaserScan.msg"),
    ),
    (
        "std_msgs/Header",
        include_str!("interfaces/std_msgs__Header.msg"),
    ),
    (
        "std_msgs/String",
        include_str!("interfaces/std_msgs__String.msg"),
    ),
    (
        "tf2_msgs/TFMessage",
        include_str!("interfaces/tf2_msgs__TFMessage.msg"),
    ),
];

const PRIMITIVES: &[&str] = &[
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
    "uint32", "int64", "uint64", "string",
];

/// The shipped `.msg` text of `type_name`, `package/msg/Type` or `package/Type`.
pub fn text_of(type_name: &str) -> &'static str {
    let (package, ty) = split(type_name);
    definition(&format!("{package}/{ty}"))
}

fn definition(name: &str) -> &'static str {
    DEFINITIONS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, text)| *text)
        .unwrap_or_else(|| panic!("no definition shipped for {name}"))
}

/// `package/msg/Type` or `package/Type` → (`package`, `Type`).
fn split(type_name: &str) -> (&str, &str) {
    let mut parts = type_name.split('/');
    let package = parts.next().unwrap_or("");
    let name = parts.next_back().unwrap_or("");
    (package, name)
}

/// The message types a definition's fields name, as `package/Type`, sorted, each once.
fn dependencies(package: &str, text: &str) -> Vec<String> {
    let mut deps = std::collections::BTreeSet::new();
    for line in text.lines() {
        let line = line.split('#').next().unwrap_or("").trim();
        let Some(field_type) = line.split_whitespace().next() else {
            continue;
        };
        // A constant (`uint8 DEBUG=10`) has a primitive type, so it is skipped here too.
        let base = field_type.split('[').next().unwrap_or(field_type);
        let base = base.split("<=").next().unwrap_or(base);
        if PRIMITIVES.contains(&base) || line.split_whitespace().nth(1).is_none() {
            continue;
        }
        deps.insert(if base.contains('/') {
            base.to_string()
        } else {
            format!("{package}/{base}")
        });
    }
    deps.into_iter().collect()
}

/// The schema data for `type_name` (`nav_msgs/msg/Odometry`), as rosbag2 writes it.
pub fn schema_text(type_name: &str) -> String {
    fn append(name: &str, seen: &mut Vec<String>, out: &mut String) {
        let (package, ty) = split(name);
        let text = definition(&format!("{package}/{ty}"));
        out.push_str(text);
        for dep in dependencies(package, text) {
            if !seen.contains(&dep) {
                seen.push(dep.clone());
                out.push('\n');
                out.push_str(&"=".repeat(80));
                out.push_str("\nMSG: ");
                out.push_str(&dep);
                out.push('\n');
                append(&dep, seen, out);
            }
        }
    }
    let mut out = String::new();
    append(type_name, &mut Vec::new(), &mut out);
    out
}

/// A topic's offered QoS, as rosbag2 records it: reliable, keep-last, automatic
/// liveliness, no deadline or lifespan; volatile (depth 10), or transient local (depth 1)
/// for a latched topic.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Qos {
    /// Transient local, depth 1 (a latched topic), rather than volatile, depth 10.
    pub latched: bool,
}

impl Qos {
    fn depth(self) -> u32 {
        if self.latched {
            1
        } else {
            10
        }
    }

    /// The profile's policies as rosbag2 writes them: rmw's integers (`types.h`: history
    /// 1 keep_last; reliability 1 reliable; durability 1 transient_local, 2 volatile;
    /// liveliness 1 automatic) before metadata version 9, their names from 9 on.
    fn policies(self, names: bool) -> [(&'static str, String); 4] {
        let pick = |int: u32, name: &str| {
            if names {
                name.to_string()
            } else {
                int.to_string()
            }
        };
        let durability = if self.latched {
            pick(1, "transient_local")
        } else {
            pick(2, "volatile")
        };
        [
            ("history", pick(1, "keep_last")),
            ("reliability", pick(1, "reliable")),
            ("durability", durability),
            ("liveliness", pick(1, "automatic")),
        ]
    }

    /// One profile as a YAML block (yaml-cpp's layout), every line after the first
    /// indented by `indent`, the first led by `- `.
    pub fn yaml_item(self, names: bool, indent: &str) -> String {
        let [history, reliability, durability, liveliness] = self.policies(names);
        let zero =
            |key: &str| format!("{indent}  {key}:\n{indent}    sec: 0\n{indent}    nsec: 0\n");
        format!(
            "- {}: {}\n{indent}  depth: {}\n{indent}  {}: {}\n{indent}  {}: {}\n{}{}{indent}  {}: {}\n{}{indent}  avoid_ros_namespace_conventions: false",
            history.0,
            history.1,
            self.depth(),
            reliability.0,
            reliability.1,
            durability.0,
            durability.1,
            zero("deadline"),
            zero("lifespan"),
            liveliness.0,
            liveliness.1,
            zero("liveliness_lease_duration"),
        )
    }
}

/// `offered_qos_profiles` of a channel, in rosbag2's integer form (Humble's; Jazzy reads
/// it too, but Humble cannot read Jazzy's names).
pub fn qos_yaml(latched: bool) -> String {
    Qos { latched }.yaml_item(false, "")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn blocks(text: &str) -> Vec<String> {
        text.lines()
            .filter_map(|l| l.strip_prefix("MSG: "))
            .map(str::to_string)
            .collect()
    }

    #[test]
    fn odometry_lists_its_dependencies_depth_first_in_sorted_order() {
        // The order rosbag2 writes for nav_msgs/msg/Odometry.
        assert_eq!(
            blocks(&schema_text("nav_msgs/msg/Odometry")),
            [
                "geometry_msgs/PoseWithCovariance",
                "geometry_msgs/Pose",
                "geometry_msgs/Point",
                "geometry_msgs/Quaternion",
                "geometry_msgs/TwistWithCovariance",
                "geometry_msgs/Twist",
                "geometry_msgs/Vector3",
                "std_msgs/Header",
                "builtin_interfaces/Time",
            ]
        );
    }

    #[test]
    fn separators_are_80_equals_after_a_blank_line() {
        let text = schema_text("tf2_msgs/msg/TFMessage");
        let separator = format!("\n\n{}\nMSG: ", "=".repeat(80));
        assert_eq!(text.matches(&separator).count(), blocks(&text).len());
        assert!(text.starts_with(definition("tf2_msgs/TFMessage")));
    }

    #[test]
    fn every_logged_type_has_its_definitions_shipped() {
        // schema_text panics on a type with no shipped text: none may be missing.
        use crate::record::topic::{Ros2Channel, Topics};
        for channel in Topics::builtin().ros2() {
            if let Ros2Channel::Typed { ty, .. } = channel {
                assert!(schema_text(ty.name).contains('\n'));
            }
        }
        assert!(schema_text(crate::record::ros2::STRING_TYPE).ends_with("string data\n"));
    }

    #[test]
    fn constants_and_primitives_are_not_dependencies() {
        assert_eq!(
            blocks(&schema_text("rcl_interfaces/msg/Log")),
            ["builtin_interfaces/Time"]
        );
        assert!(blocks(&schema_text("builtin_interfaces/msg/Time")).is_empty());
    }
}
