//! Running a grid of points in parallel, one result file per point, and merging result
//! directories into the comparison tables.
//!
//! A point's result is `<out>/points/<id>.json`. Points already done are skipped, so a
//! sweep re-run into the same directory resumes; a point that fails to load or panics is
//! written as failed and the others go on. Shards are whole processes (Slurm job arrays,
//! Kubernetes Indexed Jobs): each runs the points whose id falls in its shard, and
//! `merge` joins their directories into the same table an unsharded sweep gives.

use super::aggregate::{self, OverSeeds};
use super::grid::GridPoint;
use super::paper;
use crate::world::{self, Overrides};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

pub use super::grid::Setting;

/// What a sweep runs: a world's text, where it came from, and the `--set` values.
#[derive(Debug, Clone)]
pub struct Study {
    /// The world's name (`circle`), as its points' worlds are named.
    pub world_name: String,
    /// The world file's TOML text (resolved, from [`Study::of`]).
    pub world_text: String,
    /// The `--set` values, applied to every point's world in order.
    pub sets: Vec<Setting>,
    /// The names the study's worlds may use.
    pub registry: std::sync::Arc<crate::registry::Registry>,
}

/// One point's result, as written to its file.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PointResult {
    /// The point run.
    pub point: GridPoint,
    /// "done", "failed" (it could not be run or recorded) or "error" (its external
    /// controller faulted: its report is kept, and a resumed sweep runs it again).
    pub status: String,
    /// The run's RunReport as JSON, if it was done.
    pub report: Option<serde_json::Value>,
    /// Why it failed, if it did.
    pub error: Option<String>,
    /// Whether its report is its cell's one run: where the world of a cell (tracker,
    /// plant, To, Vref) draws no random number (`World::draws_from_seed`), every seed
    /// gives the same run bit for bit, so a sweep runs it once and gives each seed its
    /// report, with that seed's `seed`.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub shared: bool,
}

impl Study {
    /// The study of `world` (resolved: every default filled in, a CSV reference's rows
    /// inline, so that each point's world needs no file) with `sets`.
    pub fn of(world: &world::World, sets: Vec<Setting>) -> Self {
        Self {
            world_name: world.name().to_string(),
            world_text: world.to_toml(),
            sets,
            registry: world.registry().clone(),
        }
    }

    /// The part of its points' ids that names what the study runs
    /// ([`super::grid::variant_id`]).
    pub fn variant_id(&self) -> String {
        super::grid::variant_id(&self.world_text, &self.sets)
    }

    /// The world of `point`: the study's text with its `--set` values, on the point's
    /// plant, Vref, To and seed.
    pub fn world(&self, point: &GridPoint) -> Result<world::World, String> {
        let mut table: toml::Table = toml::from_str(&self.world_text).map_err(|e| e.to_string())?;
        let drawn = point.posterior.iter().flat_map(|d| &d.sets);
        for (section, name, value) in self.sets.iter().chain(drawn) {
            let parsed: toml::Table = toml::from_str(&format!("v = {value}"))
                .map_err(|e| format!("--set {section}.{name}: {e}"))?;
            let entry = table
                .entry(section.clone())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            let toml::Value::Table(t) = entry else {
                return Err(format!(
                    "--set {section}.{name}: `{section}` is not a table"
                ));
            };
            t.insert(name.clone(), parsed["v"].clone());
        }
        let text = toml::to_string(&table).map_err(|e| e.to_string())?;
        // The study's text is a world already loaded, its controllers allowed then.
        world::Loader::new(self.registry.clone())
            .allow_controllers(true)
            .parse(&self.world_name, &format!("<sweep {}>", point.id), &text)
            .and_then(|w| {
                w.with_overrides(&Overrides {
                    vref: Some(point.vref),
                    to: Some(point.to),
                    plant: Some(point.plant.clone()),
                    seed: Some(point.seed),
                    pose_source: None,
                    tracker: Some(point.tracker.clone()),
                })
            })
            .map_err(|e| e.to_string())
    }

