//! The open log: an MCAP writer, its channels by topic, and the messages written to each.
//!
//! A profile declares its channels here and writes encoded messages by topic; the sink
//! numbers them, counts them, and hands them to the MCAP writer.
//!
//! Once the channels are declared the MCAP writer moves to a thread of its own, and the
//! simulation only encodes: MCAP's framing, CRCs, zstd and the file's writes happen beside
//! it, as rosbag2's recorder does with its cache consumer thread
//! (`rosbag2_cpp/cache/cache_consumer.cpp`). The messages go over in batches, one per
//! simulated second (the recorder's flush, which also closes the chunk) or per
//! [`BATCH_BYTES`], through a channel of [`BATCHES_IN_FLIGHT`], so the writer is never more
//! than that far behind and memory stays bounded. The writer performs exactly the calls
//! the simulation would have made, in the same order, so the bytes are the same as a
//! writer on the simulation's own thread would give.

use super::writer::RecordError;
use mcap::records::{MessageHeader, Metadata};
use std::collections::BTreeMap;
use std::io::{Seek, Write};
use std::ops::Range;
use std::sync::mpsc::{channel, sync_channel, Receiver, Sender, SyncSender};
use std::thread::JoinHandle;

/// What a log can be written to: a file, or memory; moved to the writer thread.
pub trait LogWrite: Write + Seek + Send + 'static {}
impl<W: Write + Seek + Send + 'static> LogWrite for W {}

/// A batch is handed over once it holds this many bytes, even within a second, so a
/// world with huge messages (a 4-million-cell map) does not hold seconds of them.
pub const BATCH_BYTES: usize = 1 << 20;

/// Batches handed over and not yet written before the simulation waits for the writer.
pub const BATCHES_IN_FLIGHT: usize = 2;

/// A schema as MCAP stores it: its name, its encoding (`protobuf`, `jsonschema`,
/// `ros2msg`) and its text or bytes.
pub struct SchemaSpec<'a> {
    pub name: &'a str,
    pub encoding: &'a str,
    pub data: &'a [u8],
}

/// One record for the writer: a message (its bytes a range of the batch's data), or a
/// metadata record.
enum Record {
    Message(MessageHeader, Range<usize>),
    Metadata(Metadata),
}

/// Records in the order they were written; `flush` closes the chunk after them.
#[derive(Default)]
struct Batch {
    data: Vec<u8>,
    records: Vec<Record>,
    flush: bool,
}

impl Batch {
    fn is_empty(&self) -> bool {
        self.records.is_empty() && !self.flush
    }

    /// Emptied for reuse, its buffers kept: a second's batch is the size of the last.
    fn cleared(mut self) -> Self {
        self.data.clear();
        self.records.clear();
        self.flush = false;
        self
    }
}

/// Where the MCAP writer is.
enum Stage<W: LogWrite> {
    /// Channels being declared: the writer is here, on the caller's thread.
    Declaring(Box<mcap::Writer<W>>),
    /// Records flowing to the writer's own thread.
    Writing {
        to_writer: SyncSender<Batch>,
        /// Batches written, emptied, to fill again.
        written: Receiver<Batch>,
        writer: JoinHandle<Result<mcap::Writer<W>, RecordError>>,
    },
    /// Finished, or failed.
    Closed,
}

pub struct Sink<W: LogWrite> {
    stage: Stage<W>,
    ids: BTreeMap<&'static str, u16>,
    sequence: u32,
    /// Messages written per topic.
    pub counts: BTreeMap<&'static str, u64>,
    batch: Batch,
    /// Reused for every message's encoding.
    buffer: Vec<u8>,
}

impl<W: LogWrite> Sink<W> {
    pub fn new(writer: mcap::Writer<W>) -> Self {
        Self {
            stage: Stage::Declaring(Box::new(writer)),
            ids: BTreeMap::new(),
            sequence: 0,
            counts: BTreeMap::new(),
            batch: Batch::default(),
            buffer: Vec::with_capacity(4096),
        }
    }

    /// Declares `topic` with its schema, message encoding and channel metadata. Every
    /// channel is declared before the first message or metadata record.
    pub fn add_channel(
        &mut self,
        topic: &'static str,
        schema: SchemaSpec<'_>,
        message_encoding: &str,
        metadata: &BTreeMap<String, String>,
    ) -> Result<(), RecordError> {
        let Stage::Declaring(w) = &mut self.stage else {
            panic!("channel {topic} declared after the first record");
        };
        let sid = w.add_schema(schema.name, schema.encoding, schema.data)?;
        let id = w.add_channel(sid, topic, message_encoding, metadata)?;
        self.ids.insert(topic, id);
        self.counts.insert(topic, 0);
        Ok(())
    }

    /// Declares a JSON channel whose schema is `schema` (a JSON Schema).
    pub fn add_json_channel(
        &mut self,
        topic: &'static str,
        title: &str,
        schema: &serde_json::Value,
    ) -> Result<(), RecordError> {
        let data = serde_json::to_vec(schema).expect("a schema serialises");
        let spec = SchemaSpec {
            name: title,
            encoding: "jsonschema",
            data: &data,
        };
        self.add_channel(topic, spec, "json", &BTreeMap::new())
    }

