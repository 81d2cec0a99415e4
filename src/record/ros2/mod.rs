//! The ROS 2 profile: an MCAP file as `ros2 bag` writes one (header profile `ros2`,
//! `ros2msg` schemas, CDR payloads), so ROS 2 tools play it. Which topics, of which types,
//! is [`super::topic`]'s table (the JSON telemetry as std_msgs/msg/String); here, what
//! each message holds.
//!
//! Frames follow REP-105: `map` is the world (truth), `odom` where odometry began, and
//! map → odom is the transform that carries odometry's drift (a localiser's job on a real
//! robot; here, the truth). Twists are the mean over the last control period (the arc
//! that joins the two poses), as an encoder odometry node computes them, in base_link; covariances are zero (not
//! estimated). Time stamps are simulated time from 0: play with `use_sim_time`.

pub mod bag;
pub mod cdr;
pub mod definitions;
pub mod msg;
pub mod type_hash;

use super::error::RecordError;
use super::logged;
use super::profile::{Level, Profile};
use super::sink::{SchemaSpec, Sink};
use super::topic::{self, Ros2Channel, Topics, CLOCK_PERIOD_S};
use crate::map::MapGrid;
use crate::pose::{rotate, wrap_to_pi, Pose};
use crate::sensors::laser::Scan;
use crate::sim::Sample;
use crate::world::World;
use msg::{Header, Time};
use std::collections::BTreeMap;

/// The type that carries the JSON telemetry.
pub const STRING_TYPE: &str = "std_msgs/msg/String";

/// The telemetry channels' metadata key for their messages' JSON Schema.
pub const JSON_SCHEMA_KEY: &str = "json_schema";

/// At most this many poses in `/plan`: a long run's reference is strided to fit.
pub const PLAN_MAX_POSES: usize = 5000;

/// The `ros2` profile's state through a run: the world, the `/clock` period, and the
/// previous sample for the twists.
pub struct Ros2 {
    world: World,
    /// Whose rosbag2 the log follows: its `rosbag2` record and type hashes.
    distro: bag::RosDistro,
    /// The channels declared: topic, type, QoS; for the `rosbag2` record.
    declared: Vec<(String, &'static str, definitions::Qos)>,
    clock_ticks: u64,
    /// The previous sample's time and poses (odometry, truth), for the twists.
    previous: Option<(f64, Pose, Pose)>,
}

impl Ros2 {
    /// Ticks between `/clock` messages.
    pub fn clock_ticks(&self) -> u64 {
        self.clock_ticks
    }

    fn odometry(ns: u64, frame: &str, pose: Pose, twist: msg::Twist) -> msg::Odometry {
        msg::Odometry {
            header: Header::new(ns, frame),
            child_frame_id: "base_link".into(),
            pose: msg::PoseWithCovariance {
                pose: msg::Pose::planar(pose),
                covariance: msg::Covariance([0.0; 36]),
            },
            twist: msg::TwistWithCovariance {
                twist,
                covariance: msg::Covariance([0.0; 36]),
            },
        }
    }
}

/// The obstacle map as an OccupancyGrid in odom: 100 where a return fell, −1 (unknown)
/// elsewhere, since the map records hits, not free space.
fn occupancy_grid(ns: u64, grid: &MapGrid) -> msg::OccupancyGrid {
    {
        msg::OccupancyGrid {
            header: Header::new(ns, "odom"),
            info: msg::MapMetaData {
                map_load_time: Time::from_ns(ns),
                resolution: grid.cell_m as f32,
                width: grid.columns as u32,
                height: grid.rows as u32,
                origin: msg::Pose::planar(Pose::new(grid.corner.x, grid.corner.y, 0.0)),
            },
            data: grid
                .occupied
                .iter()
                .map(|&o| if o { 100 } else { -1 })
                .collect(),
        }
    }
}

/// Twist of base_link between two poses `dt` apart: the arc of constant curvature that
/// joins them (what a unicycle drives under a constant command), its length over dt and
/// its turn over dt. The chord lies along the mean heading, and is the arc shortened by
/// sinc(Δθ/2).
fn mean_twist(from: Pose, to: Pose, dt: f64) -> msg::Twist {
    let dtheta = wrap_to_pi(to.theta - from.theta);
    let half = dtheta / 2.0;
    let chord = rotate(-(from.theta + half), to.position() - from.position());
    let sinc = if half.abs() < 1e-9 {
        1.0
    } else {
        half.sin() / half
    };
    msg::Twist::planar(chord.x / sinc / dt, dtheta / dt)
}

impl Profile for Ros2 {
    const MCAP_PROFILE: &'static str = "ros2";

