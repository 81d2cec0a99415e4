//! Reading a log safely: CRCs checked, record lengths capped, damage named, and every
//! intact chunk kept.
//!
//! The file is walked record by record at the top level. A chunk's messages are kept only
//! once its CRC has been checked, so a corrupt chunk contributes nothing, and the walk
//! goes on after it: the chunk's length still frames it. A record whose length cannot be
//! right (it runs past the end of a finished file) is corrupt framing; the walk then
//! resynchronises on the next chunk whose CRC holds, as `mcap recover` does. No length
//! field can make the reader allocate more than [`RECORD_LENGTH_LIMIT`].
//!
//! What is wrong is classified ([`Damage`]), and all of it is reported: not an MCAP file
//! at all; truncated (a run killed part-way, a partial copy); corrupt at a byte; data
//! after the end (two logs concatenated, say).

use mcap::records::Record;
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};
use std::collections::BTreeMap;
use std::io::Read;
use std::path::Path;

/// No record (or chunk, compressed or not) may be longer than this: 256 MiB.
pub const RECORD_LENGTH_LIMIT: usize = 256 * 1024 * 1024;

/// A schema record of a log, as read.
#[derive(Debug, Clone, PartialEq)]
pub struct LoggedSchema {
    /// The schema's name (`tracksim.Control`, `foxglove.LaserScan`, `nav_msgs/msg/Odometry`).
    pub name: String,
    /// Its encoding: `protobuf`, `jsonschema` or `ros2msg`.
    pub encoding: String,
    /// Its text or bytes.
    pub data: Vec<u8>,
}

/// A channel record of a log, as read.
#[derive(Debug, Clone, PartialEq)]
pub struct LoggedChannel {
    /// The channel's topic (`/control`).
    pub topic: String,
    /// The id of its schema record (0 for none).
    pub schema_id: u16,
    /// Its messages' encoding: `protobuf`, `json` or `cdr`.
    pub message_encoding: String,
    /// The channel's metadata (a ROS 2 channel's QoS profiles, its JSON Schema).
    pub metadata: BTreeMap<String, String>,
}

/// A message record of a log, as read.
#[derive(Debug, Clone, PartialEq)]
pub struct LoggedMessage {
    /// The id of its channel record.
    pub channel_id: u16,
    /// Its number in the log, counted across all channels from 1.
    pub sequence: u32,
    /// When it was logged: simulated nanoseconds since the run's start.
    pub log_time: u64,
    /// When it was published: the same simulated time as `log_time`.
    pub publish_time: u64,
    /// Its payload, encoded as its channel says.
    pub data: Vec<u8>,
}

/// What is wrong with a log. A log can have more than one.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Damage {
    /// It does not start with the MCAP magic: not an MCAP file at all.
    NotMcap,
    /// The file stops mid-record: a run killed part-way, or a partial copy.
    Truncated {
        /// Where the file stops (its length), or 0 if it is only part of the magic.
        at_byte: u64,
    },
    /// A CRC mismatch or a malformed record; what it held is lost, what follows is kept.
    Corrupt {
        /// Where the damaged record (or section, for a section CRC) starts.
        at_byte: u64,
        /// What is wrong with it.
        reason: String,
    },
    /// Bytes after the end of the log (its footer and closing magic).
    TrailingData {
        /// Where the trailing data starts (just after the closing magic).
        at_byte: u64,
        /// How many bytes trail.
        bytes: u64,
        /// They start as an MCAP file does: two logs concatenated.
        another_log: bool,
    },
}

impl std::fmt::Display for Damage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Damage::NotMcap => write!(f, "not an MCAP file (no MCAP magic at its start)"),
            Damage::Truncated { at_byte } => write!(f, "truncated at byte {at_byte}"),
            Damage::Corrupt { at_byte, reason } => {
                write!(f, "corrupt at byte {at_byte}: {reason}")
            }
            Damage::TrailingData {
                at_byte,
                bytes,
                another_log,
            } => {
                write!(
                    f,
                    "{bytes} bytes of trailing data after the end, at byte {at_byte}"
                )?;
                if *another_log {
                    write!(f, " (another MCAP file: two logs concatenated?)")?;
                }
                Ok(())
            }
        }
    }
}

