//! `tracksim sweep` and `sweep merge`: a grid of runs, tabulated against the paper.

use super::{jobs_or_cores, BadInput, Outcome};
use crate::progress;
use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use std::io::Write;
use std::path::{Path, PathBuf};
use tracksim::world;

#[derive(Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub(crate) struct SweepArgs {
    #[command(subcommand)]
    command: Option<SweepCommand>,
    /// A world file (TOML) or the name of a built-in world.
    #[arg(value_name = "WORLD_FILE_OR_BUILTIN", required = true)]
    world: Option<String>,
    /// Reference speeds, m/s: START:END:STEP or a comma list.
    #[arg(long, default_value = "0.1:0.8:0.1")]
    vref: String,
    /// Sample times, s: a comma list.
    #[arg(long, default_value = "0.1,0.05")]
    to: String,
    /// Plants: a comma list of kinematic, physics, identified.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "kinematic,physics,identified"
    )]
    plant: Vec<world::PlantName>,
    /// Trackers: a comma list of scaglia2010, kanayama1990, pointahead, pure_pursuit
    /// (default: the world's own).
    #[arg(long, value_delimiter = ',')]
    tracker: Vec<world::TrackerName>,
    /// Replace a world value for the whole sweep: TABLE.NAME=VALUE (dynamics, robot,
    /// avoid, laser); repeatable.
    #[arg(long = "set", value_name = "TABLE.NAME=VALUE")]
    sets: Vec<String>,
    /// Seeds per point: 0 … N−1.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
    seeds: u64,
    /// Parallel runs (default: the machine's cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Result directory (default: sweeps/<world>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Run only shard I of N (by the points' ids).
    #[arg(long, value_name = "I/N", conflicts_with = "shards")]
    shard: Option<String>,
    /// Run the shard of N whose index is in SLURM_ARRAY_TASK_ID or JOB_COMPLETION_INDEX.
    #[arg(long, value_name = "N")]
    shards: Option<u32>,
    /// Keep every point's MCAP log in DIR/logs/<id>.mcap.
    #[arg(long)]
    logs: bool,
    /// The logs' profile: foxglove (protobuf, the default) or ros2 (CDR, for ros2 bag).
    #[arg(long, value_name = "foxglove|ros2", requires = "logs")]
    profile: Option<tracksim::record::LogProfile>,
    /// Print the table as JSON rows instead of Markdown.
    #[arg(long)]
    json: bool,
    /// The error budget: the physics plant with every effect on, each off alone, each on
    /// alone (and all off), tabulated per Vref.
    #[arg(long)]
    budget: bool,
    #[command(flatten)]
    figures: FigureArgs,
}

/// How a sweep's figure is drawn and written.
#[derive(Args, Clone)]
pub(crate) struct FigureArgs {
    /// The figure's formats: a comma list of svg, png (2100 px wide: 7 in at 300 dpi), pdf.
    #[arg(long, value_name = "svg,png,pdf", default_value = "svg")]
    format: String,
    /// A logarithmic error axis.
    #[arg(long)]
    log_y: bool,
    /// A run whose max error is above this (mm) lost the track: the figure draws it at
    /// its top edge and leaves it out of the mean.
    #[arg(long, value_name = "MM", default_value_t = tracksim::figure::sweep::LOST_ABOVE_MM)]
    lost_above_mm: f64,
}

impl FigureArgs {
    fn parse(
        &self,
    ) -> Result<(
        tracksim::figure::sweep::SweepStyle,
        Vec<tracksim::figure::Format>,
    )> {
        let formats = super::parse_formats(&self.format)?;
        if !(self.lost_above_mm.is_finite() && self.lost_above_mm > 0.0) {
            return Err(BadInput(format!(
                "--lost-above-mm: must be a finite number > 0, got {}",
                self.lost_above_mm
            ))
            .into());
        }
        let style = tracksim::figure::sweep::SweepStyle {
            lost_above_mm: self.lost_above_mm,
            log_y: self.log_y,
        };
        Ok((style, formats))
    }
}

