//! `calibrate --uncertainty` end to end: real runs over a design, the emulator, the
//! posterior on it, then real runs at posterior samples for the bands.
//!
//! The bands are the posterior predictive: each sample's max error from a real run of the
//! physics plant (never the emulator), times exp(σ·z) for that sample's σ, so a band is
//! what the stated likelihood and priors say a new measurement would be. Their 5, 50 and
//! 95 % quantiles carry Monte Carlo standard errors (a seeded bootstrap over the
//! samples). Nothing is fitted at To = 0.05 s: it is run at the same samples.
//!
//! Sensitivities split each band's log-variance: σ's share is E(σ²) over the total, and
//! each parameter's the first-order correlation ratio η² = Var(E(ln m | θᵢ)) / Var(ln m)
//! of the model's log error on that parameter (four quantile bins of the samples), scaled
//! to the model's share. A first-order split need not sum to the whole: the rest is the
//! parameters' interactions and the bins' noise.

use super::emulator::{latin_hypercube, Emulator, EmulatorError};
use super::grid::GridPoint;
use super::paper::TABLE_1;
use super::posterior::{self, Chain, SamplerSettings, TableModel, Uncertain, UNCERTAIN};
use super::sweep::{Setting, Study};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// What an uncertainty calibration runs.
pub struct Uncertainty<'a> {
    /// The circle world's name, as the study names it.
    pub world_name: String,
    /// The world file's TOML text.
    pub world_text: String,
    /// The names the world may use.
    pub registry: std::sync::Arc<crate::registry::Registry>,
    /// `--set` values applied before the sampled ones.
    pub sets: Vec<Setting>,
    /// Design points the emulator is fitted on.
    pub design: usize,
    /// Design points held out to measure it.
    pub held_out: usize,
    /// The ensemble sampler's settings (its seed is the calibration's).
    pub sampler: SamplerSettings,
    /// Posterior samples run for the bands.
    pub samples: usize,
    /// σ fixed (`--table-sigma`), or sampled.
    pub table_sigma: Option<f64>,
    /// The thread pool the runs go on.
    pub pool: &'a rayon::ThreadPool,
    /// Told what is being done.
    pub progress: &'a (dyn Fn(&str) + Sync),
}

/// One band: a Table 1 Vref at one To, over the posterior samples.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Band {
    /// Sample time, s.
    pub to: f64,
    /// Reference speed, m/s.
    pub vref: f64,
    /// Table 1's entry, mm (at To = 0.1 s).
    pub paper_mm: Option<f64>,
    /// The predictive band's 5, 50 and 95 % quantiles of the max error, mm.
    pub band_mm: [f64; 3],
    /// Their Monte Carlo standard errors, mm.
    pub standard_error_mm: [f64; 3],
    /// Whether Table 1's entry is inside the 5–95 % band.
    pub inside: Option<bool>,
    /// Sample runs that measured no max error.
    pub failed: usize,
    /// Shares of the band's log-variance: (parameter or `sigma`, share), largest first.
    pub shares: Vec<(String, f64)>,
}

/// What `calibrate --uncertainty` writes to posterior.json.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PosteriorFile {
    /// The tracksim version that wrote it.
    pub tracksim: String,
    /// The world calibrated on.
    pub world: String,
    /// The seed of the design, the sampler and the bands.
    pub seed: u64,
    /// The likelihood, in words.
    pub likelihood: String,
    /// The parameters: world fields and their priors' bounds.
    pub parameters: Vec<PriorOf>,
    /// σ's prior bounds (log-uniform), or the value `--table-sigma` fixed.
    pub sigma_prior: (f64, f64),
    /// σ as `--table-sigma` fixed it.
    pub table_sigma: Option<f64>,
    /// The emulator and its held-out error.
    pub emulator: Emulator,
    /// Design points whose runs did not measure a max error at every Vref.
    pub design_failed: usize,
    /// The sampler's settings.
    pub sampler: SamplerSettings,
    /// The posterior: samples, marginals with R̂ and ESS, correlations.
    pub chain: Chain,
    /// Predictive bands from real runs at posterior samples, To = 0.1 and 0.05 s.
    pub bands: Vec<Band>,
}

