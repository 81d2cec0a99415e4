//! What recording costs: the 50 s `lab` run on the physics plant, unrecorded and recorded
//! to an MCAP file, in alternation, pair by pair.
//!
//! `cargo bench --bench recording_cost [-- PAIRS]` (default 40). Criterion's
//! `lab_50s_recording` group measures the two one after the other, so a machine whose
//! speed drifts between them (a shared one does) moves the ratio; here each recorded run
//! is timed next to an unrecorded one, and the median of the pairs' ratios is printed
//! with its quartiles.

use std::time::Instant;
use tracksim::record::foxglove::Foxglove;
use tracksim::record::Recorder;
use tracksim::world::{self, Overrides, PlantName};

fn median_and_quartiles(mut x: Vec<f64>) -> (f64, f64, f64) {
    x.sort_by(f64::total_cmp);
    let at = |q: f64| x[((x.len() - 1) as f64 * q).round() as usize];
    (at(0.5), at(0.25), at(0.75))
}

fn main() {
    let pairs: usize = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(40);
    let lab = world::load("lab")
        .unwrap()
        .with_overrides(&Overrides {
            plant: Some(PlantName::PHYSICS),
            ..Overrides::default()
        })
        .unwrap();
    let path = std::env::temp_dir().join(format!("tracksim-cost-{}.mcap", std::process::id()));
    let unrecorded = || {
        let t = Instant::now();
        std::hint::black_box(tracksim::run::run(&lab).unwrap());
        t.elapsed().as_secs_f64()
    };
    let recorded = || {
        let t = Instant::now();
        let file = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
        let mut recorder = Recorder::<_, Foxglove>::start(&lab, file, None).unwrap();
        let outcome = tracksim::run::run_with(&lab, &mut recorder).unwrap();
        std::hint::black_box(recorder.finish(&outcome.trace, &outcome.report).unwrap());
        t.elapsed().as_secs_f64()
    };
    for _ in 0..3 {
        unrecorded();
        recorded();
    }
    let (mut a, mut b, mut ratio) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..pairs {
        let (x, y) = (unrecorded(), recorded());
        a.push(x);
        b.push(y);
        ratio.push(y / x);
    }
    let _ = std::fs::remove_file(&path);
    let (ma, _, _) = median_and_quartiles(a);
    let (mb, _, _) = median_and_quartiles(b);
    let (m, q1, q3) = median_and_quartiles(ratio);
    println!(
        "lab 50 s, physics, {pairs} pairs: unrecorded {:.1} ms, recorded {:.1} ms (medians); \
         recorded/unrecorded {m:.3} (quartiles {q1:.3}–{q3:.3})",
        ma * 1e3,
        mb * 1e3
    );
}
