//! The test-side ROS 2 decoder (`common/ros2msg.rs`) on CDR payloads built by hand from the spec.
#[path = "common/ros2msg.rs"]
mod ros2msg;
mod ros2msg_payloads;
use ros2msg::{f, s, Arity, Base, Prim, Value};
use ros2msg_payloads::*;

#[test]
fn hand_payloads_match_literals() {
    assert_eq!(clock_payload(), CLOCK_LITERAL);
    assert_eq!(&tf_payload()[..52], &TF_LITERAL_PREFIX[..]);
}

#[test]
fn tf_message_two_transforms() {
    let p = tf_payload();
    let d = ros2msg::decode("tf2_msgs/msg/TFMessage", &tf_schema(), &p).unwrap();
    assert!(
        d.exact() && d.consumed == p.len() && d.nonzero_padding == 0,
        "{d:?}"
    );
    let v = &d.value;
    assert_eq!(v["transforms"].as_array().unwrap().len(), 2);
    assert_eq!(v["transforms[0].header.stamp.sec"], Value::I32(10));
    assert_eq!(
        v["transforms[0].header.stamp.nanosec"],
        Value::U32(500_000_000)
    );
    assert_eq!(s(v, "transforms[0].header.frame_id"), "odom");
    assert_eq!(s(v, "transforms[0].child_frame_id"), "base_link");
    assert_eq!(f(v, "transforms[0].transform.translation.x"), 1.5);
    assert_eq!(f(v, "transforms[0].transform.translation.y"), -2.25);
    assert_eq!(f(v, "transforms[0].transform.rotation.z"), 0.25);
    assert_eq!(f(v, "transforms[0].transform.rotation.w"), 0.75);
    assert_eq!(s(v, "transforms[1].header.frame_id"), "map");
    assert_eq!(s(v, "transforms[1].child_frame_id"), "odom");
    assert_eq!(f(v, "transforms[1].transform.translation.x"), 3.0);
    assert_eq!(f(v, "transforms[1].transform.translation.y"), 4.0);
    assert_eq!(f(v, "transforms[1].transform.rotation.w"), 1.0);
    assert_eq!(
        v["transforms"][1]["transform"]["translation"].names(),
        ["x", "y", "z"]
    );
}

#[test]
fn laser_scan_with_inf() {
    let v = ros2msg::decode_exact("sensor_msgs/msg/LaserScan", &scan_schema(), &scan_payload())
        .unwrap();
    assert_eq!(v["header.stamp.sec"], Value::I32(7));
    assert_eq!(s(&v, "header.frame_id"), "laser");
    assert_eq!(v["angle_min"], Value::F32(-1.5));
    assert_eq!(v["range_max"], Value::F32(30.0));
    assert_eq!(v["ranges"].f64s().unwrap(), vec![1.0, f64::INFINITY, 2.5]);
    assert_eq!(v["ranges[1]"], Value::F32(f32::INFINITY));
    assert_eq!(v["intensities"], Value::Array(vec![]));
    assert_eq!(
        v.names(),
        [
            "header",
            "angle_min",
            "angle_max",
            "angle_increment",
            "time_increment",
            "scan_time",
            "range_min",
            "range_max",
            "ranges",
            "intensities"
        ]
    );
}

#[test]
fn occupancy_grid_2x2() {
    let v = ros2msg::decode_exact(
        "nav_msgs/msg/OccupancyGrid",
        &grid_schema(),
        &grid_payload(),
    )
    .unwrap();
    assert_eq!(s(&v, "header.frame_id"), "map");
    assert_eq!(v["info.map_load_time.sec"], Value::I32(1));
    assert_eq!(v["info.resolution"], Value::F32(0.05));
    assert_eq!(v["info.width"], Value::U32(2));
    assert_eq!(v["info.height"], Value::U32(2));
    assert_eq!(f(&v, "info.origin.position.x"), -1.0);
    assert_eq!(f(&v, "info.origin.position.y"), -2.0);
    assert_eq!(f(&v, "info.origin.orientation.w"), 1.0);
    assert_eq!(v["data"].i64s().unwrap(), vec![0, 100, -1, 50]);
    assert_eq!(v["data[2]"], Value::I8(-1));
}

