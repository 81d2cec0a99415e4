//! `tracksim calibrate`: named `[dynamics]` parameters fitted to Table 1.

use super::progress;
use super::{jobs_or_cores, BadInput, Outcome};
use anyhow::{Context, Result};
use clap::Args;
use std::io::Write;
use std::path::PathBuf;

#[derive(Args)]
pub(crate) struct CalibrateArgs {
    /// The circle world to fit on (a file or a built-in name).
    #[arg(value_name = "WORLD_FILE_OR_BUILTIN", default_value = "circle")]
    world: String,
    /// The parameters to fit, a comma list of pwm_per_unit, coulomb_friction_nm,
    /// following_error_limit_counts, viscous_friction_nm_s, rot_kv.
    #[arg(long, value_delimiter = ',', default_values_t = crate::study::calibrate::DEFAULT_FIT.map(String::from))]
    fit: Vec<String>,
    /// Replace a world value for every run: TABLE.NAME=VALUE; repeatable.
    #[arg(long = "set", value_name = "TABLE.NAME=VALUE")]
    sets: Vec<String>,
    /// Seeds per Vref (the cost uses their mean; with fewer, one seed's outlier moves
    /// the cost more than the parameters do).
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u64).range(1..))]
    seeds: u64,
    /// Levels per parameter of the coarse grid tried before Nelder–Mead (N^k points for k
    /// parameters; 0: start from the world's values only).
    #[arg(long, default_value_t = 4)]
    grid: u32,
    /// Nelder–Mead iterations at most.
    #[arg(long, default_value_t = 40, value_parser = clap::value_parser!(u64).range(1..))]
    iters: u64,
    /// Parallel runs (default: the machine's cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Where to write the fitted `[dynamics]` fragment (calibration.md goes beside it).
    #[arg(long, default_value = "calibration/dynamics.toml")]
    out: PathBuf,
    /// Print the result as JSON instead of the tables.
    #[arg(long)]
    json: bool,
    /// Sample the parameter vectors consistent with Table 1 instead of fitting its best
    /// point: posterior.json and calibration.md beside --out (README, "Calibration with
    /// error bars").
    #[arg(long)]
    uncertainty: bool,
    /// With --uncertainty: fix Table 1's relative spread σ at S instead of sampling it.
    #[arg(long, value_name = "S", requires = "uncertainty", value_parser = table_sigma)]
    table_sigma: Option<f64>,
    /// With --uncertainty: design runs (× 8 Vref) the emulator is fitted on (at most
    /// 1000: the Gaussian process's fit grows as the cube of it: 19 s at 400).
    #[arg(long, default_value_t = 400, requires = "uncertainty", value_parser = clap::value_parser!(u64).range(40..=1_000))]
    design: u64,
    /// With --uncertainty: design runs held out to measure the emulator's error.
    #[arg(long, default_value_t = 100, requires = "uncertainty", value_parser = clap::value_parser!(u64).range(2..=100_000))]
    held_out: u64,
    /// With --uncertainty: walkers of the ensemble sampler.
    #[arg(long, default_value_t = 64, requires = "uncertainty", value_parser = clap::value_parser!(u64).range(18..=10_000))]
    walkers: u64,
    /// With --uncertainty: steps of each walker (the first half is burn-in).
    #[arg(long, default_value_t = 20_000, requires = "uncertainty", value_parser = clap::value_parser!(u64).range(100..=10_000_000))]
    steps: u64,
    /// With --uncertainty: posterior samples run (× 8 Vref × 2 To) for the bands.
    #[arg(long, default_value_t = 64, requires = "uncertainty", value_parser = clap::value_parser!(u64).range(8..=100_000))]
    samples: u64,
    /// With --uncertainty: the seed of the design, the sampler and the bands.
    #[arg(long, default_value_t = 0, requires = "uncertainty")]
    seed: u64,
}

/// σ of `--table-sigma`: a relative spread, 0 < S ≤ 1.
fn table_sigma(s: &str) -> std::result::Result<f64, String> {
    let v: f64 = s.parse().map_err(|e| format!("{e}"))?;
    if v > 0.0 && v <= 1.0 {
        Ok(v)
    } else {
        Err(format!("must be a relative spread in (0, 1], got {s}"))
    }
}

