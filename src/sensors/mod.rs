//! What the robot knows about itself and the world: encoders and odometry, the laser.

pub mod laser;
pub mod odometry;
pub mod sip;
