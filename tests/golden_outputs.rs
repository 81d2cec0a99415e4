//! What a user reads is what it was: the `tracksim run` summary word for word, and the
//! SVG bytes of a run's figures and of a sweep's, as the code gave them at commit f07b8dd
//! (tests/fixtures/outputs). A refactor that means to change nothing a user sees must
//! leave these equal; one that means to change them regenerates the fixtures with
//! `TRACKSIM_BLESS=1 cargo test --release --test golden_outputs` and says why.
//!
//! The summary's wall time is the one figure that differs between two runs, so it is
//! masked. SVGs are pinned by their length and CRC-32 (the files are megabytes): on a
//! mismatch, write them with the commands in `FIGURES` from both versions and diff them.

mod common;

use common::{assert_exit, tracksim};
use std::path::{Path, PathBuf};
use tracksim::world::{self, Overrides, PlantName};

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/outputs")
}

fn bless() -> bool {
    std::env::var_os("TRACKSIM_BLESS").is_some()
}

/// `summary` with its wall time (" in 0.123 s wall") masked.
fn without_wall_time(summary: &str) -> String {
    summary
        .lines()
        .map(|line| match line.split_once(" s in ") {
            Some((head, tail)) => match tail.split_once(" s wall") {
                Some((_, rest)) => format!("{head} s in … s wall{rest}"),
                None => line.to_string(),
            },
            None => line.to_string(),
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Each verdict kind, line and freeze, laser or not, pass and fail: (fixture, world,
/// plant, tracker).
const SUMMARIES: [(&str, &str, PlantName, Option<&str>); 8] = [
    ("lab-physics", "lab", PlantName::PHYSICS, None),
    ("lab-kinematic", "lab", PlantName::KINEMATIC, None),
    (
        "closed_room-kinematic",
        "closed_room",
        PlantName::KINEMATIC,
        None,
    ),
    ("circle-physics", "circle", PlantName::PHYSICS, None),
    ("circle-identified", "circle", PlantName::IDENTIFIED, None),
    (
        "positioning-kinematic",
        "positioning",
        PlantName::KINEMATIC,
        None,
    ),
    (
        "corridor-identified",
        "corridor",
        PlantName::IDENTIFIED,
        None,
    ),
    (
        "lab-physics-pure_pursuit",
        "lab",
        PlantName::PHYSICS,
        Some("pure_pursuit"),
    ),
];

#[test]
fn run_summaries_are_those_recorded() {
    let dir = fixtures().join("summaries");
    let mut differ = Vec::new();
    for (fixture, name, plant, tracker) in SUMMARIES {
        let world = world::load(name)
            .unwrap()
            .with_overrides(&Overrides {
                plant: Some(plant),
                tracker: tracker.map(|t| t.parse().unwrap()),
                ..Overrides::default()
            })
            .unwrap();
        let got = without_wall_time(&tracksim::run::run(&world).unwrap().report.summary()) + "\n";
        let path = dir.join(format!("{fixture}.txt"));
        if bless() {
            std::fs::create_dir_all(&dir).unwrap();
            std::fs::write(&path, &got).unwrap();
            continue;
        }
        let expected = std::fs::read_to_string(&path).unwrap();
        if got != expected {
            differ.push(format!("{fixture}:\n{got}\nexpected:\n{expected}"));
        }
    }
    assert!(differ.is_empty(), "{}", differ.join("\n\n"));
}

/// The figures pinned: (name, tracksim's arguments before `--out`/`--plots` DIR).
/// Runs are recorded and replayed with `--plots`; sweeps write max_error.svg.
const FIGURES: [(&str, &[&str]); 5] = [
    ("run-lab-physics", &["run", "lab", "--plant", "physics"]),
    (
        "run-circle-pure_pursuit",
        &[
            "run",
            "circle",
            "--tracker",
            "pure_pursuit",
            "--plant",
            "kinematic",
        ],
    ),
    (
        "run-positioning-identified",
        &["run", "positioning", "--plant", "identified"],
    ),
    (
        // Lost runs at 1.5 m/s, a band over two seeds, Table 1 and Table 2.
        "sweep-lossy",
        &[
            "sweep",
            "circle",
            "--plant",
            "kinematic,physics",
            "--vref",
            "0.1,0.8,1.5",
            "--seeds",
            "2",
        ],
    ),
    (
        // A panel per plant and tracker, a log axis.
        "sweep-trackers-log",
        &[
            "sweep",
            "circle",
            "--plant",
            "kinematic,identified",
            "--tracker",
            "scaglia2010,kanayama1990",
            "--vref",
            "0.2,0.7",
            "--log-y",
        ],
    ),
];

/// Every SVG `args` writes, by file name: (name, bytes).
fn svgs_of(name: &str, args: &[&str]) -> Vec<(String, Vec<u8>)> {
    let dir = common::scratch("golden_outputs", name);
    let figures = if args[0] == "run" {
        let log = dir.join("run.mcap");
        let o = tracksim(&[args, &["--out", log.to_str().unwrap()]].concat());
        assert!(o.status.code().is_some_and(|c| c <= 1), "{o:?}");
        let plots = dir.join("plots");
        let o = tracksim(&[
            "replay",
            log.to_str().unwrap(),
            "--plots",
            plots.to_str().unwrap(),
        ]);
        assert_exit(&o, 0);
        plots
    } else {
        let out = dir.join("sweep");
        assert_exit(
            &tracksim(&[args, &["--out", out.to_str().unwrap()]].concat()),
            0,
        );
        out
    };
    let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(&figures)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "svg"))
        .map(|p| {
            let file = p.file_name().unwrap().to_string_lossy().into_owned();
            (file, std::fs::read(&p).unwrap())
        })
        .collect();
    files.sort();
    files
}

#[test]
fn figures_are_the_bytes_recorded() {
    let path = fixtures().join("figures.txt");
    let mut lines = Vec::new();
    for (name, args) in FIGURES {
        for (file, bytes) in svgs_of(name, args) {
            lines.push(format!(
                "{name}/{file} {} {:08x}",
                bytes.len(),
                crc32fast::hash(&bytes)
            ));
        }
    }
    let got = lines.join("\n") + "\n";
    if bless() {
        std::fs::create_dir_all(fixtures()).unwrap();
        std::fs::write(&path, &got).unwrap();
        return;
    }
    let expected = std::fs::read_to_string(&path).unwrap();
    assert_eq!(got, expected, "figure, length in bytes, CRC-32");
}
