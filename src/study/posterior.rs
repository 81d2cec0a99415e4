//! `calibrate --uncertainty`: the parameter vectors consistent with Table 1, not only its
//! best point.
//!
//! **The likelihood** says what Table 1 is. Each entry yᵢ is the real robot's max error at
//! one Vref, printed in whole mm, and the model's mᵢ(θ) is ours by odometry at To = 0.1 s.
//! On a log scale, ln yᵢ = ln mᵢ(θ) + εᵢ with εᵢ normal of variance
//!
//! ```text
//! σ² + eᵢ² + (0.5 mm / yᵢ)² / 3
//! ```
//!
//! - σ, the relative spread the paper does not give (the robot's run-to-run repeatability
//!   and what the model cannot represent), is a parameter of the posterior with a
//!   log-uniform prior over 1–30 % ([`SIGMA_PRIOR`]), sampled with the rest;
//!   `--table-sigma S` fixes it instead.
//! - eᵢ, the emulator's held-out RMS log error at that Vref (`emulator.rs`): the sampler
//!   runs on the emulator, and is told how far to trust it.
//! - the last term is the rounding to whole mm, a uniform ±0.5 mm.
//!
//! **The priors** ([`UNCERTAIN`]) are uniform (log-uniform for a scale) over bounds with a
//! source: the fitted firmware numbers over `calibrate`'s justified bounds, the physical
//! constants over their sources' tolerances.
//!
//! **The sampler** is emcee's affine-invariant ensemble (the `hammer-and-sample` crate),
//! seeded walker by walker and run serially, so a seed gives one posterior byte for byte.
//! Diagnostics: split-R̂ over the walkers' traces after burn-in (Gelman et al. 2013) and
//! an effective sample size from the integrated autocorrelation time of the walkers'
//! mean trace (for independent walkers it has their autocorrelation).

use super::emulator::Emulator;
use hammer_and_sample::{
    sample, DifferentialEvolution, MinChainLen, Mixture, Model, Serial, Stretch,
};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// A parameter the posterior is over: a world field, with the prior's bounds and source.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Uncertain {
    /// The world table it is in (`dynamics`, `robot`).
    pub table: &'static str,
    /// Its field.
    pub name: &'static str,
    /// The prior's bounds.
    pub lo: f64,
    /// The prior's upper bound.
    pub hi: f64,
    /// Log-uniform (a scale) or uniform.
    pub log: bool,
    /// Where the bounds come from.
    pub source: &'static str,
}

/// The parameters of the posterior, and their priors.
pub const UNCERTAIN: [Uncertain; 8] = [
    Uncertain {
        table: "dynamics",
        name: "pwm_per_unit",
        lo: 0.005,
        hi: 0.1,
        log: true,
        source: "fitted; calibrate's bounds (the servo chatters above, cannot hold TransAcc below)",
    },
    Uncertain {
        table: "dynamics",
        name: "following_error_limit_counts",
        lo: 1.0,
        hi: 1e4,
        log: true,
        source: "fitted; one count to 13 cm of wheel travel",
    },
    Uncertain {
        table: "dynamics",
        name: "coulomb_friction_nm",
        lo: 0.0,
        hi: 0.3,
        log: false,
        source:
            "fitted; 0 to a tenth of the stall torque (≈ 0.1 N·m from the motor's no-load current)",
    },
    Uncertain {
        table: "robot",
        name: "mass_kg",
        lo: 12.8,
        hi: 14.2,
        log: false,
        source: "9 kg P2DX ± 0.5 kg (payload, batteries) + 4.5 kg LMS200 ± 0.2 kg",
    },
    Uncertain {
        table: "dynamics",
        name: "tyre_stiffness_n_s_per_m",
        lo: 300.0,
        hi: 3000.0,
        log: true,
        source: "ODE/Gazebo force-dependent slip: 1000 N·s/m ×/÷ 3.3 (pneumatic to solid rubber)",
    },
    Uncertain {
        table: "dynamics",
        name: "caster_rolling_coeff",
        lo: 0.02,
        hi: 0.05,
        log: false,
        source: "a small hard caster on a hard floor, 0.02–0.05",
    },
    Uncertain {
        table: "dynamics",
        name: "stall_torque_nm",
        lo: 2.4,
        hi: 3.2,
        log: false,
        source: "0.2 N·m × 19.7 × 70 % ≈ 2.8 N·m, ± 15 % (motor and gearbox efficiency)",
    },
    Uncertain {
        table: "dynamics",
        name: "no_load_speed_rad_s",
        lo: 29.0,
        hi: 35.0,
        log: false,
        source: "≈ 6000 rpm / 19.7 ≈ 32 rad/s, ± 10 %",
    },
];

