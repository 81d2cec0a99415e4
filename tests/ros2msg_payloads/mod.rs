//! Official ROS 2 Humble .msg definitions (ros2/common_interfaces, ros2/rcl_interfaces,
//! ros2/geometry2, branch `humble`), rosbag2-style `ros2msg` schema texts, and
//! CDR payloads built by hand.
//!
//! The payloads are written with explicit padding: every `pad(k)` below was worked out
//! by hand from the CDR rule "a primitive of size n starts at an offset (counted from
//! the byte after the 4-byte encapsulation header) that is a multiple of n", and the
//! comments give the offsets. The `Hand` writer only *asserts* alignment; it never
//! inserts padding by itself, so a slip in the hand computation panics.
#![allow(dead_code)]

pub const TIME: &str =
    include_str!("../../src/record/ros2/interfaces/builtin_interfaces__Time.msg");
pub const HEADER: &str = include_str!("../../src/record/ros2/interfaces/std_msgs__Header.msg");
pub const POINT: &str = include_str!("../../src/record/ros2/interfaces/geometry_msgs__Point.msg");
pub const QUATERNION: &str =
    include_str!("../../src/record/ros2/interfaces/geometry_msgs__Quaternion.msg");
pub const POSE: &str = include_str!("../../src/record/ros2/interfaces/geometry_msgs__Pose.msg");
pub const POSE_WITH_COV: &str =
    include_str!("../../src/record/ros2/interfaces/geometry_msgs__PoseWithCovariance.msg");
pub const VECTOR3: &str =
    include_str!("../../src/record/ros2/interfaces/geometry_msgs__Vector3.msg");
pub const TWIST: &str = include_str!("../../src/record/ros2/interfaces/geometry_msgs__Twist.msg");
pub const TWIST_WITH_COV: &str =
    include_str!("../../src/record/ros2/interfaces/geometry_msgs__TwistWithCovariance.msg");
pub const TRANSFORM: &str =
    include_str!("../../src/record/ros2/interfaces/geometry_msgs__Transform.msg");
pub const TRANSFORM_STAMPED: &str =
    include_str!("../../src/record/ros2/interfaces/geometry_msgs__TransformStamped.msg");
pub const TF_MESSAGE: &str =
    include_str!("../../src/record/ros2/interfaces/tf2_msgs__TFMessage.msg");
pub const LASER_SCAN: &str =
    include_str!("../../src/record/ros2/interfaces/sensor_msgs__LaserScan.msg");
pub const MAP_META_DATA: &str =
    include_str!("../../src/record/ros2/interfaces/nav_msgs__MapMetaData.msg");
pub const OCCUPANCY_GRID: &str =
    include_str!("../../src/record/ros2/interfaces/nav_msgs__OccupancyGrid.msg");
pub const ODOMETRY: &str = include_str!("../../src/record/ros2/interfaces/nav_msgs__Odometry.msg");
pub const LOG: &str = include_str!("../../src/record/ros2/interfaces/rcl_interfaces__Log.msg");
pub const CLOCK: &str = include_str!("../../src/record/ros2/interfaces/rosgraph_msgs__Clock.msg");

/// rosbag2's `ros2msg` encoding: the main text, then each dependency after a line of 80
/// '=' and a `MSG: pkg/Type` line.
pub fn schema(main: &str, deps: &[(&str, &str)]) -> String {
    let mut s = main.trim_end().to_string();
    for (name, text) in deps {
        s.push('\n');
        s.push_str(&"=".repeat(80));
        s.push_str("\nMSG: ");
        s.push_str(name);
        s.push('\n');
        s.push_str(text.trim_end());
    }
    s.push('\n');
    s
}

pub fn tf_schema() -> String {
    schema(
        TF_MESSAGE,
        &[
            ("geometry_msgs/TransformStamped", TRANSFORM_STAMPED),
            ("std_msgs/Header", HEADER),
            ("builtin_interfaces/Time", TIME),
            ("geometry_msgs/Transform", TRANSFORM),
            ("geometry_msgs/Vector3", VECTOR3),
            ("geometry_msgs/Quaternion", QUATERNION),
        ],
    )
}
pub fn scan_schema() -> String {
    schema(
        LASER_SCAN,
        &[
            ("std_msgs/Header", HEADER),
            ("builtin_interfaces/Time", TIME),
        ],
    )
}
pub fn grid_schema() -> String {
    schema(
        OCCUPANCY_GRID,
        &[
            ("std_msgs/Header", HEADER),
            ("builtin_interfaces/Time", TIME),
            ("nav_msgs/MapMetaData", MAP_META_DATA),
            ("geometry_msgs/Pose", POSE),
            ("geometry_msgs/Point", POINT),
            ("geometry_msgs/Quaternion", QUATERNION),
        ],
    )
}
pub fn odom_schema() -> String {
    schema(
        ODOMETRY,
        &[
            ("std_msgs/Header", HEADER),
            ("builtin_interfaces/Time", TIME),
            ("geometry_msgs/PoseWithCovariance", POSE_WITH_COV),
            ("geometry_msgs/Pose", POSE),
            ("geometry_msgs/Point", POINT),
            ("geometry_msgs/Quaternion", QUATERNION),
            ("geometry_msgs/TwistWithCovariance", TWIST_WITH_COV),
            ("geometry_msgs/Twist", TWIST),
            ("geometry_msgs/Vector3", VECTOR3),
        ],
    )
}
pub fn log_schema() -> String {
    // The `pkg/msg/Type` spelling, which rosbag2's docs also show.
    schema(LOG, &[("builtin_interfaces/msg/Time", TIME)])
}
pub fn clock_schema() -> String {
    schema(CLOCK, &[("builtin_interfaces/Time", TIME)])
}

