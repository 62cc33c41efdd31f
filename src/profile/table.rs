//! The non-vital numeric settings (robot, sampling, task, health) as one table: each with its
//! key, unit, default and its source, allowed range and help. Validation, the comments of a written
//! profile and the tuning panel's widgets all read it, so their limits cannot disagree.
//!
//! The vitals' own constants have the same kind of table, one per vital
//! ([`crate::vitals::ParamSpec`]); the combine mode, being a choice and not a number, and the
//! optional fixed goal, being a position, are checked where they are parsed.

use super::Profile;
use crate::vitals::{ParamKind, Source};

/// One numeric setting of a profile outside the vitals.
#[derive(Clone, Copy)]
pub struct SettingSpec {
    /// Key path in the profile, e.g. `sampling.rate_hz`.
    pub key: &'static str,
    /// A real number or a whole number.
    pub kind: ParamKind,
    /// Unit, for display (`m/s`, `Hz`, or empty).
    pub unit: &'static str,
    /// The value a profile starts from, where there is one for every robot (`None`: the
    /// robot's own, which its profile gives with its source).
    pub default: Option<f64>,
    /// Where [`default`](SettingSpec::default) comes from.
    pub source: Source,
    /// What it means, with the paper's section where it has one.
    pub help: &'static str,
    /// Smallest allowed value.
    pub min: f64,
    /// Whether `min` itself is refused (a speed or a rate must be above 0).
    pub min_exclusive: bool,
    /// Largest allowed value.
    pub max: f64,
    /// A step for a drag in the panel.
    pub step: f64,
    /// The value in a profile.
    pub get: fn(&Profile) -> f64,
    /// Sets the value in a profile (a whole number for an integer setting).
    pub set: fn(&mut Profile, f64),
}

impl SettingSpec {
    /// Why `value` is not allowed, if it is not.
    pub fn check(&self, value: f64) -> Option<String> {
        if !value.is_finite() {
            return Some(format!("must be a finite number, not {value}"));
        }
        if self.kind == ParamKind::Integer && value.fract() != 0.0 {
            return Some(format!("must be a whole number, not {value}"));
        }
        let below = if self.min_exclusive { value <= self.min } else { value < self.min };
        if below || value > self.max {
            let open = if self.min_exclusive { "(" } else { "[" };
            let unit = if self.unit.is_empty() { String::new() } else { format!(" {}", self.unit) };
            // 1e-300 as Rust prints it is 300 digits: extreme values are written as exponents.
            let shown = if value != 0.0 && !(1e-4..1e9).contains(&value.abs()) {
                format!("{value:e}")
            } else {
                format!("{value}")
            };
            return Some(format!("{shown} is outside {open}{}, {}]{unit}", self.min, self.max));
        }
        None
    }

    /// The smallest value the panel offers: `min`, or one step above it when `min` is refused.
    pub fn panel_min(&self) -> f64 {
        if self.min_exclusive { self.min + self.step } else { self.min }
    }
}

/// Every numeric setting outside the vitals, in the order a profile lists them.
pub static SETTINGS: &[SettingSpec] = &[
    SettingSpec {
        key: "robot.nominal_speed",
        kind: ParamKind::Real,
        unit: "m/s",
        default: None,
        source: Source::Tool {
            reason: "robot-specific: the navigation stack's cruise speed (its profile says which)",
        },
        help: "speed of an unhindered approach: the goal progress vital's ideal",
        min: 0.0,
        min_exclusive: true,
        max: 100.0,
        step: 0.01,
        get: |p| p.robot.nominal_speed,
        set: |p, v| p.robot.nominal_speed = v,
    },
    SettingSpec {
        key: "robot.max_speed",
        kind: ParamKind::Real,
        unit: "m/s",
        default: None,
        source: Source::Tool {
            reason: "robot-specific: the datasheet's top speed (its profile says which); §III-D gives 1.0 m/s for the Husky",
        },
        help: "never reached on its own: faster is a runaway (the velocity vital)",
        min: 0.0,
        min_exclusive: true,
        max: 100.0,
        step: 0.01,
        get: |p| p.robot.max_speed,
        set: |p, v| p.robot.max_speed = v,
    },
    SettingSpec {
        key: "sampling.rate_hz",
        kind: ParamKind::Real,
        unit: "Hz",
        default: Some(1.0),
        source: Source::Paper { section: "§III-B", equation: None },
        help: "ticks per second; the vitals are defined on a slow grid (§III)",
        // A slower grid is a tick a quarter of an hour apart; a rate near 0 made Δ overflow.
        min: 0.01,
        min_exclusive: false,
        max: 1000.0,
        step: 0.1,
        get: |p| p.sampling.rate_hz,
        set: |p, v| p.sampling.rate_hz = v,
    },
    SettingSpec {
        key: "task.goal_tolerance",
        kind: ParamKind::Real,
        unit: "m",
        default: None,
        source: Source::Tool {
            reason: "robot-specific: the planner's goal tolerance; the paper does not say when T_comp ends",
        },
        help: "planar distance to the last goal at which the task counts as done (T_comp)",
        min: 0.0,
        min_exclusive: false,
        max: 1000.0,
        step: 0.01,
        get: |p| p.task.goal_tolerance,
        set: |p, v| p.task.goal_tolerance = v,
    },
    SettingSpec {
        key: "health.window",
        kind: ParamKind::Integer,
        unit: "ticks",
        default: Some(10.0),
        source: Source::AuthorsCode { file: "DataAnalysis/RV_SimExp.ipynb (`rolling(10)`)" },
        help: "W, ticks in the entropy window (§IV; 10 in the authors' notebooks)",
        min: 1.0,
        min_exclusive: false,
        max: 100_000.0,
        step: 1.0,
        get: |p| p.health.window as f64,
        set: |p, v| p.health.window = v.max(1.0) as usize,
    },
    SettingSpec {
        key: "health.log_base",
        kind: ParamKind::Real,
        unit: "",
        default: Some(10.0),
        source: Source::AuthorsCode { file: "DataAnalysis/RV_SimExp.ipynb (`log10`)" },
        help: "base of the entropy's logarithm (10 in the authors' notebooks); not 1",
        min: 0.0,
        min_exclusive: true,
        max: 1000.0,
        step: 0.1,
        get: |p| p.health.log_base,
        set: |p, v| p.health.log_base = v,
    },
    SettingSpec {
        key: "health.alarm_below",
        kind: ParamKind::Real,
        unit: "",
        default: Some(-1.4),
        source: Source::Paper { section: "§VI", equation: None },
        help: "an adverse event is a run of ticks with health below this (§VI: −1.4)",
        min: -1000.0,
        min_exclusive: false,
        max: 1000.0,
        step: 0.01,
        get: |p| p.health.alarm_below,
        set: |p, v| p.health.alarm_below = v,
    },
];

/// The setting with this key path.
pub fn setting(key: &str) -> Option<&'static SettingSpec> {
    SETTINGS.iter().find(|s| s.key == key)
}
