//! One cell of a study over its seeds: the figures a sweep row and a calibration residual
//! both report, computed in one place.

use serde::Serialize;

/// Max error over a cell's seeds, mm: by the tracker's pose (mean, min, max) and by truth
/// (mean), with how many seeds ran and how many failed.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct OverSeeds {
    /// Runs in the cell, one per seed.
    pub seeds: usize,
    /// Runs that failed: the world did not load or the run did not finish (in a
    /// calibration, also a run that never settled and so measured no max error).
    pub failed: usize,
    /// Mean max error by the pose the tracker used (odometry, by default), mm; `None` if no
    /// run measured one.
    pub mean_mm: Option<f64>,
    /// Least max error by the tracker's pose, mm.
    pub min_mm: Option<f64>,
    /// Greatest max error by the tracker's pose, mm.
    pub max_mm: Option<f64>,
    /// Mean max error by truth, mm.
    pub truth_mm: Option<f64>,
}

impl OverSeeds {
    /// From `seeds` runs of which `failed` failed, and the max errors (m) of those that
    /// measured one, by the tracker's pose and by truth.
    pub fn of(seeds: usize, failed: usize, max_error_m: &[f64], max_error_truth_m: &[f64]) -> Self {
        let mm = |e: f64| 1e3 * e;
        Self {
            seeds,
            failed,
            mean_mm: mean(max_error_m).map(mm),
            min_mm: max_error_m.iter().copied().reduce(f64::min).map(mm),
            max_mm: max_error_m.iter().copied().reduce(f64::max).map(mm),
            truth_mm: mean(max_error_truth_m).map(mm),
        }
    }
}

/// The mean, if there is anything to average.
pub fn mean(values: &[f64]) -> Option<f64> {
    (!values.is_empty()).then(|| values.iter().sum::<f64>() / values.len() as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn figures_are_over_the_runs_that_measured_one() {
        let a = OverSeeds::of(4, 1, &[0.010, 0.020, 0.030], &[0.012]);
        assert_eq!((a.seeds, a.failed), (4, 1));
        assert!((a.mean_mm.unwrap() - 20.0).abs() < 1e-12);
        assert_eq!((a.min_mm, a.max_mm), (Some(10.0), Some(30.0)));
        assert!((a.truth_mm.unwrap() - 12.0).abs() < 1e-12);
        let none = OverSeeds::of(2, 2, &[], &[]);
        assert_eq!(
            (none.mean_mm, none.min_mm, none.truth_mm),
            (None, None, None)
        );
    }
}