/// A byte writer that never pads on its own (see the module doc).
pub struct Hand(pub Vec<u8>);
impl Hand {
    pub fn new() -> Self {
        Hand(vec![0x00, 0x01, 0x00, 0x00])
    }
    /// Offset counted from after the encapsulation header.
    pub fn at(&self) -> usize {
        self.0.len() - 4
    }
    /// Asserts the hand-computed offset of the next byte.
    pub fn expect_at(&mut self, off: usize) -> &mut Self {
        assert_eq!(self.at(), off, "hand-computed offset is off");
        self
    }
    pub fn pad(&mut self, k: usize) -> &mut Self {
        self.0.extend(std::iter::repeat_n(0, k));
        self
    }
    fn put(&mut self, b: &[u8]) -> &mut Self {
        assert_eq!(
            self.at() % b.len(),
            0,
            "misaligned {}-byte primitive at {}",
            b.len(),
            self.at()
        );
        self.0.extend_from_slice(b);
        self
    }
    pub fn u8(&mut self, v: u8) -> &mut Self {
        self.put(&[v])
    }
    pub fn i8(&mut self, v: i8) -> &mut Self {
        self.put(&v.to_le_bytes())
    }
    pub fn i32(&mut self, v: i32) -> &mut Self {
        self.put(&v.to_le_bytes())
    }
    pub fn u32(&mut self, v: u32) -> &mut Self {
        self.put(&v.to_le_bytes())
    }
    pub fn f32(&mut self, v: f32) -> &mut Self {
        self.put(&v.to_le_bytes())
    }
    pub fn f64(&mut self, v: f64) -> &mut Self {
        self.put(&v.to_le_bytes())
    }
    /// u32 length including the NUL, the bytes, the NUL.
    pub fn string(&mut self, s: &str) -> &mut Self {
        self.u32(s.len() as u32 + 1);
        self.0.extend_from_slice(s.as_bytes());
        self.0.push(0);
        self
    }
    pub fn done(&mut self) -> Vec<u8> {
        std::mem::take(&mut self.0)
    }
}

// ---- the six payloads ----------------------------------------------------------------

/// tf2_msgs/msg/TFMessage, two transforms (odom->base_link, map->odom).
pub fn tf_payload() -> Vec<u8> {
    let mut h = Hand::new();
    h.expect_at(0).u32(2); // transforms: sequence length
                           // [0] header.stamp
    h.expect_at(4).i32(10).u32(500_000_000);
    h.expect_at(12).string("odom"); // len 5 at 12, bytes 16..21
    h.pad(3).expect_at(24).string("base_link"); // len 10 at 24, bytes 28..38
    h.pad(2).expect_at(40); // float64: 38 -> 40
    h.f64(1.5).f64(-2.25).f64(0.0); // translation
    h.f64(0.0).f64(0.0).f64(0.25).f64(0.75); // rotation
                                             // [1]
    h.expect_at(96).i32(10).u32(500_000_000);
    h.expect_at(104).string("map"); // len 4 at 104, bytes 108..112
    h.expect_at(112).string("odom"); // len 5 at 112, bytes 116..121
    h.pad(7).expect_at(128); // float64: 121 -> 128 (a 4-byte rule would give 124)
    h.f64(3.0).f64(4.0).f64(0.0);
    h.f64(0.0).f64(0.0).f64(0.0).f64(1.0);
    h.expect_at(184);
    h.done()
}