    fn new(world: &World, format: &super::LogFormat) -> Self {
        Self {
            world: world.clone(),
            distro: format.ros_distro,
            declared: Vec::new(),
            clock_ticks: ((CLOCK_PERIOD_S / world.dt).round() as u64).max(1),
            previous: None,
        }
    }

    fn declare(&mut self, sink: &mut Sink, topics: &Topics) -> Result<(), RecordError> {
        for channel in topics.ros2() {
            let mut metadata = BTreeMap::new();
            let (name, type_name, latched) = match &channel {
                Ros2Channel::Typed { name, ty } => (name.clone(), ty.name, ty.latched),
                // tracksim's telemetry as JSON text in std_msgs/msg/String: rosbag2 refuses
                // a bag whose channels mix serialisation formats (sequential_reader.cpp,
                // check_topics_serialization_formats), so a `json` channel would keep the
                // whole file from playing. The JSON Schema rides in the channel's metadata.
                Ros2Channel::Json { name, json } => {
                    metadata.insert(
                        JSON_SCHEMA_KEY.to_string(),
                        serde_json::to_string(&*json.schema.value()).expect("a schema serialises"),
                    );
                    (name.clone(), STRING_TYPE, false)
                }
            };
            metadata.insert(
                "offered_qos_profiles".to_string(),
                definitions::qos_yaml(latched),
            );
            // Jazzy's rosbag2_storage_mcap writes the type's hash beside its QoS.
            if self.distro.has_type_hashes() {
                metadata.insert("topic_type_hash".to_string(), type_hash::rihs01(type_name));
            }
            self.declared
                .push((name.to_string(), type_name, definitions::Qos { latched }));
            let text = definitions::schema_text(type_name);
            let spec = SchemaSpec {
                name: type_name,
                encoding: "ros2msg",
                data: text.as_bytes(),
            };
            sink.add_channel(name, spec, "cdr", &metadata)?;
        }
        Ok(())
    }

    fn telemetry(
        &mut self,
        sink: &mut Sink,
        topic: &str,
        ns: u64,
        json: &str,
    ) -> Result<(), RecordError> {
        cdr::write(sink, topic, ns, &msg::Text { data: json })
    }

    /// rosbag2's record, as its MCAP plugin writes it when the bag is closed.
    fn end(&mut self, sink: &mut Sink) -> Result<(), RecordError> {
        let (first, last) = sink.span().unwrap_or((0, 0));
        let counts = sink.counts();
        let topics: Vec<bag::BagTopic> = self
            .declared
            .iter()
            .map(|(name, ty, qos)| bag::BagTopic {
                name: name.clone(),
                type_name: ty.to_string(),
                qos: *qos,
                message_count: counts.get(name.as_str()).copied().unwrap_or(0),
            })
            .collect();
        let metadata = bag::BagMetadata {
            distro: self.distro,
            starting_ns: first,
            duration_ns: last - first,
            message_count: topics.iter().map(|t| t.message_count).sum(),
            topics,
            files: Vec::new(),
        };
        sink.write_metadata(metadata.record())
    }

