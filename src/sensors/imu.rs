//! An IMU on base_link: a yaw-rate gyroscope and a planar accelerometer, from finite
//! differences of the true pose at the IMU's rate, with seeded Gaussian noise.
//!
//! A real IMU measures the specific force and the rate at its own point; here it sits on
//! base_link and, top-down, sees no gravity. Differencing at the sensor's own period (not
//! the tick) keeps the readings as smooth as a 100 Hz MEMS part's after its low-pass.

use super::{Sensor, SensorContext, SensorEntry, SensorSpec, SensorView};
use crate::names::SensorName;
use crate::pose::{rotate, wrap_to_pi, Pose, Vec2};
use crate::spec::check::{non_negative, SpecError};
use crate::spec::ticks::ticks_of;
use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

/// `[sensors.imu]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct ImuSpec {
    /// Readings per second; the period must be a whole number of ticks.
    pub rate_hz: f64,
    /// σ of the gyroscope's noise, rad/s (a consumer MEMS gyro: about 0.005).
    pub gyro_noise_rad_s: f64,
    /// σ of the accelerometer's noise, m/s² (about 0.02).
    pub accel_noise_m_s2: f64,
}

impl Default for ImuSpec {
    fn default() -> Self {
        Self {
            rate_hz: 100.0,
            gyro_noise_rad_s: 0.005,
            accel_noise_m_s2: 0.02,
        }
    }
}

/// One reading, in base_link.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, schemars::JsonSchema)]
pub struct ImuReading {
    /// s.
    pub t: f64,
    /// Yaw rate, rad/s.
    pub yaw_rate_rad_s: f64,
    /// Acceleration along base_link's x (forward) and y (left), m/s².
    pub accel_x_m_s2: f64,
    /// m/s².
    pub accel_y_m_s2: f64,
}

/// The IMU in a registry: `[sensors.imu]`, logged on `/sensors/imu`.
pub fn entry() -> SensorEntry {
    SensorEntry::of::<ImuSpec>(
        SensorName::of_static("imu"),
        "a yaw-rate gyro and planar accelerometer on base_link",
    )
}

impl SensorSpec for ImuSpec {
    type Sensor = Imu;

    fn check(&self, context: &SensorContext<'_>) -> Result<(), SpecError> {
        ticks_of("rate_hz", 1.0 / self.rate_hz, context.dt)?;
        non_negative("gyro_noise_rad_s", self.gyro_noise_rad_s)?;
        non_negative("accel_noise_m_s2", self.accel_noise_m_s2)?;
        Ok(())
    }

    fn build(&self, context: &SensorContext<'_>) -> Imu {
        let mut rng = ChaCha8Rng::seed_from_u64(context.seed);
        rng.set_stream(IMU_STREAM);
        let period = ticks_of("rate_hz", 1.0 / self.rate_hz, context.dt).unwrap_or(1);
        Imu {
            period,
            dt: period as f64 * context.dt,
            gyro: Normal::new(0.0, self.gyro_noise_rad_s).ok(),
            accel: Normal::new(0.0, self.accel_noise_m_s2).ok(),
            rng,
            last: None,
            velocity: None,
        }
    }
}

/// The RNG stream of the IMU's noise (the laser's is 1).
const IMU_STREAM: u64 = 2;

/// The IMU's state: the last pose and velocity it differenced.
pub struct Imu {
    period: u64,
    dt: f64,
    gyro: Option<Normal<f64>>,
    accel: Option<Normal<f64>>,
    rng: ChaCha8Rng,
    last: Option<Pose>,
    velocity: Option<Vec2>,
}

impl Sensor for Imu {
    type Reading = ImuReading;

    fn period_ticks(&self) -> u64 {
        self.period
    }

    fn read(&mut self, view: &SensorView<'_>) -> ImuReading {
        let pose = view.base_in_world;
        let (mut yaw_rate, mut accel) = (0.0, Vec2::zeros());
        if let Some(last) = self.last {
            yaw_rate = wrap_to_pi(pose.theta - last.theta) / self.dt;
            let velocity = (pose.position() - last.position()) / self.dt;
            if let Some(v0) = self.velocity {
                accel = rotate(-pose.theta, (velocity - v0) / self.dt);
            }
            self.velocity = Some(velocity);
        }
        self.last = Some(pose);
        let mut noise = |n: Option<Normal<f64>>| n.map_or(0.0, |n| n.sample(&mut self.rng));
        ImuReading {
            t: view.t,
            yaw_rate_rad_s: yaw_rate + noise(self.gyro),
            accel_x_m_s2: accel.x + noise(self.accel),
            accel_y_m_s2: accel.y + noise(self.accel),
        }
    }
}
