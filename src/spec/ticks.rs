//! Periods on the tick clock: every rate of a run is a whole number of ticks of `sim.dt`,
//! and delays go to the nearest tick.

use super::check::{positive, SpecError};

/// How many ticks of `dt` make `period`, if it is a whole number of them.
pub fn whole_ticks(period: f64, dt: f64) -> Option<u64> {
    let ratio = period / dt;
    let n = ratio.round();
    (n >= 1.0 && (ratio - n).abs() <= 1e-9 * n).then_some(n as u64)
}

/// The ticks of `period` (field `field`), which must be a whole number of them.
pub fn ticks_of(field: &str, period: f64, dt: f64) -> Result<u64, SpecError> {
    whole_ticks(positive(field, period)?, dt).ok_or_else(|| {
        SpecError::new(
            field,
            format!("must be a whole number of physics ticks (sim.dt = {dt} s), got {period}"),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn whole_ticks_accepts_only_multiples() {
        assert_eq!(whole_ticks(0.1, 0.001), Some(100));
        assert_eq!(whole_ticks(0.05, 0.001), Some(50));
        assert_eq!(whole_ticks(0.1005, 0.001), None);
        assert_eq!(whole_ticks(0.0004, 0.001), None);
    }
}
