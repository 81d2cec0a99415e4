//! A controller in Rust that speaks tracksim's controller protocol (v1) on stdin and
//! stdout, as a program of its own: the paper's law, tracksim's own implementation of it,
//! run out of process. What it measures is the protocol's cost, since its law is the
//! built-in's to the bit:
//!
//! ```text
//! cargo build --release --example protocol_client
//! tracksim run lab --plant physics --tracker external \
//!     --controller target/release/examples/protocol_client
//! ```

use std::io::{BufRead, Write};
use tracksim::control::external::protocol::{Hello, Ready, Reply, Step};
use tracksim::control::{LicGains, LinearInterpolationTracker, Tracker, TrackerInput};
use tracksim::pose::{Pose, Vec2};
use tracksim::reference::{FinalHeading, RefState};

/// A gain: the controller's `params` if they set it, else the world's `[tracker]`'s.
fn gain(hello: &Hello, name: &str, world: f64) -> f64 {
    hello
        .params
        .get(name)
        .and_then(|v| v.as_f64())
        .unwrap_or(world)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let stdin = std::io::stdin().lock();
    let mut stdout = std::io::stdout().lock();
    let mut law: Option<(LinearInterpolationTracker, f64)> = None;
    for line in stdin.lines() {
        let line = line?;
        let value: serde_json::Value = serde_json::from_str(&line)?;
        match value["type"].as_str() {
            Some("hello") => {
                let hello: Hello = serde_json::from_value(value)?;
                let gains = LicGains {
                    kx: gain(&hello, "kx", hello.gains.kx),
                    ky: gain(&hello, "ky", hello.gains.ky),
                    ktheta: gain(&hello, "ktheta", hello.gains.ktheta),
                };
                law = Some((LinearInterpolationTracker::new(gains), hello.to));
                let ready = Ready {
                    kind: "ready".into(),
                    name: Some("protocol_client".into()),
                };
                writeln!(stdout, "{}", serde_json::to_string(&ready)?)?;
            }
            Some("step") => {
                let step: Step = serde_json::from_value(value)?;
                let (tracker, to) = law.as_mut().ok_or("a step before hello")?;
                let input = TrackerInput {
                    step: step.step,
                    tick: step.tick,
                    t: step.t,
                    pose: Pose::new(step.pose.x, step.pose.y, step.pose.theta),
                    reference: RefState {
                        position: Vec2::new(step.reference.x, step.reference.y),
                        heading: step.reference.heading,
                        v: step.reference.v,
                        w: step.reference.w,
                        accel: 0.0,
                        alpha: 0.0,
                    },
                    ref_next: Vec2::new(step.reference_next.x, step.reference_next.y),
                    final_heading: step.final_heading.map(|f| FinalHeading {
                        theta_f: f.theta_f,
                        epsilon: f.epsilon,
                    }),
                    to: *to,
                    scan: None,
                };
                let out = tracker.step(&input)?;
                let reply = Reply {
                    v: out.v,
                    w: out.w,
                    aim: Some(tracksim::control::external::protocol::Point {
                        x: out.aim.x,
                        y: out.aim.y,
                    }),
                    finishing: out.finishing,
                    diagnostics: out
                        .diagnostics
                        .values
                        .iter()
                        .map(|(k, v)| (k.to_string(), serde_json::json!(v)))
                        .collect(),
                };
                writeln!(stdout, "{}", serde_json::to_string(&reply)?)?;
            }
            Some("end") => return Ok(()),
            _ => return Err(format!("not a protocol message: {line}").into()),
        }
        stdout.flush()?;
    }
    Ok(())
}
