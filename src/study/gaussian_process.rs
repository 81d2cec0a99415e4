//! Gaussian-process regression of several outputs over one design: the surface
//! `calibrate --uncertainty` samples its posterior on (`emulator.rs`).
//!
//! Each output y_o (normalised to zero mean and unit variance over the design) is a GP
//! with a Matérn 5/2 kernel, k(x, x') = s_o²·(1 + √5·r + 5r²/3)·e^(−√5·r) with
//! r² = Σ_d ((x_d − x'_d)/ℓ_d)², plus white noise η_o. The length scales ℓ are shared by
//! the outputs (the eight max errors of one circle at eight speeds vary with the same
//! parameters, on the same scales), so one kernel row serves all eight predictions: the
//! sampler evaluates the surface 10⁶ times. The signal s_o² and the noise η_o are each
//! output's own. The noise is estimated, not a fixed nugget, because the simulator is
//! not smooth on the finest scale (encoder counts, the servo's integer units, a circle
//! that is lost or kept): an interpolating GP would chase that roughness.
//!
//! The hyperparameters maximise the sum of the outputs' log marginal likelihoods,
//! log p(y|θ) = −½·yᵀK⁻¹y − ½·log|K| − (n/2)·log 2π, by Adam on their logarithms from a
//! fixed start, with the analytic gradient ½·tr((ααᵀ − K⁻¹)·∂K/∂θ), α = K⁻¹y
//! (Rasmussen & Williams 2006, eq. 5.9). Every step is a fixed sequence of operations,
//! so the same design gives the same surface to the bit.
//!
//! Written here rather than taken from a crate: `egobox-gp` fixes its nugget (an
//! interpolator) and would bring ndarray and linfa into a nalgebra codebase; `friedrich`
//! has no per-axis length scales. What is needed is a Cholesky factorisation, which
//! nalgebra has, and the gradient above.

use nalgebra::{Cholesky, DMatrix, DVector};
use rayon::prelude::*;

/// Adam's steps over the hyperparameters.
const STEPS: usize = 160;
/// Adam's step size, in log units.
const RATE: f64 = 0.08;
/// Bounds of the log hyperparameters: length scales (unit coordinates), signal
/// variances and noise variances (of the normalised outputs).
const LOG_LENGTH: (f64, f64) = (-4.6, 4.6);
const LOG_SIGNAL: (f64, f64) = (-4.6, 4.6);
const LOG_NOISE: (f64, f64) = (-13.8, 0.0);

/// A fitted GP of several outputs.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Gp {
    /// The design's inputs.
    inputs: Vec<Vec<f64>>,
    /// Per output: its design mean and standard deviation (the normalisation).
    scale: Vec<(f64, f64)>,
    /// Per output: s_o²·α_o, so that the normalised mean is Σ_i ρ(x, x_i)·w_oi.
    weights: Vec<Vec<f64>>,
    /// Shared length scales ℓ_d.
    pub length_scales: Vec<f64>,
    /// Per output: signal standard deviation s_o, in the output's unit.
    pub signal_sd: Vec<f64>,
    /// Per output: noise standard deviation √η_o, in the output's unit.
    pub noise_sd: Vec<f64>,
}

/// The Matérn 5/2 correlation at scaled distance r, and (5/3)(1 + √5r)e^(−√5r), the
/// factor of its derivative along each log length scale.
fn matern(r: f64) -> (f64, f64) {
    let s = 5f64.sqrt() * r;
    let e = (-s).exp();
    ((1.0 + s + s * s / 3.0) * e, 5.0 / 3.0 * (1.0 + s) * e)
}

/// Squared differences along each axis, one n×n matrix per axis.
fn squared_differences(inputs: &[Vec<f64>]) -> Vec<DMatrix<f64>> {
    let (n, dims) = (inputs.len(), inputs.first().map_or(0, Vec::len));
    (0..dims)
        .map(|d| DMatrix::from_fn(n, n, |i, j| (inputs[i][d] - inputs[j][d]).powi(2)))
        .collect()
}

