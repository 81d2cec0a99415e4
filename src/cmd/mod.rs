//! The subcommands: each file holds one command's arguments and the function that runs
//! it, calling the library and returning an [`Outcome`] for `main` to map to an exit code.

pub(crate) mod calibrate;
pub(crate) mod check;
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
    /// Work that could not be done for the system's sake (a sweep point whose log could
    /// not be written): exit 74, like an I/O error.
    IoError,
    Interrupted,
}

/// Bad input: a world that does not load, or a log that cannot be read.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub(crate) struct BadInput(String);

/// A `--format` list (svg, png, pdf); a bad one is bad input.
pub(crate) fn parse_formats(list: &str) -> Result<Vec<tracksim::figure::Format>, BadInput> {
    tracksim::figure::export::parse_formats(list).map_err(|e| BadInput(format!("--format: {e}")))
}

pub(crate) fn jobs_or_cores(jobs: Option<usize>) -> usize {
    jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

pub(crate) fn list_worlds(json: bool) -> Result<()> {
    let mut out = std::io::stdout().lock();
    let mut rows = Vec::new();
    for (name, _) in world::BUILTINS {
        let w = world::load(name)?;
        let default = *name == world::DEFAULT_WORLD;
        if json {
            rows.push(serde_json::json!({
                "name": name,
                "description": w.description(),
                "default": default,
                "plant": w.plant(),
                "tracker": w.tracker(),
            }));
        } else {
            let mark = if default { " (default)" } else { "" };
            writeln!(out, "{name:<12} {}{mark}", w.description())?;
        }
    }
    if json {
        writeln!(out, "{}", serde_json::to_string_pretty(&rows)?)?;
    }
    Ok(())
}

pub(crate) fn print_schema(name: &str) -> Result<()> {
    let Some((_, schema)) = tracksim::schema::ALL.iter().find(|(n, _)| *n == name) else {
        let known: Vec<_> = tracksim::schema::ALL.iter().map(|(n, _)| *n).collect();
        return Err(BadInput(format!(
            "unknown schema `{name}` (known: {})",
            known.join(", ")
        ))
        .into());
    };
    writeln!(
        std::io::stdout().lock(),
        "{}",
        serde_json::to_string_pretty(&schema())?
    )?;
    Ok(())
}
