//! The IMU, the first sensor of the registry: its readings against the circle's known
//! motion, logged on `/sensors/imu` in both profiles, and the same for the same seed.

use tracksim::record::LogProfile;
use tracksim::world::{self, World};

mod common;

/// The circle on the physics plant with an IMU at `rate_hz`, noise as given.
fn circle_with_imu(rate_hz: f64, noise: bool) -> World {
    let noise = if noise {
        ""
    } else {
        "gyro_noise_rad_s = 0.0\naccel_noise_m_s2 = 0.0\n"
    };
    let text = format!(
        "{}\n[plant]\nkind = \"physics\"\n[sensors.imu]\nrate_hz = {rate_hz}\n{noise}",
        world::builtin_text("circle").unwrap()
    );
    world::parse("circle", "<test>", &text).unwrap()
}

#[derive(Default)]
struct Readings(Vec<serde_json::Value>);

impl tracksim::sim::Observer for Readings {
    fn on_reading(
        &mut self,
        sensor: &tracksim::names::SensorName,
        _t: f64,
        reading: &serde_json::Value,
        _state: &tracksim::sim::SimState,
    ) {
        assert_eq!(sensor.as_str(), "imu");
        self.0.push(reading.clone());
    }
}

fn median(mut x: Vec<f64>) -> f64 {
    x.sort_by(f64::total_cmp);
    x[x.len() / 2]
}

#[test]
fn on_the_circle_the_imu_reads_its_turn_rate_and_centripetal_acceleration() {
    let world = circle_with_imu(50.0, false);
    let mut readings = Readings::default();
    let outcome = tracksim::run::run_with(&world, &mut readings).unwrap();
    // 50 Hz over 35 s, at t = 0 too.
    assert_eq!(readings.0.len(), 1751);
    // Settled on the circle (15–25 s): the robot's own radius by truth is the circle's
    // within its error, so v/R and v²/R are what the IMU must read.
    let steady: Vec<&serde_json::Value> = readings
        .0
        .iter()
        .filter(|r| (15.0..25.0).contains(&r["t"].as_f64().unwrap()))
        .collect();
    let of = |k: &str| median(steady.iter().map(|r| r[k].as_f64().unwrap()).collect());
    let (v, radius) = (0.3, 1.0);
    let e = outcome.report.metrics.max_error_truth_m.unwrap();
    let yaw_rate = of("yaw_rate_rad_s");
    assert!(
        (yaw_rate - v / radius).abs() < v / (radius - e) - v / radius + 0.01,
        "{yaw_rate}"
    );
    let lateral = of("accel_y_m_s2");
    assert!((lateral - v * v / radius).abs() < 0.005, "{lateral}");
    assert!(of("accel_x_m_s2").abs() < 0.005, "{}", of("accel_x_m_s2"));
}

#[test]
fn the_imu_is_logged_in_both_profiles_and_seeded() {
    let world = circle_with_imu(100.0, true);
    for profile in [LogProfile::Foxglove, LogProfile::Ros2] {
        let a = tracksim::run::record_to_memory(&world, profile).unwrap();
        let b = tracksim::run::record_to_memory(&world, profile).unwrap();
        assert_eq!(a, b, "{profile:?}: the same bytes for the same seed");
        let log =
            tracksim::record::read::read_from(std::io::Cursor::new(&a), a.len() as u64).unwrap();
        let imu: Vec<_> = log.on("/sensors/imu").collect();
        assert_eq!(imu.len(), 3501, "{profile:?}");
        // In the ROS 2 profile the JSON rides in std_msgs/String, as /control does.
        let channel = log
            .channels
            .values()
            .find(|c| c.topic == "/sensors/imu")
            .unwrap();
        let expected = match profile {
            LogProfile::Foxglove => "json",
            LogProfile::Ros2 => "cdr",
        };
        assert_eq!(channel.message_encoding, expected, "{profile:?}");
    }
    let other = world
        .with_overrides(&tracksim::world::Overrides {
            seed: Some(1),
            ..Default::default()
        })
        .unwrap();
    let mut a = Readings::default();
    let mut b = Readings::default();
    tracksim::run::run_with(&world, &mut a).unwrap();
    tracksim::run::run_with(&other, &mut b).unwrap();
    assert_ne!(a.0[10], b.0[10], "another seed, other noise");
}

#[test]
fn a_bad_imu_table_is_refused_at_its_field() {
    let text = format!(
        "{}\n[sensors.imu]\nrate_hz = 300.0\n",
        world::builtin_text("circle").unwrap()
    );
    let err = world::parse("circle", "c.toml", &text)
        .unwrap_err()
        .to_string();
    let line = text.lines().position(|l| l.starts_with("rate_hz")).unwrap() + 1;
    assert!(
        err.starts_with(&format!(
            "c.toml:{line}:11: sensors.imu.rate_hz: must be a whole number"
        )),
        "{err}"
    );
    let err = world::parse(
        "circle",
        "c.toml",
        &text.replace("rate_hz = 300.0", "rate = 1.0"),
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("sensors.imu.rate: unknown field `rate`"),
        "{err}"
    );
}
