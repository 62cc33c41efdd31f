//! The settings a profile holds, as plain data: the robot, the topic of each role, the tick
//! grid, the task, each vital's switch, weight and constants, and the health.
//!
//! They live apart from [`crate::profile`] (which reads, checks and writes them) so that the
//! vitals and the health can take the settings they read without depending on the profile:
//! a vital's [`Context`](crate::vitals::Context) is made from its own [`VitalSettings`] and
//! the [`RobotSettings`].

use indexmap::IndexMap;
use serde::{Deserialize, Serialize};

use crate::health::Combine;

/// The robot's name and speeds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSettings {
    /// Name, for display.
    pub name: String,
    /// Speed of an unhindered approach to the goal, m/s: the goal progress vital's ideal.
    pub nominal_speed: f64,
    /// Speed it can never reach on its own, m/s: the velocity vital's runaway threshold.
    pub max_speed: f64,
}

/// The topic of each role.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Topics {
    /// Fused odometry (`nav_msgs/Odometry`, e.g. robot_localization's `/odometry/filtered`).
    pub ekf_odometry: Option<String>,
    /// Raw wheel odometry (`nav_msgs/Odometry`).
    pub raw_odometry: Option<String>,
    /// IMU (`sensor_msgs/Imu`).
    pub imu: Option<String>,
    /// 2-D laser (`sensor_msgs/LaserScan`).
    pub scan: Option<String>,
    /// Goal (`geometry_msgs/PoseStamped` or `PoseWithCovarianceStamped`): one topic, or a list
    /// tried in order (move_base republishes every goal on `/move_base/current_goal`; RViz's
    /// go here on `/move_base_simple/goal`).
    pub goal: Option<TopicChoice>,
}

/// One topic, or several tried in order: the first that the recording has fills the role.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum TopicChoice {
    /// A single topic.
    One(String),
    /// Topics in the order they are tried.
    InOrder(Vec<String>),
}

impl TopicChoice {
    /// The topic names, in the order they are tried (empty names left out).
    pub fn names(&self) -> Vec<&str> {
        match self {
            Self::One(t) => vec![t.as_str()],
            Self::InOrder(ts) => ts.iter().map(String::as_str).collect(),
        }
        .into_iter()
        .filter(|t| !t.is_empty())
        .collect()
    }
}

/// A goal position given in the profile, metres in the odometry frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FixedGoal {
    /// x, metres.
    pub x: f64,
    /// y, metres.
    pub y: f64,
}

/// The tick grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sampling {
    /// Ticks per second; the paper samples once a second (§III).
    pub rate_hz: f64,
}

impl Default for Sampling {
    fn default() -> Self {
        Self { rate_hz: 1.0 }
    }
}

/// When the task is done.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Task {
    /// Planar distance to the last goal at which it counts as reached, metres.
    pub goal_tolerance: f64,
    /// The paper's end of a failed trial (§V: "if the robot is stuck … for 30 seconds despite
    /// resetting the goal, the experimental trial is terminated"): the task is aborted at the
    /// first tick by which the fused position has stayed within `goal_tolerance` of where it
    /// was this many seconds earlier, short of the goal. `None` (the default): never aborted,
    /// the analysis runs to the goal or to the end of the recording.
    #[serde(default)]
    pub abort_after_s: Option<f64>,
}

impl Default for Task {
    fn default() -> Self {
        Self { goal_tolerance: 0.5, abort_after_s: None }
    }
}

/// One vital's switch, weight and parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VitalSettings {
    /// Whether it takes part in the health.
    #[serde(default = "yes")]
    pub enabled: bool,
    /// w_v, its weight in the health's combination (§IV: all 1 in the paper).
    #[serde(default = "one")]
    pub weight: f64,
    /// Its parameters, by the keys of its [`crate::vitals::ParamSpec`]s.
    #[serde(flatten)]
    pub params: IndexMap<String, ParamValue>,
}

impl Default for VitalSettings {
    fn default() -> Self {
        Self { enabled: true, weight: 1.0, params: IndexMap::new() }
    }
}

fn yes() -> bool {
    true
}
fn one() -> f64 {
    1.0
}

/// A parameter value: a number, or a flag.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(untagged)]
pub enum ParamValue {
    /// On or off.
    Flag(bool),
    /// A number.
    Number(f64),
}

