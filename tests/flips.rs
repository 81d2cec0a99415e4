//! One flipped byte costs at most the chunk that holds it: single-byte changes at every
//! position class of a lab log (header, metadata, first chunk, a message index, a chunk's
//! opcode, the summary, the footer), in both profiles. For each: the messages lost all
//! belong to one chunk, the run's metadata survives, and whenever the official Python
//! reader reads any message, `--recover` writes a log.

mod common;

use common::{assert_exit, scratch, tracksim};
use std::collections::BTreeSet;
use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};
use tracksim::record::read::{read_from, recover, LogContents};

const MAGIC: &[u8] = b"\x89MCAP0\r\n";

fn read(bytes: &[u8]) -> LogContents {
    read_from(bytes, bytes.len() as u64).unwrap()
}

/// The top-level records of an intact log: (offset, opcode, body length).
fn records(bytes: &[u8]) -> Vec<(usize, u8, usize)> {
    let mut pos = MAGIC.len();
    let mut out = Vec::new();
    while pos + 9 <= bytes.len() {
        let op = bytes[pos];
        let n = u64::from_le_bytes(bytes[pos + 1..pos + 9].try_into().unwrap()) as usize;
        out.push((pos, op, n));
        if op == 0x02 {
            break;
        }
        pos += 9 + n;
    }
    out
}

/// The messages (by sequence number) of the chunk at `pos`, read alone.
fn chunk_messages(bytes: &[u8], pos: usize, n: usize) -> BTreeSet<u32> {
    let mut alone = MAGIC.to_vec();
    alone.extend_from_slice(&bytes[pos..pos + 9 + n]);
    read(&alone).messages.iter().map(|m| m.sequence).collect()
}

/// The offsets to change, by class: each record's opcode and length bytes, and bytes
/// inside it.
fn positions(recs: &[(usize, u8, usize)]) -> Vec<(&'static str, usize)> {
    let first = |op: u8| recs.iter().find(|r| r.1 == op).copied().unwrap();
    let chunks: Vec<_> = recs.iter().filter(|r| r.1 == 0x06).copied().collect();
    let data_end = recs.iter().position(|r| r.1 == 0x0f).unwrap();
    let summary = recs[data_end + 1];
    let footer = *recs.last().unwrap();
    let prefix_and_body = |(pos, _, n): (usize, u8, usize)| {
        let mut at = vec![pos, pos + 1, pos + 2, pos + 3, pos + 8];
        at.extend([pos + 9, pos + 9 + n / 2, pos + 9 + n.saturating_sub(1)]);
        at
    };
    let mut out = Vec::new();
    for (class, record) in [
        ("header", recs[0]),
        ("metadata", first(0x0c)),
        ("first chunk", chunks[0]),
        ("message index", first(0x07)),
        ("summary", summary),
        ("footer", footer),
    ] {
        out.extend(prefix_and_body(record).into_iter().map(|p| (class, p)));
    }
    // A chunk's opcode, of one in the middle and of the last.
    out.push(("chunk opcode", chunks[chunks.len() / 2].0));
    out.push(("chunk opcode", chunks[chunks.len() - 1].0));
    out
}

/// The official reader's message count for each change of `log` (offset, new byte).
fn official_counts(log: &Path, changes: &[(usize, u8)]) -> Vec<usize> {
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/python/official_reads.py"
    );
    let mut child = Command::new("python3")
        .arg(script)
        .arg(log)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("python3 runs (with the mcap package)");
    {
        let mut stdin = child.stdin.take().unwrap();
        for (offset, value) in changes {
            writeln!(stdin, "[{offset}, {value}]").unwrap();
        }
    }
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success());
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| l.trim().parse().unwrap())
        .collect()
}

fn flips_in(profile: &str) {
    let dir = scratch("flips", profile);
    let log = dir.join("lab.mcap");
    let args = [
        "run",
        "lab",
        "--profile",
        profile,
        "--out",
        log.to_str().unwrap(),
    ];
    assert_exit(&tracksim(&args), 0);
    let bytes = std::fs::read(&log).unwrap();
    let intact = read(&bytes);
    assert!(intact.damage.is_empty());
    let recs = records(&bytes);
    let chunks: Vec<BTreeSet<u32>> = recs
        .iter()
        .filter(|r| r.1 == 0x06)
        .map(|&(pos, _, n)| chunk_messages(&bytes, pos, n))
        .collect();
    let all: BTreeSet<u32> = intact.messages.iter().map(|m| m.sequence).collect();
    assert_eq!(chunks.iter().map(BTreeSet::len).sum::<usize>(), all.len());
    let run_metadata = intact.run_metadata().unwrap().into_owned();
    let mut changes = Vec::new();
    let mut classes = Vec::new();
    for (class, at) in positions(&recs) {
        // A low bit, a high bit, every bit; an opcode also read as a footer's (0x02).
        let mut values = vec![bytes[at] ^ 0x01, bytes[at] ^ 0x80, bytes[at] ^ 0xff];
        if class == "chunk opcode" {
            values.push(0x02);
        }
        for v in values {
            changes.push((at, v));
            classes.push(class);
        }
    }
    let official = official_counts(&log, &changes);
    assert_eq!(official.len(), changes.len());
    let mut worst = 0;
    for ((&(at, value), class), official) in changes.iter().zip(&classes).zip(official) {
        let mut b = bytes.clone();
        b[at] = value;
        let damaged = read(&b);
        let kept: BTreeSet<u32> = damaged.messages.iter().map(|m| m.sequence).collect();
        let what = format!("{profile}: {class} byte {at} = 0x{value:02x}");
        assert!(
            kept.is_subset(&all),
            "{what}: messages that were not in the log"
        );
        let lost: BTreeSet<u32> = all.difference(&kept).copied().collect();
        assert!(
            lost.is_empty() || chunks.iter().any(|c| lost.is_subset(c)),
            "{what}: lost {} messages, more than one chunk's ({:?})",
            lost.len(),
            damaged.damage
        );
        worst = worst.max(lost.len());
        // The world and seed survive: from the attachment if the record was hit.
        assert_eq!(
            damaged.run_metadata().map(|m| m.into_owned()).as_ref(),
            Some(&run_metadata),
            "{what}"
        );
        // Whenever the official reader reads a message, a recovery is written.
        if official > 0 {
            assert!(
                !damaged.messages.is_empty(),
                "{what}: official reader read {official}, we none"
            );
            let out = dir.join("recovered.mcap");
            let _ = std::fs::remove_file(&out);
            recover(&damaged, &out).unwrap_or_else(|e| panic!("{what}: {e}"));
            let back = tracksim::record::read::read_log(&out).unwrap();
            assert!(back.damage.is_empty(), "{what}: {:?}", back.damage);
            assert_eq!(back.messages.len(), damaged.messages.len(), "{what}");
        }
    }
    let largest = chunks.iter().map(BTreeSet::len).max().unwrap();
    eprintln!(
        "{profile}: {} one-byte changes over {} chunks; at most {worst} messages lost \
         (the largest chunk holds {largest})",
        changes.len(),
        chunks.len()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn one_flipped_byte_in_a_foxglove_log_costs_at_most_its_chunk() {
    flips_in("foxglove");
}

#[test]
fn one_flipped_byte_in_a_ros2_log_costs_at_most_its_chunk() {
    flips_in("ros2");
}
