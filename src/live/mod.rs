//! `robot-vitals monitor`: the vitals and the health of a running robot, over Zenoh, with the
//! health published back to it.
//!
//! The model. ROS 2 speaks Zenoh natively (`rmw_zenoh`) or through `zenoh-bridge-ros2dds`; the
//! monitor subscribes to the profile's topics under the key format of either ([`keys`]), hands
//! each sample's CDR payload to the live engine ([`engine`]), which samples it exactly as
//! `analyze` samples a recording and computes the ticks it completes and only those, and
//! publishes back a `diagnostic_msgs/msg/DiagnosticArray` on `/diagnostics` once a second and
//! the health as `std_msgs/msg/Float64` each tick ([`publish`]), CDR in the same key format. It
//! can record what it received as a ROS 2 MCAP file ([`record`]) and draw to Rerun as `replay`
//! does (`viz`, feature `viz`). [`monitor::run`] ties them together until it is told to stop.
//!
//! One job a file: [`keys`] names topics on Zenoh, [`graph`] puts the monitor in the ROS graph
//! (`rmw_zenoh`'s liveliness tokens and GIDs), [`session`] is the Zenoh transport,
//! [`engine`] the analysis as messages come (no transport in it: a benchmark or a GUI drives it
//! by hand), [`publish`] the messages that go back, [`record`] the MCAP recording, [`monitor`]
//! the loop.
//!
//! A tuning window on the live stream (`tune --live`) runs [`monitor::run`] on a thread of its
//! own with a [`Snapshots`] sink among its sinks, and on each frame takes
//! [`Snapshots::latest`]: an [`crate::analysis::Analysis`] of everything so far (open-ended),
//! which it retunes with [`crate::analysis::Analysis::update`] exactly as a recording's (the
//! whole history re-analysed under the panel's profile; `tests/it/monitor.rs` checks that a
//! retuned snapshot equals a fresh analysis, `tests/it/tune_live.rs` the window's numbers against
//! `analyze`). A change that needs the messages sampled again
//! ([`crate::analysis::needs_resample`]: the rate, the topics) is refused while live, since the
//! session keeps ticks, not messages; `tune` on the `--record` file makes it afterwards. A
//! program without the monitor's thread can own a [`LiveSession`] and feed it itself.
//!
//! Fidelity: the same messages give the same numbers as `analyze` on a recording of them, tick
//! by tick, to the bit (`tests/it/monitor.rs` publishes a sample recording through Zenoh and
//! compares with `analyze --out x.csv`), since every vital's stage is causal and computed from
//! the same code on the same ticks.

pub mod engine;
pub mod graph;
pub mod keys;
pub mod monitor;
pub mod publish;
pub mod record;
pub mod session;
#[cfg(feature = "viz")]
pub mod viz;

use std::path::PathBuf;

pub use engine::{LiveSession, Sampled, Stamps, Stats, Step};
pub use graph::Node;
pub use keys::KeyFormat;
pub use monitor::{LiveSink, MonitorOptions, MonitorReport, Snapshots, run};
pub use session::{Connection, Mode};

/// Why the monitor could not start or stopped early. What a message holds never is one: that
/// is a warning, and the monitor goes on.
#[derive(Debug, thiserror::Error)]
pub enum LiveError {
    /// The Zenoh configuration could not be made: a file that cannot be read, a bad endpoint.
    #[error("the Zenoh configuration{}: {reason}", path.as_ref().map(|p| format!(" {}", p.display())).unwrap_or_default())]
    Config {
        /// The configuration file, when one was given.
        path: Option<PathBuf>,
        /// Why.
        reason: String,
    },
    /// Zenoh refused: the session, a subscriber or a publisher.
    #[error("Zenoh, {what}: {reason}")]
    Zenoh {
        /// What was being done.
        what: String,
        /// Zenoh's error.
        reason: String,
    },
    /// The `--record` file could not be written.
    #[error("recording: {0}")]
    Record(#[from] crate::export::writer::WriteError),
    /// The `--out` CSV could not be written.
    #[error("{}: {source}", path.display())]
    Csv {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A sink (the Rerun stream) failed.
    #[error(transparent)]
    Sink(#[from] monitor::SinkError),
    /// The monitor's thread could not be started (`tune --live`).
    #[error("starting the monitor's thread: {0}")]
    Spawn(std::io::Error),
    /// The monitor's thread panicked (`tune --live`).
    #[error("the monitor's thread panicked")]
    Panicked,
}

/// The Zenoh crate this module is built on, for a program (or a test) that opens sessions of
/// its own beside the monitor's with the same version.
pub use zenoh;
