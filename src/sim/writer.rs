//! Writing the simulated topics as a ROS 2 MCAP file, the way `ros2 bag record -s mcap` does:
//! profile `ros2`, `ros2msg` schemas, CDR payloads, zstd-compressed chunks, and a summary with
//! chunk indexes and statistics, written as the simulation goes so that memory stays bounded.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::SimError;
use super::schema;
use crate::recording::messages::encode_cdr;

/// A simulated topic: the husky profile's topics (`profiles/husky.yaml`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Topic {
    /// `/move_base_simple/goal`, `geometry_msgs/msg/PoseStamped`.
    Goal,
    /// `/husky_velocity_controller/odom`, raw wheel odometry.
    RawOdometry,
    /// `/odometry/filtered`, the fused (EKF) odometry.
    FusedOdometry,
    /// `/imu/data`, `sensor_msgs/msg/Imu`.
    Imu,
    /// `/front/scan`, `sensor_msgs/msg/LaserScan`.
    Scan,
}

impl Topic {
    /// Every topic, in the order the channels are written.
    pub const ALL: [Topic; 5] = [Self::Goal, Self::RawOdometry, Self::FusedOdometry, Self::Imu, Self::Scan];

    /// The topic name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Goal => "/move_base_simple/goal",
            Self::RawOdometry => "/husky_velocity_controller/odom",
            Self::FusedOdometry => "/odometry/filtered",
            Self::Imu => "/imu/data",
            Self::Scan => "/front/scan",
        }
    }

    /// The ROS 2 type name.
    pub fn type_name(self) -> &'static str {
        match self {
            Self::Goal => "geometry_msgs/msg/PoseStamped",
            Self::RawOdometry | Self::FusedOdometry => "nav_msgs/msg/Odometry",
            Self::Imu => "sensor_msgs/msg/Imu",
            Self::Scan => "sensor_msgs/msg/LaserScan",
        }
    }

    fn index(self) -> usize {
        Self::ALL.iter().position(|t| *t == self).unwrap_or(0)
    }
}

/// An MCAP file being written.
pub struct Recorder {
    writer: mcap::Writer<BufWriter<File>>,
    path: PathBuf,
    channels: [u16; 5],
    sequence: [u32; 5],
    messages: u64,
    last_time_ns: u64,
}

impl Recorder {
    /// Creates `path` and writes the header, schemas and channels.
    pub fn create(path: &Path) -> Result<Self, SimError> {
        let file = File::create(path).map_err(|source| SimError::Io { path: path.to_owned(), source })?;
        let mcap_err = |source| SimError::Mcap { path: path.to_owned(), source };
        let options = mcap::WriteOptions::new()
            .profile("ros2")
            .library(concat!("robot-vitals ", env!("CARGO_PKG_VERSION"), " simulator"))
            .compression(Some(mcap::Compression::Zstd))
            // Single-threaded compression: the output is the same on every machine, and the
            // simulator does not take every core of a shared machine.
            .compression_threads(0);
        let mut writer = options.create(BufWriter::new(file)).map_err(mcap_err)?;
        let mut channels = [0u16; 5];
        for topic in Topic::ALL {
            let text = schema::ros2msg(topic.type_name())
                .ok_or_else(|| SimError::Config(format!("no schema for {}", topic.type_name())))?;
            let schema =
                writer.add_schema(topic.type_name(), "ros2msg", text.as_bytes()).map_err(mcap_err)?;
            // No `offered_qos_profiles`: its YAML layout differs between rosbag2 releases, and
            // without it `ros2 bag play` offers its default QoS on every release.
            channels[topic.index()] =
                writer.add_channel(schema, topic.name(), "cdr", &BTreeMap::new()).map_err(mcap_err)?;
        }
        Ok(Self { writer, path: path.to_owned(), channels, sequence: [0; 5], messages: 0, last_time_ns: 0 })
    }

    /// Writes `message` on `topic` with log and publish time `time_ns`.
    pub fn write<T: Serialize>(&mut self, topic: Topic, time_ns: u64, message: &T) -> Result<(), SimError> {
        let i = topic.index();
        let header = mcap::records::MessageHeader {
            channel_id: self.channels[i],
            sequence: self.sequence[i],
            log_time: time_ns,
            publish_time: time_ns,
        };
        self.sequence[i] = self.sequence[i].wrapping_add(1);
        self.messages += 1;
        self.last_time_ns = self.last_time_ns.max(time_ns);
        self.writer
            .write_to_known_channel(&header, &encode_cdr(message))
            .map_err(|source| SimError::Mcap { path: self.path.clone(), source })
    }

    /// Writes the summary and footer and closes the file; returns the number of messages
    /// written and the log time of the last, nanoseconds.
    pub fn finish(mut self) -> Result<(u64, u64), SimError> {
        let mcap_err = |source| SimError::Mcap { path: self.path.clone(), source };
        self.writer.finish().map_err(mcap_err)?;
        let mut inner = self.writer.into_inner();
        std::io::Write::flush(&mut inner)
            .map_err(|source| SimError::Io { path: self.path.clone(), source })?;
        Ok((self.messages, self.last_time_ns))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::inputs::Input;
    use crate::profile::Profile;

    #[test]
    fn topics_are_the_husky_profiles() {
        let husky = Profile::built_in("husky").expect("built-in husky");
        for (input, topic) in [
            (Input::Goal, Topic::Goal),
            (Input::RawOdometry, Topic::RawOdometry),
            (Input::EkfOdometry, Topic::FusedOdometry),
            (Input::Imu, Topic::Imu),
            (Input::Scan, Topic::Scan),
        ] {
            // The goal is a list tried in order; the simulator writes RViz's topic, the second.
            assert!(husky.topic_candidates(input).contains(&topic.name()), "{input:?}");
        }
    }
}
