//! An external controller: a program of the user's, in any language, in the loop as a
//! tracker, over protocol v1 ([`protocol`]) on its stdin and stdout.
//!
//! It is a [`Tracker`] like any other: the link, the avoider and the firmware act on its
//! command exactly as on a built-in tracker's, and tracksim never overrides its replies
//! (once the reference stops it sees the frozen reference with v = 0 and its final
//! heading, and its own approach is what drives the robot). Lockstep: each step waits for
//! its reply, so a deterministic controller gives byte-identical logs.
//!
//! Faults are the controller's and say so: one that cannot start, exits, writes a line
//! that is not JSON or lacks v or w, replies with a number that is not finite, or misses
//! its `reply_timeout_s`, ends the run with a message naming the step, what was received
//! (cut to 200 characters) and its last lines of stderr.

mod process;
pub mod protocol;
mod spec;

pub use spec::{ControllerSpec, DEFAULT_REPLY_TIMEOUT_S, MAX_REPLY_TIMEOUT_S};

use super::{
    Diagnostics, RunEnd, Tracker, TrackerContext, TrackerFault, TrackerInput, TrackerOutput,
};
use crate::names::TrackerName;
use crate::pose::Vec2;
use process::{Child, Received, StderrFile};
use protocol::{
    FinalHeadingMsg, GainsMsg, Hello, Point, PoseMsg, Ready, ReferenceMsg, Reply, RobotMsg,
    ScanMsg, Step, PROTOCOL,
};
use std::borrow::Cow;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// How long a controller has to exit after `end` before it is killed.
pub const EXIT_GRACE: Duration = Duration::from_secs(2);

/// What is shown of a bad reply, characters.
const SHOWN_CHARS: usize = 200;

/// How a controller's replies were timed over a run: what the RunReport gives.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct ReplyTimes {
    /// Steps answered.
    pub steps: u64,
    /// Median time from a step sent to its reply read, ms.
    pub median_ms: f64,
    /// 99th percentile, ms.
    pub p99_ms: f64,
    /// Longest, ms.
    pub max_ms: f64,
}

impl ReplyTimes {
    /// The times of `samples_s` (s each).
    pub fn of(samples_s: &[f64]) -> Option<Self> {
        if samples_s.is_empty() {
            return None;
        }
        let mut ms: Vec<f64> = samples_s.iter().map(|s| s * 1e3).collect();
        ms.sort_by(f64::total_cmp);
        let at = |q: f64| ms[((q * (ms.len() - 1) as f64).round() as usize).min(ms.len() - 1)];
        Some(Self {
            steps: ms.len() as u64,
            median_ms: at(0.5),
            p99_ms: at(0.99),
            max_ms: ms[ms.len() - 1],
        })
    }
}

/// A controller running in its own process.
pub struct ExternalTracker {
    name: TrackerName,
    child: Child,
    timeout: Duration,
    scan: bool,
    command_line: String,
    /// Each reply's wall time, s.
    reply_s: Vec<f64>,
    ended: bool,
    /// Remove the stderr file at a clean end (a temporary one, for a run with no log).
    temporary_stderr: bool,
    /// Ctrl-C: a wait for a reply gives up when it is set.
    stop: Option<Arc<AtomicBool>>,
}

impl ExternalTracker {
    /// Starts the controller of `spec` as tracker `name` for the world of `context`, its
    /// stderr into `stderr` (a temporary file if `None`), and waits for its `ready`.
    pub fn start(
        name: TrackerName,
        spec: &ControllerSpec,
        context: &TrackerContext<'_>,
        stderr: Option<&Path>,
    ) -> Result<Self, TrackerFault> {
        let dir = spec.working_dir(context.base_dir);
        let temporary_stderr = stderr.is_none();
        let stderr = stderr.map_or(StderrFile::Temporary, StderrFile::At);
        let command_line = spec.command_line();
        let child = Child::spawn(&spec.command, &dir, stderr).map_err(|e| TrackerFault {
            message: format!(
                "controller `{name}` could not start `{command_line}` in {}: {e}",
                dir.display()
            ),
        })?;
        let mut tracker = Self {
            name,
            child,
            timeout: Duration::from_secs_f64(spec.reply_timeout_s),
            scan: spec.scan,
            command_line,
            reply_s: Vec::new(),
            ended: false,
            temporary_stderr,
            stop: context.stop.cloned(),
        };
        tracker.hello(spec, context)?;
        Ok(tracker)
    }

