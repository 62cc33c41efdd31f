//! Reading recordings: ROS 2 MCAP files, rosbag2 SQLite files (`.db3`), rosbag2 directories of
//! either, ROS 1 bags, and MCAP files with ROS 1 payloads.
//!
//! Every format is read through [`Recording`]: [`Recording::info`] says what the recording holds
//! (topics, types, counts, time range) without reading its messages, and [`Recording::read`]
//! streams the messages of the topics asked for, in log-time order, to a sink. Nothing is
//! held beyond the read budget ([`budget`]), so a recording of any length, or any shape, reads
//! in bounded memory.
//! [`open`] picks the format from the path.
//!
//! Damage is reported, not fatal, once something has been read: a truncated tail or a corrupt
//! chunk ends or skips that part with a [`Warning`], and the rest is delivered.
//!
//! The parts: [`mcap`], [`db3`] and [`bag`] are the container readers (the first two on the
//! bounded reads they share in `bounded`), and `rosbag2` reads a rosbag2 directory's
//! `metadata.yaml` and says its storage, by which [`open`] hands the directory to a reader
//! (`rosbag2` imports neither reader; both use it for the metadata); each delivers
//! [`RawMessage`]s, which [`messages`] decodes into [`Decoded`] values for the sampler.
//! [`budget`] states every bound the readers keep against a hostile file (memory, chunks,
//! topics, temporary disk), and [`files`] which files they open: regular files only, a
//! rosbag2 directory's files only from inside it, and walks that follow no symbolic link.

pub mod bag;
mod bounded;
pub mod budget;
pub mod db3;
pub mod files;
pub mod mcap;
pub mod messages;
mod rosbag2;

use std::fmt;
use std::path::{Path, PathBuf};

pub use messages::{Decoded, Encoding, Pose2, RosType, Scan};

pub use budget::MAX_RECORD_BYTES;

/// One topic of a recording.
#[derive(Debug, Clone, PartialEq)]
pub struct Topic {
    /// Topic name as recorded (with or without a leading slash).
    pub name: String,
    /// Type name as recorded (`nav_msgs/msg/Odometry` or `nav_msgs/Odometry`).
    pub type_name: String,
    /// Message encoding as recorded (`cdr`, `ros1`, …).
    pub encoding: String,
    /// Number of messages, when the recording's index says so.
    pub message_count: Option<u64>,
}

impl Topic {
    /// The type, when it is one the vitals read.
    pub fn ros_type(&self) -> Option<RosType> {
        RosType::from_name(&self.type_name)
    }

    /// The wire encoding, when it is one this tool decodes.
    pub fn wire(&self) -> Option<Encoding> {
        Encoding::from_mcap(&self.encoding)
    }
}

/// Whether two topic names are the same topic, ignoring a leading slash.
pub fn same_topic(a: &str, b: &str) -> bool {
    a.trim_start_matches('/') == b.trim_start_matches('/')
}

/// What a recording holds, read from its index or header without reading its messages.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordingInfo {
    /// The path the user gave.
    pub path: PathBuf,
    /// The container format.
    pub format: Format,
    /// Every topic, in the order the recording lists them.
    pub topics: Vec<Topic>,
    /// Log time of the first message, nanoseconds, when known.
    pub start_ns: Option<u64>,
    /// Log time of the last message, nanoseconds, when known.
    pub end_ns: Option<u64>,
    /// Total size of the files read, bytes.
    pub size_bytes: u64,
}

impl RecordingInfo {
    /// A recording at `path` in `format` with nothing known of it yet: what a reader fills in as
    /// it reads the index.
    pub fn empty(path: &Path, format: Format) -> Self {
        Self {
            path: path.to_owned(),
            format,
            topics: Vec::new(),
            start_ns: None,
            end_ns: None,
            size_bytes: 0,
        }
    }

    /// The topic of this name, ignoring a leading slash.
    pub fn topic(&self, name: &str) -> Option<&Topic> {
        self.topics.iter().find(|t| same_topic(&t.name, name))
    }

    /// Duration from first to last message, seconds, when known.
    pub fn duration_s(&self) -> Option<f64> {
        Some((self.end_ns?.saturating_sub(self.start_ns?)) as f64 * 1e-9)
    }

