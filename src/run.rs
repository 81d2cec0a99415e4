//! One run, end to end: world → simulation → metrics → report.

use crate::metrics;
use crate::record::foxglove::Foxglove;
use crate::record::ros2::Ros2;
use crate::record::sink::LogWrite;
use crate::record::{LogProfile, Profile, Recorder};
use crate::report::{verdicts, RunReport, Status};
use crate::sim::{simulate_with, NoObserver, Observer, Trace};
use crate::world::World;
use std::time::Instant;

/// A finished run: the report and the trace it was computed from.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    pub report: RunReport,
    pub trace: Trace,
}

pub fn run(world: &World) -> RunOutcome {
    run_with(world, &mut NoObserver)
}

/// One run with an observer (the recorder) watching.
pub fn run_with(world: &World, observer: &mut dyn Observer) -> RunOutcome {
    let started = Instant::now();
    let trace = simulate_with(world, observer);
    let wall_time_s = started.elapsed().as_secs_f64();
    judge(world, trace, wall_time_s)
}

/// One run recorded to a claimed log (`record::LogFile`) in `profile`: written to its
/// `.part`, finished, flushed and renamed to its name before this returns, which the
/// report's `log` then holds. `stop` is the recorder's Ctrl-C flag. On an error the
/// `.part` is left for `replay --recover`.
pub fn run_recorded(
    world: &World,
    log: crate::record::LogFile,
    stop: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
    profile: LogProfile,
) -> Result<RunOutcome, crate::record::RecordError> {
    run_recorded_with(world, log, stop, profile, &mut NoObserver)
}

/// [`run_recorded`] with `watch` observing the run beside the recorder (a progress
/// display: `sim::SimClock`). It cannot change the log or the report: observers only read.
pub fn run_recorded_with(
    world: &World,
    log: crate::record::LogFile,
    stop: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
    profile: LogProfile,
    watch: &mut dyn Observer,
) -> Result<RunOutcome, crate::record::RecordError> {
    let file = std::io::BufWriter::new(log.writer()?);
    let (mut outcome, sink) = match profile {
        LogProfile::Foxglove => record::<Foxglove, _>(world, file, stop, watch)?,
        LogProfile::Ros2 => record::<Ros2, _>(world, file, stop, watch)?,
    };
    // Flush before closing: a BufWriter dropped unflushed would swallow a write error.
    sink.into_inner().map_err(|e| e.into_error())?.sync_all()?;
    // Renamed with the lock still held (the LogFile keeps it until it is done).
    let path = log.finish()?;
    outcome.report.log = Some(path.display().to_string());
    Ok(outcome)
}

/// One run of `world` recorded in profile `P` onto `sink`, `watch` observing it too; the
/// outcome and the sink.
fn record<P: Profile, W: LogWrite>(
    world: &World,
    sink: W,
    stop: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
    watch: &mut dyn Observer,
) -> Result<(RunOutcome, W), crate::record::RecordError> {
    let mut recorder = Recorder::<W, P>::start(world, sink, stop)?;
    let outcome = run_with(world, &mut (&mut recorder, watch));
    let (sink, _) = recorder.finish(&outcome.trace, &outcome.report)?;
    Ok((outcome, sink))
}

/// A run's log in `profile`, in memory: what `replay --verify` compares a log with.
pub fn record_to_memory(
    world: &World,
    profile: LogProfile,
) -> Result<Vec<u8>, crate::record::RecordError> {
    let sink = std::io::Cursor::new(Vec::new());
    let (_, sink) = match profile {
        LogProfile::Foxglove => record::<Foxglove, _>(world, sink, None, &mut NoObserver)?,
        LogProfile::Ros2 => record::<Ros2, _>(world, sink, None, &mut NoObserver)?,
    };
    Ok(sink.into_inner())
}

/// The report of a finished trace: of a run just made, or of one read back from a log.
pub fn judge(world: &World, trace: Trace, wall_time_s: f64) -> RunOutcome {
    let metrics = metrics::evaluate(world, &trace);
    let criteria = verdicts(world, &metrics, trace.stats.collisions);
    let status = if trace.interrupted {
        Status::Interrupted
    } else if criteria.iter().all(|v| v.pass) {
        Status::Pass
    } else {
        Status::Fail
    };
    let report = RunReport {
        status,
        world: world.name.clone(),
        plant: world.plant,
        tracker: world.tracker,
        pose_source: world.pose_source,
        seed: world.seed,
        vref_m_per_s: world.reference.vref(),
        to_s: world.to,
        dt_s: world.dt,
        collisions: trace.stats.collisions,
        peak_impulse_n_s: trace.stats.peak_impulse_n_s,
        collision_log: trace.stats.collision_log.clone(),
        max_slip_m_per_s: trace.stats.max_slip_m_per_s,
        odometry_drift_m: trace.odometry_drift_m,
        reached_goal: world
            .criteria
            .goal_tolerance_m
            .map(|tol| metrics.goal_distance_m.is_some_and(|d| d <= tol)),
        scans: trace.scans,
        map_cells: trace.map_cells,
        failure_reasons: criteria.iter().filter_map(|v| v.reason.clone()).collect(),
        criteria,
        sim_time_s: trace.sim_time(),
        wall_time_s,
        log: None,
        tracksim_version: env!("CARGO_PKG_VERSION"),
        steps: trace.samples.len() as u64,
        ticks: trace.ticks,
        metrics,
    };
    let report = report.failed_if_not_finite();
    RunOutcome { report, trace }
}