    fn hello(
        &mut self,
        spec: &ControllerSpec,
        context: &TrackerContext<'_>,
    ) -> Result<(), TrackerFault> {
        let hello = Hello {
            kind: "hello".into(),
            protocol: PROTOCOL,
            world: context.world.to_string(),
            seed: context.seed,
            to: context.to,
            pose_source: context.pose_source.name().into(),
            params: serde_json::to_value(&spec.params).unwrap_or_default(),
            gains: GainsMsg {
                kx: context.paper_gains.kx,
                ky: context.paper_gains.ky,
                ktheta: context.paper_gains.ktheta,
            },
            robot: RobotMsg {
                track_m: context.robot.track_m,
                wheel_radius_m: context.robot.wheel_radius_m,
            },
            laser: context.laser.copied(),
        };
        let line = self.exchange(&hello, "hello")?;
        serde_json::from_str::<Ready>(&line)
            .ok()
            .filter(|r: &Ready| r.kind == "ready")
            .ok_or_else(|| self.fault("hello", "did not answer {\"type\": \"ready\"}", &line))?;
        Ok(())
    }

    /// Sends `message` and waits for the answering line.
    fn exchange(
        &mut self,
        message: &impl serde::Serialize,
        at: &str,
    ) -> Result<String, TrackerFault> {
        let text = serde_json::to_string(message).expect("protocol messages serialise");
        // A reply answers its own step: a line written before it was asked is a fault
        // (its replies would lag a step behind).
        if let Some(early) = self.child.unasked() {
            return Err(self.received_fault(at, early));
        }
        if let Err(e) = self.child.send(&text) {
            return Err(self.fault(at, &format!("could not be written to ({e})"), ""));
        }
        let stop = self.stop.clone();
        let stopped = move || stop.as_ref().is_some_and(|s| s.load(Ordering::Relaxed));
        match self.child.receive(self.timeout, stopped) {
            Received::Line(line) => Ok(line),
            other => Err(self.received_fault(at, other)),
        }
    }

    /// The fault of what was received instead of a reply: a line is one that came before
    /// its step was sent.
    fn received_fault(&mut self, at: &str, received: Received) -> TrackerFault {
        match received {
            Received::Line(line) => {
                self.fault(at, "wrote a line before it was asked for one", &line)
            }
            Received::Stopped => TrackerFault {
                message: format!("controller `{}` at {at}: interrupted", self.name),
            },
            Received::Closed => {
                // Its stdout closes as it exits: give it a moment to be reaped, to say how.
                let how = match self.child.wait_exit(Duration::from_secs(1)) {
                    Some(status) => format!("exited ({status}) without answering"),
                    None => "closed its stdout without answering".into(),
                };
                self.fault(at, &how, "")
            }
            Received::TimedOut => self.fault(
                at,
                &format!(
                    "did not answer within reply_timeout_s = {} s",
                    self.timeout.as_secs_f64()
                ),
                "",
            ),
            Received::Bad(why) => self.fault(at, &format!("wrote {why}"), ""),
        }
    }

    /// The fault at `at`: what went wrong, what was received, the controller's last words.
    fn fault(&self, at: &str, what: &str, received: &str) -> TrackerFault {
        let mut message = format!(
            "controller `{}` ({}) at {at}: {what}",
            self.name, self.command_line
        );
        if !received.is_empty() {
            let shown: String = received.chars().take(SHOWN_CHARS).collect();
            let more = if received.chars().count() > SHOWN_CHARS {
                "…"
            } else {
                ""
            };
            message.push_str(&format!("; received: {shown}{more}"));
        }
        let last = self.child.last_stderr(5);
        if last.is_empty() {
            message.push_str(&format!(
                "; its stderr ({}) is empty",
                self.child.stderr_path().display()
            ));
        } else {
            message.push_str(&format!(
                "; the last lines of its stderr ({}):\n  {}",
                self.child.stderr_path().display(),
                last.join("\n  ")
            ));
        }
        TrackerFault { message }
    }

