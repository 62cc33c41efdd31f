//! `tune --live`: the monitor run on a thread of its own, feeding the tuning window.
//!
//! The model. [`LiveFeed::start`] runs [`crate::live::run`] (the whole monitor: subscriptions,
//! the health published back, `--record`) on a thread with a [`Snapshots`] sink, which copies
//! the analysis so far at most every [`SNAPSHOT_EVERY`]. The window's frame loop asks
//! [`LiveFeed::take`] for a snapshot it has not seen; the tuner retunes it under the panel's
//! profile ([`crate::analysis::Analysis::update`], the whole history re-analysed from the cached
//! stages as a recording's would be) and sends it whole. The monitor itself goes on under the
//! profile it started with: what the robot receives on `/diagnostics` does not move as the
//! panel is edited, since an edit is not yet a profile on the robot.
//!
//! The sampling rate and the topics are fixed while live: the monitor samples the messages as
//! they come and keeps only the ticks, so another rate or topic needs the messages again
//! (`tune` on the `--record` file, afterwards).
//!
//! Stopping: [`LiveFeed::stop`] (or dropping the feed) sets the monitor's stop flag and waits
//! for its thread, so that the recording is a complete file when the window has gone; a
//! [`LiveStop`] does the same from outside the window (the command line keeps one, since the
//! window owns the feed until it closes).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, channel};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use crate::analysis::Analysis;
use crate::live::{LiveError, MonitorOptions, MonitorReport, Snapshots};

/// How often the window gets a new copy of the analysis: twice a second is live to the eye,
/// and the copy and the re-analysis of an hour's ticks take a few milliseconds.
pub const SNAPSHOT_EVERY: Duration = Duration::from_millis(500);

/// Warnings held for the window at most: the monitor rate-limits them, so this is only a bound
/// against a window that is not polling.
const MAX_WARNINGS: usize = 64;

/// What the monitor's thread ended with.
pub type Ended = Result<MonitorReport, LiveError>;

/// The monitor's thread, shared between the feed and its [`LiveStop`]s: whoever stops first
/// joins it, and leaves how it ended in words for the others.
#[derive(Clone, Default)]
struct Thread {
    handle: Arc<Mutex<Option<JoinHandle<Ended>>>>,
    summary: Arc<Mutex<Option<Summary>>>,
}

/// How the monitor's thread ended, for whoever did not join it: the window may have, and the
/// command still owes its user the exit code.
#[derive(Clone, Debug)]
pub struct Summary {
    /// `describe`'s line.
    pub line: String,
    /// Whether the monitor ended on an error.
    pub failed: bool,
}

/// The live stream as the tuning window reads it.
pub struct LiveFeed {
    snapshots: Snapshots,
    seen: Option<Arc<Analysis>>,
    stop: Arc<AtomicBool>,
    thread: Thread,
    warnings: Receiver<String>,
    ended: Option<String>,
    /// Where it connects, for the window's title and the panel.
    pub description: String,
}

/// Stops a [`LiveFeed`]'s monitor from outside the window and waits for it.
#[derive(Clone)]
pub struct LiveStop {
    stop: Arc<AtomicBool>,
    thread: Thread,
}

impl LiveStop {
    /// Sets the stop flag and waits for the monitor's thread: the recording is then complete.
    /// `None` when it was already joined (by the feed).
    pub fn stop(&self) -> Option<Ended> {
        self.stop.store(true, Ordering::Relaxed);
        join(&self.thread)
    }

    /// How the stream ended, once its thread has been joined (by anyone).
    pub fn summary(&self) -> Option<Summary> {
        self.thread.summary.lock().unwrap_or_else(|e| e.into_inner()).clone()
    }

    /// Whether the stop flag is set (Ctrl-C sets it too).
    pub fn requested(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }

    /// The flag itself, for a Ctrl-C handler.
    pub fn flag(&self) -> Arc<AtomicBool> {
        Arc::clone(&self.stop)
    }
}

fn join(thread: &Thread) -> Option<Ended> {
    let handle = thread.handle.lock().unwrap_or_else(|e| e.into_inner()).take()?;
    let end = handle.join().unwrap_or(Err(LiveError::Panicked));
    let summary = Summary { line: describe(&end), failed: end.is_err() };
    *thread.summary.lock().unwrap_or_else(|e| e.into_inner()) = Some(summary);
    Some(end)
}

impl LiveFeed {
    /// Starts the monitor on `options` on a thread of its own.
    pub fn start(options: MonitorOptions, description: String) -> Self {
        let snapshots = Snapshots::new(SNAPSHOT_EVERY);
        let stop = Arc::new(AtomicBool::new(false));
        let (tx, warnings) = channel();
        let (mut sink, flag) = (snapshots.clone(), Arc::clone(&stop));
        let handle = std::thread::Builder::new()
            .name("robot-vitals monitor".into())
            .spawn(move || {
                crate::live::run(&options, &flag, &mut [&mut sink], &mut |w| {
                    // The window gone, nobody is left to read it.
                    let _ = tx.send(w.to_owned());
                })
            })
            .map_err(LiveError::Spawn);
        let thread = Thread::default();
        let ended = match handle {
            Ok(h) => {
                *thread.handle.lock().unwrap_or_else(|e| e.into_inner()) = Some(h);
                None
            }
            Err(e) => Some(e.to_string()),
        };
        Self { snapshots, seen: None, stop, thread, warnings, ended, description }
    }

    /// A handle that stops the monitor from elsewhere.
    pub fn stopper(&self) -> LiveStop {
        LiveStop { stop: Arc::clone(&self.stop), thread: self.thread.clone() }
    }

    /// The latest snapshot, when it is one not taken before.
    pub fn take(&mut self) -> Option<Arc<Analysis>> {
        let latest = self.snapshots.latest()?;
        if self.seen.as_ref().is_some_and(|s| Arc::ptr_eq(s, &latest)) {
            return None;
        }
        self.seen = Some(Arc::clone(&latest));
        Some(latest)
    }

    /// The warnings since the last call, at most `MAX_WARNINGS` (the newest).
    pub fn warnings(&mut self) -> Vec<String> {
        let mut out: Vec<String> = self.warnings.try_iter().collect();
        let excess = out.len().saturating_sub(MAX_WARNINGS);
        out.drain(..excess);
        out
    }

    /// Why the stream ended, once the monitor's thread has: its error, or how much it saw.
    pub fn ended(&mut self) -> Option<&str> {
        if self.ended.is_none() {
            let finished =
                self.thread.handle.lock().unwrap_or_else(|e| e.into_inner()).as_ref()?.is_finished();
            if finished {
                join(&self.thread);
                self.ended =
                    self.thread.summary.lock().unwrap_or_else(|e| e.into_inner()).clone().map(|s| s.line);
            }
        }
        self.ended.as_deref()
    }

    /// Stops the monitor and waits for it (see [`LiveStop::stop`]).
    pub fn stop(&mut self) -> Option<Ended> {
        self.stopper().stop()
    }
}

impl Drop for LiveFeed {
    fn drop(&mut self) {
        let _ = self.stop();
    }
}

/// One line on how the stream ended.
fn describe(end: &Ended) -> String {
    match end {
        Ok(report) => format!(
            "live stream stopped: {} ticks, {} message(s) received, {} sampled{}",
            report.analysis.len(),
            report.stats.received,
            report.stats.used,
            report.recorded.map(|n| format!(", {n} recorded")).unwrap_or_default()
        ),
        Err(e) => format!("live stream failed: {e}"),
    }
}
