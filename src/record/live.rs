//! `run --live`: the run published while it goes, over Foxglove's WebSocket protocol
//! (subprotocol `foxglove.sdk.v1`), by the `foxglove` crate's server, which the Foxglove app
//! connects to ("Open connection", `ws://127.0.0.1:8765`).
//!
//! The server publishes the log's own channels: every channel the sink declares is
//! declared here too, with the same topic, schema, message encoding and metadata, and
//! every message the sink writes is published with the same bytes and its simulated log
//! time. So the live view is the log, message for message, and the log is unchanged by it
//! (the messages are handed to the server after they are written). The server also
//! broadcasts the simulated time (its `time` capability), which Foxglove's clock follows.
//!
//! What a client misses is not sent again: a client that connects late sees no message of
//! the latched topics published before (`/tf_static`, the plan), and one that falls behind
//! loses its oldest queued messages (the server's backlog, 1024 a client). The log has all.

use super::error::RecordError;
use foxglove::websocket::{Capability, ChannelView, Client, ServerListener};
use foxglove::{ChannelBuilder, Context, PartialMetadata, RawChannel, Schema, WebSocketServer};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The address `--live` binds when none is given: loopback only, Foxglove's usual port.
pub const DEFAULT_ADDR: &str = "127.0.0.1:8765";

/// Simulated seconds between the batches handed to the live view (and between pacing
/// checks): 20 updates a second at `--rate 1`.
pub const LIVE_EVERY_S: f64 = 0.05;

/// How long `--wait-client` waits, after a client's first subscription, for no new one
/// before the run starts.
pub const SETTLE: Duration = Duration::from_millis(250);

/// Why the live view cannot start.
#[derive(Debug, thiserror::Error)]
pub enum LiveError {
    /// `--live ADDR` is not `host:port`.
    #[error("--live {0}: not an address host:port (e.g. 127.0.0.1:8765)")]
    BadAddress(String),
    /// The server could not start (the port is taken, say).
    #[error("--live {addr}: {reason}")]
    Server {
        /// The address asked for.
        addr: String,
        /// What the server said.
        reason: String,
    },
}

/// How fast the run goes while it is watched: `--rate R` × real time, or unpaced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rate {
    /// At most this many simulated seconds per second of wall time.
    Times(f64),
    /// As fast as it runs (`--rate max`).
    Max,
}

impl Default for Rate {
    /// Real time.
    fn default() -> Self {
        Rate::Times(1.0)
    }
}

impl std::str::FromStr for Rate {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if s == "max" {
            return Ok(Rate::Max);
        }
        match s.parse::<f64>() {
            Ok(r) if r.is_finite() && r > 0.0 => Ok(Rate::Times(r)),
            _ => Err(format!(
                "`{s}`: a rate is a number above 0 (× real time) or `max`"
            )),
        }
    }
}

/// Counts the subscriptions clients made: what `--wait-client` waits for.
struct Subscriptions(Arc<AtomicUsize>);

impl ServerListener for Subscriptions {
    fn on_subscribe(&self, _client: Client, _channel: ChannelView) {
        self.0.fetch_add(1, Ordering::Relaxed);
    }
}

/// A running live view: the server, and the context its channels live in (one per run,
/// so that nothing else in the process publishes to it).
pub struct Live {
    context: Arc<Context>,
    server: foxglove::WebSocketServerHandle,
    subscriptions: Arc<AtomicUsize>,
    port: u16,
    host: String,
    wait_client: bool,
}

impl Live {
    /// Starts the server on `addr` (`host:port`; port 0 picks a free one).
    pub fn start(addr: &str) -> Result<Self, LiveError> {
        let (host, port) = addr
            .rsplit_once(':')
            .and_then(|(h, p)| Some((h.trim_matches(['[', ']']), p.parse::<u16>().ok()?)))
            .filter(|(h, _)| !h.is_empty())
            .ok_or_else(|| LiveError::BadAddress(addr.to_string()))?;
        let context = Context::new();
        let subscriptions = Arc::new(AtomicUsize::new(0));
        let server = WebSocketServer::new()
            .name(format!("tracksim {}", env!("CARGO_PKG_VERSION")))
            .context(&context)
            .bind(host, port)
            .capabilities([Capability::Time])
            .listener(Arc::new(Subscriptions(subscriptions.clone())))
            .start_blocking()
            .map_err(|e| LiveError::Server {
                addr: addr.to_string(),
                reason: e.to_string(),
            })?;
        let port = server.port();
        Ok(Self {
            context,
            server,
            subscriptions,
            port,
            host: host.to_string(),
            wait_client: false,
        })
    }

    /// The URL a client connects to: `ws://host:port`.
    pub fn url(&self) -> String {
        if self.host.contains(':') {
            format!("ws://[{}]:{}", self.host, self.port)
        } else {
            format!("ws://{}:{}", self.host, self.port)
        }
    }

    /// The port it listens on.
    pub fn port(&self) -> u16 {
        self.port
    }

    /// A mirror of a log's channels onto this server, for the log's sink.
    pub fn mirror(&self) -> Mirror {
        Mirror {
            context: self.context.clone(),
            channels: BTreeMap::new(),
        }
    }

    /// With `wait`, the run starts only once a client has subscribed (`--wait-client`).
    pub fn waiting_for_client(self, wait: bool) -> Self {
        Self {
            wait_client: wait,
            ..self
        }
    }