    fn start(&mut self, sink: &mut Sink) -> Result<(), RecordError> {
        if let Some(laser) = &self.world.laser {
            let [x, y, theta] = laser.mount;
            let tf = msg::TfMessage {
                transforms: vec![transform(0, "base_link", "laser", Pose::new(x, y, theta))],
            };
            cdr::write(sink, topic::TF_STATIC, 0, &tf)?;
        }
        cdr::write(sink, topic::PLAN, 0, &plan(&self.world))?;
        cdr::write(
            sink,
            topic::CLOCK,
            0,
            &msg::Clock {
                clock: Time::from_ns(0),
            },
        )
    }

    fn sample(&mut self, sink: &mut Sink, ns: u64, s: &Sample) -> Result<(), RecordError> {
        let map_from_odom = logged::compose_inverse(s.pose_in_world, s.pose_in_odom);
        let tf = msg::TfMessage {
            transforms: vec![
                transform(ns, "map", "odom", map_from_odom),
                transform(ns, "odom", "base_link", s.pose_in_odom),
            ],
        };
        cdr::write(sink, topic::TF, ns, &tf)?;
        let (odom_twist, truth_twist) = match self.previous {
            Some((t, odom, truth)) if s.t > t => (
                mean_twist(odom, s.pose_in_odom, s.t - t),
                mean_twist(truth, s.pose_in_world, s.t - t),
            ),
            _ => (msg::Twist::planar(0.0, 0.0), msg::Twist::planar(0.0, 0.0)),
        };
        self.previous = Some((s.t, s.pose_in_odom, s.pose_in_world));
        cdr::write(
            sink,
            topic::ODOM,
            ns,
            &Self::odometry(ns, "odom", s.pose_in_odom, odom_twist),
        )?;
        cdr::write(
            sink,
            topic::GROUND_TRUTH,
            ns,
            &Self::odometry(ns, "map", s.pose_in_world, truth_twist),
        )?;
        cdr::write(
            sink,
            topic::CMD_VEL,
            ns,
            &msg::Twist::planar(s.v_out, s.w_out),
        )
    }

    fn scan(&mut self, sink: &mut Sink, ns: u64, scan: &Scan) -> Result<(), RecordError> {
        let ranges = scan
            .ranges
            .iter()
            .map(|&r| logged::range(r, scan.range_max).map_or(f32::INFINITY, |r| r as f32))
            .collect();
        cdr::write(sink, topic::SCAN, ns, &laser_scan(ns, &self.world, ranges))
    }

    fn event(
        &mut self,
        sink: &mut Sink,
        ns: u64,
        level: Level,
        text: String,
    ) -> Result<(), RecordError> {
        cdr::write(sink, topic::ROSOUT, ns, &log(ns, level, text))
    }

    fn tick(&mut self, sink: &mut Sink, now: u64, ns: u64) -> Result<(), RecordError> {
        if now.is_multiple_of(self.clock_ticks) {
            cdr::write(
                sink,
                topic::CLOCK,
                ns,
                &msg::Clock {
                    clock: Time::from_ns(ns),
                },
            )?;
        }
        Ok(())
    }

