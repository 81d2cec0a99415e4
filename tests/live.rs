//! `run --live`: a client of Foxglove's WebSocket protocol (subprotocol `foxglove.sdk.v1`,
//! written here from the protocol's spec with tungstenite) connects, subscribes to
//! `/scan` and `/tf`, and decodes what arrives with the protobuf descriptors the server
//! advertised (prost-reflect), not with tracksim's types. What arrives is the log's, byte
//! for byte, and the log is the same with and without `--live`.

mod common;

use base64::Engine;
use common::{assert_exit, scratch};
use prost_reflect::{DescriptorPool, DynamicMessage};
use serde_json::Value;
use std::collections::BTreeMap;
use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use tracksim::record::read::read_log;
use tungstenite::client::IntoClientRequest;
use tungstenite::Message;

/// Messages received per topic: (log time, payload), in order.
type Received = BTreeMap<String, Vec<(u64, Vec<u8>)>>;

/// A channel as the server advertised it.
struct Advertised {
    topic: String,
    schema_name: String,
    schema: String,
    schema_encoding: String,
}

/// A started tracksim, killed and reaped if the test ends without waiting for it (a
/// panicking assertion must not leave a server waiting for a client for ever).
struct Running(Child);

impl Running {
    fn wait(&mut self) -> std::process::ExitStatus {
        self.0.wait().unwrap()
    }
}

impl Drop for Running {
    fn drop(&mut self) {
        if self.0.try_wait().ok().flatten().is_none() {
            let _ = self.0.kill();
            let _ = self.0.wait();
        }
    }
}

/// `tracksim run ARGS` started, and the URL it printed for its live view.
fn start(args: &[&str]) -> (Running, String, std::thread::JoinHandle<String>) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_tracksim"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stderr = BufReader::new(child.stderr.take().unwrap());
    let child = Running(child);
    let mut line = String::new();
    stderr.read_line(&mut line).unwrap();
    let url = line
        .strip_prefix("live: ")
        .and_then(|l| l.split_whitespace().next())
        .unwrap_or_else(|| panic!("no live URL on stderr: {line:?}"))
        .to_string();
    // The rest of stderr is drained, so that the child never blocks on it.
    let rest = std::thread::spawn(move || {
        let mut text = String::new();
        let _ = std::io::Read::read_to_string(&mut stderr, &mut text);
        text
    });
    (child, url, rest)
}

