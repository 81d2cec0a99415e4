//! Reading a log safely: CRCs checked, record lengths capped, damage named, and every
//! intact chunk kept.
//!
//! The file is walked record by record at the top level, and no length or opcode is
//! trusted without a check. A chunk is accepted only by its CRC; another record only if
//! it parses and the next record starts where its length says (a known opcode whose
//! length fits the file); a footer only where the closing magic follows it. Anything
//! that does not check out is reported where it is, and the walk resynchronises on the
//! next record that does (a chunk whose CRC holds, or a metadata or attachment record
//! that parses whole), as `mcap recover` does: one flipped byte costs at most the chunk
//! that holds it. No length field can make the reader allocate more than
//! [`RECORD_LENGTH_LIMIT`].
//!
//! What is wrong is classified ([`Damage`]), and all of it is reported: not an MCAP file
//! at all; truncated (a run killed part-way, a partial copy); corrupt at a byte; data
//! after the end (two logs concatenated, say).

use mcap::records::Record;
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};
use std::collections::BTreeMap;
use std::io::Read;
use std::path::Path;

pub use super::sink::RUN_METADATA;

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

/// An attachment record of a log, as read (its CRC checked).
#[derive(Debug, Clone, PartialEq)]
pub struct LoggedAttachment {
    /// Its name (`tracksim`: the run's metadata again, where its CRC guards it).
    pub name: String,
    /// Its media type.
    pub media_type: String,
    /// Its bytes.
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
    /// Every attachment record whose CRC holds, in file order.
    pub attachments: Vec<LoggedAttachment>,
    /// Chunks read whole (their CRC held).
    pub chunks_read: u64,
    /// What the summary's Statistics record says the log holds: (messages, chunks), if it
    /// was read.
    pub stated: Option<(u64, u64)>,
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

    /// The run's metadata (the resolved world, its name, seed, plant, version): from the
    /// `tracksim` attachment written at the end of the log, whose CRC guards it, or else
    /// from the `tracksim` metadata record at its start (a log of 0.2.0 has only that).
    /// Either survives damage to the other.
    pub fn run_metadata(&self) -> Option<std::borrow::Cow<'_, BTreeMap<String, String>>> {
        let attached = self
            .attachments
            .iter()
            .filter(|a| a.name == RUN_METADATA && a.media_type == "application/json")
            .find_map(|a| serde_json::from_slice::<BTreeMap<String, String>>(&a.data).ok());
        match attached {
            Some(map) => Some(std::borrow::Cow::Owned(map)),
            None => self.metadata(RUN_METADATA).map(std::borrow::Cow::Borrowed),
        }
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
            match resync(bytes, pos + 1, finished) {
                Some(next) => {
                    pos = next;
                    continue;
                }
                None => break,
            }
        };
        let opcode = bytes[pos];
        // A footer is one only where the closing magic follows it (or the file was cut
        // there): a flipped chunk opcode that reads as a footer must not end the walk.
        let footer_here = opcode == mcap::records::op::FOOTER
            && (bytes.get(end..end + MAGIC.len()) == Some(&MAGIC[..])
                || (!finished && end + MAGIC.len() > len));
        if footer_here {
            end_at_footer(bytes, pos, end, &mut out);
            break;
        }
        if opcode == mcap::records::op::DATA_END {
            check_data_section(bytes, pos, end, &mut out);
        }
        // Accepted by its CRC (a chunk, an attachment), or by its length being exactly
        // what its fields take (anything else, a footer's opcode out of place included).
        let checked = decode(&bytes[pos..end]).and_then(|part| {
            if opcode == mcap::records::op::FOOTER {
                Err("a footer where the log goes on".into())
            } else if length_checks_out(bytes, pos, end, finished) {
                Ok(part)
            } else {
                Err(format!(
                    "a record (opcode 0x{opcode:02x}) whose length is not what its fields take"
                ))
            }
        });
        match checked {
            Ok(part) => {
                if opcode == mcap::records::op::CHUNK {
                    out.chunks_read += 1;
                }
                merge(&mut out, part);
                pos = end;
            }
            Err(reason) => {
                out.damage.push(Damage::Corrupt {
                    at_byte: pos as u64,
                    reason,
                });
                // Its length is not trusted either: on to the next record that checks out.
                match resync(bytes, pos + 1, finished) {
                    Some(next) => pos = next,
                    None => {
                        if !finished {
                            out.damage.push(Damage::Truncated {
                                at_byte: len as u64,
                            });
                        }
                        break;
                    }
                }
            }
        }
    }
    out
}

