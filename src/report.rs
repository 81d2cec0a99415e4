//! The RunReport: what a run is judged by, as JSON for CI and as a summary for people.

use crate::metrics::Metrics;
use crate::world::World;
use serde::Serialize;
use std::fmt::Write as _;

/// How a run is judged.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// Every criterion of the world passed.
    Pass,
    /// A criterion failed, or a figure is not a finite number.
    Fail,
    /// Stopped by Ctrl-C (SIGINT or SIGTERM) before the end; its log is complete up to then.
    Interrupted,
    /// The tracker's fault: an external controller that would not start, exited, replied
    /// nonsense or too late (`controller_fault` says which). Its log is complete up to then.
    Error,
    /// Only of a replay: the log is damaged, and the report is of what is intact in it
    /// (`damage` says what is lost).
    Damaged,
}

/// What is lost from a damaged log, in a replay's report.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct DamageReport {
    /// Each thing wrong with the file, in file order.
    pub found: Vec<DamageFound>,
    /// Chunks read whole (their CRC held).
    pub chunks_read: u64,
    /// Chunks lost, by the summary's count; null where the summary is lost too.
    pub chunks_lost: Option<u64>,
    /// Messages read.
    pub messages_read: u64,
    /// Messages lost, by the summary's count; null where the summary is lost too.
    pub messages_lost: Option<u64>,
}

/// One thing wrong with a log file.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct DamageFound {
    /// `not_mcap`, `truncated`, `corrupt` or `trailing_data`.
    pub kind: &'static str,
    /// Where in the file, bytes from its start.
    pub at_byte: u64,
    /// What it is, in words.
    pub what: String,
}

/// Which side of its limit a criterion's value must be.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Bound {
    /// The value must be at most the limit.
    AtMost,
    /// The value must be at least the limit.
    AtLeast,
}

/// One criterion of the world file, checked.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct Verdict {
    /// The criterion's name, as the world file's `[criteria]` has it (`max_error_m`).
    pub name: &'static str,
    /// Which side of the limit the value must be.
    pub bound: Bound,
    /// The limit, in the criterion's unit.
    pub limit: f64,
    /// `None` when the run gave nothing to measure (e.g. no settled samples).
    pub value: Option<f64>,
    /// Whether the value is on the limit's side (a value of `None` fails).
    pub pass: bool,
    /// Why it failed, in words, for people and CI logs.
    pub reason: Option<String>,
}

