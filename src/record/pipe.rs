//! The writer thread: what the recorder logs goes in as [`Entry`]s, and the profile's
//! messages come out of it into the MCAP file.
//!
//! The simulation only copies what it logs (a sample, a scan, the map) into an entry;
//! encoding it (protobuf, CDR, JSON), MCAP's framing and CRCs, zstd and the file's writes
//! all happen beside it, as rosbag2's recorder writes from a cache consumer thread of its
//! own (`rosbag2_cpp/cache/cache_consumer.cpp`). Entries go over in batches, one per
//! simulated second (the recorder's flush, which also closes the chunk), through a channel
//! that queues [`BATCHES_QUEUED`]: besides the batch being filled, at most that many wait
//! and one is being written, so the writer is never more than two seconds behind and
//! memory stays bounded by what a few seconds log.
//!
//! The thread calls the profile with the same arguments, in the same order, as the
//! recorder would on its own thread, so the bytes do not depend on where, or how fast,
//! the writing happens (tests compare them).

use super::control::{SummaryMessage, WheelsMessage};
use super::error::RecordError;
use super::profile::{Level, Profile};
use super::sink::Sink;
use super::topic::{self, Name};
use crate::map::MapGrid;
use crate::pose::Pose;
use crate::sensors::laser::Scan;
use crate::sim::Sample;
use std::sync::mpsc::{channel, sync_channel, Receiver, Sender, SyncSender};
use std::thread::JoinHandle;

/// Batches queued for the writer, besides the one it is writing, before the simulation
/// waits for it.
pub const BATCHES_QUEUED: usize = 1;

/// One thing to log, at its log time in ns. Large payloads are boxed so that the many
/// small entries (ticks, wheels) stay small.
pub enum Entry {
    /// A control sample: the profile's poses and transforms.
    Sample(u64, Box<Sample>),
    /// A completed sample: [`topic::CONTROL`].
    Control(u64, Box<Sample>),
    /// A laser scan: [`topic::SCAN`].
    Scan(u64, Box<Scan>),
    /// A `/wheels` message: [`topic::WHEELS`].
    Wheels(u64, WheelsMessage),
    /// The run's counters at the end: [`topic::SUMMARY`].
    Summary(u64, Box<SummaryMessage>),
    /// A message of a JSON topic declared at run time: its topic and its text.
    Json(u64, Name, String),
    /// An event of the run, at its level: `/events` (`/rosout` in ROS 2).
    Event(u64, Level, String),
    /// Ticks `from..=to` have ended, with nothing else logged between them.
    Ticks {
        /// The first tick that ended.
        from: u64,
        /// The last tick that ended.
        to: u64,
    },
    /// The profile's `periodic`: movable obstacles' poses, if the world has a scene.
    Periodic {
        /// Its log time, ns.
        ns: u64,
        /// The movable obstacles' poses in the world frame, if the world has a scene.
        obstacles: Option<Vec<Pose>>,
        /// Whether this is the call at the end of the run.
        last: bool,
        /// Whether the obstacle map grew since the last one.
        map_grew: bool,
    },
    /// The obstacle map, grown: [`topic::MAP`].
    Map(u64, Box<MapGrid>),
    /// Close the chunk and write it.
    Flush,
}

type Written<P> = Result<(Sink, P), RecordError>;

/// The simulation's end of the writer thread.
pub struct Pipe<P: Profile> {
    batch: Vec<Entry>,
    to_writer: Option<SyncSender<Vec<Entry>>>,
    /// Batches written, emptied, to fill again.
    written: Receiver<Vec<Entry>>,
    writer: Option<JoinHandle<Written<P>>>,
}

impl<P: Profile> Pipe<P> {
    /// Moves `sink` (its channels declared) and `profile` to a writer thread. `dt_ns`: the
    /// tick, to time the profile's ticks.
    pub fn start(sink: Sink, profile: P, dt_ns: u64) -> Result<Self, RecordError> {
        let (to_writer, batches) = sync_channel(BATCHES_QUEUED);
        let (give_back, written) = channel();
        let writer = std::thread::Builder::new()
            .name("tracksim-log-writer".into())
            .spawn(move || write_batches(sink, profile, dt_ns, batches, give_back))?;
        Ok(Self {
            batch: Vec::new(),
            to_writer: Some(to_writer),
            written,
            writer: Some(writer),
        })
    }

    /// Adds `entry` to the batch being filled.
    pub fn push(&mut self, entry: Entry) {
        self.batch.push(entry);
    }

