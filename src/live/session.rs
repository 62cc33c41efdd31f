//! The Zenoh side: a session opened as asked, subscribers that hand each sample to the engine's
//! thread, and publishers for what goes back.
//!
//! The model. Zenoh calls a subscriber's callback on its own threads; the callback only copies
//! the key and the payload (refusing a payload over [`MAX_PAYLOAD_BYTES`] without copying it)
//! into a bounded queue ([`QUEUE`] messages and [`QUEUE_BYTES`] of payload), so that a burst can
//! neither block Zenoh nor grow memory without bound: past either the sample is dropped and
//! counted ([`Inbox::dropped`]). Zenoh itself reassembles no message over [`MAX_MESSAGE_BYTES`]. The
//! engine's thread takes them in order ([`Inbox::recv_timeout`]) and publishes from there.
//!
//! How it connects ([`Mode`]). `rmw_zenoh` runs a router on each host for discovery and
//! host-to-host traffic, and its nodes are peers that listen on `tcp/localhost:0` and talk to
//! each other directly. A process on another machine reaches the robot's topics through that
//! router; as a *peer* it would depend on the router forwarding between peers
//! (`peers_failover_brokering`, whose default has changed between releases), as a *client* it
//! does not: the router serves its clients whatever that setting. So the monitor is a client of
//! the router it is told (`--connect`, `tcp/<robot>:7447`, the port `rmw_zenoh`'s router and
//! `zenoh-bridge-ros2dds` listen on) by default, and a peer that listens on loopback as
//! `rmw_zenoh`'s nodes do with `--mode peer` (on the robot itself); multicast scouting is off
//! either way, and a client has gossip off too, so that it talks to that router alone (a peer
//! keeps gossip, which is how it reaches the robot's nodes listening on loopback). Or it is what a Zenoh
//! configuration file says (`--zenoh-config`).
//!
//! A router that is not there yet is waited for ([`Connection::open_until`]: the session is
//! opened again every [`RETRY`] until one answers or the monitor is stopped); once connected,
//! Zenoh itself reconnects when the router goes and comes back (a robot that restarts), and the
//! subscriptions and graph tokens are declared to it again.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::time::Duration;

use zenoh::Wait as _;

use super::LiveError;
use super::engine::MAX_PAYLOAD_BYTES;

/// Samples the queue between Zenoh and the engine holds at most: at 20× real time the Husky's
/// five topics make about 6 000 messages a second, so this is a second and a half of that.
pub const QUEUE: usize = 8192;

/// Payload bytes the queue holds at most, whatever the messages' count: past it a sample is
/// dropped and counted, as past [`QUEUE`]. 8 192 full-size LaserScans of 100 000 beams (400 kB
/// each) would be 3 GiB; this is 40 such scans, or a few seconds of the Husky at 20×.
pub const QUEUE_BYTES: usize = 16 * 1024 * 1024;

/// The largest message Zenoh reassembles for this session (`transport/link/rx/max_message_size`,
/// 1 GiB by default): twice [`MAX_PAYLOAD_BYTES`], so that a payload just over the limit still
/// reaches the subscriber to be counted and warned of, and none far over it is ever held.
pub const MAX_MESSAGE_BYTES: usize = 2 * MAX_PAYLOAD_BYTES;

/// Between two attempts to reach a router that does not answer.
pub const RETRY: Duration = Duration::from_secs(1);

/// The endpoint a peer listens on when none is given: loopback, any port, as `rmw_zenoh`'s nodes
/// listen (`tcp/localhost:0`), so that the robot's nodes on this machine connect to it directly.
pub const PEER_LISTEN: &str = "tcp/127.0.0.1:0";

/// The Zenoh mode of the monitor's session.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Mode {
    /// A client of the router it connects to: from another machine (the default; works whatever
    /// the router's `peers_failover_brokering`).
    #[default]
    Client,
    /// A peer beside the robot's nodes, as `rmw_zenoh`'s nodes are: on the robot itself. It
    /// listens on loopback, any port (`tcp/127.0.0.1:0`), unless told otherwise.
    Peer,
}

