//! The registry is open: a user's crate registers its own tracker (with a settings table
//! of its own), plant and sensor, and every world loaded through that registry may name
//! them, as a built-in one; the logs and reports carry their names, and a log of a
//! tracker the stock registry does not have still replays.

use serde::{Deserialize, Serialize};
use std::sync::Arc;
use tracksim::prelude::*;
use tracksim::record::LogProfile;
use tracksim::spec::check::SpecError;

/// A proportional law on the error to the next reference point: the smallest tracker.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
struct PointGains {
    /// s⁻¹.
    gain: f64,
    /// m/s.
    v_max: f64,
}

impl Default for PointGains {
    fn default() -> Self {
        Self {
            gain: 2.0,
            v_max: 1.0,
        }
    }
}

impl TrackerSettings for PointGains {
    fn check(&self) -> Result<(), SpecError> {
        if !(self.gain > 0.0 && self.gain < 100.0) {
            return Err(SpecError::new("gain", "must be in (0, 100) per second"));
        }
        tracksim::spec::check::positive("v_max", self.v_max)?;
        Ok(())
    }
}

struct PointLaw {
    gains: PointGains,
    steps: u64,
}

impl Tracker for PointLaw {
    fn step(&mut self, input: &TrackerInput<'_>) -> Result<TrackerOutput, TrackerFault> {
        self.steps += 1;
        let to_next = input.ref_next - input.pose.position();
        let bearing = to_next.y.atan2(to_next.x);
        let heading_error = tracksim::pose::wrap_to_pi(bearing - input.pose.theta);
        let v =
            (self.gains.gain * to_next.norm() * heading_error.cos()).clamp(0.0, self.gains.v_max);
        let w = self.gains.gain * heading_error;
        Ok(TrackerOutput {
            v,
            w,
            aim: input.ref_next,
            finishing: false,
            diagnostics: Diagnostics::new(
                name(),
                [
                    ("heading_error", heading_error),
                    ("steps", self.steps as f64),
                ],
            ),
        })
    }
}

fn name() -> TrackerName {
    TrackerName::new("point_law").unwrap()
}

/// The registry of a user's crate: the built-ins and one tracker of its own.
fn registry() -> Arc<Registry> {
    let mut r = Registry::builtin();
    r.register_tracker(TrackerEntry::with_settings(
        name(),
        "a proportional law on the next reference point",
        |gains: &PointGains, _| {
            Ok(Box::new(PointLaw {
                gains: *gains,
                steps: 0,
            }))
        },
    ))
    .unwrap();
    Arc::new(r)
}

/// A line on the ideal unicycle, tracked by the user's `point_law`.
fn line_world(extra: &str) -> String {
    format!(
        "duration = 12.0\n[start]\nx = 0.0\ny = 0.1\ntheta = 0.0\n\
         [reference.line]\na = [0.0, 0.0]\nb = [3.0, 0.0]\nvref = 0.2\n\
         [plant]\nkind = \"kinematic\"\n\
         [tracker]\nkind = \"point_law\"\nkx = 0.9\nky = 0.9\nktheta = 0.9\nto = 0.1\n{extra}"
    )
}

#[test]
fn a_registered_tracker_runs_under_its_own_name_with_its_own_table() {
    let loader = Loader::new(registry());
    let world = loader
        .parse(
            "mine",
            "<test>",
            &line_world("[tracker.point_law]\ngain = 1.5\n"),
        )
        .unwrap();
    assert_eq!(*world.tracker(), name());
    // Its table is resolved with its defaults, and in the resolved world.
    assert!(
        world.to_toml().contains("[tracker.point_law]"),
        "{}",
        world.to_toml()
    );
    assert_eq!(world.describe_tracker(&name()), "gain = 1.5, v_max = 1");
    let outcome = tracksim::run::run(&world).unwrap();
    assert_eq!(outcome.report.tracker, name());
    let last = outcome.trace.samples.last().unwrap();
    assert_eq!(last.out.diagnostics.tracker, name());
    assert_eq!(
        last.out.diagnostics.get("steps"),
        Some(outcome.trace.samples.len() as f64)
    );
    // It follows the line, lagging as a proportional law does: vref/gain = 0.13 m behind
    // the point it steers for, which is itself To·vref ahead of the reference.
    let e = outcome.report.metrics.final_error_m;
    let lag = 0.2 / 1.5 - 0.1 * 0.2;
    assert!((e - lag).abs() < 0.01, "{e} vs {lag}");
}

