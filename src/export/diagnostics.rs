//! The analysis as ROS messages: one tick as a `diagnostic_msgs/msg/DiagnosticArray` (what
//! the diagnostic aggregator, `rqt_robot_monitor` through it, and Foxglove's Diagnostics panel
//! read), and a number as a `std_msgs/msg/Float64`; both serialised as CDR by [`to_cdr`]. The
//! MCAP export ([`super::mcap`]) writes them, and a live monitor publishes the same messages.
//!
//! The model. A tick's array holds the health's status, named [`STATUS_NAME`], then one status
//! per vital (`robot_vitals: <id>`, [`vital_status`]), so that a diagnostics viewer shows which
//! vital is suffering. Every status's `hardware_id` is the robot's slug ([`hardware_id`]:
//! `clearpath_husky_a200`, no spaces: PlotJuggler puts it in series paths).
//!
//! The health's level ([`level`]):
//! - **STALE** (3) when the tick cannot be judged: an input the profile maps had been silent at
//!   it ([`crate::inputs::is_silent`]: no usable message for 2 s, or 3 of its mean periods),
//!   so that its vitals are running on a held value; or the health is not defined at it once
//!   the warm-up is over (no vital observed).
//! - **OK** while the health warms up (not defined yet: not every observed vital has had a P
//!   over a whole window), saying so (`warming up (k of N ticks)`, or `of at least N` while
//!   the analysis cannot tell N yet, live): a STALE item turns the
//!   aggregator's whole group to ERROR, so STALE there would show every robot in error at each
//!   start.
//! - **ERROR** (2) when the alarm is raised at the tick (`health.alarm`: its rule, the paper's
//!   −1.4 of §VI or another, and its latch; [`crate::alarm`]): what the robot is told, the same
//!   as `/robot_vitals/alarm`.
//! - **WARN** (1) when the health is within [`WARN_MARGIN`] above the alarm level, or below it
//!   without the alarm (another rule, or a latch, holds it off).
//! - **OK** (0) otherwise.
//!
//! Its `values` are the tick's row of the CSV export keyed by the CSV's column names
//! (`health`, `p_suffering`, `<id>.signal`, `<id>.event`, `<id>.p` for each vital, `alarm`),
//! each number in the CSV's own text (Rust's shortest round-trip form, so it reads back
//! exactly) and an unobserved value the CSV's empty cell, not `nan`: a NaN would claim a value
//! was computed. A last key `silent` lists the silent inputs' roles (comma-separated, empty
//! for none).

use serde::Serialize;

use crate::analysis::{Analysis, Observability};
use crate::health::AlarmRule;
use crate::inputs::{Input, InputStatus};
use crate::recording::messages::{Header2, Time2, encode_cdr};
use crate::vitals::{Stage, registry};

/// The name of the health's status, the first of every array.
pub const STATUS_NAME: &str = "robot_vitals: health";

/// What every status's name starts with: the aggregator's analyzer groups them by it.
pub const STATUS_PREFIX: &str = "robot_vitals: ";

/// A vital whose P(suffering | event) is at least this is WARN: more likely suffering than not.
pub const VITAL_WARN_P: f64 = 0.5;

/// A health this far above the alarm level or less is WARN, in health units.
pub const WARN_MARGIN: f64 = 0.2;

/// `diagnostic_msgs/msg/DiagnosticStatus` levels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
#[repr(u8)]
pub enum Level {
    /// `OK`.
    Ok = 0,
    /// `WARN`.
    Warn = 1,
    /// `ERROR`.
    Error = 2,
    /// `STALE`.
    Stale = 3,
}

/// `diagnostic_msgs/msg/KeyValue`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct KeyValue {
    /// The label.
    pub key: String,
    /// The value, as text.
    pub value: String,
}

/// `diagnostic_msgs/msg/DiagnosticStatus`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DiagnosticStatus {
    /// [`Level`] as its byte (a CDR octet).
    pub level: u8,
    /// What reports: [`STATUS_NAME`], or `robot_vitals: <vital id>`.
    pub name: String,
    /// The level in words, with the number that set it.
    pub message: String,
    /// The robot: [`hardware_id`] of the profile's `robot.name`.
    pub hardware_id: String,
    /// The tick's values (see the module doc).
    pub values: Vec<KeyValue>,
}

/// `diagnostic_msgs/msg/DiagnosticArray`.
#[derive(Debug, Clone, Serialize)]
pub struct DiagnosticArray {
    /// Stamped with the tick's log time; no frame.
    pub header: Header2,
    /// The health's status, then one per vital in the registry's order.
    pub status: Vec<DiagnosticStatus>,
}

