//! The keys of the analysis's cache: what each computed stage was computed with. A stage is
//! recomputed when its key differs from the one it holds (or a stage before it was recomputed),
//! so a key holds every value the stage reads and nothing else.

use crate::health::Combine;
use crate::profile::Profile;
use crate::settings::{AlarmSettings, HealthSettings};
use crate::vitals::{Stage, Vital, registry};

/// What one stage of one vital reads: the tick spacing, the stage's parameters (in the order of
/// its `ParamSpec` table) and the robot constants ([`crate::vitals::Global`]) it takes.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct StageKey {
    dt_s: f64,
    params: Vec<f64>,
    globals: Vec<f64>,
}

impl StageKey {
    pub(super) fn of(vital: &dyn Vital, profile: &Profile, dt_s: f64, stage: Stage) -> Self {
        let ctx = profile.context(vital, dt_s);
        Self {
            dt_s,
            params: vital.params().iter().filter(|s| s.stage == stage).map(|s| ctx.param(s.key)).collect(),
            globals: vital
                .globals()
                .iter()
                .filter(|(s, _)| *s == stage)
                .map(|(_, g)| g.value(&profile.robot))
                .collect(),
        }
    }
}

/// What P(suffering) is combined with: the rule, and for each vital (registry order) whether it
/// takes part and its weight.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct CombineKey {
    combine: Combine,
    members: Vec<(bool, f64)>,
}

impl CombineKey {
    /// The key under `profile`; `taking_part(id, i)`: whether vital `id` (registry index `i`)
    /// takes part (enabled and observed).
    pub(super) fn of(profile: &Profile, taking_part: impl Fn(&str, usize) -> bool) -> Self {
        Self {
            combine: profile.health.combine,
            members: registry()
                .iter()
                .enumerate()
                .map(|(i, v)| (taking_part(v.id(), i), profile.weight(v.id())))
                .collect(),
        }
    }
}

/// What the health is computed with from P(suffering): the window and the logarithm's base.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct HealthKey {
    window: usize,
    log_base: f64,
}

impl HealthKey {
    pub(super) fn of(h: &HealthSettings) -> Self {
        Self { window: h.window, log_base: h.log_base }
    }
}

/// What the alarm and the adverse events are computed with, besides the series.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct EventsKey {
    alarm: AlarmSettings,
    alarm_below: f64,
    alarm_p_above: Option<f64>,
    window: usize,
    ticks: usize,
}

impl EventsKey {
    pub(super) fn of(h: &HealthSettings, ticks: usize) -> Self {
        Self {
            alarm: h.alarm.clone(),
            alarm_below: h.alarm_below,
            alarm_p_above: h.alarm_p_above,
            window: h.window,
            ticks,
        }
    }
}
