//! Protocol version 1: what tracksim and an external controller say to each other, one
//! JSON object a line on the child's stdin and stdout, in lockstep.
//!
//! ```text
//! tracksim → controller   {"type": "hello", "protocol": 1, "world": …, "seed": …, "to": …,
//!                          "pose_source": …, "params": {…}, "robot": {…}, "laser": {…} | null}
//! controller → tracksim   {"type": "ready"}                      (may add "name")
//! each sampling instant   {"type": "step", "tick": …, "t": …, "pose": {…}, "reference": {…},
//!                          "reference_next": {…}, "final_heading": {…} | null, "scan": {…}}
//! controller → tracksim   {"v": V, "w": W}   (may add "aim", "finishing", "diagnostics")
//! at the end              {"type": "end", "status": "pass" | "fail"}; the controller exits
//! ```
//!
//! Numbers are written as serde_json writes them, the shortest decimal that reads back to
//! the same f64, so a controller in another language sees tracksim's numbers exactly. The
//! names are fixed: a user's client is written against them; fields may be added, never
//! renamed. `tracksim schema controller-hello` (`-step`, `-reply`) prints each message's
//! JSON Schema, generated from these types.

use crate::sensors::laser::LaserSpec;
use serde::{Deserialize, Serialize};

/// The protocol version this tracksim speaks.
pub const PROTOCOL: u32 = 1;

/// A point or position, m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Point {
    /// m.
    pub x: f64,
    /// m.
    pub y: f64,
}

/// A pose in the plane: m, m, rad.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct PoseMsg {
    /// m.
    pub x: f64,
    /// m.
    pub y: f64,
    /// rad.
    pub theta: f64,
}

/// What a controller is told of the robot.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct RobotMsg {
    /// Distance between the drive wheels, m.
    pub track_m: f64,
    /// Drive wheel radius, m.
    pub wheel_radius_m: f64,
}

/// kx, ky, kθ of the world's `[tracker]` table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct GainsMsg {
    /// kx, in (0, 1).
    pub kx: f64,
    /// ky, in (0, 1).
    pub ky: f64,
    /// kθ, in (0, 1).
    pub ktheta: f64,
}

/// The first message: who the controller talks to and what it controls.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[schemars(rename = "ControllerHello")]
pub struct Hello {
    /// Always "hello".
    #[serde(rename = "type")]
    pub kind: String,
    /// The protocol version, 1.
    pub protocol: u32,
    /// The world's name.
    pub world: String,
    /// The run's seed.
    pub seed: u64,
    /// To, s: the controller is stepped every To.
    pub to: f64,
    /// The pose the controller is given: "odometry" (as on the robot, through the link) or
    /// "truth".
    pub pose_source: String,
    /// The `params` table of the controller's spec, untouched.
    pub params: serde_json::Value,
    /// The paper's gains of the world's `[tracker]` table (kx, ky, kθ), for a controller
    /// that is the paper's law or starts from it.
    pub gains: GainsMsg,
    /// The robot's body.
    pub robot: RobotMsg,
    /// The laser, if the robot carries one.
    pub laser: Option<LaserSpec>,
}

/// The controller's answer to `hello`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[schemars(rename = "ControllerReady")]
pub struct Ready {
    /// Always "ready".
    #[serde(rename = "type")]
    pub kind: String,
    /// The controller's own name for itself, if it gives one.
    #[serde(default)]
    pub name: Option<String>,
}

/// The reference at this instant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ReferenceMsg {
    /// xref, m.
    pub x: f64,
    /// yref, m.
    pub y: f64,
    /// θref, rad.
    pub heading: f64,
    /// vref, m/s; 0 once the reference has stopped.
    pub v: f64,
    /// ωref, rad/s.
    pub w: f64,
}

/// The final heading a stopped reference (or a pose target) asks for: PAPER.md step 5.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct FinalHeadingMsg {
    /// θf, rad.
    pub theta_f: f64,
    /// ε, m.
    pub epsilon: f64,
}

/// A laser scan: ranges from `angle_min` in steps of `angle_increment`, in the laser
/// frame; `null` for a beam with no return.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ScanMsg {
    /// rad.
    pub angle_min: f64,
    /// rad.
    pub angle_increment: f64,
    /// m.
    pub range_max: f64,
    /// m; `null` for no return.
    pub ranges: Vec<Option<f64>>,
}

/// One sampling instant n.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[schemars(rename = "ControllerStep")]
pub struct Step {
    /// Always "step".
    #[serde(rename = "type")]
    pub kind: String,
    /// n, the sampling instant's index.
    pub step: u64,
    /// The physics tick of this instant (nTo / dt), as `/control` keys its samples.
    pub tick: u64,
    /// nTo, s.
    pub t: f64,
    /// (x, y, θ)\[n\]: the pose the controller is given (odometry or truth).
    pub pose: PoseMsg,
    /// The reference at nTo (frozen, with v = 0, once it has stopped).
    pub reference: ReferenceMsg,
    /// (xref, yref)\[n+1\].
    pub reference_next: Point,
    /// The final heading to take, once the reference has stopped or for a pose target.
    pub final_heading: Option<FinalHeadingMsg>,
    /// The laser's scan of this instant, if the controller asked for scans and one was
    /// taken now.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scan: Option<ScanMsg>,
}

/// The controller's command for the step that starts now.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[schemars(rename = "ControllerReply")]
pub struct Reply {
    /// V\[n\], m/s.
    pub v: f64,
    /// W\[n\], rad/s.
    pub w: f64,
    /// The point the controller steers for, world frame (the avoider bends its field
    /// towards it); the next reference point if left out.
    #[serde(default)]
    pub aim: Option<Point>,
    /// Whether it is turning to a final heading (the avoider leaves it alone then).
    #[serde(default)]
    pub finishing: bool,
    /// Its own quantities, logged in `/control` under the controller's name.
    #[serde(default)]
    pub diagnostics: serde_json::Map<String, serde_json::Value>,
}

/// The last message: how the run ended. The controller exits when it reads it (or when
/// its stdin closes).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[schemars(rename = "ControllerEnd")]
pub struct End {
    /// Always "end".
    #[serde(rename = "type")]
    pub kind: String,
    /// "pass" or "fail".
    pub status: String,
}

/// The JSON Schema of the hello message.
pub fn hello_schema() -> serde_json::Value {
    crate::spec::schema::of::<Hello>()
}

/// The JSON Schema of a step message.
pub fn step_schema() -> serde_json::Value {
    crate::spec::schema::of::<Step>()
}

/// The JSON Schema of a controller's reply.
pub fn reply_schema() -> serde_json::Value {
    crate::spec::schema::of::<Reply>()
}
