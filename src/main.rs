//! The `tracksim` command line: parse arguments, call the library, map outcomes to exit
//! codes. Errors are reported here, once; each subcommand lives in `cmd/`.
//!
//! Exit codes, for every command: 0 pass (or a clean replay), 1 a criterion failed (or
//! `--verify` found a difference), 2 bad input (a world, a flag, a damaged log, an output
//! path that must not be written), 74 an I/O error (a file that could not be written or
//! read, sysexits' EX_IOERR), 130 interrupted by Ctrl-C.

use clap::{Parser, Subcommand};
use cmd::{BadInput, Outcome};
use std::process::ExitCode;
use tracksim::world::WorldError;

mod cmd;
mod progress;

#[derive(Parser)]
#[command(name = "tracksim", version, about, long_about = None)]
struct Cli {
    /// With no command, runs the default built-in world.
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Run one world headless, record it, and judge it by its criteria.
    Run(cmd::run::RunArgs),
    /// Read a log back: summary and report, CSV, figures, verification, recovery.
    Replay(cmd::replay::ReplayArgs),
    /// Run a grid of Vref × To × plant × seed in parallel and tabulate it against the paper.
    Sweep(cmd::sweep::SweepArgs),
    /// Run a suite of worlds × seeds × plants × trackers for CI: a table, JUnit XML, and
    /// exit 1 if any run fails.
    Check(cmd::check::CheckArgs),
    /// Fit physics parameters to the paper's Table 1 (Nelder–Mead) and write them as a
    /// `[dynamics]` fragment.
    Calibrate(cmd::calibrate::CalibrateArgs),
    /// List the built-in worlds.
    Worlds {
        /// As a JSON array: name, description, whether it is the default, plant, tracker.
        #[arg(long)]
        json: bool,
    },
    /// Print a JSON Schema: world (the world file), control, wheels or summary (a log's
    /// JSON telemetry); the same as schemas/NAME.schema.json.
    Schema { name: String },
    /// Print a shell completion script (bash, zsh, fish, elvish, powershell) on stdout.
    Completions { shell: clap_complete::Shell },
}

/// The completion script for `shell`, written without clap_complete's panic on a closed
/// pipe (`tracksim completions bash | head`).
fn completions(shell: clap_complete::Shell) -> anyhow::Result<()> {
    use clap::CommandFactory;
    use clap_complete::Generator;
    use std::io::Write;
    let mut command = Cli::command().bin_name("tracksim");
    command.build();
    let mut script = Vec::new();
    shell.try_generate(&command, &mut script)?;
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

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        None => cmd::run::run(cmd::run::RunArgs::default_world()),
        Some(Command::Run(args)) => cmd::run::run(args),
        Some(Command::Replay(args)) => cmd::replay::replay(args),
        Some(Command::Sweep(args)) => cmd::sweep::sweep(args),
        Some(Command::Calibrate(args)) => cmd::calibrate::calibrate(args),
        Some(Command::Check(args)) => cmd::check::check(args),
        Some(Command::Worlds { json }) => cmd::list_worlds(json).map(|()| Outcome::Pass),
        Some(Command::Schema { name }) => cmd::print_schema(&name).map(|()| Outcome::Pass),
        Some(Command::Completions { shell }) => completions(shell).map(|()| Outcome::Pass),
    };
    match result {
        Ok(Outcome::Pass) => ExitCode::SUCCESS,
        Ok(Outcome::Fail) => ExitCode::from(1),
        Ok(Outcome::Damaged) => ExitCode::from(2),
        Ok(Outcome::IoError) => ExitCode::from(74),
        Ok(Outcome::Interrupted) => ExitCode::from(130),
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