/// What a run is judged by: the world it ran, its figures, its verdicts; `tracksim run`
/// prints it as JSON for CI, and as a summary for people.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct RunReport {
    /// Pass, fail, or interrupted.
    pub status: Status,
    /// The world's name.
    pub world: String,
    /// The plant that moved the robot.
    pub plant: crate::names::PlantName,
    /// What the plant can do (which lines the summary has); not in the JSON, which
    /// names the plant.
    #[serde(skip)]
    pub capabilities: crate::plant::PlantCapabilities,
    /// The tracker that drove the robot.
    pub tracker: crate::names::TrackerName,
    /// The pose the tracker was given: "odometry" or "truth".
    pub pose_source: crate::world::PoseSource,
    /// The seed of everything random in the run.
    pub seed: u64,
    /// Reference speed Vref, m/s.
    pub vref_m_per_s: f64,
    /// Sample time To of the tracker, s.
    pub to_s: f64,
    /// Physics tick, s.
    pub dt_s: f64,
    /// The run's figures (`metrics.rs`), as top-level fields of the JSON.
    #[serde(flatten)]
    pub metrics: Metrics,
    /// Contacts started between the robot and walls or boxes.
    pub collisions: u32,
    /// Largest contact impulse in one rigid-body step, N·s.
    pub peak_impulse_n_s: f64,
    /// Each contact that started: when, and with which wall or box.
    pub collision_log: Vec<crate::scene::Collision>,
    /// Largest tyre slip speed, m/s (0 on a plant without tyres).
    pub max_slip_m_per_s: f64,
    /// ‖odometry − truth‖ at the end of the run, m.
    #[schemars(range(min = 0.0))]
    pub odometry_drift_m: f64,
    /// Whether the robot came within `goal_tolerance_m` of the reference's end; `None`
    /// if the world sets no goal criterion.
    pub reached_goal: Option<bool>,
    /// Laser scans taken.
    pub scans: u64,
    /// Occupied cells of the obstacle map at the end.
    pub map_cells: usize,
    /// Each criterion of the world, checked, in the file's order.
    pub criteria: Vec<Verdict>,
    /// Why the run failed, one line per failed criterion (empty when it passed).
    pub failure_reasons: Vec<String>,
    /// Simulated time the run covered, s.
    pub sim_time_s: f64,
    /// The only figure that differs between two runs of the same world and seed.
    pub wall_time_s: f64,
    /// The run's log, if it was recorded (the log a replay read).
    pub log: Option<String>,
    /// The tracksim that ran it.
    pub tracksim_version: &'static str,
    /// Control steps taken.
    pub steps: u64,
    /// Physics ticks taken.
    pub ticks: u64,
    /// An external controller's reply times per step (wall time); absent for a tracker
    /// in the process.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub controller: Option<crate::control::ReplyTimes>,
    /// What the controller did wrong, when the status is `error`: the step, what was
    /// received, its last lines of stderr.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub controller_fault: Option<String>,
    /// Only of a replay of a damaged log: what is lost (`status` is then `damaged`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub damage: Option<DamageReport>,
}

fn check(name: &'static str, limit: Option<f64>, value: Option<f64>) -> Option<Verdict> {
    check_bound(name, Bound::AtMost, limit, value)
}

fn check_bound(
    name: &'static str,
    bound: Bound,
    limit: Option<f64>,
    value: Option<f64>,
) -> Option<Verdict> {
    let limit = limit?;
    let pass = value.is_some_and(|v| match bound {
        Bound::AtMost => v <= limit,
        Bound::AtLeast => v >= limit,
    });
    let reason = (!pass).then(|| match value {
        None => format!("{name}: nothing to measure (limit {limit})"),
        Some(v) => match bound {
            Bound::AtMost => format!("{name}: {v:.6} exceeds the limit {limit}"),
            Bound::AtLeast => format!("{name}: {v:.6} is below the minimum {limit}"),
        },
    });
    Some(Verdict {
        name,
        bound,
        limit,
        value,
        pass,
        reason,
    })
}

/// The world's criteria against the run's metrics, in the file's order.
pub fn verdicts(world: &World, m: &Metrics, collisions: u32) -> Vec<Verdict> {
    let c = &world.criteria;
    let freeze = m.freeze.as_ref();
    [
        check("max_error_m", c.max_error_m, m.max_error_m),
        check("rms_error_m", c.rms_error_m, m.rms_error_m),
        check(
            "inter_sample_max_error_m",
            c.inter_sample_max_error_m,
            m.inter_sample_max_error_m,
        ),
        check("final_error_m", c.final_error_m, Some(m.final_error_m)),
        check(
            "final_heading_error_rad",
            c.final_heading_error_rad,
            Some(m.final_heading_error_rad.abs()),
        ),
        check("settle_time_s", c.settle_time_s, m.settle_time_s),
        check(
            "freeze_final_error_m",
            c.freeze_final_error_m,
            freeze.map(|f| f.final_error_m),
        ),
        check(
            "freeze_max_v_sign_changes",
            c.freeze_max_v_sign_changes.map(f64::from),
            freeze.map(|f| f64::from(f.v_sign_changes)),
        ),
        check(
            "max_collisions",
            c.max_collisions.map(f64::from),
            Some(f64::from(collisions)),
        ),
        goal_verdict(world, m),
        check_bound(
            "min_clearance_m",
            Bound::AtLeast,
            c.min_clearance_m,
            m.min_clearance_m,
        ),
    ]
    .into_iter()
    .flatten()
    .collect()
}