/// The correlation matrix and its derivative factor at length scales `ell`.
fn correlations(diffs: &[DMatrix<f64>], ell: &[f64], n: usize) -> (DMatrix<f64>, DMatrix<f64>) {
    let mut r2 = DMatrix::zeros(n, n);
    for (d, l) in diffs.iter().zip(ell) {
        r2 += d / (l * l);
    }
    let (mut rho, mut g) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
    for (k, r2) in r2.iter().enumerate() {
        let (c, f) = matern(r2.sqrt());
        rho[k] = c;
        g[k] = f;
    }
    (rho, g)
}

/// One output's log marginal likelihood and its gradient in (log s², log η), and the
/// matrix W = ααᵀ − K⁻¹ the length scales' gradient needs. `None` if K is not positive
/// definite.
fn output_likelihood(
    rho: &DMatrix<f64>,
    y: &DVector<f64>,
    log_signal: f64,
    log_noise: f64,
) -> Option<(f64, [f64; 2], DMatrix<f64>, f64)> {
    let n = y.len();
    let (s2, eta) = (log_signal.exp(), log_noise.exp());
    let k = rho * s2 + DMatrix::identity(n, n) * eta;
    let chol = Cholesky::new(k)?;
    let alpha = chol.solve(y);
    let log_det: f64 = 2.0
        * chol
            .l_dirty()
            .diagonal()
            .iter()
            .map(|d| d.ln())
            .sum::<f64>();
    let lml = -0.5 * y.dot(&alpha) - 0.5 * log_det - 0.5 * n as f64 * std::f64::consts::TAU.ln();
    let w = &alpha * alpha.transpose() - chol.inverse();
    let d_signal = 0.5 * s2 * w.component_mul(rho).sum();
    let d_noise = 0.5 * eta * w.trace();
    Some((lml, [d_signal, d_noise], w, s2))
}

/// One output's log marginal likelihood and its slopes.
struct OutputSlopes {
    lml: f64,
    /// Along its own log s² and log η.
    own: [f64; 2],
    /// Along each shared log length scale.
    length: Vec<f64>,
}

/// The summed log marginal likelihood at log hyperparameters `theta` (length scales,
/// then each output's log s² and log η), and its gradient; `None` where a K fails.
fn likelihood(
    diffs: &[DMatrix<f64>],
    ys: &[DVector<f64>],
    theta: &[f64],
) -> Option<(f64, Vec<f64>)> {
    let dims = diffs.len();
    let n = ys.first().map_or(0, DVector::len);
    let ell: Vec<f64> = theta[..dims].iter().map(|t| t.exp()).collect();
    let (rho, g) = correlations(diffs, &ell, n);
    let per_output: Vec<Option<OutputSlopes>> = ys
        .par_iter()
        .enumerate()
        .map(|(o, y)| {
            let (lml, d, w, s2) =
                output_likelihood(&rho, y, theta[dims + 2 * o], theta[dims + 2 * o + 1])?;
            let wg = w.component_mul(&g) * s2;
            let d_ell: Vec<f64> = diffs
                .iter()
                .zip(&ell)
                .map(|(diff, l)| 0.5 * wg.component_mul(diff).sum() / (l * l))
                .collect();
            Some(OutputSlopes {
                lml,
                own: d,
                length: d_ell,
            })
        })
        .collect();
    let mut total = 0.0;
    let mut grad = vec![0.0; theta.len()];
    for (o, out) in per_output.into_iter().enumerate() {
        let out = out?;
        total += out.lml;
        for (g, e) in grad.iter_mut().zip(out.length) {
            *g += e;
        }
        grad[dims + 2 * o] = out.own[0];
        grad[dims + 2 * o + 1] = out.own[1];
    }
    Some((total, grad))
}