    /// Checks the world of every point (one per tracker, plant, To and Vref: the seed
    /// changes no check) before any runs. The first bad one, named by its point.
    pub fn check(&self, points: &[GridPoint]) -> Result<(), String> {
        let mut seen = std::collections::BTreeSet::new();
        for p in points {
            let key = (
                p.tracker.clone(),
                p.plant.clone(),
                p.to.to_bits(),
                p.vref.to_bits(),
            );
            if seen.insert(key) {
                self.world(p)
                    .map_err(|e| format!("sweep point {}: {e}", p.id))?;
            }
        }
        Ok(())
    }

    /// Runs `point`, in `world` if it is built already; with `log`, records it there
    /// (through its `.part`, so a killed sweep never leaves a log that looks finished but
    /// is not).
    fn run_point(
        &self,
        point: &GridPoint,
        world: Option<world::World>,
        log: Option<(&Path, crate::record::LogProfile)>,
    ) -> PointResult {
        // A panic is caught and the point failed; nothing it held is used after.
        let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            let world = match world {
                Some(world) => world,
                None => self.world(point)?,
            };
            let report = match log {
                None => crate::run::run(&world).map_err(|e| e.to_string())?.report,
                Some((path, profile)) => record_run(&world, path, profile)
                    .map_err(|e| format!("{}: {e}", path.display()))?,
            };
            serde_json::to_value(&report).map_err(|e| e.to_string())
        }));
        let (status, report, error) = match outcome {
            Ok(Ok(report)) if report["status"] == "error" => {
                let fault = report["controller_fault"].as_str().map(String::from);
                ("error", Some(report), fault)
            }
            Ok(Ok(report)) => ("done", Some(report), None),
            Ok(Err(e)) => ("failed", None, Some(e)),
            Err(panic) => {
                let what = panic
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_else(|| "panicked".into());
                ("failed", None, Some(format!("panicked: {what}")))
            }
        };
        PointResult {
            point: point.clone(),
            status: status.into(),
            report,
            error,
            shared: false,
        }
    }
}

/// `run`'s result given to `point`, another seed of the same cell whose world draws no
/// random number: the same report but for its `seed`.
fn shared(run: &PointResult, point: &GridPoint) -> PointResult {
    let mut report = run.report.clone();
    if let Some(serde_json::Value::Object(r)) = &mut report {
        r.insert("seed".into(), point.seed.into());
    }
    PointResult {
        point: point.clone(),
        status: run.status.clone(),
        report,
        error: run.error.clone(),
        shared: true,
    }
}

/// One run a sweep makes: its point, the world built for it already (its cell's first
/// point's, built to see whether the cell shares), whether its cell shares it, and the
/// other points of the cell that take its report.
struct Run<'p> {
    point: &'p GridPoint,
    world: Option<world::World>,
    shared: bool,
    sharing: Vec<&'p GridPoint>,
}

impl<'p> Run<'p> {
    fn of(point: &'p GridPoint) -> Self {
        Self {
            point,
            world: None,
            shared: false,
            sharing: Vec::new(),
        }
    }
}

/// The runs to make for `todo`. The points of one cell (tracker, plant, To, Vref) whose
/// world draws no random number share the first one's run; every other point is a run
/// of its own.
fn plan_runs<'p>(study: &Study, todo: &[&'p GridPoint]) -> Vec<Run<'p>> {
    type Cell = (
        crate::names::TrackerName,
        crate::names::PlantName,
        u64,
        u64,
        Option<usize>,
    );
    // Per cell seen: the index of its shared run, or `None` where each seed runs.
    let mut cells: BTreeMap<Cell, Option<usize>> = BTreeMap::new();
    let mut plan: Vec<Run<'p>> = Vec::new();
    for &p in todo {
        let cell = (
            p.tracker.clone(),
            p.plant.clone(),
            p.to.to_bits(),
            p.vref.to_bits(),
            // Each posterior sample is a world of its own.
            p.posterior.as_ref().map(|d| d.index),
        );
        match cells.get(&cell) {
            Some(Some(run)) => plan[*run].sharing.push(p),
            Some(None) => plan.push(Run::of(p)),
            None => {
                // A world that will not load is a run of its own, to fail as one.
                let world = study.world(p).ok();
                let shared = world.as_ref().is_some_and(|w| !w.draws_from_seed());
                cells.insert(cell, shared.then_some(plan.len()));
                plan.push(Run {
                    world,
                    shared,
                    ..Run::of(p)
                });
            }
        }
    }
    plan
}