    /// A short name for the recording: its file or directory name without extension.
    pub fn name(&self) -> String {
        self.path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| self.path.display().to_string())
    }
}

/// Container formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// A single `.mcap` file.
    Mcap,
    /// A rosbag2 directory (`metadata.yaml` and one or more `.mcap` files).
    Rosbag2,
    /// A single rosbag2 SQLite file (`.db3`).
    Db3,
    /// A rosbag2 directory of SQLite files (`storage_identifier: sqlite3`: `metadata.yaml` and
    /// one or more `.db3` or `.db3.zstd` files).
    Rosbag2Sqlite,
    /// A ROS 1 bag (format 2.0).
    Bag,
}

impl fmt::Display for Format {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Mcap => "MCAP",
            Self::Rosbag2 => "rosbag2 directory (MCAP)",
            Self::Db3 => "rosbag2 SQLite file",
            Self::Rosbag2Sqlite => "rosbag2 directory (SQLite)",
            Self::Bag => "ROS 1 bag",
        })
    }
}

/// One message as the container holds it: its topic, log time and undecoded payload.
#[derive(Debug, Clone, Copy)]
pub struct RawMessage<'a> {
    /// The message's topic.
    pub topic: &'a Topic,
    /// Log time, nanoseconds (MCAP `log_time`, or the bag's record time).
    pub log_time_ns: u64,
    /// The serialised payload, in `topic.encoding`.
    pub data: &'a [u8],
}

/// The definition a recording gives a topic's type, as an MCAP schema record holds it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicSchema {
    /// The type name as recorded.
    pub name: String,
    /// The schema encoding: `ros2msg`, `ros1msg` (a bag's message definition), … .
    pub encoding: String,
    /// The definition's text (or bytes).
    pub data: Vec<u8>,
}

/// Something wrong in a recording that did not stop the read: what, where and when.
#[derive(Debug, Clone, PartialEq)]
pub struct Warning {
    /// The file it concerns.
    pub file: PathBuf,
    /// The topic, where it concerns one.
    pub topic: Option<String>,
    /// Log time, seconds, where it concerns one message.
    pub time_s: Option<f64>,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some(topic) = &self.topic {
            write!(f, ", topic {topic}")?;
        }
        if let Some(t) = self.time_s {
            write!(f, ", t = {t:.3} s")?;
        }
        write!(f, ": {}", self.message)
    }
}

/// Why a recording could not be read at all.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    /// The file or directory could not be opened or read.
    ///
    /// The cause is printed here and is not also the error's `source`: the CLI prints the chain
    /// (`anyhow`'s `{:#}`) and the batch table and the tuning window print the error alone, and
    /// each must show the OS message exactly once.
    #[error("{}: {cause}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        cause: std::io::Error,
    },
    /// The path is not a recording this tool reads.
    #[error("{}: {reason}", path.display())]
    NotARecording {
        /// The path.
        path: PathBuf,
        /// Why not.
        reason: String,
    },
    /// The container is damaged before anything could be read from it.
    #[error("{}: corrupt recording: {reason}", path.display())]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
}

impl RecordingError {
    pub(crate) fn io(path: &Path, cause: std::io::Error) -> Self {
        Self::Io { path: path.to_owned(), cause }
    }
}

/// What a [`Recording::read`] met on its way.
#[derive(Debug, Default, Clone)]
pub struct ReadOutcome {
    /// Non-fatal damage: each skipped or unreadable part.
    pub warnings: Vec<Warning>,
    /// Messages delivered to the sink.
    pub messages: u64,
}

/// A recording that can say what it holds and stream its messages.
///
/// Implementations exist per container format. The contract:
/// - [`info`](Recording::info) is cheap: it comes from the file's index or header, read at open.
/// - [`read`](Recording::read) delivers the messages of `topics` (matched by [`same_topic`]) in
///   log-time order, as far as the container allows (files whose chunks overlap in time are
///   merged; a file without an index is read in file order). It may be called more than once.
/// - Damage after the first message is a [`Warning`] in the outcome and the read goes on where
///   it can; an error is returned only when nothing of the recording can be read.
pub trait Recording: Send {
    /// What the recording holds.
    fn info(&self) -> &RecordingInfo;

