//! The open log: an MCAP writer, its channels by topic, and the messages written to each.
//!
//! A profile declares its channels here and writes encoded messages by topic; the sink
//! numbers them, counts them, and reuses one buffer for every encoding. During a run it
//! lives on the writer thread ([`super::pipe`]).
//!
//! The sink holds what it writes to boxed, so it has no type parameter, and neither do
//! the profiles' methods that take it; the writer comes back as itself when the log is
//! finished ([`Sink::finish`]). Only MCAP's chunk writes go through the box, a few a
//! second.

use super::error::RecordError;
use super::topic::Name;
use mcap::records::{MessageHeader, Metadata};
use std::any::Any;
use std::collections::BTreeMap;
use std::io::{Seek, Write};

/// The name of the run's metadata record, and of the attachment that repeats it.
pub const RUN_METADATA: &str = "tracksim";

/// What a log can be written to: a file, or memory; it moves to the writer thread, and
/// is handed back as its own type at the end (`Any`).
pub trait LogWrite: Write + Seek + Send + Any {}
impl<W: Write + Seek + Send + 'static> LogWrite for W {}

/// A schema as MCAP stores it: its name, its encoding (`protobuf`, `jsonschema`,
/// `ros2msg`) and its text or bytes.
pub struct SchemaSpec<'a> {
    /// The schema's name (`tracksim.Control`, `nav_msgs/msg/Odometry`).
    pub name: &'a str,
    /// Its encoding: `protobuf`, `jsonschema` or `ros2msg`.
    pub encoding: &'a str,
    /// Its text (JSON Schema, `.msg` definitions) or bytes (a protobuf descriptor set).
    pub data: &'a [u8],
}

/// The open log: the MCAP writer, a channel id per topic, the message sequence and the
/// messages written per topic.
pub struct Sink {
    writer: Option<mcap::Writer<Box<dyn LogWrite>>>,
    ids: BTreeMap<Name, u16>,
    sequence: u32,
    /// Messages written per topic.
    counts: BTreeMap<Name, u64>,
    /// The first and the last message's log time, ns.
    span: Option<(u64, u64)>,
    /// The live view's copy of the channels, which is given every message too.
    live: Option<super::live::Mirror>,
    buffer: Vec<u8>,
}

impl Sink {
    /// A log on `out` with tracksim's options and the header's `profile` ("" or "ros2").
    pub fn open<W: LogWrite>(out: W, profile: &str) -> Result<Self, RecordError> {
        let options = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .chunk_size(Some(4 * 1024 * 1024))
            // One thread: a run is one core's work, and the bytes must not depend on the
            // machine. Level 1: the logs are small anyway, and time matters more.
            .compression_threads(0)
            .compression_level(1)
            .library(format!("tracksim {}", env!("CARGO_PKG_VERSION")))
            .profile(profile);
        let out: Box<dyn LogWrite> = Box::new(out);
        Ok(Self {
            writer: Some(options.create(out)?),
            ids: BTreeMap::new(),
            sequence: 0,
            counts: BTreeMap::new(),
            span: None,
            live: None,
            buffer: Vec::with_capacity(4096),
        })
    }

    /// Publishes every channel declared from now on, and every message, on a live view.
    pub fn mirror_to(&mut self, live: super::live::Mirror) {
        self.live = Some(live);
    }

    fn mcap(&mut self) -> &mut mcap::Writer<Box<dyn LogWrite>> {
        self.writer
            .as_mut()
            .expect("a sink is written before it is finished")
    }

    /// Writes a metadata record.
    pub fn write_metadata(&mut self, metadata: Metadata) -> Result<(), RecordError> {
        Ok(self.mcap().write_metadata(&metadata)?)
    }

    /// Writes an attachment (at simulated time 0, so the bytes depend on nothing else).
    pub fn attach(&mut self, name: &str, media_type: &str, data: &[u8]) -> Result<(), RecordError> {
        let attachment = mcap::Attachment {
            log_time: 0,
            create_time: 0,
            name: name.into(),
            media_type: media_type.into(),
            data: std::borrow::Cow::Borrowed(data),
        };
        Ok(self.mcap().attach(&attachment)?)
    }