/// The prior of σ, the relative spread of Table 1 about the model: log-uniform over these.
pub const SIGMA_PRIOR: (f64, f64) = (0.01, 0.30);

impl Uncertain {
    /// The value at `u` of the unit interval.
    pub fn value(&self, u: f64) -> f64 {
        if self.log {
            (self.lo.ln() + u * (self.hi.ln() - self.lo.ln())).exp()
        } else {
            self.lo + u * (self.hi - self.lo)
        }
    }
}

/// The likelihood of Table 1 on the emulator, with uniform priors: what is sampled.
pub struct TableModel<'a> {
    /// The surface of ln(max error, mm) per Table 1 Vref.
    pub emulator: &'a Emulator,
    /// ln of Table 1's entries, mm.
    pub observed: Vec<f64>,
    /// The rounding's variance on the log scale, per entry.
    pub rounding: Vec<f64>,
    /// σ fixed (`--table-sigma`), or sampled as the last coordinate (ln σ).
    pub fixed_sigma: Option<f64>,
    /// The prior's support beyond the bounds: whether the world loads with the
    /// parameters at these unit coordinates (a servo the loader refuses is not the robot
    /// that measured Table 1).
    pub admissible: Option<Admissible<'a>>,
}

/// Whether parameters at unit coordinates are in the prior's support.
pub type Admissible<'a> = &'a (dyn Fn(&[f64]) -> bool + Sync);

impl TableModel<'_> {
    /// The model of Table 1 (`table_mm`: the paper's entries, mm).
    pub fn new<'e>(
        emulator: &'e Emulator,
        table_mm: &[f64],
        fixed_sigma: Option<f64>,
    ) -> TableModel<'e> {
        TableModel {
            emulator,
            observed: table_mm.iter().map(|y| y.ln()).collect(),
            rounding: table_mm.iter().map(|y| (0.5 / y).powi(2) / 3.0).collect(),
            fixed_sigma,
            admissible: None,
        }
    }

    /// Coordinates sampled: the parameters' unit coordinates, and ln σ unless fixed.
    pub fn dimension(&self) -> usize {
        UNCERTAIN.len() + usize::from(self.fixed_sigma.is_none())
    }

    /// σ at a state, if the state is inside the prior's support.
    pub fn sigma(&self, state: &[f64]) -> Option<f64> {
        let inside = state[..UNCERTAIN.len()]
            .iter()
            .all(|u| (0.0..=1.0).contains(u));
        let sigma = match self.fixed_sigma {
            Some(s) => s,
            None => {
                let ln = state[UNCERTAIN.len()];
                (SIGMA_PRIOR.0.ln()..=SIGMA_PRIOR.1.ln())
                    .contains(&ln)
                    .then(|| ln.exp())?
            }
        };
        inside.then_some(sigma)
    }
}

impl Model for TableModel<'_> {
    type Params = Vec<f64>;

    fn log_prob(&self, state: &Vec<f64>) -> f64 {
        let Some(sigma) = self.sigma(state) else {
            return f64::NEG_INFINITY;
        };
        if let Some(admissible) = self.admissible {
            if !admissible(&state[..UNCERTAIN.len()]) {
                return f64::NEG_INFINITY;
            }
        }
        let modelled = self.emulator.predict(&state[..UNCERTAIN.len()]);
        let mut log_l = 0.0;
        for (((y, m), e), r) in self
            .observed
            .iter()
            .zip(&modelled)
            .zip(&self.emulator.held_out_rms)
            .zip(&self.rounding)
        {
            let var = sigma * sigma + e * e + r;
            log_l -= 0.5 * ((y - m).powi(2) / var + var.ln());
        }
        log_l
    }
}

/// How the ensemble is run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SamplerSettings {
    /// Walkers (even, at least twice the dimension).
    pub walkers: usize,
    /// Steps of every walker; the first half is burn-in.
    pub steps: usize,
    /// Samples kept in the file, evenly over the chain after burn-in.
    pub kept: usize,
    /// The seed of the walkers' starts and moves.
    pub seed: u64,
}

