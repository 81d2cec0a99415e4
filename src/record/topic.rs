//! Every topic a log can have, declared once: its name, its schema in each profile, how
//! often it is written, and what the ROS 2 profile does with it.
//!
//! Both profiles declare their channels from this table ([`super::foxglove`],
//! [`super::ros2`]), `replay --export-ros2` converts a Foxglove log by it
//! ([`super::export`]), and the code names a topic by its constant here, never by a
//! literal. When each message is written is the recorder's schedule
//! ([`super::writer`]); the period here says what that schedule is.
//!
//! The table is a list ([`Topics`]) built when a recorder starts: the built-in topics
//! first, then the JSON telemetry declared at run time, each with an owned name and its
//! JSON Schema (a sensor's `/sensors/<name>`). Order matters: a log's channel ids follow
//! it. The Foxglove profile declares its channels in the table's order; the ROS 2
//! profile its typed channels in that order and then its JSON ones, the order its logs
//! have always had.

use super::control::{control_schema, summary_schema, wheels_schema};
use super::error::TopicError;
use foxglove::messages::{FrameTransforms, Grid, LaserScan, Log, PoseInFrame, SceneUpdate};
use foxglove::Encode;
use std::borrow::Cow;
use std::sync::Arc;

/// The transform tree, each sample.
pub const TF: &str = "/tf";
/// The true pose (Foxglove).
pub const POSE_TRUTH: &str = "/pose/truth";
/// The pose by odometry (Foxglove).
pub const POSE_ODOM: &str = "/pose/odom";
/// The reference pose at each sample (Foxglove).
pub const POSE_REFERENCE: &str = "/pose/reference";
/// base_link → laser, latched (ROS 2).
pub const TF_STATIC: &str = "/tf_static";
/// The pose and twist by odometry (ROS 2).
pub const ODOM: &str = "/odom";
/// The true pose and twist (ROS 2).
pub const GROUND_TRUTH: &str = "/ground_truth";
/// Each laser scan, in the laser frame.
pub const SCAN: &str = "/scan";
/// Walls, boxes, the reference and the path driven (Foxglove).
pub const SCENE: &str = "/scene";
/// The command sent, after the avoider (ROS 2).
pub const CMD_VEL: &str = "/cmd_vel";
/// The obstacle map.
pub const MAP: &str = "/map";
/// The reference, whole (ROS 2).
pub const PLAN: &str = "/plan";
/// Simulated time (ROS 2).
pub const CLOCK: &str = "/clock";
/// The control samples, as JSON: every pose, the reference, the command.
pub const CONTROL: &str = "/control";
/// The onboard wheel servo, every [`WHEELS_EVERY_CYCLES`] cycles, as JSON (a plant with wheels only).
pub const WHEELS: &str = "/wheels";
/// The run's counters at the end, as JSON.
pub const SUMMARY: &str = "/run/summary";
/// Collisions, the freeze, the goal, the verdicts (Foxglove).
pub const EVENTS: &str = "/events";
/// Foxglove's `/events`, in ROS 2.
pub const ROSOUT: &str = "/rosout";

/// Servo cycles per `/wheels` message: 4, 20 ms on the Pioneer, still ten samples across
/// the servo's 0.15–0.25 s lag. Every cycle (200 a second) was half a lab log, most of it
/// MCAP's per-message records and index entries rather than data.
pub const WHEELS_EVERY_CYCLES: u64 = 4;

/// `/clock` every 10 ms of simulated time (the nearest whole number of ticks, at least
/// one): finer than any other topic of the log.
pub const CLOCK_PERIOD_S: f64 = 0.01;

/// A topic's name: a built-in's is static, one declared at run time owned.
pub type Name = Cow<'static, str>;

/// One topic of the log.
#[derive(Debug, Clone)]
pub struct Topic {
    /// The topic's name, as the Foxglove profile has it (`/scan`).
    pub name: Name,
    /// How often it is written.
    pub period: Period,
    /// What it is in each profile.
    pub kind: Kind,
}

/// How often a topic is written.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Period {
    /// Every control sample, To apart.
    EveryTo,
    /// Each laser scan.
    PerScan,
    /// Every this many onboard servo cycles (a plant with wheels only).
    ServoCycles(u64),
    /// Every this many seconds of simulated time, to the nearest whole tick, from 0.
    Every(f64),
    /// At the start, each simulated second, and at the end if anything changed since.
    EachSecond,
    /// Each simulated second in which it grew, and at the end if it grew since.
    WhenItGrows,
    /// Each event, as it happens (collisions, the freeze, the goal, the verdicts).
    AsTheyHappen,
    /// Once, at the start of the run (time 0).
    AtTheStart,
    /// Once, at the end of the run.
    AtTheEnd,
    /// As in the log it is read from: a topic declared at run time, exported.
    AsRecorded,
}