/// A parameter as posterior.json names it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PriorOf {
    /// `table.name`.
    pub field: String,
    /// Bounds.
    pub bounds: (f64, f64),
    /// Log-uniform or uniform.
    pub log: bool,
    /// The bounds' source.
    pub source: String,
}

/// Why an uncertainty calibration failed.
#[derive(Debug, thiserror::Error)]
pub enum UncertaintyError {
    /// The world does not load with a design point's values.
    #[error("the world does not load: {0}")]
    World(String),
    /// Too few design points ran through.
    #[error(transparent)]
    Emulator(#[from] EmulatorError),
}

fn field(p: &Uncertain) -> String {
    format!("{}.{}", p.table, p.name)
}

impl Uncertainty<'_> {
    fn study(&self, values: &[f64]) -> Study {
        let mut sets = self.sets.clone();
        for (p, v) in UNCERTAIN.iter().zip(values) {
            sets.push((p.table.into(), p.name.into(), format!("{v:e}")));
        }
        Study {
            world_name: self.world_name.clone(),
            world_text: self.world_text.clone(),
            sets,
            registry: self.registry.clone(),
        }
    }

    /// Max errors by odometry, mm, of the circle at every Table 1 Vref for each of
    /// `values` (parameter values) at `to`, seed `seed(k)` for the k-th.
    fn runs(
        &self,
        values: &[Vec<f64>],
        to: f64,
        seed: impl Fn(usize) -> u64 + Sync,
    ) -> Vec<Vec<Option<f64>>> {
        let jobs: Vec<(usize, f64)> = (0..values.len())
            .flat_map(|k| TABLE_1.iter().map(move |&(vref, _)| (k, vref)))
            .collect();
        let done = std::sync::atomic::AtomicUsize::new(0);
        let flat: Vec<Option<f64>> = self.pool.install(|| {
            jobs.par_iter()
                .map(|&(k, vref)| {
                    let point =
                        GridPoint::table_1(format!("uncertainty-{k}-v{vref}"), vref, to, seed(k));
                    // A world refused with these values (a servo it cannot hold) is
                    // a failed point, outside the prior's support.
                    let world = self.study(&values[k]).world(&point).ok()?;
                    let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                    if n.is_multiple_of(64) {
                        (self.progress)(&format!("To {to} s: run {n} of {}", jobs.len()));
                    }
                    crate::run::run(&world)
                        .ok()
                        .and_then(|o| o.report.metrics.max_error_m)
                        .map(|m| 1e3 * m)
                })
                .collect()
        });
        flat.chunks(TABLE_1.len()).map(<[_]>::to_vec).collect()
    }

    /// The design's real runs, and the emulator fitted on them.
    fn emulator(&self) -> Result<(Emulator, usize), UncertaintyError> {
        let mut rng = ChaCha8Rng::seed_from_u64(self.sampler.seed);
        let units = latin_hypercube(self.design + self.held_out, UNCERTAIN.len(), &mut rng);
        let values: Vec<Vec<f64>> = units
            .iter()
            .map(|u| UNCERTAIN.iter().zip(u).map(|(p, u)| p.value(*u)).collect())
            .collect();
        let errors = self.runs(&values, 0.1, |_| 0);
        let complete: Vec<(Vec<f64>, Vec<f64>)> = units
            .into_iter()
            .zip(errors)
            .filter_map(|(u, e)| {
                let logs: Option<Vec<f64>> = e.iter().map(|m| m.map(f64::ln)).collect();
                logs.map(|l| (u, l))
            })
            .collect();
        let failed = self.design + self.held_out - complete.len();
        let cut = (complete.len() * self.design / (self.design + self.held_out).max(1)).max(1);
        let (train, test) = complete.split_at(cut.min(complete.len()));
        Ok((Emulator::fit(train, test)?, failed))
    }

