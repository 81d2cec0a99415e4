//! Progress on stderr: an indicatif bar on a terminal, plain lines otherwise (CI logs,
//! pipes), so a log file never fills with redraws.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;

pub enum Progress {
    Bar(ProgressBar),
    Lines(String),
}

impl Progress {
    fn new(what: &str, bar: impl FnOnce() -> ProgressBar) -> Self {
        if std::io::stderr().is_terminal() {
            let b = bar();
            b.set_prefix(what.to_string());
            Progress::Bar(b)
        } else {
            Progress::Lines(what.to_string())
        }
    }

    /// A bar over `total` steps.
    pub fn bar(what: &str, total: u64) -> Self {
        Self::new(what, || {
            ProgressBar::new(total).with_style(
                ProgressStyle::with_template(
                    "{prefix} [{bar:30}] {pos}/{len} {elapsed} eta {eta} {msg}",
                )
                .expect("a valid template")
                .progress_chars("=> "),
            )
        })
    }

    /// A spinner, for work of unknown length.
    pub fn spinner(what: &str) -> Self {
        Self::new(what, || {
            ProgressBar::new_spinner().with_style(
                ProgressStyle::with_template("{prefix} {spinner} {elapsed} {msg}")
                    .expect("a valid template"),
            )
        })
    }

    /// One step done, with a line saying what.
    pub fn step(&self, line: &str) {
        match self {
            Progress::Bar(b) => {
                b.inc(1);
                b.set_message(line.to_string());
            }
            Progress::Lines(what) => eprintln!("{what}: {line}"),
        }
    }

    /// A new message without a step.
    pub fn tell(&self, line: &str) {
        match self {
            Progress::Bar(b) => {
                b.set_message(line.to_string());
                b.tick();
            }
            Progress::Lines(what) => eprintln!("{what}: {line}"),
        }
    }

    pub fn finish(&self) {
        if let Progress::Bar(b) = self {
            b.finish_and_clear();
        }
    }
}
