//! The ROS 2 messages the `ros2` profile writes, as serde structs whose fields follow
//! their `.msg` definitions in order (CDR has no field names: order and type are the
//! format). Serialised with `cdr-encoding`, little-endian, after the 4-byte encapsulation
//! header (see [`super::cdr`]).

use serde::{Serialize, Serializer};

/// builtin_interfaces/msg/Time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Time {
    /// Whole seconds of the simulated clock (0 at the run's start).
    pub sec: i32,
    /// Nanoseconds past `sec`, below 10⁹.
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
    /// When the data was taken, in simulated time.
    pub stamp: Time,
    /// The frame the data is in (`map`, `odom`, `laser`…; for a transform, its parent).
    pub frame_id: String,
}

impl Header {
    /// A header stamped `ns` simulated nanoseconds after the run's start, in `frame_id`.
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
    /// x component (m for a point or translation, m/s or rad/s in a twist).
    pub x: f64,
    /// y component, in the units of `x`.
    pub y: f64,
    /// z component, in the units of `x` (0 for a planar robot's position).
    pub z: f64,
}

/// geometry_msgs/msg/Quaternion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Quaternion {
    /// x component (0 for a rotation about z).
    pub x: f64,
    /// y component (0 for a rotation about z).
    pub y: f64,
    /// z component: sin(θ/2) for a rotation by θ about z.
    pub z: f64,
    /// Scalar component: cos(θ/2) for a rotation by θ about z.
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
    /// Position in the message's frame (m; z is 0).
    pub position: Vector3,
    /// Orientation in the message's frame (a rotation about z by the heading θ).
    pub orientation: Quaternion,
}

impl Pose {
    /// A planar pose (x, y in m, θ in rad) as a 3-D pose: z = 0, turned by θ about z.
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
    /// Frame and time of the pose.
    pub header: Header,
    /// The pose, in the header's frame.
    pub pose: Pose,
}

/// geometry_msgs/msg/Transform.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Transform {
    /// Position of the child frame's origin in the parent frame (m).
    pub translation: Vector3,
    /// Rotation of the child frame relative to the parent frame.
    pub rotation: Quaternion,
}

/// geometry_msgs/msg/TransformStamped.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TransformStamped {
    /// Parent frame (`frame_id`) and time of the transform.
    pub header: Header,
    /// The frame that the transform places in the header's frame.
    pub child_frame_id: String,
    /// Pose of the child frame in the parent frame.
    pub transform: Transform,
}

/// tf2_msgs/msg/TFMessage.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TfMessage {
    /// The transforms, each parent → child.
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
    /// Linear velocity (m/s): x forward in base_link, y and z 0.
    pub linear: Vector3,
    /// Angular velocity (rad/s): z is the turn rate, x and y 0.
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
    /// Pose of base_link in the Odometry's frame (m, rad).
    pub pose: Pose,
    /// Covariance of x, y, z and the rotations about x, y, z (zero here: not estimated).
    pub covariance: Covariance,
}

/// geometry_msgs/msg/TwistWithCovariance.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TwistWithCovariance {
    /// Velocity of base_link, in base_link.
    pub twist: Twist,
    /// Covariance of the linear and angular velocity components (zero here: not estimated).
    pub covariance: Covariance,
}

/// nav_msgs/msg/Odometry.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Odometry {
    /// Frame of the pose (`odom` for odometry, `map` for the truth) and time of the sample.
    pub header: Header,
    /// Frame of the twist: `base_link`.
    pub child_frame_id: String,
    /// Pose of base_link in the header's frame.
    pub pose: PoseWithCovariance,
    /// Velocity of base_link, in base_link: the mean over the last control period.
    pub twist: TwistWithCovariance,
}

/// sensor_msgs/msg/LaserScan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LaserScan {
    /// Frame `laser`, stamped with the time of the scan (instantaneous: every beam at once).
    pub header: Header,
    /// Angle of the first beam in the laser frame (rad, counter-clockwise from x).
    pub angle_min: f32,
    /// Angle of the last beam in the laser frame (rad).
    pub angle_max: f32,
    /// Angle between consecutive beams (rad).
    pub angle_increment: f32,
    /// Time between consecutive beams (s): 0, the simulated scan is instantaneous.
    pub time_increment: f32,
    /// Time between scans (s): one over the laser's rate.
    pub scan_time: f32,
    /// Shortest range the laser reports (m): 0, the model has no near dead zone.
    pub range_min: f32,
    /// Longest range the laser reports (m).
    pub range_max: f32,
    /// Range of each beam (m), rounded to the log's 2⁻¹⁰ m grid; +inf where the beam had no return.
    pub ranges: Vec<f32>,
    /// Intensity of each beam (device units): empty, the model measures none.
    pub intensities: Vec<f32>,
}

/// nav_msgs/msg/MapMetaData.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MapMetaData {
    /// When the map was made (the simulated time of the message).
    pub map_load_time: Time,
    /// Side of a square cell (m).
    pub resolution: f32,
    /// Columns of the grid (cells, along x).
    pub width: u32,
    /// Rows of the grid (cells, along y).
    pub height: u32,
    /// Pose of cell (0, 0)'s corner in the map's frame (here the grid's lower-left corner in odom).
    pub origin: Pose,
}

/// nav_msgs/msg/OccupancyGrid.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OccupancyGrid {
    /// Frame (`odom`) and time of the map.
    pub header: Header,
    /// The grid's size, resolution and placement.
    pub info: MapMetaData,
    /// Occupancy of each cell, row-major from cell (0, 0): 100 where a laser return fell, −1
    /// (unknown) elsewhere.
    pub data: Vec<i8>,
}

/// nav_msgs/msg/Path.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Path {
    /// Frame (`map`) and time of the path.
    pub header: Header,
    /// The poses along the path, each stamped with its own time.
    pub poses: Vec<PoseStamped>,
}

/// rosgraph_msgs/msg/Clock.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Clock {
    /// The simulated time now.
    pub clock: Time,
}

/// rcl_interfaces/msg/Log: what `/rosout` carries.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Log {
    /// When the event happened, in simulated time.
    pub stamp: Time,
    /// Severity: one of [`log_level`]'s.
    pub level: u8,
    /// Name of the node that logged it: `tracksim`.
    pub name: String,
    /// The event's text.
    pub msg: String,
    /// Source file that logged it (empty: not recorded).
    pub file: String,
    /// Function that logged it (empty: not recorded).
    pub function: String,
    /// Source line that logged it (0: not recorded).
    pub line: u32,
}

/// rcl_interfaces/msg/Log's levels.
pub mod log_level {
    /// Informational event (rcl_interfaces/msg/Log `INFO`).
    pub const INFO: u8 = 20;
    /// Warning (rcl_interfaces/msg/Log `WARN`).
    pub const WARN: u8 = 30;
    /// Error; tracksim's fatal events too (rcl_interfaces/msg/Log `ERROR`).
    pub const ERROR: u8 = 40;
}

/// std_msgs/msg/String, borrowed: the JSON telemetry's carrier.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Text<'a> {
    /// The JSON text of one telemetry message.
    pub data: &'a str,
}

/// std_msgs/msg/String as read back.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
pub struct TextOwned {
    /// The JSON text of one telemetry message.
    pub data: String,
}
