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

    /// Its place in [`Input::ALL`], for arrays kept per input.
    pub fn index(self) -> usize {
        // `ALL` lists the variants in declaration order (checked by `index_is_the_place_in_all`).
        self as usize
    }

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

/// An input is *silent* at a tick when its last usable message is older than this, seconds, or
/// than [`SILENT_AFTER_PERIODS`] of its mean period if that is longer (a slow topic is given
/// its own rhythm). The goal is never silent: it is sent once and held on purpose.
pub const SILENT_AFTER_S: f64 = 2.0;

/// See [`SILENT_AFTER_S`].
pub const SILENT_AFTER_PERIODS: f64 = 3.0;

/// Whether an input whose messages so far were `count` messages from `first_ns` to `last_ns` is
/// silent at `now_ns` ([`SILENT_AFTER_S`]); the period is the mean interval so far, so that it
/// can be told as the messages arrive (offline and live alike).
pub fn is_silent(now_ns: u64, first_ns: u64, last_ns: u64, count: u64) -> bool {
    let period_ns =
        if count >= 2 { last_ns.saturating_sub(first_ns) as f64 / (count - 1) as f64 } else { 0.0 };
    let limit_ns = (SILENT_AFTER_S * 1e9).max(SILENT_AFTER_PERIODS * period_ns);
    now_ns.saturating_sub(last_ns) as f64 > limit_ns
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
    /// Per tick, the inputs that were silent ([`is_silent`]) at it: bit `i` for
    /// `Input::ALL[i]`. The zero-order hold carries a dead sensor's last value on; this says so.
    /// Empty for ticks made by hand (then nothing is silent).
    pub silent: Vec<u8>,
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

    /// Log time of tick `k`, nanoseconds (saturating: the sampler emits no tick whose time
    /// overflows, so only a tick past the grid could).
    pub fn time_ns(&self, k: usize) -> u64 {
        self.start_ns.saturating_add((k as f64 * self.dt_s * 1e9).round() as u64)
    }

    /// Time of tick `k` since t_s, seconds.
    pub fn time_s(&self, k: usize) -> f64 {
        k as f64 * self.dt_s
    }

    /// The inputs silent at tick `k`, in [`Input::ALL`] order.
    pub fn silent_inputs(&self, k: usize) -> impl Iterator<Item = Input> + '_ {
        let mask = self.silent.get(k).copied().unwrap_or(0);
        Input::ALL.into_iter().enumerate().filter(move |(i, _)| mask & (1 << i) != 0).map(|(_, input)| input)
    }

    /// Whether `input` has a value at tick `k`: a held pose, goal or scan, or an IMU sample at
    /// or before it. What the health's warm-up asks of a vital's inputs ("heard so far").
    pub fn heard(&self, input: Input, k: usize) -> bool {
        match input {
            Input::EkfOdometry => self.ekf.get(k).is_some_and(Option::is_some),
            Input::RawOdometry => self.raw.get(k).is_some_and(Option::is_some),
            Input::Goal => self.goal.get(k).is_some_and(Option::is_some),
            Input::Scan => self.scan.get(k).is_some_and(Option::is_some),
            Input::Imu => {
                k < self.len() && self.imu_accel_z.first().is_some_and(|(t, _)| *t <= self.time_ns(k))
            }
        }
    }

    /// The ticks from `first` on, as if the grid had started there, for a live session that
    /// keeps a bounded history: tick `first` becomes tick 0 (`start_ns` its time), the scans no
    /// kept tick holds are dropped and the rest renumbered, and the IMU samples before
    /// `imu_from_ns` are dropped (a vital reads them over a window before each tick). Returns
    /// the ticks kept and how many scans were dropped from the front.
    ///
    /// The kept ticks' inputs are exactly as they were; what a vital computes from them differs
    /// only where it looks back past `first` (its lag, filter or window), which the caller keeps
    /// far enough back not to matter for the ticks still to come.
    pub fn keep_from(&self, first: usize, imu_from_ns: u64) -> (Ticks, u32) {
        let first = first.min(self.len());
        let dropped_scans =
            self.scan[first..].iter().flatten().copied().min().unwrap_or(self.scans.len() as u32);
        let dropped_scans = dropped_scans.min(self.scans.len() as u32);
        let imu_from = self.imu_accel_z.partition_point(|(t, _)| *t < imu_from_ns);
        let ticks = Ticks {
            start_ns: self.time_ns(first),
            dt_s: self.dt_s,
            ekf: self.ekf[first..].to_vec(),
            raw: self.raw[first..].to_vec(),
            goal: self.goal[first..].to_vec(),
            scan: self.scan[first..].iter().map(|i| i.map(|i| i - dropped_scans)).collect(),
            scans: self.scans[dropped_scans as usize..].to_vec(),
            imu_accel_z: self.imu_accel_z[imu_from..].to_vec(),
            last_goal_ns: self.last_goal_ns,
            end_ns: self.end_ns,
            silent: self.silent.get(first..).map(<[u8]>::to_vec).unwrap_or_default(),
            inputs: self.inputs.clone(),
            warnings: Vec::new(),
        };
        (ticks, dropped_scans)
    }

    /// The status of `input`.
    pub fn status(&self, input: Input) -> &InputStatus {
        self.inputs.iter().find(|(i, _)| *i == input).map(|(_, s)| s).unwrap_or(&InputStatus::NotMapped)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn index_is_the_place_in_all() {
        for (i, input) in Input::ALL.iter().enumerate() {
            assert_eq!(input.index(), i, "{input:?}");
        }
    }

    #[test]
    fn silence_is_two_seconds_or_three_mean_periods_whichever_is_longer() {
        const S: u64 = 1_000_000_000;
        // 50 Hz from 0 to 10 s: 2 s of silence is allowed, not a nanosecond more.
        assert!(!is_silent(12 * S, 0, 10 * S, 501));
        assert!(is_silent(12 * S + 1, 0, 10 * S, 501));
        // One message every 5 s: three periods, 15 s.
        assert!(!is_silent(25 * S, 0, 10 * S, 3));
        assert!(is_silent(25 * S + 1, 0, 10 * S, 3));
        // A single message has no period yet: 2 s.
        assert!(!is_silent(3 * S, S, S, 1) && is_silent(3 * S + 1, S, S, 1));
        // A message after the tick (never, in time order) is not silence.
        assert!(!is_silent(S, 0, 2 * S, 3));
    }
}
