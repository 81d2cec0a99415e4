//! `tracksim check`: a suite of runs for CI, every world × seed × plant × tracker, judged
//! by each world's criteria, with a table and a JUnit report.
//!
//! A suite is data: the worlds named on the command line (files, folders of `.toml`,
//! built-in names), each with the seeds, plants and trackers of its `[check]` table unless
//! a flag replaces them. The runs are independent and go in parallel; their results come
//! back in the suite's order, so the table and the JUnit file list them the same way on
//! every machine.

use crate::names::{PlantName, TrackerName};
use crate::report::{RunReport, Status};
use crate::world::{self, Overrides, World, WorldError};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// The most runs one suite may hold.
pub const MAX_RUNS: usize = 100_000;

/// What the command line fixes for every world; `None` leaves each world's `[check]`.
#[derive(Debug, Clone, Default)]
pub struct Axes {
    /// `--seeds`: the seeds of every world.
    pub seeds: Option<Vec<u64>>,
    /// `--plants`: the plants of every world.
    pub plants: Option<Vec<PlantName>>,
    /// `--trackers`: the trackers of every world.
    pub trackers: Option<Vec<TrackerName>>,
}

/// Why a suite cannot be built: bad input, each naming what.
#[derive(Debug, thiserror::Error)]
pub enum SuiteError {
    /// A world that does not load, or whose case's world is refused.
    #[error(transparent)]
    World(#[from] WorldError),
    /// A folder that cannot be listed.
    #[error("{path}: {source}")]
    Folder {
        /// The folder.
        path: PathBuf,
        /// What the OS said.
        source: std::io::Error,
    },
    /// A folder with no `.toml` world file in it.
    #[error("{0}: a folder with no world file (.toml) in it")]
    EmptyFolder(PathBuf),
    /// More runs than [`MAX_RUNS`] (how many).
    #[error("the suite holds {0} runs; at most {MAX_RUNS}")]
    TooLarge(usize),
    /// No runs at all.
    #[error("the suite is empty")]
    Empty,
    /// A seed, plant or tracker listed twice for one world.
    #[error("{world}: {what} {value} is listed twice (a case would run twice under one name)")]
    Repeated {
        /// The world's source (file or built-in name).
        world: String,
        /// What is listed twice: `seed`, `plant` or `tracker`.
        what: &'static str,
        /// The value listed twice.
        value: String,
    },
    /// Two worlds of the suite have one name.
    #[error("world `{name}` is in the suite twice ({first} and {second}): a run's name and log would be ambiguous")]
    Twice {
        /// The world's name.
        name: String,
        /// Where the first came from.
        first: String,
        /// Where the second came from.
        second: String,
    },
}

/// One run of the suite: its world with the seed, plant and tracker set.
#[derive(Debug, Clone)]
pub struct Case {
    /// Where the world came from: its file, or its built-in name.
    pub source: String,
    /// The world to run: the source's, with the case's seed, plant and tracker.
    pub world: World,
}

impl Case {
    /// `<world>-s<seed>-<plant>-<tracker>`: unique in a suite of distinct world names,
    /// and the name of its log.
    pub fn id(&self) -> String {
        format!(
            "{}-s{}-{}-{}",
            self.world.name, self.world.seed, self.world.plant, self.world.tracker
        )
    }
}

/// The world files a path stands for: itself, a folder's `.toml` files in name order, or
/// a built-in world.
fn world_sources(path: &str) -> Result<Vec<String>, SuiteError> {
    let p = Path::new(path);
    if !p.is_dir() {
        return Ok(vec![path.to_string()]);
    }
    let entries = std::fs::read_dir(p).map_err(|source| SuiteError::Folder {
        path: p.to_owned(),
        source,
    })?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|f| f.extension().is_some_and(|x| x == "toml") && f.is_file())
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(SuiteError::EmptyFolder(p.to_owned()));
    }
    Ok(files.iter().map(|f| f.display().to_string()).collect())
}

/// The flag's list, else the world's `[check]` list, else the world's own value.
fn or_own<T: Clone>(given: &Option<Vec<T>>, listed: &[T], own: T) -> Vec<T> {
    match given {
        Some(v) => v.clone(),
        None if listed.is_empty() => vec![own],
        None => listed.to_vec(),
    }
}

