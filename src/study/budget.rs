//! The error budget: which mechanism of the physics plant makes which part of its error.
//!
//! A sweep's physics points run once per variant, every effect on, each switched off
//! alone, each on alone, and all off, each variant a sweep of its own in
//! `<out>/budget/<variant>/`; `<out>/budget.md` tabulates the max error by odometry and
//! by truth per To and Vref, a row per variant. The effects are the `[dynamics]`
//! switches and the host–robot link (off: `mode = "ideal"`).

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
    /// Points that failed to run, over every variant.
    pub failed: usize,
}

impl Budget {
    /// The budget table, as `budget.md` holds it.
    pub fn markdown(&self) -> String {
        markdown(&self.tables)
    }
}

/// Runs the budget of `study`'s physics points among `points` into `out`, showing each
/// variant's progress on the bar `bar_for(variant, points)` gives, and writes
/// `budget.md`. A variant's points are checked just before it runs.
pub fn run<B: Bar>(
    study: &Study,
    points: &[GridPoint],
    out: &Path,
    options: RunOptions,
    bar_for: &dyn Fn(&str, u64) -> B,
) -> Result<Budget, BudgetError> {
    let physics: Vec<GridPoint> = points
        .iter()
        .filter(|p| p.plant == PlantName::PHYSICS)
        .cloned()
        .collect();
    let mut budget = Budget {
        tables: Vec::new(),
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
        let bar = bar_for(&name, physics.len() as u64);
        budget.failed +=
            sweep::run(&variant, &physics, &dir, options, &|l: &str| bar.step(l))?.failed;
        bar.finish();
        let rows = sweep::write_tables(
            std::slice::from_ref(&dir),
            &dir,
            Some(&physics),
            &study.registry,
        )?;
        budget.tables.push((name, rows));
    }
    crate::output::write_whole(&out.join(BUDGET_FILE), budget.markdown())?;
    Ok(budget)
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