/// What a topic is, in each profile.
#[derive(Debug, Clone)]
pub enum Kind {
    /// tracksim's own telemetry, the same JSON text in both profiles: a `json` channel with
    /// its JSON Schema in the Foxglove profile; in the ROS 2 profile a
    /// std_msgs/msg/String whose channel metadata holds the schema under `json_schema`,
    /// since rosbag2 refuses a file whose channels mix serialisation formats. Export
    /// passes it through.
    Json(Json),
    /// A Foxglove well-known message (protobuf, its schema from the foxglove crate), and
    /// what the ROS 2 profile does with it.
    Foxglove {
        /// The protobuf schema, from the foxglove crate.
        schema: fn() -> Option<foxglove::Schema>,
        /// What the ROS 2 profile does with it.
        ros2: InRos2,
    },
    /// Only the ROS 2 profile has it: its type, what it is made from, and where the
    /// Foxglove profile has the same.
    Ros2Only {
        /// Its ROS 2 type and durability.
        ty: RosType,
        /// What its messages are made from.
        from: Source,
        /// Where the Foxglove profile has the same (a topic's name, or a few words).
        in_foxglove: &'static str,
    },
}

/// A JSON topic's schema: its title (the MCAP schema's name) and its JSON Schema; and,
/// for a topic the recorder writes by itself, what it reads and how often.
#[derive(Debug, Clone)]
pub struct Json {
    /// The MCAP schema's name (`tracksim.Control`).
    pub title: Name,
    /// The messages' JSON Schema.
    pub schema: JsonSchema,
    /// `Some` for a probe: a topic whose messages the recorder reads off the run at its
    /// period, with nothing else to write for it (a new one is this one declaration).
    pub probe: Option<Probe>,
}

/// A topic the recorder writes by itself: at every multiple of its period (`Every`
/// seconds, to the nearest whole tick, or `EveryTo`), after that tick, the JSON `read`
/// makes of the run's state.
#[derive(Debug, Clone, Copy)]
pub struct Probe {
    /// Makes the topic's message from the world and the run's state after the tick.
    pub read: fn(&crate::world::World, &crate::sim::SimState) -> serde_json::Value,
}

impl Probe {
    /// Ticks between messages of a probe written at `period`, on a world's clock; `None`
    /// for a period a probe cannot have.
    pub fn ticks(period: Period, world: &crate::world::World) -> Option<u64> {
        match period {
            Period::EveryTo => Some(world.to_ticks()),
            Period::Every(s) => Some(((s / world.dt()).round() as u64).max(1)),
            _ => None,
        }
    }
}

/// A JSON topic's JSON Schema: generated from a type, or given.
#[derive(Debug, Clone)]
pub enum JsonSchema {
    /// Generated from the message's type (schemars), as `schemas/*.schema.json` are.
    Of(fn() -> serde_json::Value),
    /// Given when the topic was declared.
    Given(Arc<serde_json::Value>),
}

impl JsonSchema {
    /// The schema, generated now if it is [`JsonSchema::Of`].
    pub fn value(&self) -> Cow<'_, serde_json::Value> {
        match self {
            JsonSchema::Of(generate) => Cow::Owned(generate()),
            JsonSchema::Given(schema) => Cow::Borrowed(schema),
        }
    }
}

/// A ROS 2 channel's type and durability.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RosType {
    /// The ROS 2 type's name (`sensor_msgs/msg/LaserScan`).
    pub name: &'static str,
    /// Published once and latched (transient local), so that a late subscriber, RViz
    /// opened after `ros2 bag play` started, still gets it.
    pub latched: bool,
}

impl RosType {
    const fn volatile(name: &'static str) -> Self {
        Self {
            name,
            latched: false,
        }
    }

    const fn latched(name: &'static str) -> Self {
        Self {
            name,
            latched: true,
        }
    }
}

