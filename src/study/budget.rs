//! The error budget: which mechanism of the physics plant makes which part of its error.
//!
//! A sweep's physics points run once per variant, every effect on, each switched off
//! alone, each on alone, and all off, each variant a sweep of its own in
//! `<out>/budget/<variant>/`; `<out>/budget.md` tabulates the max error by odometry and
//! by truth per To and Vref, a row per variant. The effects are the `[dynamics]`
//! switches and the host–robot link (off: `mode = "ideal"`).
//!
//! With a posterior (`sweep --budget --posterior FILE`), the same points run once more at
//! its samples, every effect on, into `<out>/budget/posterior/`, and `budget.md` gains
//! their predictive bands and the bands' split over σ and the parameters
//! (`sweep::sensitivities`) beside the mechanisms' table: what makes the error, and what
//! the uncertainty about it is made of.

use super::grid::GridPoint;
use super::sweep::{self, cell, Row, RunOptions, Setting, Study};
use crate::names::PlantName;
use std::path::Path;

/// The budget's name for the host–robot link as one effect.
pub const LINK_EFFECT: &str = "link";

/// The budget's table in a sweep directory.
pub const BUDGET_FILE: &str = "budget.md";

/// Why a budget cannot run.
#[derive(Debug, thiserror::Error)]
pub enum BudgetError {
    /// A variant's world that does not load: bad input, found before that variant runs.
    #[error("{0}")]
    BadPoint(String),
    /// Writing a variant's results or the table failed.
    #[error(transparent)]
    Io(#[from] std::io::Error),
}

/// A progress display for one variant's points, told of each point as it finishes (from
/// the sweep's threads).
pub trait Bar: Sync {
    /// One point finished: its progress line.
    fn step(&self, line: &str);
    /// The variant's points are all done.
    fn finish(&self);
}

/// What a budget found: each variant's table, and how many points failed to run.
#[derive(Debug, Clone, PartialEq)]
pub struct Budget {
    /// (variant name, its table), in the order of [`variants`].
    pub tables: Vec<(String, Vec<Row>)>,
    /// The table of the points at posterior samples, every effect on, if a posterior was
    /// given: its rows carry the bands and their shares.
    pub posterior: Option<Vec<Row>>,
    /// Points that failed to run, over every variant.
    pub failed: usize,
}

impl Budget {
    /// The budget table, as `budget.md` holds it, with the posterior's bands and their
    /// split below it when there is one.
    pub fn markdown(&self) -> String {
        let mut s = markdown(&self.tables);
        if let Some(rows) = &self.posterior {
            s += &posterior_markdown(rows);
        }
        s
    }
}

/// The posterior's part of `budget.md`: each cell's band, then its split.
fn posterior_markdown(rows: &[Row]) -> String {
    let mut s = String::from(
        "\n## At the posterior's samples, every effect on\n\n\
         Posterior predictive band of the max error by odometry, mm (5 / 50 / 95 %):\n\n\
         | tracker | plant | To (s) | Vref (m/s) | band |\n|---|---|---|---|---|\n",
    );
    for r in rows {
        let band = r.max_error_band_m.map_or_else(
            || "—".to_string(),
            |b| {
                format!(
                    "{} / {} / {}",
                    cell(Some(1e3 * b[0])),
                    cell(Some(1e3 * b[1])),
                    cell(Some(1e3 * b[2]))
                )
            },
        );
        s += &format!(
            "| {} | {} | {} | {} | {band} |\n",
            r.tracker, r.plant, r.to, r.vref
        );
    }
    s += "\n";
    s += &sweep::sensitivities(rows).unwrap_or_else(|| {
        "No split of the bands: it needs 8 or more runs at posterior samples per cell \
         (--samples).\n"
            .into()
    });
    s
}

/// Runs the budget of `study`'s physics points among `points` into `out`, showing each
/// variant's progress on the bar `bar_for(variant, points)` gives, and writes
/// `budget.md`. A variant's points are checked just before it runs. `posterior`: the
/// same points at posterior samples (`grid::at_posterior`), run last, every effect on.
pub fn run<B: Bar>(
    study: &Study,
    points: &[GridPoint],
    posterior: Option<&[GridPoint]>,
    out: &Path,
    options: RunOptions,
    bar_for: &dyn Fn(&str, u64) -> B,
) -> Result<Budget, BudgetError> {
    let physics_of = |points: &[GridPoint]| -> Vec<GridPoint> {
        points
            .iter()
            .filter(|p| p.plant == PlantName::PHYSICS)
            .cloned()
            .collect()
    };
    let physics = physics_of(points);
    // The posterior's points are checked with the rest, before anything runs.
    let drawn = posterior.map(physics_of);
    if let Some(drawn) = &drawn {
        study.check(drawn).map_err(BudgetError::BadPoint)?;
    }
    let mut budget = Budget {
        tables: Vec::new(),
        posterior: None,
        failed: 0,
    };
    for (name, variant_sets) in variants() {
        let variant = Study {
            world_name: study.world_name.clone(),
            world_text: study.world_text.clone(),
            sets: study.sets.iter().cloned().chain(variant_sets).collect(),
            registry: study.registry.clone(),
        };
        variant.check(&physics).map_err(BudgetError::BadPoint)?;
        let dir = out.join("budget").join(name.replace(' ', "_"));
        let rows = run_part(
            &variant,
            &physics,
            &dir,
            options,
            &bar_for(&name, physics.len() as u64),
            &mut budget.failed,
        )?;
        budget.tables.push((name, rows));
    }
    if let Some(drawn) = drawn {
        let dir = out.join("budget").join("posterior");
        let bar = bar_for("posterior", drawn.len() as u64);
        budget.posterior = Some(run_part(
            study,
            &drawn,
            &dir,
            options,
            &bar,
            &mut budget.failed,
        )?);
    }
    crate::output::write_whole(&out.join(BUDGET_FILE), budget.markdown())?;
    Ok(budget)
}

/// One part of the budget (a variant, or the posterior's samples): `points` of `study`
/// run into `dir` on `bar`, their failures added to `failed`, and their table.
fn run_part<B: Bar>(
    study: &Study,
    points: &[GridPoint],
    dir: &Path,
    options: RunOptions,
    bar: &B,
    failed: &mut usize,
) -> Result<Vec<Row>, BudgetError> {
    *failed += sweep::run(study, points, dir, options, &|l: &str| bar.step(l))?.failed;
    bar.finish();
    Ok(sweep::write_tables(
        std::slice::from_ref(&dir.to_path_buf()),
        dir,
        Some(points),
        &study.registry,
    )?)
}

/// The error budget's variants: every effect on, each off alone, each on alone, all off.
pub fn variants() -> Vec<(String, Vec<Setting>)> {
    let mut effects: Vec<&str> = crate::robot::DynamicsSpec::pioneer_2dx()
        .switches()
        .iter()
        .map(|(n, _)| *n)
        .collect();
    effects.push(LINK_EFFECT);
    // On leaves the world's own value; off sets the ideal one.
    let set = |name: &str, on: bool| -> Option<Setting> {
        if name == LINK_EFFECT {
            return (!on).then(|| ("link".into(), "mode".into(), "\"ideal\"".into()));
        }
        Some(("dynamics".into(), name.into(), on.to_string()))
    };
    let all = |on: &dyn Fn(&str) -> bool| -> Vec<Setting> {
        effects.iter().filter_map(|t| set(t, on(t))).collect()
    };
    let mut out = vec![("all on".to_string(), Vec::new())];
    for s in &effects {
        out.push((format!("{s} off"), set(s, false).into_iter().collect()));
    }
    for s in &effects {
        out.push((format!("only {s}"), all(&|t| t == *s)));
    }
    out.push(("all off".to_string(), all(&|_| false)));
    out
}

/// The budget table: one row per variant, max error by odometry / by truth (mm) per Vref.
pub fn markdown(variants: &[(String, Vec<Row>)]) -> String {
    let columns: Vec<(f64, f64)> = variants
        .first()
        .map(|(_, rows)| rows.iter().map(|r| (r.to, r.vref)).collect())
        .unwrap_or_default();
    let mut s = String::from("| variant |");
    for (to, vref) in &columns {
        s.push_str(&format!(" To {to} s, {vref} m/s: odom / truth (mm) |"));
    }
    s.push_str("\n|---|");
    s.push_str(&"---|".repeat(columns.len()));
    s.push('\n');
    for (name, rows) in variants {
        s.push_str(&format!("| {name} |"));
        for r in rows {
            s.push_str(&format!(
                " {} / {} |",
                cell(r.ours.mean_mm),
                cell(r.ours.truth_mm)
            ));
        }
        s.push('\n');
    }
    s
}
