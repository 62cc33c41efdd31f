//! The live engine: messages in, one at a time, and the analysis kept up to date with them, with
//! no transport in it (the monitor feeds it from Zenoh, the benchmark and the tests by hand).
//!
//! The model. A [`LiveSession`] holds a [`LiveSampler`] and an open-ended [`Analysis`] of the
//! ticks so far. Each message is timed (its receive time, or its header stamp with
//! [`Stamps::Header`]), sampled as `analyze` samples a recording, and when it completes ticks
//! (it is past them) the analysis computes those ticks alone ([`Analysis::extend`]); so the same
//! messages give the same numbers as `analyze` on a recording of them. Time passing with no
//! message completes ticks too ([`LiveSession::advance`]): a robot gone silent still has ticks,
//! on which its inputs are silent and the diagnostics STALE.
//!
//! With header stamps a message is held until the newest stamp is [`REORDER_WINDOW_NS`] past
//! its own and it has waited [`REORDER_WAIT_NS`], and the held ones are sampled in stamp order: a robot's nodes publish from
//! sessions of their own, so that messages of different topics arrive out of order, and the
//! same messages must give the same ticks however they were interleaved on the way.
//!
//! Each step says which ticks are new and which diagnostics are due: one array a second of the
//! stream's time from tick 0, carrying the latest tick at or before it, as the MCAP export
//! writes them ([`crate::export::mcap`]).
//!
//! Nothing a message holds can stop the session: a payload that does not decode, a type that
//! does not fit its topic, a time that runs backwards or a payload too large is counted in
//! [`Stats`] and reported through a rate-limited warning ([`LiveSession::take_warnings`]).
//!
//! A session keeps a bounded history ([`LiveSession::with_history`], an hour by default): once
//! it holds a quarter more, the oldest ticks are let go and the analysis is computed anew over
//! those kept. No vital looks back further than [`MIN_HISTORY_S`], so the ticks still to come
//! get the numbers they would have had; memory stays that of the history, and the grid never
//! fills, however long the robot runs.
//!
//! A GUI polls a session through [`LiveSession::analysis`] (a borrow, between two messages) or
//! [`LiveSession::snapshot`] (a copy that shares nothing with the session once the session goes
//! on: the ticks are copied on the session's next step, once per snapshot).
//!
//! Over 600 lines: one session's state (the ticks, the analysis, the history it keeps and lets
//! go) and the single path each message takes through it.

use std::collections::HashMap;
use std::ops::Range;
use std::sync::Arc;

use crate::analysis::Analysis;
use crate::export::mcap::DIAGNOSTICS_PERIOD_NS;
use crate::profile::Profile;
use crate::recording::RosType;
use crate::sampling::{LiveSampler, Outcome};

/// Largest payload taken, bytes: a LaserScan of 100 000 beams is 400 kB; anything near this is
/// not a message the vitals read, and refusing it bounds what one message can make us hold.
pub const MAX_PAYLOAD_BYTES: usize = 16 * 1024 * 1024;

/// Between two warnings of one kind on one topic, nanoseconds of the wall clock: the first is
/// printed at once, the next ones at most this often, each saying how many it stands for.
pub const WARNING_INTERVAL_NS: u64 = 5_000_000_000;

/// With header stamps, how far behind the stream's estimated time the clock completes ticks
/// when no message does, nanoseconds: a message stamped before a tick that arrives within this
/// is still sampled in it.
pub const HEADER_LATENESS_NS: u64 = 1_000_000_000;

/// With header stamps, how long a message waits, ns of the stream's time, for the older ones of
/// other topics before it is sampled: a robot's nodes publish from sessions (processes) of their
/// own, so messages of different topics arrive out of their stamps' order, and a tick sampled
/// on the first message past it would miss one stamped before it that comes a moment later.
/// Messages are sampled in stamp order once the newest stamp is this far past theirs (or the
/// clock is, [`LiveSession::advance`]) and they have waited [`REORDER_WAIT_NS`]; the clock never
/// completes a tick a held message belongs to.
pub const REORDER_WINDOW_NS: u64 = HEADER_LATENESS_NS;

