//! `tracksim check`: the suite of worlds × seeds × plants × trackers, its table, its JUnit
//! report (read back with junit-parser, a parser of its own of the JUnit schema), and its
//! exit codes.

mod common;

use common::{assert_exit, scratch, tracksim};
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn junit(path: &Path) -> junit_parser::TestSuites {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    junit_parser::from_reader(file).unwrap()
}

fn stdout(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The issue's own case: the shipped worlds on seeds 0 and 1. closed_room fails (its goal
/// is outside its walls), so the suite exits 1, and the JUnit report says why, with one
/// test case per world × seed.
#[test]
fn the_shipped_worlds_fail_on_closed_room_with_its_reason_in_junit() {
    let dir = scratch("check", "worlds");
    let xml = dir.join("r.xml");
    let worlds = root().join("worlds");
    let o = tracksim(&[
        "check",
        worlds.to_str().unwrap(),
        "--seeds",
        "0,1",
        "--junit",
        xml.to_str().unwrap(),
    ]);
    assert_exit(&o, 1);
    let table = stdout(&o);
    let files: Vec<String> = std::fs::read_dir(&worlds)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    assert!(files.len() >= 6, "{files:?}");

    let report = junit(&xml);
    let cases: Vec<(&str, &junit_parser::TestCase)> = report
        .suites
        .iter()
        .flat_map(|s| s.cases.iter().map(move |c| (s.name.as_str(), c)))
        .collect();
    assert_eq!(
        cases.len(),
        files.len() * 2,
        "one test case per world × seed"
    );
    assert_eq!(report.tests as usize, cases.len());
    for world in &files {
        for seed in [0, 1] {
            // junit-parser names a case by its class and its name.
            let name = format!("tracksim.{world}::seed {seed} plant physics tracker scaglia2010");
            let hits = cases
                .iter()
                .filter(|(suite, c)| suite == world && c.name == name)
                .count();
            assert_eq!(hits, 1, "{world} {name}");
        }
    }
    for (suite, case) in &cases {
        assert_eq!(
            case.classname.as_deref(),
            Some(format!("tracksim.{suite}").as_str())
        );
        if *suite == "closed_room" {
            assert!(case.status.is_failure(), "{case:?}");
            let failure = case.status.failure_as_ref();
            assert!(
                failure.message.contains("goal (5.000, 0.000) not reached"),
                "{}",
                failure.message
            );
            assert!(
                failure.text.contains("goal_tolerance_m="),
                "{}",
                failure.text
            );
        } else {
            assert!(case.status.is_success(), "{suite}: {case:?}");
        }
        let out = case.system_out.as_deref().unwrap_or_default();
        assert!(out.contains(&format!("{suite}.toml")), "{out}");
    }
    assert_eq!(report.failures, 2);
    // The table: a row per run, closed_room's with its reason, then the counts.
    assert!(
        table.contains("| closed_room | 0 | physics | scaglia2010 | FAIL |")
            && table.contains("not reached"),
        "{table}"
    );
    assert!(
        table.contains(&format!(
            "{} runs: {} passed, 2 failed",
            cases.len(),
            cases.len() - 2
        )),
        "{table}"
    );
}

/// A world's `[check]` table is its suite; flags replace it; the runs come back in the
/// suite's order whatever the parallelism; a recorded run's log is in its system-out.
#[test]
fn a_suite_lives_in_the_world_file_and_flags_replace_it() {
    let dir = scratch("check", "suite");
    let text = std::fs::read_to_string(root().join("worlds/line.toml")).unwrap();
    let world = dir.join("short.toml");
    std::fs::write(
        &world,
        format!("{text}\n[check]\nseeds = [3, 4]\nplants = [\"kinematic\", \"identified\"]\n"),
    )
    .unwrap();
    let w = world.to_str().unwrap();
    let logs = dir.join("logs");
    let xml = dir.join("s.xml");
    let o = tracksim(&[
        "check",
        w,
        "--jobs",
        "1",
        "--logs",
        logs.to_str().unwrap(),
        "--junit",
        xml.to_str().unwrap(),
    ]);
    assert_exit(&o, 0);
    let rows: Vec<String> = stdout(&o)
        .lines()
        .filter(|l| l.starts_with("| short |"))
        .map(|l| l.split(" | judged").next().unwrap().to_string())
        .collect();
    let expected: Vec<&str> = vec![
        "| short | 3 | kinematic |",
        "| short | 3 | identified |",
        "| short | 4 | kinematic |",
        "| short | 4 | identified |",
    ];
    assert_eq!(rows.len(), 4, "{rows:?}");
    for (row, start) in rows.iter().zip(&expected) {
        assert!(row.starts_with(start), "{row} ≠ {start}…");
    }
    for case in junit(&xml).suites.iter().flat_map(|s| &s.cases) {
        let out = case.system_out.as_deref().unwrap();
        let log = out.lines().find_map(|l| l.strip_prefix("log: ")).unwrap();
        assert!(Path::new(log).is_file(), "{log}");
        assert!(log.ends_with(".mcap") && log.contains("short-s"), "{log}");
    }
    assert_eq!(std::fs::read_dir(&logs).unwrap().count(), 4);

    // The same suite in parallel: the same rows, in the same order.
    let parallel = tracksim(&["check", w, "--jobs", "3"]);
    let table = |o: &std::process::Output| -> Vec<String> {
        stdout(o)
            .lines()
            .filter(|l| l.starts_with("| short |"))
            .map(String::from)
            .collect()
    };
    let one = tracksim(&["check", w, "--jobs", "1"]);
    assert_eq!(table(&parallel), table(&one));

    // Flags replace the file's lists.
    let o = tracksim(&[
        "check",
        w,
        "--seeds",
        "0..3",
        "--plant",
        "kinematic",
        "--json",
    ]);
    assert_exit(&o, 0);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let seeds: Vec<u64> = v["runs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["seed"].as_u64().unwrap())
        .collect();
    assert_eq!(seeds, vec![0, 1, 2]);
    assert_eq!(v["status"], "pass");
    assert_eq!(v["runs"][0]["report"]["status"], "pass");
}

/// With `--fail-fast` no run starts after a failure: on one thread, the runs after
/// closed_room's first are skipped, and JUnit says so.
#[test]
fn fail_fast_skips_the_runs_after_a_failure() {
    let dir = scratch("check", "fast");
    let xml = dir.join("f.xml");
    let o = tracksim(&[
        "check",
        "closed_room",
        "line",
        "--seeds",
        "0,1",
        "--jobs",
        "1",
        "--fail-fast",
        "--junit",
        xml.to_str().unwrap(),
    ]);
    assert_exit(&o, 1);
    let cases: Vec<junit_parser::TestCase> = junit(&xml)
        .suites
        .into_iter()
        .flat_map(|s| s.cases)
        .collect();
    assert_eq!(cases.len(), 4);
    assert!(cases[0].status.is_failure());
    assert!(
        cases[1..].iter().all(|c| c.status.is_skipped()),
        "{cases:?}"
    );
    assert!(stdout(&o).contains("4 runs: 0 passed, 1 failed, 0 errors, 3 skipped"));
}

/// Bad input is exit 2 with one message, before any run: an unknown world, a bad seed
/// list, a folder without worlds, an unknown plant, a broken world file.
#[test]
fn bad_suites_are_refused_before_any_run() {
    let dir = scratch("check", "bad");
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let broken = dir.join("broken.toml");
    std::fs::write(&broken, "duration = \"long\"\n").unwrap();
    let xml = dir.join("never.xml");
    for (args, says) in [
        (vec!["nowhere_world"], "nowhere_world"),
        (vec!["line", "--seeds", "5..2"], "--seeds"),
        (vec!["line", "--seeds", "a"], "--seeds"),
        (vec![empty.to_str().unwrap()], "no world file"),
        (vec!["line", "--plant", "hovercraft"], "hovercraft"),
        (vec![broken.to_str().unwrap()], "broken.toml:1"),
        (vec!["line", "line"], "twice"),
        (vec!["line", "--seeds", "1,1"], "seed 1 is listed twice"),
        (
            vec!["line", "--plant", "physics,physics"],
            "plant physics is listed twice",
        ),
    ] {
        let mut all = vec!["check"];
        all.extend(&args);
        all.extend(["--junit", xml.to_str().unwrap()]);
        let o = tracksim(&all);
        assert_exit(&o, 2);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(says), "{args:?}: {err}");
        assert!(!xml.exists(), "{args:?} wrote the report");
    }
}

/// With no path, `check` runs the `worlds/` folder of the directory it is run in.
#[test]
fn the_default_suite_is_the_worlds_folder() {
    let dir = scratch("check", "default");
    std::fs::create_dir_all(dir.join("worlds")).unwrap();
    std::fs::copy(
        root().join("worlds/line.toml"),
        dir.join("worlds/only.toml"),
    )
    .unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_tracksim"))
        .arg("check")
        .current_dir(&dir)
        .output()
        .unwrap();
    assert_exit(&o, 0);
    let out = stdout(&o);
    assert!(
        out.contains("| only | 0 | physics |") && out.contains("1 runs: 1 passed"),
        "{out}"
    );
}

/// The verdict stands when nobody reads the table (`check | true` under pipefail), and a
/// log that cannot be written is an I/O error (74), with --fail-fast too, not a failure.
#[test]
fn a_closed_stdout_or_an_unwritable_log_keeps_the_right_exit_code() {
    let bin = env!("CARGO_BIN_EXE_tracksim");
    let o = Command::new("bash")
        .args([
            "-c",
            &format!("set -o pipefail; '{bin}' check closed_room line --seeds 0..3 | true"),
        ])
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );

    let dir = scratch("check", "io");
    let logs = dir.join("logs");
    // A folder where the first run's log would go.
    std::fs::create_dir_all(logs.join("line-s0-physics-scaglia2010.mcap")).unwrap();
    for extra in [&[][..], &["--fail-fast"][..]] {
        let mut args = vec![
            "check",
            "line",
            "--seeds",
            "0,1",
            "--jobs",
            "1",
            "--logs",
            logs.to_str().unwrap(),
        ];
        args.extend(extra);
        let o = tracksim(&args);
        assert_exit(&o, 74);
        assert!(stdout(&o).contains("1 errors"), "{}", stdout(&o));
        let _ = std::fs::remove_file(logs.join("line-s1-physics-scaglia2010.mcap"));
    }
}

