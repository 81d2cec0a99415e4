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

/// Every number of `value`, with its path (a table key, or `0` for an array's first item).
fn numbers(value: &toml::Value, path: &mut Vec<String>, out: &mut Vec<(Vec<String>, toml::Value)>) {
    match value {
        toml::Value::Table(table) => {
            for (key, item) in table {
                path.push(key.clone());
                numbers(item, path, out);
                path.pop();
            }
        }
        toml::Value::Array(items) => {
            if let Some(first) = items.first() {
                path.push("0".into());
                numbers(first, path, out);
                path.pop();
            }
        }
        toml::Value::Integer(_) | toml::Value::Float(_) => out.push((path.clone(), value.clone())),
        _ => {}
    }
}

/// `world` with the number at `path` replaced by `value`.
fn with_number(world: &toml::Value, path: &[String], value: toml::Value) -> toml::Value {
    let mut edited = world.clone();
    let mut at = &mut edited;
    for key in path {
        at = match at {
            toml::Value::Array(items) => &mut items[key.parse::<usize>().unwrap()],
            toml::Value::Table(table) => table.get_mut(key).unwrap(),
            _ => unreachable!("a number has no fields"),
        };
    }
    *at = value;
    edited
}

/// The field a refusal names, as a path (`walls[0].thickness` → `walls.0.thickness`), and
/// whether what it says is a bound on that field alone (a constant it must be above,
/// below, within or one of), rather than a relation to another field.
fn refused_by_a_bound(message: &str) -> Option<String> {
    // file:line:col: field: what it must be
    let rest = message.splitn(4, ':').nth(3)?.trim_start();
    let (field, said) = rest.split_once(": ")?;
    // "at least"/"at most" a number: not "at least one sample time To".
    let number_after = |prefix: &str| {
        said.strip_prefix(prefix)
            .is_some_and(|r| r.starts_with(|c: char| c.is_ascii_digit() || c == '-'))
    };
    let bound = number_after("must be at least ")
        || number_after("must be at most ")
        || [
            "must be > ",
            "must be >= ",
            "must be in [",
            "must be in (",
            "must be a finite number > 0",
            "must be one of ",
            "must be within ",
        ]
        .iter()
        .any(|p| said.starts_with(p))
        || said.ends_with("(< 0)");
    bound.then(|| field.replace('[', ".").replace(']', ""))
}

/// The walk of the loader's bounds: every number of every built-in world, resolved on
/// each plant (so every table a world can have, every default written out), set in turn
/// to values at and past the usual bounds. Whenever the loader refuses the value by a
/// bound on that field itself (its message states a constant, `world/limits.rs`'s and
/// `spec::check::range`'s, for that field), the world schema must refuse it too. What
/// the loader refuses by relating two fields (a duration in ticks, a rate in whole
/// ticks, a start that overlaps a wall) is the loader's alone, and is not asked here.
#[test]
fn the_world_schema_refuses_every_value_the_loader_refuses_by_a_bound_on_its_field() {
    use toml::Value::{Float, Integer};
    let validator = jsonschema::validator_for(&shipped("world")).unwrap();
    let mut misses = std::collections::BTreeSet::new();
    let mut asked = 0;
    for name in tracksim::world::builtin_names() {
        for plant in ["physics", "kinematic", "identified"] {
            let text = tracksim::world::builtin_text(name).unwrap();
            let overrides = tracksim::world::Overrides {
                plant: Some(plant.parse().unwrap()),
                ..Default::default()
            };
            let world = tracksim::world::parse(name, "w.toml", text)
                .unwrap()
                .with_overrides(&overrides)
                .unwrap();
            let resolved: toml::Value = toml::from_str(&world.to_toml()).unwrap();
            let as_json = serde_json::to_value(&resolved).unwrap();
            let errors: Vec<String> = validator
                .iter_errors(&as_json)
                .map(|e| e.to_string())
                .collect();
            assert!(
                errors.is_empty(),
                "{name} on {plant}, resolved: {errors:#?}"
            );
            let mut found = Vec::new();
            numbers(&resolved, &mut Vec::new(), &mut found);
            for (path, was) in found {
                let probes = match was {
                    toml::Value::Integer(_) => {
                        vec![Integer(-1), Integer(0), Integer(1), Integer(1_000_000_000)]
                    }
                    _ => vec![
                        Float(-1.0),
                        Float(0.0),
                        Float(1e-9),
                        Float(0.5),
                        Float(1.5),
                        Float(1e9),
                        Float(1e30),
                    ],
                };
                for value in probes {
                    let edited = with_number(&resolved, &path, value.clone());
                    let text = toml::to_string(&edited).unwrap();
                    let Err(refusal) = tracksim::world::parse(name, "w.toml", &text) else {
                        continue;
                    };
                    let refusal = refusal.to_string();
                    if refused_by_a_bound(&refusal).as_deref() != Some(path.join(".").as_str()) {
                        continue;
                    }
                    asked += 1;
                    if validator.is_valid(&serde_json::to_value(&edited).unwrap()) {
                        misses.insert(format!("{} = {value}: {refusal}", path.join(".")));
                    }
                }
            }
        }
    }
    eprintln!("{asked} values refused by a bound on their own field; the schema refused them too");
    assert!(asked > 300, "only {asked} refusals by a bound were tried");
    assert!(
        misses.is_empty(),
        "{} refused by the loader, not by the schema:\n{}",
        misses.len(),
        misses.into_iter().collect::<Vec<_>>().join("\n")
    );
}

