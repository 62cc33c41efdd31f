//! The monitor's loop: Zenoh samples into the engine, what each step makes out to Zenoh, the
//! recording and the sinks, until it is told to stop; then everything is finished so that the
//! files are complete.
//!
//! One thread does all of it, in the order the samples came, so that nothing needs a lock and
//! the latency from the sample that completes a tick to its health on the wire is the engine's
//! work on that tick plus two `put`s (with header stamps a sample is sampled only after the
//! engine's reorder wait, [`super::engine::REORDER_WAIT_NS`]). It wakes at least every [`POLL`]
//! to let the clock complete ticks when nothing arrives and to see the stop flag.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use zenoh::Wait as _;

use super::LiveError;
use super::engine::{LiveSession, MAX_PAYLOAD_BYTES, Stamps, Stats, Step};
use super::graph::{self, Endpoint, Entities, Graph, Node};
use super::keys::{self, KeyFormat};
use super::publish;
use super::record::Recorder;
use super::session::{Connection, Inbox, Outbox};
use crate::analysis::Analysis;
use crate::profile::Profile;

/// The longest the loop sleeps.
pub const POLL: Duration = Duration::from_millis(20);

/// What to monitor and how.
#[derive(Debug, Clone)]
pub struct MonitorOptions {
    /// The profile: its topics, rate and constants.
    pub profile: Profile,
    /// Where to connect.
    pub connection: Connection,
    /// How topics are named on Zenoh.
    pub key_format: KeyFormat,
    /// The ROS domain (`rmw_zenoh` keys start with it).
    pub domain: u32,
    /// The monitor's node in the ROS graph (with `rmw_zenoh` keys: its liveliness tokens).
    pub node: Node,
    /// Which time messages are sampled at.
    pub stamps: Stamps,
    /// Record the messages sampled to this MCAP file.
    pub record: Option<PathBuf>,
    /// At the end, write the analysis to this CSV file, as `analyze --out x.csv` writes one
    /// (ending at T_comp when the goal was reached).
    pub csv: Option<PathBuf>,
    /// Stop by itself after this long (none: until the stop flag).
    pub duration: Option<Duration>,
    /// Seconds of ticks the session keeps ([`LiveSession::with_history`]); `csv` holds them.
    pub history_s: f64,
}

/// Something that takes each step's ticks as they come: the Rerun stream, a GUI's snapshots.
pub trait LiveSink {
    /// `step` completed on `analysis` (its ticks are `analysis`'s ticks `step.ticks`). An error
    /// stops the monitor: the output it feeds is gone.
    fn step(&mut self, analysis: &Analysis, step: &Step) -> Result<(), SinkError>;

    /// The monitor stops: flush what is held.
    fn finish(&mut self, _analysis: &Analysis) -> Result<(), SinkError> {
        Ok(())
    }
}

/// Why a live output could not take a step or finish. Without the `viz` feature no output can
/// fail (the snapshots only copy).
#[derive(Debug, thiserror::Error)]
pub enum SinkError {
    /// The layout could not be made or sent.
    #[cfg(feature = "viz")]
    #[error("sending the layout to Rerun: {0}")]
    Layout(#[from] crate::viz::VizError),
    /// A series could not be logged.
    #[cfg(feature = "viz")]
    #[error("logging to Rerun: {0}")]
    Log(#[from] rerun::RecordingStreamError),
    /// What was logged could not be flushed.
    #[cfg(feature = "viz")]
    #[error("flushing to Rerun: {0}")]
    Flush(#[from] rerun::sink::SinkFlushError),
}

/// The analysis so far as a GUI polls it: a copy taken at most every `every`, shared with
/// the GUI's thread ([`Snapshots::latest`]). The copy shares the ticks with the session until
/// the session's next step, which then copies them once: so the cost is one copy of the
/// ticks per snapshot, not per tick.
#[derive(Clone)]
pub struct Snapshots {
    latest: Arc<Mutex<Option<Arc<Analysis>>>>,
    every: Duration,
    last: Option<Instant>,
}

impl Snapshots {
    /// Snapshots at most every `every`.
    pub fn new(every: Duration) -> Self {
        Self { latest: Arc::new(Mutex::new(None)), every, last: None }
    }

    /// The latest snapshot, once the first tick is in. A poisoned lock (a panic elsewhere)
    /// still gives what it holds.
    pub fn latest(&self) -> Option<Arc<Analysis>> {
        self.latest.lock().unwrap_or_else(|e| e.into_inner()).clone()
    }
}

impl LiveSink for Snapshots {
    fn step(&mut self, analysis: &Analysis, step: &Step) -> Result<(), SinkError> {
        if step.ticks.is_empty() || self.last.is_some_and(|t| t.elapsed() < self.every) {
            return Ok(());
        }
        self.last = Some(Instant::now());
        *self.latest.lock().unwrap_or_else(|e| e.into_inner()) = Some(Arc::new(analysis.clone()));
        Ok(())
    }

    fn finish(&mut self, analysis: &Analysis) -> Result<(), SinkError> {
        *self.latest.lock().unwrap_or_else(|e| e.into_inner()) = Some(Arc::new(analysis.clone()));
        Ok(())
    }
}

/// What a monitor run did.
#[derive(Debug, Clone)]
pub struct MonitorReport {
    /// The engine's counts.
    pub stats: Stats,
    /// Samples dropped because the engine fell behind.
    pub dropped: u64,
    /// Messages published.
    pub published: u64,
    /// Messages recorded, with `--record`.
    pub recorded: Option<u64>,
    /// The analysis at the end (open-ended).
    pub analysis: Analysis,
}

/// The wall clock as nanoseconds since the epoch, never going back: the epoch time at the
/// start plus a monotonic clock since.
struct Clock {
    epoch_ns: u64,
    start: Instant,
}

impl Clock {
    fn new() -> Self {
        let epoch_ns = SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_nanos() as u64);
        Self { epoch_ns, start: Instant::now() }
    }

    fn now_ns(&self) -> u64 {
        self.epoch_ns.saturating_add(self.start.elapsed().as_nanos() as u64)
    }
}

/// Everything a step goes out to.
struct Outputs<'a, 'b> {
    outbox: Outbox,
    recorder: Option<Recorder>,
    sinks: &'a mut [&'b mut dyn LiveSink],
    published: u64,
}

impl Outputs<'_, '_> {
    /// Records the messages `step` sampled, then publishes what it made.
    fn step(&mut self, live: &LiveSession, step: &Step, now_ns: u64) -> Result<(), LiveError> {
        if let Some(recorder) = &mut self.recorder {
            for m in &step.messages {
                recorder.write(&m.topic, m.ty, m.time_ns, &m.payload)?;
            }
        }
        self.publish(live, step, now_ns)
    }

