//! Sweeps: the same table sharded or not, resumed, and with broken points.

mod common;

use common::{assert_exit, tracksim};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn scratch(name: &str) -> PathBuf {
    common::scratch("sweep", name)
}

const GRID: &[&str] = &[
    "--vref",
    "0.2,0.5",
    "--to",
    "0.1,0.05",
    "--plant",
    "kinematic,physics",
];

/// `tracksim sweep WORLD --out OUT ARGS...`.
fn sweep_args<'a>(world: &'a str, out: &'a Path, args: &[&'a str]) -> Vec<&'a str> {
    let mut all = vec!["sweep", world, "--out", out.to_str().unwrap()];
    all.extend_from_slice(args);
    all
}

fn sweep_of(world: &str, out: &Path, args: &[&str]) -> Output {
    tracksim(&sweep_args(world, out, args))
}

/// The circle over `GRID`, two jobs, and `extra`.
fn sweep(out: &Path, extra: &[&str]) -> Output {
    sweep_of("circle", out, &[&["--jobs", "2"], GRID, extra].concat())
}

#[test]
fn three_shards_merged_equal_the_unsharded_sweep() {
    let whole = scratch("whole");
    // Three seeds: the kinematic cells share one run between them, in the whole sweep
    // and across the shards alike.
    assert_eq!(sweep(&whole, &["--seeds", "3"]).status.code(), Some(0));
    let shards: Vec<PathBuf> = (0..3).map(|i| scratch(&format!("shard{i}"))).collect();
    // Three processes at once, as a job array would run them.
    let children: Vec<_> = shards
        .iter()
        .enumerate()
        .map(|(i, dir)| {
            let shard = format!("{i}/3");
            let args = sweep_args(
                "circle",
                dir,
                &[&["--shard", &shard, "--seeds", "3"], GRID].concat(),
            );
            Command::new(env!("CARGO_BIN_EXE_tracksim"))
                .args(&args)
                .output_async()
        })
        .collect();
    for c in children {
        assert_eq!(c.join().unwrap().status.code(), Some(0));
    }
    let merged = scratch("merged");
    let mut args = vec!["sweep", "merge"];
    let names: Vec<String> = shards.iter().map(|d| d.display().to_string()).collect();
    args.extend(names.iter().map(String::as_str));
    args.extend(["--out", merged.to_str().unwrap()]);
    assert_eq!(tracksim(&args).status.code(), Some(0));
    let a = std::fs::read_to_string(whole.join("table.csv")).unwrap();
    let b = std::fs::read_to_string(merged.join("table.csv")).unwrap();
    assert_eq!(a, b);
    assert_eq!(a.lines().count(), 1 + 8);
    // The figure: a panel per plant, our two To series and the paper's table on each,
    // the same drawn from the shards as from the whole.
    let svg = std::fs::read_to_string(merged.join("max_error.svg")).unwrap();
    for part in [
        "physics plant",
        "kinematic plant",
        "tracksim, To = 0.1 s",
        "tracksim, To = 0.05 s",
        "tracksim between samples, To = 0.1 s",
        "paper, Table 1",
        "paper, Table 2",
    ] {
        assert!(svg.contains(part), "{part}");
    }
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let series = doc
        .descendants()
        .filter(|n| n.tag_name().name() == "polyline")
        .count();
    assert!(series >= 4, "{series} series");
    assert_eq!(
        svg,
        std::fs::read_to_string(whole.join("max_error.svg")).unwrap()
    );
}

/// `Command::output` on a thread, so several processes run at once.
trait OutputAsync {
    fn output_async(&mut self) -> std::thread::JoinHandle<Output>;
}
impl OutputAsync for Command {
    fn output_async(&mut self) -> std::thread::JoinHandle<Output> {
        let child = self
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        std::thread::spawn(move || child.wait_with_output().unwrap())
    }
}