    /// The step message of `input`.
    fn step_message(&self, input: &TrackerInput<'_>) -> Step {
        let r = input.reference;
        Step {
            kind: "step".into(),
            step: input.step,
            tick: input.tick,
            t: input.t,
            pose: PoseMsg {
                x: input.pose.x,
                y: input.pose.y,
                theta: input.pose.theta,
            },
            reference: ReferenceMsg {
                x: r.position.x,
                y: r.position.y,
                heading: r.heading,
                v: r.v,
                w: r.w,
            },
            reference_next: Point {
                x: input.ref_next.x,
                y: input.ref_next.y,
            },
            final_heading: input.final_heading.map(|f| FinalHeadingMsg {
                theta_f: f.theta_f,
                epsilon: f.epsilon,
            }),
            scan: input.scan.filter(|_| self.scan).map(|s| ScanMsg {
                angle_min: s.angle_min,
                angle_increment: s.angle_increment,
                range_max: s.range_max,
                ranges: s
                    .ranges
                    .iter()
                    .map(|&r| (r < s.range_max).then_some(r))
                    .collect(),
            }),
        }
    }

    /// The reply's command as a tracker's output, or the fault it is.
    fn output(
        &self,
        at: &str,
        line: &str,
        input: &TrackerInput<'_>,
    ) -> Result<TrackerOutput, TrackerFault> {
        let reply: Reply = serde_json::from_str(line).map_err(|e| {
            let non_finite = ["NaN", "Infinity"].iter().any(|w| line.contains(w))
                || e.to_string().contains("out of range");
            let why = if non_finite {
                format!("v and w must be finite numbers (JSON has no NaN or infinity: {e})")
            } else if line.trim_start().starts_with('{') {
                format!("a reply must have numbers v and w ({e})")
            } else {
                format!("the reply is not JSON ({e})")
            };
            self.fault(at, &why, line)
        })?;
        if !(reply.v.is_finite() && reply.w.is_finite()) {
            return Err(self.fault(at, "v and w must be finite numbers", line));
        }
        let mut values = Vec::with_capacity(reply.diagnostics.len());
        for (k, v) in &reply.diagnostics {
            let x = v.as_f64().filter(|x| x.is_finite()).ok_or_else(|| {
                self.fault(
                    at,
                    &format!("diagnostics.{k} must be a finite number"),
                    line,
                )
            })?;
            values.push((Cow::Owned(k.clone()), x));
        }
        let aim = reply.aim.map_or(input.ref_next, |a| Vec2::new(a.x, a.y));
        if !(aim.x.is_finite() && aim.y.is_finite()) {
            return Err(self.fault(at, "aim must be finite numbers", line));
        }
        Ok(TrackerOutput {
            v: reply.v,
            w: reply.w,
            aim,
            finishing: reply.finishing,
            diagnostics: Diagnostics {
                tracker: self.name.clone(),
                values,
            },
        })
    }
}

impl Tracker for ExternalTracker {
    fn step(&mut self, input: &TrackerInput<'_>) -> Result<TrackerOutput, TrackerFault> {
        let at = format!("step {} (t = {} s)", input.step, input.t);
        let message = self.step_message(input);
        let sent = Instant::now();
        let line = self.exchange(&message, &at)?;
        self.reply_s.push(sent.elapsed().as_secs_f64());
        self.output(&at, &line, input)
    }

    fn end(&mut self, how: RunEnd) {
        if !self.ended {
            self.ended = true;
            let status = match how {
                RunEnd::Pass => "pass",
                RunEnd::Fail => "fail",
            };
            let end = protocol::End {
                kind: "end".into(),
                status: status.into(),
            };
            let text = serde_json::to_string(&end).expect("protocol messages serialise");
            let _ = self.child.send(&text);
            let exited = self.child.finish(EXIT_GRACE);
            if exited && self.temporary_stderr {
                let _ = std::fs::remove_file(self.child.stderr_path());
            }
        }
    }

    fn reply_times(&self) -> Option<ReplyTimes> {
        ReplyTimes::of(&self.reply_s)
    }
}
