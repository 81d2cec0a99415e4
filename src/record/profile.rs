//! A log's profile: how each message of its topics is encoded.
//!
//! [`super::topic`] declares which topics a log has; the [`super::Recorder`] decides
//! *when* something is logged (every sample, scan and event, the wheels every fourth servo
//! cycle, the scene and map every second); a profile decides *what* goes out for it.
//! Two profiles:
//! - [`super::foxglove::Foxglove`] (the default): Foxglove's well-known protobuf schemas,
//!   for the Foxglove app and the shipped layout;
//! - [`super::ros2::Ros2`]: ROS 2 messages in CDR with `ros2msg` schemas, for `ros2 bag`.
//!
//! Both carry tracksim's own telemetry (`/control`, `/wheels`, `/run/summary`) as JSON, so
//! `tracksim replay` reads either.

use super::error::RecordError;
use super::sink::Sink;
use super::topic::Topics;
use crate::map::MapGrid;
use crate::pose::Pose;
use crate::sensors::laser::Scan;
use crate::sim::Sample;
use crate::world::World;

pub use foxglove::messages::log::Level;

/// The profile a user picks: `--profile foxglove|ros2`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum LogProfile {
    /// Foxglove's well-known protobuf schemas, for the Foxglove app (`foxglove`).
    #[default]
    Foxglove,
    /// ROS 2 messages in CDR, as `ros2 bag` writes them (`ros2`).
    Ros2,
}

impl LogProfile {
    /// The profiles' names, as a message lists them.
    pub const NAMES: &'static str = "foxglove, ros2";

    /// The profile's name on the command line: `foxglove` or `ros2`.
    pub fn name(self) -> &'static str {
        match self {
            LogProfile::Foxglove => "foxglove",
            LogProfile::Ros2 => "ros2",
        }
    }

    /// The profile of a log, from its MCAP header's profile field.
    pub fn of_header(profile: &str) -> Self {
        if profile == "ros2" {
            LogProfile::Ros2
        } else {
            LogProfile::Foxglove
        }
    }
}

impl std::str::FromStr for LogProfile {
    type Err = crate::names::UnknownName;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "foxglove" => Ok(LogProfile::Foxglove),
            "ros2" => Ok(LogProfile::Ros2),
            other => Err(crate::names::UnknownName::new(
                "profile",
                other,
                ["foxglove", "ros2"],
            )),
        }
    }
}

/// The ROS 2 distribution whose rosbag2 a bag follows: `--ros-distro humble|jazzy`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum RosDistro {
    /// Humble Hawksbill (rosbag2 0.15, metadata version 5).
    Humble,
    /// Jazzy Jalisco (rosbag2 0.26, metadata version 9), the default.
    #[default]
    Jazzy,
}

impl RosDistro {
    /// Every distribution, as completions and messages list them.
    pub const ALL: [RosDistro; 2] = [RosDistro::Humble, RosDistro::Jazzy];

    /// The name rosbag2 records (`ROS_DISTRO`): `humble` or `jazzy`.
    pub fn name(self) -> &'static str {
        match self {
            RosDistro::Humble => "humble",
            RosDistro::Jazzy => "jazzy",
        }
    }

    /// The `BagMetadata` version that distribution's rosbag2 writes.
    pub fn metadata_version(self) -> u32 {
        match self {
            RosDistro::Humble => 5,
            RosDistro::Jazzy => 9,
        }
    }

    /// Whether its topics carry RIHS01 type hashes (REP 2011: from Iron on).
    pub fn has_type_hashes(self) -> bool {
        self.metadata_version() >= 7
    }

    /// The distribution a log's `rosbag2` record names, if it has one that names one.
    pub fn of_record(record: &std::collections::BTreeMap<String, String>) -> Option<Self> {
        let name = record.get("ROS_DISTRO").cloned().or_else(|| {
            let yaml = record.get("serialized_metadata")?;
            yaml.lines()
                .find_map(|l| l.strip_prefix("ros_distro: "))
                .map(str::to_string)
        })?;
        Self::ALL.into_iter().find(|d| d.name() == name)
    }
}

