//! One run, end to end: world → simulation → metrics → report.

use crate::control::RunEnd;
use crate::metrics;
use crate::record::foxglove::Foxglove;
use crate::record::live::Live;
use crate::record::ros2::Ros2;
use crate::record::sink::LogWrite;
use crate::record::{LogFormat, LogProfile, Profile, Recorder};
use crate::report::{verdicts, RunReport, Status};
use crate::sim::{NoObserver, Observer, Sim, SimError, SimOptions, Trace};
use crate::world::World;
use std::time::Instant;

/// Why a run could not be made or recorded.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The run could not be set up (a name not registered, a tracker that would not
    /// start).
    #[error("{0}")]
    Sim(#[from] SimError),
    /// The log could not be written.
    #[error("{0}")]
    Record(#[from] crate::record::RecordError),
}

/// A finished run: the report and the trace it was computed from.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// What CI reads.
    pub report: RunReport,
    /// Every sample, and the run's counters.
    pub trace: Trace,
}

/// One run of `world`, unrecorded.
pub fn run(world: &World) -> Result<RunOutcome, SimError> {
    run_with(world, &mut NoObserver)
}

/// One run with an observer (the recorder) watching.
pub fn run_with(world: &World, observer: &mut dyn Observer) -> Result<RunOutcome, SimError> {
    run_with_options(world, SimOptions::default(), observer)
}

/// One run set up by `options` (the Ctrl-C flag, a controller's stderr), `observer`
/// watching.
pub fn run_with_options(
    world: &World,
    options: SimOptions,
    observer: &mut dyn Observer,
) -> Result<RunOutcome, SimError> {
    let started = Instant::now();
    let ending = Ending::of(world);
    let trace = Sim::with_options(world, options)?.run_judged(observer, &|t| ending.verdict(t));
    let wall_time_s = started.elapsed().as_secs_f64();
    Ok(ending.judge(trace, wall_time_s))
}

/// One run recorded to a claimed log (`record::LogFile`) in `profile`: written to its
/// `.part`, finished, flushed and renamed to its name before this returns, which the
/// report's `log` then holds. `stop` is the recorder's Ctrl-C flag. On an error the
/// `.part` is left for `replay --recover`.
pub fn run_recorded(
    world: &World,
    log: crate::record::LogFile,
    stop: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
    format: LogFormat,
) -> Result<RunOutcome, RunError> {
    run_recorded_with(world, log, stop, format, &mut NoObserver)
}

/// [`run_recorded`] with `watch` observing the run beside the recorder (a progress
/// display: `sim::SimClock`). It cannot change the log or the report: observers only read.
pub fn run_recorded_with(
    world: &World,
    log: crate::record::LogFile,
    stop: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
    format: LogFormat,
    watch: &mut dyn Observer,
) -> Result<RunOutcome, RunError> {
    run_recorded_live(world, log, stop, format, None, watch)
}

/// [`run_recorded_with`], the log published on `live` as it is written (`run --live`).
pub fn run_recorded_live(
    world: &World,
    log: crate::record::LogFile,
    stop: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
    format: LogFormat,
    live: Option<&Live>,
    watch: &mut dyn Observer,
) -> Result<RunOutcome, RunError> {
    let file = std::io::BufWriter::new(log.writer().map_err(crate::record::RecordError::from)?);
    // An external controller's stderr goes beside the log: <log>.stderr.
    let options = SimOptions {
        controller_stderr: Some(log.path().with_extension("stderr")),
        tracker: None,
        stop: stop.clone(),
        ..SimOptions::default()
    };
    let (mut outcome, sink) = match format.profile {
        LogProfile::Foxglove => {
            record::<Foxglove, _>(world, options, file, stop, &format, live, watch)?
        }
        LogProfile::Ros2 => record::<Ros2, _>(world, options, file, stop, &format, live, watch)?,
    };
    // Flush before closing: a BufWriter dropped unflushed would swallow a write error.
    let io = |e: std::io::Error| RunError::Record(e.into());
    sink.into_inner()
        .map_err(|e| io(e.into_error()))?
        .sync_all()
        .map_err(io)?;
    // Renamed with the lock still held (the LogFile keeps it until it is done).
    let path = log.finish().map_err(io)?;
    outcome.report.log = Some(path.display().to_string());
    Ok(outcome)
}

/// One run of `world` recorded in profile `P` onto `sink`, `watch` observing it too; the
/// outcome and the sink.
fn record<P: Profile, W: LogWrite>(
    world: &World,
    options: SimOptions,
    sink: W,
    stop: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
    format: &LogFormat,
    live: Option<&Live>,
    watch: &mut dyn Observer,
) -> Result<(RunOutcome, W), RunError> {
    // Built before the log is started, so a run that cannot start leaves no log.
    let sim = Sim::with_options(world, options)?;
    let mut recorder =
        Recorder::<W, P>::start_as(world, sink, stop.clone(), format, live.map(Live::mirror))?;
    if let Some(live) = live {
        live.wait_if_asked(stop.as_deref());
    }
    let started = Instant::now();
    let ending = Ending::of(world);
    let trace = sim.run_judged(&mut (&mut recorder, watch), &|t| ending.verdict(t));
    let outcome = ending.judge(trace, started.elapsed().as_secs_f64());
    let (sink, _) = recorder.finish(&outcome.trace, &outcome.report)?;
    Ok((outcome, sink))
}

