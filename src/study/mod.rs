//! The unmodelled-dynamics study: sweeps of error against Vref and To, sharded and merged,
//! compared with the paper's tables, and the calibration of the physics plant to Table 1.

pub mod aggregate;
pub mod budget;
pub mod calibrate;
pub mod check;
pub mod emulator;
pub mod frequency_response;
pub mod gaussian_process;
pub mod grid;
pub mod paper;
pub mod posterior;
pub mod shard;
pub mod sweep;
pub mod uncertainty;
