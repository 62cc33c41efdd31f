//! The analysis as ROS messages: one tick as a `diagnostic_msgs/msg/DiagnosticArray` (what
//! `rqt_robot_monitor`, Foxglove's Diagnostics panel and the diagnostic aggregator read), and a
//! number as a `std_msgs/msg/Float64`; both serialised as CDR by [`to_cdr`]. The MCAP export
//! ([`super::mcap`]) writes them, and a live monitor can publish the same messages.
//!
//! The model. A tick's array holds one status, named [`STATUS_NAME`], whose level is
//! ([`level`]):
//! - **STALE** (3) when the tick cannot be judged: an input the profile maps had been silent at
//!   it ([`crate::inputs::is_silent`]: no usable message for 2 s, or 3 of its mean periods),
//!   so that its vitals are running on a held value; or the health is not defined at it (the
//!   warm-up, before every observed vital has had a P over a whole window, or no vital observed).
//! - **ERROR** (2) when the health is at or below `health.alarm_below` (the paper's −1.4, §VI),
//!   or the tick's alarm holds by the other rule (the window's mean P(suffering) above
//!   `health.alarm_p_above`, the case the entropy cannot see).
//! - **WARN** (1) when the health is within [`WARN_MARGIN`] above the alarm level.
//! - **OK** (0) otherwise.
//!
//! Its `values` are the tick's row of the CSV export keyed by the CSV's column names
//! (`health`, `p_suffering`, `<id>.signal`, `<id>.event`, `<id>.p` for each vital, `alarm`),
//! each number in the CSV's own text (Rust's shortest round-trip form, so it reads back
//! exactly) and an unobserved value the CSV's empty cell, not `nan`: a NaN would claim a value
//! was computed. A last key `silent` lists the silent inputs' roles (comma-separated, empty
//! for none).

use serde::Serialize;

use crate::analysis::Analysis;
use crate::health::AlarmRule;
use crate::inputs::{Input, InputStatus};
use crate::recording::messages::{Header2, Time2, encode_cdr};
use crate::vitals::{Stage, registry};

/// The name of the status every array holds.
pub const STATUS_NAME: &str = "robot_vitals: health";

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
    /// What reports: [`STATUS_NAME`].
    pub name: String,
    /// The level in words, with the number that set it.
    pub message: String,
    /// The robot: the profile's `robot.name`.
    pub hardware_id: String,
    /// The tick's values (see the module doc).
    pub values: Vec<KeyValue>,
}

/// `diagnostic_msgs/msg/DiagnosticArray`.
#[derive(Debug, Clone, Serialize)]
pub struct DiagnosticArray {
    /// Stamped with the tick's log time; no frame.
    pub header: Header2,
    /// One status.
    pub status: Vec<DiagnosticStatus>,
}

/// `std_msgs/msg/Float64`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Float64 {
    /// The number.
    pub data: f64,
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

/// The level of a tick from its health, its alarm rule, the alarm level and whether an input
/// was silent at it (see the module doc).
pub fn level(health: Option<f64>, alarm: Option<AlarmRule>, alarm_below: f64, silent: bool) -> Level {
    match health {
        _ if silent => Level::Stale,
        None => Level::Stale,
        Some(h) if alarm.is_some() || h <= alarm_below => Level::Error,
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

/// The status of tick `k` of `analysis` (`k` < `analysis.len()`; past it, the values are empty
/// and the level STALE).
pub fn diagnostic_status(analysis: &Analysis, k: usize) -> DiagnosticStatus {
    let at = |series: &[Option<f64>]| series.get(k).copied().flatten();
    let health = at(analysis.health());
    let alarm = analysis.alarms().get(k).copied().flatten();
    let silent: Vec<Input> = analysis.ticks().silent_inputs(k).collect();
    let alarm_below = analysis.profile().health.alarm_below;
    let level = level(health, alarm, alarm_below, !silent.is_empty());
    let health_text = health.map(|h| format!("{h:.3}")).unwrap_or_default();
    let message = match level {
        Level::Stale if !silent.is_empty() => {
            let names: Vec<String> = silent.iter().map(|i| input_name(analysis, *i)).collect();
            format!("stale: no message on {} for longer than the silence limit", names.join(", "))
        }
        Level::Stale => {
            "stale: no health at this tick (warm-up: not every observed vital has had a P over a whole window)"
                .to_owned()
        }
        Level::Error if alarm == Some(AlarmRule::Suffering) => {
            let mean = at(analysis.window_mean_p()).map(|p| format!("{p:.3}")).unwrap_or_default();
            let limit = analysis.profile().health.alarm_p_above.map(|p| p.to_string()).unwrap_or_default();
            format!("alarm: window mean P(suffering) {mean} above {limit} (health {health_text})")
        }
        Level::Error if matches!(alarm, Some(AlarmRule::Persistence | AlarmRule::Cusum)) => {
            let rule = alarm.map_or("", |r| r.name());
            format!("alarm ({rule} rule): a vital's P stays high (health {health_text})")
        }
        Level::Error => format!("alarm: health {health_text} at or below {alarm_below}"),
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
        hardware_id: analysis.profile().robot.name.clone(),
        values,
    }
}

/// The array of tick `k`, stamped `stamp_ns` (the log time it is published at).
pub fn diagnostic_array(analysis: &Analysis, k: usize, stamp_ns: u64) -> DiagnosticArray {
    DiagnosticArray {
        header: Header2 { stamp: ros_time(stamp_ns), frame_id: String::new() },
        status: vec![diagnostic_status(analysis, k)],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levels_follow_the_alarm_level_and_its_margin() {
        let at = |h: f64| level(Some(h), None, -1.4, false);
        assert_eq!(at(-1.0), Level::Ok);
        assert_eq!(at(-1.2 + 1e-9), Level::Ok);
        assert_eq!(at(-1.2), Level::Warn);
        assert_eq!(at(-1.3), Level::Warn);
        assert_eq!(at(-1.4), Level::Error);
        assert_eq!(at(-2.0), Level::Error);
        // The other alarm rule is an error whatever the health; no health or a silent input
        // cannot be judged.
        assert_eq!(level(Some(-0.1), Some(AlarmRule::Suffering), -1.4, false), Level::Error);
        assert_eq!(level(None, None, -1.4, false), Level::Stale);
        assert_eq!(level(Some(-2.0), Some(AlarmRule::Health), -1.4, true), Level::Stale);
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