/// Writes `result` to its point file, through a rename, so that a killed sweep never
/// leaves a half-written result.
fn write_result(out: &Path, result: &PointResult) -> std::io::Result<()> {
    let json = serde_json::to_vec_pretty(result).expect("a result serialises");
    let path = point_path(out, &result.point.id);
    let tmp = path.with_extension("json.tmp");
    std::fs::write(&tmp, json)?;
    std::fs::rename(&tmp, &path)
}

fn record_run(
    world: &world::World,
    path: &Path,
    profile: crate::record::LogProfile,
) -> Result<crate::report::RunReport, String> {
    // A resumed sweep records a point killed part-way again, from the start.
    let claimed = crate::record::LogFile::claim_over_killed(path).map_err(|e| e.to_string())?;
    let outcome = crate::run::run_recorded(world, claimed, None, profile.into())
        .map_err(|e| e.to_string())?;
    Ok(outcome.report)
}

fn point_path(out: &Path, id: &str) -> PathBuf {
    out.join("points").join(format!("{id}.json"))
}

/// Whether a resumed sweep may skip point `id`: it is done, and, when logs are kept, its
/// log is there in the profile asked for (a sweep resumed with `--logs` or another
/// `--profile` records the points it lacks logs for).
fn already_done(out: &Path, id: &str, logs: Option<crate::record::LogProfile>) -> bool {
    let done = std::fs::read(point_path(out, id))
        .ok()
        .and_then(|b| serde_json::from_slice::<PointResult>(&b).ok())
        .is_some_and(|r| r.status == "done");
    done && logs.is_none_or(|profile| {
        let log = out.join("logs").join(format!("{id}.mcap"));
        crate::record::read::header_profile(&log)
            .is_some_and(|p| crate::record::LogProfile::of_header(&p) == profile)
    })
}

/// What a sweep did.
#[derive(Debug, Default, Clone, PartialEq, Eq, Serialize)]
pub struct SweepCounts {
    /// Points run that finished.
    pub done: usize,
    /// Points run that failed (did not load, failed or panicked).
    pub failed: usize,
    /// Points whose external controller faulted.
    pub errored: usize,
    /// Points skipped: done already (a resumed sweep).
    pub skipped: usize,
}

/// How a sweep runs: threads, and whether each point keeps its MCAP log
/// (`<out>/logs/<id>.mcap`), in which profile.
#[derive(Debug, Clone, Copy)]
pub struct RunOptions {
    /// Points run at once (threads); 0 counts as 1.
    pub jobs: usize,
    /// The log profile each point is recorded in, or `None` to keep no logs.
    pub logs: Option<crate::record::LogProfile>,
}

/// Runs `points` into `out`, reporting progress through `progress` (one line per point).
pub fn run(
    study: &Study,
    points: &[GridPoint],
    out: &Path,
    options: RunOptions,
    progress: &(dyn Fn(&str) + Sync),
) -> std::io::Result<SweepCounts> {
    let jobs = options.jobs;
    std::fs::create_dir_all(out.join("points"))?;
    if options.logs.is_some() {
        std::fs::create_dir_all(out.join("logs"))?;
    }
    let todo: Vec<&GridPoint> = points
        .iter()
        .filter(|p| !already_done(out, &p.id, options.logs))
        .collect();
    let skipped = points.len() - todo.len();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .map_err(std::io::Error::other)?;
    let total = todo.len();
    let finished = std::sync::atomic::AtomicUsize::new(0);
    // Each point's log is its own: with logs kept, every point is run.
    let plan = match options.logs {
        None => plan_runs(study, &todo),
        Some(_) => todo.iter().map(|&p| Run::of(p)).collect(),
    };
    let results: Vec<std::io::Result<Vec<String>>> = pool.install(|| {
        plan.into_par_iter()
            .map(|run| {
                let p = run.point;
                let log = options
                    .logs
                    .map(|profile| (out.join("logs").join(format!("{}.mcap", p.id)), profile));
                let log = log.as_ref().map(|(path, pr)| (path.as_path(), *pr));
                let mut r = study.run_point(p, run.world, log);
                r.shared = run.shared;
                let mut statuses = Vec::new();
                for result in
                    std::iter::once(r.clone()).chain(run.sharing.iter().map(|q| shared(&r, q)))
                {
                    write_result(out, &result)?;
                    let k = finished.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                    let note = result
                        .error
                        .as_deref()
                        .map_or(String::new(), |e| format!(": {e}"));
                    let from = if result.shared {
                        " (its cell's one run)"
                    } else {
                        ""
                    };
                    progress(&format!(
                        "[{k}/{total}] {} {}{from}{note}",
                        result.point.id, result.status
                    ));
                    statuses.push(result.status);
                }
                Ok(statuses)
            })
            .collect()
    });
    let mut counts = SweepCounts {
        skipped,
        ..SweepCounts::default()
    };
    for status in results
        .into_iter()
        .collect::<std::io::Result<Vec<_>>>()?
        .iter()
        .flatten()
    {
        match status.as_str() {
            "done" => counts.done += 1,
            "error" => counts.errored += 1,
            _ => counts.failed += 1,
        }
    }
    Ok(counts)
}

