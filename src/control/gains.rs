//! The paper's gains, at the top of every `[tracker]` table: kx, ky, kθ. Every world has
//! them (whichever tracker it runs), so the context a tracker is built from carries them.

use crate::spec::check::{open_unit, SpecError};

/// Gains 0 < kx, ky, kθ < 1: the fraction of each error left after one step (the paper's
/// experiments use 0.9 for all three). They sit at the top of `[tracker]`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LicGains {
    /// kx, the fraction of the x error left after a step.
    pub kx: f64,
    /// ky, the same of the y error.
    pub ky: f64,
    /// kθ, the same of the heading error.
    pub ktheta: f64,
}

impl LicGains {
    /// Each gain in (0, 1), named as `[tracker]` spells it.
    pub fn check(&self) -> Result<(), SpecError> {
        open_unit("kx", self.kx)?;
        open_unit("ky", self.ky)?;
        open_unit("ktheta", self.ktheta)?;
        Ok(())
    }
}
