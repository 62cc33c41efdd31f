//! The sampled inputs: what the vitals read, on the tick grid.
//!
//! [`Input`] names a role a topic can fill, [`InputStatus`] says whether the recording filled
//! it, and [`Ticks`] holds every input's values, one per tick. [`crate::sampling`] makes
//! [`Ticks`] from a recording; [`crate::vitals`] read them. The types live apart from both so
//! that neither the vitals nor the profile depend on how a recording is read.

use std::fmt;

use crate::recording::{Pose2, RosType, Scan, Warning};

/// A sampled input a vital can read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Input {
    /// The fused (EKF) odometry pose, `topics.ekf_odometry`.
    EkfOdometry,
    /// The raw wheel odometry pose, `topics.raw_odometry`.
    RawOdometry,
    /// The IMU, `topics.imu`.
    Imu,
    /// The laser scan, `topics.scan`.
    Scan,
    /// The goal: `topics.goal`, or the profile's fixed `goal`.
    Goal,
}

impl Input {
    /// Every input, in profile order.
    pub const ALL: [Input; 5] = [Self::EkfOdometry, Self::RawOdometry, Self::Imu, Self::Scan, Self::Goal];

    /// The profile key under `topics`.
    pub fn role(self) -> &'static str {
        match self {
            Self::EkfOdometry => "ekf_odometry",
            Self::RawOdometry => "raw_odometry",
            Self::Imu => "imu",
            Self::Scan => "scan",
            Self::Goal => "goal",
        }
    }

    /// Whether a topic of type `ty` can fill this input.
    pub fn accepts(self, ty: RosType) -> bool {
        match self {
            Self::EkfOdometry | Self::RawOdometry => ty == RosType::Odometry,
            Self::Imu => ty == RosType::Imu,
            Self::Scan => ty == RosType::LaserScan,
            Self::Goal => matches!(ty, RosType::PoseStamped | RosType::PoseWithCovarianceStamped),
        }
    }
}

/// Whether an input could be sampled from the recording, and if not, why.
#[derive(Debug, Clone, PartialEq)]
pub enum InputStatus {
    /// Sampled from this topic.
    Topic(String),
    /// The goal is the profile's fixed `goal`, and why: no goal topic mapped, none of them in
    /// the recording, or none with a usable message.
    FixedGoal(String),
    /// The profile maps no topic to it.
    NotMapped,
    /// The profile's topic is not in the recording.
    Missing(String),
    /// The topic is there with a type that cannot fill this input.
    WrongType {
        /// The topic.
        topic: String,
        /// Its recorded type.
        found: String,
    },
    /// The topic's messages are in an encoding this tool does not decode.
    UnknownEncoding {
        /// The topic.
        topic: String,
        /// The recorded encoding.
        encoding: String,
    },
    /// The topic is there but no message on it could be used.
    NoMessages(String),
}

impl InputStatus {
    /// Whether the input has values.
    pub fn available(&self) -> bool {
        matches!(self, Self::Topic(_) | Self::FixedGoal(_))
    }
}

impl fmt::Display for InputStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Topic(t) => write!(f, "from {t}"),
            Self::FixedGoal(why) => write!(f, "fixed goal from the profile ({why})"),
            Self::NotMapped => write!(f, "no topic mapped in the profile"),
            Self::Missing(t) => write!(f, "no {t} topic in the recording"),
            Self::WrongType { topic, found } => write!(f, "{topic} is a {found}"),
            Self::UnknownEncoding { topic, encoding } => {
                write!(f, "{topic} is in encoding `{encoding}`, which is not decoded")
            }
            Self::NoMessages(t) => write!(f, "no usable message on {t}"),
        }
    }
}

/// The sampled inputs of one recording on the tick grid: what every vital reads.
#[derive(Debug, Clone, Default)]
pub struct Ticks {
    /// t_s, log time of tick 0, nanoseconds.
    pub start_ns: u64,
    /// Δ, seconds.
    pub dt_s: f64,
    /// Fused pose per tick.
    pub ekf: Vec<Option<Pose2>>,
    /// Raw odometry pose per tick.
    pub raw: Vec<Option<Pose2>>,
    /// Goal position per tick.
    pub goal: Vec<Option<[f64; 2]>>,
    /// Index into `scans` of the latest scan at or before each tick.
    pub scan: Vec<Option<u32>>,
    /// The scans held by some tick, each once.
    pub scans: Vec<Scan>,
    /// Every IMU message as (log time ns, linear_acceleration.z m/s²), in log-time order.
    pub imu_accel_z: Vec<(u64, f64)>,
    /// Log time of the last goal message, when the goal comes from a topic.
    pub last_goal_ns: Option<u64>,
    /// Log time of the last message on a mapped topic.
    pub end_ns: u64,
    /// Status of each input, in [`Input::ALL`] order.
    pub inputs: Vec<(Input, InputStatus)>,
    /// What went wrong on the way, message by message.
    pub warnings: Vec<Warning>,
}

impl Ticks {
    /// Number of ticks.
    pub fn len(&self) -> usize {
        self.ekf.len()
    }

    /// Whether there are no ticks.
    pub fn is_empty(&self) -> bool {
        self.ekf.is_empty()
    }

    /// Log time of tick `k`, nanoseconds.
    pub fn time_ns(&self, k: usize) -> u64 {
        self.start_ns + (k as f64 * self.dt_s * 1e9).round() as u64
    }

    /// Time of tick `k` since t_s, seconds.
    pub fn time_s(&self, k: usize) -> f64 {
        k as f64 * self.dt_s
    }

    /// The status of `input`.
    pub fn status(&self, input: Input) -> &InputStatus {
        self.inputs.iter().find(|(i, _)| *i == input).map(|(_, s)| s).unwrap_or(&InputStatus::NotMapped)
    }
}