/// Everything readable in a log, in file order.
#[derive(Debug, Clone, Default)]
pub struct LogContents {
    /// Schema records by id.
    pub schemas: BTreeMap<u16, LoggedSchema>,
    /// Channel records by id.
    pub channels: BTreeMap<u16, LoggedChannel>,
    /// Every intact message, in file order.
    pub messages: Vec<LoggedMessage>,
    /// Every metadata record, as (name, its key–value pairs), in file order.
    pub metadata: Vec<(String, BTreeMap<String, String>)>,
    /// Everything wrong with the file, in file order; empty for a clean log.
    pub damage: Vec<Damage>,
    /// The file's length, bytes.
    pub file_bytes: u64,
    /// The header's profile: "" for a Foxglove-profile log, "ros2".
    pub profile: String,
}

impl LogContents {
    /// Whether anything is wrong with the file.
    pub fn is_damaged(&self) -> bool {
        !self.damage.is_empty()
    }

    /// All the damage, in one line: "truncated at byte 9; corrupt at byte 3: …".
    pub fn damage_text(&self) -> Option<String> {
        self.is_damaged().then(|| {
            self.damage
                .iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join("; ")
        })
    }

    /// The topic of the channel `channel_id`, if the log declares it.
    pub fn topic(&self, channel_id: u16) -> Option<&str> {
        self.channels.get(&channel_id).map(|c| c.topic.as_str())
    }

    /// Messages on `topic`, in order.
    pub fn on<'a>(&'a self, topic: &'a str) -> impl Iterator<Item = &'a LoggedMessage> + 'a {
        self.messages
            .iter()
            .filter(move |m| self.topic(m.channel_id) == Some(topic))
    }

    /// The key–value pairs of the metadata record `name` (`world`), if the log has it.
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

/// Reads `path`: everything readable, and what is wrong with it. Only failing to open or
/// read the file is an error; damage inside it is reported in [`LogContents::damage`].
pub fn read_log(path: &Path) -> std::io::Result<LogContents> {
    let file = std::fs::File::open(path)?;
    let file_bytes = file.metadata()?.len();
    read_from(file, file_bytes)
}

const MAGIC: [u8; 8] = *b"\x89MCAP0\r\n";

/// The profile in the header of the MCAP file at `path` ("" or "ros2"), or `None` if it
/// does not start as an MCAP file does: the magic, then the header record (opcode 1, a
/// u64 length, the profile as a u32-length string).
pub fn header_profile(path: &Path) -> Option<String> {
    let mut head = [0u8; 8 + 1 + 8 + 4];
    let mut f = std::fs::File::open(path).ok()?;
    f.read_exact(&mut head).ok()?;
    if head[..8] != MAGIC || head[8] != mcap::records::op::HEADER {
        return None;
    }
    let len = u32::from_le_bytes(head[17..21].try_into().ok()?) as usize;
    let mut profile = vec![0u8; len.min(64)];
    f.read_exact(&mut profile).ok()?;
    String::from_utf8(profile).ok()
}

/// Opcode and length: every record starts with them.
const RECORD_PREFIX: usize = 1 + 8;

/// Reads a log of `file_bytes` bytes from `file`, as [`read_log`].
pub fn read_from(file: impl Read, file_bytes: u64) -> std::io::Result<LogContents> {
    let mut bytes = Vec::new();
    file.take(file_bytes).read_to_end(&mut bytes)?;
    Ok(scan(&bytes))
}