impl std::str::FromStr for RosDistro {
    type Err = crate::names::UnknownName;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|d| d.name() == s)
            .ok_or_else(|| {
                crate::names::UnknownName::new("ROS distribution", s, ["humble", "jazzy"])
            })
    }
}

/// How a log is written: its profile, and for the ROS 2 profile the distribution whose
/// rosbag2 it follows (`--profile`, `--ros-distro`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LogFormat {
    /// The messages' encoding.
    pub profile: LogProfile,
    /// The rosbag2 layout of a ROS 2 log (its `rosbag2` record, type hashes, bag
    /// directory); a Foxglove log has none.
    pub ros_distro: RosDistro,
}

impl From<LogProfile> for LogFormat {
    fn from(profile: LogProfile) -> Self {
        Self {
            profile,
            ..Self::default()
        }
    }
}

/// What a profile writes for each thing the recorder logs. Every method but `declare`
/// writes messages; the default `tick` and `periodic` write nothing, the default
/// `telemetry` the JSON as it is.
pub trait Profile: Sized + Send + 'static {
    /// The MCAP header's profile field: "" (none) or "ros2".
    const MCAP_PROFILE: &'static str;

    /// The profile's state for a run of `world`, written as `format` says.
    fn new(world: &World, format: &LogFormat) -> Self;

    /// Declares its channels for `topics`, the telemetry's among them, in its order
    /// ([`Topics::foxglove`], [`Topics::ros2`]).
    fn declare(&mut self, sink: &mut Sink, topics: &Topics) -> Result<(), RecordError>;

    /// After the last message, before the summary: what a profile writes once it knows
    /// everything written (the ROS 2 profile's `rosbag2` record). Nothing by default.
    fn end(&mut self, _sink: &mut Sink) -> Result<(), RecordError> {
        Ok(())
    }

    /// At t = 0, before any sample.
    fn start(&mut self, sink: &mut Sink) -> Result<(), RecordError>;

    /// A control sample at its time `ns`.
    fn sample(&mut self, sink: &mut Sink, ns: u64, sample: &Sample) -> Result<(), RecordError>;

    /// A laser scan at its time `ns`.
    fn scan(&mut self, sink: &mut Sink, ns: u64, scan: &Scan) -> Result<(), RecordError>;

    /// A line for the run's event log.
    fn event(
        &mut self,
        sink: &mut Sink,
        ns: u64,
        level: Level,
        text: String,
    ) -> Result<(), RecordError>;

    /// tracksim's JSON telemetry on `topic` (`/control`, `/wheels`, `/run/summary`, and
    /// those declared at run time): `json` is the message's JSON text. As it is, unless
    /// the profile must wrap it.
    fn telemetry(
        &mut self,
        sink: &mut Sink,
        topic: &str,
        ns: u64,
        json: &str,
    ) -> Result<(), RecordError> {
        sink.write_raw(topic, ns, json.as_bytes())
    }

    /// The obstacle map, each second it grew and at the end if it grew since.
    fn map(&mut self, sink: &mut Sink, ns: u64, grid: &MapGrid) -> Result<(), RecordError>;

    /// After tick `now` − 1, at `ns` = now · dt.
    fn tick(&mut self, _sink: &mut Sink, _now: u64, _ns: u64) -> Result<(), RecordError> {
        Ok(())
    }

    /// Every simulated second, and once more at the end (`last`): what changes slowly,
    /// such as a scene. `obstacles`: the movable obstacles' poses, where the world has a
    /// scene; `map_grew`: whether the obstacle map grew since the last call.
    fn periodic(
        &mut self,
        _sink: &mut Sink,
        _ns: u64,
        _obstacles: Option<&[Pose]>,
        _last: bool,
        _map_grew: bool,
    ) -> Result<(), RecordError> {
        Ok(())
    }
}