/// With header stamps, how long a message waits at least, ns of the wall clock, before it is
/// sampled: the skew between the robot's sessions is a matter of the wall clock (a loaded
/// machine, a busy link), which a stream played faster than real time shrinks in stamp time.
pub const REORDER_WAIT_NS: u64 = 1_000_000_000;

/// Messages held for reordering at most; past it (a burst, or a stream far behind its stamps)
/// the oldest are sampled at once.
pub const MAX_HELD: usize = 65_536;

/// Payload bytes held for reordering at most, as [`MAX_HELD`].
pub const MAX_HELD_BYTES: usize = 64 * 1024 * 1024;

/// With header stamps, how far ahead of the stream's time (the clock less the latest message's
/// delay) a stamp may be, nanoseconds; one further is refused.
pub const MAX_AHEAD_NS: u64 = 60_000_000_000;

/// History a session keeps by default, seconds of ticks: what `tune --live` shows and what a
/// `monitor` holds. Past it (by a quarter) the oldest ticks are let go ([`LiveSession::with_history`]).
pub const DEFAULT_HISTORY_S: f64 = 3600.0;

/// The least history a session keeps, seconds: far more than any vital looks back for the
/// ticks to come (the goal-progress lag and filter, the IMU window, the health window), and
/// long enough that a stall or a drift older than it has saturated its P (velocity's P is 0.99
/// after 5.6 s, localisation's 1 after 5 s with the paper's constants).
pub const MIN_HISTORY_S: f64 = 120.0;

/// Which time a message is sampled at.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Stamps {
    /// When the monitor takes it (the wall clock, nanoseconds since the epoch).
    #[default]
    Receive,
    /// Its `header.stamp`: the robot's clock, as a recording's header times; reproducible, so
    /// the same messages give the same ticks however they travel.
    Header,
}

/// What the session has seen, by kind.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    /// Messages offered.
    pub received: u64,
    /// Messages sampled.
    pub used: u64,
    /// Skipped: the payload does not decode as its type (or has no header stamp to time it by).
    pub undecodable: u64,
    /// Skipped: the key names a type the topic's inputs do not accept.
    pub wrong_type: u64,
    /// Skipped: older than the topic's message before.
    pub backwards: u64,
    /// Skipped: larger than [`MAX_PAYLOAD_BYTES`].
    pub oversize: u64,
    /// Skipped: a topic the profile does not map.
    pub unmapped: u64,
    /// Skipped: the tick grid is full.
    pub full: u64,
}

/// What one step of the session made.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Step {
    /// The ticks completed in this step.
    pub ticks: Range<usize>,
    /// The diagnostics due: (publish time on the stream's clock, ns; the tick it carries).
    pub diagnostics: Vec<(u64, usize)>,
    /// The messages that reached the sampler in this step (whether or not they decoded), in the
    /// order sampled: what `--record` writes. With header stamps they are the held ones whose
    /// turn came ([`REORDER_WINDOW_NS`]), not necessarily the one just offered.
    pub messages: Vec<Sampled>,
}

/// A message as it reached the sampler.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Sampled {
    /// Its topic, as the profile names it.
    pub topic: String,
    /// Its type.
    pub ty: RosType,
    /// The log time it was taken as, ns.
    pub time_ns: u64,
    /// Its CDR payload.
    pub payload: Vec<u8>,
}

/// A message waiting for its turn (header stamps): ordered by stamp, then by arrival.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Held {
    time_ns: u64,
    arrival: u64,
    index: usize,
    ty: RosType,
    receive_ns: u64,
    payload: Vec<u8>,
}

