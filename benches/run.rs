//! Real-time factor of whole runs: the circle at 0.37 m/s for 60 simulated seconds.
//!
//! `cargo bench --bench run`; criterion reports the wall time per run, and the real-time
//! factor is the simulated time divided by it. Physics at the fidelity of a 1 ms step
//! (wheel, tyre, motor and PID model every 1 ms), with rapier stepping every 1 ms and
//! every 5 ms. Also: the `lab` world (50 s, laser at 10 Hz) on the physics and the
//! identified plant, and one 181-beam scan in it, whose cost times the run's 501 scans is
//! the laser's share of the run.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use tracksim::sensors::laser::Laser;
use tracksim::world::{self, Overrides, World};

fn circle_60s(plant: &str, rigid_body_dt: f64) -> World {
    let text = world::builtin_text("circle")
        .unwrap()
        .replace("duration = 35.0", "duration = 60.0")
        .replace("freeze_at = 27.3\n", "")
        .replace(
            "[criteria]",
            &format!("[sim]\nrigid_body_dt = {rigid_body_dt}\n\n[criteria]"),
        );
    world::parse("circle", "<bench>", &text)
        .unwrap()
        .with_overrides(&Overrides {
            vref: Some(0.37),
            plant: Some(plant.parse().unwrap()),
            ..Overrides::default()
        })
        .unwrap()
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("circle_60s");
    group.sample_size(20);
    for (name, plant, rigid) in [
        ("kinematic", "kinematic", 0.001),
        ("physics_rapier_1ms", "physics", 0.001),
        ("physics_rapier_5ms", "physics", 0.005),
    ] {
        let world = circle_60s(plant, rigid);
        group.bench_function(name, |b| {
            b.iter(|| black_box(tracksim::sim::simulate(&world)))
        });
    }
    group.finish();

    let mut group = c.benchmark_group("lab_50s");
    group.sample_size(20);
    for (plant, rigid) in [
        ("physics", 0.001),
        ("physics", 0.005),
        ("identified", 0.005),
    ] {
        let text = world::builtin_text("lab").unwrap().replace(
            "[criteria]",
            &format!("[sim]\nrigid_body_dt = {rigid}\n\n[criteria]"),
        );
        let world = world::parse("lab", "<bench>", &text)
            .unwrap()
            .with_overrides(&Overrides {
                plant: Some(plant.parse().unwrap()),
                ..Overrides::default()
            })
            .unwrap();
        let name = format!("{plant}_rapier_{}ms", (rigid * 1000.0) as u32);
        group.bench_function(name, |b| {
            b.iter(|| black_box(tracksim::sim::simulate(&world)))
        });
    }
    group.finish();

    // Recording: the same 50 s lab run written to an MCAP file, against not recording.
    let lab = world::load("lab")
        .unwrap()
        .with_overrides(&Overrides {
            plant: Some(tracksim::world::PlantKind::Physics),
            ..Overrides::default()
        })
        .unwrap();
    let mut group = c.benchmark_group("lab_50s_recording");
    group.sample_size(20);
    group.bench_function("no_log", |b| b.iter(|| black_box(tracksim::run::run(&lab))));
    let path = std::env::temp_dir().join("tracksim-bench.mcap");
    group.bench_function("mcap_file", |b| {
        b.iter(|| {
            let file = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
            let mut recorder = tracksim::record::Recorder::new(&lab, file, None).unwrap();
            let outcome = tracksim::run::run_with(&lab, &mut recorder);
            black_box(recorder.finish(&outcome.trace, &outcome.report).unwrap());
        })
    });
    group.finish();

    let world = world::load("lab").unwrap();
    let scene = tracksim::sim::build_scene(&world);
    let mut laser = Laser::new(world.laser.unwrap(), 0);
    c.bench_function("lab_scan_181_beams", |b| {
        b.iter(|| black_box(laser.scan(scene.as_ref(), world.start, 0.0)))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