    fn publish(&mut self, live: &LiveSession, step: &Step, now_ns: u64) -> Result<(), LiveError> {
        if step.ticks.is_empty() && step.diagnostics.is_empty() {
            return Ok(());
        }
        for message in publish::messages(live.analysis(), step) {
            self.outbox.put(message.topic, message.payload, now_ns)?;
            self.published += 1;
        }
        for sink in self.sinks.iter_mut() {
            sink.step(live.analysis(), step)?;
        }
        Ok(())
    }
}

/// Runs the monitor until `stop` is set (or `options.duration` has passed): warnings go to
/// `warn` as they come (rate-limited). The recording, the CSV and the sinks are finished
/// before it returns, also when a sink or the recording fails midway.
pub fn run(
    options: &MonitorOptions,
    stop: &AtomicBool,
    sinks: &mut [&mut dyn LiveSink],
    warn: &mut dyn FnMut(&str),
) -> Result<MonitorReport, LiveError> {
    let clock = Clock::new();
    let started = Instant::now();
    let mut live = LiveSession::new(&options.profile, options.stamps).with_history(options.history_s);
    let Some(session) = options.connection.open_until(stop, warn)? else {
        // Stopped before any router answered: nothing came, and the files say so.
        if let Some(path) = &options.csv {
            write_csv(live.analysis(), path)?;
        }
        for sink in sinks.iter_mut() {
            sink.finish(live.analysis())?;
        }
        let analysis = live.snapshot();
        return Ok(MonitorReport { stats: live.stats(), dropped: 0, published: 0, recorded: None, analysis });
    };
    let (format, domain) = (options.key_format, options.domain);
    let subscriptions: Vec<String> =
        live.topics().iter().map(|t| keys::subscription(format, domain, t)).collect();
    let inbox = Inbox::subscribe(&session, &subscriptions)?;
    let publications: Vec<String> =
        publish::TOPICS.iter().map(|(t, ty)| keys::publication(format, domain, t, ty)).collect();
    // With `rmw_zenoh` the monitor is a node in the graph, and each publisher's GID is the hash
    // of its token; the bridge's keys have no graph of this kind.
    let entities = (format == KeyFormat::RmwZenoh).then(|| graph_entities(options, &live, &session));
    let gids: Vec<[u8; 16]> =
        entities.iter().flat_map(|e| e.publishers.iter().map(|t| graph::gid(t))).collect();
    let outbox = Outbox::declare(&session, &publications, &gids)?;
    let graph = entities.as_ref().map(|e| Graph::declare(&session, e)).transpose()?;
    let recorder = options.record.as_deref().map(Recorder::create).transpose()?;
    let mut out = Outputs { outbox, recorder, sinks, published: 0 };
    let mut dropped_seen = 0;
    let mut dropped_warned_ns = 0u64;
    let result = (|| -> Result<(), LiveError> {
        loop {
            if stop.load(Ordering::Relaxed) || options.duration.is_some_and(|d| started.elapsed() >= d) {
                return Ok(());
            }
            // Wake for the next tick when the clock completes it (receive times), else poll.
            let wait = match (options.stamps, live.next_tick_ns()) {
                (Stamps::Receive, Some(t)) => {
                    Duration::from_nanos(t.saturating_sub(clock.now_ns()).saturating_add(1)).min(POLL)
                }
                _ => POLL,
            };
            let mut next = inbox.recv_timeout(wait);
            while let Some(incoming) = next {
                let now = clock.now_ns();
                let key = keys::parse(format, domain, &incoming.key);
                let topic = key.as_ref().map_or(incoming.key.as_str(), |k| k.topic.as_str());
                let type_name = key.as_ref().and_then(|k| k.type_name.as_deref());
                let step = if incoming.size > MAX_PAYLOAD_BYTES {
                    live.refuse_oversize(topic, incoming.size, now)
                } else {
                    live.offer(topic, type_name, now, &incoming.payload)
                };
                out.step(&live, &step, clock.now_ns())?;
                for w in live.take_warnings() {
                    warn(&w);
                }
                next = inbox.try_recv();
                if stop.load(Ordering::Relaxed) {
                    break;
                }
            }
            let now = clock.now_ns();
            let step = live.advance(now);
            out.step(&live, &step, now)?;
            let dropped = inbox.dropped();
            if dropped > dropped_seen
                && now.saturating_sub(dropped_warned_ns) >= super::engine::WARNING_INTERVAL_NS
            {
                warn(&format!(
                    "warning: {} sample(s) dropped: they came faster than the monitor takes them",
                    dropped - dropped_seen
                ));
                (dropped_seen, dropped_warned_ns) = (dropped, now);
            }
            for w in live.take_warnings() {
                warn(&w);
            }
        }
    })();
    // Finish whatever happened: the recording and the sinks must be complete files.
    let now = clock.now_ns();
    let last = live.finish();
    let published = out.step(&live, &last, now);
    let recorded = out.recorder.take().map(Recorder::finish).transpose();
    let mut sink_result = Ok(());
    for sink in out.sinks.iter_mut() {
        if let Err(e) = sink.finish(live.analysis()) {
            sink_result = Err(LiveError::Sink(e));
        }
    }
    let csv = match &options.csv {
        Some(path) => write_csv(live.analysis(), path),
        None => Ok(()),
    };
    let dropped = inbox.dropped();
    drop(inbox);
    if let Some(graph) = graph {
        graph.undeclare();
    }
    // Closing tells the peers at once rather than when their lease runs out.
    let _ = session.close().wait();
    result?;
    published?;
    let recorded = recorded?;
    sink_result?;
    csv?;
    Ok(MonitorReport {
        stats: live.stats(),
        dropped,
        published: out.published,
        recorded,
        analysis: live.snapshot(),
    })
}

/// The monitor's node with its three publishers and a subscription per profile topic (of the
/// type the profile's first role on it reads), named as `rmw_zenoh` names them.
fn graph_entities(options: &MonitorOptions, live: &LiveSession, session: &zenoh::Session) -> Entities {
    let endpoint = |topic: &str, ros_type: &str, qos| Endpoint {
        topic: topic.to_owned(),
        ros_type: ros_type.to_owned(),
        type_hash: keys::type_hash(ros_type).unwrap_or_else(|| "TypeHashNotSupported".to_owned()),
        qos,
    };
    let publishers: Vec<Endpoint> = publish::TOPICS
        .iter()
        .map(|(topic, ty)| {
            let qos = match *topic {
                publish::DIAGNOSTICS_TOPIC | publish::ALARM_TOPIC => graph::DIAGNOSTICS_QOS,
                _ => graph::HEALTH_QOS,
            };
            endpoint(topic, ty, qos)
        })
        .collect();
    let subscriptions: Vec<Endpoint> = live
        .topics()
        .iter()
        .filter_map(|t| live.default_type(t).map(|ty| endpoint(t, ty.ros2_name(), graph::SUBSCRIPTION_QOS)))
        .collect();
    Entities::new(options.domain, &session.zid().to_string(), &options.node, &publishers, &subscriptions)
}

/// The analysis as `analyze --out x.csv` writes it: cut at T_comp when the goal was reached.
fn write_csv(analysis: &Analysis, path: &std::path::Path) -> Result<(), LiveError> {
    let err = |source| LiveError::Csv { path: path.to_owned(), source };
    let closed = analysis.clone().with_open_end(false);
    let mut file = std::io::BufWriter::new(std::fs::File::create(path).map_err(err)?);
    crate::report::write_csv(&closed, &mut file).map_err(err)?;
    std::io::Write::flush(&mut file).map_err(err)
}