impl Ord for Held {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        // Reversed: `BinaryHeap` is a max-heap, and the oldest goes first.
        (other.time_ns, other.arrival).cmp(&(self.time_ns, self.arrival))
    }
}

impl PartialOrd for Held {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

/// The kinds of warning, each rate-limited per topic.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum WarnKind {
    Undecodable,
    NoStamp,
    WrongType,
    Backwards,
    Oversize,
    Unmapped,
    Full,
}

/// Rate-limited warnings, by kind and topic. The topics are the profile's (a key naming another
/// is counted under one entry), so the table stays small whatever arrives.
#[derive(Debug, Default, Clone)]
struct Warnings {
    last: HashMap<(WarnKind, Option<usize>), (u64, u64)>,
    out: Vec<String>,
}

impl Warnings {
    fn warn(&mut self, kind: WarnKind, topic: Option<usize>, now_ns: u64, text: impl FnOnce() -> String) {
        let entry = self.last.entry((kind, topic)).or_insert((0, u64::MAX));
        let (last_ns, suppressed) = entry;
        if *suppressed == u64::MAX || now_ns.saturating_sub(*last_ns) >= WARNING_INTERVAL_NS {
            let more = match *suppressed {
                u64::MAX | 0 => String::new(),
                n => format!(" ({n} more like it since the last warning)"),
            };
            self.out.push(format!("{}{more}", text()));
            *entry = (now_ns, 0);
        } else {
            *suppressed += 1;
        }
    }
}

/// A live analysis: the profile's inputs sampled as messages arrive, and every vital, the
/// health and the adverse events computed tick by tick (see the module doc). A clone shares
/// the ticks until either goes on, which then copies them once.
#[derive(Clone)]
pub struct LiveSession {
    sampler: LiveSampler,
    analysis: Analysis,
    stamps: Stamps,
    topics: Vec<String>,
    /// Receive time minus stamp of the latest message, with header stamps.
    offset_ns: Option<i128>,
    /// Stream time of the latest sampled message.
    last_message_ns: Option<u64>,
    /// With header stamps, the messages waiting for their turn, and the newest stamp offered.
    held: std::collections::BinaryHeap<Held>,
    held_bytes: usize,
    newest_ns: Option<u64>,
    arrivals: u64,
    /// Diagnostics are due every [`DIAGNOSTICS_PERIOD_NS`] from the first tick's time (which a
    /// rebase does not move): that time, and how many have been made.
    diagnostics_origin_ns: Option<u64>,
    next_diagnostics: u64,
    /// Ticks kept ([`LiveSession::with_history`]), and the ticks let go so far.
    history_ticks: usize,
    dropped_ticks: u64,
    stats: Stats,
    warnings: Warnings,
}

impl LiveSession {
    /// A session for `profile`'s topics, timing messages by `stamps`.
    pub fn new(profile: &Profile, stamps: Stamps) -> Self {
        let sampler = LiveSampler::new(profile);
        let topics = sampler.topics().map(|(t, _)| t.to_owned()).collect();
        let analysis = Analysis::new_open_ended(Arc::new(sampler.empty_ticks()), profile);
        Self {
            sampler,
            analysis,
            stamps,
            topics,
            offset_ns: None,
            last_message_ns: None,
            held: std::collections::BinaryHeap::new(),
            held_bytes: 0,
            newest_ns: None,
            arrivals: 0,
            diagnostics_origin_ns: None,
            next_diagnostics: 0,
            history_ticks: 0,
            dropped_ticks: 0,
            stats: Stats::default(),
            warnings: Warnings::default(),
        }
        .with_history(DEFAULT_HISTORY_S)
    }