    /// Everything: design, emulator, posterior, bands.
    pub fn run(&self) -> Result<PosteriorFile, UncertaintyError> {
        // The world with the `--set` values alone: an error there is the user's, and
        // found before any run (a design point the loader refuses is only a failed point).
        let base = self
            .study(&[])
            .world(&GridPoint::table_1("uncertainty".into(), 0.1, 0.1, 0))
            .map_err(UncertaintyError::World)?;
        (self.progress)("design runs");
        let (emulator, design_failed) = self.emulator()?;
        (self.progress)("sampling the posterior on the emulator");
        let table_mm: Vec<f64> = TABLE_1.iter().map(|(_, e)| e * 1e3).collect();
        let (robot, dynamics, dt) = (*base.robot(), *base.dynamics(), base.dt());
        let admissible = move |u: &[f64]| {
            let (mut r, mut d) = (robot, dynamics);
            for (p, u) in UNCERTAIN.iter().zip(u) {
                set(&mut r, &mut d, p.name, p.value(*u));
            }
            crate::plant::servo_stability::unstable(&r, &d, dt).is_none()
        };
        let mut model = TableModel::new(&emulator, &table_mm, self.table_sigma);
        model.admissible = Some(&admissible);
        let chain = posterior::run(&model, self.sampler);
        let stride = (chain.samples.len() / self.samples.max(1)).max(1);
        let picked: Vec<Vec<f64>> = chain
            .samples
            .iter()
            .step_by(stride)
            .take(self.samples.max(1))
            .cloned()
            .collect();
        let mut bands = Vec::new();
        for to in [0.1, 0.05] {
            let params: Vec<Vec<f64>> = picked
                .iter()
                .map(|s| s[..UNCERTAIN.len()].to_vec())
                .collect();
            let runs = self.runs(&params, to, |k| k as u64);
            bands.extend(bands_of(to, &picked, &runs, self.sampler.seed));
        }
        Ok(PosteriorFile {
            tracksim: env!("CARGO_PKG_VERSION").into(),
            world: self.world_name.clone(),
            seed: self.sampler.seed,
            likelihood: "ln(Table 1, mm) ~ Normal(ln(ours by odometry, To = 0.1 s, mm), \
                         σ² + emulator's held-out RMS² + (0.5 mm / entry)² / 3)"
                .into(),
            parameters: UNCERTAIN
                .iter()
                .map(|p| PriorOf {
                    field: field(p),
                    bounds: (p.lo, p.hi),
                    log: p.log,
                    source: p.source.into(),
                })
                .collect(),
            sigma_prior: posterior::SIGMA_PRIOR,
            table_sigma: self.table_sigma,
            emulator,
            design_failed,
            sampler: self.sampler,
            chain,
            bands,
        })
    }
}

/// The bands at `to` from the sample runs `runs[k][vref]` (mm) at the `samples` (values
/// then σ).
fn bands_of(to: f64, samples: &[Vec<f64>], runs: &[Vec<Option<f64>>], seed: u64) -> Vec<Band> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(if to == 0.1 { 1001 } else { 1002 });
    TABLE_1
        .iter()
        .enumerate()
        .map(|(i, &(vref, paper))| {
            let mut draws = Vec::new();
            let mut kept: Vec<(&Vec<f64>, f64)> = Vec::new();
            for (s, r) in samples.iter().zip(runs) {
                let z: f64 = StandardNormal.sample(&mut rng);
                if let Some(m) = r[i] {
                    let sigma = s[UNCERTAIN.len()];
                    draws.push(m * (sigma * z).exp());
                    kept.push((s, m));
                }
            }
            let mut sorted = draws.clone();
            sorted.sort_by(f64::total_cmp);
            let band_mm = [0.05, 0.5, 0.95].map(|p| posterior::quantile(&sorted, p));
            let standard_error_mm = posterior::bootstrap_se(&draws, &mut rng);
            let paper_mm = (to == 0.1).then_some(paper * 1e3);
            Band {
                to,
                vref,
                paper_mm,
                band_mm,
                standard_error_mm,
                inside: paper_mm.map(|p| band_mm[0] <= p && p <= band_mm[2]),
                failed: samples.len() - draws.len(),
                shares: shares(&kept),
            }
        })
        .collect()
}