/// A seed, plant or tracker listed twice would run the same case twice, under one name.
fn once<T: PartialEq + std::fmt::Display>(
    source: &str,
    what: &'static str,
    list: &[T],
) -> Result<(), SuiteError> {
    match list
        .iter()
        .enumerate()
        .find(|(i, x)| list[..*i].contains(x))
    {
        Some((_, x)) => Err(SuiteError::Repeated {
            world: source.to_string(),
            what,
            value: x.to_string(),
        }),
        None => Ok(()),
    }
}

/// Every case of `paths`: world by world in the order given, then seed, plant, tracker.
/// Each world is loaded, and each case's world checked, before any run.
pub fn suite(
    paths: &[String],
    axes: &Axes,
    loader: &world::Loader,
) -> Result<Vec<Case>, SuiteError> {
    let mut cases = Vec::new();
    let mut seen: std::collections::BTreeMap<String, String> = Default::default();
    for path in paths {
        for source in world_sources(path)? {
            let world = loader.load(&source)?;
            if let Some(first) = seen.insert(world.name.clone(), source.clone()) {
                return Err(SuiteError::Twice {
                    name: world.name,
                    first,
                    second: source,
                });
            }
            let c = &world.file.check;
            let seeds = or_own(&axes.seeds, &c.seeds, world.seed);
            let plants = or_own(&axes.plants, &c.plants, world.plant.clone());
            let trackers = or_own(&axes.trackers, &c.trackers, world.tracker.clone());
            once(&source, "seed", &seeds)?;
            once(&source, "plant", &plants)?;
            once(&source, "tracker", &trackers)?;
            let n = cases.len() + seeds.len() * plants.len() * trackers.len();
            if n > MAX_RUNS {
                return Err(SuiteError::TooLarge(n));
            }
            for &seed in &seeds {
                for plant in &plants {
                    for tracker in &trackers {
                        let world = world.with_overrides(&Overrides {
                            seed: Some(seed),
                            plant: Some(plant.clone()),
                            tracker: Some(tracker.clone()),
                            ..Overrides::default()
                        })?;
                        cases.push(Case {
                            source: source.clone(),
                            world,
                        });
                    }
                }
            }
        }
    }
    if cases.is_empty() {
        return Err(SuiteError::Empty);
    }
    Ok(cases)
}

/// How one case ended.
#[derive(Debug, Clone)]
pub enum Outcome {
    /// It ran: its report (and its log's path, if recorded).
    Ran(Box<RunReport>),
    /// It could not be run (set up, or its log claimed or written): it is not judged.
    Error(String),
    /// Not run: `--fail-fast` after an earlier failure, or Ctrl-C.
    Skipped,
}

impl Outcome {
    /// Whether it ran and its report's status is pass.
    pub fn passed(&self) -> bool {
        matches!(self, Outcome::Ran(r) if r.status == Status::Pass)
    }

    /// Whether it ran and a criterion failed (not a controller's fault, not a Ctrl-C).
    pub fn failed(&self) -> bool {
        matches!(self, Outcome::Ran(r) if r.status == Status::Fail)
    }

    /// Whether its external controller faulted.
    pub fn controller_faulted(&self) -> bool {
        matches!(self, Outcome::Ran(r) if r.status == Status::Error)
    }
}

/// How the runs go: in parallel on `jobs` threads; recorded to `logs/<id>.mcap` if
/// `logs` is given; after a failure, the runs not yet started are skipped if `fail_fast`.
pub struct Options<'a> {
    /// Runs at once (threads); 0 counts as 1.
    pub jobs: usize,
    /// The folder to record each case's log in (`<id>.mcap`), if any.
    pub logs: Option<&'a Path>,
    /// `--fail-fast`: skip the runs not yet started after a case does not pass.
    pub fail_fast: bool,
    /// Set by Ctrl-C: the runs not yet started are skipped, those running end early.
    pub stop: Option<std::sync::Arc<AtomicBool>>,
}

/// Runs every case; outcomes in the cases' order. `done` hears of each as it ends.
pub fn run(
    cases: &[Case],
    options: &Options<'_>,
    done: &(dyn Fn(&Case, &Outcome) + Sync),
) -> std::io::Result<Vec<Outcome>> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(options.jobs.max(1))
        .build()
        .map_err(std::io::Error::other)?;
    let failed = AtomicBool::new(false);
    let stopped = || {
        (options.fail_fast && failed.load(Ordering::Relaxed))
            || options
                .stop
                .as_ref()
                .is_some_and(|s| s.load(Ordering::Relaxed))
    };
    Ok(pool.install(|| {
        cases
            .par_iter()
            .map(|case| {
                if stopped() {
                    return Outcome::Skipped;
                }
                let outcome = run_case(case, options);
                if !outcome.passed() {
                    failed.store(true, Ordering::Relaxed);
                }
                done(case, &outcome);
                outcome
            })
            .collect()
    }))
}

