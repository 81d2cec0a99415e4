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
    /// Where to record the run (default: logs/<world>-<UTC time>.mcap; with --profile
    /// ros2, the bag directory logs/<world>-<UTC time>/). With --profile ros2, a PATH that
    /// does not end in .mcap is a rosbag2 bag directory.
    #[arg(long, value_name = "PATH", conflicts_with = "no_log")]
    out: Option<PathBuf>,
    /// Do not record the run.
    #[arg(long)]
    no_log: bool,
    /// The log's profile: foxglove (protobuf, the default) or ros2 (CDR, for ros2 bag).
    #[arg(long, value_name = "foxglove|ros2", conflicts_with = "no_log")]
    profile: Option<crate::record::LogProfile>,
    /// The ROS 2 distribution whose rosbag2 a ros2-profile log follows: its metadata, its
    /// type hashes (jazzy) and its bag directory's metadata.yaml.
    #[arg(long, value_name = "humble|jazzy", conflicts_with = "no_log")]
    ros_distro: Option<crate::record::RosDistro>,
    /// Publish the run live to Foxglove (its WebSocket protocol) on ADDR, default
    /// 127.0.0.1:8765 (port 0: any free one, printed on stderr): the log's topics and
    /// schemas, as they are written. The log is recorded as without it.
    #[arg(long, value_name = "ADDR", num_args = 0..=1,
          default_missing_value = crate::record::live::DEFAULT_ADDR)]
    live: Option<String>,
    /// With --live: simulated seconds per second of wall time, or `max` (unpaced).
    #[arg(long, value_name = "R|max", requires = "live", default_value = "1")]
    rate: crate::record::live::Rate,
    /// With --live: start the run only once a client has subscribed to a topic.
    #[arg(long, requires = "live")]
    wait_client: bool,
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

/// A log claimed for a run: its file, and the bag directory that holds it, if it is one.
struct Claimed {
    log: LogFile,
    bag: Option<PathBuf>,
}

/// logs/<world>-<UTC time>.mcap, the time in the file name only (never in the log), with a
/// suffix if that is taken; or `--out`, refused if another run is writing it. A bag
/// directory instead (logs/<world>-<UTC time>/, or an `--out` not ending in .mcap) for the
/// ros2 profile, refused if `--out` exists, as `ros2 bag record -o` refuses it.
fn claim_log(world: &str, out: Option<&Path>, ros2: bool) -> Result<Claimed> {
    use crate::record::bag_dir as bag;
    let dir = out
        .and_then(Path::parent)
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new(if out.is_some() { "." } else { "logs" }));
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let stem = || {
        let stamp = humantime::format_rfc3339_seconds(std::time::SystemTime::now())
            .to_string()
            .replace(':', "");
        format!("{world}-{stamp}")
    };
    if ros2 && out.is_none_or(bag::names_a_bag) {
        let made = match out {
            Some(path) => bag::create(path).map(|mcap| (path.to_owned(), mcap)),
            None => bag::create_unique(dir, &stem())
                .map(|mcap| (mcap.parent().unwrap_or(dir).to_owned(), mcap)),
        };
        let (bag_dir, mcap) = made.map_err(|e| match e {
            bag::BagError::Exists(_) => anyhow::Error::new(BadInput(format!("--out {e}"))),
            other => anyhow::Error::new(other),
        })?;
        let log = LogFile::claim(&mcap).map_err(anyhow::Error::new)?;
        return Ok(Claimed {
            log,
            bag: Some(bag_dir),
        });
    }
    let claimed = match out {
        Some(path) => LogFile::claim(path),
        None => LogFile::claim_unique(dir, &stem()),
    };
    claimed
        .map_err(|e| match e {
            ClaimError::InUse { .. } | ClaimError::Stale { .. } | ClaimError::NotAFile { .. } => {
                BadInput(e.to_string()).into()
            }
            other => anyhow::Error::new(other),
        })
        .map(|log| Claimed { log, bag: None })
}

/// The live view of `--live`: started before the run (a taken port is bad input), its URL
/// on stderr; stopped after the run.
fn start_live(addr: Option<&str>, wait_client: bool) -> Result<Option<crate::record::live::Live>> {
    let Some(addr) = addr else {
        return Ok(None);
    };
    let live = crate::record::live::Live::start(addr)
        .map_err(|e| BadInput(e.to_string()))?
        .waiting_for_client(wait_client);
    let waits = if wait_client {
        " (waiting for a client to subscribe)"
    } else {
        ""
    };
    eprintln!("live: {}{waits}", live.url());
    Ok(Some(live))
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
    let format = crate::record::LogFormat {
        profile: args.profile.unwrap_or_default(),
        ros_distro: args.ros_distro.unwrap_or_default(),
    };
    if args.ros_distro.is_some() && format.profile != crate::record::LogProfile::Ros2 {
        return Err(BadInput("--ros-distro applies to --profile ros2 only".into()).into());
    }
    let live = start_live(args.live.as_deref(), args.wait_client)?;
    let mut pacer = live
        .as_ref()
        .map(|l| crate::record::live::Pacer::new(l, args.rate));
    let mut pace = SimClock::new(&world, crate::record::live::LIVE_EVERY_S, |t_s| {
        if let Some(p) = &mut pacer {
            p.at(t_s);
        }
    });
    let (outcome, log) = if let (true, Some(live)) = (args.no_log, &live) {
        let watch = &mut (&mut clock, &mut pace);
        let outcome = crate::run::run_live(&world, Some(stop.clone()), format, live, watch)
            .map_err(|e| match e {
                crate::run::RunError::Sim(e) => anyhow::Error::new(BadInput(e.to_string())),
                other => anyhow::Error::new(other).context("the live view"),
            })?;
        (outcome, None)
    } else if args.no_log {
        let options = crate::sim::SimOptions {
            stop: Some(stop.clone()),
            ..Default::default()
        };
        let watch = &mut (StopOnSignal(stop.clone()), &mut clock);
        let outcome = crate::run::run_with_options(&world, options, watch)
            .map_err(|e| BadInput(e.to_string()))?;
        (outcome, None)
    } else {
        let ros2 = format.profile == crate::record::LogProfile::Ros2;
        let Claimed { log: claimed, bag } = claim_log(world.name(), args.out.as_deref(), ros2)?;
        let part = claimed.part().display().to_string();
        let watch = &mut (&mut clock, &mut pace);
        let stop = Some(stop.clone());
        let mut outcome =
            crate::run::run_recorded_live(&world, claimed, stop, format, live.as_ref(), watch)
                .map_err(|e| match e {
                    crate::run::RunError::Sim(e) => anyhow::Error::new(BadInput(e.to_string())),
                    other => anyhow::Error::new(other).context(format!("recording {part}")),
                })?;
        if let (Some(dir), Some(mcap)) = (&bag, &outcome.report.log) {
            // The bag is whole once its metadata.yaml is written, from the finished log.
            crate::record::bag_dir::write_metadata_file(Path::new(mcap), format.ros_distro)
                .with_context(|| format!("writing the metadata of bag {}", dir.display()))?;
            outcome.report.log = Some(dir.display().to_string());
        }
        let path = outcome.report.log.clone().map(PathBuf::from);
        (outcome, path)
    };
    // Cleared before the summary, which must not share a line with it.
    drop(bar);
    if let Some(live) = live {
        live.stop();
    }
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
        // A run is never of a damaged log; only a replay's report says so.
        Status::Damaged => Outcome::Damaged,
    })
}
