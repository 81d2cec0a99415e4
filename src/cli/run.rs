//! `tracksim run`: one world headless, recorded, judged by its criteria.

use super::progress::RunBar;
use super::{BadInput, Outcome};
use crate::record::{ClaimError, LogFile};
use crate::report::Status;
use crate::sim::SimClock;
use crate::world::{self, Overrides};
use anyhow::{Context, Result};
use clap::Args;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

#[derive(Args, Default)]
pub(crate) struct RunArgs {
    /// A world file (TOML) or the name of a built-in world.
    #[arg(value_name = "WORLD_FILE_OR_BUILTIN", default_value = world::DEFAULT_WORLD)]
    world: String,
    /// Plant to simulate: physics (the Pioneer 2DX on rapier2d; what a world that names
    /// none runs on), kinematic (the ideal unicycle) or identified.
    #[arg(long)]
    plant: Option<world::PlantName>,
    /// Tracker: scaglia2010 (the paper's), kanayama1990, pointahead or pure_pursuit.
    #[arg(long)]
    tracker: Option<world::TrackerName>,
    /// The pose the tracker is given: odometry (as on the robot) or truth.
    #[arg(long, value_name = "odometry|truth")]
    pose_source: Option<world::PoseSource>,
    /// Reference speed Vref, m/s (replaces the world's).
    #[arg(long, value_name = "M_PER_S")]
    vref: Option<f64>,
    /// Sample time To, s (replaces the world's).
    #[arg(long, value_name = "S")]
    to: Option<f64>,
    /// Seed for everything random in the run.
    #[arg(long, value_name = "N")]
    seed: Option<u64>,
    /// Print the RunReport as one JSON object instead of the summary.
    #[arg(long)]
    json: bool,
    /// Where to record the run (default: logs/<world>-<UTC time>.mcap).
    #[arg(long, value_name = "PATH", conflicts_with = "no_log")]
    out: Option<PathBuf>,
    /// Do not record the run.
    #[arg(long)]
    no_log: bool,
    /// The log's profile: foxglove (protobuf, the default) or ros2 (CDR, for ros2 bag).
    #[arg(long, value_name = "foxglove|ros2", conflicts_with = "no_log")]
    profile: Option<crate::record::LogProfile>,
}

impl RunArgs {
    /// `tracksim` with no command: the default built-in world, every flag at its default.
    pub(crate) fn default_world() -> Self {
        Self {
            world: world::DEFAULT_WORLD.into(),
            ..Self::default()
        }
    }
}

/// Simulated seconds between updates of the bar: one per 100 ticks at a 1 ms tick, each
/// a clock read and an atomic store (indicatif redraws at its own rate), so the loop does
/// not notice.
const BAR_EVERY_S: f64 = 0.1;

/// Watches a run only to stop it on Ctrl-C (when nothing is recorded).
struct StopOnSignal(Arc<AtomicBool>);

impl crate::sim::Observer for StopOnSignal {
    fn should_stop(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

/// logs/<world>-<UTC time>.mcap, the time in the file name only (never in the log), with a
/// suffix if that is taken; or `--out`, refused if another run is writing it.
fn claim_log(world: &str, out: Option<&Path>) -> Result<LogFile> {
    let dir = out
        .and_then(Path::parent)
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new(if out.is_some() { "." } else { "logs" }));
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let claimed = match out {
        Some(path) => LogFile::claim(path),
        None => {
            let stamp = humantime::format_rfc3339_seconds(std::time::SystemTime::now())
                .to_string()
                .replace(':', "");
            LogFile::claim_unique(dir, &format!("{world}-{stamp}"))
        }
    };
    claimed.map_err(|e| match e {
        ClaimError::InUse { .. } | ClaimError::Stale { .. } | ClaimError::NotAFile { .. } => {
            BadInput(e.to_string()).into()
        }
        other => anyhow::Error::new(other),
    })
}

pub(crate) fn run(args: RunArgs, context: &super::Context) -> Result<Outcome> {
    let world = context
        .loader()
        .load(&args.world)?
        .with_overrides(&Overrides {
            vref: args.vref,
            to: args.to,
            plant: args.plant,
            seed: args.seed,
            pose_source: args.pose_source,
            // `--controller CMD` alone runs it: the tracker `external`, unless named.
            tracker: args.tracker.or_else(|| context.bare_controller()),
        })?;
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        // SIGINT and SIGTERM: finish the log cleanly, report "interrupted".
        ctrlc::set_handler(move || stop.store(true, Ordering::Relaxed))
            .context("installing the Ctrl-C handler")?;
    }
    // A bar on a terminal for a long run (none off one: nothing is added to stderr there),
    // told the simulated time every BAR_EVERY_S of it. Dropped on an error, it is cleared.
    let mut bar = RunBar::new(world.duration());
    let mut clock = SimClock::new(&world, BAR_EVERY_S, |t_s| {
        if let Some(bar) = &mut bar {
            bar.at(t_s);
        }
    });
    let (outcome, log) = if args.no_log {
        let options = crate::sim::SimOptions {
            stop: Some(stop.clone()),
            ..Default::default()
        };
        let watch = &mut (StopOnSignal(stop.clone()), &mut clock);
        let outcome = crate::run::run_with_options(&world, options, watch)
            .map_err(|e| BadInput(e.to_string()))?;
        (outcome, None)
    } else {
        let claimed = claim_log(world.name(), args.out.as_deref())?;
        let part = claimed.part().display().to_string();
        let outcome = crate::run::run_recorded_with(
            &world,
            claimed,
            Some(stop.clone()),
            args.profile.unwrap_or_default(),
            &mut clock,
        )
        .map_err(|e| match e {
            crate::run::RunError::Sim(e) => anyhow::Error::new(BadInput(e.to_string())),
            other => anyhow::Error::new(other).context(format!("recording {part}")),
        })?;
        let path = outcome.report.log.clone().map(PathBuf::from);
        (outcome, path)
    };
    // Cleared before the summary, which must not share a line with it.
    drop(bar);
    let report = &outcome.report;
    let mut out = std::io::stdout().lock();
    if args.json {
        writeln!(out, "{}", report.to_json())?;
    } else {
        writeln!(out, "{}", report.summary())?;
        if let Some(path) = &log {
            writeln!(out, "log: {}", path.display())?;
        }
    }
    Ok(match report.status {
        Status::Pass => Outcome::Pass,
        Status::Fail => Outcome::Fail,
        Status::Interrupted => Outcome::Interrupted,
        Status::Error => Outcome::ControllerFault,
    })
}