/// Connects as Foxglove does, subscribes to `topics` once they are advertised, and reads
/// until the server closes: each subscribed topic's (log time, payload) in order, and the
/// advertised channels.
fn watch(url: &str, topics: &[&str]) -> (Received, Vec<Advertised>) {
    let mut request = url.into_client_request().unwrap();
    request
        .headers_mut()
        .insert("Sec-WebSocket-Protocol", "foxglove.sdk.v1".parse().unwrap());
    let (mut ws, response) = tungstenite::connect(request).unwrap();
    assert_eq!(
        response.headers()["Sec-WebSocket-Protocol"],
        "foxglove.sdk.v1"
    );
    let mut channels: BTreeMap<u64, Advertised> = BTreeMap::new();
    // Subscription id → (topic, channel id).
    let mut subscribed: BTreeMap<u32, (String, u64)> = BTreeMap::new();
    let mut received = Received::new();
    loop {
        let message = match ws.read() {
            Ok(m) => m,
            Err(tungstenite::Error::ConnectionClosed | tungstenite::Error::AlreadyClosed) => break,
            Err(tungstenite::Error::Protocol(_) | tungstenite::Error::Io(_)) => break,
            Err(e) => panic!("{e}"),
        };
        match message {
            Message::Text(text) => {
                let op: Value = serde_json::from_str(&text).unwrap();
                // A subscription the server could not match yet to a channel it has just
                // advertised (the crate's server races its own advertisement): asked again.
                if op["op"] == "status" {
                    let said = op["message"].as_str().unwrap_or("");
                    eprintln!("live server status: {said}");
                    if let Some(id) = said
                        .strip_prefix("Unknown channel ID: ")
                        .and_then(|n| n.trim().parse::<u64>().ok())
                    {
                        let again: Vec<Value> = subscribed
                            .iter()
                            .filter(|(_, (_, channel))| *channel == id)
                            .map(|(sub, _)| serde_json::json!({"id": sub, "channelId": id}))
                            .collect();
                        std::thread::sleep(std::time::Duration::from_millis(20));
                        let subscribe =
                            serde_json::json!({"op": "subscribe", "subscriptions": again});
                        ws.send(Message::text(subscribe.to_string())).unwrap();
                    }
                    continue;
                }
                if op["op"] != "advertise" {
                    continue;
                }
                let mut subscriptions = Vec::new();
                for c in op["channels"].as_array().unwrap() {
                    let id = c["id"].as_u64().unwrap();
                    let topic = c["topic"].as_str().unwrap().to_string();
                    if topics.contains(&topic.as_str()) {
                        let sub = subscribed.len() as u32 + 1;
                        subscribed.insert(sub, (topic.clone(), id));
                        subscriptions.push(serde_json::json!({"id": sub, "channelId": id}));
                    }
                    channels.insert(
                        id,
                        Advertised {
                            topic,
                            schema_name: c["schemaName"].as_str().unwrap().into(),
                            schema: c["schema"].as_str().unwrap().into(),
                            schema_encoding: c["schemaEncoding"].as_str().unwrap_or("").into(),
                        },
                    );
                }
                if !subscriptions.is_empty() {
                    let subscribe =
                        serde_json::json!({"op": "subscribe", "subscriptions": subscriptions});
                    ws.send(Message::text(subscribe.to_string())).unwrap();
                }
            }
            // Opcode 1, message data: subscription id (u32), log time (u64), payload.
            Message::Binary(data) if data.first() == Some(&1) => {
                let sub = u32::from_le_bytes(data[1..5].try_into().unwrap());
                let time = u64::from_le_bytes(data[5..13].try_into().unwrap());
                let topic = subscribed[&sub].0.clone();
                received
                    .entry(topic)
                    .or_default()
                    .push((time, data[13..].to_vec()));
            }
            Message::Close(_) => break,
            _ => {}
        }
    }
    (received, channels.into_values().collect())
}

/// The log's messages on `topic`: (log time, payload).
fn logged(log: &Path, topic: &str) -> Vec<(u64, Vec<u8>)> {
    let contents = read_log(log).unwrap();
    contents
        .on(topic)
        .map(|m| (m.log_time, m.data.to_vec()))
        .collect()
}

