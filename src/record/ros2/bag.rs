//! rosbag2 bag directories: what `ros2 bag record -o PATH` makes, and the `rosbag2`
//! metadata record that rosbag2's MCAP plugin writes into the file.
//!
//! A bag directory `PATH/` holds `PATH_0.mcap` and `metadata.yaml`, the bag's
//! `BagMetadata` under `rosbag2_bagfile_information`. Which fields, and how they are
//! written, is per distribution, read from rosbag2's sources (`bag_metadata.hpp`,
//! `yaml.hpp`, `metadata_io.cpp`, `qos.cpp`, `mcap_storage.cpp` of the humble and jazzy
//! branches):
//! - **Humble** (metadata version 5): no type hashes, no `custom_data` or `ros_distro`;
//!   a topic's `offered_qos_profiles` is one YAML string; the MCAP's `rosbag2` record holds
//!   only `ROS_DISTRO`.
//! - **Jazzy** (version 9): each topic's `type_description_hash` (RIHS01), the QoS as a
//!   YAML list with the policies' names, `custom_data` and `ros_distro`; channels carry a
//!   `topic_type_hash`; the `rosbag2` record holds `serialized_metadata`, the whole
//!   `BagMetadata` as YAML, which Jazzy's reader takes before the summary's figures.
//!
//! The YAML is written here in yaml-cpp's block layout (two-space indents, sequences
//! indented under their key, `""` and `~`), not by a YAML crate: the layout is
//! rosbag2's, and no maintained Rust emitter writes yaml-cpp's.
//!
//! The record in the file lists no files: a default log name is settled only when the log
//! is renamed at the end, after the record is written, and rosbag2's reader takes the
//! files from the directory, not from the record. `metadata.yaml` lists them.

use super::definitions::Qos;
use super::type_hash::rihs01;
pub use crate::record::profile::RosDistro;
use mcap::records::Metadata;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// The name of rosbag2's metadata record in an MCAP file.
pub const RECORD_NAME: &str = "rosbag2";

/// The bag directory's metadata file.
pub const METADATA_FILE: &str = "metadata.yaml";

/// One topic of a bag, as `topics_with_message_count` lists it.
#[derive(Debug, Clone, PartialEq)]
pub struct BagTopic {
    /// `/scan`.
    pub name: String,
    /// `sensor_msgs/msg/LaserScan`.
    pub type_name: String,
    /// Its offered QoS.
    pub qos: Qos,
    /// Messages on it.
    pub message_count: u64,
}

/// A bag's `BagMetadata`: what `metadata.yaml` and the `rosbag2` record hold.
#[derive(Debug, Clone, PartialEq)]
pub struct BagMetadata {
    /// The distribution whose layout it follows.
    pub distro: RosDistro,
    /// The first message's time, ns.
    pub starting_ns: u64,
    /// From the first message's time to the last's, ns.
    pub duration_ns: u64,
    /// Messages in the bag.
    pub message_count: u64,
    /// Its topics, in channel order.
    pub topics: Vec<BagTopic>,
    /// Its files, relative to the bag directory (none in the record; see the module).
    pub files: Vec<String>,
}

/// A string as yaml-cpp writes it: plain when it reads back as that string, else
/// double-quoted (a JSON string is a valid YAML double-quoted scalar).
fn scalar(s: &str) -> String {
    let plain = !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "_/.-".contains(c))
        && !s.starts_with(['-', '.'])
        && s.parse::<f64>().is_err()
        && !["true", "false", "null", "yes", "no", "on", "off", "y", "n"]
            .contains(&s.to_ascii_lowercase().as_str());
    if plain {
        s.to_string()
    } else {
        serde_json::to_string(s).expect("a string serialises")
    }
}

impl BagMetadata {
    /// The `BagMetadata` node in yaml-cpp's layout, each line led by `indent` spaces.
    fn yaml(&self, indent: usize) -> String {
        let version = self.distro.metadata_version();
        let pad = " ".repeat(indent);
        let mut out = String::new();
        let mut line = |text: String| {
            out.push_str(&pad);
            out.push_str(&text);
            out.push('\n');
        };
        line(format!("version: {version}"));
        line("storage_identifier: mcap".into());
        line(format!(
            "duration:\n{pad}  nanoseconds: {}",
            self.duration_ns
        ));
        line(format!(
            "starting_time:\n{pad}  nanoseconds_since_epoch: {}",
            self.starting_ns
        ));
        line(format!("message_count: {}", self.message_count));
        if self.topics.is_empty() {
            line("topics_with_message_count: []".into());
        } else {
            line("topics_with_message_count:".into());
        }
        for t in &self.topics {
            // The item's keys sit 4 in (`  - `), the topic's 6.
            let item = format!("{pad}    ");
            let inner = format!("{pad}      ");
            let mut text = format!("  - topic_metadata:\n{inner}name: {}\n", scalar(&t.name));
            let _ = writeln!(text, "{inner}type: {}", scalar(&t.type_name));
            let _ = writeln!(text, "{inner}serialization_format: cdr");
            if version >= 9 {
                let _ = writeln!(
                    text,
                    "{inner}offered_qos_profiles:\n{inner}  {}",
                    t.qos.yaml_item(true, &format!("{inner}  "))
                );
            } else {
                let qos = t.qos.yaml_item(false, "");
                let _ = writeln!(text, "{inner}offered_qos_profiles: {}", scalar(&qos));
            }
            if self.distro.has_type_hashes() {
                let _ = writeln!(
                    text,
                    "{inner}type_description_hash: {}",
                    rihs01(&t.type_name)
                );
            }
            let _ = write!(text, "{item}message_count: {}", t.message_count);
            line(text);
        }
        line("compression_format: \"\"".into());
        line("compression_mode: \"\"".into());
        let list = |key: &str, items: Vec<String>| {
            if items.is_empty() {
                format!("{key}: []")
            } else {
                format!("{key}:\n{}", items.join("\n"))
            }
        };
        line(list(
            "relative_file_paths",
            self.files
                .iter()
                .map(|f| format!("{pad}  - {}", scalar(f)))
                .collect(),
        ));
        line(list(
            "files",
            self.files
                .iter()
                .map(|f| {
                    format!(
                        "{pad}  - path: {}\n{pad}    starting_time:\n{pad}      \
                         nanoseconds_since_epoch: {}\n{pad}    duration:\n{pad}      \
                         nanoseconds: {}\n{pad}    message_count: {}",
                        scalar(f),
                        self.starting_ns,
                        self.duration_ns,
                        self.message_count
                    )
                })
                .collect(),
        ));
        if version >= 6 {
            line("custom_data: ~".into());
        }
        if version >= 8 {
            line(format!("ros_distro: {}", self.distro.name()));
        }
        // yaml-cpp ends the document without a newline.
        out.pop();
        out
    }