/// The footer at `pos`..`end`: the summary section's CRC, and what follows the closing
/// magic (nothing, a cut, or trailing data).
fn end_at_footer(bytes: &[u8], pos: usize, end: usize, out: &mut LogContents) {
    let len = bytes.len();
    check_summary_section(bytes, pos, end, out);
    if len < end + MAGIC.len() || bytes[end..end + MAGIC.len()] != MAGIC {
        out.damage.push(Damage::Truncated {
            at_byte: len as u64,
        });
    } else if end + MAGIC.len() < len {
        let rest = &bytes[end + MAGIC.len()..];
        out.damage.push(Damage::TrailingData {
            at_byte: (end + MAGIC.len()) as u64,
            bytes: rest.len() as u64,
            another_log: rest.starts_with(&MAGIC),
        });
    }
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

/// Whether the record at `pos`, framed to `end`, is as long as its length says: a
/// message, whose data runs to its end, by the next record starting there; any other
/// record by its length being exactly what its fields take, length prefixes and all
/// ([`natural_length`]). A chunk's or an attachment's CRC is checked besides, when it is
/// decoded: a CRC over its data does not cover its length.
fn length_checks_out(bytes: &[u8], pos: usize, end: usize, finished: bool) -> bool {
    use mcap::records::op;
    match bytes[pos] {
        op::MESSAGE => next_record_at(bytes, end, finished),
        opcode => {
            natural_length(opcode, &bytes[pos + RECORD_PREFIX..end])
                == Some(end - pos - RECORD_PREFIX)
        }
    }
}

/// The length a record's fields take, by the MCAP spec's layout of opcode `opcode`, read
/// from `body` (its length prefixes); `None` if they run past it or the opcode is unknown.
fn natural_length(opcode: u8, body: &[u8]) -> Option<usize> {
    use mcap::records::op;
    struct Fields<'a>(&'a [u8], usize);
    impl Fields<'_> {
        fn skip(&mut self, n: usize) -> Option<()> {
            self.1 = self.1.checked_add(n).filter(|&at| at <= self.0.len())?;
            Some(())
        }
        fn prefixed(&mut self) -> Option<()> {
            let n = u32::from_le_bytes(self.0.get(self.1..self.1 + 4)?.try_into().ok()?);
            self.skip(4)?;
            self.skip(n as usize)
        }
        fn prefixed_long(&mut self) -> Option<()> {
            let n = u64::from_le_bytes(self.0.get(self.1..self.1 + 8)?.try_into().ok()?);
            self.skip(8)?;
            self.skip(usize::try_from(n).ok()?)
        }
    }
    let mut f = Fields(body, 0);
    match opcode {
        op::HEADER => {
            f.prefixed()?;
            f.prefixed()?;
        }
        op::FOOTER => f.skip(20)?,
        op::SCHEMA => {
            f.skip(2)?;
            f.prefixed()?;
            f.prefixed()?;
            f.prefixed()?;
        }
        op::CHANNEL => {
            f.skip(4)?;
            f.prefixed()?;
            f.prefixed()?;
            f.prefixed()?;
        }
        op::MESSAGE_INDEX => {
            f.skip(2)?;
            f.prefixed()?;
        }
        op::CHUNK => {
            f.skip(8 + 8 + 8 + 4)?;
            f.prefixed()?;
            f.prefixed_long()?;
        }
        op::ATTACHMENT => {
            f.skip(16)?;
            f.prefixed()?;
            f.prefixed()?;
            f.prefixed_long()?;
            f.skip(4)?;
        }
        op::CHUNK_INDEX => {
            f.skip(32)?;
            f.prefixed()?;
            f.skip(8)?;
            f.prefixed()?;
            f.skip(16)?;
        }
        op::ATTACHMENT_INDEX => {
            f.skip(40)?;
            f.prefixed()?;
            f.prefixed()?;
        }
        op::STATISTICS => {
            f.skip(8 + 2 + 4 * 4 + 16)?;
            f.prefixed()?;
        }
        op::METADATA => {
            f.prefixed()?;
            f.prefixed()?;
        }
        op::METADATA_INDEX => {
            f.skip(16)?;
            f.prefixed()?;
        }
        op::SUMMARY_OFFSET => f.skip(17)?,
        op::DATA_END => f.skip(4)?,
        _ => return None,
    }
    Some(f.1)
}

