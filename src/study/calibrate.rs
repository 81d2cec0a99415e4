//! `tracksim calibrate`: fits a few physics parameters to the paper's Table 1.
//!
//! The paper measured its error from the robot's odometry, so the fit does too: the cost
//! is Σ over Table 1's Vref of ln(ours / paper)², where "ours" is the mean over seeds of
//! `max_error_m` (by odometry) on the circle at To = 0.1 s. A log ratio weighs 9 mm and
//! 54 mm alike and penalises ×2 and ×½ the same. The error by truth is reported beside it.
//!
//! The optimiser is argmin's Nelder–Mead (the cost is a max over a simulated run: not
//! smooth, no gradient). It searches the unit cube: each parameter maps from [0, 1] onto
//! its bounds, linearly or on a log scale, and a point outside the cube costs its distance
//! to it, so the bounds hold.
//!
//! The cost is rugged as well as flat (a max over a run, over a few seeds), and a simplex
//! settles in the first dip it meets. So the search starts from the best of the world's
//! own values and a coarse grid over the bounds (`grid` levels per parameter, cell
//! centres), with a first simplex a grid cell wide.

use super::aggregate::OverSeeds;
use super::grid::GridPoint;
use super::paper::TABLE_1;
use super::sweep::{Setting, Study};
use argmin::core::{CostFunction, Executor, State};
use argmin::solver::neldermead::NelderMead;
use rayon::prelude::*;
use serde::Serialize;
use std::sync::atomic::{AtomicUsize, Ordering};

/// A fitted parameter of `[dynamics]`, with the bounds physics allows it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Parameter {
    /// Its field name in `[dynamics]` (`pwm_per_unit`).
    pub name: &'static str,
    /// The lowest value the search may take.
    pub lo: f64,
    /// The highest value the search may take.
    pub hi: f64,
    /// Searched on a log scale (a scale factor) or linearly.
    pub log: bool,
}

/// The parameters `calibrate` may fit: the firmware's and drivetrain's numbers that no
/// source gives (`plant/firmware.rs`), each bound justified.
pub const PARAMETERS: [Parameter; 5] = [
    // PWM counts per firmware unit. Above 0.1 the 5 ms sampled velocity loop chatters on
    // the encoder's quantisation (at 0.18 the wheels slip 30 mm/s at constant speed);
    // below 0.005 the servo cannot hold TransAcc's 0.3 m/s² ramp on the 13.5 kg robot
    // (Kv's pull falls below the back-EMF's drag, and the steady speed below 80 % of the
    // command).
    Parameter {
        name: "pwm_per_unit",
        lo: 0.005,
        hi: 0.1,
        log: true,
    },
    // Coulomb friction at the wheel: 0 to 0.3 N·m, a tenth of the stall torque; the
    // motor's no-load current through the gearbox gives ≈ 0.1 N·m (robot.rs).
    Parameter {
        name: "coulomb_friction_nm",
        lo: 0.0,
        hi: 0.3,
        log: false,
    },
    // How much position error the servo carries, counts: from one count (a servo that
    // acts on the velocity error alone) to 10⁴ (13 cm of wheel travel, beyond any the
    // P term could use: 15 × 10⁴ units are 1.5 to 30 times full PWM over this range of
    // pwm_per_unit).
    Parameter {
        name: "following_error_limit_counts",
        lo: 1.0,
        hi: 1e4,
        log: true,
    },
    // Viscous friction at the wheel, N·m per rad/s: up to a third of the back-EMF's own
    // drag (stall torque / no-load speed = 0.0875).
    Parameter {
        name: "viscous_friction_nm_s",
        lo: 0.0,
        hi: 0.03,
        log: false,
    },
    // Rotational damping gain. The Pioneer manuals' RotKv default is 200; ±1× around it
    // (100–400) spans the values the manuals suggest when retuning for a payload.
    Parameter {
        name: "rot_kv",
        lo: 100.0,
        hi: 400.0,
        log: false,
    },
];

/// Most points a coarse grid may have (each costs 8 × seeds runs).
pub const MAX_GRID_POINTS: u64 = 10_000;
/// Most seeds per Vref.
pub const MAX_SEEDS: u64 = 10_000;

