//! Damaged logs: the damage is named (not MCAP, truncated, corrupt at a byte, trailing
//! data; all that apply), and `--recover` keeps every intact chunk, not only those before
//! the first bad one.

mod common;

use common::{scratch, tracksim};
use std::path::{Path, PathBuf};
use tracksim::record::read::{read_from, read_log, Damage, LogContents};

/// A 50 s lab log on the kinematic plant: 50 one-second chunks.
fn lab_log(dir: &Path) -> (PathBuf, Vec<u8>) {
    let path = dir.join("lab.mcap");
    let out = tracksim(&["run", "lab", "--out", path.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0));
    let bytes = std::fs::read(&path).unwrap();
    (path, bytes)
}

fn read(bytes: &[u8]) -> LogContents {
    read_from(bytes, bytes.len() as u64).unwrap()
}

/// Offsets of the top-level chunk records, walked by their lengths.
fn chunk_offsets(bytes: &[u8]) -> Vec<usize> {
    let mut pos = 8;
    let mut chunks = Vec::new();
    while pos + 9 <= bytes.len() {
        let op = bytes[pos];
        let len = u64::from_le_bytes(bytes[pos + 1..pos + 9].try_into().unwrap()) as usize;
        if op == 0x06 {
            chunks.push(pos);
        }
        if op == 0x02 {
            break;
        }
        pos += 9 + len;
    }
    chunks
}

#[test]
fn one_flipped_byte_early_loses_one_chunk_not_the_rest() {
    let dir = scratch("damage", "flip");
    let (_, bytes) = lab_log(&dir);
    let whole = read(&bytes);
    let chunks = chunk_offsets(&bytes);
    assert!(chunks.len() > 20, "{} chunks", chunks.len());
    // A byte in the compressed data of the second chunk: its CRC no longer holds.
    let at = chunks[1] + 200;
    let mut b = bytes.clone();
    b[at] ^= 0x5a;
    let damaged = read(&b);
    assert!(
        matches!(damaged.damage.as_slice(), [Damage::Corrupt { at_byte, .. }] if *at_byte == chunks[1] as u64),
        "{:?}",
        damaged.damage
    );
    let kept = damaged.messages.len() as f64 / whole.messages.len() as f64;
    assert!(kept > 0.9, "kept {kept:.3} of the messages");
    // Every message kept is one of the log's own, and the last second is among them.
    assert_eq!(
        damaged.messages.last().map(|m| m.log_time),
        whole.messages.last().map(|m| m.log_time)
    );
    // Recovered, it is a clean log with all of them.
    let path = dir.join("flipped.mcap");
    std::fs::write(&path, &b).unwrap();
    let out_path = dir.join("recovered.mcap");
    let out = tracksim(&[
        "replay",
        path.to_str().unwrap(),
        "--recover",
        out_path.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2), "the input is damaged");
    let recovered = read_log(&out_path).unwrap();
    assert!(recovered.damage.is_empty(), "{:?}", recovered.damage);
    assert_eq!(recovered.messages.len(), damaged.messages.len());
}

#[test]
fn a_corrupt_record_length_is_skipped_to_the_next_intact_chunk() {
    let dir = scratch("damage", "length");
    let (_, bytes) = lab_log(&dir);
    let whole = read(&bytes);
    let chunks = chunk_offsets(&bytes);
    // The third chunk's length made enormous: the framing is lost there.
    let mut b = bytes.clone();
    b[chunks[2] + 8] = 0x7f;
    let damaged = read(&b);
    assert!(
        damaged
            .damage
            .iter()
            .any(|d| matches!(d, Damage::Corrupt { at_byte, .. } if *at_byte == chunks[2] as u64)),
        "{:?}",
        damaged.damage
    );
    let kept = damaged.messages.len() as f64 / whole.messages.len() as f64;
    assert!(kept > 0.9, "kept {kept:.3}");
}

