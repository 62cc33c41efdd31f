//! What the monitor publishes back, as CDR: the same messages the MCAP export writes
//! ([`crate::export::diagnostics`]), made for the ticks a step completed.
//!
//! - [`DIAGNOSTICS_TOPIC`], `diagnostic_msgs/msg/DiagnosticArray`, once a second of the stream's
//!   time (the step's [`Step::diagnostics`]), each carrying the latest tick at or before its
//!   time and stamped with that time: level OK, WARN, ERROR or STALE as the export sets it.
//! - [`HEALTH_TOPIC`], `std_msgs/msg/Float64`, each tick whose health is defined (the CSV's
//!   non-empty cells; a tick in the warm-up has no health, and a NaN would claim one).
//! - [`ALARM_TOPIC`], `std_msgs/msg/Bool`, every tick: whether the alarm (`health.alarm`, its
//!   rule and latch, [`crate::alarm`]) is raised, the signal a behaviour tree or a control
//!   switcher acts on. Sent on every tick rather than on a change, so that a subscriber that
//!   joins late knows the state within one tick without a transient-local cache.

use super::engine::Step;
use crate::analysis::Analysis;
use crate::export::diagnostics::{self, Bool, Float64};

/// The diagnostics topic, the ROS convention.
pub const DIAGNOSTICS_TOPIC: &str = crate::export::mcap::DIAGNOSTICS_TOPIC;

/// The health's topic.
pub const HEALTH_TOPIC: &str = "/robot_vitals/health";

/// `diagnostic_msgs/msg/DiagnosticArray`.
pub const DIAGNOSTIC_ARRAY: &str = "diagnostic_msgs/msg/DiagnosticArray";

/// `std_msgs/msg/Float64`.
pub const FLOAT64: &str = "std_msgs/msg/Float64";

/// The alarm's topic.
pub const ALARM_TOPIC: &str = "/robot_vitals/alarm";

/// `std_msgs/msg/Bool`.
pub const BOOL: &str = "std_msgs/msg/Bool";

/// The topics published, with their types.
pub const TOPICS: [(&str, &str); 3] =
    [(DIAGNOSTICS_TOPIC, DIAGNOSTIC_ARRAY), (HEALTH_TOPIC, FLOAT64), (ALARM_TOPIC, BOOL)];

/// One message to publish.
#[derive(Debug, Clone, PartialEq)]
pub struct Outgoing {
    /// Index into [`TOPICS`].
    pub topic: usize,
    /// The stream time it is for, ns (a tick's time, or a diagnostics message's).
    pub time_ns: u64,
    /// The tick it carries.
    pub tick: usize,
    /// CDR, with its encapsulation header.
    pub payload: Vec<u8>,
}

/// The messages `step` of `analysis` makes, in time order: each tick's health and alarm, and
/// each diagnostics array after the tick it carries.
pub fn messages(analysis: &Analysis, step: &Step) -> Vec<Outgoing> {
    let ticks = analysis.ticks();
    let health = analysis.health();
    let mut out = Vec::new();
    let mut diagnostics = step.diagnostics.iter().peekable();
    for k in step.ticks.clone() {
        if let Some(Some(h)) = health.get(k) {
            out.push(Outgoing {
                topic: 1,
                time_ns: ticks.time_ns(k),
                tick: k,
                payload: diagnostics::to_cdr(&Float64 { data: *h }),
            });
        }
        let raised = analysis.alarms().get(k).copied().flatten().is_some();
        out.push(Outgoing {
            topic: 2,
            time_ns: ticks.time_ns(k),
            tick: k,
            payload: diagnostics::to_cdr(&Bool { data: raised }),
        });
        while let Some((d, tick)) = diagnostics.next_if(|(_, tick)| *tick <= k) {
            out.push(diagnostic(analysis, *d, *tick));
        }
    }
    // Those carrying a tick of an earlier step (a diagnostics time between two ticks).
    for (d, tick) in diagnostics {
        out.push(diagnostic(analysis, *d, *tick));
    }
    out
}

fn diagnostic(analysis: &Analysis, time_ns: u64, tick: usize) -> Outgoing {
    Outgoing {
        topic: 0,
        time_ns,
        tick,
        payload: diagnostics::to_cdr(&diagnostics::diagnostic_array(analysis, tick, time_ns)),
    }
}
