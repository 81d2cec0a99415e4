//! Logs: every run recorded to MCAP, in the Foxglove profile (the default) or the ROS 2
//! one, and read back safely.

pub mod bag_dir;
pub mod control;
pub mod error;
pub mod export;
pub mod file;
pub mod foxglove;
pub mod live;
pub mod logged;
pub mod pipe;
pub mod profile;
pub mod read;
pub mod ros2;
pub mod sink;
pub mod topic;
pub mod writer;

pub use error::RecordError;
pub use file::{ClaimError, LogFile};
pub use profile::{LogFormat, LogProfile, Profile, RosDistro};
pub use topic::WHEELS_EVERY_CYCLES;
pub use writer::Recorder;
