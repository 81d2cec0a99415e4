//! Mutation fuzzing, bounded so that the suite stays fast: the world loader and the log
//! reader on inputs mutated from real ones. Whatever the input, no panic; loading or
//! reading ends quickly; a refusal is one clear message (file, field); a world that loads
//! and runs reports only finite numbers. The seeds are fixed, so a run of the suite is
//! the same every time (proptest's regressions file still records any failure).

mod common;

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use std::time::{Duration, Instant};
use tracksim::record::read::read_from;
use tracksim::world;

/// Cases per property: each world case parses in well under a millisecond, and runs
/// only when short (at most `RUN_TICKS` ticks).
const WORLD_CASES: u32 = 384;
const LOG_CASES: u32 = 256;
const RUN_TICKS: f64 = 60_000.0;

/// How the world cases ended, for the suite's own report (`--nocapture` prints it).
static OUTCOMES: [std::sync::atomic::AtomicU32; 3] = [
    std::sync::atomic::AtomicU32::new(0),
    std::sync::atomic::AtomicU32::new(0),
    std::sync::atomic::AtomicU32::new(0),
];

fn count(k: usize) {
    let n = OUTCOMES[k].fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
    let all: Vec<u32> = OUTCOMES
        .iter()
        .map(|o| o.load(std::sync::atomic::Ordering::Relaxed))
        .collect();
    if all.iter().sum::<u32>() == WORLD_CASES && n > 0 {
        eprintln!(
            "world cases: {} refused, {} loaded and ran, {} loaded (too long to run)",
            all[0], all[1], all[2]
        );
    }
}

/// Generous: loading a world is microseconds; this only catches a hang.
const BOUND: Duration = Duration::from_secs(10);

fn config(cases: u32) -> Config {
    Config {
        cases,
        rng_seed: RngSeed::Fixed(20_261_218),
        failure_persistence: None,
        ..Config::default()
    }
}

/// Values that have broken parsers and physics before.
const NASTY: &[&str] = &[
    "0",
    "-0.0",
    "-1",
    "1e300",
    "-1e300",
    "5e-324",
    "1e-300",
    "nan",
    "inf",
    "-inf",
    "1e9",
    "18446744073709551615",
    "-9223372036854775808",
    "\"x\"",
    "[]",
    "[1.0, 2.0, 3.0]",
    "{}",
    "true",
    "0.0015",
    "1e-9",
    "3601",
    "1000000",
    // Past a link delay's bound (10 s) but within a world's duration: as a To, the
    // chained link's SIP cycle (a refusal that once named `link.sip_cycle_s`, unwritten).
    "12",
];

#[derive(Debug, Clone)]
enum WorldEdit {
    /// The k-th number in the file replaced by a nasty value.
    Number(usize, usize),
    /// A line removed.
    DropLine(usize),
    /// A line repeated.
    DupLine(usize),
    /// The file cut at a byte.
    Cut(usize),
    /// One byte replaced.
    Byte(usize, u8),
}

fn world_edit() -> impl Strategy<Value = WorldEdit> {
    prop_oneof![
        (any::<usize>(), 0..NASTY.len()).prop_map(|(k, v)| WorldEdit::Number(k, v)),
        any::<usize>().prop_map(WorldEdit::DropLine),
        any::<usize>().prop_map(WorldEdit::DupLine),
        any::<usize>().prop_map(WorldEdit::Cut),
        (any::<usize>(), any::<u8>()).prop_map(|(k, b)| WorldEdit::Byte(k, b)),
    ]
}