pub(crate) fn calibrate(args: CalibrateArgs, context: &super::Context) -> Result<Outcome> {
    use crate::study::calibrate::{self, Calibration, Parameter};
    let world = context.loader().load(&args.world)?;
    let fit = args
        .fit
        .iter()
        .map(|n| Parameter::by_name(n.trim()))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| BadInput(e.to_string()))?;
    let sets = args
        .sets
        .iter()
        .map(|s| crate::study::grid::parse_set(s))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| BadInput(e.to_string()))?;
    writable(&args.out)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs_or_cores(args.jobs))
        .build()?;
    if args.uncertainty {
        return uncertainty(&args, &world, sets, &pool);
    }
    let bar = progress::Progress::spinner("calibrate");
    let calibration = Calibration {
        world_name: world.name().to_string(),
        // The resolved world: every default filled in, a CSV reference's rows inline.
        world_text: world.to_toml(),
        registry: world.registry().clone(),
        sets,
        fit,
        seeds: args.seeds,
        max_iters: args.iters,
        grid: args.grid,
        pool: &pool,
        progress: &|n, best| bar.tell(&format!("evaluation {n}, best cost {best:.4}")),
    };
    let fitted = calibration.run().map_err(|e| match e {
        calibrate::CalibrateError::World(w) => anyhow::Error::new(BadInput(w)),
        e @ (calibrate::CalibrateError::GridTooLarge { .. }
        | calibrate::CalibrateError::TooManySeeds(_)) => {
            anyhow::Error::new(BadInput(e.to_string()))
        }
        other => other.into(),
    })?;
    bar.finish();
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    crate::output::write_whole(&args.out, fitted.toml_fragment())
        .with_context(|| format!("writing {}", args.out.display()))?;
    let tables = calibrate::markdown(&fitted);
    let md = args.out.with_file_name("calibration.md");
    crate::output::write_whole(&md, &tables)
        .with_context(|| format!("writing {}", md.display()))?;
    let mut out = std::io::stdout().lock();
    if args.json {
        writeln!(out, "{}", serde_json::to_string_pretty(&fitted)?)?;
    } else {
        write!(out, "{tables}\n{}", fitted.toml_fragment())?;
        writeln!(out, "wrote {} and {}", args.out.display(), md.display())?;
    }
    Ok(if fitted.within(0.2) {
        Outcome::Pass
    } else {
        eprintln!("calibrate: not every Vref is within ±20 % of Table 1");
        Outcome::Fail
    })
}

/// Whether `out` can be written, found before the fit rather than after it: its folder
/// made, and a `.part` beside it made and removed, as the output will be written
/// ([`crate::output`]); `out` itself is not touched.
fn writable(out: &std::path::Path) -> Result<()> {
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    crate::output::check_writable(out)
        .with_context(|| format!("--out {}: cannot be written", out.display()))
}

/// `calibrate --uncertainty`: the posterior, written to posterior.json and calibration.md
/// beside `--out`.
fn uncertainty(
    args: &CalibrateArgs,
    world: &crate::world::World,
    sets: Vec<crate::study::sweep::Setting>,
    pool: &rayon::ThreadPool,
) -> Result<Outcome> {
    use crate::study::posterior::SamplerSettings;
    use crate::study::uncertainty::{self, Uncertainty};
    let started = std::time::Instant::now();
    let bar = progress::Progress::spinner("calibrate --uncertainty");
    let count = |n: u64| usize::try_from(n).unwrap_or(usize::MAX);
    let job = Uncertainty {
        world_name: world.name().to_string(),
        world_text: world.to_toml(),
        registry: world.registry().clone(),
        sets,
        design: count(args.design),
        held_out: count(args.held_out),
        sampler: SamplerSettings {
            walkers: count(args.walkers),
            steps: count(args.steps),
            kept: 4000,
            seed: args.seed,
        },
        samples: count(args.samples),
        table_sigma: args.table_sigma,
        pool,
        progress: &|what| bar.tell(what),
    };
    let posterior = match job.run() {
        Ok(p) => p,
        Err(uncertainty::UncertaintyError::World(w)) => return Err(BadInput(w).into()),
        // Too few design points ran through: a calibration that failed, not bad input.
        Err(e @ uncertainty::UncertaintyError::Emulator(_)) => {
            bar.finish();
            eprintln!("calibrate --uncertainty: {e} (more --design, or wider ranges that run)");
            return Ok(Outcome::Fail);
        }
    };
    bar.finish();
    let json = args.out.with_file_name("posterior.json");
    let md = args.out.with_file_name("calibration.md");
    let mut text = serde_json::to_string_pretty(&posterior)?;
    text.push('\n');
    crate::output::write_whole(&json, &text)
        .with_context(|| format!("writing {}", json.display()))?;
    let tables = uncertainty::markdown(&posterior);
    crate::output::write_whole(&md, &tables)
        .with_context(|| format!("writing {}", md.display()))?;
    let mut out = std::io::stdout().lock();
    if args.json {
        writeln!(out, "{text}")?;
    } else {
        write!(out, "{tables}")?;
        writeln!(out, "wrote {} and {}", json.display(), md.display())?;
    }
    eprintln!(
        "calibrate --uncertainty: {:.1} s wall",
        started.elapsed().as_secs_f64()
    );
    let inside = posterior.bands.iter().all(|b| b.inside != Some(false));
    let converged = posterior.chain.marginals.iter().all(|m| m.r_hat < 1.05);
    Ok(match (inside, converged) {
        (true, true) => Outcome::Pass,
        _ => {
            eprintln!(
                "calibrate --uncertainty: {}",
                if converged {
                    "a Table 1 entry lies outside its 5–95 % band"
                } else {
                    "R̂ ≥ 1.05 for a parameter: the chain has not converged (more --steps)"
                }
            );
            Outcome::Fail
        }
    })
}
