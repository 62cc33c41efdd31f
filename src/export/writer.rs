//! An MCAP file written the way `ros2 bag record -s mcap` writes one: zstd-compressed chunks,
//! then a summary with the schemas, channels, chunk indexes and statistics, so that a reader
//! can seek by time and list the topics without reading the messages. Messages are written as
//! they come, so memory stays bounded for a recording of any length; each channel numbers its
//! own messages (the MCAP `sequence`) from 0. A ROS 2 channel carries rosbag2's two metadata keys
//! (`offered_qos_profiles`, `topic_type_hash`), and a `ros2` file the `rosbag2` metadata record,
//! so that `ros2 bag info` and `ros2 bag play` take the file as one of their own.
//!
//! The simulator, the analysis export and the monitor's recording write through this; the test
//! kit has its own writer (src/testkit/mcap.rs), which takes the layout options from each test.
//! The file is written under a temporary name and renamed when [`McapWriter::finish`] has made
//! it whole ([`crate::output::AtomicWrite`]): a writer dropped before that leaves nothing.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::{schema, type_hash};
use crate::output::AtomicWrite;
use crate::recording::TopicSchema;
use crate::recording::messages::encode_cdr;

/// Why an MCAP file could not be written.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    /// The file could not be created or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The MCAP writer refused a record.
    #[error("{}: writing MCAP: {source}", path.display())]
    Mcap {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: mcap::McapError,
    },
    /// A ROS 2 type with no definition in [`schema`].
    #[error("no ros2msg schema for {0}")]
    NoSchema(String),
}

/// The ROS distribution whose rosbag2 layout the files follow (metadata version 9).
pub const ROS_DISTRO: &str = "jazzy";

/// What a channel's `offered_qos_profiles` says when the publisher's own offer is not known:
/// one profile as rosbag2 (Jazzy, metadata version 9) serialises it, reliable, volatile,
/// keep-last 10, infinite durations (`RMW_DURATION_INFINITE`), automatic liveliness. `ros2 bag
/// play` offers it again (with its own history depth).
pub const DEFAULT_OFFERED_QOS: &str = "- history: keep_last
  depth: 10
  reliability: reliable
  durability: volatile
  deadline:
    sec: 9223372036
    nsec: 854775807
  lifespan:
    sec: 9223372036
    nsec: 854775807
  liveliness: automatic
  liveliness_lease_duration:
    sec: 9223372036
    nsec: 854775807
  avoid_ros_namespace_conventions: false";

/// The channel metadata rosbag2 writes and reads (Jazzy): `offered_qos_profiles`
/// ([`DEFAULT_OFFERED_QOS`]) and `topic_type_hash` (RIHS01, empty when unknown).
pub fn ros2_metadata(type_hash: &str) -> BTreeMap<String, String> {
    BTreeMap::from([
        ("offered_qos_profiles".to_owned(), DEFAULT_OFFERED_QOS.to_owned()),
        ("topic_type_hash".to_owned(), type_hash.to_owned()),
    ])
}

/// An MCAP file being written.
pub struct McapWriter {
    writer: mcap::Writer<BufWriter<File>>,
    target: AtomicWrite,
    path: PathBuf,
    /// The next sequence number of each channel, by channel id.
    sequence: BTreeMap<u16, u32>,
    messages: u64,
    last_time_ns: u64,
}

impl McapWriter {
    /// Starts `path` (under its temporary name until [`Self::finish`]) and writes the header:
    /// MCAP `profile` (`ros2` when every channel is CDR with `ros2msg` schemas; then the
    /// `rosbag2` metadata record too) and `library` (who wrote it).
    pub fn create(path: &Path, profile: &str, library: &str) -> Result<Self, WriteError> {
        let target = AtomicWrite::new(path);
        let file = target.create().map_err(|source| WriteError::Io { path: path.to_owned(), source })?;
        let options = mcap::WriteOptions::new()
            .profile(profile)
            .library(library)
            .compression(Some(mcap::Compression::Zstd))
            // Single-threaded compression: the output is the same on every machine, and a write
            // does not take every core of a shared machine.
            .compression_threads(0);
        let writer = options
            .create(BufWriter::new(file))
            .map_err(|source| WriteError::Mcap { path: path.to_owned(), source })?;
        let mut out = Self {
            writer,
            target,
            path: path.to_owned(),
            sequence: BTreeMap::new(),
            messages: 0,
            last_time_ns: 0,
        };
        if profile == "ros2" {
            out.write_rosbag2_record()?;
        }
        Ok(out)
    }

