//! tracksim's own ROS 2 message structs (`record::ros2::msg`) through its own CDR writer
//! (`record::ros2::cdr::encode_into`), compared byte for byte with the payloads built by
//! hand from the CDR spec (`ros2msg_payloads`), and decoded exactly by the independent
//! test-side decoder (`common/ros2msg.rs`) against the schema texts tracksim writes
//! (`record::ros2::definitions::schema_text`).
#[path = "common/ros2msg.rs"]
mod ros2msg;
mod ros2msg_payloads;
use ros2msg::{f, Value};
use ros2msg_payloads::*;
use tracksim::record::ros2::cdr::{encode_into, ENCAPSULATION};
use tracksim::record::ros2::definitions::schema_text;
use tracksim::record::ros2::msg::{
    Clock, Covariance, Header, LaserScan, Log, MapMetaData, OccupancyGrid, Odometry, Pose,
    PoseWithCovariance, Quaternion, TfMessage, Time, Transform, TransformStamped, Twist,
    TwistWithCovariance, Vector3,
};

/// The payload tracksim writes for `m`.
fn encode(m: &impl serde::Serialize) -> Vec<u8> {
    let mut out = Vec::new();
    encode_into(&mut out, m);
    out
}

/// Decodes `payload` as `type_name` against tracksim's schema text, exactly (nothing
/// trailing, all padding zero), and checks the value is the same as against the schema
/// assembled from the .msg files in the test (`hand_schema`).
fn decode(type_name: &str, hand_schema: &str, payload: &[u8]) -> Value {
    let ours = schema_text(type_name);
    let v = ros2msg::decode_exact(type_name, &ours, payload)
        .unwrap_or_else(|e| panic!("{type_name} against tracksim's schema: {e}\n{ours}"));
    let w = ros2msg::decode_exact(type_name, hand_schema, payload)
        .unwrap_or_else(|e| panic!("{type_name} against the hand schema: {e}"));
    assert_eq!(v, w, "{type_name}: the two schemas decode differently");
    v
}

fn hdr(sec: i32, nanosec: u32, frame: &str) -> Header {
    Header {
        stamp: Time { sec, nanosec },
        frame_id: frame.into(),
    }
}
fn v3(x: f64, y: f64, z: f64) -> Vector3 {
    Vector3 { x, y, z }
}
fn q(x: f64, y: f64, z: f64, w: f64) -> Quaternion {
    Quaternion { x, y, z, w }
}
#[test]
fn tf_message() {
    let m = TfMessage {
        transforms: vec![
            TransformStamped {
                header: hdr(10, 500_000_000, "odom"),
                child_frame_id: "base_link".into(),
                transform: Transform {
                    translation: v3(1.5, -2.25, 0.0),
                    rotation: q(0.0, 0.0, 0.25, 0.75),
                },
            },
            TransformStamped {
                header: hdr(10, 500_000_000, "map"),
                child_frame_id: "odom".into(),
                transform: Transform {
                    translation: v3(3.0, 4.0, 0.0),
                    rotation: q(0.0, 0.0, 0.0, 1.0),
                },
            },
        ],
    };
    let p = encode(&m);
    assert_eq!(p, tf_payload());
    assert_eq!(&p[..52], &TF_LITERAL_PREFIX[..]);
    let v = decode("tf2_msgs/msg/TFMessage", &tf_schema(), &p);
    assert_eq!(v["transforms"].as_array().unwrap().len(), 2);
    assert_eq!(
        v["transforms[0].child_frame_id"],
        Value::String("base_link".into())
    );
    assert_eq!(v["transforms[1].transform.translation.y"], Value::F64(4.0));
    assert_eq!(v["transforms[1].transform.rotation.w"], Value::F64(1.0));
}

#[test]
fn laser_scan() {
    let m = LaserScan {
        header: hdr(7, 123, "laser"),
        angle_min: -1.5,
        angle_max: 1.5,
        angle_increment: 1.5,
        time_increment: 0.0,
        scan_time: 0.1,
        range_min: 0.05,
        range_max: 30.0,
        ranges: vec![1.0, f32::INFINITY, 2.5],
        intensities: vec![],
    };
    let p = encode(&m);
    assert_eq!(p, scan_payload());
    let v = decode("sensor_msgs/msg/LaserScan", &scan_schema(), &p);
    assert_eq!(v["header.frame_id"], Value::String("laser".into()));
    assert_eq!(v["scan_time"], Value::F32(0.1));
    assert_eq!(v["ranges[1]"], Value::F32(f32::INFINITY));
    assert_eq!(v["intensities"], Value::Array(vec![]));
}

#[test]
fn occupancy_grid() {
    let m = OccupancyGrid {
        header: hdr(0, 0, "map"),
        info: MapMetaData {
            map_load_time: Time { sec: 1, nanosec: 2 },
            resolution: 0.05,
            width: 2,
            height: 2,
            // geometry_msgs/Point is written with tracksim's Vector3 (same three float64s).
            origin: Pose {
                position: v3(-1.0, -2.0, 0.0),
                orientation: q(0.0, 0.0, 0.0, 1.0),
            },
        },
        data: vec![0, 100, -1, 50],
    };
    let p = encode(&m);
    assert_eq!(p, grid_payload());
    let v = decode("nav_msgs/msg/OccupancyGrid", &grid_schema(), &p);
    assert_eq!(v["info.map_load_time.nanosec"], Value::U32(2));
    assert_eq!(v["info.resolution"], Value::F32(0.05));
    assert_eq!(f(&v, "info.origin.position.y"), -2.0);
    assert_eq!(v["data"].i64s().unwrap(), vec![0, 100, -1, 50]);
}

