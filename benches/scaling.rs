//! How the cost grows: the lab's cost per simulated second against its duration, the
//! laser's beams, boxes that nothing sees or touches, and the size of a map; and a
//! sweep's wall time against its number of points, on one and two jobs. Prints the
//! README's scaling tables (Markdown), each figure the median of a few runs.
//!
//! `cargo bench --bench scaling [-- quick]` (quick: one run a figure, for a look).

use std::path::Path;
use std::time::Instant;
use tracksim::study::{grid, sweep};
use tracksim::world::{self, Overrides, PlantName, World};

/// The median of `n` timings of `f`, s.
fn median_s(n: usize, mut f: impl FnMut()) -> f64 {
    let mut t: Vec<f64> = (0..n)
        .map(|_| {
            let start = Instant::now();
            f();
            start.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

fn on_physics(w: World) -> World {
    w.with_overrides(&Overrides {
        plant: Some(PlantName::PHYSICS),
        ..Overrides::default()
    })
    .unwrap()
}

/// The lab with `edit` applied to its text, loaded from `dir` (so a map's files are
/// found), on the physics plant.
fn lab_with(dir: &Path, edit: impl Fn(String) -> String) -> World {
    let text = edit(world::builtin_text("lab").unwrap().to_string());
    let path = dir.join("lab.toml");
    std::fs::write(&path, text).unwrap();
    on_physics(world::load(path.to_str().unwrap()).unwrap())
}

fn run(world: &World) {
    std::hint::black_box(tracksim::run::run(world).unwrap());
}

/// `boxes` boxes of 0.3 m in rows beyond the lab's east wall, 23 m and more away: out
/// of the laser's 8 m and of the robot's way.
fn boxes_outside(boxes: usize, movable: bool) -> String {
    let mut s = String::new();
    for i in 0..boxes {
        let (x, y) = (30.0 + (i % 100) as f64, -50.0 + (i / 100) as f64);
        s += &format!("\n[[boxes]]\ncenter = [{x}, {y}]\nsize = [0.3, 0.3]\n");
        if movable {
            s += "movable = true\n";
        }
    }
    s
}

/// A map_server map of `cells` × `cells` pixels over a 13 m square holding the lab's
/// outer walls and partition: (yaml, pgm) written into `dir`.
fn write_map(dir: &Path, cells: usize) {
    let resolution = 13.0 / cells as f64;
    let (x0, y0) = (-4.5, -7.5);
    let wall = |x: f64, y: f64| {
        let near = |a: f64, b: f64| (a - b).abs() < 0.05 + resolution / 2.0;
        let inside_x = (-4.0..=7.0).contains(&x);
        let inside_y = (-7.0..=5.0).contains(&y);
        ((near(y, -7.0) || near(y, 5.0)) && inside_x)
            || ((near(x, -4.0) && !(-0.5..0.5).contains(&y)) || near(x, 7.0)) && inside_y
            || near(y, -1.0) && inside_x && !(0.77..1.97).contains(&x)
    };
    let mut pgm = format!("P5\n{cells} {cells}\n255\n").into_bytes();
    for row in 0..cells {
        // Row 0 is the image's top: the largest y.
        let y = y0 + (cells - row) as f64 * resolution - resolution / 2.0;
        for col in 0..cells {
            let x = x0 + col as f64 * resolution + resolution / 2.0;
            pgm.push(if wall(x, y) { 0 } else { 254 });
        }
    }
    std::fs::write(dir.join("map.pgm"), pgm).unwrap();
    std::fs::write(
        dir.join("map.yaml"),
        format!(
            "image: map.pgm\nresolution: {resolution}\norigin: [{x0}, {y0}, 0.0]\n\
             negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"
        ),
    )
    .unwrap();
}

/// The lab's walls replaced by a map of `cells`² pixels: the text up to its first
/// `[[walls]]`, then the map and the lab's two boxes.
fn lab_on_a_map(text: String) -> String {
    let head = &text[..text.find("[[walls]]").unwrap()];
    let boxes = &text[text.find("[[boxes]]").unwrap()..];
    format!("{head}\n[map]\nyaml = \"map.yaml\"\n\n{boxes}")
}

fn main() {
    let quick = std::env::args().any(|a| a == "quick");
    let n = if quick { 1 } else { 3 };
    let dir = std::env::temp_dir().join(format!("tracksim-scaling-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();

    println!("| lab, physics plant | simulated | wall (median) | wall per simulated s | real-time factor |");
    println!("|---|---|---|---|---|");
    for duration in [10.0, 100.0, 1000.0, 3600.0] {
        let w = lab_with(&dir, |t| {
            t.replace("duration = 50.0", &format!("duration = {duration:.1}"))
        });
        let runs = if duration > 500.0 { 1 } else { n };
        let s = median_s(runs, || run(&w));
        println!(
            "| duration {duration} s | {duration} s | {s:.3} s | {:.2} ms | {:.0}× |",
            1e3 * s / duration,
            duration / s
        );
    }
    for beams in [45, 181, 361, 1081] {
        let w = lab_with(&dir, |t| {
            t.replace("beams = 181", &format!("beams = {beams}"))
        });
        let s = median_s(n, || run(&w));
        println!(
            "| {beams} beams | 50 s | {s:.3} s | {:.2} ms | {:.0}× |",
            1e3 * s / 50.0,
            50.0 / s
        );
    }
    // Set-up included: the world read and built, its scene too.
    for movable in [false, true] {
        for boxes in [0, 100, 1000, 10_000] {
            let text =
                world::builtin_text("lab").unwrap().to_string() + &boxes_outside(boxes, movable);
            let path = dir.join("boxes.toml");
            std::fs::write(&path, &text).unwrap();
            let s = median_s(n, || {
                run(&on_physics(world::load(path.to_str().unwrap()).unwrap()))
            });
            let kind = if movable { "movable" } else { "static" };
            println!(
                "| {boxes} {kind} boxes out of sight | 50 s | {s:.3} s | {:.2} ms | {:.0}× |",
                1e3 * s / 50.0,
                50.0 / s
            );
        }
    }
    for cells in [100, 500, 1000, 2000] {
        write_map(&dir, cells);
        let text = lab_on_a_map(world::builtin_text("lab").unwrap().to_string());
        let path = dir.join("map_lab.toml");
        std::fs::write(&path, &text).unwrap();
        let s = median_s(n, || {
            run(&on_physics(world::load(path.to_str().unwrap()).unwrap()))
        });
        println!(
            "| a {cells}² map (walls read from it) | 50 s | {s:.3} s | {:.2} ms | {:.0}× |",
            1e3 * s / 50.0,
            50.0 / s
        );
    }

    println!();
    println!("| sweep of the circle | points | wall, 1 job | wall, 2 jobs | per point, 2 jobs |");
    println!("|---|---|---|---|---|");
    let study = sweep::Study {
        world_name: "circle".into(),
        world_text: world::builtin_text("circle").unwrap().into(),
        sets: Vec::new(),
        registry: tracksim::registry::Registry::shared_builtin(),
    };
    // The physics plant (its link draws from the seed: no run is shared), 8 Vref × 2 To,
    // then more seeds.
    for (vrefs, seeds) in [
        ("0.4", 4),
        ("0.1:0.8:0.1", 5),
        ("0.1:0.8:0.1", 50),
        ("0.1:0.8:0.1", 125),
    ] {
        let axes = grid::Axes {
            trackers: vec![tracksim::control::TrackerName::SCAGLIA2010],
            plants: vec![PlantName::PHYSICS],
            tos: vec![0.1, 0.05],
            vrefs: grid::parse_vref(vrefs).unwrap(),
            seeds,
        };
        let points = grid::grid("circle", &axes, "");
        let out = dir.join("sweep");
        let mut wall = [0.0; 2];
        for (k, jobs) in [1, 2].into_iter().enumerate() {
            let runs = if points.len() > 500 { 1 } else { n };
            wall[k] = median_s(runs, || {
                let _ = std::fs::remove_dir_all(&out);
                let options = sweep::RunOptions { jobs, logs: None };
                let counts = sweep::run(&study, &points, &out, options, &|_: &str| {}).unwrap();
                assert_eq!(counts.done, points.len());
            });
        }
        println!(
            "| physics plant | {} | {:.2} s | {:.2} s | {:.1} ms |",
            points.len(),
            wall[0],
            wall[1],
            1e3 * wall[1] / points.len() as f64
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