impl Mode {
    fn name(self) -> &'static str {
        match self {
            Self::Client => "client",
            Self::Peer => "peer",
        }
    }
}

/// Where the session connects, and how.
#[derive(Debug, Clone, Default)]
pub struct Connection {
    /// Client or peer (ignored with a configuration file, which says its own).
    pub mode: Mode,
    /// Endpoints to connect to (`tcp/192.0.2.7:7447`).
    pub connect: Vec<String>,
    /// Endpoints to listen on (a peer's: [`PEER_LISTEN`] when none; a client listens nowhere).
    pub listen: Vec<String>,
    /// A Zenoh configuration file (JSON5) to start from instead of the defaults above.
    pub config: Option<PathBuf>,
}

impl Connection {
    /// The Zenoh configuration: the file's, or the [`Mode`]'s with multicast scouting off; then
    /// the endpoints given (added to the file's).
    pub fn config(&self) -> Result<zenoh::Config, LiveError> {
        let bad = |what: &str, e: &dyn std::fmt::Display| LiveError::Config {
            path: self.config.clone(),
            reason: format!("{what}: {e}"),
        };
        let mut config = match &self.config {
            Some(path) => zenoh::Config::from_file(path).map_err(|e| bad("reading it", &e))?,
            None => {
                let mut c = zenoh::Config::default();
                c.insert_json5("mode", &format!("\"{}\"", self.mode.name())).map_err(|e| bad("mode", &e))?;
                c.insert_json5("scouting/multicast/enabled", "false").map_err(|e| bad("scouting", &e))?;
                // A client talks to the router it is told and nothing else: no gossip, so no
                // session to an address some other node advertises. A peer keeps gossip, as
                // rmw_zenoh's nodes do, to reach the robot's nodes on this host directly.
                if self.mode == Mode::Client {
                    c.insert_json5("scouting/gossip/enabled", "false").map_err(|e| bad("gossip", &e))?;
                }
                let listen = match self.mode {
                    Mode::Peer if self.listen.is_empty() => format!("[\"{PEER_LISTEN}\"]"),
                    _ => "[]".to_owned(),
                };
                c.insert_json5("listen/endpoints", &listen).map_err(|e| bad("listen", &e))?;
                // Each attempt to reach the router is bounded, so that a router not there yet
                // is retried by `open_until`, which sees the stop flag in between.
                let timeout = RETRY.as_millis().to_string();
                c.insert_json5("connect/timeout_ms", &timeout).map_err(|e| bad("connect", &e))?;
                c
            }
        };
        let list = |v: &[String]| serde_json::to_string(v).unwrap_or_else(|_| "[]".into());
        if !self.connect.is_empty() {
            config
                .insert_json5("connect/endpoints", &list(&self.connect))
                .map_err(|e| bad("--connect", &e))?;
        }
        if !self.listen.is_empty() {
            config.insert_json5("listen/endpoints", &list(&self.listen)).map_err(|e| bad("listen", &e))?;
        }
        config
            .insert_json5("transport/link/rx/max_message_size", &MAX_MESSAGE_BYTES.to_string())
            .map_err(|e| bad("max_message_size", &e))?;
        Ok(config)
    }

    /// Opens the session.
    pub fn open(&self) -> Result<zenoh::Session, LiveError> {
        let config = self.config()?;
        zenoh::open(config).wait().map_err(|e| LiveError::Zenoh {
            what: format!("opening the session (connect {:?})", self.connect),
            reason: e.to_string(),
        })
    }

    /// Opens the session, trying again every [`RETRY`] while no router answers (a robot not up
    /// yet) until `stop` is set: `None` then. `waiting` is told once, with Zenoh's reason, that
    /// it waits. A bad configuration fails at once.
    pub fn open_until(
        &self,
        stop: &AtomicBool,
        waiting: &mut dyn FnMut(&str),
    ) -> Result<Option<zenoh::Session>, LiveError> {
        let mut told = false;
        loop {
            let config = self.config()?;
            let started = std::time::Instant::now();
            match zenoh::open(config).wait() {
                Ok(session) => return Ok(Some(session)),
                Err(e) => {
                    if !told {
                        waiting(&format!(
                            "waiting for a Zenoh router at {}: {e}; retrying every {} s",
                            self.connect.join(", "),
                            RETRY.as_secs()
                        ));
                        told = true;
                    }
                }
            }
            // An attempt refused at once (nothing listening) waits out the period here.
            let until = started + RETRY;
            while std::time::Instant::now() < until {
                if stop.load(Ordering::Relaxed) {
                    return Ok(None);
                }
                std::thread::sleep(Duration::from_millis(20));
            }
            if stop.load(Ordering::Relaxed) {
                return Ok(None);
            }
        }
    }
}

