//! The ROS 2 messages the `ros2` profile writes, as serde structs whose fields follow
//! their `.msg` definitions in order (CDR has no field names: order and type are the
//! format). Serialised with `cdr-encoding`, little-endian, after the 4-byte encapsulation
//! header (see [`super::cdr`]).

use serde::{Serialize, Serializer};

/// builtin_interfaces/msg/Time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Time {
    pub sec: i32,
    pub nanosec: u32,
}

impl Time {
    /// Simulated nanoseconds since the run began; past `sec`'s 68 years it saturates
    /// rather than wrap.
    pub fn from_ns(ns: u64) -> Self {
        Self {
            sec: i32::try_from(ns / 1_000_000_000).unwrap_or(i32::MAX),
            nanosec: (ns % 1_000_000_000) as u32,
        }
    }
}

/// std_msgs/msg/Header.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Header {
    pub stamp: Time,
    pub frame_id: String,
}

impl Header {
    pub fn new(ns: u64, frame_id: &str) -> Self {
        Self {
            stamp: Time::from_ns(ns),
            frame_id: frame_id.into(),
        }
    }
}

/// geometry_msgs/msg/Vector3, and geometry_msgs/msg/Point (the same three float64s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Vector3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

/// geometry_msgs/msg/Quaternion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Quaternion {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}

impl Quaternion {
    /// A rotation by `theta` about z.
    pub fn yaw(theta: f64) -> Self {
        let (s, c) = (theta / 2.0).sin_cos();
        Self {
            x: 0.0,
            y: 0.0,
            z: s,
            w: c,
        }
    }
}

/// geometry_msgs/msg/Pose.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Pose {
    pub position: Vector3,
    pub orientation: Quaternion,
}

impl Pose {
    pub fn planar(p: crate::pose::Pose) -> Self {
        Self {
            position: Vector3 {
                x: p.x,
                y: p.y,
                z: 0.0,
            },
            orientation: Quaternion::yaw(p.theta),
        }
    }
}

/// geometry_msgs/msg/PoseStamped.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PoseStamped {
    pub header: Header,
    pub pose: Pose,
}

/// geometry_msgs/msg/Transform.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Transform {
    pub translation: Vector3,
    pub rotation: Quaternion,
}

/// geometry_msgs/msg/TransformStamped.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TransformStamped {
    pub header: Header,
    pub child_frame_id: String,
    pub transform: Transform,
}

/// tf2_msgs/msg/TFMessage.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TfMessage {
    pub transforms: Vec<TransformStamped>,
}

/// A 6 × 6 covariance, row-major: `float64[36]`, a fixed array (no length in CDR).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Covariance(pub [f64; 36]);

impl Serialize for Covariance {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        // serde derives arrays only up to 32; a tuple is how CDR writes a fixed array.
        use serde::ser::SerializeTuple;
        let mut t = s.serialize_tuple(36)?;
        for x in &self.0 {
            t.serialize_element(x)?;
        }
        t.end()
    }
}

/// geometry_msgs/msg/Twist.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Twist {
    pub linear: Vector3,
    pub angular: Vector3,
}

impl Twist {
    /// Forward speed `v` (m/s) and turn rate `w` (rad/s) of a planar robot.
    pub fn planar(v: f64, w: f64) -> Self {
        Self {
            linear: Vector3 {
                x: v,
                y: 0.0,
                z: 0.0,
            },
            angular: Vector3 {
                x: 0.0,
                y: 0.0,
                z: w,
            },
        }
    }
}

/// geometry_msgs/msg/PoseWithCovariance.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PoseWithCovariance {
    pub pose: Pose,
    pub covariance: Covariance,
}

/// geometry_msgs/msg/TwistWithCovariance.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TwistWithCovariance {
    pub twist: Twist,
    pub covariance: Covariance,
}

/// nav_msgs/msg/Odometry.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Odometry {
    pub header: Header,
    pub child_frame_id: String,
    pub pose: PoseWithCovariance,
    pub twist: TwistWithCovariance,
}

/// sensor_msgs/msg/LaserScan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LaserScan {
    pub header: Header,
    pub angle_min: f32,
    pub angle_max: f32,
    pub angle_increment: f32,
    pub time_increment: f32,
    pub scan_time: f32,
    pub range_min: f32,
    pub range_max: f32,
    pub ranges: Vec<f32>,
    pub intensities: Vec<f32>,
}

/// nav_msgs/msg/MapMetaData.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MapMetaData {
    pub map_load_time: Time,
    pub resolution: f32,
    pub width: u32,
    pub height: u32,
    pub origin: Pose,
}

/// nav_msgs/msg/OccupancyGrid.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OccupancyGrid {
    pub header: Header,
    pub info: MapMetaData,
    pub data: Vec<i8>,
}

/// nav_msgs/msg/Path.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Path {
    pub header: Header,
    pub poses: Vec<PoseStamped>,
}

/// rosgraph_msgs/msg/Clock.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Clock {
    pub clock: Time,
}

/// rcl_interfaces/msg/Log: what `/rosout` carries.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Log {
    pub stamp: Time,
    pub level: u8,
    pub name: String,
    pub msg: String,
    pub file: String,
    pub function: String,
    pub line: u32,
}

/// rcl_interfaces/msg/Log's levels.
pub mod log_level {
    pub const INFO: u8 = 20;
    pub const WARN: u8 = 30;
    pub const ERROR: u8 = 40;
}

/// std_msgs/msg/String, borrowed: the JSON telemetry's carrier.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Text<'a> {
    pub data: &'a str,
}

/// std_msgs/msg/String as read back.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
pub struct TextOwned {
    pub data: String,
}