/// The walk over the top-level records of `bytes` (see the module doc).
fn scan(bytes: &[u8]) -> LogContents {
    let len = bytes.len();
    let mut out = LogContents {
        file_bytes: len as u64,
        ..LogContents::default()
    };
    if len < MAGIC.len() || bytes[..MAGIC.len()] != MAGIC {
        out.damage
            .push(if len < MAGIC.len() && MAGIC.starts_with(bytes) {
                Damage::Truncated { at_byte: 0 }
            } else {
                Damage::NotMcap
            });
        return out;
    }
    // A finished log ends with the magic; a file that does not was cut.
    let finished = len >= 2 * MAGIC.len() && bytes[len - MAGIC.len()..] == MAGIC;
    let mut pos = MAGIC.len();
    loop {
        if pos == len {
            out.damage.push(Damage::Truncated {
                at_byte: len as u64,
            });
            break;
        }
        let framed = (len - pos >= RECORD_PREFIX)
            .then(|| {
                let n = u64::from_le_bytes(bytes[pos + 1..pos + RECORD_PREFIX].try_into().ok()?);
                let n = usize::try_from(n)
                    .ok()
                    .filter(|&n| n <= RECORD_LENGTH_LIMIT)?;
                let end = (pos + RECORD_PREFIX).checked_add(n)?;
                (end <= len).then_some(end)
            })
            .flatten();
        let Some(end) = framed else {
            if !finished {
                // The last record was cut short by the end of the file.
                out.damage.push(Damage::Truncated {
                    at_byte: len as u64,
                });
                break;
            }
            out.damage.push(Damage::Corrupt {
                at_byte: pos as u64,
                reason: "a record's length runs past the end of the file".into(),
            });
            match resync(bytes, pos + 1) {
                Some(next) => {
                    pos = next;
                    continue;
                }
                None => break,
            }
        };
        let opcode = bytes[pos];
        if opcode == mcap::records::op::FOOTER {
            check_summary_section(bytes, pos, end, &mut out);
            let after = end;
            if bytes.len() < after + MAGIC.len() || bytes[after..after + MAGIC.len()] != MAGIC {
                out.damage.push(Damage::Truncated {
                    at_byte: len as u64,
                });
            } else if after + MAGIC.len() < len {
                let rest = &bytes[after + MAGIC.len()..];
                out.damage.push(Damage::TrailingData {
                    at_byte: (after + MAGIC.len()) as u64,
                    bytes: rest.len() as u64,
                    another_log: rest.starts_with(&MAGIC),
                });
            }
            break;
        }
        if opcode == mcap::records::op::DATA_END {
            check_data_section(bytes, pos, end, &mut out);
        }
        match decode(&bytes[pos..end]) {
            Ok(part) => merge(&mut out, part),
            Err(reason) => out.damage.push(Damage::Corrupt {
                at_byte: pos as u64,
                reason,
            }),
        }
        pos = end;
    }
    out
}

/// The data section's CRC (in DataEnd, over every byte before it), if the writer kept one.
fn check_data_section(bytes: &[u8], pos: usize, end: usize, out: &mut LogContents) {
    let Ok(mcap::records::Record::DataEnd(d)) = mcap::parse_record(
        mcap::records::op::DATA_END,
        &bytes[pos + RECORD_PREFIX..end],
    ) else {
        return;
    };
    // A corrupt chunk already said so; the whole section's CRC then adds nothing.
    let seen = out
        .damage
        .iter()
        .any(|d| matches!(d, Damage::Corrupt { .. }));
    if d.data_section_crc != 0 && !seen && crc32fast::hash(&bytes[..pos]) != d.data_section_crc {
        out.damage.push(Damage::Corrupt {
            at_byte: pos as u64,
            reason: "the data section's CRC does not match".into(),
        });
    }
}

/// The summary section's CRC (in the Footer: over the summary and the footer's fields
/// before the CRC), if the writer kept one.
fn check_summary_section(bytes: &[u8], pos: usize, end: usize, out: &mut LogContents) {
    let Ok(mcap::records::Record::Footer(f)) =
        mcap::parse_record(mcap::records::op::FOOTER, &bytes[pos + RECORD_PREFIX..end])
    else {
        out.damage.push(Damage::Corrupt {
            at_byte: pos as u64,
            reason: "a malformed footer".into(),
        });
        return;
    };
    let start = usize::try_from(f.summary_start).unwrap_or(usize::MAX);
    // The footer's fields: summary_start and summary_offset_start (8 bytes each), then
    // the CRC itself.
    let crc_end = pos + RECORD_PREFIX + 16;
    if f.summary_crc == 0 {
        return;
    }
    let intact = (start == 0 || start <= pos)
        && crc32fast::hash(&bytes[if start == 0 { pos } else { start }..crc_end]) == f.summary_crc;
    if !intact {
        out.damage.push(Damage::Corrupt {
            at_byte: if start == 0 || start > pos {
                pos
            } else {
                start
            } as u64,
            reason: "the summary section's CRC does not match".into(),
        });
    }
}