    fn map(&mut self, sink: &mut Sink, ns: u64, grid: &MapGrid) -> Result<(), RecordError> {
        cdr::write(sink, topic::MAP, ns, &occupancy_grid(ns, grid))
    }
}

fn transform(ns: u64, parent: &str, child: &str, p: Pose) -> msg::TransformStamped {
    msg::TransformStamped {
        header: Header::new(ns, parent),
        child_frame_id: child.into(),
        transform: msg::Transform {
            translation: msg::Vector3 {
                x: p.x,
                y: p.y,
                z: 0.0,
            },
            rotation: msg::Quaternion::yaw(p.theta),
        },
    }
}

/// A scan of `ranges` (already as logged: on the range grid, +inf for no return) from the
/// world's laser. The simulated scan is instantaneous, so `time_increment` is 0; the
/// model has no near dead zone, so `range_min` is 0 and no beam reads −inf.
pub fn laser_scan(ns: u64, world: &World, ranges: Vec<f32>) -> msg::LaserScan {
    let spec = world.laser.unwrap_or_default();
    let n = ranges.len().max(1) as f64;
    msg::LaserScan {
        header: Header::new(ns, "laser"),
        angle_min: spec.angle_min() as f32,
        angle_max: (spec.angle_min() + spec.angle_increment() * (n - 1.0)) as f32,
        angle_increment: spec.angle_increment() as f32,
        time_increment: 0.0,
        scan_time: (1.0 / spec.rate_hz) as f32,
        range_min: 0.0,
        range_max: spec.range_m as f32,
        ranges,
        intensities: Vec::new(),
    }
}

/// An event of the run as a `/rosout` message from node `tracksim`, its level mapped to
/// ROS's (fatal is ERROR).
pub fn log(ns: u64, level: Level, text: String) -> msg::Log {
    let level = match level {
        Level::Warning => msg::log_level::WARN,
        Level::Error | Level::Fatal => msg::log_level::ERROR,
        _ => msg::log_level::INFO,
    };
    msg::Log {
        stamp: Time::from_ns(ns),
        level,
        name: "tracksim".into(),
        msg: text,
        file: String::new(),
        function: String::new(),
        line: 0,
    }
}

/// The reference (xref, yref, θref) at every nTo until it stops (or the run ends), in
/// map, each pose stamped with its time; strided to [`PLAN_MAX_POSES`].
pub fn plan(world: &World) -> msg::Path {
    let end = world
        .reference
        .stops_at()
        .unwrap_or(world.duration)
        .min(world.duration);
    let steps = (end / world.to).floor().max(0.0) as usize;
    let stride = steps / PLAN_MAX_POSES + 1;
    // Every stride-th sample, and the last one always: the goal is never dropped.
    let last = (!steps.is_multiple_of(stride)).then_some(steps);
    let poses = (0..=steps)
        .step_by(stride)
        .chain(last)
        .map(|n| {
            let t = n as f64 * world.to;
            let r = world.reference.state(t);
            let ns = (t * 1e9).round() as u64;
            msg::PoseStamped {
                header: Header::new(ns, "map"),
                pose: msg::Pose::planar(Pose::new(r.position.x, r.position.y, r.heading)),
            }
        })
        .collect();
    msg::Path {
        header: Header::new(0, "map"),
        poses,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_strided_plan_keeps_its_last_pose() {
        // 5 001 samples of a circle that never stops: strided by 2, which leaves the last.
        let text = crate::world::builtin_text("circle")
            .unwrap()
            .replace("freeze_at = 27.3\n", "")
            .replace("duration = 35.0", "duration = 500.1");
        let world = crate::world::parse("circle", "circle", &text).unwrap();
        let end = world.reference.stops_at().unwrap_or(world.duration);
        let steps = (end / world.to).floor() as usize;
        assert_ne!(steps % (steps / PLAN_MAX_POSES + 1), 0, "the case to test");
        let plan = plan(&world);
        assert!(plan.poses.len() <= PLAN_MAX_POSES + 1);
        let goal = world.reference.state(steps as f64 * world.to).position;
        let last = plan.poses.last().unwrap().pose.position;
        assert_eq!((last.x, last.y), (goal.x, goal.y));
    }

    #[test]
    fn the_mean_twist_of_an_arc_is_its_speed_and_turn_rate() {
        // Along a circle of radius 2 m at v = 0.5 m/s for 0.4 s, from heading 1 rad.
        let (v, r, dt, theta0) = (0.5, 2.0, 0.4, 1.0);
        let w = v / r;
        let centre = crate::pose::Vec2::new(-r * f64::sin(theta0), r * f64::cos(theta0));
        let at = |theta: f64| {
            Pose::new(
                centre.x + r * theta.sin(),
                centre.y - r * theta.cos(),
                theta,
            )
        };
        let twist = mean_twist(at(theta0), at(theta0 + w * dt), dt);
        assert!((twist.linear.x - v).abs() < 1e-12);
        assert!((twist.angular.z - w).abs() < 1e-12);
        assert_eq!(twist.linear.y, 0.0);
    }
}
