//! The testbed's own telemetry, as JSON with a JSON schema: one `/control` message per
//! control step (a [`crate::sim::Sample`], serialised as it is: poses, the reference, the
//! tracker's command and diagnostics under its name, what a replay needs to rebuild the
//! run's report), one `/wheels` message per onboard servo cycle, and `/run/summary` at
//! the end. Their topics are declared in [`super::topic`].
//!
//! The types' doc comments are their JSON Schemas' descriptions, which every log carries:
//! a word changed in one changes the bytes of every log.

use crate::plant::WheelTelemetry;
use serde::{Deserialize, Serialize};

/// One onboard servo cycle, every [`super::WHEELS_EVERY_CYCLES`]th.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct WheelsMessage {
    /// Simulated time of the servo cycle, s.
    pub t: f64,
    /// The right wheel.
    pub right: WheelInLog,
    /// The left wheel.
    pub left: WheelInLog,
}

/// One wheel's [`WheelTelemetry`] as the log keeps it: in single precision, 7 significant
/// digits, finer than an encoder count (1/19 900 of a turn) and half the text of a
/// double's 17. What users plot of it (torques, speeds, slip) needs no more.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct WheelInLog {
    /// From the ramped setpoints, rad/s.
    pub target_omega: f32,
    /// rad/s.
    pub omega: f32,
    /// Torque on the wheel, N·m: the motor's less the drivetrain's friction.
    pub torque: f32,
    /// Slip speed, m/s.
    pub slip: f32,
}

impl From<WheelTelemetry> for WheelInLog {
    fn from(w: WheelTelemetry) -> Self {
        Self {
            target_omega: w.target_omega as f32,
            omega: w.omega as f32,
            torque: w.torque as f32,
            slip: w.slip as f32,
        }
    }
}

/// The run's counters at the end, as `/run/summary` carries them: the trace's own.
pub type SummaryMessage = crate::sim::RunCounters;

/// The JSON Schemas of the telemetry messages, generated from their types (schemars): what
/// the log's JSON channels carry, and `schemas/*.schema.json` holds.
pub fn control_schema() -> serde_json::Value {
    crate::spec::schema::of::<crate::sim::Sample>()
}

/// The JSON Schema of a `/wheels` message ([`WheelsMessage`]).
pub fn wheels_schema() -> serde_json::Value {
    crate::spec::schema::of::<WheelsMessage>()
}

/// The JSON Schema of the `/run/summary` message ([`SummaryMessage`]).
pub fn summary_schema() -> serde_json::Value {
    crate::spec::schema::of::<SummaryMessage>()
}