/// The parameters fitted when none are named: the servo's scale, its position memory and
/// the drivetrain's Coulomb friction, which set the velocity loop's steady error (the
/// slope and the offset of Table 1).
pub const DEFAULT_FIT: [&str; 3] = [
    "pwm_per_unit",
    "following_error_limit_counts",
    "coulomb_friction_nm",
];

/// Why a calibration cannot run, or failed.
#[derive(Debug, thiserror::Error)]
pub enum CalibrateError {
    /// `--fit` named a parameter that is not in [`PARAMETERS`]: the name, and the known ones.
    #[error("--fit: `{0}` is not a parameter calibrate can fit (one of: {1})")]
    UnknownParameter(String, String),
    /// The world, with the `--set` values and a grid point applied, does not load.
    #[error("the world does not load: {0}")]
    World(String),
    /// argmin's Nelder–Mead failed.
    #[error("the optimiser failed: {0}")]
    Optimiser(String),
    /// `--seeds` is above [`MAX_SEEDS`].
    #[error("--seeds {0}: at most {MAX_SEEDS} (each point of the search runs 8 × seeds)")]
    TooManySeeds(u64),
    /// `--grid` levels over the fitted parameters make more than [`MAX_GRID_POINTS`] points.
    #[error(
        "--grid {levels} over {dims} parameters is {points} points; at most {MAX_GRID_POINTS}"
    )]
    GridTooLarge {
        /// Levels per parameter asked for.
        levels: u32,
        /// Parameters fitted.
        dims: usize,
        /// Points that makes (levels^dims), or "too many" past u64.
        points: String,
    },
}

impl Parameter {
    /// The parameter of this name in [`PARAMETERS`], or an error listing them.
    pub fn by_name(name: &str) -> Result<Parameter, CalibrateError> {
        PARAMETERS
            .iter()
            .find(|p| p.name == name)
            .copied()
            .ok_or_else(|| {
                let names: Vec<&str> = PARAMETERS.iter().map(|p| p.name).collect();
                CalibrateError::UnknownParameter(name.into(), names.join(", "))
            })
    }

    /// The value at `u` of the unit interval (clamped to it).
    pub fn value(&self, u: f64) -> f64 {
        let u = u.clamp(0.0, 1.0);
        if self.log {
            (self.lo.ln() + u * (self.hi.ln() - self.lo.ln())).exp()
        } else {
            self.lo + u * (self.hi - self.lo)
        }
    }

    /// Where `value` sits in the unit interval (clamped to the bounds).
    pub fn unit(&self, value: f64) -> f64 {
        let v = value.clamp(self.lo, self.hi);
        if self.log {
            (v.ln() - self.lo.ln()) / (self.hi.ln() - self.lo.ln())
        } else {
            (v - self.lo) / (self.hi - self.lo)
        }
    }
}

/// What a calibration runs: the circle world, fixed `--set` values, the seeds.
pub struct Calibration<'a> {
    /// The world's name, as the study names it (`circle`).
    pub world_name: String,
    /// The world file's TOML text.
    pub world_text: String,
    /// The names the world may use.
    pub registry: std::sync::Arc<crate::registry::Registry>,
    /// `--set TABLE.FIELD=VALUE` settings applied before the fitted values.
    pub sets: Vec<Setting>,
    /// The parameters fitted (from [`PARAMETERS`]).
    pub fit: Vec<Parameter>,
    /// Seeds per Table 1 Vref; each cost evaluation runs 8 × seeds circles.
    pub seeds: u64,
    /// Most Nelder–Mead iterations.
    pub max_iters: u64,
    /// Levels per parameter of the coarse grid searched before Nelder–Mead (`grid`^k
    /// points for k parameters); 0: start from the world's values alone.
    pub grid: u32,
    /// The thread pool the runs go on.
    pub pool: &'a rayon::ThreadPool,
    /// Told every evaluation of the cost: (evaluations so far, best cost so far).
    pub progress: &'a (dyn Fn(usize, f64) + Sync),
}