#[test]
fn odometry() {
    let m = Odometry {
        header: hdr(42, 1, "odom"),
        child_frame_id: "base_link".into(),
        pose: PoseWithCovariance {
            pose: Pose {
                position: v3(1.0, 2.0, 0.0),
                orientation: q(0.0, 0.0, 0.6, 0.8),
            },
            covariance: Covariance(cov(0.1)),
        },
        twist: TwistWithCovariance {
            twist: Twist {
                linear: v3(0.5, 0.0, 0.0),
                angular: v3(0.0, 0.0, -0.25),
            },
            covariance: Covariance(cov(0.2)),
        },
    };
    // Twist::planar is how the profile builds this twist: the same bytes.
    assert_eq!(m.twist.twist, Twist::planar(0.5, -0.25));
    let p = encode(&m);
    assert_eq!(p.len(), 4 + 720);
    assert_eq!(p, odom_payload());
    let v = decode("nav_msgs/msg/Odometry", &odom_schema(), &p);
    assert_eq!(v["child_frame_id"], Value::String("base_link".into()));
    assert_eq!(f(&v, "pose.pose.orientation.z"), 0.6);
    assert_eq!(v["pose.covariance"].f64s().unwrap(), cov(0.1).to_vec());
    assert_eq!(f(&v, "twist.twist.angular.z"), -0.25);
    assert_eq!(v["twist.covariance"].f64s().unwrap(), cov(0.2).to_vec());
}

#[test]
fn log() {
    let m = Log {
        stamp: Time { sec: 3, nanosec: 4 },
        level: tracksim::record::ros2::msg::log_level::INFO,
        name: "tracksim".into(),
        msg: "hi".into(),
        file: "x.rs".into(),
        function: "main".into(),
        line: 77,
    };
    let p = encode(&m);
    assert_eq!(p, log_payload());
    let v = decode("rcl_interfaces/msg/Log", &log_schema(), &p);
    assert_eq!(v["level"], Value::U8(20));
    assert_eq!(v["function"], Value::String("main".into()));
    assert_eq!(v["line"], Value::U32(77));
    assert_eq!(
        v.names(),
        ["stamp", "level", "name", "msg", "file", "function", "line"]
    );
}

#[test]
fn clock() {
    let m = Clock {
        clock: Time::from_ns(12_500_000_000),
    };
    assert_eq!(
        m.clock,
        Time {
            sec: 12,
            nanosec: 500_000_000
        }
    );
    let p = encode(&m);
    assert_eq!(p, clock_payload());
    assert_eq!(p, CLOCK_LITERAL);
    let v = decode("rosgraph_msgs/msg/Clock", &clock_schema(), &p);
    assert_eq!(v["clock.sec"], Value::I32(12));
    assert_eq!(v["clock.nanosec"], Value::U32(500_000_000));
    // encode_into appends: what was in the buffer stays, and alignment is still counted
    // from the byte after the encapsulation header.
    let mut buf = vec![0xaa, 0xbb, 0xcc];
    encode_into(&mut buf, &m);
    assert_eq!(&buf[..3], [0xaa, 0xbb, 0xcc]);
    assert_eq!(buf[3..], p[..]);
}

#[test]
fn covariance_is_36_float64s_without_a_length() {
    let c: [f64; 36] = std::array::from_fn(|i| i as f64 + 0.5);
    let body: Vec<u8> = c.iter().flat_map(|x| x.to_le_bytes()).collect();
    assert_eq!(body.len(), 288);
    // Alone: the header, then exactly the 36 float64s.
    let p = encode(&Covariance(c));
    assert_eq!(p.len(), 4 + 288);
    assert_eq!(p[..4], ENCAPSULATION);
    assert_eq!(p[4..], body[..]);
    // After a 4-byte field: 4 bytes of zero padding to the 8-byte boundary, then the
    // 288 bytes, with no u32 count anywhere.
    let p = encode(&(7u32, Covariance(c)));
    assert_eq!(p.len(), 4 + 8 + 288);
    assert_eq!(p[4..8], 7u32.to_le_bytes());
    assert_eq!(p[8..12], [0, 0, 0, 0]);
    assert_eq!(p[12..], body[..]);
    // In its message, decoded as float64[36].
    let m = PoseWithCovariance {
        pose: Pose {
            position: v3(1.0, 2.0, 3.0),
            orientation: q(0.0, 0.0, 0.0, 1.0),
        },
        covariance: Covariance(c),
    };
    let p = encode(&m);
    assert_eq!(p.len(), 4 + 56 + 288);
    assert_eq!(p[4 + 56..], body[..]);
    let ty = "geometry_msgs/msg/PoseWithCovariance";
    let v = ros2msg::decode_exact(ty, &schema_text(ty), &p).unwrap();
    assert_eq!(v["covariance"].f64s().unwrap(), c.to_vec());
    assert_eq!(v["covariance[35]"], Value::F64(35.5));
    assert_eq!(f(&v, "pose.position.z"), 3.0);
}

#[test]
fn text_is_a_cdr_string() {
    let json = "{\"a\":1}";
    let p = encode(&tracksim::record::ros2::msg::Text { data: json });
    let mut expected = ENCAPSULATION.to_vec();
    expected.extend((json.len() as u32 + 1).to_le_bytes()); // the length counts the NUL
    expected.extend(json.as_bytes());
    expected.push(0);
    assert_eq!(p, expected);
    assert_eq!(p.len(), 4 + 4 + 7 + 1);
    assert_eq!(p[4..8], [8, 0, 0, 0]);
    let ty = "std_msgs/msg/String";
    let v = ros2msg::decode_exact(ty, &schema_text(ty), &p).unwrap();
    assert_eq!(
        v,
        Value::Message(vec![("data".into(), Value::String(json.into()))])
    );
}
