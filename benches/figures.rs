//! What figures cost: drawing a run's seven SVGs from its replay, and turning one of them
//! (`xy`, the largest: path, walls and the obstacle map) into PNG and PDF.
//!
//! `cargo bench --bench figures`. The lab run on the physics plant, recorded once.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use tracksim::figure::{self, export};
use tracksim::record::LogProfile;
use tracksim::world::{self, Overrides};

fn bench(c: &mut Criterion) {
    let world = world::load("lab")
        .unwrap()
        .with_overrides(&Overrides {
            plant: Some("physics".parse().unwrap()),
            ..Overrides::default()
        })
        .unwrap();
    let dir = std::env::temp_dir().join(format!("tracksim-bench-figures-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let log = dir.join("lab.mcap");
    std::fs::write(
        &log,
        tracksim::run::record_to_memory(&world, LogProfile::Foxglove).unwrap(),
    )
    .unwrap();
    let replay = tracksim::replay::load(&log).unwrap();
    let drawn = figure::run_figures(&replay).unwrap();
    let xy = drawn.iter().find(|d| d.stem == "xy").unwrap().svg.clone();
    let mut group = c.benchmark_group("figures");
    group.sample_size(10);
    group.bench_function("lab_run_svgs", |b| {
        b.iter(|| black_box(figure::run_figures(&replay).unwrap()))
    });
    group.bench_function("xy_png", |b| {
        b.iter(|| black_box(export::png(&xy).unwrap()))
    });
    group.bench_function("xy_pdf", |b| {
        b.iter(|| black_box(export::pdf(&xy).unwrap()))
    });
    group.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, bench);
criterion_main!(benches);