/// The goal criterion, with the reason a person needs when it fails.
fn goal_verdict(world: &World, m: &Metrics) -> Option<Verdict> {
    let mut v = check(
        "goal_tolerance_m",
        world.criteria.goal_tolerance_m,
        m.goal_distance_m,
    )?;
    if !v.pass {
        v.reason = Some(match world.reference.end_point() {
            Some(g) => format!(
                "goal ({:.3}, {:.3}) not reached: closest approach {} m (tolerance {} m)",
                g.x,
                g.y,
                m.goal_distance_m.map_or("—".into(), |d| format!("{d:.3}")),
                v.limit
            ),
            None => "the reference has no end point to reach (a circle without a freeze)".into(),
        });
    }
    Some(v)
}

fn mm(value: Option<f64>) -> String {
    value.map_or_else(|| "—".into(), |v| format!("{:.6} mm", v * 1e3))
}

/// Where a criterion comes in the summary: a navigation run's three first.
fn summary_rank(name: &str) -> u8 {
    match name {
        "goal_tolerance_m" => 0,
        "max_collisions" => 1,
        "min_clearance_m" => 2,
        _ => 3,
    }
}

/// A criterion's unit, from its name (as in the world file): counts have none.
pub fn criterion_unit(name: &str) -> Option<&'static str> {
    [("_m", "m"), ("_rad", "rad"), ("_s", "s")]
        .into_iter()
        .find(|(suffix, _)| name.ends_with(suffix))
        .map(|(_, unit)| unit)
}

/// A measured value: counts as integers, the rest to a micrometre, microradian or
/// microsecond, in the criterion's unit.
fn criterion_value(name: &str, x: f64) -> String {
    match criterion_unit(name) {
        Some(unit) => format!("{x:.6} {unit}"),
        None => format!("{x:.0}"),
    }
}

/// A limit as the world file gives it.
fn criterion_limit(name: &str, x: f64) -> String {
    match criterion_unit(name) {
        Some(unit) => format!("{x} {unit}"),
        None => format!("{x:.0}"),
    }
}

/// One criterion's verdict: the measured value against the limit, and on a failure the
/// reason on a line of its own, for a CI log to show.
fn write_verdict(s: &mut String, v: &Verdict) {
    let value = v
        .value
        .map_or_else(|| "not measured".into(), |x| criterion_value(v.name, x));
    let relation = match v.bound {
        Bound::AtMost => "≤",
        Bound::AtLeast => "≥",
    };
    let _ = writeln!(
        s,
        "  [{}] {} = {} (must be {relation} {})",
        if v.pass { "pass" } else { "FAIL" },
        v.name,
        value,
        criterion_limit(v.name, v.limit)
    );
    if let Some(reason) = &v.reason {
        let _ = writeln!(s, "         {reason}");
    }
}

impl Status {
    /// The summary's last word, in capitals so that a log's reader finds it.
    fn word(self) -> &'static str {
        match self {
            Status::Pass => "PASS",
            Status::Fail => "FAIL",
            Status::Interrupted => "INTERRUPTED",
            Status::Error => "ERROR (the controller's fault)",
            Status::Damaged => "DAMAGED (a report of what is intact)",
        }
    }
}

