//! The paper's controller gives, bit for bit, the figures it gave before the trackers
//! became a registry: RunReports recorded at commit e38219d (tests/fixtures/reports).

use tracksim::world::{self, Overrides, PlantName};

/// A recorded run: fixture, world, plant, seed, To, Vref.
type Case = (
    &'static str,
    &'static str,
    PlantName,
    u64,
    Option<f64>,
    Option<f64>,
);

const CASES: [Case; 6] = [
    (
        "circle-physics",
        "circle",
        PlantName::PHYSICS,
        0,
        None,
        None,
    ),
    (
        "circle-physics-to0.05-v0.7",
        "circle",
        PlantName::PHYSICS,
        0,
        Some(0.05),
        Some(0.7),
    ),
    ("lab-physics-s1", "lab", PlantName::PHYSICS, 1, None, None),
    (
        "lab-identified",
        "lab",
        PlantName::IDENTIFIED,
        0,
        None,
        None,
    ),
    (
        "corridor-kinematic",
        "corridor",
        PlantName::KINEMATIC,
        0,
        None,
        None,
    ),
    (
        "positioning-physics",
        "positioning",
        PlantName::PHYSICS,
        0,
        None,
        None,
    ),
];

#[test]
fn the_default_trackers_reports_are_those_recorded_before_the_registry() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/reports");
    for (fixture, name, plant, seed, to, vref) in CASES {
        let text = std::fs::read_to_string(dir.join(format!("{fixture}.json"))).unwrap();
        let mut expected: serde_json::Value = serde_json::from_str(&text).unwrap();
        let world = world::load(name)
            .unwrap()
            .with_overrides(&Overrides {
                plant: Some(plant),
                seed: Some(seed),
                to,
                vref,
                ..Overrides::default()
            })
            .unwrap();
        let mut got = serde_json::to_value(tracksim::run::run(&world).unwrap().report).unwrap();
        // The fields added since, and the one that always differs.
        assert_eq!(got["tracker"], "scaglia2010", "{fixture}");
        for field in ["tracker", "log", "tracksim_version", "wall_time_s"] {
            got.as_object_mut().unwrap().remove(field);
            expected.as_object_mut().unwrap().remove(field);
        }
        assert_eq!(got, expected, "{fixture}");
    }
}