/// One sample as the callback copied it.
#[derive(Debug, Clone)]
pub struct Incoming {
    /// Its key expression.
    pub key: String,
    /// Its payload; empty when it was over [`MAX_PAYLOAD_BYTES`] (then `size` says how large).
    pub payload: Vec<u8>,
    /// The payload's size, bytes.
    pub size: usize,
}

/// The subscribers and the queue they fill.
pub struct Inbox {
    rx: Receiver<Incoming>,
    dropped: Arc<AtomicU64>,
    /// Payload bytes in the queue ([`QUEUE_BYTES`] at most).
    queued_bytes: Arc<AtomicUsize>,
    _subscribers: Vec<zenoh::pubsub::Subscriber<()>>,
}

impl Inbox {
    /// Subscribes `session` to `keys`.
    pub fn subscribe(session: &zenoh::Session, keys: &[String]) -> Result<Self, LiveError> {
        let (tx, rx) = sync_channel::<Incoming>(QUEUE);
        let dropped = Arc::new(AtomicU64::new(0));
        let queued_bytes = Arc::new(AtomicUsize::new(0));
        let mut subscribers = Vec::new();
        for key in keys {
            let (tx, dropped): (SyncSender<Incoming>, _) = (tx.clone(), Arc::clone(&dropped));
            let queued = Arc::clone(&queued_bytes);
            let subscriber = session
                .declare_subscriber(key.clone())
                .callback(move |sample| {
                    let size = sample.payload().len();
                    let payload = if size > MAX_PAYLOAD_BYTES {
                        Vec::new()
                    } else {
                        sample.payload().to_bytes().into_owned()
                    };
                    // Reserve the bytes first, so that callbacks on several Zenoh threads
                    // cannot together pass the bound.
                    let bytes = payload.len();
                    if queued.fetch_add(bytes, Ordering::AcqRel).saturating_add(bytes) > QUEUE_BYTES {
                        queued.fetch_sub(bytes, Ordering::AcqRel);
                        dropped.fetch_add(1, Ordering::Relaxed);
                        return;
                    }
                    let incoming = Incoming { key: sample.key_expr().as_str().to_owned(), payload, size };
                    if let Err(TrySendError::Full(_) | TrySendError::Disconnected(_)) = tx.try_send(incoming)
                    {
                        queued.fetch_sub(bytes, Ordering::AcqRel);
                        dropped.fetch_add(1, Ordering::Relaxed);
                    }
                })
                .wait()
                .map_err(|e| LiveError::Zenoh {
                    what: format!("subscribing to {key}"),
                    reason: e.to_string(),
                })?;
            subscribers.push(subscriber);
        }
        Ok(Self { rx, dropped, queued_bytes, _subscribers: subscribers })
    }

    /// The next sample, waiting at most `timeout`; `None` when none came.
    pub fn recv_timeout(&self, timeout: Duration) -> Option<Incoming> {
        self.rx.recv_timeout(timeout).ok().map(|i| self.taken(i))
    }

    /// A sample already waiting, if any.
    pub fn try_recv(&self) -> Option<Incoming> {
        self.rx.try_recv().ok().map(|i| self.taken(i))
    }

    fn taken(&self, incoming: Incoming) -> Incoming {
        self.queued_bytes.fetch_sub(incoming.payload.len(), Ordering::AcqRel);
        incoming
    }

    /// Samples dropped so far because the queue was full.
    pub fn dropped(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }
}

/// One publisher of what goes back, with what `rmw_zenoh`'s attachment needs: its own sequence
/// number (the last one sent; the first sample carries 1) and its own GID.
struct Outgoing {
    publisher: zenoh::pubsub::Publisher<'static>,
    sequence: i64,
    gid: Option<[u8; 16]>,
}