/// One Vref of a table: the paper's figure, ours by odometry (mean, min, max over the
/// seeds) and by truth, mm; the residual ours − paper and the ratio.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Residual {
    /// Reference speed Vref, m/s.
    pub vref: f64,
    /// Sample time To, s.
    pub to: f64,
    /// The paper's maximum error at this Vref, mm (Table 1; `None` at a To it did not measure).
    pub paper_mm: Option<f64>,
    /// Ours over the seeds (the same aggregate as a sweep row's).
    #[serde(flatten)]
    pub ours: OverSeeds,
    /// Our mean max error by odometry less the paper's, mm.
    pub residual_mm: Option<f64>,
    /// Our mean max error by odometry over the paper's.
    pub ratio: Option<f64>,
}

/// A calibration's outcome.
#[derive(Debug, Clone, Serialize)]
pub struct Fitted {
    /// (name, value) of each fitted parameter.
    pub values: Vec<(String, f64)>,
    /// (name, value) of each fitted parameter in the world as given: where the fit began.
    pub start: Vec<(String, f64)>,
    /// The cost at the world's own values.
    pub start_cost: f64,
    /// Where Nelder–Mead began: the best of the start and the grid.
    pub search_start: Vec<(String, f64)>,
    /// Points of the coarse grid evaluated before Nelder–Mead.
    pub grid_points: usize,
    /// The cost at the fitted values: Σ ln(ours / paper)² over Table 1.
    pub cost: f64,
    /// Nelder–Mead iterations run.
    pub iterations: u64,
    /// Cost evaluations made, the start's and the grid's among them.
    pub evaluations: usize,
    /// Seeds per Vref.
    pub seeds: u64,
    /// Table 1 with the fitted values, To = 0.1 s.
    pub table_1: Vec<Residual>,
    /// The same values at To = 0.05 s, with no refit: the model's prediction.
    pub prediction: Vec<Residual>,
}

impl Fitted {
    /// The fitted values as a `[dynamics]` fragment of a world file.
    pub fn toml_fragment(&self) -> String {
        let mut s = format!(
            "# tracksim calibrate: Table 1 (To = 0.1 s) by odometry, {} seeds, cost {:.4}\n[dynamics]\n",
            self.seeds, self.cost
        );
        for (name, value) in &self.values {
            s.push_str(&format!("{name} = {value:e}\n"));
        }
        s
    }

    /// Every To = 0.1 s entry within `tolerance` (0.2: ±20 %) of Table 1.
    pub fn within(&self, tolerance: f64) -> bool {
        self.table_1
            .iter()
            .all(|r| r.ratio.is_some_and(|q| (q - 1.0).abs() <= tolerance))
    }
}

/// A run's two errors, m; `None` if the point failed to load.
type PointErrors = Option<(f64, f64)>;

