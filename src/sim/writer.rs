//! Writing the simulated topics as a ROS 2 MCAP file, the way `ros2 bag record -s mcap` does:
//! profile `ros2`, `ros2msg` schemas, CDR payloads, zstd-compressed chunks, and a summary with
//! chunk indexes and statistics ([`crate::export::writer`]), written as the simulation goes so
//! that memory stays bounded.

use std::path::Path;

use serde::Serialize;

use super::SimError;
use super::platform::Topics;
use crate::export::writer::McapWriter;

/// A simulated topic, by role; [`Topic::name`] is the husky profile's name for it
/// (`profiles/husky.yaml`), [`Topic::name_in`] another robot's.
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

    /// The Husky's topic name.
    pub fn name(self) -> &'static str {
        self.name_in(&super::platform::HUSKY.topics)
    }

    /// The topic name among a robot's `topics`.
    pub fn name_in(self, topics: &Topics) -> &'static str {
        match self {
            Self::Goal => topics.goal,
            Self::RawOdometry => topics.raw_odometry,
            Self::FusedOdometry => topics.fused_odometry,
            Self::Imu => topics.imu,
            Self::Scan => topics.scan,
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

/// An MCAP file being written, its five channels declared up front as `ros2 bag record` does.
pub struct SimWriter {
    writer: McapWriter,
    channels: [u16; 5],
}

impl SimWriter {
    /// Creates `path` and writes the header, schemas and channels, the topics named as in
    /// `topics`.
    pub fn create(path: &Path, topics: &Topics) -> Result<Self, SimError> {
        let library = concat!("robot-vitals ", env!("CARGO_PKG_VERSION"), " simulator");
        let mut writer = McapWriter::create(path, "ros2", library)?;
        let mut channels = [0u16; 5];
        for topic in Topic::ALL {
            channels[topic.index()] = writer.add_ros2_channel(topic.name_in(topics), topic.type_name())?;
        }
        Ok(Self { writer, channels })
    }

    /// Writes `message` on `topic` with log and publish time `time_ns`.
    pub fn write<T: Serialize>(&mut self, topic: Topic, time_ns: u64, message: &T) -> Result<(), SimError> {
        Ok(self.writer.write_cdr(self.channels[topic.index()], time_ns, message)?)
    }

    /// Writes the summary and footer and closes the file; returns the number of messages
    /// written and the log time of the last, nanoseconds.
    pub fn finish(self) -> Result<(u64, u64), SimError> {
        Ok(self.writer.finish()?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::inputs::Input;
    use crate::profile::Profile;
    use crate::sim::platform::RobotModel;

    #[test]
    fn topics_are_each_robots_profiles() {
        for model in [RobotModel::Husky, RobotModel::TurtleBot] {
            let profile = Profile::built_in(model.name()).expect("built-in profile");
            for (input, topic) in [
                (Input::Goal, Topic::Goal),
                (Input::RawOdometry, Topic::RawOdometry),
                (Input::EkfOdometry, Topic::FusedOdometry),
                (Input::Imu, Topic::Imu),
                (Input::Scan, Topic::Scan),
            ] {
                // The husky's goal is a list tried in order; the simulator writes RViz's topic.
                let name = topic.name_in(&model.platform().topics);
                assert!(profile.topic_candidates(input).contains(&name), "{model:?} {input:?}");
            }
        }
        assert_eq!(Topic::Scan.name(), "/front/scan");
    }
}