/// sensor_msgs/msg/LaserScan, ranges [1.0, +inf, 2.5], intensities [].
pub fn scan_payload() -> Vec<u8> {
    let mut h = Hand::new();
    h.i32(7).u32(123);
    h.expect_at(8).string("laser"); // len 6 at 8, bytes 12..18
    h.pad(2).expect_at(20);
    h.f32(-1.5)
        .f32(1.5)
        .f32(1.5)
        .f32(0.0)
        .f32(0.1)
        .f32(0.05)
        .f32(30.0);
    h.expect_at(48).u32(3).f32(1.0).f32(f32::INFINITY).f32(2.5);
    h.expect_at(64).u32(0);
    h.expect_at(68);
    h.done()
}

/// nav_msgs/msg/OccupancyGrid 2x2, data [0, 100, -1, 50].
pub fn grid_payload() -> Vec<u8> {
    let mut h = Hand::new();
    h.i32(0).u32(0);
    h.expect_at(8).string("map"); // len 4 at 8, bytes 12..16
    h.expect_at(16).i32(1).u32(2); // info.map_load_time
    h.expect_at(24).f32(0.05).u32(2).u32(2); // resolution, width, height
    h.expect_at(36).pad(4).expect_at(40); // origin.position.x is a float64: 36 -> 40
    h.f64(-1.0).f64(-2.0).f64(0.0);
    h.f64(0.0).f64(0.0).f64(0.0).f64(1.0);
    h.expect_at(96).u32(4).i8(0).i8(100).i8(-1).i8(50);
    h.expect_at(104);
    h.done()
}

pub fn cov(seed: f64) -> [f64; 36] {
    std::array::from_fn(|i| if i % 7 == 0 { seed + i as f64 } else { 0.0 })
}

/// nav_msgs/msg/Odometry, frame "odom", child "base_link".
pub fn odom_payload() -> Vec<u8> {
    let mut h = Hand::new();
    h.i32(42).u32(1);
    h.expect_at(8).string("odom"); // len 5 at 8, bytes 12..17
    h.pad(3).expect_at(20).string("base_link"); // len 10 at 20, bytes 24..34
    h.pad(6).expect_at(40); // float64: 34 -> 40 (a 4-byte rule would give 36)
    h.f64(1.0).f64(2.0).f64(0.0); // pose.pose.position
    h.f64(0.0).f64(0.0).f64(0.6).f64(0.8); // pose.pose.orientation
    h.expect_at(96);
    for v in cov(0.1) {
        h.f64(v);
    }
    h.expect_at(384);
    h.f64(0.5).f64(0.0).f64(0.0).f64(0.0).f64(0.0).f64(-0.25); // twist.twist
    for v in cov(0.2) {
        h.f64(v);
    }
    h.expect_at(720);
    h.done()
}

/// rcl_interfaces/msg/Log, level INFO (20).
pub fn log_payload() -> Vec<u8> {
    let mut h = Hand::new();
    h.i32(3).u32(4);
    h.expect_at(8).u8(20); // level
    h.pad(3).expect_at(12).string("tracksim"); // len 9 at 12, bytes 16..25
    h.pad(3).expect_at(28).string("hi"); // len 3 at 28, bytes 32..35
    h.pad(1).expect_at(36).string("x.rs"); // len 5 at 36, bytes 40..45
    h.pad(3).expect_at(48).string("main"); // len 5 at 48, bytes 52..57
    h.pad(3).expect_at(60).u32(77); // line
    h.expect_at(64);
    h.done()
}

/// rosgraph_msgs/msg/Clock, 12.5 s.
pub fn clock_payload() -> Vec<u8> {
    let mut h = Hand::new();
    h.i32(12).u32(500_000_000);
    h.done()
}

/// The Clock payload written out literally, to check `Hand` itself.
pub const CLOCK_LITERAL: [u8; 12] = [
    0x00, 0x01, 0x00, 0x00, // encapsulation: CDR_LE, options 0
    0x0c, 0x00, 0x00, 0x00, // sec = 12
    0x00, 0x65, 0xcd, 0x1d, // nanosec = 500_000_000 = 0x1dcd6500
];

/// The first 48 bytes of the TFMessage payload written out literally.
pub const TF_LITERAL_PREFIX: [u8; 52] = [
    0x00, 0x01, 0x00, 0x00, // header
    0x02, 0x00, 0x00, 0x00, // @0  transforms.len = 2
    0x0a, 0x00, 0x00, 0x00, // @4  sec = 10
    0x00, 0x65, 0xcd, 0x1d, // @8  nanosec
    0x05, 0x00, 0x00, 0x00, // @12 frame_id len 5
    b'o', b'd', b'o', b'm', 0x00, // @16 "odom\0"
    0x00, 0x00, 0x00, // @21 pad to 24
    0x0a, 0x00, 0x00, 0x00, // @24 child_frame_id len 10
    b'b', b'a', b's', b'e', b'_', b'l', b'i', b'n', b'k', 0x00, // @28
    0x00, 0x00, // @38 pad to 40
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xf8, 0x3f, // @40 1.5f64
];