    /// Keeps about `seconds` of ticks (at least [`MIN_HISTORY_S`], at most half the grid's
    /// [`MAX_TICKS`](crate::sampling::MAX_TICKS)): once the ticks reach a quarter more than
    /// that, the oldest are let go and the analysis is computed anew over those kept, once (a
    /// cost of the history's length, every quarter of it). So a session runs for months in
    /// the memory of its history, and never fills the grid.
    ///
    /// What is let go is history only: the ticks still to come get the numbers a session that
    /// kept everything would give them, since no vital looks back further than
    /// [`MIN_HISTORY_S`] (the run-length events of velocity and localisation are counted from
    /// the ticks kept, by which time their P has long saturated; a `cusum` alarm's sum restarts
    /// from the kept ticks). Tick numbers in [`Step`] are the kept analysis's, valid until the
    /// next step; [`LiveSession::dropped_ticks`] says how many came before them.
    pub fn with_history(mut self, seconds: f64) -> Self {
        let rate_hz = 1.0 / self.analysis.ticks().dt_s;
        let seconds = if seconds.is_nan() { DEFAULT_HISTORY_S } else { seconds.max(MIN_HISTORY_S) };
        let ticks = (seconds * rate_hz).ceil().min((crate::sampling::MAX_TICKS / 2) as f64);
        self.history_ticks = (ticks as usize).max(1);
        self
    }

    /// How many ticks came before the analysis's tick 0: let go by the history's bound.
    pub fn dropped_ticks(&self) -> u64 {
        self.dropped_ticks
    }

    /// Lets the oldest ticks go once there are a quarter more than the history: called before
    /// a step samples anything, so that a step's tick numbers hold for the whole step.
    fn bound_history(&mut self) {
        let n = self.analysis.ticks().len();
        if n < self.history_ticks.saturating_add(self.history_ticks / 4).max(2) {
            return;
        }
        let first = n - self.history_ticks;
        let ticks = self.analysis.ticks();
        // The IMU samples a vital reads at the first kept tick: those within the longest IMU
        // window before it (the jerk vital's `imu_window_s`, bounded by its allowed range).
        let profile = self.analysis.profile().clone();
        let imu_window_s = crate::vitals::by_id("jerk")
            .map(|v| profile.param_value(v, "imu_window_s"))
            .unwrap_or(1.0)
            .clamp(0.0, MIN_HISTORY_S);
        let imu_from = ticks.time_ns(first).saturating_sub((imu_window_s * 1e9) as u64);
        let (kept, dropped_scans) = ticks.keep_from(first, imu_from);
        self.sampler.rebase(kept.start_ns, dropped_scans);
        self.analysis = Analysis::new_open_ended(Arc::new(kept), &profile);
        self.dropped_ticks += first as u64;
    }

    /// The profile's topics the session samples, as the profile names them.
    pub fn topics(&self) -> &[String] {
        &self.topics
    }

    /// The type `topic` (a profile topic) is read as when its key names none: its first role's.
    pub fn default_type(&self, topic: &str) -> Option<RosType> {
        self.sampler.default_type(topic)
    }

    /// The analysis so far: open-ended (it goes on past T_comp, see
    /// [`Analysis::with_open_end`]); `with_open_end(false)` on a clone gives `analyze`'s cut.
    pub fn analysis(&self) -> &Analysis {
        &self.analysis
    }

    /// A copy of the analysis so far, for another thread (a tuning window's): it can be
    /// re-analysed under another profile with [`Analysis::update`] like a recording's.
    pub fn snapshot(&self) -> Analysis {
        self.analysis.clone()
    }

    /// What the session has seen.
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// The warnings due since the last call, each at most once every [`WARNING_INTERVAL_NS`]
    /// per kind and topic.
    pub fn take_warnings(&mut self) -> Vec<String> {
        std::mem::take(&mut self.warnings.out)
    }

