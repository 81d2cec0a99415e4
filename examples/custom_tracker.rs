//! tracksim as a library: a user's own tracker in the loop, without a fork. It registers
//! `stanley_like` (a heading-and-offset law, a few lines) beside the built-in trackers
//! and runs tracksim's own command line with that registry, so the new tracker is a name
//! for `run`, `check` and `sweep`, with every plant, the link, the laser, the avoider and
//! the logs:
//!
//! ```text
//! cargo run --release --example custom_tracker -- run line --tracker stanley_like --plant kinematic --no-log
//! cargo run --release --example custom_tracker -- sweep circle --tracker scaglia2010,stanley_like
//! ```

use serde::{Deserialize, Serialize};
use tracksim::pose::wrap_to_pi;
use tracksim::prelude::*;

/// Its gains, `[tracker.stanley_like]` in a world file.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
struct Gains {
    /// Heading-error gain, 1/s.
    k_heading: f64,
    /// Cross-track gain, 1/(m·s).
    k_offset: f64,
}

impl Default for Gains {
    fn default() -> Self {
        Self {
            k_heading: 2.0,
            k_offset: 3.0,
        }
    }
}

impl TrackerSettings for Gains {}

/// Drive at the reference's speed plus the along-track error; turn by the heading error
/// and the offset from the reference, in the reference's frame.
struct StanleyLike {
    gains: Gains,
}

fn name() -> TrackerName {
    TrackerName::new("stanley_like").expect("a valid name")
}

impl Tracker for StanleyLike {
    fn step(&mut self, input: &TrackerInput<'_>) -> Result<TrackerOutput, TrackerFault> {
        let r = input.reference;
        let error = r.position - input.pose.position();
        let (s, c) = r.heading.sin_cos();
        let along = c * error.x + s * error.y;
        let offset = -s * error.x + c * error.y;
        let heading_error = wrap_to_pi(r.heading - input.pose.theta);
        let v = (r.v + along).clamp(0.0, 1.5);
        let w = r.w + self.gains.k_heading * heading_error + self.gains.k_offset * offset;
        Ok(TrackerOutput {
            v,
            w: w.clamp(-1.7, 1.7),
            aim: input.ref_next,
            finishing: false,
            diagnostics: Diagnostics::new(name(), [("along", along), ("offset", offset)]),
        })
    }
}

fn main() -> std::process::ExitCode {
    let mut registry = Registry::builtin();
    registry
        .register_tracker(TrackerEntry::with_settings(
            name(),
            "a heading-and-offset law, registered by a user's crate",
            |gains: &Gains, _| Ok(Box::new(StanleyLike { gains: *gains })),
        ))
        .expect("a new name");
    tracksim::cli::main_with(registry)
}
