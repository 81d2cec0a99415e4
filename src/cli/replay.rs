//! `tracksim replay`: a log read back: summary, report, CSV, figures, verify, recover.

use super::{BadInput, Outcome};
use anyhow::{Context, Result};
use clap::Args;
use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(Args)]
pub(crate) struct ReplayArgs {
    /// An MCAP log written by `tracksim run`, or a rosbag2 bag directory that holds one.
    log: PathBuf,
    /// Print the recomputed RunReport as one JSON object instead of the summary.
    #[arg(long)]
    json: bool,
    /// Write one CSV per telemetry topic into DIR.
    #[arg(long, value_name = "DIR")]
    csv: Option<PathBuf>,
    /// Write the run's figures into DIR (in the formats of --format).
    #[arg(long, value_name = "DIR")]
    plots: Option<PathBuf>,
    /// The figures' formats: a comma list of svg, png (2100 px wide: 7 in at 300 dpi), pdf.
    #[arg(long, value_name = "svg,png,pdf")]
    format: Option<String>,
    /// Write DIR/report.html, one self-contained page of the run (with its figures, also
    /// written beside it).
    #[arg(long, value_name = "DIR")]
    report: Option<PathBuf>,
    /// Re-run the simulation from the log's metadata and compare every message.
    #[arg(long)]
    verify: bool,
    /// Write what is readable into a new, valid log at OUT.
    #[arg(long, value_name = "OUT")]
    recover: Option<PathBuf>,
    /// Rewrite the (Foxglove-profile) log in the ROS 2 profile at OUT, for ros2 bag: a
    /// bag directory, unless OUT ends in .mcap.
    #[arg(long, value_name = "OUT")]
    export_ros2: Option<PathBuf>,
    /// The ROS 2 distribution whose rosbag2 the export follows.
    #[arg(long, value_name = "humble|jazzy", requires = "export_ros2")]
    ros_distro: Option<crate::record::RosDistro>,
}

pub(crate) fn replay(args: ReplayArgs, context: &super::Context) -> Result<Outcome> {
    // A log that cannot be read or understood is bad input, like a bad world file.
    let (name, contents) = crate::replay::read(&args.log).map_err(|e| BadInput(e.to_string()))?;
    if let (Some(a), Some(b)) = (&args.recover, &args.export_ros2) {
        if a == b {
            return Err(BadInput(format!(
                "--recover and --export-ros2 both name {}",
                a.display()
            ))
            .into());
        }
    }
    // Recovered first, from whatever is readable: a log whose run metadata is lost, or
    // that is not a tracksim run's at all, still has its intact messages written.
    if let Some(dest) = &args.recover {
        refuse_existing("--recover", dest)?;
        if contents.messages.is_empty() {
            let why = contents
                .damage_text()
                .unwrap_or_else(|| "no messages".into());
            return Err(
                BadInput(format!("{name}: {why}; no message is readable to recover")).into(),
            );
        }
        crate::record::read::recover(&contents, dest)
            .with_context(|| format!("writing {}", dest.display()))?;
        writeln!(
            std::io::stdout().lock(),
            "recovered {} messages into {}",
            contents.messages.len(),
            dest.display()
        )?;
    }
    let loaded = crate::replay::judge_contents(&name, contents, context.registry())
        .map_err(|e| BadInput(e.to_string()))?;
    if args.format.is_some() && args.plots.is_none() && args.report.is_none() {
        return Err(BadInput(
            "--format: there are no figures to write without --plots or --report".into(),
        )
        .into());
    }
    let formats = super::parse_formats(args.format.as_deref().unwrap_or("svg"))?;
    let mut out = std::io::stdout().lock();
    if let Some(dest) = &args.export_ros2 {
        let distro = args.ros_distro.unwrap_or_default();
        let written = export(&loaded, &args.log, dest, distro)?;
        writeln!(
            out,
            "exported {written} messages in the ros2 profile into {}",
            dest.display()
        )?;
    }
    if args.json {
        writeln!(out, "{}", loaded.outcome.report.to_json())?;
    } else {
        writeln!(out, "{}", loaded.summary())?;
    }
    if let Some(dir) = &args.csv {
        for f in loaded.write_csv(dir)? {
            writeln!(out, "wrote {f}")?;
        }
    }
    if args.plots.is_some() || args.report.is_some() {
        let drawn = crate::figure::run_figures(&loaded)?;
        if let Some(dir) = &args.plots {
            for f in crate::figure::write(&drawn, dir, &formats)? {
                writeln!(out, "wrote {}", f.display())?;
            }
        }
        if let Some(dir) = &args.report {
            let log = args.log.display().to_string();
            for f in crate::page::run::write(dir, &loaded, &log, &drawn, &formats)? {
                writeln!(out, "wrote {}", f.display())?;
            }
        }
    }
    if let Some(damage) = loaded.contents.damage_text() {
        eprintln!("error: {}: {damage}", args.log.display());
        return Ok(Outcome::Damaged);
    }
    if args.verify {
        match loaded.verify()? {
            None => writeln!(out, "verify: every message identical to a re-run")?,
            Some(diff) => {
                eprintln!("verify: {diff}");
                return Ok(Outcome::Fail);
            }
        }
    }
    Ok(Outcome::Pass)
}

/// `--export-ros2`: the log rewritten in the ROS 2 profile at `dest`, built in memory and
/// written only once it is whole, under a name no log has (never over one, nor over its
/// own input). Returns the messages written.
fn export(
    loaded: &crate::replay::Replay,
    log: &Path,
    dest: &Path,
    distro: crate::record::RosDistro,
) -> Result<u64> {
    use crate::record::bag_dir as bag;
    use crate::record::export::{export_ros2_as, ExportError};
    refuse_existing("--export-ros2", dest)?;
    let memory = std::io::Cursor::new(Vec::new());
    let exported = export_ros2_as(&loaded.contents, &loaded.world, memory, distro);
    let (memory, counts) = match exported {
        Err(e @ ExportError::Record(_)) => return Err(e.into()),
        Err(e) => return Err(BadInput(format!("{}: {e}", log.display())).into()),
        Ok(done) => done,
    };
    // A bag directory unless the name ends in .mcap, as `ros2 bag record -o` names one.
    let file = if bag::names_a_bag(dest) {
        bag::create(dest).map_err(|e| BadInput(format!("--export-ros2 {e}")))?
    } else {
        dest.to_owned()
    };
    let claimed = crate::record::LogFile::claim(&file).map_err(|e| BadInput(e.to_string()))?;
    let mut writer = claimed.writer()?;
    std::io::Write::write_all(&mut writer, &memory.into_inner())
        .and_then(|()| writer.sync_all())
        .with_context(|| format!("writing {}", file.display()))?;
    let written = claimed
        .finish()
        .with_context(|| format!("writing {}", file.display()))?;
    if file != dest {
        bag::write_metadata_file(&written, distro)
            .with_context(|| format!("writing the metadata of bag {}", dest.display()))?;
    }
    Ok(counts.values().sum())
}

/// A log is never written over: `dest` (of `flag`) must not exist.
fn refuse_existing(flag: &str, dest: &Path) -> Result<()> {
    if dest.exists() {
        return Err(BadInput(format!(
            "{flag} {}: the file exists; a log is never written over (remove it, or pick \
             another name)",
            dest.display()
        ))
        .into());
    }
    Ok(())
}