impl RunReport {
    /// The figures that are not finite numbers, by their JSON names. JSON has no NaN
    /// (serde_json writes it as null), so a run with any fails, naming them.
    pub fn non_finite(&self) -> Vec<&'static str> {
        let m = &self.metrics;
        let some = |v: Option<f64>| v.unwrap_or(0.0);
        let freeze = m.freeze.as_ref();
        [
            ("vref_m_per_s", self.vref_m_per_s),
            ("peak_impulse_n_s", self.peak_impulse_n_s),
            ("max_slip_m_per_s", self.max_slip_m_per_s),
            ("odometry_drift_m", self.odometry_drift_m),
            ("sim_time_s", self.sim_time_s),
            ("settle_time_s", some(m.settle_time_s)),
            ("max_error_m", some(m.max_error_m)),
            ("rms_error_m", some(m.rms_error_m)),
            ("max_error_truth_m", some(m.max_error_truth_m)),
            ("inter_sample_max_error_m", some(m.inter_sample_max_error_m)),
            ("tracking_end_s", some(m.tracking_end_s)),
            ("final_error_m", m.final_error_m),
            ("final_error_truth_m", m.final_error_truth_m),
            ("final_heading_error_rad", m.final_heading_error_rad),
            (
                "freeze.final_error_m",
                freeze.map_or(0.0, |f| f.final_error_m),
            ),
            (
                "freeze.final_speed_m_per_s",
                freeze.map_or(0.0, |f| f.final_speed_m_per_s),
            ),
            ("goal_distance_m", some(m.goal_distance_m)),
            ("min_clearance_m", some(m.min_clearance_m)),
            ("detour_length_m", m.detour_length_m),
            ("max_error_clear_m", some(m.max_error_clear_m)),
        ]
        .into_iter()
        .filter(|(_, v)| !v.is_finite())
        .map(|(name, _)| name)
        .collect()
    }

    /// This report, failed if a figure is not a number, naming it: every number a run
    /// computes is finite, or the run says why not.
    pub fn failed_if_not_finite(mut self) -> Self {
        let bad = self.non_finite();
        if !bad.is_empty() {
            self.status = Status::Fail;
            self.failure_reasons
                .push(format!("not a finite number: {}", bad.join(", ")));
        }
        self
    }

    /// The report as pretty-printed JSON, as `--json` prints it.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a report always serialises")
    }

    /// The human summary `tracksim run` prints. It leads with the verdicts, a navigation
    /// run's first (goal, collisions, clearance), then what they judged: for a run with a
    /// laser, the goal, the collisions and the clearance; then the tracking figures, whose
    /// error includes the avoider's detour where it bent the path, and says so.
    pub fn summary(&self) -> String {
        let mut s = String::new();
        self.write_what_ran(&mut s);
        self.write_verdicts(&mut s);
        self.write_goal(&mut s);
        self.write_contacts(&mut s);
        self.write_laser(&mut s);
        self.write_tracking(&mut s);
        self.write_freeze(&mut s);
        self.write_controller(&mut s);
        s.push_str(self.status.word());
        s
    }

    /// An external controller's reply times, and its fault.
    fn write_controller(&self, s: &mut String) {
        if let Some(c) = &self.controller {
            let _ = writeln!(
                s,
                "controller replies: {} steps, median {:.3} ms, p99 {:.3} ms, max {:.3} ms",
                c.steps, c.median_ms, c.p99_ms, c.max_ms
            );
        }
        if let Some(fault) = &self.controller_fault {
            let _ = writeln!(s, "controller fault: {fault}");
        }
    }

    /// Which world, tracker, plant and settings ran, and what it cost: the line to quote
    /// when a result is passed on.
    fn write_what_ran(&self, s: &mut String) {
        let _ = writeln!(
            s,
            "tracksim run: world `{}`, tracker {}, plant {}, pose from {}, Vref {} m/s, To {} s, seed {}",
            self.world,
            self.tracker,
            self.plant,
            self.pose_source,
            self.vref_m_per_s,
            self.to_s,
            self.seed
        );
        let _ = writeln!(
            s,
            "  simulated {:.3} s in {:.3} s wall ({} control steps, {} ticks)",
            self.sim_time_s, self.wall_time_s, self.steps, self.ticks
        );
    }

    /// Each criterion's verdict, a navigation run's three first: what CI gates on comes
    /// before the figures behind it.
    fn write_verdicts(&self, s: &mut String) {
        let mut criteria: Vec<&Verdict> = self.criteria.iter().collect();
        criteria.sort_by_key(|v| summary_rank(v.name));
        for v in criteria {
            write_verdict(s, v);
        }
    }

    /// Whether the robot reached the reference's end, for a world that asks.
    fn write_goal(&self, s: &mut String) {
        if let Some(reached) = self.reached_goal {
            let _ = writeln!(
                s,
                "  goal {} (closest approach {})",
                if reached { "reached" } else { "NOT reached" },
                mm(self.metrics.goal_distance_m)
            );
        }
    }

    /// What a robot on wheels met: contacts, its tyres' slip and its odometry's drift;
    /// the ideal unicycle has none of them.
    fn write_contacts(&self, s: &mut String) {
        if self.capabilities.has_dynamic_chassis {
            let _ = writeln!(
                s,
                "  {}: {} collision(s) (peak impulse {:.3} N·s), max slip {:.1} mm/s, odometry drift {}",
                self.plant,
                self.collisions,
                self.peak_impulse_n_s,
                self.max_slip_m_per_s * 1e3,
                mm(Some(self.odometry_drift_m))
            );
        }
    }

    /// What the laser saw and what the avoider made of it, for a run with a laser.
    fn write_laser(&self, s: &mut String) {
        if self.scans > 0 {
            let _ = writeln!(
                s,
                "  laser: {} scans, {} map cells; min clearance {}, detour {:.3} m",
                self.scans,
                self.map_cells,
                mm(self.metrics.min_clearance_m),
                self.metrics.detour_length_m,
            );
        }
    }

    /// The tracking figures. Where the avoider bent the path the errors hold its detour,
    /// so the heading says so and the error away from obstacles is given beside them.
    fn write_tracking(&self, s: &mut String) {
        let detoured = self.metrics.avoider_acted;
        let _ = writeln!(
            s,
            "  tracking{}:",
            if detoured {
                " (errors include the avoider's detour)"
            } else {
                ""
            }
        );
        if detoured {
            let _ = writeln!(
                s,
                "    max error away from obstacles {}",
                mm(self.metrics.max_error_clear_m)
            );
        }
        let settle = self
            .metrics
            .settle_time_s
            .map_or_else(|| "never".into(), |t| format!("{t:.2} s"));
        let _ = writeln!(s, "    settled at        {settle}");
        let _ = writeln!(
            s,
            "    max error         {}  (at samples, after settling{})",
            mm(self.metrics.max_error_m),
            if detoured { ", detour included" } else { "" }
        );
        let _ = writeln!(s, "    RMS error         {}", mm(self.metrics.rms_error_m));
        let _ = writeln!(
            s,
            "    inter-sample max  {}  (between samples)",
            mm(self.metrics.inter_sample_max_error_m)
        );
        if self.capabilities.has_dynamic_chassis {
            let _ = writeln!(
                s,
                "    max error (truth) {}",
                mm(self.metrics.max_error_truth_m)
            );
        }
        let _ = writeln!(
            s,
            "    final error       {}",
            mm(Some(self.metrics.final_error_m).filter(|e| e.is_finite()))
        );
        // Not a number only for a run that took no step (its controller never started).
        let heading = self.metrics.final_heading_error_rad;
        let heading = if heading.is_finite() {
            format!("{:.4} deg", heading.to_degrees())
        } else {
            "—".into()
        };
        let _ = writeln!(s, "    final heading err {heading}");
    }

    /// How the robot held still once the reference froze (PAPER.md's experiment 1).
    fn write_freeze(&self, s: &mut String) {
        if let Some(f) = &self.metrics.freeze {
            let _ = writeln!(
                s,
                "    freeze at {:.2} s: final error {}, V changed sign {} time(s)",
                f.at_s,
                mm(Some(f.final_error_m)),
                f.v_sign_changes
            );
        }
    }
}
