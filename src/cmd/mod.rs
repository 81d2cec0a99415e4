//! The subcommands: each file holds one command's arguments and the function that runs
//! it, calling the library and returning an [`Outcome`] for `main` to map to an exit code.

pub(crate) mod calibrate;
pub(crate) mod replay;
pub(crate) mod run;
pub(crate) mod sweep;

use anyhow::Result;
use std::io::Write;
use tracksim::world;

/// How a command ended, for the exit code.
pub(crate) enum Outcome {
    Pass,
    Fail,
    Damaged,
    Interrupted,
}

/// Bad input: a world that does not load, or a log that cannot be read.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub(crate) struct BadInput(String);

pub(crate) fn jobs_or_cores(jobs: Option<usize>) -> usize {
    jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

pub(crate) fn list_worlds() -> Result<()> {
    let mut out = std::io::stdout().lock();
    for (name, _) in world::BUILTINS {
        let description = world::load(name)?.description;
        let default = if *name == world::DEFAULT_WORLD {
            " (default)"
        } else {
            ""
        };
        writeln!(out, "{name:<12} {description}{default}")?;
    }
    Ok(())
}
