//! `tracksim sweep` and `sweep merge`: a grid of runs, tabulated against the paper.

use super::progress;
use super::{jobs_or_cores, BadInput, Outcome};
use crate::study::shard::Shard;
use crate::study::{budget, grid, sweep};
use crate::world;
use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use std::io::Write;
use std::path::{Path, PathBuf};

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
    /// Trackers: a comma list of scaglia2010, kanayama1990, pointahead, pure_pursuit,
    /// and any controller of the world or of `--controller NAME=CMD` (default: the
    /// world's own).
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
    profile: Option<crate::record::LogProfile>,
    /// Print the table as JSON rows instead of Markdown.
    #[arg(long)]
    json: bool,
    /// The error budget: the physics plant with every effect on, each off alone, each on
    /// alone (and all off), tabulated per Vref.
    #[arg(long)]
    budget: bool,
    /// Run every point at posterior samples of `calibrate --uncertainty`'s posterior.json:
    /// the tables gain its posterior predictive band (5, 50, 95 %, with Monte Carlo
    /// standard errors), the JSON rows `max_error_band_m`.
    /// With --budget: the budget's points run once more at its samples, and budget.md
    /// gains their bands and the bands' split beside the mechanisms' table.
    #[arg(long, value_name = "FILE")]
    posterior: Option<PathBuf>,
    /// With --posterior: the samples each point runs at, evenly over the file's.
    #[arg(long, default_value_t = 64, requires = "posterior", value_parser = clap::value_parser!(u64).range(1..=10_000))]
    samples: u64,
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
    #[arg(long, value_name = "MM", default_value_t = crate::figure::sweep::LOST_ABOVE_MM)]
    lost_above_mm: f64,
}