#[test]
fn a_client_of_live_decodes_scan_and_tf_with_the_advertised_schemas_and_the_log_is_unchanged() {
    let dir = scratch("live", "lab");
    let watched = dir.join("watched.mcap");
    let (mut child, url, stderr) = start(&[
        "run",
        "lab",
        "--plant",
        "kinematic",
        "--live",
        "127.0.0.1:0",
        "--wait-client",
        "--rate",
        "25",
        "--out",
        watched.to_str().unwrap(),
    ]);
    assert!(url.starts_with("ws://127.0.0.1:"), "{url}");
    let (received, channels) = watch(&url, &["/scan", "/tf"]);
    let status = child.wait();
    let stderr = stderr.join().unwrap();
    assert_eq!(status.code(), Some(0), "{stderr}");

    // The server advertises the log's channels, with the log's schemas.
    let contents = read_log(&watched).unwrap();
    let log_topics: Vec<&str> = contents
        .channels
        .values()
        .map(|c| c.topic.as_str())
        .collect();
    for c in &channels {
        assert!(log_topics.contains(&c.topic.as_str()), "{}", c.topic);
        let in_log = contents
            .channels
            .values()
            .find(|l| l.topic == c.topic)
            .unwrap();
        assert_eq!(contents.schemas[&in_log.schema_id].name, c.schema_name);
    }
    assert_eq!(channels.len(), log_topics.len());

    for (topic, type_name, field) in [
        ("/scan", "foxglove.LaserScan", "ranges"),
        ("/tf", "foxglove.FrameTransforms", "transforms"),
    ] {
        let advertised = channels.iter().find(|c| c.topic == topic).unwrap();
        assert_eq!(advertised.schema_encoding, "protobuf");
        assert_eq!(advertised.schema_name, type_name);
        let descriptors = base64::engine::general_purpose::STANDARD
            .decode(&advertised.schema)
            .unwrap();
        let pool = DescriptorPool::decode(descriptors.as_slice()).unwrap();
        let descriptor = pool.get_message_by_name(type_name).unwrap();
        let messages = received.get(topic).map(Vec::as_slice).unwrap_or(&[]);
        // Subscribed before the run began (--wait-client), paced at 25x: every one arrives
        // on a machine that keeps up (a loaded one may drop a client's oldest messages),
        // each the log's own, byte for byte.
        let in_log = logged(&watched, topic);
        assert!(
            messages.len() * 10 >= in_log.len() * 9,
            "{topic}: {} of {} messages",
            messages.len(),
            in_log.len()
        );
        for m in messages {
            assert!(
                in_log.contains(m),
                "{topic}: a message at {} ns that the log does not have",
                m.0
            );
        }
        for (_, payload) in messages {
            let message = DynamicMessage::decode(descriptor.clone(), payload.as_slice()).unwrap();
            let list = message.get_field_by_name(field).unwrap();
            assert!(
                !list.as_list().unwrap().is_empty(),
                "{topic}: empty {field}"
            );
        }
    }
    // Nothing else is published: only what was subscribed arrives.
    assert_eq!(received.len(), 2);

    // The same run without --live writes the same bytes.
    let plain = dir.join("plain.mcap");
    let out = common::tracksim(&[
        "run",
        "lab",
        "--plant",
        "kinematic",
        "--out",
        plain.to_str().unwrap(),
    ]);
    assert_exit(&out, 0);
    assert_eq!(
        std::fs::read(&plain).unwrap(),
        std::fs::read(&watched).unwrap()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn live_without_a_log_publishes_and_a_taken_port_is_bad_input() {
    let (mut child, url, stderr) = start(&[
        "run",
        "line",
        "--plant",
        "kinematic",
        "--live",
        "127.0.0.1:0",
        "--wait-client",
        "--rate",
        "max",
        "--no-log",
    ]);
    let port = url.rsplit(':').next().unwrap().to_string();
    // While it waits, its port is taken: a second server there is refused (exit 2).
    let taken = common::tracksim(&[
        "run",
        "line",
        "--no-log",
        "--live",
        &format!("127.0.0.1:{port}"),
    ]);
    assert_exit(&taken, 2);
    let (received, _) = watch(&url, &["/control"]);
    assert_eq!(child.wait().code(), Some(0), "{}", stderr.join().unwrap());
    let control = &received["/control"];
    assert!(!control.is_empty());
    for (_, payload) in control {
        let sample: Value = serde_json::from_slice(payload).unwrap();
        assert!(sample["t"].is_number(), "{sample}");
    }
    // --rate and --wait-client are --live's.
    assert_exit(
        &common::tracksim(&["run", "line", "--no-log", "--rate", "2"]),
        2,
    );
}

#[test]
fn a_run_waiting_for_a_client_that_never_comes_is_not_left_running() {
    // What a failing test leaves: a server waiting for a client. The guard kills it.
    let (child, _url, stderr) = start(&[
        "run",
        "line",
        "--plant",
        "kinematic",
        "--live",
        "127.0.0.1:0",
        "--wait-client",
        "--no-log",
    ]);
    let pid = child.0.id();
    assert!(Path::new(&format!("/proc/{pid}")).exists());
    drop(child);
    let _ = stderr.join();
    // Reaped: no process of that id is left (a zombie would still have its /proc entry).
    assert!(
        !Path::new(&format!("/proc/{pid}")).exists(),
        "tracksim {pid} survived"
    );
}