/// The band's log-variance split (module docs): σ's share, then each parameter's η².
fn shares(kept: &[(&Vec<f64>, f64)]) -> Vec<(String, f64)> {
    let names: Vec<String> = UNCERTAIN.iter().map(field).collect();
    let runs: Vec<(&[f64], f64, f64)> = kept
        .iter()
        .map(|(s, m)| (&s[..UNCERTAIN.len()], s[UNCERTAIN.len()], *m))
        .collect();
    posterior::variance_shares(&names, &runs)
}

/// calibration.md: the posterior's intervals and diagnostics, what Table 1 cannot pin
/// down, the correlations, the emulator's error and the bands.
pub fn markdown(f: &PosteriorFile) -> String {
    let mut s = format!(
        "# Table 1's posterior ({} world, seed {})\n\nLikelihood: {}. Priors: uniform \
         (log-uniform for a scale) over the bounds below; σ log-uniform over {}–{} %{}.\n\n",
        f.world,
        f.seed,
        f.likelihood,
        f.sigma_prior.0 * 100.0,
        f.sigma_prior.1 * 100.0,
        f.table_sigma
            .map_or_else(String::new, |s| format!(" (here fixed at {s})")),
    );
    s += "| parameter | prior | 5 % | 50 % | 95 % | 90 % width / prior's | R̂ | ESS |\n|---|---|---|---|---|---|---|---|\n";
    let prior = |name: &str| {
        f.parameters.iter().find(|p| p.field == name).map_or_else(
            || format!("{}–{} (log)", f.sigma_prior.0, f.sigma_prior.1),
            |p| {
                format!(
                    "{:e}–{:e}{}",
                    p.bounds.0,
                    p.bounds.1,
                    if p.log { " (log)" } else { "" }
                )
            },
        )
    };
    for m in &f.chain.marginals {
        s += &format!(
            "| {} | {} | {:.4e} | {:.4e} | {:.4e} | {:.2} | {:.3} | {} |\n",
            m.name,
            prior(&m.name),
            m.quantiles[0],
            m.quantiles[1],
            m.quantiles[2],
            m.width_over_prior,
            m.r_hat,
            m.ess.map_or_else(|| "—".into(), |e| format!("{e:.0}"))
        );
    }
    let loose: Vec<&str> = f
        .chain
        .marginals
        .iter()
        .filter(|m| m.width_over_prior > 0.7)
        .map(|m| m.name.as_str())
        .collect();
    s += &format!(
        "\nNot pinned down by Table 1 (90 % interval over 70 % of the prior's): {}.\n\n",
        if loose.is_empty() {
            "none".to_string()
        } else {
            loose.join(", ")
        }
    );
    s += &correlations_md(f);
    s += &format!(
        "Emulator: a {} on {} design runs, {} held out ({} failed); held-out RMS of \
         ln(real/emulated) per Vref: {}. Length scales per parameter (unit coordinates; \
         long: the errors hardly vary with it): {}. Acceptance {:.3}.\n\n",
        f.emulator.kind,
        f.emulator.fitted_on,
        f.emulator.held_out,
        f.design_failed,
        f.emulator
            .held_out_rms
            .iter()
            .map(|e| format!("{e:.3}"))
            .collect::<Vec<_>>()
            .join(", "),
        UNCERTAIN
            .iter()
            .zip(&f.emulator.length_scales)
            .map(|(p, l)| format!("{} {l:.2}", p.name))
            .collect::<Vec<_>>()
            .join(", "),
        f.chain.acceptance
    );
    s + &bands_md(&f.bands)
}

