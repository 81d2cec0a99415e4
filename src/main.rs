//! The `tracksim` binary: the command line of the library (`tracksim::cli`), with the
//! built-in registry. A user's crate builds its own with `tracksim::cli::main_with`.

fn main() -> std::process::ExitCode {
    tracksim::cli::main()
}
