//! The testbed's own telemetry, as JSON with a JSON schema: one `/control` message per
//! control step (a [`crate::sim::Sample`], serialised as it is: poses, the reference, the
//! tracker's command and diagnostics under its name, what a replay needs to rebuild the
//! run's report), one `/wheels` message per onboard servo cycle, and `/run/summary` at
//! the end.

use crate::plant::{PlantStats, WheelTelemetry};
use serde::{Deserialize, Serialize};

/// One onboard servo cycle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WheelsMessage {
    pub t: f64,
    pub right: WheelTelemetry,
    pub left: WheelTelemetry,
}

/// The run's counters at the end: with the `/control` samples, all a report needs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SummaryMessage {
    pub stats: PlantStats,
    pub odometry_drift_m: f64,
    pub distance_driven_m: f64,
    pub map_cells: usize,
    pub scans: u64,
    pub ticks: u64,
    pub interrupted: bool,
}

/// A JSON schema that lists a message's fields, enough for Foxglove to plot any of them.
pub fn json_schema(title: &str, example: &serde_json::Value) -> Vec<u8> {
    let properties: serde_json::Map<String, serde_json::Value> = example
        .as_object()
        .map(|o| {
            o.iter()
                .map(|(k, v)| {
                    let kind = match v {
                        serde_json::Value::Bool(_) => "boolean",
                        serde_json::Value::Number(_) => "number",
                        serde_json::Value::Object(_) => "object",
                        serde_json::Value::Array(_) => "array",
                        serde_json::Value::String(_) => "string",
                        // A null in the example: a number where the run has one.
                        serde_json::Value::Null => "number",
                    };
                    (k.clone(), serde_json::json!({ "type": [kind, "null"] }))
                })
                .collect()
        })
        .unwrap_or_default();
    serde_json::to_vec(&serde_json::json!({
        "title": title,
        "type": "object",
        "properties": properties,
    }))
    .expect("a schema serialises")
}