    /// Before the run, once its channels are declared: if asked to, waits until a client
    /// has subscribed, and then until its subscriptions have settled (none new for
    /// [`SETTLE`]: a client subscribes to its topics one by one), or `stop` is set.
    pub fn wait_if_asked(&self, stop: Option<&AtomicBool>) {
        let stopped = || stop.is_some_and(|s| s.load(Ordering::Relaxed));
        if !self.wait_client {
            return;
        }
        while self.subscriptions.load(Ordering::Relaxed) == 0 && !stopped() {
            std::thread::sleep(Duration::from_millis(20));
        }
        let (mut seen, mut since) = (self.subscriptions.load(Ordering::Relaxed), Instant::now());
        while since.elapsed() < SETTLE && !stopped() {
            std::thread::sleep(Duration::from_millis(20));
            let now = self.subscriptions.load(Ordering::Relaxed);
            if now != seen {
                (seen, since) = (now, Instant::now());
            }
        }
    }

    /// Tells clients the simulated time, ns.
    pub fn broadcast_time(&self, ns: u64) {
        self.server.broadcast_time(ns);
    }

    /// Stops the server, letting clients be told so.
    pub fn stop(self) {
        self.server.stop().wait_blocking();
    }
}

/// Keeps a watched run at `rate` × real time: called every [`LIVE_EVERY_S`] of simulated
/// time, it sleeps until the wall clock has caught up, then broadcasts the time.
pub struct Pacer<'a> {
    live: &'a Live,
    rate: Rate,
    /// When simulated time 0 was, on the wall clock: set at the first call, so that the
    /// time spent starting (and waiting for a client) is not made up for by running fast.
    zero: Option<Instant>,
}

impl<'a> Pacer<'a> {
    /// Paces the run published on `live` at `rate`.
    pub fn new(live: &'a Live, rate: Rate) -> Self {
        Self {
            live,
            rate,
            zero: None,
        }
    }

    /// Simulated time `t_s` has been reached.
    pub fn at(&mut self, t_s: f64) {
        if let Rate::Times(rate) = self.rate {
            let due = Duration::from_secs_f64(t_s / rate);
            let now = Instant::now();
            let zero = *self.zero.get_or_insert(now.checked_sub(due).unwrap_or(now));
            if let Some(wait) = due.checked_sub(now - zero) {
                std::thread::sleep(wait);
            }
        }
        self.live.broadcast_time((t_s * 1e9).round() as u64);
    }
}

/// A log's channels on a live server, by the log's channel id; it lives with the sink on
/// the writer thread.
pub struct Mirror {
    context: Arc<Context>,
    channels: BTreeMap<u16, Arc<RawChannel>>,
}

impl Mirror {
    /// Declares log channel `id` on the server as the log declares it: `schema` is its
    /// schema's name, encoding and data.
    pub fn add(
        &mut self,
        id: u16,
        topic: &str,
        schema: (&str, &str, &[u8]),
        message_encoding: &str,
        metadata: &BTreeMap<String, String>,
    ) -> Result<(), RecordError> {
        let (name, encoding, data) = schema;
        let channel = ChannelBuilder::new(topic)
            .context(&self.context)
            .message_encoding(message_encoding)
            .schema(Schema::new(name, encoding, data.to_vec()))
            .metadata(metadata.clone())
            .build_raw()
            .map_err(|e| std::io::Error::other(format!("--live: {topic}: {e}")))?;
        self.channels.insert(id, channel);
        Ok(())
    }

    /// Publishes a message of log channel `id`, logged at simulated `time_ns`.
    pub fn publish(&self, id: u16, time_ns: u64, data: &[u8]) {
        if let Some(channel) = self.channels.get(&id) {
            channel.log_with_meta(
                data,
                PartialMetadata {
                    log_time: Some(time_ns),
                },
            );
        }
    }
}

/// What a log is written to when only the live view is wanted (`--live --no-log`): the
/// bytes go nowhere, the positions are kept (the MCAP writer seeks).
#[derive(Debug, Default)]
pub struct Discard {
    position: u64,
    length: u64,
}

impl std::io::Write for Discard {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.position += buf.len() as u64;
        self.length = self.length.max(self.position);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl std::io::Seek for Discard {
    fn seek(&mut self, to: std::io::SeekFrom) -> std::io::Result<u64> {
        let target = match to {
            std::io::SeekFrom::Start(n) => Some(n),
            std::io::SeekFrom::End(d) => self.length.checked_add_signed(d),
            std::io::SeekFrom::Current(d) => self.position.checked_add_signed(d),
        };
        self.position = target.ok_or_else(|| std::io::Error::other("seek before the start"))?;
        Ok(self.position)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rate_is_a_positive_number_or_max() {
        assert_eq!("2".parse::<Rate>(), Ok(Rate::Times(2.0)));
        assert_eq!("max".parse::<Rate>(), Ok(Rate::Max));
        for bad in ["0", "-1", "inf", "NaN", "fast"] {
            assert!(bad.parse::<Rate>().is_err(), "{bad}");
        }
    }

    #[test]
    fn an_address_needs_a_host_and_a_port() {
        for bad in ["8765", ":8765", "localhost", "127.0.0.1:http"] {
            assert!(
                matches!(Live::start(bad), Err(LiveError::BadAddress(_))),
                "{bad}"
            );
        }
    }
}
