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

/// `lab` with one field set to `value` (a path of table keys; `walls` is the first wall):
/// whether the loader takes it, and whether the world schema does.
fn loader_and_schema(
    validator: &jsonschema::Validator,
    path: &[&str],
    value: toml::Value,
) -> (bool, bool) {
    let text = tracksim::world::builtin_text("lab").unwrap();
    let mut world: toml::Value = toml::from_str(text).unwrap();
    let mut table = &mut world;
    for key in &path[..path.len() - 1] {
        table = match table {
            toml::Value::Array(items) => items[0].get_mut(*key).unwrap(),
            other => {
                let next = other.as_table_mut().unwrap().entry(key.to_string());
                next.or_insert_with(|| toml::Value::Table(toml::Table::new()))
            }
        };
        if let toml::Value::Array(items) = table {
            table = &mut items[0];
        }
    }
    table
        .as_table_mut()
        .unwrap()
        .insert(path[path.len() - 1].to_string(), value);
    let edited = toml::to_string(&world).unwrap();
    let loads = tracksim::world::parse("lab", "lab.toml", &edited).is_ok();
    let valid = validator.is_valid(&serde_json::to_value(&world).unwrap());
    (loads, valid)
}

#[test]
fn the_world_schema_refuses_what_the_loader_refuses_by_a_bound_on_one_field() {
    use toml::Value::{Float, Integer};
    let validator = jsonschema::validator_for(&shipped("world")).unwrap();
    let max_beams = i64::from(tracksim::world::limits::MAX_BEAMS);
    // (field, values the loader refuses, values it takes)
    let cases: Vec<(&[&str], Vec<toml::Value>, Vec<toml::Value>)> = vec![
        (
            &["duration"],
            vec![Float(-1.0), Float(0.0)],
            vec![Float(5.0)],
        ),
        (
            &["tracker", "to"],
            vec![Float(0.0), Float(-0.1)],
            vec![Float(0.05)],
        ),
        (
            &["tracker", "kx"],
            vec![Float(0.0), Float(1.0)],
            vec![Float(0.5)],
        ),
        (
            &["tracker", "ky"],
            vec![Float(0.0), Float(1.5)],
            vec![Float(0.99)],
        ),
        (
            &["tracker", "ktheta"],
            vec![Float(-0.2), Float(1.0)],
            vec![Float(0.1)],
        ),
        (
            &["sim", "dt"],
            vec![Float(0.0), Float(1e-6)],
            vec![Float(0.0005)],
        ),
        (
            &["laser", "beams"],
            vec![Integer(0), Integer(1), Integer(max_beams + 1)],
            vec![Integer(2), Integer(max_beams)],
        ),
        (
            &["laser", "fov_rad"],
            vec![Float(0.0), Float(6.3)],
            vec![Float(3.0)],
        ),
        (
            &["laser", "range_m"],
            vec![Float(0.0), Float(1e5)],
            vec![Float(4.0)],
        ),
        (
            &["laser", "rate_hz"],
            vec![Float(0.0), Float(-5.0)],
            vec![Float(5.0)],
        ),
        (&["laser", "noise_m"], vec![Float(-0.001)], vec![Float(0.0)]),
        (
            &["walls", "thickness"],
            vec![Float(-0.1), Float(0.0), Float(2e4)],
            vec![Float(0.2)],
        ),
    ];
    for (path, refused, taken) in cases {
        for value in refused {
            let (loads, valid) = loader_and_schema(&validator, path, value.clone());
            assert!(!loads, "{path:?} = {value}: the loader takes it");
            assert!(
                !valid,
                "{path:?} = {value}: the loader refuses it, the schema does not"
            );
        }
        for value in taken {
            let (loads, valid) = loader_and_schema(&validator, path, value.clone());
            assert!(
                loads && valid,
                "{path:?} = {value}: loader {loads}, schema {valid}"
            );
        }
    }
}