/// `std_msgs/msg/Float64`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Float64 {
    /// The number.
    pub data: f64,
}

/// `std_msgs/msg/Bool`: the alarm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Bool {
    /// Raised.
    pub data: bool,
}

/// A message as ROS 2 CDR (little endian, with its encapsulation header).
pub fn to_cdr<T: Serialize>(message: &T) -> Vec<u8> {
    encode_cdr(message)
}

/// `builtin_interfaces/Time` of a log time in nanoseconds since the epoch. Past 2038 the
/// seconds no longer fit ROS 2's `int32` and are clamped to its largest.
pub fn ros_time(time_ns: u64) -> Time2 {
    let sec = i32::try_from(time_ns / 1_000_000_000).unwrap_or(i32::MAX);
    Time2 { sec, nanosec: (time_ns % 1_000_000_000) as u32 }
}

/// The robot's name as a `hardware_id`: lower case, each run of anything but letters and
/// digits one `_` (`Clearpath Husky A200` → `clearpath_husky_a200`); `robot` when nothing is left.
pub fn hardware_id(robot_name: &str) -> String {
    let mut out = String::new();
    for c in robot_name.chars() {
        if c.is_ascii_alphanumeric() {
            out.push(c.to_ascii_lowercase());
        } else if !out.is_empty() && !out.ends_with('_') {
            out.push('_');
        }
    }
    let out = out.trim_end_matches('_').to_owned();
    if out.is_empty() { "robot".to_owned() } else { out }
}

/// The level of a tick from its health, its alarm rule, the alarm level, whether an input was
/// silent at it and whether the health is still warming up there (see the module doc).
pub fn level(
    health: Option<f64>,
    alarm: Option<AlarmRule>,
    alarm_below: f64,
    silent: bool,
    warming_up: bool,
) -> Level {
    match health {
        _ if silent => Level::Stale,
        None if warming_up => Level::Ok,
        None => Level::Stale,
        // ERROR is the alarm (its rule and latch, `health.alarm`): what the robot is told.
        Some(_) if alarm.is_some() => Level::Error,
        Some(h) if h <= alarm_below + WARN_MARGIN => Level::Warn,
        Some(_) => Level::Ok,
    }
}

/// How every exported text writes a number: Rust's shortest round-trip form, so that a value
/// read back is the value computed; empty when unobserved. The CSV export writes the same.
pub fn number_text(v: Option<f64>) -> String {
    v.map(|v| format!("{v}")).unwrap_or_default()
}

fn input_name(analysis: &Analysis, input: Input) -> String {
    match analysis.ticks().status(input) {
        InputStatus::Topic(topic) => format!("{} ({topic})", input.role()),
        _ => input.role().to_owned(),
    }
}

/// Whether the health is still warming up at tick `k`: not defined there nor at any tick
/// before, while a vital is observed (so that it will be, once the vitals fill their windows).
pub fn warming_up(analysis: &Analysis, k: usize) -> bool {
    let observed =
        (0..registry().len()).any(|i| matches!(analysis.observability(i), Observability::Observed));
    observed && analysis.health().iter().take(k + 1).all(Option::is_none)
}

/// How long the health's warm-up lasts, ticks, as far as `analysis` tells at tick `k`: its own
/// warm-up ([`crate::analysis::Summary::warm_up_ticks`]) once the health is defined somewhere
/// in it (a recording's whole analysis); while it is not yet (a live one still warming up), a
/// lower bound (`false`): the health window, and more than `k`.
pub fn warm_up_length(analysis: &Analysis, k: usize) -> (usize, bool) {
    let first = analysis.health().iter().position(Option::is_some);
    match first {
        Some(n) => (n, true),
        None => (analysis.profile().health.window.max(k + 1), false),
    }
}