/// What becomes of a Foxglove topic in the ROS 2 profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InRos2 {
    /// Written directly, under the same name, as this type: export converts each message.
    Direct(RosType),
    /// Written under another name, as this type: export converts each message.
    Renamed {
        /// The ROS 2 topic's name (`/rosout` for `/events`).
        name: &'static str,
        /// Its ROS 2 type and durability.
        ty: RosType,
    },
    /// Written under the same name, as this type, but rebuilt from `from`: export skips
    /// this topic's own messages.
    Rebuilt {
        /// Its ROS 2 type and durability.
        ty: RosType,
        /// What its messages are rebuilt from.
        from: Source,
    },
    /// No topic of its own: what it holds is in `topics`, made from `from`; export skips
    /// its messages.
    Within {
        /// The ROS 2 topics that hold what it holds.
        topics: &'static [&'static str],
        /// What those are made from.
        from: Source,
    },
    /// Deliberately not in the ROS 2 profile, for the reason given.
    LeftOut {
        /// Why the ROS 2 profile has no such topic.
        why: &'static str,
    },
}

/// What a rebuilt topic is made from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// Another topic's messages: a `/control` sample holds every pose and command.
    Topic(&'static str),
    /// The world, which the log's metadata holds.
    World,
    /// The simulation's tick clock.
    Clock,
}

/// The built-in topics, in the order their channels are declared.
static BUILTIN: &[Topic] = &[
    Topic {
        name: Cow::Borrowed(TF),
        period: Period::EveryTo,
        // Foxglove: world → odom → base_link → laser. ROS 2: REP-105's map → odom (the
        // drift of odometry) and odom → base_link; the laser's mount is /tf_static.
        kind: Kind::Foxglove {
            schema: FrameTransforms::get_schema,
            ros2: InRos2::Rebuilt {
                ty: RosType::volatile("tf2_msgs/msg/TFMessage"),
                from: Source::Topic(CONTROL),
            },
        },
    },
    Topic {
        name: Cow::Borrowed(POSE_TRUTH),
        period: Period::EveryTo,
        kind: Kind::Foxglove {
            schema: PoseInFrame::get_schema,
            ros2: InRos2::Within {
                topics: &[GROUND_TRUTH, TF],
                from: Source::Topic(CONTROL),
            },
        },
    },
    Topic {
        name: Cow::Borrowed(POSE_ODOM),
        period: Period::EveryTo,
        kind: Kind::Foxglove {
            schema: PoseInFrame::get_schema,
            ros2: InRos2::Within {
                topics: &[ODOM, TF],
                from: Source::Topic(CONTROL),
            },
        },
    },
    Topic {
        name: Cow::Borrowed(POSE_REFERENCE),
        period: Period::EveryTo,
        // The reference at every nTo is /plan's poses (and each sample's, /control's).
        kind: Kind::Foxglove {
            schema: PoseInFrame::get_schema,
            ros2: InRos2::Within {
                topics: &[PLAN],
                from: Source::World,
            },
        },
    },
    Topic {
        name: Cow::Borrowed(TF_STATIC),
        period: Period::AtTheStart,
        // Only when the world has a laser.
        kind: Kind::Ros2Only {
            ty: RosType::latched("tf2_msgs/msg/TFMessage"),
            from: Source::World,
            in_foxglove: "base_link → laser in every /tf",
        },
    },
    Topic {
        name: Cow::Borrowed(ODOM),
        period: Period::EveryTo,
        kind: Kind::Ros2Only {
            ty: RosType::volatile("nav_msgs/msg/Odometry"),
            from: Source::Topic(CONTROL),
            in_foxglove: POSE_ODOM,
        },
    },
    Topic {
        name: Cow::Borrowed(GROUND_TRUTH),
        period: Period::EveryTo,
        kind: Kind::Ros2Only {
            ty: RosType::volatile("nav_msgs/msg/Odometry"),
            from: Source::Topic(CONTROL),
            in_foxglove: POSE_TRUTH,
        },
    },
    Topic {
        name: Cow::Borrowed(SCAN),
        period: Period::PerScan,
        // No return: NaN for Foxglove (nothing drawn), +inf for ROS 2 (REP-117).
        kind: Kind::Foxglove {
            schema: LaserScan::get_schema,
            ros2: InRos2::Direct(RosType::volatile("sensor_msgs/msg/LaserScan")),
        },
    },
    Topic {
        name: Cow::Borrowed(SCENE),
        period: Period::EachSecond,
        kind: Kind::Foxglove {
            schema: SceneUpdate::get_schema,
            ros2: InRos2::LeftOut {
                why: "the Foxglove app's drawing of the walls, boxes and paths: in ROS 2 \
                      the obstacles seen are /map and the reference /plan, and no \
                      visualization_msgs marker of the world's walls is written",
            },
        },
    },
    Topic {
        name: Cow::Borrowed(CMD_VEL),
        period: Period::EveryTo,
        kind: Kind::Ros2Only {
            ty: RosType::volatile("geometry_msgs/msg/Twist"),
            from: Source::Topic(CONTROL),
            in_foxglove: "v_out, w_out of /control",
        },
    },
    Topic {
        name: Cow::Borrowed(MAP),
        period: Period::WhenItGrows,
        kind: Kind::Foxglove {
            schema: Grid::get_schema,
            ros2: InRos2::Direct(RosType::latched("nav_msgs/msg/OccupancyGrid")),
        },
    },
    Topic {
        name: Cow::Borrowed(PLAN),
        period: Period::AtTheStart,
        kind: Kind::Ros2Only {
            ty: RosType::latched("nav_msgs/msg/Path"),
            from: Source::World,
            in_foxglove: "the reference drawn in /scene",
        },
    },
    Topic {
        name: Cow::Borrowed(CLOCK),
        period: Period::Every(CLOCK_PERIOD_S),
        kind: Kind::Ros2Only {
            ty: RosType::volatile("rosgraph_msgs/msg/Clock"),
            from: Source::Clock,
            in_foxglove: "none: the Foxglove app plays by the log times",
        },
    },
    Topic {
        name: Cow::Borrowed(CONTROL),
        period: Period::EveryTo,
        kind: Kind::Json(Json {
            title: Cow::Borrowed("tracksim.Control"),
            probe: None,
            schema: JsonSchema::Of(control_schema),
        }),
    },
    Topic {
        name: Cow::Borrowed(WHEELS),
        period: Period::ServoCycles(WHEELS_EVERY_CYCLES),
        kind: Kind::Json(Json {
            title: Cow::Borrowed("tracksim.Wheels"),
            probe: None,
            schema: JsonSchema::Of(wheels_schema),
        }),
    },
    Topic {
        name: Cow::Borrowed(SUMMARY),
        period: Period::AtTheEnd,
        kind: Kind::Json(Json {
            title: Cow::Borrowed("tracksim.Summary"),
            probe: None,
            schema: JsonSchema::Of(summary_schema),
        }),
    },
    Topic {
        name: Cow::Borrowed(EVENTS),
        period: Period::AsTheyHappen,
        kind: Kind::Foxglove {
            schema: Log::get_schema,
            ros2: InRos2::Renamed {
                name: ROSOUT,
                ty: RosType::volatile("rcl_interfaces/msg/Log"),
            },
        },
    },
];

