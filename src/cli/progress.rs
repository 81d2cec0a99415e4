//! Progress on stderr: an indicatif bar on a terminal, plain lines otherwise (CI logs,
//! pipes), so a log file never fills with redraws. A single run ([`RunBar`]) is quieter
//! still: a bar on a terminal once it has gone on a while, and nothing off one.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressState, ProgressStyle};
use std::io::IsTerminal;
use std::time::{Duration, Instant};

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

/// How long a run goes on before its bar appears: most runs take well under a second, and
/// a bar that flashes up and is cleared at once is noise.
pub const RUN_BAR_DELAY: Duration = Duration::from_secs(2);

/// Whether a run's bar is drawn: on a terminal only (off one, `run`'s stderr is parsed and
/// must stay as it was), and only once the run has taken [`RUN_BAR_DELAY`].
pub fn should_show(is_terminal: bool, elapsed: Duration) -> bool {
    is_terminal && elapsed >= RUN_BAR_DELAY
}

/// The bar of one `run`: simulated seconds out of the world's duration. Created hidden and
/// drawn from [`RUN_BAR_DELAY`] on; cleared when done or dropped (an error on the way out
/// must not leave a bar above its message).
pub struct RunBar {
    bar: ProgressBar,
    started: Instant,
    shown: bool,
}

/// The bar's position is in simulated milliseconds (indicatif counts in integers).
const MS_PER_S: f64 = 1000.0;

impl RunBar {
    /// A bar for a run of `duration_s` simulated seconds; `None` off a terminal, where a
    /// run shows nothing, and on a dumb one (no cursor control), as indicatif's own stderr.
    pub fn new(duration_s: f64) -> Option<Self> {
        let dumb = std::env::var_os("TERM").is_some_and(|t| t == "dumb");
        if !std::io::stderr().is_terminal() || dumb {
            return None;
        }
        let seconds = |of: fn(&ProgressState) -> u64| {
            move |s: &ProgressState, w: &mut dyn std::fmt::Write| {
                let _ = write!(w, "{:.1}", of(s) as f64 / MS_PER_S);
            }
        };
        let style = ProgressStyle::with_template(
            "run [{bar:30}] {sim}/{sim_len} s simulated, {elapsed} eta {eta}",
        )
        .expect("a valid template")
        .with_key("sim", seconds(|s| s.pos()))
        .with_key("sim_len", seconds(|s| s.len().unwrap_or(0)))
        .progress_chars("=> ");
        let len = (duration_s * MS_PER_S).round() as u64;
        let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::hidden())
            .with_style(style);
        Some(Self {
            bar,
            started: Instant::now(),
            shown: false,
        })
    }

    /// The run has reached `t_s` simulated seconds.
    pub fn at(&mut self, t_s: f64) {
        if !self.shown && should_show(true, self.started.elapsed()) {
            self.bar
                .set_draw_target(ProgressDrawTarget::term_like_with_hz(
                    Box::new(Margined(console::Term::stderr())),
                    20,
                ));
            self.shown = true;
        }
        // Cheap: an atomic store, drawn at most at indicatif's refresh rate.
        self.bar.set_position((t_s * MS_PER_S).round() as u64);
    }
}

/// stderr as indicatif sees it, two columns narrower than it is. indicatif pads a bar to
/// the terminal's last column, so the `^C` a terminal echoes on Ctrl-C would wrap to a new
/// line, and clearing the bar would then clear that line and leave the bar above the
/// summary; with two columns free the `^C` lands on the bar's line and is cleared with it.
#[derive(Debug)]
struct Margined(console::Term);

impl indicatif::TermLike for Margined {
    fn width(&self) -> u16 {
        self.0.size().1.saturating_sub(2).max(1)
    }
    fn height(&self) -> u16 {
        self.0.size().0
    }
    fn move_cursor_up(&self, n: usize) -> std::io::Result<()> {
        self.0.move_cursor_up(n)
    }
    fn move_cursor_down(&self, n: usize) -> std::io::Result<()> {
        self.0.move_cursor_down(n)
    }
    fn move_cursor_right(&self, n: usize) -> std::io::Result<()> {
        self.0.move_cursor_right(n)
    }
    fn move_cursor_left(&self, n: usize) -> std::io::Result<()> {
        self.0.move_cursor_left(n)
    }
    fn write_line(&self, s: &str) -> std::io::Result<()> {
        self.0.write_line(s)
    }
    fn write_str(&self, s: &str) -> std::io::Result<()> {
        self.0.write_str(s)
    }
    fn clear_line(&self) -> std::io::Result<()> {
        self.0.clear_line()
    }
    fn flush(&self) -> std::io::Result<()> {
        self.0.flush()
    }
}

impl Drop for RunBar {
    fn drop(&mut self) {
        self.bar.finish_and_clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_run_bar_shows_on_a_terminal_only_after_the_delay() {
        let ms = Duration::from_millis;
        assert!(!should_show(true, Duration::ZERO));
        assert!(!should_show(true, ms(1999)));
        assert!(should_show(true, RUN_BAR_DELAY));
        assert!(should_show(true, ms(600_000)));
        // Off a terminal, never: not even for a run of hours.
        for elapsed in [Duration::ZERO, ms(1999), RUN_BAR_DELAY, ms(36_000_000)] {
            assert!(!should_show(false, elapsed), "{elapsed:?}");
        }
    }
}
