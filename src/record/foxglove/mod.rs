//! The Foxglove profile (the default): Foxglove's well-known protobuf messages, which the
//! Foxglove app draws and the shipped layout (`foxglove/tracksim-layout.json`) names, and
//! tracksim's telemetry as JSON with its JSON Schema. Which topics, with which schemas,
//! is [`super::topic`]'s table; here, what each message holds (built in [`msg`]): `/tf`
//! is world → odom → base_link → laser, a scan's beam with no return is NaN (Foxglove
//! draws nothing for it), `/scene` the walls, boxes, reference and driven path.

pub mod msg;

use super::error::RecordError;
use super::profile::{Level, Profile};
use super::sink::{SchemaSpec, Sink};
use super::topic::{self, FoxgloveChannel, Name, Topics};
use crate::map::MapGrid;
use crate::pose::{Pose, Vec2};
use crate::sensors::laser::Scan;
use crate::sim::Sample;
use crate::world::World;
use std::collections::BTreeMap;

/// The `foxglove` profile's state through a run: the world, and the driven path drawn
/// in `/scene` so far.
pub struct Foxglove {
    world: World,
    /// The driven path, one point a sample.
    path: Vec<Vec2>,
    /// Points of `path` already sent, and path entities sent.
    path_sent: usize,
    path_updates: u64,
}

fn add_proto(
    sink: &mut Sink,
    topic: Name,
    schema: Option<foxglove::Schema>,
) -> Result<(), RecordError> {
    let schema = schema.expect("well-known schemas have one");
    let spec = SchemaSpec {
        name: &schema.name,
        encoding: &schema.encoding,
        data: &schema.data,
    };
    sink.add_channel(topic, spec, "protobuf", &BTreeMap::new())
}

impl Foxglove {
    /// The scene as of `ns`: walls and boxes again (a seek shows them), movable boxes
    /// where they are, and the path since the last update.
    fn write_scene(
        &mut self,
        sink: &mut Sink,
        ns: u64,
        poses: Option<&[Pose]>,
    ) -> Result<(), RecordError> {
        let from = self.path_sent.saturating_sub(1);
        // One message: a viewer that seeks shows the latest message of a topic, which
        // then holds the walls and boxes as well as what moved.
        let mut update = msg::static_scene(&self.world, ns);
        update.entities.extend(
            msg::moving_scene(
                &self.world,
                ns,
                poses,
                self.path_updates,
                &self.path[from..],
            )
            .entities,
        );
        sink.write_proto(topic::SCENE, ns, &update)?;
        self.path_updates += 1;
        self.path_sent = self.path.len();
        Ok(())
    }
}

impl Profile for Foxglove {
    const MCAP_PROFILE: &'static str = "";

    fn new(world: &World, _format: &crate::record::profile::LogFormat) -> Self {
        Self {
            world: world.clone(),
            path: Vec::new(),
            path_sent: 0,
            path_updates: 0,
        }
    }

    fn declare(&mut self, sink: &mut Sink, topics: &Topics) -> Result<(), RecordError> {
        for channel in topics.foxglove() {
            match channel {
                FoxgloveChannel::Proto { name, schema } => add_proto(sink, name, schema())?,
                // The telemetry as it is: JSON with its JSON Schema (the ROS 2 profile
                // wraps it in strings instead).
                FoxgloveChannel::Json { name, json } => {
                    sink.add_json_channel(name, &json.title, &json.schema.value())?
                }
            }
        }
        Ok(())
    }

    fn start(&mut self, sink: &mut Sink) -> Result<(), RecordError> {
        sink.write_proto(topic::SCENE, 0, &msg::static_scene(&self.world, 0))
    }

    fn sample(&mut self, sink: &mut Sink, ns: u64, s: &Sample) -> Result<(), RecordError> {
        let laser = self.world.laser;
        sink.write_proto(topic::TF, ns, &msg::transforms(ns, s, laser.as_ref()))?;
        sink.write_proto(
            topic::POSE_TRUTH,
            ns,
            &msg::pose_in_frame(ns, "world", s.pose_in_world),
        )?;
        sink.write_proto(
            topic::POSE_ODOM,
            ns,
            &msg::pose_in_frame(ns, "odom", s.pose_in_odom),
        )?;
        let r = &s.reference;
        let reference = Pose::new(r.position.x, r.position.y, r.heading);
        sink.write_proto(
            topic::POSE_REFERENCE,
            ns,
            &msg::pose_in_frame(ns, "world", reference),
        )?;
        self.path.push(s.pose_in_world.position());
        Ok(())
    }

    fn scan(&mut self, sink: &mut Sink, ns: u64, scan: &Scan) -> Result<(), RecordError> {
        sink.write_proto(topic::SCAN, ns, &msg::laser_scan(ns, scan))
    }

    fn event(
        &mut self,
        sink: &mut Sink,
        ns: u64,
        level: Level,
        text: String,
    ) -> Result<(), RecordError> {
        sink.write_proto(topic::EVENTS, ns, &msg::log(ns, level, text))
    }

    fn map(&mut self, sink: &mut Sink, ns: u64, grid: &MapGrid) -> Result<(), RecordError> {
        sink.write_proto(topic::MAP, ns, &msg::map_grid(ns, grid))
    }

    fn periodic(
        &mut self,
        sink: &mut Sink,
        ns: u64,
        obstacles: Option<&[Pose]>,
        last: bool,
        map_grew: bool,
    ) -> Result<(), RecordError> {
        // At the end, only what the last whole second did not send: the final sample's
        // point (taken after the last tick), the last part-second of path and map.
        if last && self.path.len() <= self.path_sent && !map_grew {
            return Ok(());
        }
        self.write_scene(sink, ns, obstacles)
    }
}
