//! Reading a log safely: CRCs checked, record lengths capped, and damage reported with
//! everything readable before it kept.
//!
//! A chunk's messages are handed out only after the chunk's CRC has been checked, so a
//! corrupt chunk contributes nothing, and no length field can make the reader allocate
//! more than [`RECORD_LENGTH_LIMIT`].

use mcap::records::Record;
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};
use std::collections::BTreeMap;
use std::io::Read;
use std::path::Path;

/// No record (or chunk, compressed or not) may be longer than this: 256 MiB.
pub const RECORD_LENGTH_LIMIT: usize = 256 * 1024 * 1024;

#[derive(Debug, Clone, PartialEq)]
pub struct LoggedSchema {
    pub name: String,
    pub encoding: String,
    pub data: Vec<u8>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct LoggedChannel {
    pub topic: String,
    pub schema_id: u16,
    pub message_encoding: String,
    pub metadata: BTreeMap<String, String>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct LoggedMessage {
    pub channel_id: u16,
    pub sequence: u32,
    pub log_time: u64,
    pub publish_time: u64,
    pub data: Vec<u8>,
}

/// How a log ends, if not cleanly.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Damage {
    /// The file stops mid-record: a run killed part-way, or a partial copy.
    Truncated { at_byte: u64 },
    /// A CRC mismatch or a malformed record.
    Corrupt { at_byte: u64, reason: String },
}

impl std::fmt::Display for Damage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Damage::Truncated { at_byte } => write!(f, "truncated at byte {at_byte}"),
            Damage::Corrupt { at_byte, reason } => {
                write!(f, "corrupt near byte {at_byte}: {reason}")
            }
        }
    }
}

/// Everything readable in a log, in file order.
#[derive(Debug, Clone, Default)]
pub struct LogContents {
    pub schemas: BTreeMap<u16, LoggedSchema>,
    pub channels: BTreeMap<u16, LoggedChannel>,
    pub messages: Vec<LoggedMessage>,
    pub metadata: Vec<(String, BTreeMap<String, String>)>,
    pub damage: Option<Damage>,
    pub file_bytes: u64,
    /// The header's profile: "" for a Foxglove-profile log, "ros2".
    pub profile: String,
}

impl LogContents {
    pub fn topic(&self, channel_id: u16) -> Option<&str> {
        self.channels.get(&channel_id).map(|c| c.topic.as_str())
    }

    /// Messages on `topic`, in order.
    pub fn on<'a>(&'a self, topic: &'a str) -> impl Iterator<Item = &'a LoggedMessage> + 'a {
        self.messages
            .iter()
            .filter(move |m| self.topic(m.channel_id) == Some(topic))
    }

    pub fn metadata(&self, name: &str) -> Option<&BTreeMap<String, String>> {
        self.metadata
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, m)| m)
    }

    /// The JSON text of a telemetry message (`/control`, `/wheels`, `/run/summary`): its
    /// payload, or, in a `cdr` channel (the ros2 profile), the std_msgs/msg/String it is
    /// wrapped in, unwrapped. `None` if that wrapping is malformed.
    pub fn json_of<'a>(&self, m: &'a LoggedMessage) -> Option<std::borrow::Cow<'a, [u8]>> {
        use crate::record::ros2::{cdr, msg::TextOwned};
        let cdr = self
            .channels
            .get(&m.channel_id)
            .is_some_and(|c| c.message_encoding == "cdr");
        if !cdr {
            return Some(std::borrow::Cow::Borrowed(&m.data));
        }
        let text: TextOwned = cdr::decode(&m.data)?;
        Some(std::borrow::Cow::Owned(text.data.into_bytes()))
    }

    /// Message counts per topic.
    pub fn counts(&self) -> BTreeMap<String, u64> {
        let mut counts: BTreeMap<String, u64> = self
            .channels
            .values()
            .map(|c| (c.topic.clone(), 0))
            .collect();
        for m in &self.messages {
            if let Some(t) = self.topic(m.channel_id) {
                *counts.entry(t.to_string()).or_default() += 1;
            }
        }
        counts
    }
}

/// Reads `path` to its end or its first damage. Only failing to open or read the file is an
/// error; damage inside it is reported in [`LogContents::damage`].
pub fn read_log(path: &Path) -> std::io::Result<LogContents> {
    let file = std::fs::File::open(path)?;
    let file_bytes = file.metadata()?.len();
    let mut contents = read_from(file, file_bytes)?;
    if contents.damage.is_some() && !ends_with_magic(path)? {
        // An unfinished file (a run killed part-way, a partial copy): whatever failed to
        // parse at its end is the cut, not corruption.
        contents.damage = Some(Damage::Truncated {
            at_byte: file_bytes,
        });
    }
    Ok(contents)
}

/// The profile in the header of the MCAP file at `path` ("" or "ros2"), or `None` if it
/// does not start as an MCAP file does: the magic, then the header record (opcode 1, a
/// u64 length, the profile as a u32-length string).
pub fn header_profile(path: &Path) -> Option<String> {
    let mut head = [0u8; 8 + 1 + 8 + 4];
    let mut f = std::fs::File::open(path).ok()?;
    f.read_exact(&mut head).ok()?;
    if head[..8] != MAGIC || head[8] != 0x01 {
        return None;
    }
    let len = u32::from_le_bytes(head[17..21].try_into().ok()?) as usize;
    let mut profile = vec![0u8; len.min(64)];
    f.read_exact(&mut profile).ok()?;
    String::from_utf8(profile).ok()
}

