//! Logs: every run recorded to MCAP with Foxglove schemas, and read back safely.

pub mod control;
pub mod file;
pub mod read;
pub mod topics;
pub mod writer;

pub use file::{ClaimError, LogFile};
pub use writer::{RecordError, Recorder, TOPICS, WHEELS_EVERY_CYCLES};