impl Topic {
    /// Whether the Foxglove profile has it.
    pub fn in_foxglove(&self) -> bool {
        !matches!(self.kind, Kind::Ros2Only { .. })
    }

    /// Its typed ROS 2 channel, if it has one: the channel's name and type.
    fn ros2_typed(&self) -> Option<Ros2Channel<'_>> {
        let (name, ty) = match &self.kind {
            Kind::Foxglove {
                ros2: InRos2::Direct(ty) | InRos2::Rebuilt { ty, .. },
                ..
            }
            | Kind::Ros2Only { ty, .. } => (self.name.clone(), *ty),
            Kind::Foxglove {
                ros2: InRos2::Renamed { name, ty },
                ..
            } => (Cow::Borrowed(*name), *ty),
            Kind::Foxglove { .. } | Kind::Json(_) => return None,
        };
        Some(Ros2Channel::Typed { name, ty })
    }
}

/// A channel of the Foxglove profile.
#[derive(Debug, Clone)]
pub enum FoxgloveChannel<'a> {
    /// A well-known message, protobuf.
    Proto {
        /// The channel's topic name.
        name: Name,
        /// The protobuf schema, from the foxglove crate.
        schema: fn() -> Option<foxglove::Schema>,
    },
    /// JSON telemetry with its JSON Schema.
    Json {
        /// The channel's topic name.
        name: Name,
        /// The topic's title and JSON Schema.
        json: &'a Json,
    },
}

/// A channel of the ROS 2 profile.
#[derive(Debug, Clone)]
pub enum Ros2Channel<'a> {
    /// A ROS 2 message type.
    Typed {
        /// The channel's topic name (a renamed topic's ROS 2 name).
        name: Name,
        /// Its ROS 2 type and durability.
        ty: RosType,
    },
    /// JSON telemetry, in std_msgs/msg/String.
    Json {
        /// The channel's topic name.
        name: Name,
        /// The topic's title and JSON Schema.
        json: &'a Json,
    },
}

