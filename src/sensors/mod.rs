//! What the robot knows about itself and the world: encoders and odometry, the laser.
//!
//! Encoders and odometry belong to the plants that have wheels (they are read every servo
//! cycle inside the robot). Sensors that look at the world sit behind [`Sensor`]: the loop
//! owns the scene and lends it to each sensor at its own period. The laser is the first.
//!
//! Adding a sensor: a file here with its spec and a `Sensor` impl, a field in
//! `sim::SimState` built from the world, and one `poll` line in `sim::step` that hands the
//! reading to whoever uses it (an observer, the map, the avoider).

pub mod laser;
pub mod odometry;
pub mod sip;

use crate::pose::Pose;
use crate::scene::Scene;

/// A sensor model: what it reads of the world, and how often.
pub trait Sensor {
    type Reading;
    /// Ticks of the physics clock between readings (one at every multiple).
    fn period_ticks(&self) -> u64;
    /// One reading at simulated time `t`, from the robot's true pose `base_in_world`, in
    /// `scene` (`None` in a world with no walls or boxes).
    fn read(&mut self, scene: Option<&Scene>, base_in_world: Pose, t: f64) -> Self::Reading;

    /// The reading due at `tick`, if one is.
    fn poll(
        &mut self,
        tick: u64,
        scene: Option<&Scene>,
        base_in_world: Pose,
        t: f64,
    ) -> Option<Self::Reading> {
        tick.is_multiple_of(self.period_ticks())
            .then(|| self.read(scene, base_in_world, t))
    }
}