/// One parameter's posterior summary and diagnostics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Marginal {
    /// `table.name`, or `sigma`.
    pub name: String,
    /// 5 %, 50 % and 95 % quantiles, in the field's unit.
    pub quantiles: [f64; 3],
    /// The 90 % interval's width over the prior's, on the sampled (unit) scale.
    pub width_over_prior: f64,
    /// Split-R̂ over the walkers.
    pub r_hat: f64,
    /// Effective sample size after burn-in; `None` where the chain is too short for an
    /// estimate of its autocorrelation time.
    pub ess: Option<f64>,
}

/// The sampled posterior.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Chain {
    /// The kept samples: each the parameters' values (in [`UNCERTAIN`]'s order) then σ.
    pub samples: Vec<Vec<f64>>,
    /// Marginals of every parameter, then σ.
    pub marginals: Vec<Marginal>,
    /// Correlations between the sampled coordinates (parameters, then ln σ if sampled).
    pub correlations: Vec<Vec<f64>>,
    /// Accepted moves over all moves.
    pub acceptance: f64,
}

/// Samples `model` as `settings` say.
pub fn run(model: &TableModel<'_>, settings: SamplerSettings) -> Chain {
    let dims = model.dimension();
    let walkers = settings.walkers.max(2 * dims).next_multiple_of(2);
    // Starts drawn from the prior, one seeded stream per walker.
    let starts = (0..walkers).map(|w| {
        let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
        rng.set_stream(w as u64 + 1);
        // A start the prior excludes is drawn again (at most 1000 times).
        let mut state: Vec<f64> = (0..UNCERTAIN.len()).map(|_| rng.random()).collect();
        for _ in 0..1000 {
            if model.admissible.is_none_or(|a| a(&state)) {
                break;
            }
            state = (0..UNCERTAIN.len()).map(|_| rng.random()).collect();
        }
        if model.fixed_sigma.is_none() {
            let (lo, hi) = (SIGMA_PRIOR.0.ln(), SIGMA_PRIOR.1.ln());
            state.push(lo + rng.random::<f64>() * (hi - lo));
        }
        (state, rng)
    });
    let steps = settings.steps.max(4);
    // emcee's advice for more than a few dimensions: mostly differential-evolution moves
    // (γ = 2.38/√(2d), Nelson et al. 2013), with stretch moves among them.
    let moves = Mixture::from((
        (
            DifferentialEvolution::new(2.38 / (2.0 * dims as f64).sqrt(), 1e-5),
            4,
        ),
        (Stretch::default(), 1),
    ));
    let (chain, accepted) = sample(model, &moves, starts, MinChainLen(walkers * steps), Serial);
    // chain[step · walkers + walker]; the first half is burn-in.
    let burn = steps / 2;
    let trace = |w: usize, d: usize| -> Vec<f64> {
        (burn..steps).map(|s| chain[s * walkers + w][d]).collect()
    };
    let after: Vec<&Vec<f64>> = chain[burn * walkers..].iter().collect();
    let stride = (after.len() / settings.kept.max(1)).max(1);
    let physical = |state: &[f64]| -> Vec<f64> {
        let mut v: Vec<f64> = UNCERTAIN
            .iter()
            .zip(state)
            .map(|(p, u)| p.value(*u))
            .collect();
        v.push(model.sigma(state).unwrap_or(f64::NAN));
        v
    };
    let samples: Vec<Vec<f64>> = after.iter().step_by(stride).map(|s| physical(s)).collect();
    let mut marginals = Vec::new();
    for d in 0..dims {
        let traces: Vec<Vec<f64>> = (0..walkers).map(|w| trace(w, d)).collect();
        let name = UNCERTAIN.get(d).map_or_else(
            || "sigma".to_string(),
            |p| format!("{}.{}", p.table, p.name),
        );
        let mut unit: Vec<f64> = traces.iter().flatten().copied().collect();
        unit.sort_by(f64::total_cmp);
        let prior_width = if d < UNCERTAIN.len() {
            1.0
        } else {
            SIGMA_PRIOR.1.ln() - SIGMA_PRIOR.0.ln()
        };
        let to_value = |u: f64| UNCERTAIN.get(d).map_or_else(|| u.exp(), |p| p.value(u));
        let q = |p: f64| quantile(&unit, p);
        marginals.push(Marginal {
            name,
            quantiles: [to_value(q(0.05)), to_value(q(0.5)), to_value(q(0.95))],
            width_over_prior: (q(0.95) - q(0.05)) / prior_width,
            r_hat: split_r_hat(&traces),
            ess: effective_sample_size(&traces),
        });
    }
    if let Some(s) = model.fixed_sigma {
        marginals.push(Marginal {
            name: "sigma".into(),
            quantiles: [s; 3],
            width_over_prior: 0.0,
            r_hat: 1.0,
            ess: None,
        });
    }
    Chain {
        samples,
        marginals,
        correlations: correlations(&after, dims),
        acceptance: accepted as f64 / (walkers * steps) as f64,
    }
}