#[test]
fn random_bytes_are_not_an_mcap_file() {
    let bytes: Vec<u8> = (0..5000u32)
        .map(|i| (i.wrapping_mul(2654435761) >> 13) as u8)
        .collect();
    assert_eq!(read(&bytes).damage, [Damage::NotMcap]);
    let dir = scratch("damage", "random");
    let path = dir.join("random.mcap");
    std::fs::write(&path, &bytes).unwrap();
    let out = tracksim(&["replay", path.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("not an MCAP file"));
}

#[test]
fn two_logs_concatenated_are_trailing_data_not_clean() {
    let dir = scratch("damage", "concat");
    let (_, bytes) = lab_log(&dir);
    let mut two = bytes.clone();
    two.extend_from_slice(&bytes);
    let c = read(&two);
    assert_eq!(
        c.damage,
        [Damage::TrailingData {
            at_byte: bytes.len() as u64,
            bytes: bytes.len() as u64,
            another_log: true
        }]
    );
    let path = dir.join("two.mcap");
    std::fs::write(&path, &two).unwrap();
    let out = tracksim(&["replay", path.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("two logs concatenated"));
}

#[test]
fn a_log_both_corrupt_and_truncated_says_both() {
    let dir = scratch("damage", "both");
    let (_, bytes) = lab_log(&dir);
    let chunks = chunk_offsets(&bytes);
    let mut b = bytes[..chunks[10]].to_vec();
    b[chunks[1] + 200] ^= 0x5a;
    let c = read(&b);
    assert!(
        matches!(
            c.damage.as_slice(),
            [Damage::Corrupt { .. }, Damage::Truncated { .. }]
        ),
        "{:?}",
        c.damage
    );
    let path = dir.join("both.mcap");
    std::fs::write(&path, &b).unwrap();
    let out = tracksim(&["replay", path.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("corrupt at byte") && err.contains("truncated at byte"),
        "{err}"
    );
}

#[test]
fn recover_refuses_to_write_onto_its_input() {
    let dir = scratch("damage", "onto");
    let (path, bytes) = lab_log(&dir);
    let p = path.to_str().unwrap();
    let out = tracksim(&["replay", p, "--recover", p]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(std::fs::read(&path).unwrap(), bytes);
}

#[test]
fn replay_json_of_a_damaged_log_says_damaged_and_what_is_lost() {
    let dir = scratch("damage", "json");
    let (_, bytes) = lab_log(&dir);
    let chunks = chunk_offsets(&bytes);
    let mut b = bytes.clone();
    b[chunks[1] + 200] ^= 0xff;
    let path = dir.join("flipped.mcap");
    std::fs::write(&path, &b).unwrap();
    let out = tracksim(&["replay", path.to_str().unwrap(), "--json"]);
    assert_eq!(out.status.code(), Some(2));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["status"], "damaged", "{json}");
    let damage = &json["damage"];
    assert_eq!(damage["found"][0]["kind"], "corrupt");
    assert_eq!(damage["found"][0]["at_byte"], chunks[1] as u64);
    assert_eq!(damage["chunks_lost"], 1);
    let whole = read(&bytes).messages.len() as u64;
    let lost = damage["messages_lost"].as_u64().unwrap();
    assert!(
        lost > 0 && damage["messages_read"].as_u64().unwrap() + lost == whole,
        "{damage}"
    );
    // The report schema knows the status and the damage.
    let schema: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/schemas/report.schema.json"
        ))
        .unwrap(),
    )
    .unwrap();
    let validator = jsonschema::validator_for(&schema).unwrap();
    let errors: Vec<String> = validator
        .iter_errors(&json)
        .map(|e| e.to_string())
        .collect();
    assert!(errors.is_empty(), "{errors:#?}");
    // A clean log's report has no damage and its own status.
    let clean = tracksim(&["replay", dir.join("lab.mcap").to_str().unwrap(), "--json"]);
    let json: serde_json::Value = serde_json::from_slice(&clean.stdout).unwrap();
    assert_eq!(json["status"], "pass");
    assert!(json.get("damage").is_none());
}