fn apply(text: &str, edit: &WorldEdit) -> Vec<u8> {
    let lines: Vec<&str> = text.lines().collect();
    match *edit {
        WorldEdit::Number(k, v) => {
            // Spans of numbers: a digit run, with its sign, point and exponent.
            let b = text.as_bytes();
            let mut spans = Vec::new();
            let mut i = 0;
            while i < b.len() {
                if b[i].is_ascii_digit() {
                    let start = if i > 0 && b[i - 1] == b'-' { i - 1 } else { i };
                    while i < b.len() && (b[i].is_ascii_alphanumeric() || b"._-+".contains(&b[i])) {
                        i += 1;
                    }
                    spans.push((start, i));
                } else {
                    i += 1;
                }
            }
            let Some(&(s, e)) = spans.get(k % spans.len().max(1)) else {
                return text.as_bytes().to_vec();
            };
            format!("{}{}{}", &text[..s], NASTY[v], &text[e..]).into_bytes()
        }
        WorldEdit::DropLine(k) => {
            let k = k % lines.len();
            let kept: Vec<&str> = lines
                .iter()
                .enumerate()
                .filter(|(i, _)| *i != k)
                .map(|(_, l)| *l)
                .collect();
            kept.join("\n").into_bytes()
        }
        WorldEdit::DupLine(k) => {
            let k = k % lines.len();
            let mut out: Vec<&str> = lines.clone();
            out.insert(k, lines[k]);
            out.join("\n").into_bytes()
        }
        WorldEdit::Cut(k) => text.as_bytes()[..k % (text.len() + 1)].to_vec(),
        WorldEdit::Byte(k, byte) => {
            let mut b = text.as_bytes().to_vec();
            let k = k % b.len();
            b[k] = byte;
            b
        }
    }
}

proptest! {
    #![proptest_config(config(WORLD_CASES))]

    #[test]
    fn a_mutated_world_loads_or_is_refused_clearly(
        base in 0..world::BUILTINS.len(),
        edit in world_edit(),
    ) {
        let (name, _) = world::BUILTINS[base];
        let text = world::builtin_text(name).unwrap();
        let bytes = apply(text, &edit);
        let dir = common::scratch("fuzz", "world");
        let path = dir.join("w.toml");
        std::fs::write(&path, &bytes).unwrap();
        let started = Instant::now();
        let loaded = std::panic::catch_unwind(|| world::load(path.to_str().unwrap()));
        prop_assert!(started.elapsed() < BOUND, "{edit:?} took {:?}", started.elapsed());
        let loaded = loaded.map_err(|_| TestCaseError::fail(format!("{name} {edit:?}: panicked")))?;
        match loaded {
            Err(e) => {
                count(0);
                let message = e.to_string();
                // One line, naming the file, and saying something.
                prop_assert!(message.starts_with(&path.display().to_string()), "{message}");
                prop_assert!(!message.contains('\n'), "{message}");
                prop_assert!(message.len() > path.display().to_string().len() + 4, "{message}");
                // A world that was read is refused at a line:column: `w.toml:12:5: …`.
                let after = &message[path.display().to_string().len()..];
                let mut parts = after.splitn(4, ':');
                let at = (parts.next(), parts.next(), parts.next());
                let positioned = matches!(at, (Some(""), Some(l), Some(c))
                    if l.parse::<u32>().is_ok() && c.parse::<u32>().is_ok());
                prop_assert!(positioned, "{name} {edit:?}: no position: {message}");
            }
            Ok(w) if w.duration() / w.dt() <= RUN_TICKS => {
                count(1);
                let report = std::panic::catch_unwind(|| tracksim::run::run(&w).unwrap().report)
                    .map_err(|_| TestCaseError::fail(format!("{name} {edit:?}: run panicked")))?;
                prop_assert!(report.non_finite().is_empty(), "{name} {edit:?}: {:?}", report.non_finite());
                // Its JSON has no NaN written as null where a number is promised.
                let json: serde_json::Value = serde_json::from_str(&report.to_json()).unwrap();
                prop_assert!(json["final_error_m"].is_number(), "{json}");
            }
            Ok(_) => count(2),
        }
    }
}

/// A short recorded run, the reader's raw material.
fn small_log() -> Vec<u8> {
    let world = world::load("positioning").unwrap();
    common::record_in_memory(&world).0
}

#[derive(Debug, Clone)]
enum LogEdit {
    Flip(Vec<(usize, u8)>),
    Cut(usize),
    Insert(usize, Vec<u8>),
    /// A slice of the file repeated where it is.
    Repeat(usize, usize),
}

fn log_edit() -> impl Strategy<Value = LogEdit> {
    prop_oneof![
        prop::collection::vec((any::<usize>(), 1..=255u8), 1..8).prop_map(LogEdit::Flip),
        any::<usize>().prop_map(LogEdit::Cut),
        (any::<usize>(), prop::collection::vec(any::<u8>(), 1..64))
            .prop_map(|(at, b)| LogEdit::Insert(at, b)),
        (any::<usize>(), 1..4096usize).prop_map(|(at, n)| LogEdit::Repeat(at, n)),
    ]
}

