//! The paper's tables, as data (PAPER.md, "Reported numbers").

use crate::names::PlantName;
use crate::plant::{PaperTable, PlantCapabilities};
use crate::registry::Registry;

/// Table 1: the real Pioneer 2DX, To = 0.1 s, maximum tracking error on the circle:
/// (Vref m/s, max error m).
pub const TABLE_1: [(f64, f64); 8] = [
    (0.1, 0.009),
    (0.2, 0.016),
    (0.3, 0.022),
    (0.4, 0.026),
    (0.5, 0.033),
    (0.6, 0.037),
    (0.7, 0.048),
    (0.8, 0.054),
];

/// Table 2: simulation on the ideal unicycle, maximum error: (To s, Vref m/s, max error m).
/// Their size is the chord-versus-arc deviation between samples (PAPER.md's note), so they
/// compare with tracksim's inter-sample error.
pub const TABLE_2: [(f64, f64, f64); 4] = [
    (0.1, 0.1, 2.4693e-5),
    (0.1, 0.7, 1.2e-3),
    (0.05, 0.1, 5.1536e-6),
    (0.05, 0.7, 3.027e-4),
];

/// Whether two grid values (Vref, To) are the same value.
pub(crate) fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9
}

/// Table 1's entry at `vref`, for To = 0.1 s.
pub fn table_1(vref: f64, to: f64) -> Option<f64> {
    close(to, 0.1)
        .then(|| TABLE_1.iter().find(|(v, _)| close(*v, vref)).map(|e| e.1))
        .flatten()
}

/// Table 2's entry at (To, Vref).
pub fn table_2(vref: f64, to: f64) -> Option<f64> {
    TABLE_2
        .iter()
        .find(|(t, v, _)| close(*t, to) && close(*v, vref))
        .map(|e| e.2)
}

/// What a plant compares with: its capabilities by `registry`, a robot's for a plant it
/// does not have (a log of a user's plant).
pub fn capabilities_of(registry: &Registry, plant: &PlantName) -> PlantCapabilities {
    registry
        .capabilities(plant)
        .unwrap_or(PlantCapabilities::ROBOT)
}

/// The paper's figure for a run of a plant that compares with `table` at (Vref, To), m:
/// Table 1 for a robot, Table 2 for the ideal unicycle.
pub fn figure_for(table: PaperTable, vref: f64, to: f64) -> Option<f64> {
    match table {
        PaperTable::Table1 => table_1(vref, to),
        PaperTable::Table2 => table_2(vref, to),
    }
}