/// The status of tick `k` of `analysis` (`k` < `analysis.len()`; past it, the values are empty
/// and the level STALE).
pub fn diagnostic_status(analysis: &Analysis, k: usize) -> DiagnosticStatus {
    let at = |series: &[Option<f64>]| series.get(k).copied().flatten();
    let health = at(analysis.health());
    let alarm = analysis.alarms().get(k).copied().flatten();
    let silent: Vec<Input> = analysis.ticks().silent_inputs(k).collect();
    let alarm_below = analysis.profile().health.alarm_below;
    let warming = k < analysis.len() && warming_up(analysis, k);
    let level = level(health, alarm, alarm_below, !silent.is_empty(), warming);
    let health_text = health.map(|h| format!("{h:.3}")).unwrap_or_default();
    let message = match level {
        Level::Stale if !silent.is_empty() => {
            let names: Vec<String> = silent.iter().map(|i| input_name(analysis, *i)).collect();
            format!("stale: no message on {} for longer than the silence limit", names.join(", "))
        }
        Level::Stale => {
            "stale: no health at this tick (no observed vital has a P over a whole window)".to_owned()
        }
        Level::Ok if health.is_none() => match warm_up_length(analysis, k) {
            (n, true) => format!("warming up ({} of {n} ticks)", k + 1),
            (n, false) => format!("warming up ({} of at least {n} ticks)", k + 1),
        },
        Level::Error if alarm == Some(AlarmRule::Suffering) => {
            let mean = at(analysis.window_mean_p()).map(|p| format!("{p:.3}")).unwrap_or_default();
            let limit = analysis.profile().health.alarm_p_above.map(|p| p.to_string()).unwrap_or_default();
            format!("alarm: window mean P(suffering) {mean} above {limit} (health {health_text})")
        }
        Level::Error if matches!(alarm, Some(AlarmRule::Persistence | AlarmRule::Cusum)) => {
            let rule = alarm.map_or("", |r| r.name());
            format!("alarm ({rule} rule): a vital's P stays high (health {health_text})")
        }
        Level::Error => format!("alarm: health {health_text} below {alarm_below}"),
        Level::Warn if health.is_some_and(|h| h < alarm_below) => {
            format!(
                "health {health_text} below {alarm_below}, but the alarm (its rule and latch) is not raised"
            )
        }
        Level::Warn => format!("health {health_text}, within {WARN_MARGIN} of the alarm level {alarm_below}"),
        Level::Ok => format!("health {health_text}"),
    };
    let mut values = vec![
        KeyValue { key: "health".into(), value: number_text(health) },
        KeyValue { key: "p_suffering".into(), value: number_text(at(analysis.p_suffering())) },
    ];
    for (i, v) in registry().iter().enumerate() {
        let view = analysis.vital(i);
        for stage in Stage::ALL {
            values.push(KeyValue {
                key: format!("{}.{}", v.id(), stage.column()),
                value: number_text(at(view.stage(stage))),
            });
        }
    }
    values.push(KeyValue { key: "alarm".into(), value: alarm.map_or("", |r| r.name()).to_owned() });
    let silent_roles: Vec<&str> = silent.iter().map(|i| i.role()).collect();
    values.push(KeyValue { key: "silent".into(), value: silent_roles.join(",") });
    DiagnosticStatus {
        level: level as u8,
        name: STATUS_NAME.to_owned(),
        message,
        hardware_id: hardware_id(&analysis.profile().robot.name),
        values,
    }
}

/// The status of vital `i` at tick `k`: WARN when its P(suffering | event) is at least
/// [`VITAL_WARN_P`], else OK (also unobserved, or before its first P: a vital the robot cannot
/// show is no fault of the robot's, and the health's status says when a tick cannot be judged).
/// Its values: `signal`, `event`, `p` in the CSV's text.
pub fn vital_status(analysis: &Analysis, i: usize, k: usize) -> DiagnosticStatus {
    let vital = &registry()[i];
    let view = analysis.vital(i);
    let at = |series: &[Option<f64>]| series.get(k).copied().flatten();
    let (signal, event, p) = (at(view.signal), at(view.event), at(view.p));
    let (level, message) = match (analysis.observability(i), p) {
        (Observability::Unobserved(why), _) => (Level::Ok, format!("not observed: {why}")),
        (_, None) => (Level::Ok, "no P yet at this tick".to_owned()),
        (_, Some(p)) if p >= VITAL_WARN_P => (Level::Warn, format!("suffering: P {p:.3}")),
        (_, Some(p)) => (Level::Ok, format!("P {p:.3}")),
    };
    DiagnosticStatus {
        level: level as u8,
        name: format!("{STATUS_PREFIX}{}", vital.id()),
        message,
        hardware_id: hardware_id(&analysis.profile().robot.name),
        values: vec![
            KeyValue { key: "signal".into(), value: number_text(signal) },
            KeyValue { key: "event".into(), value: number_text(event) },
            KeyValue { key: "p".into(), value: number_text(p) },
        ],
    }
}