#[test]
fn its_table_is_checked_with_the_files_positions() {
    let loader = Loader::new(registry());
    let text = line_world("[tracker.point_law]\ngain = 500.0\n");
    let err = loader
        .parse("mine", "mine.toml", &text)
        .unwrap_err()
        .to_string();
    let line = text.lines().position(|l| l.starts_with("gain")).unwrap() + 1;
    assert_eq!(
        err,
        format!("mine.toml:{line}:8: tracker.point_law.gain: must be in (0, 100) per second")
    );
    let text = line_world("[tracker.point_law]\ngian = 1.0\n");
    let err = loader
        .parse("mine", "mine.toml", &text)
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with(&format!(
            "mine.toml:{line}:1: tracker.point_law.gian: unknown field `gian`"
        )),
        "{err}"
    );
}

#[test]
fn the_stock_registry_refuses_the_name_and_lists_its_own() {
    let err = tracksim::world::parse("mine", "mine.toml", &line_world(""))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("tracker.kind: unknown tracker `point_law` (known: scaglia2010, kanayama1990, pointahead, pure_pursuit)"),
        "{err}"
    );
    let err = tracksim::world::parse(
        "mine",
        "mine.toml",
        &line_world("[tracker.point_law]\ngain = 1.0\n").replace("point_law\"", "scaglia2010\""),
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("tracker.point_law: unknown field `point_law`"),
        "{err}"
    );
}