    /// Writes a metadata record.
    pub fn write_metadata(&mut self, metadata: Metadata) -> Result<(), RecordError> {
        self.batch.records.push(Record::Metadata(metadata));
        self.hand_over_if_full()
    }

    /// Writes one message of `topic` at simulated time `time_ns` (log and publish time).
    pub fn write_raw(
        &mut self,
        topic: &'static str,
        time_ns: u64,
        data: &[u8],
    ) -> Result<(), RecordError> {
        let channel_id = self.ids[topic];
        self.sequence += 1;
        let header = MessageHeader {
            channel_id,
            sequence: self.sequence,
            log_time: time_ns,
            publish_time: time_ns,
        };
        let start = self.batch.data.len();
        self.batch.data.extend_from_slice(data);
        let range = start..self.batch.data.len();
        self.batch.records.push(Record::Message(header, range));
        *self.counts.get_mut(topic).expect("declared topic") += 1;
        self.hand_over_if_full()
    }

    /// Encodes into the reused buffer with `encode`, then writes it.
    pub fn write_with(
        &mut self,
        topic: &'static str,
        time_ns: u64,
        encode: impl FnOnce(&mut Vec<u8>),
    ) -> Result<(), RecordError> {
        let mut buf = std::mem::take(&mut self.buffer);
        buf.clear();
        encode(&mut buf);
        let result = self.write_raw(topic, time_ns, &buf);
        self.buffer = buf;
        result
    }

    pub fn write_proto(
        &mut self,
        topic: &'static str,
        time_ns: u64,
        message: &impl foxglove::Encode,
    ) -> Result<(), RecordError> {
        self.write_with(topic, time_ns, |buf| {
            message.encode(buf).expect("a Vec grows as needed")
        })
    }

    /// Closes the open chunk and writes it, so a killed run keeps what came before: the
    /// batch so far goes to the writer, which writes it and then the chunk.
    pub fn flush(&mut self) -> Result<(), RecordError> {
        self.batch.flush = true;
        self.hand_over()
    }

    fn hand_over_if_full(&mut self) -> Result<(), RecordError> {
        if self.batch.data.len() >= BATCH_BYTES {
            self.hand_over()
        } else {
            Ok(())
        }
    }

    /// Sends the batch to the writer thread, starting it on the first batch. A writer
    /// that has failed has hung up; its error is returned then.
    fn hand_over(&mut self) -> Result<(), RecordError> {
        if self.batch.is_empty() {
            return Ok(());
        }
        if let Stage::Declaring(_) = self.stage {
            self.start_writer()?;
        }
        let Stage::Writing {
            to_writer, written, ..
        } = &self.stage
        else {
            return Err(closed());
        };
        let next = written.try_recv().unwrap_or_default();
        let batch = std::mem::replace(&mut self.batch, next);
        if to_writer.send(batch).is_err() {
            // The writer stopped at an error: joined, it returns that error.
            self.join()?;
            return Err(closed());
        }
        Ok(())
    }

    fn start_writer(&mut self) -> Result<(), RecordError> {
        let Stage::Declaring(writer) = std::mem::replace(&mut self.stage, Stage::Closed) else {
            return Ok(());
        };
        let (to_writer, batches) = sync_channel(BATCHES_IN_FLIGHT);
        let (give_back, written) = channel();
        let writer = std::thread::Builder::new()
            .name("tracksim-log-writer".into())
            .spawn(move || write_batches(*writer, batches, give_back))?;
        self.stage = Stage::Writing {
            to_writer,
            written,
            writer,
        };
        Ok(())
    }

    /// Waits for the writer thread to write all it was given and gives its MCAP writer
    /// back (or its error). `None` if there is no writer any more.
    fn join(&mut self) -> Result<Option<mcap::Writer<W>>, RecordError> {
        match std::mem::replace(&mut self.stage, Stage::Closed) {
            Stage::Declaring(w) => Ok(Some(*w)),
            Stage::Writing {
                to_writer, writer, ..
            } => {
                drop(to_writer);
                match writer.join() {
                    Ok(result) => result.map(Some),
                    Err(_) => Err(std::io::Error::other("the log's writer thread panicked").into()),
                }
            }
            Stage::Closed => Ok(None),
        }
    }

    /// Ends the file: the summary section and the footer. Returns the sink's writer.
    pub fn finish(mut self) -> Result<(W, BTreeMap<&'static str, u64>), RecordError> {
        self.hand_over()?;
        let mut writer = self.join()?.ok_or_else(closed)?;
        writer.finish()?;
        Ok((writer.into_inner(), self.counts))
    }
}

fn closed() -> RecordError {
    std::io::Error::other("the log was closed after an error").into()
}