    /// Offers one message of `topic`, received at `receive_ns` (the wall clock, ns since the
    /// epoch): `type_name` is the ROS type its key names (`None`: the key names none, and it is
    /// taken to be the topic's), `payload` its CDR bytes with their encapsulation header.
    pub fn offer(&mut self, topic: &str, type_name: Option<&str>, receive_ns: u64, payload: &[u8]) -> Step {
        self.stats.received += 1;
        let Some(index) = self.topics.iter().position(|t| crate::recording::same_topic(t, topic)) else {
            self.stats.unmapped += 1;
            self.warnings.warn(WarnKind::Unmapped, None, receive_ns, || {
                format!("warning: {topic}: a message on a topic the profile does not map, ignored")
            });
            return Step::default();
        };
        let name = &self.topics[index];
        let ty = match type_name {
            None => self.sampler.default_type(name),
            Some(t) => RosType::from_name(t).filter(|ty| self.sampler.accepts(name, *ty)),
        };
        let Some(ty) = ty else {
            self.stats.wrong_type += 1;
            let found = type_name.unwrap_or("?").to_owned();
            self.warnings.warn(WarnKind::WrongType, Some(index), receive_ns, || {
                format!("warning: {name}: a message of type {found}, which its inputs do not take; ignored")
            });
            return Step::default();
        };
        if payload.len() > MAX_PAYLOAD_BYTES {
            self.stats.oversize += 1;
            let len = payload.len();
            self.warnings.warn(WarnKind::Oversize, Some(index), receive_ns, || {
                format!("warning: {name}: a payload of {len} bytes, over the limit of {MAX_PAYLOAD_BYTES}; ignored")
            });
            return Step::default();
        }
        let t_ns = match self.stamps {
            Stamps::Receive => receive_ns,
            Stamps::Header => match header_stamp_ns(payload) {
                // A stamp far ahead of the stream's time (a corrupt stamp, a clock jump) would
                // make the grid leap over it, ticks by the thousand: it is refused instead.
                // The first message has no stream time to compare with: its stamp is held to
                // the receive clock instead, ahead of which a robot's clock has no reason to be
                // (behind it is fine: simulated time starts at 0).
                Some(t)
                    if self.offset_ns.map_or(t > receive_ns.saturating_add(MAX_AHEAD_NS), |o| {
                        t as i128 > receive_ns as i128 - o + MAX_AHEAD_NS as i128
                    }) =>
                {
                    self.stats.undecodable += 1;
                    self.warnings.warn(WarnKind::NoStamp, Some(index), receive_ns, || {
                        format!(
                            "warning: {name}: a header stamp more than {} s ahead of the stream's time; ignored \
                             (if the robot's clock jumped, restart the monitor)",
                            MAX_AHEAD_NS / 1_000_000_000
                        )
                    });
                    return Step::default();
                }
                Some(t) => {
                    self.offset_ns = Some(receive_ns as i128 - t as i128);
                    t
                }
                None => {
                    self.stats.undecodable += 1;
                    self.warnings.warn(WarnKind::NoStamp, Some(index), receive_ns, || {
                        format!("warning: {name}: a message with no readable header stamp (--stamps header); ignored")
                    });
                    return Step::default();
                }
            },
        };
        self.bound_history();
        let before = self.analysis.ticks().len();
        let mut sampled = Vec::new();
        match self.stamps {
            Stamps::Receive => self.sample(index, ty, t_ns, receive_ns, payload.to_vec(), &mut sampled),
            Stamps::Header => {
                self.arrivals += 1;
                self.held_bytes += payload.len();
                self.held.push(Held {
                    time_ns: t_ns,
                    arrival: self.arrivals,
                    index,
                    ty,
                    receive_ns,
                    payload: payload.to_vec(),
                });
                let newest = self.newest_ns.map_or(t_ns, |n| n.max(t_ns));
                self.newest_ns = Some(newest);
                self.release(newest.saturating_sub(REORDER_WINDOW_NS), receive_ns, &mut sampled);
            }
        }
        let mut step = self.step_from(before);
        step.messages = sampled;
        step
    }