// By hand rather than `untagged`, whose error ("data did not match any variant of untagged enum
// ParamValue") says neither what was found nor what would do: a YAML `10000# comment` (no space
// before the `#`) is a string, and the message should say so.
impl<'de> Deserialize<'de> for ParamValue {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl serde::de::Visitor<'_> for Visitor {
            type Value = ParamValue;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a number, or true/false for a flag")
            }
            fn visit_bool<E>(self, v: bool) -> Result<ParamValue, E> {
                Ok(ParamValue::Flag(v))
            }
            fn visit_i64<E>(self, v: i64) -> Result<ParamValue, E> {
                Ok(ParamValue::Number(v as f64))
            }
            fn visit_u64<E>(self, v: u64) -> Result<ParamValue, E> {
                Ok(ParamValue::Number(v as f64))
            }
            fn visit_f64<E>(self, v: f64) -> Result<ParamValue, E> {
                Ok(ParamValue::Number(v))
            }
        }
        deserializer.deserialize_any(Visitor)
    }
}

impl ParamValue {
    /// As a number (flags: 1 or 0).
    pub fn as_f64(self) -> f64 {
        match self {
            Self::Flag(b) => f64::from(u8::from(b)),
            Self::Number(x) => x,
        }
    }
}

/// The health's settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HealthSettings {
    /// How the vitals combine.
    pub combine: Combine,
    /// Ticks in the entropy window (§IV: 10).
    pub window: usize,
    /// Base of the logarithm (§IV: 10).
    pub log_base: f64,
    /// An adverse event is a run of ticks with health below this (§VI: −1.4 preceded failures).
    pub alarm_below: f64,
    /// A second alarm rule: a run of ticks whose health window has a mean P(suffering) above
    /// this is an adverse event too (`null`: off). The entropy reads P = 1 as healthy as P = 0,
    /// so without it a robot certainly suffering can sit above the alarm.
    #[serde(default = "half")]
    pub alarm_p_above: Option<f64>,
    /// The alarm a robot acts on: which rule raises it and how it is latched
    /// ([`crate::alarm`]). Left out: today's `suffering` rule, unlatched.
    #[serde(default)]
    pub alarm: AlarmSettings,
}

fn half() -> Option<f64> {
    Some(0.5)
}

impl Default for HealthSettings {
    fn default() -> Self {
        Self {
            combine: Combine::Mean,
            window: 10,
            log_base: 10.0,
            alarm_below: -1.4,
            alarm_p_above: half(),
            alarm: AlarmSettings::default(),
        }
    }
}

/// Which rule raises the alarm (`health.alarm.rule`); [`crate::alarm`] gives each its formula
/// and its source.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum AlarmKind {
    /// The paper's (§VI): the health below `health.alarm_below`.
    Paper,
    /// The paper's, or the health window's mean P(suffering) above `health.alarm_p_above`.
    #[default]
    Suffering,
    /// One vital's P above `p_on` for `ticks` consecutive ticks (NEWS2's single-parameter
    /// escalation).
    Persistence,
    /// A one-sided CUSUM (Page 1954) on each vital's P above its nominal `reference`.
    Cusum,
}

impl AlarmKind {
    /// Every rule, the paper's first.
    pub const ALL: [AlarmKind; 4] = [Self::Paper, Self::Suffering, Self::Persistence, Self::Cusum];

    /// The profile's spelling.
    pub fn key(self) -> &'static str {
        match self {
            Self::Paper => "paper",
            Self::Suffering => "suffering",
            Self::Persistence => "persistence",
            Self::Cusum => "cusum",
        }
    }
}

/// `health.alarm`: the rule, its constants, and the latch every rule's output goes through.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AlarmSettings {
    /// The rule.
    pub rule: AlarmKind,
    /// `persistence`: the level one vital's P must exceed.
    pub p_on: f64,
    /// `persistence`: for this many consecutive ticks (the same vital).
    pub ticks: usize,
    /// `persistence`: the alarm may clear once every vital's P is at or below this.
    pub p_off: f64,
    /// `cusum`: the slack κ, in P, taken off each tick's excess over the reference.
    pub cusum_slack: f64,
    /// `cusum`: the sum h at which the alarm is raised.
    pub cusum_threshold: f64,
    /// `cusum`: each vital's nominal P (what `fit --alarm` measures on nominal runs); a vital
    /// left out has 0.
    pub reference: IndexMap<String, f64>,
    /// The latch: consecutive ticks the rule's clear condition must hold before the alarm
    /// clears (1: at the first).
    pub clear_ticks: usize,
    /// The latch: once raised, the alarm holds at least this long, seconds.
    pub min_duration_s: f64,
}

impl Default for AlarmSettings {
    fn default() -> Self {
        Self {
            rule: AlarmKind::Suffering,
            p_on: 0.5,
            ticks: 2,
            p_off: 0.3,
            cusum_slack: 0.05,
            cusum_threshold: 1.0,
            reference: IndexMap::new(),
            clear_ticks: 1,
            min_duration_s: 0.0,
        }
    }
}