#[test]
fn odometry_with_covariances() {
    let v =
        ros2msg::decode_exact("nav_msgs/msg/Odometry", &odom_schema(), &odom_payload()).unwrap();
    assert_eq!(s(&v, "header.frame_id"), "odom");
    assert_eq!(s(&v, "child_frame_id"), "base_link");
    assert_eq!(f(&v, "pose.pose.position.x"), 1.0);
    assert_eq!(f(&v, "pose.pose.position.y"), 2.0);
    assert_eq!(f(&v, "pose.pose.orientation.z"), 0.6);
    assert_eq!(f(&v, "pose.pose.orientation.w"), 0.8);
    assert_eq!(v["pose.covariance"].f64s().unwrap(), cov(0.1).to_vec());
    assert_eq!(f(&v, "twist.twist.linear.x"), 0.5);
    assert_eq!(f(&v, "twist.twist.angular.z"), -0.25);
    assert_eq!(v["twist.covariance"].f64s().unwrap(), cov(0.2).to_vec());
}

#[test]
fn log_with_constants() {
    let schema = log_schema();
    let v = ros2msg::decode_exact("rcl_interfaces/msg/Log", &schema, &log_payload()).unwrap();
    assert_eq!(v["stamp.sec"], Value::I32(3));
    assert_eq!(v["level"], Value::U8(20));
    assert_eq!(s(&v, "name"), "tracksim");
    assert_eq!(s(&v, "msg"), "hi");
    assert_eq!(s(&v, "file"), "x.rs");
    assert_eq!(s(&v, "function"), "main");
    assert_eq!(v["line"], Value::U32(77));
    assert_eq!(
        v.names(),
        ["stamp", "level", "name", "msg", "file", "function", "line"]
    );
    let sch = ros2msg::parse("rcl_interfaces/msg/Log", &schema).unwrap();
    let c: Vec<(String, String, String)> = sch
        .constants("rcl_interfaces/msg/Log")
        .into_iter()
        .map(|c| (c.ty, c.name, c.value))
        .collect();
    assert_eq!(c[0], ("byte".into(), "DEBUG".into(), "10".into()));
    assert_eq!(c[4], ("byte".into(), "FATAL".into(), "50".into()));
    assert_eq!(c.len(), 5);
}

#[test]
fn clock() {
    let d = ros2msg::decode("rosgraph_msgs/msg/Clock", &clock_schema(), &CLOCK_LITERAL).unwrap();
    assert!(d.exact());
    assert_eq!(d.consumed, 12);
    assert_eq!(d.value["clock.sec"], Value::I32(12));
    assert_eq!(d.value["clock.nanosec"], Value::U32(500_000_000));
}

#[test]
fn quaternion_defaults_and_relative_names() {
    let sch = ros2msg::parse("nav_msgs/msg/Odometry", &odom_schema()).unwrap();
    let q = &sch.defs["geometry_msgs/Quaternion"];
    assert_eq!(q.fields[3].name, "w");
    assert_eq!(q.fields[3].default.as_deref(), Some("1"));
    // `Pose pose` inside geometry_msgs/PoseWithCovariance resolves to geometry_msgs/Pose.
    let pwc = &sch.defs["geometry_msgs/PoseWithCovariance"];
    assert_eq!(pwc.fields[0].base, Base::Msg("geometry_msgs/Pose".into()));
    assert_eq!(pwc.fields[1].base, Base::Prim(Prim::F64));
    assert_eq!(pwc.fields[1].arity, Arity::Fixed(36));
}