    /// Samples, oldest first, the held messages stamped at or before `until_ns` that were
    /// received [`REORDER_WAIT_NS`] before `now_ns` (the wall clock), and the oldest past the
    /// holding limits.
    fn release(&mut self, until_ns: u64, now_ns: u64, sampled: &mut Vec<Sampled>) {
        while let Some(oldest) = self.held.peek() {
            let over = self.held.len() > MAX_HELD || self.held_bytes > MAX_HELD_BYTES;
            let due =
                oldest.time_ns <= until_ns && oldest.receive_ns.saturating_add(REORDER_WAIT_NS) <= now_ns;
            if !due && !over {
                break;
            }
            let Some(h) = self.held.pop() else { break };
            self.held_bytes = self.held_bytes.saturating_sub(h.payload.len());
            self.sample(h.index, h.ty, h.time_ns, h.receive_ns, h.payload, sampled);
        }
    }

    /// Hands one message to the sampler and counts what became of it.
    fn sample(
        &mut self,
        index: usize,
        ty: RosType,
        t_ns: u64,
        receive_ns: u64,
        payload: Vec<u8>,
        sampled: &mut Vec<Sampled>,
    ) {
        let name = &self.topics[index];
        let sampler = &mut self.sampler;
        let mut outcome = Outcome::Used;
        self.analysis.extend(|ticks| outcome = sampler.message(ticks, name, ty, t_ns, &payload));
        match outcome {
            Outcome::Used => {
                self.stats.used += 1;
                self.last_message_ns = Some(self.last_message_ns.map_or(t_ns, |l| l.max(t_ns)));
            }
            Outcome::Undecodable(e) => {
                self.stats.undecodable += 1;
                self.warnings.warn(WarnKind::Undecodable, Some(index), receive_ns, || {
                    format!(
                        "warning: {name}: a message that does not decode as {}: {e}; ignored",
                        ty.ros2_name()
                    )
                });
            }
            Outcome::Backwards { last_ns } => {
                self.stats.backwards += 1;
                self.warnings.warn(WarnKind::Backwards, Some(index), receive_ns, || {
                    format!(
                        "warning: {name}: time runs backwards ({t_ns} ns after {last_ns} ns); the older message is ignored"
                    )
                });
            }
            Outcome::Full => {
                self.stats.full += 1;
                self.warnings.warn(WarnKind::Full, None, receive_ns, || {
                    format!(
                        "warning: the tick grid is full ({} ticks); messages are no longer sampled",
                        crate::sampling::MAX_TICKS
                    )
                });
            }
        }
        sampled.push(Sampled { topic: name.clone(), ty, time_ns: t_ns, payload });
    }

    /// A sample of `topic` too large to take ([`MAX_PAYLOAD_BYTES`]), received at `receive_ns`:
    /// counted and warned of; the transport did not copy it.
    pub fn refuse_oversize(&mut self, topic: &str, size: usize, receive_ns: u64) -> Step {
        self.stats.received += 1;
        self.stats.oversize += 1;
        let index = self.topics.iter().position(|t| crate::recording::same_topic(t, topic));
        self.warnings.warn(WarnKind::Oversize, index, receive_ns, || {
            format!(
                "warning: {topic}: a payload of {size} bytes, over the limit of {MAX_PAYLOAD_BYTES}; ignored"
            )
        });
        Step::default()
    }