/// Reads every point result in `dirs`.
pub fn collect(dirs: &[PathBuf]) -> std::io::Result<Vec<PointResult>> {
    let mut all = BTreeMap::new();
    for d in dirs {
        let points = d.join("points");
        let Ok(entries) = std::fs::read_dir(&points) else {
            continue;
        };
        for e in entries {
            let path = e?.path();
            if path.extension().and_then(|x| x.to_str()) != Some("json") {
                continue;
            }
            if let Ok(r) = serde_json::from_slice::<PointResult>(&std::fs::read(&path)?) {
                all.insert(r.point.id.clone(), r);
            }
        }
    }
    Ok(all.into_values().collect())
}

/// Our figure beside the paper's, mm (`paper::compared_field`): the mean max error on a
/// robot with firmware, the mean error between samples on the ideal unicycle.
fn compared_mm(
    table: crate::plant::PaperTable,
    mean_mm: Option<f64>,
    inter_sample_mm: Option<f64>,
) -> Option<f64> {
    match table {
        crate::plant::PaperTable::Table1 => mean_mm,
        crate::plant::PaperTable::Table2 => inter_sample_mm,
    }
}

impl Row {
    /// Our figure beside the paper's for this cell, mm.
    pub fn compared_mm(&self) -> Option<f64> {
        compared_mm(self.paper_table, self.ours.mean_mm, self.inter_sample_mm)
    }
}

/// One row of the table: a (tracker, plant, To, Vref) cell over its seeds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    /// The cell's tracker.
    pub tracker: crate::names::TrackerName,
    /// The cell's plant.
    pub plant: crate::names::PlantName,
    /// The paper's table the plant compares with.
    #[serde(skip)]
    pub paper_table: crate::plant::PaperTable,
    /// Sample time To, s.
    pub to: f64,
    /// Reference speed Vref, m/s.
    pub vref: f64,
    /// The runs its seeds took: one for all of them where its world draws no random
    /// number (`PointResult::shared`), one each otherwise.
    pub runs: usize,
    /// `max_error_m` over the seeds (mean, min, max) and by truth, mm.
    #[serde(flatten)]
    pub ours: OverSeeds,
    /// Mean `inter_sample_max_error_m`, mm.
    pub inter_sample_mm: Option<f64>,
    /// The paper's figure for this cell (Table 1 for physics at To = 0.1 s; Table 2,
    /// inter-sample, for the kinematic plant), mm, and ours over it.
    pub paper_mm: Option<f64>,
    /// Our figure ([`Row::compared_mm`]) over the paper's.
    pub ratio: Option<f64>,
    /// `sweep --posterior`: the posterior predictive band of the max error by the
    /// tracker's pose, m: its 5, 50 and 95 % quantiles over the cell's runs, each run's
    /// max error times exp(σ·z) for its sample's σ ([`posterior_band`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_error_band_m: Option<[f64; 3]>,
    /// Their Monte Carlo standard errors (a bootstrap over the runs), m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_error_band_se_m: Option<[f64; 3]>,
    /// The band's log-variance split: (`sigma` or the parameter's field, share), largest
    /// first ([`super::posterior::variance_shares`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub band_shares: Option<Vec<(String, f64)>>,
}