/// A run's log in `profile`, in memory: what `replay --verify` compares a log with.
pub fn record_to_memory(world: &World, profile: LogProfile) -> Result<Vec<u8>, RunError> {
    record_to_memory_with(world, SimOptions::default(), profile.into())
}

/// [`record_to_memory`] of a run set up by `options` (a log's commands played back).
pub fn record_to_memory_with(
    world: &World,
    options: SimOptions,
    format: LogFormat,
) -> Result<Vec<u8>, RunError> {
    let sink = std::io::Cursor::new(Vec::new());
    let quiet = &mut NoObserver;
    let (_, sink) = match format.profile {
        LogProfile::Foxglove => {
            record::<Foxglove, _>(world, options, sink, None, &format, None, quiet)?
        }
        LogProfile::Ros2 => record::<Ros2, _>(world, options, sink, None, &format, None, quiet)?,
    };
    Ok(sink.into_inner())
}

/// A run published on `live` and recorded nowhere (`run --live --no-log`): the log's
/// messages, written to nothing.
pub fn run_live(
    world: &World,
    stop: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
    format: LogFormat,
    live: &Live,
    watch: &mut dyn Observer,
) -> Result<RunOutcome, RunError> {
    let sink = crate::record::live::Discard::default();
    let options = SimOptions {
        stop: stop.clone(),
        ..SimOptions::default()
    };
    let live = Some(live);
    let (outcome, _) = match format.profile {
        LogProfile::Foxglove => {
            record::<Foxglove, _>(world, options, sink, stop, &format, live, watch)?
        }
        LogProfile::Ros2 => record::<Ros2, _>(world, options, sink, stop, &format, live, watch)?,
    };
    Ok(outcome)
}

/// The end of a run of `world`: the verdict the tracker is told, and the report, from
/// one evaluation of the figures.
struct Ending<'w> {
    world: &'w World,
    /// The figures of the trace the verdict was given on (none if the run was cut short).
    metrics: std::cell::RefCell<Option<metrics::Metrics>>,
}

impl<'w> Ending<'w> {
    fn of(world: &'w World) -> Self {
        Self {
            world,
            metrics: Default::default(),
        }
    }

    /// Whether every criterion held on `trace`: what a tracker is told at the end.
    fn verdict(&self, trace: &Trace) -> RunEnd {
        let metrics = metrics::evaluate(self.world, trace);
        let held = verdicts(self.world, &metrics, trace.counters.stats.collisions)
            .iter()
            .all(|v| v.pass);
        *self.metrics.borrow_mut() = Some(metrics);
        if held {
            RunEnd::Pass
        } else {
            RunEnd::Fail
        }
    }

    /// The report of the finished `trace`, with the figures of the verdict.
    fn judge(self, trace: Trace, wall_time_s: f64) -> RunOutcome {
        judge_measured(self.world, trace, wall_time_s, self.metrics.into_inner())
    }
}

/// The report of a finished trace: of a run just made, or of one read back from a log.
pub fn judge(world: &World, trace: Trace, wall_time_s: f64) -> RunOutcome {
    judge_measured(world, trace, wall_time_s, None)
}

/// [`judge`], with the trace's figures if they were evaluated already.
fn judge_measured(
    world: &World,
    trace: Trace,
    wall_time_s: f64,
    metrics: Option<metrics::Metrics>,
) -> RunOutcome {
    let metrics = metrics.unwrap_or_else(|| metrics::evaluate(world, &trace));
    let criteria = verdicts(world, &metrics, trace.counters.stats.collisions);
    let status = if trace.counters.controller_fault.is_some() {
        Status::Error
    } else if trace.counters.interrupted {
        Status::Interrupted
    } else if criteria.iter().all(|v| v.pass) {
        Status::Pass
    } else {
        Status::Fail
    };
    let report = RunReport {
        status,
        world: world.name.clone(),
        plant: world.plant.clone(),
        capabilities: world.capabilities,
        tracker: world.tracker.clone(),
        pose_source: world.pose_source,
        seed: world.seed,
        vref_m_per_s: world.reference.vref(),
        to_s: world.to,
        dt_s: world.dt,
        collisions: trace.counters.stats.collisions,
        peak_impulse_n_s: trace.counters.stats.peak_impulse_n_s,
        collision_log: trace.counters.stats.collision_log.clone(),
        max_slip_m_per_s: trace.counters.stats.max_slip_m_per_s,
        odometry_drift_m: trace.counters.odometry_drift_m,
        reached_goal: world
            .criteria
            .goal_tolerance_m
            .map(|tol| metrics.goal_distance_m.is_some_and(|d| d <= tol)),
        scans: trace.counters.scans,
        map_cells: trace.counters.map_cells,
        failure_reasons: criteria.iter().filter_map(|v| v.reason.clone()).collect(),
        criteria,
        sim_time_s: trace.sim_time(),
        wall_time_s,
        log: None,
        tracksim_version: env!("CARGO_PKG_VERSION"),
        steps: trace.samples.len() as u64,
        ticks: trace.counters.ticks,
        metrics,
        controller: trace.controller.clone(),
        controller_fault: trace.counters.controller_fault.clone(),
        damage: None,
    };
    let report = if report.status == Status::Error {
        report
    } else {
        report.failed_if_not_finite()
    };
    RunOutcome { report, trace }
}