/// The `p` quantile of `sorted` (linear between order statistics).
pub fn quantile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let at = p * (sorted.len() - 1) as f64;
    let (i, frac) = (at.floor() as usize, at.fract());
    let next = sorted[(i + 1).min(sorted.len() - 1)];
    sorted[i] + frac * (next - sorted[i])
}

/// Bootstrap standard errors of the 5, 50 and 95 % quantiles (200 resamples).
pub fn bootstrap_se(draws: &[f64], rng: &mut ChaCha8Rng) -> [f64; 3] {
    if draws.len() < 2 {
        return [f64::NAN; 3];
    }
    let mut stats: [Vec<f64>; 3] = Default::default();
    for _ in 0..200 {
        let mut r: Vec<f64> = (0..draws.len())
            .map(|_| draws[rng.random_range(0..draws.len())])
            .collect();
        r.sort_by(f64::total_cmp);
        for (k, p) in [0.05, 0.5, 0.95].into_iter().enumerate() {
            stats[k].push(quantile(&r, p));
        }
    }
    stats.map(|s| {
        let mean = s.iter().sum::<f64>() / s.len() as f64;
        (s.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (s.len() - 1) as f64).sqrt()
    })
}

/// A band's log-variance split over `runs` (each its parameter values, in `names`'
/// order, its σ and its max error): σ's share E(σ²) over the total, then each
/// parameter's first-order correlation ratio η² = Var(E(ln m | θᵢ)) / Var(ln m) over four
/// quantile bins of the runs, scaled to the model's part; largest first. Empty below 8
/// runs, too few for four bins.
pub fn variance_shares(names: &[String], runs: &[(&[f64], f64, f64)]) -> Vec<(String, f64)> {
    if runs.len() < 8 {
        return Vec::new();
    }
    let variance = |x: &[f64]| {
        let mean = x.iter().sum::<f64>() / x.len() as f64;
        x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / x.len() as f64
    };
    let logs: Vec<f64> = runs.iter().map(|(_, _, m)| m.ln()).collect();
    let var = variance(&logs);
    let sigma2 = runs.iter().map(|(_, s, _)| s * s).sum::<f64>() / runs.len() as f64;
    let total = var + sigma2;
    let mut out = vec![("sigma".to_string(), sigma2 / total)];
    for (d, name) in names.iter().enumerate() {
        let mut order: Vec<usize> = (0..runs.len()).collect();
        order.sort_by(|&a, &b| runs[a].0[d].total_cmp(&runs[b].0[d]));
        let means: Vec<f64> = order
            .chunks(runs.len().div_ceil(4))
            .map(|c| c.iter().map(|&k| logs[k]).sum::<f64>() / c.len() as f64)
            .collect();
        let eta2 = if var > 0.0 {
            variance(&means) / var
        } else {
            0.0
        };
        out.push((name.clone(), eta2 * var / total));
    }
    out.sort_by(|a, b| b.1.total_cmp(&a.1));
    out
}

/// Split-R̂: each trace cut in two halves, the halves as chains.
pub fn split_r_hat(traces: &[Vec<f64>]) -> f64 {
    let halves: Vec<&[f64]> = traces
        .iter()
        .flat_map(|t| {
            let (a, b) = t.split_at(t.len() / 2);
            [a, &b[..a.len()]]
        })
        .collect();
    let n = halves[0].len() as f64;
    let means: Vec<f64> = halves.iter().map(|h| h.iter().sum::<f64>() / n).collect();
    let grand = means.iter().sum::<f64>() / means.len() as f64;
    let m = means.len() as f64;
    let between = n / (m - 1.0) * means.iter().map(|x| (x - grand).powi(2)).sum::<f64>();
    let within = halves
        .iter()
        .zip(&means)
        .map(|(h, mean)| h.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0))
        .sum::<f64>()
        / m;
    if within == 0.0 {
        return 1.0;
    }
    (((n - 1.0) / n * within + between / n) / within).sqrt()
}

