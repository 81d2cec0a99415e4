//! What an external controller costs: the lab on the physics plant (501 steps) with the
//! built-in `scaglia2010`, with the same law out of process in Rust
//! (`examples/protocol_client.rs`, so the difference is the protocol's round trip), and
//! with the Python port (`examples/controllers/scaglia2010.py`).
//!
//! `cargo bench --bench external` (it builds the example first). The per-step round trip
//! is (Rust client − built-in) / 501; the RunReport's `controller.median_ms` measures it
//! from inside.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::path::{Path, PathBuf};
use tracksim::control::ControllerSpec;
use tracksim::world::{Loader, Overrides};

/// The protocol client example, built if it is not.
fn protocol_client() -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let status = std::process::Command::new(cargo)
        .args(["build", "--release", "--example", "protocol_client"])
        .current_dir(root)
        .status()
        .expect("cargo builds the example");
    assert!(status.success());
    let exe = std::env::current_exe().unwrap();
    exe.parent()
        .and_then(Path::parent)
        .unwrap()
        .join("examples/protocol_client")
}

fn lab(tracker: &str, controller: Option<String>) -> tracksim::world::World {
    let mut loader = Loader::builtin();
    if let Some(command) = controller {
        let spec = ControllerSpec::from_command_line(&command, Path::new(".")).unwrap();
        loader = loader.with_controller(tracker, spec).unwrap();
    }
    loader
        .load("lab")
        .unwrap()
        .with_overrides(&Overrides {
            plant: Some("physics".parse().unwrap()),
            tracker: Some(tracker.parse().unwrap()),
            ..Overrides::default()
        })
        .unwrap()
}

fn bench(c: &mut Criterion) {
    let client = protocol_client();
    let python = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/controllers/scaglia2010.py");
    let worlds = [
        ("built_in", lab("scaglia2010", None)),
        (
            "rust_client",
            lab("rust_client", Some(client.display().to_string())),
        ),
        (
            "python_port",
            lab("python_port", Some(format!("python3 {}", python.display()))),
        ),
    ];
    let mut group = c.benchmark_group("external_lab_physics");
    group.sample_size(10);
    for (name, world) in &worlds {
        let steps = tracksim::run::run(world).unwrap().report.steps;
        assert_eq!(steps, 501, "the lab is 501 steps");
        group.bench_function(*name, |b| {
            b.iter(|| {
                black_box(
                    tracksim::run::run(world)
                        .unwrap()
                        .report
                        .metrics
                        .max_error_m,
                )
            })
        });
    }
    group.finish();
    for (name, world) in &worlds[1..] {
        let report = tracksim::run::run(world).unwrap().report;
        let c = report.controller.unwrap();
        println!(
            "{name}: reply per step median {:.1} µs, p99 {:.1} µs, max {:.1} µs",
            c.median_ms * 1e3,
            c.p99_ms * 1e3,
            c.max_ms * 1e3
        );
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