impl Ros2Channel<'_> {
    /// The channel's topic name.
    pub fn name(&self) -> &str {
        match self {
            Ros2Channel::Typed { name, .. } | Ros2Channel::Json { name, .. } => name,
        }
    }
}

/// A log's topics: the built-in ones, then those declared at run time.
#[derive(Debug, Clone)]
pub struct Topics {
    list: Vec<Topic>,
}

impl Topics {
    /// The built-in topics.
    pub fn builtin() -> Self {
        Self {
            list: BUILTIN.to_vec(),
        }
    }

    /// Every topic, in the table's order.
    pub fn iter(&self) -> std::slice::Iter<'_, Topic> {
        self.list.iter()
    }

    /// The Foxglove profile's channels, in the order they are declared.
    pub fn foxglove(&self) -> impl Iterator<Item = FoxgloveChannel<'_>> {
        self.list.iter().filter_map(|t| {
            let name = t.name.clone();
            match &t.kind {
                Kind::Foxglove { schema, .. } => Some(FoxgloveChannel::Proto {
                    name,
                    schema: *schema,
                }),
                Kind::Json(json) => Some(FoxgloveChannel::Json { name, json }),
                Kind::Ros2Only { .. } => None,
            }
        })
    }

    /// The ROS 2 profile's channels, in the order they are declared: the typed ones, then
    /// the JSON telemetry (the order the profile's logs have always had).
    pub fn ros2(&self) -> impl Iterator<Item = Ros2Channel<'_>> {
        let typed = self.list.iter().filter_map(Topic::ros2_typed);
        let json = self.list.iter().filter_map(|t| match &t.kind {
            Kind::Json(json) => Some(Ros2Channel::Json {
                name: t.name.clone(),
                json,
            }),
            _ => None,
        });
        typed.chain(json)
    }

    /// The topic of this name (a Foxglove or a ROS 2-only name; not a renamed one's ROS 2
    /// name).
    pub fn get(&self, name: &str) -> Option<&Topic> {
        self.list.iter().find(|t| t.name == name)
    }

    /// Declares a JSON telemetry topic after the others: `name` (`/sensors/bumper`), its
    /// schema's `title` and its JSON Schema. It goes out as every JSON topic does, in
    /// both profiles, and an export passes it through. Its name must be new to both
    /// profiles.
    pub fn declare_json(
        &mut self,
        name: impl Into<Name>,
        title: impl Into<Name>,
        schema: serde_json::Value,
        period: Period,
    ) -> Result<(), TopicError> {
        self.declare(name.into(), title.into(), schema, period, None)
    }

    /// Declares a probe: a JSON topic the recorder writes by itself, every `period`
    /// (`EveryTo` or `Every(s)`), from what `probe` reads of the run.
    pub fn declare_probe(
        &mut self,
        name: impl Into<Name>,
        title: impl Into<Name>,
        schema: serde_json::Value,
        period: Period,
        probe: Probe,
    ) -> Result<(), TopicError> {
        if !matches!(period, Period::EveryTo | Period::Every(_)) {
            return Err(TopicError::Period(name.into().into_owned()));
        }
        self.declare(name.into(), title.into(), schema, period, Some(probe))
    }

    fn declare(
        &mut self,
        name: Name,
        title: Name,
        schema: serde_json::Value,
        period: Period,
        probe: Option<Probe>,
    ) -> Result<(), TopicError> {
        if !name.starts_with('/') {
            return Err(TopicError::NotAbsolute(name.into_owned()));
        }
        let ros2_names = self
            .ros2()
            .map(|c| c.name().to_string())
            .collect::<Vec<_>>();
        if self.get(&name).is_some() || ros2_names.iter().any(|n| *n == name) {
            return Err(TopicError::Taken(name.into_owned()));
        }
        self.list.push(Topic {
            name,
            period,
            kind: Kind::Json(Json {
                title,
                schema: JsonSchema::Given(Arc::new(schema)),
                probe,
            }),
        });
        Ok(())
    }
}