/// The band's variance split over a cell's runs at posterior samples; `None` if there
/// are fewer than 8, or their samples do not set the same fields.
fn band_shares(results: &[&PointResult]) -> Option<Vec<(String, f64)>> {
    let drawn: Vec<(&super::grid::PosteriorDraw, f64)> = results
        .iter()
        .filter(|r| r.status == "done")
        .filter_map(|r| Some((r.point.posterior.as_ref()?, field(r, "max_error_m")?)))
        .collect();
    let (first, _) = drawn.first()?;
    let names: Vec<String> = first
        .sets
        .iter()
        .map(|(t, n, _)| format!("{t}.{n}"))
        .collect();
    let values: Vec<Vec<f64>> = drawn
        .iter()
        .map(|(d, _)| {
            d.sets
                .iter()
                .map(|(_, _, v)| v.parse().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    if values.iter().any(|v| v.len() != names.len()) {
        return None;
    }
    let runs: Vec<(&[f64], f64, f64)> = drawn
        .iter()
        .zip(&values)
        .map(|((d, m), v)| (v.as_slice(), d.sigma, *m))
        .collect();
    // Fewer runs than the split's bins can hold give no split, not an empty one.
    let shares = super::posterior::variance_shares(&names, &runs);
    (!shares.is_empty()).then_some(shares)
}

/// The heading of each share column of `sweep --posterior`'s sensitivities (`sigma` and
/// the sampled fields, sorted), if any row has shares.
pub fn share_columns(rows: &[Row]) -> Option<Vec<String>> {
    let first = rows.iter().find_map(|r| r.band_shares.as_ref())?;
    let mut names: Vec<String> = first.iter().map(|(n, _)| n.clone()).collect();
    names.sort_unstable();
    Some(names)
}

/// A row's share (0–1) in each of `columns`, if it has one there.
pub fn share_cells(row: &Row, columns: &[String]) -> Vec<Option<f64>> {
    columns
        .iter()
        .map(|c| {
            row.band_shares
                .as_ref()?
                .iter()
                .find(|(n, _)| n == c)
                .map(|(_, v)| *v)
        })
        .collect()
}

/// What a share is, in words: the caption of the sensitivities in both files.
pub const SHARES_METHOD: &str = "Shares of each cell's posterior predictive band (its \
     log-variance), %: σ's is E(σ²); a parameter's, its first-order correlation ratio η² \
     over four quantile bins of the cell's runs, scaled to the model's part (a first-order \
     split: it need not sum to 100).";

/// `sensitivities.md` of `sweep --posterior`: each cell's band split over σ and the
/// parameters, in per cent, beside the table.
pub fn sensitivities(rows: &[Row]) -> Option<String> {
    let names = share_columns(rows)?;
    let mut s = format!(
        "{SHARES_METHOD}\n\n| tracker | plant | To (s) | Vref (m/s) | {} |\n|{}\n",
        names.join(" | "),
        "---|".repeat(4 + names.len())
    );
    for r in rows.iter().filter(|r| r.band_shares.is_some()) {
        let cells: Vec<String> = share_cells(r, &names)
            .iter()
            .map(|v| v.map_or_else(|| "—".into(), |v| format!("{:.0}", 100.0 * v)))
            .collect();
        s += &format!(
            "| {} | {} | {} | {} | {} |\n",
            r.tracker,
            r.plant,
            r.to,
            r.vref,
            cells.join(" | ")
        );
    }
    Some(s)
}

/// The posterior predictive band of a cell's runs at posterior samples, m, and its Monte
/// Carlo standard errors; `None` if no run of the cell was at a sample. Each run's z is
/// drawn from a stream of its seed and its sample's index, so a band is the same for
/// the same runs, in whatever order or shards they ran.
pub fn posterior_band(results: &[&PointResult]) -> Option<([f64; 3], [f64; 3])> {
    use rand::SeedableRng;
    use rand_distr::Distribution;
    let draws: Vec<f64> = results
        .iter()
        .filter(|r| r.status == "done")
        .filter_map(|r| {
            let d = r.point.posterior.as_ref()?;
            let m = field(r, "max_error_m")?;
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(r.point.seed);
            rng.set_stream(d.index as u64 + 1);
            let z: f64 = rand_distr::StandardNormal.sample(&mut rng);
            Some(m * (d.sigma * z).exp())
        })
        .collect();
    if draws.is_empty() {
        return None;
    }
    let mut sorted = draws.clone();
    sorted.sort_by(f64::total_cmp);
    let band = [0.05, 0.5, 0.95].map(|p| super::posterior::quantile(&sorted, p));
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    Some((band, super::posterior::bootstrap_se(&sorted, &mut rng)))
}

fn field(r: &PointResult, name: &str) -> Option<f64> {
    r.report.as_ref()?.get(name)?.as_f64()
}

/// The table of `results`, in tracker, plant, To, Vref order.
pub fn table(results: &[PointResult], registry: &crate::registry::Registry) -> Vec<Row> {
    type Key = (
        usize,
        crate::names::TrackerName,
        usize,
        crate::names::PlantName,
        i64,
        i64,
    );
    let mut cells: BTreeMap<Key, Vec<&PointResult>> = BTreeMap::new();
    for r in results {
        let key = (
            registry.tracker_rank(&r.point.tracker),
            r.point.tracker.clone(),
            registry.plant_rank(&r.point.plant),
            r.point.plant.clone(),
            -(r.point.to * 1e9).round() as i64,
            (r.point.vref * 1e9).round() as i64,
        );
        cells.entry(key).or_default().push(r);
    }
    cells
        .into_values()
        .map(|rs| {
            let p = &rs[0].point;
            let done: Vec<&&PointResult> = rs.iter().filter(|r| r.status == "done").collect();
            let measured =
                |name: &str| -> Vec<f64> { done.iter().filter_map(|r| field(r, name)).collect() };
            let ours = OverSeeds::of(
                rs.len(),
                rs.len() - done.len(),
                &measured("max_error_m"),
                &measured("max_error_truth_m"),
            );
            let mean_mm = ours.mean_mm;
            let inter_sample_mm =
                aggregate::mean(&measured("inter_sample_max_error_m")).map(|e| 1e3 * e);
            let paper_table = paper::capabilities_of(registry, &p.plant).paper_table;
            let paper_mm = paper::figure_for(paper_table, p.vref, p.to).map(|e| e * 1e3);
            let compared = compared_mm(paper_table, mean_mm, inter_sample_mm);
            let band = posterior_band(&rs);
            Row {
                band_shares: band_shares(&rs),
                max_error_band_m: band.map(|b| b.0),
                max_error_band_se_m: band.map(|b| b.1),
                runs: rs.iter().filter(|r| !r.shared).count()
                    + usize::from(rs.iter().any(|r| r.shared)),
                tracker: p.tracker.clone(),
                plant: p.plant.clone(),
                paper_table,
                to: p.to,
                vref: p.vref,
                ours,
                inter_sample_mm,
                ratio: paper_mm.zip(compared).map(|(paper, ours)| ours / paper),
                paper_mm,
            }
        })
        .collect()
}

/// A figure in the Markdown tables: four decimals, or a dash where there is none.
pub(super) fn cell(v: Option<f64>) -> String {
    v.map_or_else(|| "—".into(), |x| format!("{x:.4}"))
}

/// The tables' columns: (CSV name, Markdown and HTML heading).
pub const COLUMNS: [(&str, &str); 14] = [
    ("tracker", "tracker"),
    ("plant", "plant"),
    ("to_s", "To (s)"),
    ("vref_m_per_s", "Vref (m/s)"),
    ("seeds", "seeds"),
    ("runs", "runs"),
    ("failed", "failed"),
    ("max_error_mm", "max error (mm)"),
    ("min_mm", "min"),
    ("max_mm", "max"),
    ("truth_mm", "by truth (mm)"),
    ("inter_sample_mm", "inter-sample (mm)"),
    ("paper_mm", "paper (mm)"),
    ("ratio", "ours / paper"),
];

/// A row's cells in [`COLUMNS`] order: the seven that name the cell and count its
/// runs, then the seven figures.
pub fn row_cells(r: &Row) -> ([String; 7], [Option<f64>; 7]) {
    (
        [
            r.tracker.to_string(),
            r.plant.to_string(),
            r.to.to_string(),
            r.vref.to_string(),
            r.ours.seeds.to_string(),
            r.runs.to_string(),
            r.ours.failed.to_string(),
        ],
        [
            r.ours.mean_mm,
            r.ours.min_mm,
            r.ours.max_mm,
            r.ours.truth_mm,
            r.inter_sample_mm,
            r.paper_mm,
            r.ratio,
        ],
    )
}

/// A row's cells, in the tables' column order, numbers written by `number`.
fn cells(r: &Row, number: impl Fn(Option<f64>) -> String) -> Vec<String> {
    let (names, figures) = row_cells(r);
    let mut out = names.to_vec();
    out.extend(figures.map(&number));
    out
}

/// The table as Markdown, one row a cell, under the [`COLUMNS`] headings.
pub fn markdown(rows: &[Row]) -> String {
    let banded = rows.iter().any(|r| r.max_error_band_m.is_some());
    let headings: Vec<&str> = COLUMNS
        .iter()
        .map(|c| c.1)
        .chain(
            banded
                .then_some(BAND_COLUMNS.map(|c| c.1))
                .into_iter()
                .flatten(),
        )
        .collect();
    let mut s = format!(
        "| {} |\n|{}\n",
        headings.join(" | "),
        "---|".repeat(headings.len())
    );
    for r in rows {
        let mut row = cells(r, cell);
        if banded {
            row.extend(band_cells(r).map(cell));
        }
        s.push_str(&format!("| {} |\n", row.join(" | ")));
    }
    s
}

/// The columns `sweep --posterior` adds to the tables: (CSV name, heading), mm.
pub const BAND_COLUMNS: [(&str, &str); 6] = [
    ("band_p05_mm", "band 5 % (mm)"),
    ("band_p50_mm", "band 50 %"),
    ("band_p95_mm", "band 95 %"),
    ("band_p05_se_mm", "MC s.e. 5 %"),
    ("band_p50_se_mm", "MC s.e. 50 %"),
    ("band_p95_se_mm", "MC s.e. 95 %"),
];

/// A row's band cells in [`BAND_COLUMNS`] order, mm.
pub fn band_cells(r: &Row) -> [Option<f64>; 6] {
    let at = |b: Option<[f64; 3]>, k: usize| b.map(|b| 1e3 * b[k]);
    [
        at(r.max_error_band_m, 0),
        at(r.max_error_band_m, 1),
        at(r.max_error_band_m, 2),
        at(r.max_error_band_se_m, 0),
        at(r.max_error_band_se_m, 1),
        at(r.max_error_band_se_m, 2),
    ]
}

/// A figure as `table.csv` writes it: in full (Rust's shortest round-trip form), empty
/// when there is none.
pub fn csv_number(v: Option<f64>) -> String {
    v.map_or(String::new(), |x| format!("{x}"))
}

/// The table as CSV (`table.csv`), its header the [`COLUMNS`] names.
///
/// RFC 4180 by the `csv` crate: a cell with a comma, a quote or a line break (a world's
/// or a tracker's name, a reason) is quoted.
pub fn csv(rows: &[Row]) -> String {
    let write = || -> csv::Result<Vec<u8>> {
        let banded = rows.iter().any(|r| r.max_error_band_m.is_some());
        let mut csv = csv::Writer::from_writer(Vec::new());
        let header = COLUMNS.iter().map(|c| c.0);
        let band = banded.then_some(BAND_COLUMNS.map(|c| c.0));
        csv.write_record(header.chain(band.into_iter().flatten()))?;
        for r in rows {
            let mut row = cells(r, csv_number);
            if banded {
                row.extend(band_cells(r).map(csv_number));
            }
            csv.write_record(row)?;
        }
        csv.into_inner().map_err(|e| e.into_error().into())
    };
    let bytes = write().expect("CSV into memory cannot fail");
    String::from_utf8(bytes).expect("the cells are strings")
}

/// Writes `table.md` and `table.csv` of `dirs`' results into `out`; returns the rows.
/// The tables of the results in `dirs`: of every point there (a merge), or `only` of the
/// points of one grid (a sweep, whose directory may also hold the results of an earlier
/// sweep of another world or `--set`, which must not be averaged in).
pub fn write_tables(
    dirs: &[PathBuf],
    out: &Path,
    only: Option<&[GridPoint]>,
    registry: &crate::registry::Registry,
) -> std::io::Result<Vec<Row>> {
    let results = gather(dirs, only)?;
    write_tables_of(&results, out, registry)
}

/// The results in `dirs`: every point there, or `only` those of one grid.
pub fn gather(dirs: &[PathBuf], only: Option<&[GridPoint]>) -> std::io::Result<Vec<PointResult>> {
    let mut results = collect(dirs)?;
    if let Some(points) = only {
        let ids: std::collections::BTreeSet<&str> = points.iter().map(|p| p.id.as_str()).collect();
        results.retain(|r| ids.contains(r.point.id.as_str()));
    }
    Ok(results)
}

/// Writes `table.md` and `table.csv` of `results` into `out`; returns the rows.
pub fn write_tables_of(
    results: &[PointResult],
    out: &Path,
    registry: &crate::registry::Registry,
) -> std::io::Result<Vec<Row>> {
    let rows = table(results, registry);
    std::fs::create_dir_all(out)?;
    crate::output::write_whole(&out.join("table.md"), markdown(&rows))?;
    crate::output::write_whole(&out.join("table.csv"), csv(&rows))?;
    let shares = out.join("sensitivities.md");
    match sensitivities(&rows) {
        Some(md) => crate::output::write_whole(&shares, md)?,
        // A split left from an earlier sweep into this directory would sit beside a
        // table it is not of.
        None => match std::fs::remove_file(&shares) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(e),
            _ => {}
        },
    }
    Ok(rows)
}

/// What a sweep directory keeps of its study (`study.json`), for `merge` and the report:
/// the resolved world and the `--set` values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudyRecord {
    /// The world's name.
    pub world: String,
    /// The resolved world file's TOML text.
    pub world_toml: String,
    /// The `--set` values.
    pub sets: Vec<Setting>,
    /// The version of tracksim that ran the sweep.
    pub tracksim_version: String,
}

/// The study file's name in a sweep directory.
pub const STUDY_FILE: &str = "study.json";

impl StudyRecord {
    /// What `study` runs, and this tracksim's version.
    pub fn of(study: &Study) -> Self {
        Self {
            world: study.world_name.clone(),
            world_toml: study.world_text.clone(),
            sets: study.sets.clone(),
            tracksim_version: env!("CARGO_PKG_VERSION").into(),
        }
    }

    /// Writes `out/study.json` (through a temporary file, so a killed sweep leaves the
    /// old one or the new one).
    pub fn write(&self, out: &Path) -> std::io::Result<()> {
        std::fs::create_dir_all(out)?;
        let path = out.join(STUDY_FILE);
        // Shards of one sweep write the same study into one directory at once: each
        // through its own temporary file.
        let tmp = path.with_extension(format!("json.{}.tmp", std::process::id()));
        std::fs::write(
            &tmp,
            serde_json::to_vec_pretty(self).map_err(std::io::Error::other)?,
        )?;
        std::fs::rename(&tmp, &path)
    }

    /// The study of the first of `dirs` that has a readable one (a sweep from before
    /// study files has none).
    pub fn read(dirs: &[PathBuf]) -> Option<Self> {
        dirs.iter().find_map(|d| {
            let bytes = std::fs::read(d.join(STUDY_FILE)).ok()?;
            serde_json::from_slice(&bytes).ok()
        })
    }

    /// The world, parsed again (for its description and gains).
    pub fn parsed_world(
        &self,
        registry: &std::sync::Arc<crate::registry::Registry>,
    ) -> Option<world::World> {
        world::Loader::new(registry.clone())
            .for_logs()
            .parse(&self.world, "<study.json>", &self.world_toml)
            .ok()
    }
}
