//! `tracksim check`: a suite of worlds × seeds × plants × trackers for CI; a table on
//! stdout (or JSON), JUnit XML for the CI's test view, exit 1 if any run failed.

use super::progress;
use super::{jobs_or_cores, BadInput, Outcome};
use crate::study::check;
use anyhow::{Context, Result};
use clap::Args;
use std::io::Write;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

#[derive(Args)]
pub(crate) struct CheckArgs {
    /// World files, folders of world files (.toml) and built-in names (default: worlds/,
    /// or every built-in world where there is no such folder).
    #[arg(value_name = "PATH")]
    paths: Vec<String>,
    /// Seeds: a comma list or A..B (A to B − 1); default: each world's [check] seeds, or
    /// its own seed.
    #[arg(long, value_name = "LIST|A..B")]
    seeds: Option<String>,
    /// Plants, a comma list (default: each world's [check] plants, or its own plant).
    #[arg(long, value_delimiter = ',')]
    plant: Vec<crate::world::PlantName>,
    /// Trackers, a comma list (default: each world's [check] trackers, or its own).
    #[arg(long, value_delimiter = ',')]
    tracker: Vec<crate::world::TrackerName>,
    /// Parallel runs (default: the machine's cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Write the suite as JUnit XML to FILE.
    #[arg(long, value_name = "FILE")]
    junit: Option<PathBuf>,
    /// Print the suite as JSON (each run's report) instead of the table.
    #[arg(long)]
    json: bool,
    /// Record every run to DIR/<world>-s<seed>-<plant>-<tracker>.mcap.
    #[arg(long, value_name = "DIR")]
    logs: Option<PathBuf>,
    /// After the first failure, start no more runs (those not started are skipped).
    #[arg(long)]
    fail_fast: bool,
}

pub(crate) fn check(args: CheckArgs, context: &super::Context) -> Result<Outcome> {
    let paths = if args.paths.is_empty() {
        if std::path::Path::new("worlds").is_dir() {
            vec!["worlds".to_string()]
        } else {
            crate::world::BUILTINS
                .iter()
                .map(|(name, _)| name.to_string())
                .collect()
        }
    } else {
        args.paths
    };
    let axes = check::Axes {
        seeds: args
            .seeds
            .as_deref()
            .map(check::parse_seeds)
            .transpose()
            .map_err(BadInput)?,
        plants: (!args.plant.is_empty()).then_some(args.plant),
        trackers: (!args.tracker.is_empty()).then_some(args.tracker),
    };
    let cases = check::suite(&paths, &axes, &context.loader()).map_err(|e| match e {
        check::SuiteError::World(w) => anyhow::Error::new(w),
        other => BadInput(other.to_string()).into(),
    })?;
    // Outputs checked before any run: a --junit that cannot be written is found now,
    // and the previous report is kept until the new one is whole.
    if let Some(junit) = &args.junit {
        crate::output::check_writable(junit)
            .with_context(|| format!("writing {}", junit.display()))?;
    }
    if let Some(dir) = &args.logs {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let ran = check::SuiteRun::now();
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        ctrlc::set_handler(move || stop.store(true, Ordering::Relaxed))
            .context("installing the Ctrl-C handler")?;
    }
    let options = check::Options {
        jobs: jobs_or_cores(args.jobs),
        logs: args.logs.as_deref(),
        fail_fast: args.fail_fast,
        stop: Some(stop.clone()),
    };
    let bar = progress::Progress::bar("check", cases.len() as u64);
    let outcomes = check::run(&cases, &options, &|case, outcome| {
        let verdict = if outcome.passed() { "pass" } else { "FAIL" };
        bar.step(&format!("{} {verdict}", case.id()));
    })?;
    bar.finish();
    if let Some(junit) = &args.junit {
        crate::output::write_whole(junit, check::junit(&cases, &outcomes, &ran))
            .with_context(|| format!("writing {}", junit.display()))?;
    }
    let text = if args.json {
        serde_json::to_string_pretty(&check::json(&cases, &outcomes))? + "\n"
    } else {
        check::table(&cases, &outcomes)
    };
    // The verdict stands even if stdout was closed (`tracksim check | head`): a gate that
    // failed must not exit 0 because nobody read the table.
    if let Err(e) = std::io::stdout().lock().write_all(text.as_bytes()) {
        if e.kind() != std::io::ErrorKind::BrokenPipe {
            return Err(e.into());
        }
    }
    // 1 if a case failed, else 3 if a controller faulted, else 74 if a log could not be
    // written, else 0.
    Ok(if stop.load(Ordering::Relaxed) {
        Outcome::Interrupted
    } else if outcomes.iter().all(check::Outcome::passed) {
        Outcome::Pass
    } else if outcomes.iter().any(check::Outcome::failed) {
        Outcome::Fail
    } else if outcomes.iter().any(check::Outcome::controller_faulted) {
        Outcome::ControllerFault
    } else {
        // No run failed a criterion: a log could not be written (the rest may be skipped).
        Outcome::IoError
    })
}
