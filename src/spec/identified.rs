//! The identified plant's parameters as a world file gives them (`[identified]`): the
//! published sets of θ1…θ6 and a custom one. The model: `plant/identified.rs`.

use super::check::{finite, positive, SpecError};
use serde::{Deserialize, Serialize};

/// A published parameter set θ1…θ6, by name.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum IdentifiedSet {
    /// Pioneer 2-DX with its onboard computer: the paper's robot, near enough.
    #[default]
    Pioneer2Pc,
    /// Pioneer 2-DX without an onboard computer.
    Pioneer2,
    /// Pioneer 3-DX with a SICK laser.
    Pioneer3Laser,
    /// Pioneer 3-DX without a laser.
    Pioneer3,
    /// θ1…θ6 as given in `[identified] theta`.
    Custom,
}

impl IdentifiedSet {
    /// The published sets, in the order of Martins' DiffSteer model library (MathWorks
    /// File Exchange #44850, block "DiffSteer Dynamics"; units s, s, s·m/rad², 1, s/m, 1).
    pub const PUBLISHED: [(IdentifiedSet, &'static str, [f64; 6]); 4] = [
        (
            IdentifiedSet::Pioneer2Pc,
            "pioneer2_pc",
            [0.3037, 0.2768, -0.0004018, 0.9835, 0.003818, 1.0725],
        ),
        (
            IdentifiedSet::Pioneer2,
            "pioneer2",
            [0.1992, 0.13736, 0.001954, 0.9907, 0.01554, 0.9866],
        ),
        (
            IdentifiedSet::Pioneer3Laser,
            "pioneer3_laser",
            [0.2604, 0.2509, -0.000499, 0.9965, 0.00263, 1.0768],
        ),
        (
            IdentifiedSet::Pioneer3,
            "pioneer3",
            [0.5338, 0.2168, -0.0134, 0.9560, -0.0843, 1.0590],
        ),
    ];

    /// The set's name, as `[identified] set` spells it (`pioneer2_pc`, …, `custom`).
    pub fn name(self) -> &'static str {
        Self::PUBLISHED
            .iter()
            .find(|(set, _, _)| *set == self)
            .map_or("custom", |(_, name, _)| name)
    }

    /// The set's θ, if it is a published one.
    pub fn theta(self) -> Option<[f64; 6]> {
        Self::PUBLISHED
            .iter()
            .find(|(set, _, _)| *set == self)
            .map(|(_, _, theta)| *theta)
    }
}

/// The `[identified]` table of a world file.
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize, Serialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct IdentifiedSpec {
    /// Which of the published sets θ1…θ6 the model takes, or `custom`.
    pub set: IdentifiedSet,
    /// θ1…θ6 for `set = "custom"` (refused with a published set).
    #[serde(deserialize_with = "crate::spec::exact::option_array")]
    pub theta: Option<[f64; 6]>,
    /// Bound the model's acceleration by the firmware's TransAcc/RotAcc (module docs).
    pub accel_bound: bool,
}

impl IdentifiedSpec {
    /// θ1…θ6 of this spec (checked at load: a custom set has its θ).
    pub fn resolved_theta(&self) -> [f64; 6] {
        self.set
            .theta()
            .or(self.theta)
            .expect("a custom set comes with its theta (checked at load)")
    }
}

impl IdentifiedSpec {
    /// A custom θ must make the model a stable lag at every speed the firmware allows
    /// (up to `trans_vel_max_m_s`, TransVelMax): θ1, θ2 (s) and θ4, θ6 positive and of a
    /// physical size, and the turn rate's damping θ5·u + θ6 positive up to TransVelMax.
    /// Fields are named as `[identified]` spells them.
    pub fn check(&self, trans_vel_max_m_s: f64) -> Result<(), SpecError> {
        match (self.set, self.theta) {
            (IdentifiedSet::Custom, None) => Err(SpecError::new(
                "theta",
                "set = \"custom\" needs theta = [θ1, θ2, θ3, θ4, θ5, θ6]",
            )),
            (IdentifiedSet::Custom, Some(theta)) => check_theta(&theta, trans_vel_max_m_s),
            (_, Some(_)) => Err(SpecError::new(
                "theta",
                format!(
                    "is only for set = \"custom\"; `{}` has its own θ",
                    self.set.name()
                ),
            )),
            (_, None) => Ok(()),
        }
    }
}

fn check_theta(theta: &[f64; 6], trans_vel_max_m_s: f64) -> Result<(), SpecError> {
    for (k, t) in theta.iter().enumerate() {
        finite(&format!("theta[{k}]"), *t)?;
    }
    for k in [0, 1, 3, 5] {
        let t = positive(&format!("theta[{k}]"), theta[k])?;
        if !(1e-3..=1e3).contains(&t) {
            return Err(SpecError::new(
                format!("theta[{k}]"),
                format!("must be within 1e-3 to 1e3, got {t}"),
            ));
        }
    }
    for k in [2, 4] {
        if theta[k].abs() > 1e3 {
            return Err(SpecError::new(
                format!("theta[{k}]"),
                format!("must be within ±1e3, got {}", theta[k]),
            ));
        }
    }
    if theta[5] - theta[4].abs() * trans_vel_max_m_s <= 0.0 {
        return Err(SpecError::new(
            "theta[4]",
            format!(
                "θ5·u + θ6 must stay positive up to TransVelMax ({trans_vel_max_m_s} m/s), or \
                 the turn rate grows without bound"
            ),
        ));
    }
    Ok(())
}