    /// Streams the messages of `topics` to `sink`, in log-time order.
    fn read(
        &mut self,
        topics: &[&str],
        sink: &mut dyn FnMut(RawMessage<'_>),
    ) -> Result<ReadOutcome, RecordingError>;

    /// The definition the recording gives `topic`'s type (an MCAP schema, a bag connection's
    /// message definition), for copying its messages into another file; `None` where it has
    /// none or the format does not keep it.
    fn schema(&self, topic: &str) -> Option<&TopicSchema> {
        let _ = topic;
        None
    }
}

/// Opens a recording: a `.bag` file, an `.mcap` file, a `.db3` file, or a rosbag2 directory (of
/// either storage). A file's format is told by its first bytes, not its name.
pub fn open(path: &Path) -> Result<Box<dyn Recording>, RecordingError> {
    let meta = std::fs::metadata(path).map_err(|e| RecordingError::io(path, e))?;
    if meta.is_dir() {
        // The metadata is read, and the storage told, once: each reader takes what was parsed.
        return Ok(match rosbag2::storage(path)? {
            (rosbag2::Storage::Sqlite3, metadata) => {
                Box::new(db3::Db3Recording::open_rosbag2(path, metadata)?)
            }
            (rosbag2::Storage::Mcap, metadata) => {
                Box::new(mcap::McapRecording::open_rosbag2(path, metadata)?)
            }
        });
    }
    let mut magic = [0u8; 16];
    let n = {
        use std::io::Read;
        let mut f = files::open_regular(path)?;
        let mut n = 0;
        while n < magic.len() {
            match f.read(&mut magic[n..]) {
                Ok(0) => break,
                Ok(k) => n += k,
                Err(e) => return Err(RecordingError::io(path, e)),
            }
        }
        n
    };
    if n == 0 {
        return Err(RecordingError::NotARecording { path: path.to_owned(), reason: "empty file".into() });
    }
    if magic[..n].starts_with(b"#ROSBAG V2.0") {
        return Ok(Box::new(bag::BagRecording::open(path)?));
    }
    if magic[..n].starts_with(b"\x89MCAP") {
        return Ok(Box::new(mcap::McapRecording::open_file(path)?));
    }
    if magic[..n] == db3::MAGIC[..] {
        return Ok(Box::new(db3::Db3Recording::open(path)?));
    }
    Err(RecordingError::NotARecording {
        path: path.to_owned(),
        reason: "neither an MCAP file (no MCAP magic), a rosbag2 .db3 (no SQLite header) nor a ROS 1 bag \
                 (no #ROSBAG V2.0 header)"
            .into(),
    })
}

/// Recordings found under `path`: the path itself when it is one, or every rosbag2 directory
/// (of either storage), `.mcap`, `.db3` and `.bag` file below it, sorted. The walk follows no
/// symbolic link and takes only regular files ([`files`]), so a link to `.` cannot loop it and
/// a FIFO named `x.mcap` is not listed.
pub fn find_recordings(path: &Path) -> Vec<PathBuf> {
    fn is_rosbag2(dir: &Path) -> bool {
        dir.join("metadata.yaml").is_file()
    }
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for (p, is_dir) in files::walk_entries(dir) {
            if is_dir {
                if is_rosbag2(&p) {
                    out.push(p);
                } else {
                    walk(&p, out);
                }
            } else if matches!(p.extension().and_then(|e| e.to_str()), Some("mcap" | "db3" | "bag")) {
                out.push(p);
            }
        }
    }
    if path.is_file() || (path.is_dir() && is_rosbag2(path)) {
        return vec![path.to_owned()];
    }
    let mut out = Vec::new();
    walk(path, &mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_file_names_its_os_error_exactly_once_alone_and_as_a_chain() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("nothere.mcap");
        let os = std::fs::metadata(&path).unwrap_err().to_string();
        let Err(err) = open(&path) else { panic!("a missing file opened") };
        let alone = err.to_string();
        assert_eq!(alone.matches(&os).count(), 1, "{alone}");
        assert!(alone.contains("nothere.mcap"), "{alone}");
        // As the CLI prints it: through the sampler's error and anyhow's chain.
        let chain = format!("{:#}", anyhow::Error::from(crate::sampling::SamplingError::from(err)));
        assert_eq!(chain.matches(&os).count(), 1, "{chain}");
        assert_eq!(chain, alone);
    }
}