    fn mcap_err(&self) -> impl FnOnce(mcap::McapError) -> WriteError + use<> {
        let path = self.path.clone();
        move |source| WriteError::Mcap { path, source }
    }

    /// Adds a channel on `topic` with CDR payloads of the ROS 2 type `type_name`
    /// (`std_msgs/msg/Float64`), its `ros2msg` schema (dependencies embedded) from [`schema`]
    /// and rosbag2's channel metadata ([`ros2_metadata`]).
    pub fn add_ros2_channel(&mut self, topic: &str, type_name: &str) -> Result<u16, WriteError> {
        let text = schema::ros2msg(type_name).ok_or_else(|| WriteError::NoSchema(type_name.to_owned()))?;
        let schema =
            TopicSchema { name: type_name.to_owned(), encoding: "ros2msg".into(), data: text.into_bytes() };
        let metadata = ros2_metadata(type_hash::rihs01(type_name).as_deref().unwrap_or(""));
        self.add_channel(topic, "cdr", Some(&schema), &metadata)
    }

    /// Adds a channel on `topic` with payloads in `message_encoding`, its schema when there is
    /// one (a schema is written once however many channels share it) and `metadata`.
    pub fn add_channel(
        &mut self,
        topic: &str,
        message_encoding: &str,
        schema: Option<&TopicSchema>,
        metadata: &BTreeMap<String, String>,
    ) -> Result<u16, WriteError> {
        let schema_id = match schema {
            Some(s) => self.writer.add_schema(&s.name, &s.encoding, &s.data).map_err(self.mcap_err())?,
            // Schema id 0: the channel has no schema (MCAP's convention; not in a `ros2` file).
            None => 0,
        };
        let id =
            self.writer.add_channel(schema_id, topic, message_encoding, metadata).map_err(self.mcap_err())?;
        self.sequence.entry(id).or_insert(0);
        Ok(id)
    }

    /// Writes the `rosbag2` metadata record `ros2 bag record` writes (`ROS_DISTRO`): rosbag2
    /// reads the channels' `offered_qos_profiles` in the layout of the distribution it names.
    fn write_rosbag2_record(&mut self) -> Result<(), WriteError> {
        let metadata = mcap::records::Metadata {
            name: "rosbag2".into(),
            metadata: BTreeMap::from([("ROS_DISTRO".to_owned(), ROS_DISTRO.to_owned())]),
        };
        self.writer.write_metadata(&metadata).map_err(self.mcap_err())
    }

    /// Writes `data` on `channel` (an id from this writer) with log and publish time `time_ns`.
    pub fn write(&mut self, channel: u16, time_ns: u64, data: &[u8]) -> Result<(), WriteError> {
        let sequence = self.sequence.entry(channel).or_insert(0);
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: *sequence,
            log_time: time_ns,
            publish_time: time_ns,
        };
        *sequence = sequence.wrapping_add(1);
        self.messages += 1;
        self.last_time_ns = self.last_time_ns.max(time_ns);
        self.writer.write_to_known_channel(&header, data).map_err(self.mcap_err())
    }

    /// Writes `message` as CDR on `channel` at `time_ns` (see [`Self::write`]).
    pub fn write_cdr<T: Serialize>(
        &mut self,
        channel: u16,
        time_ns: u64,
        message: &T,
    ) -> Result<(), WriteError> {
        self.write(channel, time_ns, &encode_cdr(message))
    }

    /// Writes the summary and footer, closes the file and gives it its name; returns the number
    /// of messages written and the log time of the last, nanoseconds.
    pub fn finish(mut self) -> Result<(u64, u64), WriteError> {
        self.writer.finish().map_err(self.mcap_err())?;
        let io = |source| WriteError::Io { path: self.path.clone(), source };
        let file = self.writer.into_inner().into_inner().map_err(|e| io(e.into_error()))?;
        self.target.commit(file).map_err(io)?;
        Ok((self.messages, self.last_time_ns))
    }
}
