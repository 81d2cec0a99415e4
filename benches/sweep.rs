//! The study's default grid: 8 Vref × 2 To × the kinematic, physics and identified plants
//! on the circle (48 runs), on the machine's cores, as `tracksim sweep circle` runs it
//! (results written, tables not).
//!
//! `cargo bench --bench sweep`; the target is under 5 s wall on 2 cores.

use criterion::{criterion_group, criterion_main, Criterion};
use tracksim::study::{grid, sweep};

fn bench(c: &mut Criterion) {
    let study = sweep::Study {
        world_name: "circle".into(),
        world_text: tracksim::world::builtin_text("circle").unwrap().into(),
        sets: Vec::new(),
        registry: tracksim::registry::Registry::shared_builtin(),
    };
    let axes = grid::Axes {
        trackers: vec![tracksim::control::TrackerName::SCAGLIA2010],
        plants: tracksim::registry::Registry::builtin().plant_names(),
        tos: vec![0.1, 0.05],
        vrefs: grid::parse_vref("0.1:0.8:0.1").unwrap(),
        seeds: 1,
    };
    let points = grid::grid("circle", &axes, "");
    let out = std::env::temp_dir().join(format!("tracksim-bench-sweep-{}", std::process::id()));
    let options = sweep::RunOptions {
        jobs: std::thread::available_parallelism().map_or(1, |n| n.get()),
        logs: None,
    };
    let mut group = c.benchmark_group("sweep");
    group.sample_size(10);
    group.bench_function("circle_grid_8x2x3", |b| {
        b.iter(|| {
            // A fresh directory each time, or the sweep would resume and skip every point.
            let _ = std::fs::remove_dir_all(&out);
            let counts = sweep::run(&study, &points, &out, options, &|_: &str| {}).unwrap();
            assert_eq!(counts.done, points.len());
        })
    });
    group.finish();
    let _ = std::fs::remove_dir_all(&out);
}

criterion_group!(benches, bench);
criterion_main!(benches);
