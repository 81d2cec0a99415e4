//! The log's writer thread (`record::pipe`): the bytes do not depend on how fast it
//! writes, and an error on it reaches the run, which stops, and the finish, which fails.

use std::io::{Cursor, Seek, SeekFrom, Write};
use std::time::Duration;
use tracksim::record::foxglove::Foxglove;
use tracksim::record::Recorder;
use tracksim::world::{self, Overrides, PlantName, World};

fn lab(plant: PlantName) -> World {
    world::load("lab")
        .unwrap()
        .with_overrides(&Overrides {
            plant: Some(plant),
            ..Overrides::default()
        })
        .unwrap()
}

/// A log in memory that takes `pause` over every write: a disk slower than the run.
struct Slow {
    log: Cursor<Vec<u8>>,
    pause: Duration,
    writes: usize,
}

impl Write for Slow {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        std::thread::sleep(self.pause);
        self.writes += 1;
        self.log.write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl Seek for Slow {
    fn seek(&mut self, to: SeekFrom) -> std::io::Result<u64> {
        self.log.seek(to)
    }
}

fn record<W: tracksim::record::sink::LogWrite>(world: &World, sink: W) -> (W, u64) {
    let mut recorder = Recorder::<_, Foxglove>::start(world, sink, None).unwrap();
    let outcome = tracksim::run::run_with(world, &mut recorder).unwrap();
    let (sink, _) = recorder.finish(&outcome.trace, &outcome.report).unwrap();
    (sink, outcome.trace.counters.ticks)
}

/// A writer slower than the simulation holds it back (one batch queued at most) but
/// writes the same bytes as one that keeps up.
#[test]
fn a_slow_disk_writes_the_same_bytes() {
    let world = lab(PlantName::PHYSICS);
    let (fast, _) = record(&world, Cursor::new(Vec::new()));
    let slow = Slow {
        log: Cursor::new(Vec::new()),
        pause: Duration::from_micros(200),
        writes: 0,
    };
    let (slow, _) = record(&world, slow);
    assert!(slow.writes > 50, "{} writes", slow.writes);
    assert!(slow.log.get_ref() == fast.get_ref(), "the bytes differ");
}

/// A disk of `room` bytes: a write past it fails.
struct Full {
    log: Cursor<Vec<u8>>,
    room: u64,
}

impl Write for Full {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if self.log.position() + buf.len() as u64 > self.room {
            return Err(std::io::Error::other("disk full"));
        }
        self.log.write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl Seek for Full {
    fn seek(&mut self, to: SeekFrom) -> std::io::Result<u64> {
        self.log.seek(to)
    }
}

/// A disk that fills part-way: the run stops within seconds of it, and the finish returns
/// the disk's error.
#[test]
fn a_full_disk_stops_the_run_and_fails_the_finish() {
    let world = lab(PlantName::KINEMATIC);
    let sink = Full {
        log: Cursor::new(Vec::new()),
        room: 100_000,
    };
    let mut recorder = Recorder::<_, Foxglove>::start(&world, sink, None).unwrap();
    let outcome = tracksim::run::run_with(&world, &mut recorder).unwrap();
    let all = (world.duration() / world.dt()).round() as u64;
    assert!(
        outcome.trace.counters.interrupted && outcome.trace.counters.ticks < all / 2,
        "ran {} of {all} ticks",
        outcome.trace.counters.ticks
    );
    let error = recorder
        .finish(&outcome.trace, &outcome.report)
        .err()
        .expect("the finish fails");
    let chain: Vec<String> =
        std::iter::successors(Some(&error as &dyn std::error::Error), |e| e.source())
            .map(|e| e.to_string())
            .collect();
    assert!(chain.iter().any(|e| e.contains("disk full")), "{chain:?}");
}
