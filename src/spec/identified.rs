//! The identified plant's parameters as a world file gives them (`[identified]`): the
//! published sets of θ1…θ6 and a custom one. The model: `plant/identified.rs`.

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