fn run_case(case: &Case, options: &Options<'_>) -> Outcome {
    let world = &case.world;
    let Some(dir) = options.logs else {
        let mut observer = StopFlag(options.stop.clone());
        let sim = crate::sim::SimOptions {
            stop: options.stop.clone(),
            ..Default::default()
        };
        return match crate::run::run_with_options(world, sim, &mut observer) {
            Ok(outcome) => Outcome::Ran(Box::new(outcome.report)),
            Err(e) => Outcome::Error(e.to_string()),
        };
    };
    let path = dir.join(format!("{}.mcap", case.id()));
    let recorded = crate::record::LogFile::claim(&path)
        .map_err(|e| e.to_string())
        .and_then(|log| {
            crate::run::run_recorded(world, log, options.stop.clone(), Default::default())
                .map_err(|e| format!("recording {}: {e}", path.display()))
        });
    match recorded {
        Ok(outcome) => Outcome::Ran(Box::new(outcome.report)),
        Err(e) => Outcome::Error(e),
    }
}

/// Stops an unrecorded run on Ctrl-C.
struct StopFlag(Option<std::sync::Arc<AtomicBool>>);

impl crate::sim::Observer for StopFlag {
    fn should_stop(&self) -> bool {
        self.0.as_ref().is_some_and(|s| s.load(Ordering::Relaxed))
    }
}

/// What a case's criteria judged, as `name=value` in the criterion's unit.
pub fn judged(report: &RunReport) -> String {
    report
        .criteria
        .iter()
        .map(|v| {
            let value = v.value.map_or_else(|| "—".into(), |x| short(v.name, x));
            format!("{}={value}", v.name)
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// A criterion's value for the table: lengths in mm, counts as integers.
fn short(name: &str, x: f64) -> String {
    match crate::report::criterion_unit(name) {
        Some("m") => format!("{:.1}mm", x * 1e3),
        Some("rad") => format!("{:.2}°", x.to_degrees()),
        Some(unit) => format!("{x:.2}{unit}"),
        None => format!("{x:.0}"),
    }
}

fn status(outcome: &Outcome) -> &'static str {
    match outcome {
        Outcome::Ran(r) => match r.status {
            Status::Pass => "PASS",
            Status::Fail => "FAIL",
            Status::Interrupted => "INTERRUPTED",
            Status::Damaged => "DAMAGED",
            Status::Error => "ERROR",
        },
        Outcome::Error(_) => "ERROR",
        Outcome::Skipped => "SKIPPED",
    }
}

fn reasons(outcome: &Outcome) -> String {
    match outcome {
        Outcome::Ran(r) => match &r.controller_fault {
            Some(fault) => fault.clone(),
            None => r.failure_reasons.join("; "),
        },
        Outcome::Error(e) => e.clone(),
        Outcome::Skipped => String::new(),
    }
}

/// The suite's table, Markdown: one row per case, then the counts.
pub fn table(cases: &[Case], outcomes: &[Outcome]) -> String {
    let mut s = String::from(
        "| world | seed | plant | tracker | status | judged | reasons |\n|---|---|---|---|---|---|---|\n",
    );
    for (case, outcome) in cases.iter().zip(outcomes) {
        let judged = match outcome {
            Outcome::Ran(r) => judged(r),
            _ => String::new(),
        };
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} |\n",
            case.world.name,
            case.world.seed,
            case.world.plant,
            case.world.tracker,
            status(outcome),
            judged,
            reasons(outcome).replace('|', "\\|")
        ));
    }
    let count = |name: &str| outcomes.iter().filter(|o| status(o) == name).count();
    s.push_str(&format!(
        "\n{} runs: {} passed, {} failed, {} errors, {} skipped\n",
        outcomes.len(),
        count("PASS"),
        count("FAIL") + count("INTERRUPTED"),
        count("ERROR"),
        count("SKIPPED")
    ));
    s
}

/// Where and when a suite ran, as JUnit's `testsuite` says it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SuiteRun {
    /// When it started: UTC, ISO 8601 to the second and without a zone, as Ant's JUnit
    /// schema has it (`2026-12-24T23:14:01`).
    pub timestamp: String,
    /// The machine it ran on.
    pub hostname: String,
}