    /// The run's metadata again, as the `tracksim` attachment (JSON of the same pairs):
    /// written at the end of the log, far from the metadata record at its start, and
    /// guarded by its own CRC, so that one flipped byte cannot take both
    /// (`LogContents::run_metadata` in `record::read`).
    pub fn attach_run_metadata(
        &mut self,
        pairs: &BTreeMap<String, String>,
    ) -> Result<(), RecordError> {
        let json = serde_json::to_vec(pairs).expect("string pairs serialise");
        self.attach(RUN_METADATA, "application/json", &json)
    }

    /// Declares `topic` with its schema, message encoding and channel metadata.
    pub fn add_channel(
        &mut self,
        topic: Name,
        schema: SchemaSpec<'_>,
        message_encoding: &str,
        metadata: &BTreeMap<String, String>,
    ) -> Result<(), RecordError> {
        let w = self.mcap();
        let sid = w.add_schema(schema.name, schema.encoding, schema.data)?;
        let id = w.add_channel(sid, &topic, message_encoding, metadata)?;
        if let Some(live) = &mut self.live {
            let spec = (schema.name, schema.encoding, schema.data);
            live.add(id, &topic, spec, message_encoding, metadata)?;
        }
        self.ids.insert(topic.clone(), id);
        self.counts.insert(topic, 0);
        Ok(())
    }

    /// Declares a JSON channel whose schema is `schema` (a JSON Schema).
    pub fn add_json_channel(
        &mut self,
        topic: Name,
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

    /// Writes one message of `topic` at simulated time `time_ns` (log and publish time).
    pub fn write_raw(&mut self, topic: &str, time_ns: u64, data: &[u8]) -> Result<(), RecordError> {
        let channel_id = *self
            .ids
            .get(topic)
            .ok_or_else(|| RecordError::Undeclared(topic.to_string()))?;
        self.sequence += 1;
        let header = MessageHeader {
            channel_id,
            sequence: self.sequence,
            log_time: time_ns,
            publish_time: time_ns,
        };
        if let Some(w) = self.writer.as_mut() {
            w.write_to_known_channel(&header, data)?;
        }
        // Published once it is in the log: the live view never changes what is written.
        if let Some(live) = &self.live {
            live.publish(channel_id, time_ns, data);
        }
        if let Some(count) = self.counts.get_mut(topic) {
            *count += 1;
        }
        self.span = Some(match self.span {
            None => (time_ns, time_ns),
            Some((first, last)) => (first.min(time_ns), last.max(time_ns)),
        });
        Ok(())
    }

    /// Encodes into the reused buffer with `encode`, then writes it.
    pub fn write_with(
        &mut self,
        topic: &str,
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

    /// Writes a Foxglove protobuf `message` on `topic` at simulated time `time_ns`.
    pub fn write_proto(
        &mut self,
        topic: &str,
        time_ns: u64,
        message: &impl foxglove::Encode,
    ) -> Result<(), RecordError> {
        self.write_with(topic, time_ns, |buf| {
            message.encode(buf).expect("a Vec grows as needed")
        })
    }

    /// Messages written so far, per topic.
    pub fn counts(&self) -> &BTreeMap<Name, u64> {
        &self.counts
    }

    /// The first and the last log time of the messages written so far, ns.
    pub fn span(&self) -> Option<(u64, u64)> {
        self.span
    }

    /// Closes the open chunk and writes it, so a killed run keeps what came before.
    pub fn flush(&mut self) -> Result<(), RecordError> {
        if let Some(w) = self.writer.as_mut() {
            w.flush()?;
        }
        Ok(())
    }

    /// Ends the file: the summary section and the footer. Returns the writer the sink was
    /// opened on, `W`, and the messages written per topic.
    pub fn finish<W: LogWrite>(mut self) -> Result<(W, BTreeMap<String, u64>), RecordError> {
        let mut writer = self.writer.take().expect("finished once");
        writer.finish()?;
        let out: Box<dyn Any> = writer.into_inner();
        let out = out
            .downcast::<W>()
            .expect("a sink is finished as the writer it was opened on");
        let counts = self.counts.into_iter();
        Ok((*out, counts.map(|(t, n)| (t.into_owned(), n)).collect()))
    }
}