/// The record at `at` is where one should start: the end of a file that was cut there, or
/// a known opcode whose length fits the file (or runs past the end of one that was cut).
fn next_record_at(bytes: &[u8], at: usize, finished: bool) -> bool {
    let len = bytes.len();
    if at == len || len - at < RECORD_PREFIX {
        return !finished || bytes.get(at..) == Some(&MAGIC[..]);
    }
    let opcode = bytes[at];
    if !(mcap::records::op::HEADER..=mcap::records::op::DATA_END).contains(&opcode) {
        return false;
    }
    let n = u64::from_le_bytes(
        bytes[at + 1..at + RECORD_PREFIX]
            .try_into()
            .unwrap_or_default(),
    );
    let fits = usize::try_from(n)
        .ok()
        .filter(|&n| n <= RECORD_LENGTH_LIMIT)
        .and_then(|n| (at + RECORD_PREFIX).checked_add(n))
        .is_some_and(|end| end <= len);
    fits || (!finished && n <= RECORD_LENGTH_LIMIT as u64)
}

/// The next offset after `from` where a record starts that checks out: a chunk or an
/// attachment whose CRC holds, a footer followed by the closing magic, or any other
/// record that parses and is exactly as long as its fields take (the metadata, the
/// summary's schemas and channels). Where reading resumes after damage.
fn resync(bytes: &[u8], from: usize, finished: bool) -> Option<usize> {
    use mcap::records::op;
    (from..bytes.len().saturating_sub(RECORD_PREFIX)).find(|&p| {
        let opcode = bytes[p];
        if !(op::FOOTER..=op::DATA_END).contains(&opcode) {
            return false;
        }
        let n = u64::from_le_bytes(
            bytes[p + 1..p + RECORD_PREFIX]
                .try_into()
                .unwrap_or_default(),
        );
        let Some(end) = usize::try_from(n)
            .ok()
            .filter(|&n| n <= RECORD_LENGTH_LIMIT)
            .and_then(|n| (p + RECORD_PREFIX).checked_add(n))
            .filter(|&end| end <= bytes.len())
        else {
            return false;
        };
        match opcode {
            op::FOOTER => bytes.get(end..end + MAGIC.len()) == Some(&MAGIC[..]),
            // A message stands only inside a chunk in tracksim's logs: not a place to resume.
            op::MESSAGE => false,
            _ => length_checks_out(bytes, p, end, finished) && decode(&bytes[p..end]).is_ok(),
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
    out.attachments.extend(part.attachments);
    out.stated = part.stated.or(out.stated);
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
        // Parsed only once its CRC holds (mcap's parse_record checks it).
        Record::Attachment { header, data, .. } => out.attachments.push(LoggedAttachment {
            name: header.name,
            media_type: header.media_type,
            data: data.into_owned(),
        }),
        Record::Header(h) => out.profile = h.profile,
        Record::Statistics(s) => out.stated = Some((s.message_count, u64::from(s.chunk_count))),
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
    for a in &contents.attachments {
        w.attach(&mcap::Attachment {
            log_time: 0,
            create_time: 0,
            name: a.name.clone(),
            media_type: a.media_type.clone(),
            data: std::borrow::Cow::Borrowed(&a.data),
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

#[cfg(test)]
mod layout_tests {
    use super::*;

    #[test]
    fn every_record_of_a_log_is_exactly_as_long_as_its_fields_take() {
        let world = crate::world::load("circle").unwrap();
        for profile in [
            super::super::LogProfile::Foxglove,
            super::super::LogProfile::Ros2,
        ] {
            let bytes = crate::run::record_to_memory(&world, profile).unwrap();
            let mut pos = MAGIC.len();
            let mut seen = std::collections::BTreeSet::new();
            while pos + RECORD_PREFIX <= bytes.len() {
                let opcode = bytes[pos];
                let n = u64::from_le_bytes(bytes[pos + 1..pos + RECORD_PREFIX].try_into().unwrap())
                    as usize;
                let body = &bytes[pos + RECORD_PREFIX..pos + RECORD_PREFIX + n];
                assert_eq!(
                    natural_length(opcode, body),
                    Some(n),
                    "opcode 0x{opcode:02x} at {pos}"
                );
                seen.insert(opcode);
                pos += RECORD_PREFIX + n;
                if opcode == mcap::records::op::FOOTER {
                    break;
                }
            }
            // Every kind a tracksim log has at the top level was checked.
            for op in [
                0x01, 0x02, 0x03, 0x04, 0x06, 0x07, 0x08, 0x09, 0x0a, 0x0b, 0x0c, 0x0d, 0x0e, 0x0f,
            ] {
                assert!(seen.contains(&op), "no record 0x{op:02x} in the log");
            }
        }
    }
}