    /// Tick `now` has ended: merged with the ticks just before it.
    pub fn tick(&mut self, now: u64) {
        if let Some(Entry::Ticks { to, .. }) = self.batch.last_mut() {
            if *to + 1 == now {
                *to = now;
                return;
            }
        }
        self.batch.push(Entry::Ticks { from: now, to: now });
    }

    /// Hands the batch so far to the writer. A writer that has failed has hung up; its
    /// error is returned then, once.
    pub fn hand_over(&mut self) -> Result<(), RecordError> {
        let Some(to_writer) = &self.to_writer else {
            return Err(closed());
        };
        // A written batch comes back whole and is emptied here, so that what the
        // simulation allocated is freed by it: freed on the writer's thread, it would
        // contend for the allocator's lock with every allocation of the simulation's.
        let mut next = self.written.try_recv().unwrap_or_default();
        next.clear();
        let batch = std::mem::replace(&mut self.batch, next);
        if to_writer.send(batch).is_err() {
            // The writer stopped at an error: joined, it returns that error.
            self.join()?;
            return Err(closed());
        }
        Ok(())
    }

    /// Hands over what is left and waits for the writer to write all of it; the sink and
    /// the profile come back.
    pub fn finish(mut self) -> Written<P> {
        self.hand_over()?;
        self.join()
    }

    fn join(&mut self) -> Written<P> {
        self.to_writer = None;
        let writer = self.writer.take().ok_or_else(closed)?;
        writer.join().unwrap_or_else(|_| {
            Err(std::io::Error::other("the log's writer thread panicked").into())
        })
    }
}

fn closed() -> RecordError {
    std::io::Error::other("the log was closed after an error").into()
}

/// The writer thread: each batch's entries in order; the batch then goes back to be
/// emptied. Returns at the first error, which hangs up the channel; the pipe then joins it.
fn write_batches<P: Profile>(
    mut sink: Sink,
    mut profile: P,
    dt_ns: u64,
    batches: Receiver<Vec<Entry>>,
    give_back: Sender<Vec<Entry>>,
) -> Written<P> {
    let mut json = Vec::with_capacity(4096);
    for batch in batches {
        for entry in &batch {
            write(&mut sink, &mut profile, &mut json, dt_ns, entry)?;
        }
        // The recorder may have finished and gone: then the batch is not needed.
        let _ = give_back.send(batch);
    }
    Ok((sink, profile))
}

fn write<P: Profile>(
    sink: &mut Sink,
    profile: &mut P,
    json: &mut Vec<u8>,
    dt_ns: u64,
    entry: &Entry,
) -> Result<(), RecordError> {
    match *entry {
        Entry::Control(ns, ref sample) => {
            telemetry(sink, profile, json, topic::CONTROL, ns, sample)
        }
        Entry::Wheels(ns, ref wheels) => telemetry(sink, profile, json, topic::WHEELS, ns, wheels),
        Entry::Summary(ns, ref summary) => {
            telemetry(sink, profile, json, topic::SUMMARY, ns, summary)
        }
        Entry::Json(ns, ref topic, ref text) => profile.telemetry(sink, topic, ns, text),
        Entry::Sample(ns, ref sample) => profile.sample(sink, ns, sample),
        Entry::Scan(ns, ref scan) => profile.scan(sink, ns, scan),
        Entry::Event(ns, level, ref text) => profile.event(sink, ns, level, text.clone()),
        Entry::Ticks { from, to } => {
            for now in from..=to {
                profile.tick(sink, now, now * dt_ns)?;
            }
            Ok(())
        }
        Entry::Periodic {
            ns,
            ref obstacles,
            last,
            map_grew,
        } => profile.periodic(sink, ns, obstacles.as_deref(), last, map_grew),
        Entry::Map(ns, ref grid) => profile.map(sink, ns, grid),
        Entry::Flush => sink.flush(),
    }
}

/// tracksim's JSON telemetry: `message` as JSON, in the profile's wrapping.
fn telemetry<P: Profile>(
    sink: &mut Sink,
    profile: &mut P,
    json: &mut Vec<u8>,
    topic: &str,
    ns: u64,
    message: &impl serde::Serialize,
) -> Result<(), RecordError> {
    json.clear();
    serde_json::to_writer(&mut *json, message).expect("telemetry serialises");
    let text = std::str::from_utf8(json).expect("serde_json writes UTF-8");
    profile.telemetry(sink, topic, ns, text)
}