impl Gp {
    /// Fits the GP of `outputs[i]` (one value per output) at `inputs[i]`.
    pub fn fit(inputs: &[Vec<f64>], outputs: &[Vec<f64>]) -> Self {
        let n = inputs.len();
        let dims = inputs.first().map_or(0, Vec::len);
        let count = outputs.first().map_or(0, Vec::len);
        let scale: Vec<(f64, f64)> = (0..count)
            .map(|o| {
                let mean = outputs.iter().map(|y| y[o]).sum::<f64>() / n.max(1) as f64;
                let var =
                    outputs.iter().map(|y| (y[o] - mean).powi(2)).sum::<f64>() / n.max(1) as f64;
                (mean, var.sqrt().max(1e-12))
            })
            .collect();
        let ys: Vec<DVector<f64>> = scale
            .iter()
            .enumerate()
            .map(|(o, (m, s))| DVector::from_fn(n, |i, _| (outputs[i][o] - m) / s))
            .collect();
        let diffs = squared_differences(inputs);
        let theta = optimise(&diffs, &ys, dims);
        let ell: Vec<f64> = theta[..dims].iter().map(|t| t.exp()).collect();
        let (rho, _) = correlations(&diffs, &ell, n);
        let weights: Vec<Vec<f64>> = ys
            .iter()
            .enumerate()
            .map(|(o, y)| {
                let (s2, eta) = (theta[dims + 2 * o].exp(), theta[dims + 2 * o + 1].exp());
                let k = &rho * s2 + DMatrix::identity(n, n) * eta;
                Cholesky::new(k).map_or_else(
                    || vec![0.0; n],
                    |c| (c.solve(y) * s2).iter().copied().collect(),
                )
            })
            .collect();
        Self {
            inputs: inputs.to_vec(),
            signal_sd: (0..count)
                .map(|o| scale[o].1 * (0.5 * theta[dims + 2 * o]).exp())
                .collect(),
            noise_sd: (0..count)
                .map(|o| scale[o].1 * (0.5 * theta[dims + 2 * o + 1]).exp())
                .collect(),
            scale,
            weights,
            length_scales: ell,
        }
    }

    /// A surface that is `values` everywhere (no design).
    pub fn constant(values: &[f64]) -> Self {
        Self {
            scale: values.iter().map(|v| (*v, 1.0)).collect(),
            weights: vec![Vec::new(); values.len()],
            ..Self::default()
        }
    }

    /// The posterior mean of every output at `x`.
    pub fn predict(&self, x: &[f64]) -> Vec<f64> {
        let rho: Vec<f64> = self
            .inputs
            .iter()
            .map(|xi| {
                let r2: f64 = xi
                    .iter()
                    .zip(x)
                    .zip(&self.length_scales)
                    .map(|((a, b), l)| ((a - b) / l).powi(2))
                    .sum();
                matern(r2.sqrt()).0
            })
            .collect();
        self.scale
            .iter()
            .zip(&self.weights)
            .map(|((m, s), w)| m + s * w.iter().zip(&rho).map(|(w, r)| w * r).sum::<f64>())
            .collect()
    }
}

