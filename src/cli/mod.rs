//! The `tracksim` command line, as a library function: a user's crate builds its own
//! `tracksim` in which its trackers, plants and sensors are names ([`main_with`]).
//!
//! Each subcommand is one file here: its arguments (clap derive) and the function that
//! runs it, calling the library and returning an `Outcome`; errors are reported once,
//! at the top ([`main_with`]), and mapped to the exit codes of the README. This is the
//! application layer, so it reports with `anyhow`; the library below it has its own
//! error types.
//!
//! Exit codes, for every command: 0 pass (or a clean replay), 1 a criterion failed (or
//! `--verify` found a difference), 2 bad input (a world, a flag, a damaged log, an output
//! path that must not be written), 3 an external controller's fault, 74 an I/O error (a file that could not be written or
//! read, sysexits' EX_IOERR), 130 interrupted by Ctrl-C.
//!
//! ```no_run
//! // A user's own tracksim: the built-in registry and one tracker of theirs.
//! use tracksim::prelude::*;
//!
//! fn main() -> std::process::ExitCode {
//!     let registry = Registry::builtin();
//!     // registry.register_tracker(my_tracker::entry()).unwrap();
//!     tracksim::cli::main_with(registry)
//! }
//! ```

mod calibrate;
mod check;
mod complete;
mod progress;
mod replay;
mod run;
mod sweep;

use crate::registry::Registry;
use crate::world::{self, Loader, WorldError};
use anyhow::Result;
use clap::{Parser, Subcommand};
use std::io::Write;
use std::process::ExitCode;
use std::sync::Arc;

/// The exit code of a run ended by its external controller's fault.
pub const CONTROLLER_FAULT: u8 = 3;

/// How a command ended, for the exit code.
pub(crate) enum Outcome {
    Pass,
    Fail,
    Damaged,
    /// Work that could not be done for the system's sake (a sweep point whose log could
    /// not be written): exit 74, like an I/O error.
    IoError,
    Interrupted,
    /// An external controller's fault (exit 3): it would not start, exited, replied
    /// nonsense or too late.
    ControllerFault,
}

/// Bad input: a world that does not load, or a log that cannot be read.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub(crate) struct BadInput(String);

/// A `--format` list (svg, png, pdf); a bad one is bad input.
pub(crate) fn parse_formats(list: &str) -> Result<Vec<crate::figure::Format>, BadInput> {
    crate::figure::export::parse_formats(list).map_err(|e| BadInput(format!("--format: {e}")))
}