/// Whether the file ends with the MCAP magic, as every finished log does.
fn ends_with_magic(path: &Path) -> std::io::Result<bool> {
    use std::io::{Seek, SeekFrom};
    let mut f = std::fs::File::open(path)?;
    let len = f.metadata()?.len();
    if len < MAGIC.len() as u64 {
        return Ok(false);
    }
    f.seek(SeekFrom::End(-(MAGIC.len() as i64)))?;
    let mut tail = [0u8; 8];
    f.read_exact(&mut tail)?;
    Ok(tail == MAGIC)
}

const MAGIC: [u8; 8] = *b"\x89MCAP0\r\n";

/// Reads a log of `file_bytes` bytes from `file`, as [`read_log`].
pub fn read_from(mut file: impl Read, file_bytes: u64) -> std::io::Result<LogContents> {
    let options = LinearReaderOptions::default()
        .with_prevalidate_chunk_crcs(true)
        .with_validate_data_section_crc(true)
        .with_validate_summary_section_crc(true)
        .with_record_length_limit(RECORD_LENGTH_LIMIT);
    let mut reader = LinearReader::new_with_options(options);
    let mut out = LogContents {
        file_bytes,
        ..LogContents::default()
    };
    let mut consumed: u64 = 0;
    while let Some(event) = reader.next_event() {
        match event {
            Ok(LinearReadEvent::ReadRequest(need)) => {
                // Never ask for more than is left in the file (and never past the cap).
                let want = need
                    .min(RECORD_LENGTH_LIMIT)
                    .min((file_bytes - consumed) as usize)
                    .max(1);
                let buf = reader.insert(want);
                let n = file.read(buf)?;
                consumed += n as u64;
                reader.notify_read(n);
            }
            Ok(LinearReadEvent::Record { opcode, data }) => {
                match mcap::parse_record(opcode, data) {
                    Ok(record) => keep(&mut out, record),
                    Err(e) => {
                        out.damage = Some(Damage::Corrupt {
                            at_byte: consumed,
                            reason: e.to_string(),
                        });
                        break;
                    }
                }
            }
            Err(mcap::McapError::UnexpectedEof) => {
                out.damage = Some(Damage::Truncated {
                    at_byte: file_bytes,
                });
                break;
            }
            Err(e) => {
                out.damage = Some(Damage::Corrupt {
                    at_byte: consumed,
                    reason: e.to_string(),
                });
                break;
            }
        }
    }
    Ok(out)
}

fn keep(out: &mut LogContents, record: Record<'_>) {
    match record {
        Record::Schema { header, data } => {
            out.schemas.insert(
                header.id,
                LoggedSchema {
                    name: header.name,
                    encoding: header.encoding,
                    data: data.into_owned(),
                },
            );
        }
        Record::Channel(c) => {
            out.channels.insert(
                c.id,
                LoggedChannel {
                    topic: c.topic,
                    schema_id: c.schema_id,
                    message_encoding: c.message_encoding,
                    metadata: c.metadata,
                },
            );
        }
        Record::Message { header, data } => out.messages.push(LoggedMessage {
            channel_id: header.channel_id,
            sequence: header.sequence,
            log_time: header.log_time,
            publish_time: header.publish_time,
            data: data.into_owned(),
        }),
        Record::Metadata(m) => out.metadata.push((m.name, m.metadata)),
        Record::Header(h) => out.profile = h.profile,
        _ => {}
    }
}

/// Writes what `contents` holds into a new, valid MCAP file at `out`.
pub fn recover(contents: &LogContents, out: &Path) -> Result<(), mcap::McapError> {
    let file = std::io::BufWriter::new(std::fs::File::create(out)?);
    let mut w = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .library(format!(
            "tracksim {} (recovered)",
            env!("CARGO_PKG_VERSION")
        ))
        .profile(&contents.profile)
        .create(file)?;
    let mut schema_ids = BTreeMap::new();
    for (id, s) in &contents.schemas {
        schema_ids.insert(*id, w.add_schema(&s.name, &s.encoding, &s.data)?);
    }
    let mut channel_ids = BTreeMap::new();
    for (id, c) in &contents.channels {
        let schema = schema_ids.get(&c.schema_id).copied().unwrap_or(0);
        channel_ids.insert(
            *id,
            w.add_channel(schema, &c.topic, &c.message_encoding, &c.metadata)?,
        );
    }
    for (name, metadata) in &contents.metadata {
        w.write_metadata(&mcap::records::Metadata {
            name: name.clone(),
            metadata: metadata.clone(),
        })?;
    }
    for m in &contents.messages {
        if let Some(&channel_id) = channel_ids.get(&m.channel_id) {
            let header = mcap::records::MessageHeader {
                channel_id,
                sequence: m.sequence,
                log_time: m.log_time,
                publish_time: m.publish_time,
            };
            w.write_to_known_channel(&header, &m.data)?;
        }
    }
    w.finish()?;
    Ok(())
}