/// Writes the tables, the figure and `report.html` of `results` into `out`.
fn publish(
    out: &Path,
    dirs: &[PathBuf],
    only: Option<&[tracksim::study::grid::GridPoint]>,
    figures: &FigureArgs,
) -> Result<Vec<tracksim::study::sweep::Row>> {
    use tracksim::study::sweep;
    let (style, formats) = figures.parse()?;
    let results = sweep::gather(dirs, only)?;
    let registry = tracksim::registry::Registry::shared_builtin();
    let rows = sweep::write_tables_of(&results, out, &registry)
        .with_context(|| format!("writing tables in {}", out.display()))?;
    let study = sweep::StudyRecord::read(dirs);
    let world = study.as_ref().map_or_else(
        || {
            out.file_name()
                .map_or("sweep".into(), |n| n.to_string_lossy().into_owned())
        },
        |s| s.world.clone(),
    );
    tracksim::page::sweep::write(
        out,
        &world,
        study.as_ref(),
        &results,
        &rows,
        style,
        &formats,
        &registry,
    )?;
    Ok(rows)
}

#[derive(Subcommand)]
pub(crate) enum SweepCommand {
    /// Join the result directories of a sharded sweep into one table.
    Merge {
        /// Result directories.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Where to write table.md and table.csv (default: the first directory).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Print the table as JSON rows instead of Markdown.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        figures: FigureArgs,
    },
}

fn print_table(rows: &[tracksim::study::sweep::Row], json: bool) -> Result<()> {
    let mut out = std::io::stdout().lock();
    if json {
        writeln!(out, "{}", serde_json::to_string_pretty(rows)?)?;
    } else {
        write!(out, "{}", tracksim::study::sweep::markdown(rows))?;
    }
    Ok(())
}