#[test]
fn trailing_truncated_and_bad_header() {
    let sch = ros2msg::parse("rosgraph_msgs/msg/Clock", &clock_schema()).unwrap();
    let mut p = clock_payload();
    p.push(0);
    let d = sch.decode(&p).unwrap();
    assert!(!d.exact());
    assert_eq!(d.trailing, 1);
    assert!(ros2msg::decode_exact("rosgraph_msgs/msg/Clock", &clock_schema(), &p).is_err());
    // Padding declared in the options byte is not "trailing".
    let mut p = clock_payload();
    p.extend([0, 0]);
    p[3] = 2;
    assert!(sch.decode(&p).unwrap().exact());
    // Truncated: the error names the field.
    let e = sch.decode(&clock_payload()[..10]).unwrap_err();
    assert!(
        e.0.contains("clock.nanosec") && e.0.contains("needs 4 bytes"),
        "{e}"
    );
    // Big-endian / garbage header.
    assert!(sch.decode(&[0, 0, 0, 0, 0, 0, 0, 12, 0, 0, 0, 0]).is_err());
    assert!(sch.decode(&[0, 1]).is_err());
}

#[test]
fn four_byte_aligned_float64_is_caught() {
    // The Odometry payload as a writer that aligns float64 to 4 would produce:
    // child_frame_id ends at 34, float64s start at 36 instead of 40.
    let good = odom_payload();
    let mut bad = good[..4 + 34].to_vec();
    bad.extend([0, 0]);
    bad.extend_from_slice(&good[4 + 40..]);
    let r = ros2msg::decode("nav_msgs/msg/Odometry", &odom_schema(), &bad);
    let ok = r
        .as_ref()
        .map(|d| d.exact() && d.value["pose.pose.position.x"] == Value::F64(1.0));
    assert!(!matches!(ok, Ok(true)), "{r:?}");
    let e = r.unwrap_err();
    assert!(
        e.0.starts_with("nav_msgs/Odometry: twist.covariance[35]: needs 8 bytes"),
        "{e}"
    );
}

#[test]
fn sequence_length_is_aligned() {
    let mut h = Hand::new();
    h.string("ab").pad(1).u32(2).i8(1).i8(2); // "ab\0" ends at 7; the count is at 8
    let v = ros2msg::decode_exact("pk/msg/T", "string s\nint8[] d\n", &h.done()).unwrap();
    assert_eq!(v["d"].i64s().unwrap(), vec![1, 2]);
}

#[test]
fn bounded_types_bools_and_more_primitives() {
    let text = "string<=3 s\nint32[<=2] a\nbool b\nint16 h\nuint64 u\nbyte y\nchar c\n";
    let mut h = Hand::new();
    h.string("abc").u32(2).i32(-1).i32(7).u8(1).pad(1);
    h.0.extend(300i16.to_le_bytes());
    h.expect_at(24);
    h.0.extend(u64::MAX.to_le_bytes());
    h.u8(0xff).u8(65);
    let p = h.done();
    let v = ros2msg::decode_exact("pk/T", text, &p).unwrap();
    assert_eq!(s(&v, "s"), "abc");
    assert_eq!(v["a"].i64s().unwrap(), vec![-1, 7]);
    assert_eq!(v["b"], Value::Bool(true));
    assert_eq!(v["h"], Value::I16(300));
    assert_eq!(v["u"].as_u64(), Some(u64::MAX));
    assert_eq!(v["y"], Value::U8(255)); // ROS 2 `byte` is an unsigned octet
    assert_eq!(v["c"], Value::U8(65));
    // Bounds are enforced.
    let e = ros2msg::decode(
        "pk/T",
        "string<=2 s\n",
        &[0, 1, 0, 0, 4, 0, 0, 0, b'a', b'b', b'c', 0],
    )
    .unwrap_err();
    assert!(e.0.contains("bound"), "{e}");
    let e = ros2msg::decode("pk/T", "int8[<=1] a\n", &[0, 1, 0, 0, 2, 0, 0, 0, 1, 2]).unwrap_err();
    assert!(e.0.contains("bound"), "{e}");
    // A bool must be 0 or 1; a string must end in exactly one NUL.
    assert!(ros2msg::decode("pk/T", "bool b\n", &[0, 1, 0, 0, 2]).is_err());
    assert!(ros2msg::decode("pk/T", "string s\n", &[0, 1, 0, 0, 2, 0, 0, 0, b'a', b'b']).is_err());
    // A garbage sequence length is an error, not a huge allocation.
    assert!(ros2msg::decode(
        "pk/T",
        "float64[] a\n",
        &[0, 1, 0, 0, 0xff, 0xff, 0xff, 0x7f]
    )
    .is_err());
}