pub(crate) fn jobs_or_cores(jobs: Option<usize>) -> usize {
    jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

fn list_worlds(json: bool, context: &Context) -> Result<()> {
    let mut out = std::io::stdout().lock();
    let mut rows = Vec::new();
    for (name, _) in world::BUILTINS {
        let w = context.loader().load(name)?;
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

fn print_schema(name: &str, context: &Context) -> Result<()> {
    let Some((_, schema)) = crate::schema::ALL.iter().find(|(n, _)| *n == name) else {
        let known: Vec<_> = crate::schema::ALL.iter().map(|(n, _)| *n).collect();
        return Err(BadInput(format!(
            "unknown schema `{name}` (known: {})",
            known.join(", ")
        ))
        .into());
    };
    // The world file's schema has the tables of this registry's trackers and sensors.
    let schema = if name == "world" {
        crate::schema::world_with(context.registry())
    } else {
        schema()
    };
    writeln!(
        std::io::stdout().lock(),
        "{}",
        serde_json::to_string_pretty(&schema)?
    )?;
    Ok(())
}

#[derive(Parser)]
#[command(name = "tracksim", version, about, long_about = None)]
struct Cli {
    /// With no command, runs the default built-in world.
    #[command(subcommand)]
    command: Option<Command>,
    /// An external controller, a program of yours in the loop over protocol v1 (README,
    /// "Your controller in the loop"): `NAME=CMD` makes NAME a tracker of every world
    /// (`--tracker NAME`, a sweep or suite axis); a bare `CMD` is the tracker `external`.
    /// CMD is split into words as a shell would, and run without a shell. Repeatable.
    #[arg(long, global = true, value_name = "[NAME=]CMD")]
    controller: Vec<String>,
    /// Run the programs that world files name (`[tracker.external]`, `[controllers.NAME]`);
    /// without it such a world is refused, showing the command.
    #[arg(long, global = true)]
    allow_controller: bool,
}

/// `--controller [NAME=]CMD`: the name (`external` if none) and its spec, relative paths
/// from the working directory.
fn controller_flag(text: &str) -> Result<(String, crate::control::ControllerSpec), BadInput> {
    let (name, command) = match text.split_once('=') {
        Some((name, command))
            if !name.is_empty()
                && name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-') =>
        {
            (name.to_string(), command)
        }
        _ => ("external".to_string(), text),
    };
    let here = std::env::current_dir().unwrap_or_else(|_| std::path::PathBuf::from("."));
    let spec = crate::control::ControllerSpec::from_command_line(command, &here)
        .map_err(|e| BadInput(format!("--controller {text}: {e}")))?;
    Ok((name, spec))
}

#[derive(Subcommand)]
enum Command {
    /// Run one world headless, record it, and judge it by its criteria.
    Run(run::RunArgs),
    /// Read a log back: summary and report, CSV, figures, verification, recovery.
    Replay(replay::ReplayArgs),
    /// Run a grid of Vref × To × plant × seed in parallel and tabulate it against the paper.
    Sweep(sweep::SweepArgs),
    /// Run a suite of worlds × seeds × plants × trackers for CI: a table, JUnit XML, and
    /// exit 1 if any run fails.
    Check(check::CheckArgs),
    /// Fit physics parameters to the paper's Table 1 (Nelder–Mead) and write them as a
    /// `[dynamics]` fragment.
    Calibrate(calibrate::CalibrateArgs),
    /// List the built-in worlds.
    Worlds {
        /// As a JSON array: name, description, whether it is the default, plant, tracker.
        #[arg(long)]
        json: bool,
    },
    /// Print a JSON Schema: world (the world file), control, wheels or summary (a log's
    /// JSON telemetry), controller-hello, controller-step or controller-reply (protocol
    /// v1), report (the RunReport); the same as schemas/NAME.schema.json.
    Schema { name: String },
    /// Print a shell completion script (bash, zsh, fish, elvish, powershell) on stdout.
    Completions { shell: clap_complete::Shell },
}

/// The completion script for `shell`, written without clap_complete's panic on a closed
/// pipe (`tracksim completions bash | head`).
fn completions(shell: clap_complete::Shell, context: &Context) -> anyhow::Result<()> {
    use clap::CommandFactory;
    use std::io::Write;
    let command = Cli::command().bin_name("tracksim");
    let script = complete::script(shell, command, context.registry())?;
    std::io::stdout().write_all(&script)?;
    Ok(())
}

/// Whether `err` is stdout closed under us (`tracksim replay LOG | head`): not a failure
/// of tracksim's, so nothing is said and the exit is 0, as other filters do.
fn closed_pipe(err: &anyhow::Error) -> bool {
    err.chain().any(|e| {
        e.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// What every command runs with: the registry its worlds' names are read through, and
/// the controllers the command line gives or allows.
pub(crate) struct Context {
    registry: Arc<Registry>,
    /// Worlds are read through the registry, with the command line's controllers.
    loader: Loader,
    /// The one controller the command line gave without a name, if that is all it gave.
    bare_controller: bool,
}

impl Context {
    /// A loader of worlds through the registry, with the command line's controllers.
    pub(crate) fn loader(&self) -> Loader {
        self.loader.clone()
    }

    /// `external`, when the command line gave one controller and did not name it: the
    /// tracker `run` then runs, with no `--tracker` needed.
    pub(crate) fn bare_controller(&self) -> Option<world::TrackerName> {
        self.bare_controller
            .then(|| world::TrackerName::of_static("external"))
    }

    /// The registry.
    pub(crate) fn registry(&self) -> &Arc<Registry> {
        &self.registry
    }
}

/// `tracksim`, with the built-in registry: what the `tracksim` binary runs.
pub fn main() -> ExitCode {
    main_with(Registry::builtin())
}

/// `tracksim` with `registry`: the command line parsed from the process's arguments, the
/// command run, its outcome or error mapped to an exit code (errors printed once, on
/// stderr).
pub fn main_with(registry: Registry) -> ExitCode {
    let cli = Cli::parse();
    let result = context_of(&cli, registry).and_then(|context| command(cli.command, &context));
    exit_code(result)
}

/// The context of the parsed command line: the registry, and its `--controller`s checked.
fn context_of(cli: &Cli, registry: Registry) -> Result<Context> {
    let registry = Arc::new(registry);
    let mut loader = Loader::new(registry.clone()).allow_controllers(cli.allow_controller);
    let mut names = Vec::new();
    for text in &cli.controller {
        let (name, spec) = controller_flag(text)?;
        loader = loader
            .with_controller(&name, spec)
            .map_err(|e| BadInput(format!("--controller {text}: {e}")))?;
        names.push(name);
    }
    Ok(Context {
        registry,
        loader,
        bare_controller: names == ["external"],
    })
}

/// Runs the command (the default world's run if none).
fn command(command: Option<Command>, context: &Context) -> Result<Outcome> {
    match command {
        None => run::run(run::RunArgs::default_world(), context),
        Some(Command::Run(args)) => run::run(args, context),
        Some(Command::Replay(args)) => replay::replay(args, context),
        Some(Command::Sweep(args)) => sweep::sweep(args, context),
        Some(Command::Calibrate(args)) => calibrate::calibrate(args, context),
        Some(Command::Check(args)) => check::check(args, context),
        Some(Command::Worlds { json }) => list_worlds(json, context).map(|()| Outcome::Pass),
        Some(Command::Schema { name }) => print_schema(&name, context).map(|()| Outcome::Pass),
        Some(Command::Completions { shell }) => completions(shell, context).map(|()| Outcome::Pass),
    }
}

/// The exit code of a command's outcome or error (the error printed once, on stderr).
fn exit_code(result: Result<Outcome>) -> ExitCode {
    match result {
        Ok(Outcome::Pass) => ExitCode::SUCCESS,
        Ok(Outcome::Fail) => ExitCode::from(1),
        Ok(Outcome::Damaged) => ExitCode::from(2),
        Ok(Outcome::IoError) => ExitCode::from(74),
        Ok(Outcome::Interrupted) => ExitCode::from(130),
        Ok(Outcome::ControllerFault) => ExitCode::from(CONTROLLER_FAULT),
        Err(err) if closed_pipe(&err) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            let bad_input = err.downcast_ref::<WorldError>().is_some()
                || err.downcast_ref::<BadInput>().is_some();
            // Anything else is the system failing us: a file not written or read.
            ExitCode::from(if bad_input { 2 } else { 74 })
        }
    }
}