/// Adam on the log hyperparameters from ℓ = 0.5, s² = 1, η = 0.01, within the bounds. A
/// step that makes a K indefinite is taken back and the step size halved.
fn optimise(diffs: &[DMatrix<f64>], ys: &[DVector<f64>], dims: usize) -> Vec<f64> {
    let mut theta: Vec<f64> = std::iter::repeat_n(0.5f64.ln(), dims)
        .chain(ys.iter().flat_map(|_| [0.0, 0.01f64.ln()]))
        .collect();
    let bound = |k: usize| {
        if k < dims {
            LOG_LENGTH
        } else if (k - dims).is_multiple_of(2) {
            LOG_SIGNAL
        } else {
            LOG_NOISE
        }
    };
    let (mut m, mut v) = (vec![0.0; theta.len()], vec![0.0; theta.len()]);
    let (b1, b2) = (0.9f64, 0.999f64);
    let mut rate = RATE;
    let mut last = theta.clone();
    for t in 1..=STEPS {
        let Some((_, grad)) = likelihood(diffs, ys, &theta) else {
            theta.clone_from(&last);
            rate *= 0.5;
            continue;
        };
        last.clone_from(&theta);
        for k in 0..theta.len() {
            // Ascent: the gradient is of the log likelihood.
            m[k] = b1 * m[k] + (1.0 - b1) * grad[k];
            v[k] = b2 * v[k] + (1.0 - b2) * grad[k] * grad[k];
            let m_hat = m[k] / (1.0 - b1.powi(t as i32));
            let v_hat = v[k] / (1.0 - b2.powi(t as i32));
            let (lo, hi) = bound(k);
            theta[k] = (theta[k] + rate * m_hat / (v_hat.sqrt() + 1e-8)).clamp(lo, hi);
        }
    }
    if likelihood(diffs, ys, &theta).is_none() {
        theta = last;
    }
    theta
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::emulator::latin_hypercube;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, StandardNormal};

    #[test]
    fn the_gradient_is_the_likelihoods_slope() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let inputs = latin_hypercube(30, 3, &mut rng);
        let ys: Vec<DVector<f64>> = (0..2)
            .map(|o| {
                DVector::from_fn(30, |i, _| {
                    (3.0 * inputs[i][0] + o as f64).sin() + inputs[i][1] * inputs[i][2]
                })
            })
            .collect();
        let diffs = squared_differences(&inputs);
        let theta = vec![-0.5, 0.2, -1.0, 0.3, -3.0, -0.2, -4.0];
        let (_, grad) = likelihood(&diffs, &ys, &theta).unwrap();
        for k in 0..theta.len() {
            let h = 1e-5;
            let (mut up, mut down) = (theta.clone(), theta.clone());
            up[k] += h;
            down[k] -= h;
            let slope = (likelihood(&diffs, &ys, &up).unwrap().0
                - likelihood(&diffs, &ys, &down).unwrap().0)
                / (2.0 * h);
            assert!(
                (grad[k] - slope).abs() < 1e-5 * (1.0 + slope.abs()),
                "θ[{k}]: {} vs {slope}",
                grad[k]
            );
        }
    }

    #[test]
    fn a_smooth_surface_is_learned_its_noise_found_and_an_idle_axis_ignored() {
        // y = sin(4x₀) + x₁² + noise of sd 0.05; x₂ does nothing.
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let truth = |x: &[f64]| (4.0 * x[0]).sin() + x[1] * x[1];
        let inputs = latin_hypercube(120, 3, &mut rng);
        let outputs: Vec<Vec<f64>> = inputs
            .iter()
            .map(|x| {
                let z: f64 = StandardNormal.sample(&mut rng);
                vec![truth(x) + 0.05 * z]
            })
            .collect();
        let gp = Gp::fit(&inputs, &outputs);
        let test = latin_hypercube(200, 3, &mut rng);
        let rms = (test
            .iter()
            .map(|x| (gp.predict(x)[0] - truth(x)).powi(2))
            .sum::<f64>()
            / 200.0)
            .sqrt();
        assert!(rms < 0.03, "{rms} {gp:?}");
        assert!((0.03..0.08).contains(&gp.noise_sd[0]), "{:?}", gp.noise_sd);
        // The idle axis's length scale is far longer than the two that matter.
        let l = &gp.length_scales;
        assert!(l[2] > 3.0 * l[0].max(l[1]), "{l:?}");
        // Same design, same surface, to the bit.
        assert_eq!(Gp::fit(&inputs, &outputs), gp);
    }

    #[test]
    fn a_constant_surface_predicts_its_values() {
        assert_eq!(
            Gp::constant(&[1.5, -2.0]).predict(&[0.3, 0.7]),
            vec![1.5, -2.0]
        );
    }
}