#[test]
fn constants_defaults_comments_and_schema_forms() {
    let text =
        "uint8 DEBUG=10\nstring NAME=\"x # y\"  # comment\nint32 N = -3\nfloat64 w 1 # default\n\
                string s \"a=b # c\"\nHeader header\nEmpty e\n\
                ================================================================================\n\
                MSG: std_msgs/msg/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n\
                ================================================================================\n\
                MSG: pk/Empty\n\
                ================================================================================\n\
                MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n";
    let sch = ros2msg::parse("pk/msg/T", text).unwrap();
    let c = sch.constants("pk/T");
    assert_eq!((c[1].name.as_str(), c[1].value.as_str()), ("NAME", "x # y"));
    assert_eq!((c[2].name.as_str(), c[2].value.as_str()), ("N", "-3"));
    let d = sch.root_def();
    assert_eq!(
        d.fields.iter().map(|f| f.name.as_str()).collect::<Vec<_>>(),
        ["w", "s", "header", "e"]
    );
    assert_eq!(d.fields[1].default.as_deref(), Some("\"a=b # c\""));
    assert_eq!(d.fields[2].base, Base::Msg("std_msgs/Header".into()));
    let mut h = Hand::new();
    h.f64(2.0)
        .string("q")
        .pad(2)
        .expect_at(16)
        .i32(1)
        .u32(2)
        .string("f")
        .u8(0);
    let v = sch.decode(&h.done()).unwrap();
    assert!(v.exact(), "{v:?}");
    assert_eq!(v.value["header.frame_id"], Value::String("f".into()));
    assert_eq!(v.value["e"], Value::Message(vec![]));
    // A missing dependency is reported when parsing.
    let e = ros2msg::parse("pk/T", "Foo f\n").unwrap_err();
    assert!(e.0.contains("pk/Foo"), "{e}");
}

/// `DUMP_DIR=... cargo test --test decoder dump` writes the hand payloads for an
/// outside cross-check (the report used Python `rosbags` 0.11.9, ROS2_HUMBLE store).
#[test]
fn dump() {
    let Ok(dir) = std::env::var("DUMP_DIR") else {
        return;
    };
    for (n, p) in [
        ("tf", tf_payload()),
        ("scan", scan_payload()),
        ("grid", grid_payload()),
        ("odom", odom_payload()),
        ("log", log_payload()),
        ("clock", clock_payload()),
    ] {
        std::fs::write(format!("{dir}/{n}.bin"), p).unwrap();
    }
}

#[test]
fn empty_message_and_odd_end_match_rosbags() {
    // Bytes from Python rosbags 0.11.9 (ROS2_HUMBLE): std_msgs/msg/Empty and String("ab").
    let empty = "# comment only\n";
    let v = ros2msg::decode_exact("std_msgs/msg/Empty", empty, &[0, 1, 0, 0, 0]).unwrap();
    assert_eq!(v, Value::Message(vec![]));
    let p = [0, 1, 0, 0, 3, 0, 0, 0, b'a', b'b', 0];
    let v = ros2msg::decode_exact("std_msgs/msg/String", "string data\n", &p).unwrap();
    assert_eq!(v["data"], Value::String("ab".into()));
}