impl Calibration<'_> {
    fn study(&self, values: &[(String, f64)]) -> Study {
        let mut sets = self.sets.clone();
        for (name, value) in values {
            sets.push(("dynamics".into(), name.clone(), format!("{value:e}")));
        }
        Study {
            world_name: self.world_name.clone(),
            world_text: self.world_text.clone(),
            sets,
            registry: self.registry.clone(),
        }
    }

    /// The circle at every Table 1 Vref and every seed, at `to`.
    fn errors(&self, values: &[(String, f64)], to: f64) -> Vec<Vec<PointErrors>> {
        let study = self.study(values);
        let points: Vec<GridPoint> = TABLE_1
            .iter()
            .flat_map(|&(vref, _)| {
                (0..self.seeds.max(1)).map(move |seed| {
                    GridPoint::table_1(format!("calibrate-v{vref}-s{seed}"), vref, to, seed)
                })
            })
            .collect();
        let flat: Vec<PointErrors> = self.pool.install(|| {
            points
                .par_iter()
                .map(|p| {
                    let world = study.world(p).ok()?;
                    let r = crate::run::run(&world).ok()?.report;
                    // A run that never settles has no max error: a failed point.
                    Some((r.metrics.max_error_m?, r.metrics.max_error_truth_m?))
                })
                .collect()
        });
        flat.chunks(self.seeds.max(1) as usize)
            .map(<[PointErrors]>::to_vec)
            .collect()
    }

    fn residuals(&self, values: &[(String, f64)], to: f64) -> Vec<Residual> {
        self.errors(values, to)
            .iter()
            .zip(TABLE_1)
            .map(|(runs, (vref, paper))| residual(vref, to, (to == 0.1).then_some(paper), runs))
            .collect()
    }

    fn values_at(&self, u: &[f64]) -> Vec<(String, f64)> {
        self.fit
            .iter()
            .zip(u)
            .map(|(p, &u)| (p.name.to_string(), p.value(u)))
            .collect()
    }

    /// Runs Nelder–Mead from the best of the world's current values of the fitted
    /// parameters and the coarse grid.
    pub fn run(&self) -> Result<Fitted, CalibrateError> {
        if self.seeds > MAX_SEEDS {
            return Err(CalibrateError::TooManySeeds(self.seeds));
        }
        let size = u32::try_from(self.fit.len())
            .ok()
            .and_then(|d| u64::from(self.grid).checked_pow(d));
        if size.is_none_or(|n| n > MAX_GRID_POINTS) {
            return Err(CalibrateError::GridTooLarge {
                levels: self.grid,
                dims: self.fit.len(),
                points: size.map_or_else(|| "too many".into(), |n| n.to_string()),
            });
        }
        let base = self
            .study(&[])
            .world(&GridPoint::table_1("calibrate".into(), 0.1, 0.1, 0))
            .map_err(CalibrateError::World)?;
        let current = serde_json::to_value(base.dynamics).expect("dynamics serialise");
        let start: Vec<(String, f64)> = self
            .fit
            .iter()
            .map(|p| {
                let v = current[p.name].as_f64().expect("a numeric field");
                (p.name.to_string(), v)
            })
            .collect();
        let u0: Vec<f64> = self
            .fit
            .iter()
            .zip(&start)
            .map(|(p, (_, v))| p.unit(*v))
            .collect();
        let objective = Objective {
            calibration: self,
            evaluations: AtomicUsize::new(0),
            best: std::sync::Mutex::new(f64::INFINITY),
            seen: std::sync::Mutex::new(Vec::new()),
        };
        // The start, then the grid: the first of the lowest cost wins.
        let grid = grid_points(u0.len(), self.grid);
        let mut u_start = u0.clone();
        let mut best = objective.cost(&u0).map_err(optimiser)?;
        for u in &grid {
            let c = objective.cost(u).map_err(optimiser)?;
            if c < best {
                (best, u_start) = (c, u.clone());
            }
        }
        // The first simplex: the search's start and a step along each axis, inward: a grid
        // cell, or without a grid a fifth of each range.
        let step = if self.grid > 0 {
            (1.0 / f64::from(self.grid)).min(0.5)
        } else {
            0.2
        };
        let mut simplex = vec![u_start.clone()];
        for i in 0..u_start.len() {
            let mut u = u_start.clone();
            u[i] += if u[i] > 0.5 { -step } else { step };
            simplex.push(u);
        }
        let solver = NelderMead::new(simplex)
            .with_sd_tolerance(1e-4)
            .map_err(optimiser)?;
        let result = Executor::new(objective, solver)
            .configure(|s| s.max_iters(self.max_iters))
            .run()
            .map_err(optimiser)?;
        let state = result.state();
        let u_best = state
            .get_best_param()
            .cloned()
            .ok_or_else(|| CalibrateError::Optimiser("no best point".into()))?;
        let objective = result
            .problem
            .problem
            .as_ref()
            .ok_or_else(|| CalibrateError::Optimiser("the problem was not returned".into()))?;
        let values = self.values_at(&u_best);
        // Both were evaluated during the search (the start is the simplex's first vertex).
        let table_1 = objective.table_1(&values);
        Ok(Fitted {
            start_cost: cost(&objective.table_1(&start)),
            search_start: self.values_at(&u_start),
            grid_points: grid.len(),
            evaluations: objective.evaluations.load(Ordering::Relaxed),
            cost: cost(&table_1),
            iterations: state.get_iter(),
            seeds: self.seeds,
            prediction: self.residuals(&values, 0.05),
            table_1,
            start,
            values,
        })
    }
}