/// Walkers × steps over the integrated autocorrelation time of the walkers' mean trace
/// (`None` where the trace is too short for `hammer-and-sample`'s estimate).
pub fn effective_sample_size(traces: &[Vec<f64>]) -> Option<f64> {
    let steps = traces[0].len();
    let mean: Vec<f64> = (0..steps)
        .map(|s| traces.iter().map(|t| t[s]).sum::<f64>() / traces.len() as f64)
        .collect();
    hammer_and_sample::auto_corr_time(mean.iter().copied(), None, Some(20))
        .map(|tau| (traces.len() * steps) as f64 / tau.max(1.0))
}

fn correlations(states: &[&Vec<f64>], dims: usize) -> Vec<Vec<f64>> {
    let n = states.len() as f64;
    let mean: Vec<f64> = (0..dims)
        .map(|d| states.iter().map(|s| s[d]).sum::<f64>() / n)
        .collect();
    let cov = |a: usize, b: usize| {
        states
            .iter()
            .map(|s| (s[a] - mean[a]) * (s[b] - mean[b]))
            .sum::<f64>()
            / n
    };
    (0..dims)
        .map(|a| {
            (0..dims)
                .map(|b| cov(a, b) / (cov(a, a) * cov(b, b)).sqrt())
                .collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_r_hat_is_one_for_agreeing_chains_and_large_for_disagreeing_ones() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let agree: Vec<Vec<f64>> = (0..8)
            .map(|_| (0..500).map(|_| rng.random::<f64>()).collect())
            .collect();
        assert!((split_r_hat(&agree) - 1.0).abs() < 0.02);
        let apart: Vec<Vec<f64>> = (0..8)
            .map(|w| (0..500).map(|_| rng.random::<f64>() + w as f64).collect())
            .collect();
        assert!(split_r_hat(&apart) > 2.0);
    }

    #[test]
    fn a_band_that_one_parameter_makes_is_that_parameters_share() {
        // ln m = 2·θ₀ exactly, θ₁ irrelevant, σ = 0: θ₀'s η² is near 1 (four bins of a
        // linear trend keep 15/16 of its variance), θ₁'s near 0.
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let values: Vec<[f64; 2]> = (0..400).map(|_| [rng.random(), rng.random()]).collect();
        let runs: Vec<(&[f64], f64, f64)> = values
            .iter()
            .map(|v| (v.as_slice(), 0.0, (2.0 * v[0]).exp()))
            .collect();
        let names = ["a".to_string(), "b".to_string()];
        let shares = variance_shares(&names, &runs);
        let share = |n: &str| shares.iter().find(|(m, _)| m == n).unwrap().1;
        assert!((share("a") - 15.0 / 16.0).abs() < 0.03, "{shares:?}");
        assert!(share("b") < 0.03 && share("sigma") == 0.0, "{shares:?}");
        assert!(variance_shares(&names, &runs[..7]).is_empty());
    }

    #[test]
    fn quantiles_interpolate_between_order_statistics() {
        let v = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(quantile(&v, 0.5), 3.0);
        assert_eq!(quantile(&v, 0.0), 1.0);
        assert_eq!(quantile(&v, 1.0), 5.0);
        assert!((quantile(&v, 0.05) - 1.2).abs() < 1e-12);
    }

    #[test]
    fn on_a_flat_surface_the_posterior_is_the_prior_and_sigma_is_what_the_table_says() {
        // An emulator whose every output is ln 10 mm, exactly: the parameters are not
        // pinned at all, and with Table 1 all 10 mm, σ falls to its prior's low end.
        let emulator = Emulator::constant(&[10f64.ln(); 8]);
        let model = TableModel::new(&emulator, &[10.0; 8], None);
        let settings = SamplerSettings {
            walkers: 48,
            steps: 3000,
            kept: 500,
            seed: 5,
        };
        let chain = run(&model, settings);
        for m in &chain.marginals[..UNCERTAIN.len()] {
            assert!(m.width_over_prior > 0.7, "{m:?}");
            assert!(m.r_hat < 1.1, "{m:?}");
        }
        let sigma = chain.marginals.last().unwrap();
        assert!(sigma.quantiles[1] < 0.05, "{sigma:?}");
        // Same seed, same chain.
        let json = |c: &Chain| serde_json::to_string(c).unwrap();
        assert_eq!(json(&run(&model, settings)), json(&chain));
    }
}