impl SuiteRun {
    /// Now, on this machine: its hostname from the kernel (`/proc/sys/kernel/hostname`),
    /// else `$HOSTNAME`, else `localhost`.
    pub fn now() -> Self {
        let stamp = humantime::format_rfc3339_seconds(std::time::SystemTime::now()).to_string();
        let hostname = std::fs::read_to_string("/proc/sys/kernel/hostname")
            .ok()
            .or_else(|| std::env::var("HOSTNAME").ok())
            .map(|h| h.trim().to_string())
            .filter(|h| !h.is_empty())
            .unwrap_or_else(|| "localhost".to_string());
        Self {
            timestamp: stamp.trim_end_matches('Z').to_string(),
            hostname,
        }
    }
}

/// The suite as JUnit XML (quick-junit): one test suite per world, one test case per run,
/// a failed criterion's reasons as its failure message, the log's path in its system-out.
///
/// Valid against the Jenkins xunit plugin's `junit-10.xsd`, and against Ant's stricter
/// `JUnit.xsd` but for what would cost information: the counts on `testsuites` and each
/// case's own system-out. Each suite has what Ant requires (`timestamp`, `hostname`,
/// `id`, `package`, `time`, `properties` before the cases, its own system-out and -err).
pub fn junit(cases: &[Case], outcomes: &[Outcome], ran: &SuiteRun) -> String {
    use quick_junit::{NonSuccessKind, Property, Report, TestCase, TestCaseStatus, TestSuite};
    let mut report = Report::new("tracksim check");
    let mut suites: Vec<TestSuite> = Vec::new();
    for (case, outcome) in cases.iter().zip(outcomes) {
        let name = format!(
            "seed {} plant {} tracker {}",
            case.world.seed, case.world.plant, case.world.tracker
        );
        let status = match outcome {
            Outcome::Ran(r) if r.status == Status::Pass => TestCaseStatus::success(),
            Outcome::Ran(r) if r.status == Status::Error => {
                // The controller's fault: the case could not be judged, an <error>.
                let mut s = TestCaseStatus::non_success(NonSuccessKind::Error);
                s.set_message(r.controller_fault.clone().unwrap_or_default())
                    .set_type("controller");
                s
            }
            Outcome::Ran(r) => {
                let mut s = TestCaseStatus::non_success(NonSuccessKind::Failure);
                let why = reasons(outcome);
                s.set_message(if why.is_empty() {
                    "interrupted (Ctrl-C) before the run ended".to_string()
                } else {
                    why
                })
                .set_type(match r.status {
                    Status::Interrupted => "interrupted",
                    _ => "criteria",
                })
                .set_description(judged(r));
                s
            }
            Outcome::Error(e) => {
                let mut s = TestCaseStatus::non_success(NonSuccessKind::Error);
                s.set_message(e.clone()).set_type("io");
                s
            }
            Outcome::Skipped => TestCaseStatus::skipped(),
        };
        let mut test = TestCase::new(name, status);
        test.set_classname(format!("tracksim.{}", case.world.name));
        let mut out = format!("world: {}\n", case.source);
        let mut time = std::time::Duration::ZERO;
        if let Outcome::Ran(r) = outcome {
            time = std::time::Duration::from_secs_f64(r.wall_time_s.max(0.0));
            if let Some(log) = &r.log {
                out.push_str(&format!("log: {log}\n"));
            }
        }
        // A case that did not run took no time (Ant's schema requires one).
        test.set_time(time);
        test.set_system_out(out);
        if !matches!(suites.last(), Some(s) if s.name.as_str() == case.world.name) {
            let mut suite = TestSuite::new(case.world.name.clone());
            suite.add_property(Property::new("tracksim_version", env!("CARGO_PKG_VERSION")));
            suite.add_property(Property::new("world", case.source.as_str()));
            for (key, value) in [
                ("timestamp", ran.timestamp.clone()),
                ("hostname", ran.hostname.clone()),
                ("id", suites.len().to_string()),
                ("package", "tracksim".to_string()),
            ] {
                suite.extra.insert(key.into(), value.into());
            }
            suite.set_system_out("").set_system_err("");
            suites.push(suite);
        }
        let suite = suites.last_mut().expect("pushed above");
        let total = suite.time.unwrap_or_default() + time;
        suite.set_time(total).add_test_case(test);
    }
    report.add_test_suites(suites);
    let xml = report.to_string().expect("a report of strings serialises");
    without_skipped_on_testsuites(xml)
}