/// The publishers of what goes back, one per topic.
pub struct Outbox {
    publishers: Vec<Outgoing>,
}

impl Outbox {
    /// Declares a publisher on each key, in order. `gids`: with `rmw_zenoh`, each publisher's
    /// GID (one per key), and its samples carry the attachment; empty: no attachment.
    pub fn declare(session: &zenoh::Session, keys: &[String], gids: &[[u8; 16]]) -> Result<Self, LiveError> {
        let mut publishers = Vec::new();
        for (i, key) in keys.iter().enumerate() {
            let publisher = session
                .declare_publisher(key.clone())
                .wait()
                .map_err(|e| LiveError::Zenoh { what: format!("declaring {key}"), reason: e.to_string() })?;
            publishers.push(Outgoing { publisher, sequence: 0, gid: gids.get(i).copied() });
        }
        Ok(Self { publishers })
    }

    /// Publishes `payload` on the `index`-th key, sent at `time_ns` (the wall clock).
    pub fn put(&mut self, index: usize, payload: Vec<u8>, time_ns: u64) -> Result<(), LiveError> {
        let Some(out) = self.publishers.get_mut(index) else { return Ok(()) };
        let put = out.publisher.put(payload);
        let result = match out.gid {
            Some(gid) => {
                // A subscriber counts a gap in one publisher's numbers as a lost message: each
                // publisher counts its own samples, from 1.
                out.sequence += 1;
                let timestamp_ns = i64::try_from(time_ns).unwrap_or(i64::MAX);
                put.attachment(rmw_attachment(out.sequence, timestamp_ns, &gid)).wait()
            }
            None => put.wait(),
        };
        result.map_err(|e| LiveError::Zenoh { what: "publishing".into(), reason: e.to_string() })
    }
}

/// The attachment `rmw_zenoh` (0.2.4 and later) puts on every sample, as its Zenoh serializer
/// lays it out, 33 bytes: the sequence number and the source timestamp (ns since the epoch) as
/// little-endian `int64`, then the 16-byte GID as a sequence (its length as a LEB128 integer,
/// one byte for 16, then the bytes).
pub fn rmw_attachment(sequence: i64, timestamp_ns: i64, gid: &[u8; 16]) -> Vec<u8> {
    let mut out = Vec::with_capacity(33);
    out.extend_from_slice(&sequence.to_le_bytes());
    out.extend_from_slice(&timestamp_ns.to_le_bytes());
    out.push(16);
    out.extend_from_slice(gid);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn connection(mode: Mode) -> Connection {
        Connection { mode, connect: vec!["tcp/127.0.0.1:7447".into()], listen: Vec::new(), config: None }
    }

    /// A configuration value as JSON, by its path.
    fn get(config: &zenoh::Config, key: &str) -> String {
        config.get_json(key).unwrap_or_else(|e| panic!("{key}: {e}"))
    }

    #[test]
    fn a_client_has_no_gossip_and_either_mode_bounds_the_message_size() {
        let client = connection(Mode::Client).config().expect("client config");
        assert_eq!(get(&client, "mode"), "\"client\"");
        assert_eq!(get(&client, "scouting/gossip/enabled"), "false");
        assert_eq!(get(&client, "scouting/multicast/enabled"), "false");
        assert_eq!(get(&client, "transport/link/rx/max_message_size"), MAX_MESSAGE_BYTES.to_string());
        assert_eq!(get(&client, "connect/endpoints"), "[\"tcp/127.0.0.1:7447\"]");
        let peer = connection(Mode::Peer).config().expect("peer config");
        assert_eq!(get(&peer, "mode"), "\"peer\"");
        // Left at Zenoh's default (on).
        assert_ne!(get(&peer, "scouting/gossip/enabled"), "false");
        assert_eq!(get(&peer, "listen/endpoints"), format!("[\"{PEER_LISTEN}\"]"));
        assert_eq!(get(&peer, "transport/link/rx/max_message_size"), MAX_MESSAGE_BYTES.to_string());
    }
}
