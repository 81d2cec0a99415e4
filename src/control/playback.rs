//! A tracker that gives, step by step, the outputs a log recorded: `replay --verify` of a
//! run whose controller was another program re-simulates it open loop, so that the log is
//! checked on a machine that does not have the controller (and never starts it).

use super::{Tracker, TrackerFault, TrackerInput, TrackerOutput};

/// The logged outputs of a run, given back in order.
#[derive(Debug, Clone)]
pub struct PlaybackTracker {
    /// (tick, output) of every logged step, in order.
    outputs: Vec<(u64, TrackerOutput)>,
    next: usize,
    /// The fault that ended the logged run, if one did: given again where its commands end.
    fault: Option<String>,
}

impl PlaybackTracker {
    /// The tracker that replays `outputs`, each at the physics tick it was logged at, and
    /// then `fault` (the logged run's controller fault), if any.
    pub fn new(outputs: Vec<(u64, TrackerOutput)>, fault: Option<String>) -> Self {
        Self {
            outputs,
            next: 0,
            fault,
        }
    }
}

impl Tracker for PlaybackTracker {
    fn step(&mut self, input: &TrackerInput<'_>) -> Result<TrackerOutput, TrackerFault> {
        match self.outputs.get(self.next) {
            Some((tick, out)) if *tick == input.tick => {
                self.next += 1;
                Ok(out.clone())
            }
            Some((tick, _)) => Err(TrackerFault {
                message: format!(
                    "the log's command {} is for tick {tick}, the re-run is at tick {}",
                    self.next, input.tick
                ),
            }),
            None => Err(TrackerFault {
                message: self.fault.clone().unwrap_or_else(|| {
                    format!(
                        "the log has no command for step {} (t = {} s): its run ended here",
                        input.step, input.t
                    )
                }),
            }),
        }
    }
}

/// A tracker that could not be made (an external controller that would not start): its
/// first step is the fault, so the run ends there, logged and reported as the
/// controller's.
#[derive(Debug, Clone)]
pub struct FaultedTracker(pub TrackerFault);

impl Tracker for FaultedTracker {
    fn step(&mut self, _input: &TrackerInput<'_>) -> Result<TrackerOutput, TrackerFault> {
        Err(self.0.clone())
    }
}
