//! The shipped JSON Schemas: the same as the types generate, and every world file and
//! every kind of telemetry message valid against them.

mod common;

use std::path::{Path, PathBuf};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn shipped(name: &str) -> serde_json::Value {
    let path = root().join("schemas").join(format!("{name}.schema.json"));
    serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap()
}

#[test]
fn the_shipped_schemas_are_the_generated_ones() {
    for (name, schema) in tracksim::schema::ALL {
        assert_eq!(
            shipped(name),
            schema(),
            "schemas/{name}.schema.json is stale: regenerate it with `tracksim schema {name}`"
        );
    }
}

/// Every `.toml` world under `dir`, recursively.
fn worlds_under(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            worlds_under(&path, out);
        } else if path.extension().is_some_and(|e| e == "toml") {
            out.push(path);
        }
    }
}

#[test]
fn every_shipped_world_file_is_valid_against_the_world_schema() {
    let validator = jsonschema::validator_for(&shipped("world")).unwrap();
    let mut files = Vec::new();
    for dir in ["worlds", "examples"] {
        worlds_under(&root().join(dir), &mut files);
    }
    assert!(files.len() >= 9, "{files:?}");
    for path in files {
        let text = std::fs::read_to_string(&path).unwrap();
        let value: toml::Value = toml::from_str(&text).unwrap();
        let json = serde_json::to_value(value).unwrap();
        let errors: Vec<String> = validator
            .iter_errors(&json)
            .map(|e| e.to_string())
            .collect();
        assert!(errors.is_empty(), "{}: {errors:#?}", path.display());
    }
    // And the schema refuses what the loader refuses: an unknown field in a valid world.
    let text = tracksim::world::builtin_text("circle").unwrap();
    let mut world = serde_json::to_value(toml::from_str::<toml::Value>(text).unwrap()).unwrap();
    assert!(validator.is_valid(&world));
    world["tracker"]["bogus"] = serde_json::json!(1.0);
    assert!(!validator.is_valid(&world));
}

#[test]
fn every_telemetry_message_of_a_lab_log_is_valid_against_its_schema() {
    let world = tracksim::world::load("lab")
        .unwrap()
        .with_overrides(&tracksim::world::Overrides {
            plant: Some(tracksim::world::PlantName::PHYSICS),
            tracker: Some(tracksim::control::TrackerName::KANAYAMA1990),
            ..Default::default()
        })
        .unwrap();
    let (_, contents) = common::record_in_memory(&world);
    for (topic, name) in [
        ("/control", "control"),
        ("/wheels", "wheels"),
        ("/run/summary", "summary"),
    ] {
        let validator = jsonschema::validator_for(&shipped(name)).unwrap();
        let mut n = 0;
        for m in contents.on(topic) {
            let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
            let errors: Vec<String> = validator.iter_errors(&v).map(|e| e.to_string()).collect();
            assert!(errors.is_empty(), "{topic}: {errors:#?}");
            n += 1;
        }
        assert!(n > 0, "no {topic}");
    }
}

#[test]
fn every_run_report_is_valid_against_the_report_schema() {
    let validator = jsonschema::validator_for(&shipped("report")).unwrap();
    let mut checked = 0;
    for name in tracksim::world::builtin_names() {
        for plant in [
            tracksim::world::PlantName::PHYSICS,
            tracksim::world::PlantName::KINEMATIC,
        ] {
            let world = tracksim::world::load(name)
                .unwrap()
                .with_overrides(&tracksim::world::Overrides {
                    plant: Some(plant.clone()),
                    ..Default::default()
                })
                .unwrap();
            let report = tracksim::run::run(&world).unwrap().report;
            let json: serde_json::Value = serde_json::from_str(&report.to_json()).unwrap();
            let errors: Vec<String> = validator
                .iter_errors(&json)
                .map(|e| e.to_string())
                .collect();
            assert!(errors.is_empty(), "{name} {plant}: {errors:#?}");
            checked += 1;
        }
    }
    assert_eq!(checked, 2 * tracksim::world::builtin_names().len());
    // And it refuses what is not a report: a status it does not know, a count below zero.
    let world = tracksim::world::load("line").unwrap();
    let mut json: serde_json::Value =
        serde_json::from_str(&tracksim::run::run(&world).unwrap().report.to_json()).unwrap();
    json["status"] = serde_json::json!("maybe");
    assert!(!validator.is_valid(&json));
    json["status"] = serde_json::json!("pass");
    json["collisions"] = serde_json::json!(-1);
    assert!(!validator.is_valid(&json));
    json["collisions"] = serde_json::json!(0);
    assert!(validator.is_valid(&json));
    // Every length is at least 0 (tests/lengths.rs holds the runs to it).
    json["detour_length_m"] = serde_json::json!(-0.019);
    assert!(!validator.is_valid(&json));
}