impl std::fmt::Display for Period {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Period::EveryTo => write!(f, "every To"),
            Period::PerScan => write!(f, "per scan"),
            Period::ServoCycles(n) => write!(f, "every {n} servo cycles"),
            Period::Every(s) => write!(f, "every {s} s"),
            Period::EachSecond => write!(f, "at the start, each second, at the end"),
            Period::WhenItGrows => write!(f, "each second it grew, and at the end"),
            Period::AsTheyHappen => write!(f, "as they happen"),
            Period::AtTheStart => write!(f, "once, at the start"),
            Period::AtTheEnd => write!(f, "once, at the end"),
            Period::AsRecorded => write!(f, "as recorded"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeSet;

    fn foxglove_names(topics: &Topics) -> Vec<String> {
        topics
            .foxglove()
            .map(|c| match c {
                FoxgloveChannel::Proto { name, .. } | FoxgloveChannel::Json { name, .. } => {
                    name.into_owned()
                }
            })
            .collect()
    }

    fn ros2_names(topics: &Topics) -> Vec<String> {
        topics.ros2().map(|c| c.name().to_string()).collect()
    }

    #[test]
    fn the_channels_are_declared_in_the_order_logs_have_always_had() {
        let topics = Topics::builtin();
        assert_eq!(
            foxglove_names(&topics),
            [
                TF,
                POSE_TRUTH,
                POSE_ODOM,
                POSE_REFERENCE,
                SCAN,
                SCENE,
                MAP,
                CONTROL,
                WHEELS,
                SUMMARY,
                EVENTS
            ]
        );
        assert_eq!(
            ros2_names(&topics),
            [
                TF,
                TF_STATIC,
                ODOM,
                GROUND_TRUTH,
                SCAN,
                CMD_VEL,
                MAP,
                PLAN,
                CLOCK,
                ROSOUT,
                CONTROL,
                WHEELS,
                SUMMARY
            ]
        );
    }

    #[test]
    fn every_name_is_one_topic_and_every_topic_named_is_declared() {
        let topics = Topics::builtin();
        let foxglove = foxglove_names(&topics);
        let ros2 = ros2_names(&topics);
        assert_eq!(
            foxglove.iter().collect::<BTreeSet<_>>().len(),
            foxglove.len()
        );
        assert_eq!(ros2.iter().collect::<BTreeSet<_>>().len(), ros2.len());
        for t in topics.iter() {
            let (within, from) = match &t.kind {
                Kind::Foxglove {
                    ros2: InRos2::Within { topics, from },
                    ..
                } => (*topics, Some(*from)),
                Kind::Foxglove {
                    ros2: InRos2::Rebuilt { from, .. },
                    ..
                }
                | Kind::Ros2Only { from, .. } => (&[][..], Some(*from)),
                _ => (&[][..], None),
            };
            for w in within {
                assert!(
                    ros2.contains(&w.to_string()),
                    "{}: {w} is not in ROS 2",
                    t.name
                );
            }
            if let Some(Source::Topic(source)) = from {
                assert!(
                    foxglove.contains(&source.to_string()),
                    "{}: {source}",
                    t.name
                );
            }
        }
    }

    #[test]
    fn a_json_topic_declared_at_run_time_follows_the_others_in_both_profiles() {
        let mut topics = Topics::builtin();
        let schema = serde_json::json!({"type": "object"});
        topics
            .declare_json("/sensors/bumper", "Bumper", schema.clone(), Period::EveryTo)
            .unwrap();
        assert_eq!(foxglove_names(&topics).last().unwrap(), "/sensors/bumper");
        assert_eq!(ros2_names(&topics).last().unwrap(), "/sensors/bumper");
        let Some(Ros2Channel::Json { json, .. }) = topics.ros2().last() else {
            panic!("a JSON channel");
        };
        assert_eq!(*json.schema.value(), schema);
        // A name either profile has is taken (/rosout is /events in ROS 2), and a name
        // is absolute.
        for name in ["/sensors/bumper", "/scan", "/rosout", "/clock"] {
            let e = topics.declare_json(name, "X", schema.clone(), Period::EveryTo);
            assert!(matches!(e, Err(TopicError::Taken(_))), "{name}");
        }
        let e = topics.declare_json("bumper", "X", schema, Period::EveryTo);
        assert!(matches!(e, Err(TopicError::NotAbsolute(_))));
    }

    #[test]
    fn the_readme_lists_every_topic() {
        let readme = include_str!("../../README.md");
        let topics = Topics::builtin();
        for name in foxglove_names(&topics)
            .into_iter()
            .chain(ros2_names(&topics))
        {
            assert!(readme.contains(&format!("`{name}`")), "{name}");
        }
    }
}