    /// `metadata.yaml`, as rosbag2's `MetadataIo::write_metadata` writes it.
    pub fn metadata_yaml(&self) -> String {
        format!("rosbag2_bagfile_information:\n{}", self.yaml(2))
    }

    /// The MCAP `rosbag2` record, as that distribution's `rosbag2_storage_mcap` writes it
    /// at close: Humble's `ROS_DISTRO`; Jazzy's `serialized_metadata` (`YAML::Dump` of the
    /// metadata, which names the distribution).
    pub fn record(&self) -> Metadata {
        let mut metadata = BTreeMap::new();
        match self.distro {
            RosDistro::Humble => {
                metadata.insert("ROS_DISTRO".to_string(), self.distro.name().to_string());
            }
            RosDistro::Jazzy => {
                metadata.insert("serialized_metadata".to_string(), self.yaml(0));
            }
        }
        Metadata {
            name: RECORD_NAME.into(),
            metadata,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bag(distro: RosDistro) -> BagMetadata {
        BagMetadata {
            distro,
            starting_ns: 0,
            duration_ns: 50_000_000_000,
            message_count: 3,
            topics: vec![
                BagTopic {
                    name: "/scan".into(),
                    type_name: "sensor_msgs/msg/LaserScan".into(),
                    qos: Qos { latched: false },
                    message_count: 2,
                },
                BagTopic {
                    name: "/plan".into(),
                    type_name: "nav_msgs/msg/Path".into(),
                    qos: Qos { latched: true },
                    message_count: 1,
                },
            ],
            files: vec!["lab_0.mcap".into()],
        }
    }

    #[test]
    fn humbles_metadata_has_the_qos_as_a_string_and_no_hash_or_distro() {
        let text = bag(RosDistro::Humble).metadata_yaml();
        assert!(text.starts_with("rosbag2_bagfile_information:\n  version: 5\n"));
        assert!(text.contains(
            "    - topic_metadata:\n        name: /scan\n        type: sensor_msgs/msg/LaserScan\n        serialization_format: cdr\n        offered_qos_profiles: \"- history: 1\\n  depth: 10\\n"
        ));
        assert!(text.contains("\n      message_count: 2\n    - topic_metadata:"));
        assert!(!text.contains("type_description_hash") && !text.contains("ros_distro"));
        assert!(text.ends_with("        nanoseconds: 50000000000\n      message_count: 3"));
        let record = bag(RosDistro::Humble).record();
        assert_eq!(record.metadata["ROS_DISTRO"], "humble");
    }

    #[test]
    fn jazzys_metadata_lists_the_qos_by_name_with_hashes_and_the_distro() {
        let text = bag(RosDistro::Jazzy).metadata_yaml();
        assert!(text.contains("  version: 9\n"));
        assert!(text.contains(
            "        offered_qos_profiles:\n          - history: keep_last\n            depth: 1\n            reliability: reliable\n            durability: transient_local\n            deadline:\n              sec: 0\n"
        ));
        assert!(text.contains(&format!(
            "        type_description_hash: {}\n      message_count: 1",
            rihs01("nav_msgs/msg/Path")
        )));
        assert!(text.ends_with("  custom_data: ~\n  ros_distro: jazzy"));
        let record = bag(RosDistro::Jazzy).record();
        let dumped = &record.metadata["serialized_metadata"];
        assert!(dumped.starts_with("version: 9\nstorage_identifier: mcap\n"));
        assert_eq!(
            RosDistro::of_record(&record.metadata),
            Some(RosDistro::Jazzy)
        );
    }

    #[test]
    fn a_name_that_yaml_would_misread_is_quoted() {
        assert_eq!(scalar("/scan"), "/scan");
        assert_eq!(scalar(""), "\"\"");
        assert_eq!(scalar("true"), "\"true\"");
        assert_eq!(scalar("1e3"), "\"1e3\"");
        assert_eq!(scalar("a: b"), "\"a: b\"");
    }
}