impl FigureArgs {
    fn parse(&self) -> Result<(crate::figure::sweep::SweepStyle, Vec<crate::figure::Format>)> {
        let formats = super::parse_formats(&self.format)?;
        if !(self.lost_above_mm.is_finite() && self.lost_above_mm > 0.0) {
            return Err(BadInput(format!(
                "--lost-above-mm: must be a finite number > 0, got {}",
                self.lost_above_mm
            ))
            .into());
        }
        let style = crate::figure::sweep::SweepStyle {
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
    only: Option<&[crate::study::grid::GridPoint]>,
    figures: &FigureArgs,
    registry: &std::sync::Arc<crate::registry::Registry>,
) -> Result<Vec<crate::study::sweep::Row>> {
    let (style, formats) = figures.parse()?;
    let results = sweep::gather(dirs, only)?;
    let rows = sweep::write_tables_of(&results, out, registry)
        .with_context(|| format!("writing tables in {}", out.display()))?;
    let study = sweep::StudyRecord::read(dirs);
    let world = study.as_ref().map_or_else(
        || {
            out.file_name()
                .map_or("sweep".into(), |n| n.to_string_lossy().into_owned())
        },
        |s| s.world.clone(),
    );
    crate::page::sweep::write(
        out,
        &world,
        study.as_ref(),
        &results,
        &rows,
        style,
        &formats,
        registry,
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

fn print_table(rows: &[crate::study::sweep::Row], json: bool) -> Result<()> {
    let mut out = std::io::stdout().lock();
    if json {
        writeln!(out, "{}", serde_json::to_string_pretty(rows)?)?;
    } else {
        write!(out, "{}", crate::study::sweep::markdown(rows))?;
    }
    Ok(())
}

pub(crate) fn sweep(mut args: SweepArgs, context: &super::Context) -> Result<Outcome> {
    if let Some(SweepCommand::Merge {
        dirs,
        out,
        json,
        figures,
    }) = args.command.take()
    {
        return merge(&dirs, out, json, &figures, context);
    }
    let plan = plan(&args, context)?;
    if args.budget {
        budget(&plan)
    } else {
        run_grid(&plan, &args.figures, args.json)
    }
}

/// What a sweep runs and where: the study, this shard's points of its grid, the result
/// directory, and how the points run.
struct Plan {
    study: sweep::Study,
    points: Vec<grid::GridPoint>,
    /// With `--budget --posterior`: this shard's points at the posterior's samples, run
    /// after the budget's variants.
    posterior_points: Option<Vec<grid::GridPoint>>,
    out: PathBuf,
    options: sweep::RunOptions,
}

/// The plan `args` ask for, every flag checked (in the order they were always checked,
/// so that the first bad one is the one named).
fn plan(args: &SweepArgs, context: &super::Context) -> Result<Plan> {
    let name = args
        .world
        .as_deref()
        .expect("clap requires it without a subcommand");
    let world = context.loader().load(name)?;
    let sets = args
        .sets
        .iter()
        .map(|s| grid::parse_set(s))
        .collect::<Result<Vec<_>, _>>()
        .map_err(bad)?;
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
    axes.check_size().map_err(bad)?;
    // Bad figure flags are bad input, found before any run.
    args.figures.parse()?;
    let shard = Shard::from_flags(args.shard.as_deref(), args.shards, |v| {
        std::env::var(v).ok()
    })
    .map_err(bad)?;
    let study = sweep::Study::of(&world, sets);
    let mut all = grid::grid(world.name(), &axes, &study.variant_id());
    let mut posterior_points = None;
    if let Some(path) = &args.posterior {
        let draws = posterior_draws(path, args.samples)?;
        if all.len().saturating_mul(draws.len()) as u64 > grid::MAX_POINTS {
            return Err(bad(grid::GridError::TooLarge(format!(
                "{} points × {} samples",
                all.len(),
                draws.len()
            )))
            .into());
        }
        if args.budget {
            // A cell's samples stay with the shard that runs the cell's budget.
            posterior_points = Some(grid::at_posterior(shard.select(all.clone()), &draws));
        } else {
            all = grid::at_posterior(all, &draws);
        }
    }
    let points = shard.select(all);
    Ok(Plan {
        study,
        points,
        posterior_points,
        out: args
            .out
            .clone()
            .unwrap_or_else(|| Path::new("sweeps").join(world.name())),
        options: sweep::RunOptions {
            jobs: jobs_or_cores(args.jobs),
            logs: args.logs.then(|| args.profile.unwrap_or_default()),
        },
    })
}

/// A flag the library refused: bad input.
fn bad(e: impl std::fmt::Display) -> BadInput {
    BadInput(e.to_string())
}

/// `sweep merge`: the shards' directories joined into one table, figure and page.
fn merge(
    dirs: &[PathBuf],
    out: Option<PathBuf>,
    json: bool,
    figures: &FigureArgs,
    context: &super::Context,
) -> Result<Outcome> {
    for dir in dirs {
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
    if sweep::collect(dirs)?.is_empty() {
        return Err(BadInput(format!(
            "no point results in {}",
            dirs.iter()
                .map(|d| d.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ))
        .into());
    }
    // The merged directory keeps the study its page was made from, so that it can be
    // merged or read again.
    if let Some(study) = sweep::StudyRecord::read(dirs) {
        study.write(&out)?;
    }
    let rows = publish(&out, dirs, None, figures, context.registry())?;
    print_table(&rows, json)?;
    Ok(Outcome::Pass)
}

/// `--budget`: the library runs the variants; each gets a progress bar here, and the
/// table is printed. Exit 74 if a point could not be run or recorded.
fn budget(plan: &Plan) -> Result<Outcome> {
    let Plan {
        study,
        points,
        posterior_points,
        out,
        options,
    } = plan;
    let budget = budget::run(
        study,
        points,
        posterior_points.as_deref(),
        out,
        *options,
        &progress::Progress::bar,
    )
    .map_err(|e| match e {
        budget::BudgetError::BadPoint(e) => anyhow::Error::new(BadInput(e)),
        budget::BudgetError::Io(e) => e.into(),
    })?;
    print!("{}", budget.markdown());
    Ok(if budget.failed > 0 {
        Outcome::IoError
    } else {
        Outcome::Pass
    })
}

/// The plan's points run, then tabulated, drawn and printed.
fn run_grid(plan: &Plan, figures: &FigureArgs, json: bool) -> Result<Outcome> {
    let Plan {
        study,
        points,
        out,
        options,
        ..
    } = plan;
    // Every point's world checked before any runs: a bad --to or --set is bad input, not
    // a sweep of failed points.
    study.check(points).map_err(BadInput)?;
    sweep::StudyRecord::of(study)
        .write(out)
        .with_context(|| format!("writing {}", out.join(sweep::STUDY_FILE).display()))?;
    let bar = progress::Progress::bar("sweep", points.len() as u64);
    let counts = sweep::run(study, points, out, *options, &|line: &str| bar.step(line))
        .with_context(|| format!("writing results in {}", out.display()))?;
    bar.finish();
    let faults = match counts.errored {
        0 => String::new(),
        n => format!(", {n} controller faults"),
    };
    eprintln!(
        "sweep: {} done, {} failed{faults}, {} already done; results in {}",
        counts.done,
        counts.failed,
        counts.skipped,
        out.display()
    );
    let rows = publish(
        out,
        std::slice::from_ref(out),
        Some(points),
        figures,
        &study.registry,
    )?;
    print_table(&rows, json)?;
    // The worlds were checked: a point that failed could not be run or recorded.
    Ok(if counts.failed > 0 {
        Outcome::IoError
    } else if counts.errored > 0 {
        Outcome::ControllerFault
    } else {
        Outcome::Pass
    })
}

/// The sweep's progress bar as a budget's variant shows it.
impl budget::Bar for progress::Progress {
    fn step(&self, line: &str) {
        progress::Progress::step(self, line);
    }

    fn finish(&self) {
        progress::Progress::finish(self);
    }
}

/// `--samples` posterior samples of `path` (calibrate --uncertainty's posterior.json),
/// evenly over the file's, as the sets and σ each point runs at.
fn posterior_draws(path: &Path, samples: u64) -> Result<Vec<grid::PosteriorDraw>> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| BadInput(format!("--posterior {}: {e}", path.display())))?;
    // Only what a draw needs: the parameters and the samples.
    #[derive(serde::Deserialize)]
    struct Samples {
        samples: Vec<Vec<f64>>,
    }
    #[derive(serde::Deserialize)]
    struct Posterior {
        parameters: Vec<crate::study::uncertainty::PriorOf>,
        chain: Samples,
    }
    let file: Posterior = serde_json::from_str(&text)
        .map_err(|e| BadInput(format!("--posterior {}: {e}", path.display())))?;
    let fields: Vec<(String, String)> = file
        .parameters
        .iter()
        .map(|p| {
            let (table, name) = p.field.split_once('.').unwrap_or(("dynamics", &p.field));
            (table.to_string(), name.to_string())
        })
        .collect();
    let all = &file.chain.samples;
    let n = usize::try_from(samples)
        .unwrap_or(usize::MAX)
        .min(all.len());
    if n == 0 || all.iter().any(|s| s.len() != fields.len() + 1) {
        return Err(BadInput(format!(
            "--posterior {}: no samples of {} parameters and σ",
            path.display(),
            fields.len()
        ))
        .into());
    }
    Ok((0..n)
        .map(|k| {
            let s = &all[k * all.len() / n];
            grid::PosteriorDraw {
                index: k,
                sets: fields
                    .iter()
                    .zip(s)
                    .map(|((table, name), v)| (table.clone(), name.clone(), format!("{v:e}")))
                    .collect(),
                sigma: s[fields.len()],
            }
        })
        .collect())
}
