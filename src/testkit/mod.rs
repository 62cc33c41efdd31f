//! What the tests and the fuzz seeds write recordings with: the messages
//! ([`messages`]: a header, an odometry, an IMU reading, a scan, a pose, in either encoding),
//! and the containers ([`mcap`]: an MCAP file of any messages; [`bag`]: a ROS 1 bag, with
//! every chunk compression and with or without its index; [`db3`]: a rosbag2 SQLite file, or a
//! rosbag2 directory of them, split or compressed). Every writer takes the same
//! [`Message`], so one drive can be written in every container and spelling the readers take.
//! [`ticks`] makes sampled inputs directly, for the tests that need hours of them. [`fuzz`]
//! holds what each fuzz target runs on its input, so that `cargo test` replays the seeds
//! through the same code.
//!
//! Compiled for this crate's own unit tests and, with the `testkit` feature, for the
//! integration tests (through the self dev-dependency in Cargo.toml) and the fuzz crate. Not
//! part of the tool: it writes what a test asks for, not what a robot would record. The
//! simulator (`sim`) writes real recordings with its own streaming writer; this kit stamps its
//! ROS 2 headers and takes its schemas from the simulator's (`export::schema`), so that both agree.

pub mod bag;
pub mod db3;
pub mod fuzz;
pub mod mcap;
pub mod messages;
pub mod ticks;

/// One encoded message, ready for any container.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Message {
    /// The topic, as the recording spells it.
    pub topic: String,
    /// The type name, in the spelling of the payload's encoding.
    pub type_name: String,
    /// Log time, nanoseconds since the epoch.
    pub t_ns: u64,
    /// The payload.
    pub data: Vec<u8>,
}

impl Message {
    /// A message on `topic` of `type_name` logged at `t_ns`.
    pub fn new(topic: impl Into<String>, type_name: impl Into<String>, t_ns: u64, data: Vec<u8>) -> Self {
        Self { topic: topic.into(), type_name: type_name.into(), t_ns, data }
    }
}

/// The topics of `messages`, each once, in the order of their first message: the order in
/// which every writer of the kit gives them their channel or connection.
pub fn topics(messages: &[Message]) -> Vec<&Message> {
    let mut out: Vec<&Message> = Vec::new();
    for m in messages {
        if !out.iter().any(|t| t.topic == m.topic) {
            out.push(m);
        }
    }
    out
}

/// What a writer puts where a recording holds a type's definition (the readers parse none).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Schema {
    /// This text for every type; a bag's connections then carry [`bag::PLACEHOLDER_MD5`].
    Placeholder(&'static str),
    /// Each type's own definition ([`messages::definition`]) and, in a bag, its MD5 sum
    /// ([`messages::md5sum`]), as `rosbag record` and `ros2 bag record` write them.
    Real,
}

impl Schema {
    /// The definition of the type `type_name` (either spelling).
    pub fn definition(self, type_name: &str) -> String {
        match (self, crate::recording::RosType::from_name(type_name)) {
            (Self::Real, Some(ty)) => messages::definition(ty),
            (Self::Placeholder(text), _) => text.to_owned(),
            (Self::Real, None) => String::new(),
        }
    }

    /// The ROS 1 MD5 sum of the type `type_name`.
    pub fn md5sum(self, type_name: &str) -> &'static str {
        match (self, crate::recording::RosType::from_name(type_name)) {
            (Self::Real, Some(ty)) => messages::md5sum(ty),
            _ => bag::PLACEHOLDER_MD5,
        }
    }
}

/// A test whose outside tool (a Python package, the `rerun` CLI) is missing skips, saying
/// `what` is missing; under CI (the `CI` variable set, as `.ci/run` sets it) it fails instead,
/// so that a missing install step shows rather than passing green. Data that may be absent (the
/// shared recordings) is not a tool: those tests skip everywhere.
pub fn missing_tool(what: &str) {
    let ci = std::env::var("CI").is_ok_and(|v| !v.is_empty() && v != "0" && v != "false");
    assert!(!ci, "{what}, and CI is set: .ci/run should have installed it");
    eprintln!("skipping: {what}");
}

/// The one-hour simulated patrol (the simulator's patrol scenario) as an MCAP: simulated on first
/// use into the temporary directory, and kept there for the next run. What the read and live
/// benchmarks read.
pub fn cached_patrol_hour() -> std::path::PathBuf {
    use crate::sim::{self, Condition, Scenario, SimConfig};
    let dir = std::env::temp_dir().join("robot-vitals-bench");
    let path = dir.join("patrol_1h.mcap");
    if !path.is_file() {
        std::fs::create_dir_all(&dir).expect("bench cache directory");
        let mut config = SimConfig::for_scenario(Scenario::of(&[Condition::Patrol]));
        config.duration_s = Some(3600.0);
        // Written beside the cache file and renamed, so that an interrupted run leaves no half file.
        let partial = dir.join("patrol_1h.mcap.partial");
        eprintln!("simulating the one-hour patrol into {} (once)", path.display());
        sim::simulate(&config, &partial).expect("simulate the one-hour patrol");
        std::fs::rename(&partial, &path).expect("move the recording into the cache");
    }
    path
}