/// What strict JUnit readers require (Jenkins xunit's junit-10.xsd; Ant's JUnit.xsd but for
/// what would cost information), checked on the text: `.ci/junit` validates it with
/// xmllint against the published schemas.
#[test]
fn the_junit_report_has_what_strict_schemas_require() {
    let dir = scratch("check", "strict");
    let xml_path = dir.join("r.xml");
    let o = tracksim(&[
        "check",
        "closed_room",
        "line",
        "--seeds",
        "0",
        "--junit",
        xml_path.to_str().unwrap(),
    ]);
    assert_exit(&o, 1);
    let xml = std::fs::read_to_string(&xml_path).unwrap();
    let tag = |at: usize| &xml[at..at + xml[at..].find('>').unwrap()];
    let top = tag(xml.find("<testsuites").unwrap());
    // junit-10.xsd allows no `skipped` on <testsuites>; the suites keep theirs.
    assert!(!top.contains("skipped="), "{top}");
    assert!(
        top.contains("tests=\"2\"") && top.contains("failures=\"1\""),
        "{top}"
    );
    let suites: Vec<usize> = xml.match_indices("<testsuite ").map(|(i, _)| i).collect();
    assert_eq!(suites.len(), 2);
    for (k, &at) in suites.iter().enumerate() {
        let suite = tag(at);
        for attr in [
            "name=",
            "tests=",
            "failures=",
            "errors=",
            "skipped=",
            "time=",
            "hostname=",
            "package=\"tracksim\"",
        ] {
            assert!(suite.contains(attr), "{attr} missing: {suite}");
        }
        assert!(suite.contains(&format!("id=\"{k}\"")), "{suite}");
        // Ant's pattern: YYYY-MM-DDTHH:MM:SS, no zone.
        let stamp = suite
            .split("timestamp=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap();
        assert_eq!(stamp.len(), 19, "{stamp}");
        assert!(
            stamp.as_bytes()[10] == b'T' && !stamp.contains('Z'),
            "{stamp}"
        );
        // <properties> first, then the cases, then the suite's own output.
        let body = &xml[at..xml[at..].find("</testsuite>").unwrap() + at];
        let (p, c) = (
            body.find("<properties>").unwrap(),
            body.find("<testcase").unwrap(),
        );
        assert!(p < c, "{body}");
        assert!(body.rfind("<system-err").unwrap() > body.rfind("</testcase>").unwrap());
    }
    // junit-parser still reads it, every case with its time.
    let report = junit(&xml_path);
    assert_eq!(report.tests, 2);
    std::fs::remove_dir_all(&dir).unwrap();
}