/// `xml` without the `skipped` count on its `<testsuites>` tag, which quick-junit always
/// writes and the Jenkins xunit schema does not allow (each suite keeps its own count).
fn without_skipped_on_testsuites(xml: String) -> String {
    let cut = || -> Option<(usize, usize)> {
        let start = xml.find("<testsuites ")?;
        let end = start + xml[start..].find('>')?;
        let attr = start + xml[start..end].find(" skipped=\"")?;
        let value = attr + " skipped=\"".len();
        Some((attr, value + xml[value..end].find('"')? + 1))
    };
    match cut() {
        Some((from, to)) => format!("{}{}", &xml[..from], &xml[to..]),
        None => xml,
    }
}

/// The suite's outcome as JSON: each case's id, status and report (or error).
pub fn json(cases: &[Case], outcomes: &[Outcome]) -> SuiteReport {
    let runs = cases
        .iter()
        .zip(outcomes)
        .map(|(case, outcome)| CaseReport {
            id: case.id(),
            world: case.world.name.clone(),
            source: case.source.clone(),
            seed: case.world.seed,
            plant: case.world.plant.to_string(),
            tracker: case.world.tracker.to_string(),
            status: status(outcome).to_lowercase(),
            report: match outcome {
                Outcome::Ran(r) => Some((**r).clone()),
                _ => None,
            },
            error: match outcome {
                Outcome::Error(e) => Some(e.clone()),
                _ => None,
            },
        })
        .collect();
    let passed = outcomes.iter().filter(|o| o.passed()).count();
    SuiteReport {
        runs,
        passed,
        total: outcomes.len(),
        status: if passed == outcomes.len() {
            "pass"
        } else {
            "fail"
        }
        .into(),
    }
}

/// `check --json`: the suite's result, one object (`tracksim schema check`).
#[derive(Debug, Clone, serde::Serialize, schemars::JsonSchema)]
pub struct SuiteReport {
    /// Each case of the suite, in order.
    pub runs: Vec<CaseReport>,
    /// Cases that passed.
    pub passed: usize,
    /// Cases in all.
    pub total: usize,
    /// `pass` when every case passed, else `fail`.
    #[schemars(extend("enum" = ["pass", "fail"]))]
    pub status: String,
}

/// One case of `check --json`: which world, seed, plant and tracker, and how it ended.
#[derive(Debug, Clone, serde::Serialize, schemars::JsonSchema)]
pub struct CaseReport {
    /// The case's id (`WORLD-sSEED-PLANT-TRACKER`), as the JUnit report names it.
    pub id: String,
    /// The world's name.
    pub world: String,
    /// Where the world came from: a file, or the built-in name.
    pub source: String,
    /// The seed it ran with.
    pub seed: u64,
    /// The plant (a registry name).
    pub plant: String,
    /// The tracker (a registry name, or a named controller).
    pub tracker: String,
    /// `pass`, `fail`, `interrupted`, `error` (the run could not be made, or its
    /// controller failed) or `skipped`.
    #[schemars(extend("enum" = ["pass", "fail", "interrupted", "error", "skipped"]))]
    pub status: String,
    /// The RunReport, when the case ran.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub report: Option<RunReport>,
    /// Why the case could not run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// `--seeds`: a comma list (`0,1,5`) or a half-open range `A..B` (`0..4` is 0, 1, 2, 3).
pub fn parse_seeds(text: &str) -> Result<Vec<u64>, String> {
    let number = |s: &str| {
        s.trim()
            .parse::<u64>()
            .map_err(|_| format!("--seeds: `{s}` is not a seed (a whole number ≥ 0)"))
    };
    let seeds: Vec<u64> = match text.split_once("..") {
        Some((a, b)) => {
            let (a, b) = (number(a)?, number(b)?);
            if b <= a {
                return Err(format!("--seeds: {a}..{b} is empty (A..B runs A to B − 1)"));
            }
            if b - a > MAX_RUNS as u64 {
                return Err(format!("--seeds: {a}..{b} is more than {MAX_RUNS} seeds"));
            }
            (a..b).collect()
        }
        None => text.split(',').map(number).collect::<Result<_, _>>()?,
    };
    Ok(seeds)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_are_a_list_or_a_half_open_range() {
        assert_eq!(parse_seeds("0,1,5").unwrap(), vec![0, 1, 5]);
        assert_eq!(parse_seeds("2..5").unwrap(), vec![2, 3, 4]);
        for bad in ["", "1,,2", "-1", "5..5", "3..1", "a..4", "0..1000000000"] {
            assert!(parse_seeds(bad).is_err(), "{bad}");
        }
    }
}