fn correlations_md(f: &PosteriorFile) -> String {
    let names: Vec<&str> = f.chain.marginals.iter().map(|m| m.name.as_str()).collect();
    let mut pairs = Vec::new();
    for (a, row) in f.chain.correlations.iter().enumerate() {
        for (b, r) in row.iter().enumerate().skip(a + 1) {
            if r.abs() >= 0.3 {
                pairs.push(format!("{} ~ {}: {r:+.2}", names[a], names[b]));
            }
        }
    }
    format!(
        "Correlations (sampled scale) of |r| ≥ 0.3: {}.\n\n",
        if pairs.is_empty() {
            "none".to_string()
        } else {
            pairs.join("; ")
        }
    )
}

fn bands_md(bands: &[Band]) -> String {
    let mut s = String::from(
        "Posterior predictive bands of the max error by odometry (real runs at posterior samples, \
         each with its σ's spread), mm:\n\n| To (s) | Vref (m/s) | paper | 5 % | 50 % | 95 % | \
         MC s.e. (5/50/95) | inside | failed | largest shares |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for b in bands {
        let shares: Vec<String> = b
            .shares
            .iter()
            .take(3)
            .map(|(n, v)| format!("{n} {:.0} %", v * 100.0))
            .collect();
        s += &format!(
            "| {} | {} | {} | {:.1} | {:.1} | {:.1} | {:.1}/{:.1}/{:.1} | {} | {} | {} |\n",
            b.to,
            b.vref,
            b.paper_mm.map_or_else(|| "—".into(), |p| format!("{p:.0}")),
            b.band_mm[0],
            b.band_mm[1],
            b.band_mm[2],
            b.standard_error_mm[0],
            b.standard_error_mm[1],
            b.standard_error_mm[2],
            b.inside.map_or("—", |i| if i { "yes" } else { "no" }),
            b.failed,
            shares.join(", ")
        );
    }
    s + "\nShares: σ's is E[σ²] over the band's log-variance; a parameter's, its first-order \
         correlation ratio η² over four quantile bins of the samples, scaled to the model's part.\n"
}

/// Sets the field `name` of [`UNCERTAIN`] to `value` in the robot or its drive train.
fn set(
    robot: &mut crate::robot::RobotSpec,
    dynamics: &mut crate::robot::DynamicsSpec,
    name: &str,
    value: f64,
) {
    match name {
        "mass_kg" => robot.mass_kg = value,
        "pwm_per_unit" => dynamics.pwm_per_unit = value,
        "following_error_limit_counts" => dynamics.following_error_limit_counts = value,
        "coulomb_friction_nm" => dynamics.coulomb_friction_nm = value,
        "tyre_stiffness_n_s_per_m" => dynamics.tyre_stiffness_n_s_per_m = value,
        "caster_rolling_coeff" => dynamics.caster_rolling_coeff = value,
        "stall_torque_nm" => dynamics.stall_torque_nm = value,
        "no_load_speed_rad_s" => dynamics.no_load_speed_rad_s = value,
        other => unreachable!("`{other}` is not a parameter of UNCERTAIN"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_uncertain_parameter_is_set_where_the_world_file_has_it() {
        let (mut robot, mut dynamics) = (
            crate::robot::RobotSpec::pioneer_2dx(),
            crate::robot::DynamicsSpec::pioneer_2dx(),
        );
        for (k, p) in UNCERTAIN.iter().enumerate() {
            set(&mut robot, &mut dynamics, p.name, 1000.0 + k as f64);
        }
        let tables = serde_json::json!({
            "robot": serde_json::to_value(robot).unwrap(),
            "dynamics": serde_json::to_value(dynamics).unwrap(),
        });
        for (k, p) in UNCERTAIN.iter().enumerate() {
            assert_eq!(tables[p.table][p.name], 1000.0 + k as f64, "{}", p.name);
        }
    }
}