#[test]
fn a_log_of_a_registered_tracker_replays_without_it() {
    let world = Loader::new(registry())
        .parse("mine", "<test>", &line_world(""))
        .unwrap();
    let bytes = tracksim::run::record_to_memory(&world, LogProfile::Foxglove).unwrap();
    let dir = std::env::temp_dir().join(format!("tracksim-registry-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("mine.mcap");
    std::fs::write(&path, &bytes).unwrap();
    // The stock registry has no `point_law`: the log is read, judged and summarised all
    // the same (re-running it is what needs the tracker).
    let replay = tracksim::replay::load(&path).unwrap();
    assert_eq!(replay.outcome.report.tracker, name());
    let direct = tracksim::run::run(&world).unwrap().report;
    assert_eq!(
        replay.outcome.report.metrics.max_error_m,
        direct.metrics.max_error_m
    );
    let err = replay.verify().unwrap_err().to_string();
    assert!(err.contains("unknown tracker `point_law`"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A plant of a user's crate: the ideal unicycle, declared to sit behind the link.
#[test]
fn a_registered_plants_capabilities_decide_its_link() {
    let mut r = Registry::builtin();
    let behind_link = PlantCapabilities {
        has_link: true,
        ..PlantCapabilities::IDEAL
    };
    r.register_plant(PlantEntry::new(
        PlantName::new("linked_unicycle").unwrap(),
        "the ideal unicycle behind ARIA's link",
        behind_link,
        |c: &PlantContext<'_>| Box::new(tracksim::plant::KinematicPlant::new(c.start, c.clock)),
    ))
    .unwrap();
    let loader = Loader::new(Arc::new(r));
    let text = format!(
        "{}\n[plant]\nkind = \"kinematic\"\n",
        tracksim::world::builtin_text("circle").unwrap()
    );
    let ideal = loader.parse("circle", "<test>", &text).unwrap();
    let linked = ideal
        .with_overrides(&Overrides {
            plant: Some(PlantName::new("linked_unicycle").unwrap()),
            ..Overrides::default()
        })
        .unwrap();
    assert_eq!(ideal.link().mode, tracksim::spec::link::LinkMode::Ideal);
    assert_eq!(linked.link().mode, tracksim::spec::link::LinkMode::Chained);
    let (a, b) = (
        tracksim::run::run(&ideal).unwrap().report,
        tracksim::run::run(&linked).unwrap().report,
    );
    assert_eq!(b.plant.as_str(), "linked_unicycle");
    // The link's 10 ms pose age is now in the loop: the unicycle no longer tracks to
    // round-off between samples by truth.
    let (ea, eb) = (
        a.metrics.max_error_truth_m.unwrap(),
        b.metrics.max_error_truth_m.unwrap(),
    );
    assert!(ea < 1e-6 && eb > 1e-4, "ideal {ea}, linked {eb}");
}

/// A sensor of a user's crate: how far the robot has driven, every 0.5 s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
struct TripSpec {
    period_s: f64,
}

impl Default for TripSpec {
    fn default() -> Self {
        Self { period_s: 0.5 }
    }
}

#[derive(Serialize, schemars::JsonSchema)]
struct Trip {
    t: f64,
    driven_m: f64,
}

struct TripMeter {
    every: u64,
    last: Option<tracksim::pose::Pose>,
    driven_m: f64,
}

impl Sensor for TripMeter {
    type Reading = Trip;
    fn period_ticks(&self) -> u64 {
        self.every
    }
    fn read(&mut self, view: &SensorView<'_>) -> Trip {
        if let Some(p) = self.last {
            self.driven_m += (view.base_in_world.position() - p.position()).norm();
        }
        self.last = Some(view.base_in_world);
        Trip {
            t: view.t,
            driven_m: self.driven_m,
        }
    }
}

impl SensorSpec for TripSpec {
    type Sensor = TripMeter;
    fn check(&self, context: &SensorContext<'_>) -> Result<(), SpecError> {
        tracksim::spec::ticks::ticks_of("period_s", self.period_s, context.dt).map(|_| ())
    }
    fn build(&self, context: &SensorContext<'_>) -> TripMeter {
        TripMeter {
            every: tracksim::spec::ticks::ticks_of("period_s", self.period_s, context.dt)
                .unwrap_or(1),
            last: None,
            driven_m: 0.0,
        }
    }
}

#[derive(Default)]
struct Readings(Vec<(String, f64, serde_json::Value)>);

impl Observer for Readings {
    fn on_reading(
        &mut self,
        sensor: &SensorName,
        t: f64,
        reading: &serde_json::Value,
        _state: &tracksim::sim::SimState,
    ) {
        self.0.push((sensor.to_string(), t, reading.clone()));
    }
}

#[test]
fn a_registered_sensor_reads_at_its_period_from_its_own_table() {
    let mut r = Registry::builtin();
    r.register_sensor(SensorEntry::of::<TripSpec>(
        SensorName::new("trip").unwrap(),
        "distance driven",
    ))
    .unwrap();
    let loader = Loader::new(Arc::new(r));
    let text = format!(
        "{}\n[plant]\nkind = \"kinematic\"\n[sensors.trip]\nperiod_s = 1.0\n",
        tracksim::world::builtin_text("line").unwrap()
    );
    let world = loader.parse("line", "<test>", &text).unwrap();
    let mut readings = Readings::default();
    let outcome = tracksim::run::run_with(&world, &mut readings).unwrap();
    let n = readings.0.len() as f64;
    assert_eq!(n, (world.duration() / 1.0).floor() + 1.0);
    let (name, t, last) = readings.0.last().unwrap();
    assert_eq!((name.as_str(), *t), ("trip", world.duration()));
    let driven = last["driven_m"].as_f64().unwrap();
    // Sampled once a second, the chord is within a millimetre of the path on a line.
    assert!(
        (driven - outcome.trace.counters.distance_driven_m).abs() < 1e-3,
        "{driven} vs {}",
        outcome.trace.counters.distance_driven_m
    );
    // A period that is not a whole number of ticks is refused, with its position.
    let bad = text.replace("period_s = 1.0", "period_s = 0.0005");
    let err = loader
        .parse("line", "line.toml", &bad)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("sensors.trip.period_s: must be a whole number"),
        "{err}"
    );
    let err = tracksim::world::parse("line", "line.toml", &text)
        .unwrap_err()
        .to_string();
    assert!(err.contains("unknown sensor `trip`"), "{err}");
}
