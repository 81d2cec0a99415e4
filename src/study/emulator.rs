//! A response surface of Table 1 over the uncertain parameters, fitted to real runs: what
//! `calibrate --uncertainty` samples its posterior on.
//!
//! One evaluation of the likelihood is eight circle runs; an ensemble sampler in nine
//! dimensions wants 10⁵ of them. So the sampler sees an emulator instead: a Gaussian
//! process of each Table 1 Vref's ln(max error) over the parameters' unit coordinates
//! (`gaussian_process.rs`), fitted to a Latin hypercube of real runs. Points kept out of
//! the fit measure its error (RMS of the log residual per Vref), and that error goes into
//! the likelihood's variance: the sampler is told how far to trust the surface. Bands
//! are never computed on it (`uncertainty.rs` runs the plant).
//!
//! Its first version was a full quadratic (45 terms in 8 dimensions): the surface bends
//! sharply along two parameters (the GP's length scales for them are 0.2–0.5 of the
//! prior's width), which a quadratic cannot follow, and its held-out RMS log error was
//! 0.43–0.64 against the GP's 0.18–0.27 on the same default design.

use super::gaussian_process::Gp;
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

/// The fewest complete design points the surface is fitted from: five per parameter,
/// half of Loeppky et al.'s (2009) rule of ten per input for a GP's design.
pub fn min_points(dims: usize) -> usize {
    5 * dims
}

/// The fitted surface and its held-out error.
/// Written to posterior.json, never read back: the file holds what the surface was (its
/// hyperparameters and held-out error), and the seed and the world re-make the surface.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Emulator {
    /// What the surface is.
    pub kind: String,
    /// The GP's length scale along each parameter's unit coordinate (longer: the output
    /// varies less with it).
    pub length_scales: Vec<f64>,
    /// Per output (Table 1 Vref): the GP's signal standard deviation, log units.
    pub signal_sd: Vec<f64>,
    /// Per output: the GP's noise standard deviation, log units.
    pub noise_sd: Vec<f64>,
    /// RMS of ln(real / emulated) on the held-out points, per output.
    pub held_out_rms: Vec<f64>,
    /// Design points fitted on.
    pub fitted_on: usize,
    /// Held-out points.
    pub held_out: usize,
    /// The fitted GP itself (its design and weights), not written to posterior.json.
    #[serde(skip)]
    gp: Gp,
}

/// Why a surface cannot be fitted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EmulatorError {
    /// Too few complete design points for the surface.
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
        let needed = min_points(dims).max(1);
        if train.len() < needed {
            return Err(EmulatorError::TooFewPoints(train.len(), needed));
        }
        let (inputs, values): (Vec<Vec<f64>>, Vec<Vec<f64>>) = train.iter().cloned().unzip();
        let gp = Gp::fit(&inputs, &values);
        let mut held_out_rms = vec![0.0; outputs];
        for (o, rms) in held_out_rms.iter_mut().enumerate() {
            let squares: f64 = test
                .iter()
                .map(|(u, y)| (gp.predict(u)[o] - y[o]).powi(2))
                .sum();
            *rms = (squares / test.len().max(1) as f64).sqrt();
        }
        Ok(Self {
            kind: "gaussian process: Matérn 5/2, a length scale per parameter shared by the \
                   outputs, constant mean, estimated noise"
                .into(),
            length_scales: gp.length_scales.clone(),
            signal_sd: gp.signal_sd.clone(),
            noise_sd: gp.noise_sd.clone(),
            held_out_rms,
            fitted_on: train.len(),
            held_out: test.len(),
            gp,
        })
    }

    /// A surface that is `values` everywhere, trusted exactly: a known answer for the
    /// sampler's tests.
    pub fn constant(values: &[f64]) -> Self {
        Self {
            kind: "constant".into(),
            length_scales: Vec::new(),
            signal_sd: vec![0.0; values.len()],
            noise_sd: vec![0.0; values.len()],
            held_out_rms: vec![0.0; values.len()],
            fitted_on: 0,
            held_out: 0,
            gp: Gp::constant(values),
        }
    }

    /// The emulated outputs at unit coordinates `u`.
    pub fn predict(&self, u: &[f64]) -> Vec<f64> {
        self.gp.predict(u)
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
    fn a_smooth_surface_is_emulated_and_its_held_out_error_is_small() {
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
        let (train, test) = (sample(&mut rng, 40), sample(&mut rng, 20));
        let e = Emulator::fit(&train, &test).unwrap();
        assert!(e.held_out_rms[0] < 0.01, "{:?}", e.held_out_rms);
        // Too few points is an error, not a guess.
        assert_eq!(
            Emulator::fit(&train[..5], &test).unwrap_err(),
            EmulatorError::TooFewPoints(5, 15)
        );
    }
}
