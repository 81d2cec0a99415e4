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
use tracksim::record::foxglove::Foxglove;
use tracksim::record::Recorder;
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
            b.iter(|| black_box(tracksim::sim::simulate(&world).unwrap()))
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
            b.iter(|| black_box(tracksim::sim::simulate(&world).unwrap()))
        });
    }
    group.finish();

    // Recording: the same 50 s lab run written to an MCAP file, against not recording.
    let lab = world::load("lab")
        .unwrap()
        .with_overrides(&Overrides {
            plant: Some(tracksim::world::PlantName::PHYSICS),
            ..Overrides::default()
        })
        .unwrap();
    let mut group = c.benchmark_group("lab_50s_recording");
    group.sample_size(20);
    group.bench_function("no_log", |b| {
        b.iter(|| black_box(tracksim::run::run(&lab).unwrap()))
    });
    let path = std::env::temp_dir().join("tracksim-bench.mcap");
    group.bench_function("mcap_file", |b| {
        b.iter(|| {
            let file = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
            let mut recorder = Recorder::<_, Foxglove>::start(&lab, file, None).unwrap();
            let outcome = tracksim::run::run_with(&lab, &mut recorder).unwrap();
            black_box(recorder.finish(&outcome.trace, &outcome.report).unwrap());
        })
    });
    group.finish();

    let world = world::load("lab").unwrap();
    let scene = tracksim::sim::build_scene(&world);
    let mut laser = Laser::new(*world.laser().unwrap(), 0);
    c.bench_function("lab_scan_181_beams", |b| {
        b.iter(|| black_box(laser.scan(scene.as_ref(), world.start(), 0.0)))
    });

    // A 400 × 400 map_server map (20 m at 5 cm): an outer wall, a grid of rooms with
    // doors, and scattered pillars; read, thresholded and merged into rectangles.
    let dir = std::env::temp_dir().join(format!("tracksim-bench-map-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let n = 400u32;
    let mut pgm = format!("P5\n{n} {n}\n255\n").into_bytes();
    for r in 0..n {
        for col in 0..n {
            let wall = r < 4 || col < 4 || r >= n - 4 || col >= n - 4;
            let rooms = (r % 80 < 2 || col % 80 < 2) && (r % 80 > 30 || col % 80 > 30);
            let clear = (150..250).contains(&r) && (150..250).contains(&col);
            let pillar = (r * 7 + col * 13) % 97 == 0 && !clear;
            pgm.push(if wall || rooms || pillar { 0 } else { 254 });
        }
    }
    std::fs::write(dir.join("map.pgm"), pgm).unwrap();
    std::fs::write(
        dir.join("map.yaml"),
        "image: map.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n\
         occupied_thresh: 0.65\nfree_thresh: 0.196\n",
    )
    .unwrap();
    let yaml = dir.join("map.yaml");
    c.bench_function("map_load_400x400", |b| {
        b.iter(|| black_box(tracksim::world::occupancy::load(&yaml).unwrap()))
    });
    // And the whole world: parsed, the map read, its rectangles colliders in rapier.
    let text = "duration = 1.0\n[start]\nx = 10.0\ny = 10.5\ntheta = 0.0\n\
                [reference.line]\na = [10.0, 10.5]\nb = [12.0, 10.5]\nvref = 0.3\n\
                [tracker]\nkx = 0.9\nky = 0.9\nktheta = 0.9\nto = 0.1\n\
                [plant]\nkind = \"physics\"\n[map]\nyaml = \"map.yaml\"\n";
    c.bench_function("map_world_and_scene_400x400", |b| {
        b.iter(|| {
            let world = tracksim::world::parse_in("map", "map.toml", text, &dir).unwrap();
            black_box(tracksim::sim::build_scene(&world))
        })
    });
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, bench);
criterion_main!(benches);