fn optimiser(e: argmin::core::Error) -> CalibrateError {
    CalibrateError::Optimiser(e.to_string())
}

fn residual(vref: f64, to: f64, paper: Option<f64>, runs: &[PointErrors]) -> Residual {
    let done: Vec<(f64, f64)> = runs.iter().flatten().copied().collect();
    let (odom, truth): (Vec<f64>, Vec<f64>) = done.iter().copied().unzip();
    let ours = OverSeeds::of(runs.len(), runs.len() - done.len(), &odom, &truth);
    let mean_mm = ours.mean_mm;
    let paper_mm = paper.map(|p| p * 1e3);
    Residual {
        vref,
        to,
        paper_mm,
        ours,
        residual_mm: mean_mm.zip(paper_mm).map(|(o, p)| o - p),
        ratio: mean_mm.zip(paper_mm).map(|(o, p)| o / p),
    }
}

/// The centres of a grid of `levels` cells per axis over the unit cube of `dims` axes, in
/// a fixed order.
fn grid_points(dims: usize, levels: u32) -> Vec<Vec<f64>> {
    if levels == 0 {
        return Vec::new();
    }
    let centre = |k: u32| (f64::from(k) + 0.5) / f64::from(levels);
    let mut points = vec![Vec::new()];
    for _ in 0..dims {
        points = points
            .into_iter()
            .flat_map(|p: Vec<f64>| {
                (0..levels).map(move |k| {
                    let mut q = p.clone();
                    q.push(centre(k));
                    q
                })
            })
            .collect();
    }
    points
}

/// Σ ln(ratio)², a missing or non-positive ratio (a failed run) counting as ln = 5.
fn cost(rows: &[Residual]) -> f64 {
    rows.iter()
        .map(|r| {
            let l = r
                .ratio
                .filter(|q| *q > 0.0 && q.is_finite() && r.ours.failed == 0)
                .map_or(5.0, f64::ln);
            l * l
        })
        .sum()
}

/// Values run, and their Table 1.
type Evaluated = (Vec<(String, f64)>, Vec<Residual>);

struct Objective<'a, 'b> {
    calibration: &'a Calibration<'b>,
    evaluations: AtomicUsize,
    best: std::sync::Mutex<f64>,
    /// Table 1 for every set of values run so far: the simplex revisits points (and
    /// points outside the cube clamp onto ones on its faces), and a point costs 8 × seeds
    /// runs.
    seen: std::sync::Mutex<Vec<Evaluated>>,
}

impl Objective<'_, '_> {
    fn table_1(&self, values: &[(String, f64)]) -> Vec<Residual> {
        let known = |seen: &[Evaluated]| {
            seen.iter()
                .find(|(v, _)| v == values)
                .map(|(_, r)| r.clone())
        };
        if let Some(r) = known(&self.seen.lock().expect("not poisoned")) {
            return r;
        }
        let rows = self.calibration.residuals(values, 0.1);
        let mut seen = self.seen.lock().expect("not poisoned");
        seen.push((values.to_vec(), rows.clone()));
        rows
    }
}

impl CostFunction for Objective<'_, '_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, u: &Self::Param) -> Result<f64, argmin::core::Error> {
        let c = self.calibration;
        let outside: f64 = u
            .iter()
            .map(|&x| (x - x.clamp(0.0, 1.0)).powi(2))
            .sum::<f64>()
            .sqrt();
        // Σ ln(ours / paper)² over Table 1, plus the distance outside the bounds.
        let cost = cost(&self.table_1(&c.values_at(u))) + 10.0 * outside;
        let n = self.evaluations.fetch_add(1, Ordering::Relaxed) + 1;
        let best = {
            let mut b = self.best.lock().expect("not poisoned");
            *b = b.min(cost);
            *b
        };
        (c.progress)(n, best);
        Ok(cost)
    }
}

