//! A response surface of Table 1 over the uncertain parameters, fitted to real runs: what
//! `calibrate --uncertainty` samples its posterior on.
//!
//! One evaluation of the likelihood is eight circle runs; an ensemble sampler in nine
//! dimensions wants 10⁵ of them. So the sampler sees an emulator instead: a full
//! quadratic in the parameters' unit coordinates (1, xᵢ, xᵢxⱼ with x = 2u − 1: 45 terms
//! in 8 dimensions) for each Table 1 Vref's ln(max error), least squares over a Latin
//! hypercube of real runs. Points kept out of the fit measure its error (RMS of the log
//! residual per Vref), and that error goes into the likelihood's variance: the sampler is
//! told how far to trust the surface. Bands are never computed on it
//! (`predictive.rs` runs the plant).
//!
//! Written here rather than taken from a crate: a least-squares polynomial is a few lines
//! over nalgebra's SVD, and the Gaussian-process crates at hand would add a kernel and a
//! hyperparameter fit to tune for a surface this smooth.

use nalgebra::{DMatrix, DVector};
use rand::{Rng, RngExt};

/// `n` points of a Latin hypercube in `dims` dimensions: each axis cut into `n` strata,
/// one point in each, the strata of different axes paired at random.
pub fn latin_hypercube(n: usize, dims: usize, rng: &mut impl Rng) -> Vec<Vec<f64>> {
    let mut points = vec![vec![0.0; dims]; n];
    for d in 0..dims {
        let mut strata: Vec<usize> = (0..n).collect();
        // Fisher–Yates, so the order is the seed's alone.
        for i in (1..n).rev() {
            let j = rng.random_range(0..=i);
            strata.swap(i, j);
        }
        for (point, stratum) in points.iter_mut().zip(strata) {
            let jitter: f64 = rng.random();
            point[d] = (stratum as f64 + jitter) / n as f64;
        }
    }
    points
}

/// The quadratic's terms at unit coordinates `u`: 1, xᵢ, xᵢxⱼ (i ≤ j), x = 2u − 1.
pub fn features(u: &[f64]) -> Vec<f64> {
    let x: Vec<f64> = u.iter().map(|u| 2.0 * u - 1.0).collect();
    let mut out = Vec::with_capacity(1 + x.len() + x.len() * (x.len() + 1) / 2);
    out.push(1.0);
    out.extend_from_slice(&x);
    for i in 0..x.len() {
        for j in i..x.len() {
            out.push(x[i] * x[j]);
        }
    }
    out
}

/// Terms of the quadratic in `dims` dimensions.
pub fn terms(dims: usize) -> usize {
    1 + dims + dims * (dims + 1) / 2
}

/// The fitted surface: one coefficient vector per output, and its held-out error.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Emulator {
    /// Coefficients, one row per output (Table 1 Vref), one column per term.
    pub coefficients: Vec<Vec<f64>>,
    /// RMS of ln(real / emulated) on the held-out points, per output.
    pub held_out_rms: Vec<f64>,
    /// Design points fitted on, and held out.
    pub fitted_on: usize,
    /// Held-out points.
    pub held_out: usize,
}

/// Why a surface cannot be fitted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EmulatorError {
    /// Fewer complete design points than the quadratic has terms.
    #[error("{0} design points ran to a max error at every Vref; the surface needs at least {1}")]
    TooFewPoints(usize, usize),
}

impl Emulator {
    /// Fits on `train` (unit coordinates, outputs) and measures on `test`.
    pub fn fit(
        train: &[(Vec<f64>, Vec<f64>)],
        test: &[(Vec<f64>, Vec<f64>)],
    ) -> Result<Self, EmulatorError> {
        let dims = train.first().map_or(0, |(u, _)| u.len());
        let outputs = train.first().map_or(0, |(_, y)| y.len());
        let k = terms(dims);
        if train.len() < k {
            return Err(EmulatorError::TooFewPoints(train.len(), k));
        }
        let x = DMatrix::from_fn(train.len(), k, |i, j| features(&train[i].0)[j]);
        let svd = x.svd(true, true);
        let coefficients: Vec<Vec<f64>> = (0..outputs)
            .map(|o| {
                let y = DVector::from_fn(train.len(), |i, _| train[i].1[o]);
                svd.solve(&y, 1e-12)
                    .map(|b| b.iter().copied().collect())
                    .unwrap_or_else(|_| vec![0.0; k])
            })
            .collect();
        let mut emulator = Self {
            coefficients,
            held_out_rms: vec![0.0; outputs],
            fitted_on: train.len(),
            held_out: test.len(),
        };
        for o in 0..outputs {
            let squares: f64 = test
                .iter()
                .map(|(u, y)| (emulator.predict(u)[o] - y[o]).powi(2))
                .sum();
            emulator.held_out_rms[o] = (squares / test.len().max(1) as f64).sqrt();
        }
        Ok(emulator)
    }

    /// The emulated outputs at unit coordinates `u`.
    pub fn predict(&self, u: &[f64]) -> Vec<f64> {
        let f = features(u);
        self.coefficients
            .iter()
            .map(|c| c.iter().zip(&f).map(|(c, f)| c * f).sum())
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn a_latin_hypercube_puts_one_point_in_each_stratum_of_each_axis() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let points = latin_hypercube(50, 4, &mut rng);
        for d in 0..4 {
            let mut strata: Vec<usize> = points.iter().map(|p| (p[d] * 50.0) as usize).collect();
            strata.sort_unstable();
            assert_eq!(strata, (0..50).collect::<Vec<_>>());
        }
    }

    #[test]
    fn a_quadratic_is_recovered_exactly_and_its_held_out_error_is_zero() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
        let truth = |u: &[f64]| vec![1.0 + 2.0 * u[0] - u[1] * u[2] + 0.5 * u[0] * u[0]];
        let sample = |rng: &mut rand_chacha::ChaCha8Rng, n| {
            latin_hypercube(n, 3, rng)
                .into_iter()
                .map(|u| {
                    let y = truth(&u);
                    (u, y)
                })
                .collect::<Vec<_>>()
        };
        let (train, test) = (sample(&mut rng, 30), sample(&mut rng, 10));
        let e = Emulator::fit(&train, &test).unwrap();
        assert!(e.held_out_rms[0] < 1e-9, "{:?}", e.held_out_rms);
        // Too few points for 10 terms is an error, not a guess.
        assert_eq!(
            Emulator::fit(&train[..5], &test).unwrap_err(),
            EmulatorError::TooFewPoints(5, 10)
        );
    }
}