/// The writer thread: each batch's records in order, then the chunk closed if asked; the
/// batch then goes back, emptied. Returns at the first error, which hangs up the channel;
/// the sink then joins it.
fn write_batches<W: LogWrite>(
    mut writer: mcap::Writer<W>,
    batches: Receiver<Batch>,
    give_back: Sender<Batch>,
) -> Result<mcap::Writer<W>, RecordError> {
    for batch in batches {
        for record in &batch.records {
            match record {
                Record::Message(header, range) => {
                    writer.write_to_known_channel(header, &batch.data[range.clone()])?
                }
                Record::Metadata(metadata) => writer.write_metadata(metadata)?,
            }
        }
        if batch.flush {
            writer.flush()?;
        }
        // The sink may have finished and gone: then the batch is not needed.
        let _ = give_back.send(batch.cleared());
    }
    Ok(writer)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Cursor;

    fn options() -> mcap::WriteOptions {
        mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .compression_threads(0)
            .compression_level(1)
    }

    /// Messages of every size, a metadata record among them, chunks closed now and then:
    /// one of them larger than a batch.
    fn messages() -> Vec<(u64, Vec<u8>)> {
        (0..400u64)
            .map(|i| {
                let len = if i == 123 {
                    3 * BATCH_BYTES
                } else {
                    (i * 37 % 900) as usize
                };
                (
                    i * 1_000_000,
                    (0..len).map(|k| (k as u64 * 31 + i) as u8).collect(),
                )
            })
            .collect()
    }

    fn schema() -> SchemaSpec<'static> {
        SchemaSpec {
            name: "bytes",
            encoding: "jsonschema",
            data: b"{}",
        }
    }

    fn metadata() -> Metadata {
        Metadata {
            name: "m".into(),
            metadata: [("k".to_string(), "v".to_string())].into(),
        }
    }

    /// The writer thread makes the calls a writer on this thread would, in the same order:
    /// the bytes are the same.
    #[test]
    fn the_writer_thread_writes_the_bytes_a_direct_writer_does() {
        let mut direct = options().create(Cursor::new(Vec::new())).unwrap();
        let sid = direct.add_schema("bytes", "jsonschema", b"{}").unwrap();
        let id = direct
            .add_channel(sid, "/a", "json", &BTreeMap::new())
            .unwrap();
        direct.write_metadata(&metadata()).unwrap();
        for (k, (ns, data)) in messages().iter().enumerate() {
            let header = MessageHeader {
                channel_id: id,
                sequence: k as u32 + 1,
                log_time: *ns,
                publish_time: *ns,
            };
            direct.write_to_known_channel(&header, data).unwrap();
            if k % 50 == 49 {
                direct.flush().unwrap();
            }
        }
        direct.finish().unwrap();
        let direct = direct.into_inner().into_inner();

        let mut sink = Sink::new(options().create(Cursor::new(Vec::new())).unwrap());
        sink.add_channel("/a", schema(), "json", &BTreeMap::new())
            .unwrap();
        sink.write_metadata(metadata()).unwrap();
        for (k, (ns, data)) in messages().iter().enumerate() {
            sink.write_raw("/a", *ns, data).unwrap();
            if k % 50 == 49 {
                sink.flush().unwrap();
            }
        }
        let (threaded, counts) = sink.finish().unwrap();
        assert_eq!(counts["/a"], 400);
        assert!(threaded.get_ref() == &direct, "the bytes differ");
    }

    /// Fails every write once `left` bytes have gone; tells its position, seeks nowhere.
    struct FailsAfter {
        left: usize,
        at: u64,
    }

    impl Write for FailsAfter {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            if buf.len() > self.left {
                return Err(std::io::Error::other("disk full"));
            }
            self.left -= buf.len();
            self.at += buf.len() as u64;
            Ok(buf.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    impl Seek for FailsAfter {
        fn seek(&mut self, to: std::io::SeekFrom) -> std::io::Result<u64> {
            match to {
                std::io::SeekFrom::Current(0) => Ok(self.at),
                _ => Err(std::io::Error::other("no seeking")),
            }
        }
    }

    /// An error on the writer thread reaches the simulation at its next hand-over, and
    /// again at the finish: it is never lost.
    #[test]
    fn an_error_on_the_writer_thread_comes_back() {
        let writer = options()
            .disable_seeking(true)
            .create(FailsAfter {
                left: 20_000,
                at: 0,
            })
            .unwrap();
        let mut sink = Sink::new(writer);
        sink.add_channel("/a", schema(), "json", &BTreeMap::new())
            .unwrap();
        let mut first_error = None;
        for (k, (ns, data)) in messages().iter().enumerate().take(300) {
            let wrote = sink.write_raw("/a", *ns, data).and_then(|()| {
                if k % 10 == 9 {
                    sink.flush()
                } else {
                    Ok(())
                }
            });
            if let Err(e) = wrote {
                first_error = Some(format!("{e:?}"));
                break;
            }
        }
        let first = first_error.expect("a failing disk is seen before the finish");
        assert!(first.contains("disk full"), "{first}");
        assert!(sink.finish().is_err(), "the finish fails too");
    }
}