pub(crate) fn sweep(args: SweepArgs) -> Result<Outcome> {
    use tracksim::study::{grid, sweep};
    if let Some(SweepCommand::Merge {
        dirs,
        out,
        json,
        figures,
    }) = args.command
    {
        for dir in &dirs {
            if !dir.join("points").is_dir() {
                return Err(BadInput(format!(
                    "{}: not a sweep's result directory (it has no points/)",
                    dir.display()
                ))
                .into());
            }
        }
        let out = out.unwrap_or_else(|| dirs[0].clone());
        // The figure's flags are checked before anything is written.
        figures.parse()?;
        if sweep::collect(&dirs)?.is_empty() {
            return Err(BadInput(format!(
                "no point results in {}",
                dirs.iter()
                    .map(|d| d.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
            .into());
        }
        // The merged directory keeps the study its page was made from, so that it can
        // be merged or read again.
        if let Some(study) = sweep::StudyRecord::read(&dirs) {
            study.write(&out)?;
        }
        let rows = publish(&out, &dirs, None, &figures)?;
        print_table(&rows, json)?;
        return Ok(Outcome::Pass);
    }
    let bad = |e: grid::GridError| BadInput(e.to_string());
    let name = args.world.expect("clap requires it without a subcommand");
    let world = world::load(&name)?;
    // The resolved world: every default filled in, a CSV reference's rows inline, so that
    // each point's world needs no file.
    let world_text = world.to_toml();
    let sets = args
        .sets
        .iter()
        .map(|s| grid::parse_set(s))
        .collect::<Result<Vec<_>, _>>()
        .map_err(bad)?;
    let variant = grid::variant_id(&world.to_toml(), &sets);
    let axes = grid::Axes {
        trackers: if args.tracker.is_empty() {
            vec![world.tracker().clone()]
        } else {
            args.tracker.clone()
        },
        plants: args.plant.clone(),
        tos: grid::parse_to(&args.to).map_err(bad)?,
        vrefs: grid::parse_vref(&args.vref).map_err(bad)?,
        seeds: args.seeds,
    };
    grid::check_size(
        axes.vrefs.len(),
        axes.tos.len(),
        axes.plants.len(),
        axes.trackers.len(),
        args.seeds,
    )
    .map_err(bad)?;
    // Bad figure flags are bad input, found before any run.
    args.figures.parse()?;
    let points = grid::grid(world.name(), &axes, &variant);
    let shard = match (args.shard, args.shards) {
        (Some(s), _) => Some(grid::parse_shard(&s).map_err(bad)?),
        (None, Some(n)) => {
            let index = std::env::var("SLURM_ARRAY_TASK_ID")
                .or_else(|_| std::env::var("JOB_COMPLETION_INDEX"))
                .map_err(|_| {
                    BadInput(
                        "--shards: neither SLURM_ARRAY_TASK_ID nor JOB_COMPLETION_INDEX is set"
                            .into(),
                    )
                })?;
            Some(grid::parse_shard(&format!("{index}/{n}")).map_err(bad)?)
        }
        (None, None) => None,
    };
    let points: Vec<_> = match shard {
        Some((i, n)) => points
            .into_iter()
            .filter(|p| grid::shard_of(&p.id, n) == i)
            .collect(),
        None => points,
    };
    let out = args
        .out
        .unwrap_or_else(|| Path::new("sweeps").join(world.name()));
    let options = sweep::RunOptions {
        jobs: jobs_or_cores(args.jobs),
        logs: args.logs.then(|| args.profile.unwrap_or_default()),
    };
    // Every point's world checked before any runs: a bad --to or --set is bad input, not
    // a sweep of failed points.
    let check = |study: &sweep::Study, points: &[grid::GridPoint]| -> Result<()> {
        study.check(points).map_err(|e| BadInput(e).into())
    };
    if args.budget {
        let mut tables = Vec::new();
        let mut failed = 0;
        let physics: Vec<_> = points
            .iter()
            .filter(|p| p.plant == world::PlantName::PHYSICS)
            .cloned()
            .collect();
        for (name, variant_sets) in sweep::budget_variants() {
            let study = sweep::Study {
                world_name: world.name().to_string(),
                world_text: world_text.clone(),
                sets: sets.iter().cloned().chain(variant_sets).collect(),
                registry: world.registry().clone(),
            };
            check(&study, &physics)?;
            let dir = out.join("budget").join(name.replace(' ', "_"));
            let bar = progress::Progress::bar(&name, physics.len() as u64);
            failed += sweep::run(&study, &physics, &dir, options, &|l: &str| bar.step(l))?.failed;
            bar.finish();
            let rows = sweep::write_tables(
                std::slice::from_ref(&dir),
                &dir,
                Some(&physics),
                world.registry(),
            )?;
            tables.push((name, rows));
        }
        let text = sweep::budget_markdown(&tables);
        std::fs::write(out.join("budget.md"), &text)?;
        print!("{text}");
        return Ok(if failed > 0 {
            Outcome::IoError
        } else {
            Outcome::Pass
        });
    }
    let study = sweep::Study {
        world_name: world.name().to_string(),
        world_text,
        sets,
        registry: world.registry().clone(),
    };
    check(&study, &points)?;
    sweep::StudyRecord::of(&study)
        .write(&out)
        .with_context(|| format!("writing {}", out.join(sweep::STUDY_FILE).display()))?;
    let bar = progress::Progress::bar("sweep", points.len() as u64);
    let counts = sweep::run(&study, &points, &out, options, &|line: &str| bar.step(line))
        .with_context(|| format!("writing results in {}", out.display()))?;
    bar.finish();
    eprintln!(
        "sweep: {} done, {} failed, {} already done; results in {}",
        counts.done,
        counts.failed,
        counts.skipped,
        out.display()
    );
    let rows = publish(
        &out,
        std::slice::from_ref(&out),
        Some(&points),
        &args.figures,
    )?;
    print_table(&rows, args.json)?;
    // The worlds were checked: a point that failed could not be run or recorded.
    Ok(if counts.failed > 0 {
        Outcome::IoError
    } else {
        Outcome::Pass
    })
}