#[test]
fn a_resumed_sweep_skips_what_is_done() {
    let dir = scratch("resume");
    let first = sweep(&dir, &[]);
    assert!(String::from_utf8_lossy(&first.stderr).contains("8 done, 0 failed, 0 already done"));
    let second = sweep(&dir, &[]);
    let err = String::from_utf8_lossy(&second.stderr);
    assert!(err.contains("0 done, 0 failed, 8 already done"), "{err}");
    assert_eq!(first.stdout, second.stdout, "the same table");
}

#[test]
fn a_point_is_named_by_the_resolved_world_not_its_text() {
    // The circle with one of its defaults written out is the same world: its points are
    // already done. With another value it is not.
    let dir = scratch("resolved");
    assert_exit(&sweep(&dir, &[]), 0);
    let text = std::fs::read_to_string("worlds/circle.toml").unwrap();
    let world = |friction: &str| {
        // Named circle too: the world's name is its file's stem.
        let sub = dir.join(format!("friction-{friction}"));
        std::fs::create_dir_all(&sub).unwrap();
        let path = sub.join("circle.toml");
        std::fs::write(
            &path,
            format!("{text}\n[dynamics]\ncoulomb_friction_nm = {friction}\n"),
        )
        .unwrap();
        path
    };
    let run = |path: &Path| {
        let o = sweep_of(path.to_str().unwrap(), &dir, GRID);
        assert_exit(&o, 0);
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let default = tracksim::robot::DynamicsSpec::pioneer_2dx()
        .coulomb_friction_nm
        .to_string();
    let same = run(&world(&default));
    assert!(same.contains("0 done, 0 failed, 8 already done"), "{same}");
    let other = run(&world("0.2"));
    assert!(
        other.contains("8 done, 0 failed, 0 already done"),
        "{other}"
    );
}

#[test]
fn a_sweep_tabulates_only_its_own_points() {
    // Into a directory that holds an earlier sweep of the same grid with another setting:
    // the table is that of a fresh directory, the earlier results left on disk.
    let fresh = scratch("own_fresh");
    let shared = scratch("own_shared");
    let earlier = sweep(&shared, &["--set", "dynamics.coulomb_friction_nm=0.2"]);
    assert_exit(&earlier, 0);
    let before = std::fs::read_dir(shared.join("points")).unwrap().count();
    let a = sweep(&fresh, &[]);
    let b = sweep(&shared, &[]);
    assert_exit(&b, 0);
    assert_eq!(a.stdout, b.stdout, "the same table");
    assert_ne!(earlier.stdout, a.stdout, "the setting changes the table");
    let after = std::fs::read_dir(shared.join("points")).unwrap().count();
    assert_eq!(after, 2 * before, "both sweeps' results kept");
}

#[test]
fn a_bad_point_is_refused_before_any_runs() {
    let dir = scratch("bad_point");
    // 0.0015 s is not a whole number of 1 ms ticks: bad input, found before anything runs.
    let args = [
        "--vref",
        "0.2,0.5",
        "--to",
        "0.1,0.0015",
        "--plant",
        "kinematic",
    ];
    let o = sweep_of("circle", &dir, &args);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("sweep point ") && err.contains("whole number of physics ticks"));
    assert!(!dir.join("points").exists(), "no point ran");
    for bad in [
        &["--set", "dynamics.mu=-1"][..],
        &["--seeds", "0"][..],
        &["--to", "0"][..],
    ] {
        let o = sweep_of("circle", &dir, &[&["--plant", "physics"][..], bad].concat());
        assert_eq!(o.status.code(), Some(2), "{bad:?}");
    }
    let o = tracksim(&["sweep", "merge", "/nonexistent/sweep"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn a_point_that_cannot_be_recorded_is_failed_and_the_others_finish() {
    let dir = scratch("broken");
    let args = ["--vref", "0.2,0.5", "--to", "0.1", "--plant", "kinematic"];
    // The points' ids, from a first sweep; then one point's log path taken by a folder.
    let first = scratch("broken_ids");
    assert_eq!(sweep_of("circle", &first, &args).status.code(), Some(0));
    let mut ids: Vec<String> = std::fs::read_dir(first.join("points"))
        .unwrap()
        .map(|e| {
            e.unwrap()
                .path()
                .file_stem()
                .unwrap()
                .to_string_lossy()
                .into()
        })
        .collect();
    ids.sort();
    std::fs::create_dir_all(dir.join("logs").join(format!("{}.mcap", ids[0]))).unwrap();
    let o = sweep_of("circle", &dir, &[&args[..], &["--logs"]].concat());
    // Not a criterion failing, nor bad input: the system could not write a log.
    assert_eq!(o.status.code(), Some(74));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("1 done, 1 failed"), "{err}");
    let table = std::fs::read_to_string(dir.join("table.csv")).unwrap();
    assert!(table.lines().count() >= 3, "{table}");
}

#[test]
fn a_sweep_point_is_the_same_number_as_a_run() {
    let dir = scratch("same");
    let o = sweep_of(
        "circle",
        &dir,
        &[
            "--vref", "0.5", "--to", "0.1", "--plant", "physics", "--json",
        ],
    );
    assert_eq!(o.status.code(), Some(0));
    let rows: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let run = tracksim(&[
        "run", "circle", "--plant", "physics", "--vref", "0.5", "--to", "0.1", "--json", "--no-log",
    ]);
    let report: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    let (a, b) = (
        rows[0]["mean_mm"].as_f64().unwrap(),
        report["max_error_m"].as_f64().unwrap() * 1e3,
    );
    assert_eq!(a, b);
    // Table 1 at 0.5 m/s is 33 mm.
    assert_eq!(rows[0]["paper_mm"].as_f64(), Some(33.0));
}

#[test]
fn the_budget_tells_which_effect_makes_the_error() {
    let dir = scratch("budget");
    let o = sweep_of(
        "circle",
        &dir,
        &[
            "--budget", "--vref", "0.8", "--to", "0.1", "--plant", "physics",
        ],
    );
    assert_exit(&o, 0);
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    assert_eq!(
        text,
        std::fs::read_to_string(dir.join("budget.md")).unwrap()
    );
    // "| variant | odom / truth |": column 0 by odometry, 1 by truth, mm.
    let cell = |variant: &str, column: usize| -> f64 {
        let line = text
            .lines()
            .find(|l| l.starts_with(&format!("| {variant} |")))
            .unwrap();
        line.split('|')
            .nth(2)
            .unwrap()
            .split('/')
            .nth(column)
            .unwrap()
            .trim()
            .parse()
            .unwrap()
    };
    // The dynamics' switches and the link.
    let effects = tracksim::robot::DynamicsSpec::pioneer_2dx()
        .switches()
        .len()
        + 1;
    assert_eq!(text.lines().count(), 2 + 1 + 2 * effects + 1);
    // Every effect off is the unicycle.
    assert!(cell("all off", 1) < 1e-3);
    // The error the tracker sees is the servo's: with exact velocity tracking (pid off)
    // it all but vanishes, and without the back-EMF it loses most of its size.
    assert!(cell("pid off", 0) < 0.05 * cell("all on", 0), "{text}");
    assert!(cell("back_emf off", 0) < 0.4 * cell("all on", 0), "{text}");
    // The true error adds slip's (odometry drift): without slip it falls by a quarter.
    assert!(cell("slip off", 1) < 0.75 * cell("all on", 1), "{text}");
}

#[test]
fn a_sweep_with_many_settings_still_writes_its_points() {
    // Every switch off: spelled out, the point id would pass a file name's 255 bytes.
    let out = scratch("many_sets");
    let sets: Vec<String> = tracksim::robot::DynamicsSpec::pioneer_2dx()
        .switches()
        .iter()
        .flat_map(|(s, _)| ["--set".to_string(), format!("dynamics.{s}=false")])
        .collect();
    let sets: Vec<&str> = sets.iter().map(String::as_str).collect();
    assert_exit(&sweep(&out, &sets), 0);
    let results = std::fs::read_dir(out.join("points")).unwrap().count();
    assert_eq!(results, 8, "one result per point in {}", out.display());
}

#[test]
fn a_grid_too_large_to_hold_is_bad_input() {
    let dir = scratch("too_large");
    let o = sweep_of("circle", &dir, &["--seeds", "100000000000"]);
    assert_exit(&o, 2);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("points") && err.contains("at most"), "{err}");
    assert!(!dir.join("points").exists(), "nothing run");
}

#[test]
fn trackers_are_an_axis_of_the_grid_each_row_the_number_of_its_run() {
    let dir = scratch("trackers");
    let o = sweep_of(
        "circle",
        &dir,
        &[
            "--vref",
            "0.4",
            "--to",
            "0.1",
            "--plant",
            "physics",
            "--tracker",
            "scaglia2010,kanayama1990,pointahead,pure_pursuit",
            "--json",
        ],
    );
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let rows: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let rows = rows.as_array().unwrap();
    let names: Vec<&str> = rows
        .iter()
        .map(|r| r["tracker"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        ["scaglia2010", "kanayama1990", "pointahead", "pure_pursuit"]
    );
    for row in rows {
        let tracker = row["tracker"].as_str().unwrap();
        let run = tracksim(&[
            "run",
            "circle",
            "--plant",
            "physics",
            "--vref",
            "0.4",
            "--to",
            "0.1",
            "--tracker",
            tracker,
            "--json",
            "--no-log",
        ]);
        let report: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
        assert_eq!(
            row["mean_mm"].as_f64().unwrap(),
            report["max_error_m"].as_f64().unwrap() * 1e3,
            "{tracker}"
        );
    }
    // One panel per tracker in the figure, named.
    let svg = std::fs::read_to_string(dir.join("max_error.svg")).unwrap();
    for name in names {
        assert!(svg.contains(&format!("physics plant, {name}")), "{name}");
    }
    let csv = std::fs::read_to_string(dir.join("table.csv")).unwrap();
    assert!(csv.starts_with("tracker,plant,"), "{csv}");
}

/// A point file with its wall time taken out: the only figure that may differ.
fn without_wall_time(path: &Path) -> serde_json::Value {
    let mut point: serde_json::Value =
        serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap();
    if let Some(report) = point.get_mut("report").and_then(|r| r.as_object_mut()) {
        report.remove("wall_time_s");
    }
    point
}

#[test]
fn one_job_and_two_give_the_same_tables_and_points() {
    let (one, two) = (scratch("jobs1"), scratch("jobs2"));
    let args = [
        &["--tracker", "scaglia2010,pure_pursuit", "--seeds", "2"],
        GRID,
    ]
    .concat();
    assert_exit(
        &sweep_of("lab", &one, &[&["--jobs", "1"], &args[..]].concat()),
        0,
    );
    assert_exit(
        &sweep_of("lab", &two, &[&["--jobs", "2"], &args[..]].concat()),
        0,
    );
    for table in ["table.csv", "table.md"] {
        assert_eq!(
            std::fs::read(one.join(table)).unwrap(),
            std::fs::read(two.join(table)).unwrap(),
            "{table}"
        );
    }
    let mut names: Vec<_> = std::fs::read_dir(one.join("points"))
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    names.sort();
    assert_eq!(
        names.len(),
        2 * 2 * 2 * 2 * 2,
        "trackers × plants × To × Vref × seeds"
    );
    for name in names {
        assert_eq!(
            without_wall_time(&one.join("points").join(&name)),
            without_wall_time(&two.join("points").join(&name)),
            "{name:?}"
        );
    }
}

/// Every sample of a run, exactly (Debug prints every f64 in full).
fn fingerprint(world: &tracksim::world::World) -> String {
    let outcome = tracksim::run::run(world).unwrap();
    format!("{:?}\n{:?}", outcome.trace.samples, outcome.trace.counters)
}

#[test]
fn a_world_that_draws_no_random_number_runs_the_same_whatever_the_seed() {
    use tracksim::world::{self, Overrides, PlantName, TrackerName};
    let (mut seedless, mut seeded) = (0, 0);
    for name in ["circle", "lab", "corridor", "positioning", "waypoints"] {
        let base = world::load(name).unwrap();
        for plant in [
            PlantName::KINEMATIC,
            PlantName::PHYSICS,
            PlantName::IDENTIFIED,
        ] {
            for tracker in [TrackerName::SCAGLIA2010, TrackerName::PURE_PURSUIT] {
                let at = |seed| {
                    base.clone()
                        .with_overrides(&Overrides {
                            plant: Some(plant.clone()),
                            tracker: Some(tracker.clone()),
                            seed: Some(seed),
                            ..Overrides::default()
                        })
                        .unwrap()
                };
                if at(0).draws_from_seed() {
                    seeded += 1;
                    continue;
                }
                seedless += 1;
                let first = fingerprint(&at(0));
                for seed in [1, 99] {
                    assert!(
                        fingerprint(&at(seed)) == first,
                        "{name} {plant} {tracker}: seed {seed} ran differently"
                    );
                }
            }
        }
    }
    // Both kinds are there: the kinematic plant with no laser draws nothing; the link's
    // jitter and the lab's laser noise draw.
    assert!(
        seedless >= 4 && seeded >= 10,
        "{seedless} seedless, {seeded} seeded"
    );
    let lab = world::load("lab").unwrap();
    assert!(lab.draws_from_seed(), "the lab's laser has range noise");
}

#[test]
fn a_sweep_runs_a_seedless_cell_once_and_gives_every_seed_its_report() {
    let (one, two) = (scratch("shared1"), scratch("shared2"));
    let args = [
        "--vref",
        "0.3",
        "--to",
        "0.1",
        "--plant",
        "kinematic,physics",
        "--seeds",
        "3",
    ];
    assert_exit(
        &sweep_of("circle", &one, &[&["--jobs", "1"], &args[..]].concat()),
        0,
    );
    assert_exit(
        &sweep_of("circle", &two, &[&["--jobs", "2"], &args[..]].concat()),
        0,
    );
    let table = std::fs::read_to_string(one.join("table.csv")).unwrap();
    assert_eq!(
        table,
        std::fs::read_to_string(two.join("table.csv")).unwrap()
    );
    let column = |row: &str, name: &str| {
        let header: Vec<&str> = table.lines().next().unwrap().split(',').collect();
        let at = header.iter().position(|h| *h == name).unwrap();
        row.split(',').nth(at).unwrap().to_string()
    };
    let rows: Vec<&str> = table.lines().skip(1).collect();
    let runs: Vec<(String, String)> = rows
        .iter()
        .map(|r| (column(r, "plant"), column(r, "runs")))
        .collect();
    assert_eq!(
        runs,
        [
            ("kinematic".into(), "1".into()),
            ("physics".into(), "3".into())
        ]
    );
    // Each shared point says so, and its report is the one a run of its own seed gives.
    let mut shared = 0;
    for entry in std::fs::read_dir(one.join("points")).unwrap() {
        let path = entry.unwrap().path();
        let point = without_wall_time(&path);
        assert_eq!(
            point,
            without_wall_time(&two.join("points").join(path.file_name().unwrap()))
        );
        if point["shared"] != true {
            assert_eq!(point["point"]["plant"], "physics");
            continue;
        }
        shared += 1;
        let seed = point["point"]["seed"].as_u64().unwrap().to_string();
        let run = tracksim(&[
            "run",
            "circle",
            "--plant",
            "kinematic",
            "--vref",
            "0.3",
            "--to",
            "0.1",
            "--seed",
            &seed,
            "--json",
            "--no-log",
        ]);
        let mut report: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
        report.as_object_mut().unwrap().remove("wall_time_s");
        assert_eq!(point["report"], report, "{}", path.display());
    }
    assert_eq!(shared, 3, "the kinematic cell's three seeds");
}
