//! What the robot knows about itself and the world: encoders and odometry, the laser,
//! and any sensor a registry adds.
//!
//! Encoders and odometry belong to the plants that have wheels (they are read every servo
//! cycle inside the robot). Sensors that look at the world sit behind [`Sensor`]: the loop
//! owns the scene and lends it to each sensor at its own period, in a [`SensorView`]. The
//! laser is the built-in one with consumers (the obstacle map, the avoider, a tracker
//! that asks for the scan) and its own `[laser]` table and topics. Every other sensor is
//! an entry of a registry ([`SensorEntry`]): its table is `[sensors.NAME]`, its readings
//! are logged as JSON on `/sensors/NAME` in both log profiles.
//!
//! Adding a sensor: write `sensors/mine.rs` with its spec (serde with defaults, a
//! [`SensorSpec`] impl: check and build), its reading (serde and a JSON Schema) and a
//! [`Sensor`] impl, and an `entry()`; then one line in [`builtin_sensors`] (and
//! `mod mine;` here). It is then a `[sensors.mine]` table and a logged topic.

pub mod beam_span;
mod entry;
pub mod imu;
pub mod laser;
pub mod odometry;
pub mod sip;

pub use entry::{AnySensor, SensorContext, SensorEntry, SensorSpec};

use crate::pose::Pose;
use crate::scene::Scene;

/// The sensors a registry has beside the laser, in a fixed order: the registry's lines.
pub fn builtin_sensors() -> Vec<SensorEntry> {
    vec![imu::entry()]
}

/// What a sensor may look at, at its instant.
#[derive(Clone, Copy)]
pub struct SensorView<'a> {
    /// The tick of the reading.
    pub tick: u64,
    /// Simulated time, s.
    pub t: f64,
    /// The walls, boxes and chassis (`None` in a world with nothing to see or hit).
    pub scene: Option<&'a Scene>,
    /// base_link's true pose in the world.
    pub base_in_world: Pose,
}

/// A sensor model: what it reads of the world, and how often.
pub trait Sensor {
    /// One reading.
    type Reading;

    /// Ticks of the physics clock between readings (one at every multiple).
    fn period_ticks(&self) -> u64;

    /// One reading of what `view` shows.
    fn read(&mut self, view: &SensorView<'_>) -> Self::Reading;

    /// The reading due at `view.tick`, if one is.
    fn poll(&mut self, view: &SensorView<'_>) -> Option<Self::Reading> {
        view.tick
            .is_multiple_of(self.period_ticks())
            .then(|| self.read(view))
    }
}