/// The next offset after `from` where a chunk starts whose CRC holds: where reading
/// resumes after corrupt framing. Other records are too short to be told from noise.
fn resync(bytes: &[u8], from: usize) -> Option<usize> {
    (from..bytes.len().saturating_sub(RECORD_PREFIX)).find(|&p| {
        if bytes[p] != mcap::records::op::CHUNK {
            return false;
        }
        let n = u64::from_le_bytes(
            bytes[p + 1..p + RECORD_PREFIX]
                .try_into()
                .unwrap_or_default(),
        );
        let fits = usize::try_from(n)
            .ok()
            .filter(|&n| n <= RECORD_LENGTH_LIMIT)
            .and_then(|n| (p + RECORD_PREFIX).checked_add(n))
            .is_some_and(|end| end <= bytes.len());
        fits && {
            let end = p + RECORD_PREFIX + n as usize;
            decode(&bytes[p..end]).is_ok()
        }
    })
}

/// One top-level record (a chunk: its records, once its CRC holds), read alone.
fn decode(record: &[u8]) -> Result<LogContents, String> {
    let options = LinearReaderOptions::default()
        .with_skip_start_magic(true)
        .with_skip_end_magic(true)
        .with_prevalidate_chunk_crcs(true)
        .with_validate_data_section_crc(false)
        .with_validate_summary_section_crc(false)
        .with_record_length_limit(RECORD_LENGTH_LIMIT);
    let mut reader = LinearReader::new_with_options(options);
    let mut part = LogContents::default();
    let mut fed = 0;
    while let Some(event) = reader.next_event() {
        match event {
            Ok(LinearReadEvent::ReadRequest(need)) => {
                let n = need.min(record.len() - fed);
                reader.insert(n).copy_from_slice(&record[fed..fed + n]);
                reader.notify_read(n);
                fed += n;
            }
            Ok(LinearReadEvent::Record { opcode, data }) => {
                let record = mcap::parse_record(opcode, data).map_err(|e| e.to_string())?;
                keep(&mut part, record);
            }
            Err(e) => return Err(e.to_string()),
        }
    }
    Ok(part)
}

/// `part`'s records added to `out`'s.
fn merge(out: &mut LogContents, part: LogContents) {
    out.schemas.extend(part.schemas);
    out.channels.extend(part.channels);
    out.messages.extend(part.messages);
    out.metadata.extend(part.metadata);
    if !part.profile.is_empty() {
        out.profile = part.profile;
    }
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

/// Writes what `contents` holds into a new, valid MCAP file at `out`, through
/// `out.part` ([`crate::output`]): a recovery that fails (a full disk) leaves nothing
/// under `out`, so it can be tried again.
pub fn recover(contents: &LogContents, out: &Path) -> Result<(), mcap::McapError> {
    let mut failure = None;
    let written = crate::output::write_with(out, |file| {
        recover_onto(contents, file).map_err(|e| {
            let io = std::io::Error::other(e.to_string());
            failure = Some(e);
            io
        })
    });
    match (written, failure) {
        (Ok(()), _) => Ok(()),
        (Err(_), Some(e)) => Err(e),
        (Err(e), None) => Err(e.into()),
    }
}

fn recover_onto(contents: &LogContents, file: &mut std::fs::File) -> Result<(), mcap::McapError> {
    let file = std::io::BufWriter::new(file);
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
    // The buffer flushed here, so that a write error is this function's, not lost.
    w.into_inner().into_inner().map_err(|e| e.into_error())?;
    Ok(())
}
