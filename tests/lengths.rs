//! Every length in a RunReport is a length: ≥ 0 m, in worlds with a map and boxes where
//! the robot detours, brushes, stops short and falls behind, on every plant.
//!
//! `detour_length_m` is the path driven beyond the reference's; a robot that drove less
//! (it was held up by a box, or cut a corner of the avoider's making) has none, not a
//! negative one.

mod common;

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use tracksim::world::{self, Overrides, PlantName};

/// Every number under a key that ends in `_m`, anywhere in `json`, with its path.
fn lengths(json: &serde_json::Value, path: &str, out: &mut Vec<(String, f64)>) {
    match json {
        serde_json::Value::Object(map) => {
            for (key, value) in map {
                let here = format!("{path}.{key}");
                if let (true, Some(x)) = (key.ends_with("_m"), value.as_f64()) {
                    out.push((here.clone(), x));
                }
                lengths(value, &here, out);
            }
        }
        serde_json::Value::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                lengths(item, &format!("{path}[{i}]"), out);
            }
        }
        _ => {}
    }
}

/// The lab drawn as a map (examples/maps), with a line from `a` to `b` inside its room
/// at `vref`, and `boxes` (centre, size, movable) strewn about.
fn world_text(
    a: (f64, f64),
    b: (f64, f64),
    vref: f64,
    boxes: &[((f64, f64), f64, bool)],
) -> String {
    let yaml = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/maps/lab.yaml");
    let theta = (b.1 - a.1).atan2(b.0 - a.0);
    let mut text = format!(
        "duration = 20.0\n[start]\nx = {}\ny = {}\ntheta = {theta}\n\
         [reference.line]\na = [{}, {}]\nb = [{}, {}]\nvref = {vref}\n\
         [tracker]\nkx = 0.9\nky = 0.9\nktheta = 0.9\nto = 0.1\n\
         [laser]\nbeams = 91\n[avoid]\n[map]\nyaml = \"{yaml}\"\n",
        a.0, a.1, a.0, a.1, b.0, b.1
    );
    for ((x, y), size, movable) in boxes {
        text += &format!("[[boxes]]\ncenter = [{x}, {y}]\nsize = [{size}, {size}]\n");
        if *movable {
            text += "movable = true\n";
        }
    }
    text
}

fn point() -> impl Strategy<Value = (f64, f64)> {
    // Inside the lab's outer walls (x −4…7, y −7…5), clear of them.
    (-3.4..6.4f64, -6.4..4.4f64)
}

#[test]
fn every_length_in_a_report_is_at_least_zero() {
    let config = Config {
        cases: 40,
        rng_seed: RngSeed::Fixed(20_261_224),
        failure_persistence: None,
        ..Config::default()
    };
    let plants = [
        PlantName::PHYSICS,
        PlantName::KINEMATIC,
        PlantName::IDENTIFIED,
    ];
    let dir = common::scratch("lengths", "worlds");
    // The shipped RunReport schema says the same (`minimum: 0` on every length).
    let schema_path = concat!(env!("CARGO_MANIFEST_DIR"), "/schemas/report.schema.json");
    let schema: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(schema_path).unwrap()).unwrap();
    let validator = jsonschema::validator_for(&schema).unwrap();
    let (ran, no_detour) = (std::cell::Cell::new(0), std::cell::Cell::new(0));
    let strategy = (
        point(),
        point(),
        0.2..0.7f64,
        prop::collection::vec((point(), 0.2..0.9f64, any::<bool>()), 0..5),
        0..3usize,
    );
    proptest::test_runner::TestRunner::new(config)
        .run(&strategy, |(a, b, vref, boxes, plant)| {
            let path = dir.join("w.toml");
            std::fs::write(&path, world_text(a, b, vref, &boxes)).unwrap();
            // A start inside a wall or a box is refused: nothing to run.
            let Ok(w) = world::load(path.to_str().unwrap()) else {
                return Ok(());
            };
            let w = w
                .with_overrides(&Overrides {
                    plant: Some(plants[plant].clone()),
                    ..Overrides::default()
                })
                .unwrap();
            let report = tracksim::run::run(&w).unwrap().report;
            let json: serde_json::Value = serde_json::from_str(&report.to_json()).unwrap();
            let mut found = Vec::new();
            lengths(&json, "", &mut found);
            prop_assert!(found.len() >= 8, "{found:?}");
            for (key, x) in &found {
                prop_assert!(*x >= 0.0, "{key} = {x} in {}", path.display());
            }
            let errors: Vec<String> = validator
                .iter_errors(&json)
                .map(|e| e.to_string())
                .collect();
            prop_assert!(errors.is_empty(), "{errors:?}");
            ran.set(ran.get() + 1);
            no_detour.set(no_detour.get() + usize::from(report.metrics.detour_length_m == 0.0));
            Ok(())
        })
        .unwrap();
    // Enough worlds ran, and some of them drove no more than their reference.
    assert!(ran.get() >= 20, "{} worlds ran", ran.get());
    assert!(no_detour.get() >= 1, "no world was held up");
    std::fs::remove_dir_all(&dir).unwrap();
}