/// The array of tick `k`, stamped `stamp_ns` (the log time it is published at): the health's
/// status, then each vital's.
pub fn diagnostic_array(analysis: &Analysis, k: usize, stamp_ns: u64) -> DiagnosticArray {
    let mut status = vec![diagnostic_status(analysis, k)];
    status.extend((0..registry().len()).map(|i| vital_status(analysis, i, k)));
    DiagnosticArray { header: Header2 { stamp: ros_time(stamp_ns), frame_id: String::new() }, status }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levels_follow_the_alarm_level_and_its_margin() {
        let at = |h: f64| level(Some(h), None, -1.4, false, false);
        assert_eq!(at(-1.0), Level::Ok);
        assert_eq!(at(-1.2 + 1e-9), Level::Ok);
        assert_eq!(at(-1.2), Level::Warn);
        assert_eq!(at(-1.3), Level::Warn);
        // Below the level without the alarm (another rule, or a latch that has not raised it)
        // is a warning; ERROR is the alarm alone.
        assert_eq!(at(-1.4), Level::Warn);
        assert_eq!(at(-2.0), Level::Warn);
        assert_eq!(level(Some(-2.0), Some(AlarmRule::Health), -1.4, false, false), Level::Error);
        assert_eq!(level(Some(-0.5), Some(AlarmRule::Persistence), -1.4, false, false), Level::Error);
        // The other alarm rule is an error whatever the health; no health or a silent input
        // cannot be judged.
        assert_eq!(level(Some(-0.1), Some(AlarmRule::Suffering), -1.4, false, false), Level::Error);
        assert_eq!(level(None, None, -1.4, false, false), Level::Stale);
        assert_eq!(level(Some(-2.0), Some(AlarmRule::Health), -1.4, true, false), Level::Stale);
        // Warming up is OK (the aggregator would turn a STALE item into an ERROR group), but a
        // silent input is still STALE.
        assert_eq!(level(None, None, -1.4, false, true), Level::Ok);
        assert_eq!(level(None, None, -1.4, true, true), Level::Stale);
    }

    /// The analyzer file shipped for the diagnostic aggregator groups exactly these statuses:
    /// its prefix is theirs, and the status it expects is the health's.
    #[test]
    fn the_shipped_aggregator_analyzer_matches_every_status_name() {
        let yaml: serde_yaml::Value =
            serde_yaml::from_str(include_str!("../../deploy/ros2/diagnostic_aggregator.yaml"))
                .unwrap_or_default();
        let analyzer = &yaml["analyzers"]["ros__parameters"]["robot_vitals"];
        assert_eq!(analyzer["type"].as_str(), Some("diagnostic_aggregator/GenericAnalyzer"));
        assert_eq!(analyzer["find_and_remove_prefix"][0].as_str(), Some(STATUS_PREFIX));
        assert_eq!(analyzer["expected"][0].as_str(), Some(STATUS_NAME));
        assert!(STATUS_NAME.starts_with(STATUS_PREFIX));
    }

    #[test]
    fn hardware_ids_are_slugs_of_the_robots_name() {
        assert_eq!(hardware_id("Clearpath Husky A200"), "clearpath_husky_a200");
        assert_eq!(hardware_id("  TurtleBot3 (Burger)! "), "turtlebot3_burger");
        assert_eq!(hardware_id("äöü"), "robot");
    }

    #[test]
    fn float64_and_a_status_serialise_as_ros_2_cdr() {
        // Encapsulation header (CDR little endian), then the 8 bytes of the double, aligned at 0.
        assert_eq!(to_cdr(&Float64 { data: 1.5 }), [[0, 1, 0, 0].as_slice(), &1.5f64.to_le_bytes()].concat());
        let status = DiagnosticStatus {
            level: 2,
            name: "n".into(),
            message: String::new(),
            hardware_id: "h".into(),
            values: vec![KeyValue { key: "k".into(), value: "v".into() }],
        };
        let array = DiagnosticArray {
            header: Header2 { stamp: ros_time(3_000_000_007), frame_id: String::new() },
            status: vec![status],
        };
        #[rustfmt::skip]
        let expected: Vec<u8> = vec![
            0, 1, 0, 0,
            3, 0, 0, 0, 7, 0, 0, 0,          // stamp: sec, nanosec
            1, 0, 0, 0, 0,                   // frame_id "" (length 1: the NUL)
            0, 0, 0,                         // padding to 4
            1, 0, 0, 0,                      // one status
            2,                               // level: an octet
            0, 0, 0, 2, 0, 0, 0, b'n', 0,    // name (aligned to 4)
            0, 0, 1, 0, 0, 0, 0,             // message ""
            0, 0, 0, 2, 0, 0, 0, b'h', 0,    // hardware_id
            0, 0, 1, 0, 0, 0,                // one value (aligned to 4)
            2, 0, 0, 0, b'k', 0, 0, 0,       // key
            2, 0, 0, 0, b'v', 0,             // value
        ];
        assert_eq!(to_cdr(&array), expected);
    }
}