    /// The wall clock reads `now_ns` (ns since the epoch): completes the ticks the stream's time
    /// has passed with no message, so that silent inputs go silent on them. With receive times
    /// the stream's time is the clock; with header stamps it is the clock less the latest
    /// message's delay, less [`HEADER_LATENESS_NS`].
    pub fn advance(&mut self, now_ns: u64) -> Step {
        let stream_ns = match self.stamps {
            Stamps::Receive => Some(now_ns),
            Stamps::Header => self.offset_ns.map(|offset| {
                let t = now_ns as i128 - offset - HEADER_LATENESS_NS as i128;
                t.clamp(0, u64::MAX as i128) as u64
            }),
        };
        let Some(stream_ns) = stream_ns else { return Step::default() };
        self.bound_history();
        let before = self.analysis.ticks().len();
        // The held messages the clock has passed go first, so that their ticks have them; no
        // tick a message still held belongs to is completed.
        let mut sampled = Vec::new();
        self.release(stream_ns, now_ns, &mut sampled);
        let stream_ns = self.held.peek().map_or(stream_ns, |oldest| stream_ns.min(oldest.time_ns));
        if self.sampler.next_tick_ns(self.analysis.ticks()).is_some_and(|t| t < stream_ns) {
            let sampler = &mut self.sampler;
            self.analysis.extend(|ticks| sampler.advance(ticks, stream_ns));
        }
        let mut step = self.step_from(before);
        step.messages = sampled;
        step
    }

    /// The stream ends: samples every message still held, then completes the ticks up to the
    /// latest message, as `analyze` does at the end of a recording.
    pub fn finish(&mut self) -> Step {
        let before = self.analysis.ticks().len();
        let mut sampled = Vec::new();
        self.release(u64::MAX, u64::MAX, &mut sampled);
        if let Some(last) = self.last_message_ns {
            let sampler = &mut self.sampler;
            self.analysis.extend(|ticks| sampler.advance(ticks, last.saturating_add(1)));
        }
        let mut step = self.step_from(before);
        step.messages = sampled;
        step
    }

    /// When the session next needs the clock, on the stream's time: the next tick's time.
    pub fn next_tick_ns(&self) -> Option<u64> {
        self.sampler.next_tick_ns(self.analysis.ticks())
    }

    /// The ticks from `before` on, and the diagnostics their times make due.
    fn step_from(&mut self, before: usize) -> Step {
        let ticks = self.analysis.ticks();
        let n = ticks.len();
        let mut step = Step { ticks: before..n.max(before), ..Default::default() };
        let Some(last) = n.checked_sub(1) else { return step };
        let last_ns = ticks.time_ns(last);
        let origin = *self.diagnostics_origin_ns.get_or_insert(ticks.start_ns);
        while let Some(d) = self
            .next_diagnostics
            .checked_mul(DIAGNOSTICS_PERIOD_NS)
            .and_then(|offset| origin.checked_add(offset))
            .filter(|d| *d <= last_ns)
        {
            // The latest tick at or before d.
            let mut k = (d.saturating_sub(ticks.start_ns) as f64 / (ticks.dt_s * 1e9))
                .floor()
                .min(last as f64) as usize;
            while k < last && ticks.time_ns(k + 1) <= d {
                k += 1;
            }
            while k > 0 && ticks.time_ns(k) > d {
                k -= 1;
            }
            step.diagnostics.push((d, k));
            self.next_diagnostics += 1;
        }
        step
    }
}

/// The `header.stamp` of a CDR payload whose message starts with a `std_msgs/Header` (every
/// type the vitals read), nanoseconds; `None` when the payload is too short, not plain CDR, or
/// the stamp is before the epoch.
pub fn header_stamp_ns(payload: &[u8]) -> Option<u64> {
    let head = payload.get(..12)?;
    // Encapsulation: 0x0000 CDR big endian, 0x0001 little endian; anything else is not plain CDR.
    let little = match (head[0], head[1]) {
        (0, 0) => false,
        (0, 1) => true,
        _ => return None,
    };
    let word = |b: &[u8]| -> [u8; 4] { [b[0], b[1], b[2], b[3]] };
    let (sec, nanosec) = if little {
        (i32::from_le_bytes(word(&head[4..8])), u32::from_le_bytes(word(&head[8..12])))
    } else {
        (i32::from_be_bytes(word(&head[4..8])), u32::from_be_bytes(word(&head[8..12])))
    };
    let sec = u64::try_from(sec).ok()?;
    (nanosec < 1_000_000_000).then(|| sec * 1_000_000_000 + u64::from(nanosec))
}
