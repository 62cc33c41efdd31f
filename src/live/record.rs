//! `monitor --record out.mcap`: the messages the session sampled, written as they come into a
//! ROS 2 MCAP file as `simulate` writes one (`ros2msg` schemas, CDR, zstd chunks, a summary),
//! so that `analyze`, `replay` and `tune` take the session later and give the same numbers.
//!
//! Each message is written under the log time the session sampled it at (its receive time, or
//! its header stamp with `--stamps header`), on a channel per topic made when its first message
//! comes, with the type the message came as. A message refused before sampling (a type its
//! topic does not take, a payload over the limit) is not written; one that does not decode is,
//! so that the recording is what was received and a later `analyze` warns of it too.

use std::collections::HashMap;
use std::path::Path;

use crate::export::writer::{McapWriter, WriteError};
use crate::recording::RosType;

/// An MCAP file being written from a live session.
pub struct Recorder {
    writer: McapWriter,
    channels: HashMap<(String, RosType), u16>,
}

impl Recorder {
    /// Creates `path` and writes the header.
    pub fn create(path: &Path) -> Result<Self, WriteError> {
        let library = concat!("robot-vitals ", env!("CARGO_PKG_VERSION"), " monitor");
        Ok(Self { writer: McapWriter::create(path, "ros2", library)?, channels: HashMap::new() })
    }

    /// Writes one message of `topic`, type `ty`, CDR `payload`, at log time `time_ns`.
    pub fn write(
        &mut self,
        topic: &str,
        ty: RosType,
        time_ns: u64,
        payload: &[u8],
    ) -> Result<(), WriteError> {
        let key = (topic.to_owned(), ty);
        let channel = match self.channels.get(&key) {
            Some(c) => *c,
            None => {
                // Every type the sampler takes has a schema here: a `ros2` file holds no
                // channel without one (`ros2 bag info` refuses such a file).
                let c = self.writer.add_ros2_channel(topic, ty.ros2_name())?;
                self.channels.insert(key, c);
                c
            }
        };
        self.writer.write(channel, time_ns, payload)
    }

    /// Writes the summary and footer: the file is complete. Returns the messages written.
    pub fn finish(self) -> Result<u64, WriteError> {
        Ok(self.writer.finish()?.0)
    }
}
