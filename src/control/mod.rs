//! Trajectory-tracking controllers, side by side.
//!
//! A [`Tracker`] sees only poses, the reference, To, the laser's scan when it asks, and its
//! own state, all in f64; it never sees the plant or the physics engine, so the same
//! controller drives the ideal unicycle and the simulated Pioneer alike. Each built-in
//! tracker is one file here, written from its paper, with its [`TrackerEntry`]: the name,
//! its settings table (`[tracker.NAME]`) and how to build one. [`builtin_trackers`] lists
//! them; a user's crate adds its own entries to a `Registry` (`crate::registry`).
//!
//! Adding a tracker: write `control/mine.rs` with its gains (serde with defaults, a
//! [`TrackerSettings`] impl that checks them) and a `Tracker` impl, and an `entry()`;
//! then one line in [`builtin_trackers`] (and `mod mine;` here). Nothing else in the
//! crate names a tracker: it is then a `[tracker] kind`, a `--tracker`, a sweep axis and a
//! suite axis, logged under its name and in the tables and figures.

mod diagnostics;
mod entry;
pub mod external;
pub mod finish;
mod gains;
pub mod kanayama;
pub mod lic;
mod playback;
pub mod pointahead;
pub mod pure_pursuit;

pub use crate::names::TrackerName;
pub use diagnostics::{tracker_names_schema, Diagnostics, SAMPLE_FIELDS};
pub use entry::{TrackerContext, TrackerEntry, TrackerSettings};
pub use external::{ControllerSpec, ExternalTracker, ReplyTimes};
pub use gains::LicGains;
pub use kanayama::{KanayamaGains, KanayamaTracker};
pub use lic::LinearInterpolationTracker;
pub use playback::{FaultedTracker, PlaybackTracker};
pub use pointahead::{PointAheadGains, PointAheadTracker};
pub use pure_pursuit::{PurePursuitGains, PurePursuitTracker};

use crate::pose::{Pose, Vec2};
use crate::reference::{FinalHeading, RefState};
use crate::sensors::laser::Scan;
use serde::{Deserialize, Serialize};

/// The built-in trackers, in a fixed order (tables, plots, ids): the registry's lines.
pub fn builtin_trackers() -> Vec<TrackerEntry> {
    vec![
        lic::entry(),
        kanayama::entry(),
        pointahead::entry(),
        pure_pursuit::entry(),
    ]
}

/// What a tracker is given at sampling instant n.
#[derive(Debug, Clone, Copy)]
pub struct TrackerInput<'a> {
    /// n, the sampling instant's index.
    pub step: u64,
    /// The physics tick of the instant (nTo / dt): what `/control`'s samples are keyed by.
    pub tick: u64,
    /// nTo, s.
    pub t: f64,
    /// (x, y, θ)\[n\], the pose the tracker believes (odometry or truth).
    pub pose: Pose,
    /// The reference at nTo: (xref, yref, θref)\[n\], its velocity and acceleration.
    pub reference: RefState,
    /// (xref, yref)\[n+1\].
    pub ref_next: Vec2,
    /// A final orientation to take near a fixed target, if the reference asks for one.
    pub final_heading: Option<FinalHeading>,
    /// To, s.
    pub to: f64,
    /// The laser's scan taken at this instant, if the robot carries a laser and one was
    /// taken now (a tracker that does not look at it ignores it).
    pub scan: Option<&'a Scan>,
}

/// The tracker's output for one step: the command held over [nTo, (n+1)To), where it
/// aims, and its own intermediate quantities.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct TrackerOutput {
    /// V\[n\], m/s.
    pub v: f64,
    /// W\[n\], rad/s.
    pub w: f64,
    /// The point this step steers for, world frame (the avoider bends the field towards
    /// it): the paper's (xd, yd)\[n+1\], Kanayama's reference point, pure pursuit's goal.
    #[schemars(with = "[f64; 2]")]
    pub aim: Vec2,
    /// Whether the tracker is turning to a final heading at a stopped reference.
    pub finishing: bool,
    /// The tracker's own quantities, logged under its name in `/control`.
    #[serde(flatten)]
    pub diagnostics: Diagnostics,
}

/// Why a tracker could not give a command: the run ends with it (an external
/// controller that crashed, timed out or replied nonsense). Built-in trackers never fail.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct TrackerFault {
    /// What went wrong, for people: the step, what was received, the last words.
    pub message: String,
}

/// How a run ended, as a tracker is told at the end.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunEnd {
    /// Every criterion held.
    Pass,
    /// A criterion failed (or the run was interrupted).
    Fail,
}

/// A discrete-time tracking controller, stepped every To.
pub trait Tracker {
    /// Computes the command for the step that starts now.
    fn step(&mut self, input: &TrackerInput<'_>) -> Result<TrackerOutput, TrackerFault>;

    /// The run is over. A tracker with something outside the process (an external
    /// controller) says goodbye here; the default does nothing.
    fn end(&mut self, _how: RunEnd) {}

    /// How long its replies took, for a tracker in another process (the RunReport's
    /// `controller`); `None`, the default, for one in this process.
    fn reply_times(&self) -> Option<ReplyTimes> {
        None
    }
}

/// Which pose the tracker is given.
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum PoseSource {
    /// The robot's odometry, as on the real robot (through the link, on a robot with one).
    #[default]
    Odometry,
    /// The true pose.
    Truth,
}

impl PoseSource {
    /// Its name, as world files and the command line spell it.
    pub fn name(self) -> &'static str {
        match self {
            PoseSource::Odometry => "odometry",
            PoseSource::Truth => "truth",
        }
    }
}

impl std::fmt::Display for PoseSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for PoseSource {
    type Err = crate::names::UnknownName;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        [PoseSource::Odometry, PoseSource::Truth]
            .into_iter()
            .find(|p| p.name() == s)
            .ok_or_else(|| crate::names::UnknownName::new("pose source", s, ["odometry", "truth"]))
    }
}