/// The calibration's tables: Table 1 with residuals, then the To = 0.05 s prediction.
pub fn markdown(f: &Fitted) -> String {
    let cell = |v: Option<f64>, d: usize| v.map_or_else(|| "—".into(), |x| format!("{x:.d$}"));
    let mut s = String::from(
        "| parameter | world's value | search began at | fitted |\n|---|---|---|---|\n",
    );
    for (((name, start), (_, began)), (_, fitted)) in
        f.start.iter().zip(&f.search_start).zip(&f.values)
    {
        s.push_str(&format!(
            "| {name} | {start:e} | {began:e} | {fitted:e} |\n"
        ));
    }
    s.push_str(&format!(
        "\ncost Σ ln(ours/paper)²: {:.4} at the world's values → {:.4} ({} grid points, {} iterations, {} evaluations, {} seeds)\n\n",
        f.start_cost, f.cost, f.grid_points, f.iterations, f.evaluations, f.seeds
    ));
    s.push_str("| Vref (m/s) | paper To 0.1 (mm) | by odometry (mm) | min | max | residual (mm) | ours / paper | by truth (mm) | predicted To 0.05, by odometry (mm) | min | max | by truth | failed |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (a, b) in f.table_1.iter().zip(&f.prediction) {
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            a.vref,
            cell(a.paper_mm, 0),
            cell(a.ours.mean_mm, 1),
            cell(a.ours.min_mm, 1),
            cell(a.ours.max_mm, 1),
            cell(a.residual_mm, 1),
            cell(a.ratio, 2),
            cell(a.ours.truth_mm, 1),
            cell(b.ours.mean_mm, 1),
            cell(b.ours.min_mm, 1),
            cell(b.ours.max_mm, 1),
            cell(b.ours.truth_mm, 1),
            a.ours.failed + b.ours.failed,
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grid_is_every_cell_centre_once() {
        let g = grid_points(2, 3);
        assert_eq!(g.len(), 9);
        let levels = [1.0 / 6.0, 0.5, 5.0 / 6.0];
        for a in levels {
            for b in levels {
                let n = g
                    .iter()
                    .filter(|p| (p[0] - a).abs() < 1e-12 && (p[1] - b).abs() < 1e-12)
                    .count();
                assert_eq!(n, 1, "({a}, {b})");
            }
        }
        assert!(grid_points(4, 0).is_empty());
        assert_eq!(grid_points(4, 4).len(), 256);
    }

    #[test]
    fn parameters_map_the_unit_interval_onto_their_bounds() {
        for p in PARAMETERS {
            assert!(p.lo < p.hi, "{}", p.name);
            assert!(
                (p.value(0.0) - p.lo).abs() <= 1e-12 * p.hi.max(1.0),
                "{}",
                p.name
            );
            assert!(
                (p.value(1.0) - p.hi).abs() <= 1e-12 * p.hi.max(1.0),
                "{}",
                p.name
            );
            assert_eq!(p.value(-3.0), p.value(0.0));
            assert_eq!(p.value(7.0), p.value(1.0));
            let mid = p.value(0.5);
            assert!((p.unit(mid) - 0.5).abs() < 0.02, "{}", p.name);
        }
        assert!(Parameter::by_name("mu_of_the_moon").is_err());
    }

    #[test]
    fn every_parameter_is_a_number_of_dynamics_inside_its_bounds_by_default() {
        let defaults = serde_json::to_value(crate::robot::DynamicsSpec::pioneer_2dx()).unwrap();
        for p in PARAMETERS {
            let v = defaults[p.name]
                .as_f64()
                .unwrap_or_else(|| panic!("{}", p.name));
            assert!((p.lo..=p.hi).contains(&v), "{} = {v}", p.name);
        }
        for name in DEFAULT_FIT {
            assert!(Parameter::by_name(name).is_ok(), "{name}");
        }
    }

    #[test]
    fn the_cost_is_zero_on_the_paper_and_symmetric_in_log_ratio() {
        let row = |q: f64| residual(0.1, 0.1, Some(0.01), &[Some((0.01 * q, 0.0))]);
        assert_eq!(cost(&[row(1.0)]), 0.0);
        assert!((cost(&[row(2.0)]) - cost(&[row(0.5)])).abs() < 1e-12);
        let failed = residual(0.1, 0.1, Some(0.01), &[None]);
        assert_eq!(cost(&[failed]), 25.0);
    }
}