#[test]
fn a_typo_inside_a_reference_table_is_reported_at_that_table_and_key() {
    let validator = jsonschema::validator_for(&shipped("world")).unwrap();
    let text = tracksim::world::builtin_text("lab").unwrap();
    let mut world: toml::Value = toml::from_str(text).unwrap();
    let line = world["reference"]["line"].as_table_mut().unwrap();
    let vref = line.remove("vref").unwrap();
    line.insert("vreff".into(), vref);
    let json = serde_json::to_value(&world).unwrap();
    let errors: Vec<(String, String)> = validator
        .iter_errors(&json)
        .map(|e| (e.instance_path().to_string(), e.to_string()))
        .collect();
    // Where an editor puts it: at /reference/line, naming the key, not "none of oneOf".
    assert!(
        errors
            .iter()
            .any(|(at, what)| at == "/reference/line" && what.contains("vreff")),
        "{errors:#?}"
    );
    assert!(
        errors.iter().all(|(_, what)| !what.contains("oneOf")),
        "{errors:#?}"
    );
    // Two variants at once are refused, as the loader refuses them.
    let mut two = serde_json::to_value(toml::from_str::<toml::Value>(text).unwrap()).unwrap();
    two["reference"]["pose"] =
        serde_json::json!({"x": 1.0, "y": 1.0, "theta_f": 0.0, "epsilon": 0.01});
    assert!(!validator.is_valid(&two));
    let edited = toml::to_string(&serde_json::from_value::<toml::Value>(two).unwrap()).unwrap();
    assert!(tracksim::world::parse("lab", "lab.toml", &edited).is_err());
}

#[test]
fn check_json_is_valid_against_the_check_schema() {
    let validator = jsonschema::validator_for(&shipped("check")).unwrap();
    // A suite with a case that passes and one that fails, as CI reads it.
    let out = common::tracksim(&[
        "check",
        "line",
        "closed_room",
        "--plant",
        "kinematic",
        "--json",
    ]);
    assert_eq!(out.status.code(), Some(1));
    let mut json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let errors: Vec<String> = validator
        .iter_errors(&json)
        .map(|e| e.to_string())
        .collect();
    assert!(errors.is_empty(), "{errors:#?}");
    assert_eq!(json["runs"][1]["status"], "fail");
    // Each case's report is a RunReport: the report schema's bounds hold inside it.
    json["runs"][0]["report"]["collisions"] = serde_json::json!(-1);
    assert!(!validator.is_valid(&json));
    json["runs"][0]["report"]["collisions"] = serde_json::json!(0);
    json["status"] = serde_json::json!("passed");
    assert!(!validator.is_valid(&json));
}