proptest! {
    #![proptest_config(config(LOG_CASES))]

    #[test]
    fn a_mutated_log_is_read_or_its_damage_named(edit in log_edit()) {
        static LOG: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
        let log = LOG.get_or_init(small_log);
        let mut b = log.clone();
        match &edit {
            LogEdit::Flip(flips) => {
                for &(at, x) in flips {
                    let at = at % b.len();
                    b[at] ^= x;
                }
            }
            LogEdit::Cut(at) => b.truncate(at % b.len()),
            LogEdit::Insert(at, bytes) => {
                let at = at % b.len();
                b.splice(at..at, bytes.iter().copied());
            }
            LogEdit::Repeat(at, n) => {
                let at = at % b.len();
                let end = (at + n).min(b.len());
                let slice = b[at..end].to_vec();
                b.splice(at..at, slice);
            }
        }
        let started = Instant::now();
        let read = std::panic::catch_unwind(|| read_from(b.as_slice(), b.len() as u64).unwrap())
            .map_err(|_| TestCaseError::fail(format!("{edit:?}: the reader panicked")))?;
        prop_assert!(started.elapsed() < BOUND, "{edit:?} took {:?}", started.elapsed());
        // Any change of the bytes is seen: as damage, or (a flip inside a chunk's
        // padding never happens; CRCs cover everything) the same contents.
        if b != *log {
            prop_assert!(read.is_damaged(), "{edit:?} went unnoticed");
            prop_assert!(read.damage_text().is_some_and(|t| !t.is_empty()));
        }
        // And replay, reading the same bytes from a file, never panics either.
        let dir = common::scratch("fuzz", "log");
        let path = dir.join("l.mcap");
        std::fs::write(&path, &b).unwrap();
        let replayed = std::panic::catch_unwind(|| tracksim::replay::load(&path).map(|_| ()));
        prop_assert!(replayed.is_ok(), "{edit:?}: replay panicked");
    }
}

/// Every refusal of a world that was read carries a line:column, over every edit of the
/// number, line-drop and line-repeat kinds, of every built-in world, exhaustively (not
/// sampled): each number replaced by each nasty value, each line dropped, each repeated.
#[test]
fn every_refusal_of_a_world_that_was_read_has_a_position() {
    let dir = common::scratch("fuzz", "positions");
    let path = dir.join("w.toml");
    let prefix = path.display().to_string();
    let (mut refused, mut unplaced) = (0, Vec::new());
    for (name, _) in world::BUILTINS {
        let text = world::builtin_text(name).unwrap();
        let numbers = text.matches(|c: char| c.is_ascii_digit()).count();
        let lines = text.lines().count();
        let mut edits: Vec<WorldEdit> = Vec::new();
        for k in 0..numbers {
            edits.extend((0..NASTY.len()).map(|v| WorldEdit::Number(k, v)));
        }
        edits.extend((0..lines).map(WorldEdit::DropLine));
        edits.extend((0..lines).map(WorldEdit::DupLine));
        for edit in edits {
            std::fs::write(&path, apply(text, &edit)).unwrap();
            let Err(e) = world::load(path.to_str().unwrap()) else {
                continue;
            };
            refused += 1;
            let message = e.to_string();
            let mut parts = message[prefix.len()..].splitn(4, ':');
            let positioned = matches!((parts.next(), parts.next(), parts.next()),
                (Some(""), Some(l), Some(c)) if l.parse::<u32>().is_ok() && c.parse::<u32>().is_ok());
            if !positioned {
                unplaced.push(format!("{name} {edit:?}: {message}"));
            }
        }
    }
    eprintln!("{refused} refusals, each at a line:column");
    assert!(refused > 1000, "only {refused} refusals");
    unplaced.sort();
    unplaced.dedup();
    assert!(
        unplaced.is_empty(),
        "{} of {refused} refusals without a position:\n{}",
        unplaced.len(),
        unplaced.join("\n")
    );
    let _ = std::fs::remove_dir_all(&dir);
}
