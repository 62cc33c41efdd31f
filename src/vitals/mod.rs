//! The robot vitals: each one a [`Vital`] in a file of its own, listed once in [`REGISTRY`].
//!
//! A vital turns the sampled inputs into three series, one value per tick, in the paper's
//! three stages (§III): a raw **signal** (a rate, a distance, a noise level), an **event**
//! (the signal transformed so that larger means more unusual: a matched-filter response, the
//! length of a run), and **P(suffering | event)**, a fixed function of the event with a few
//! constants. The health combines the P of every observed vital.
//!
//! Adding a sixth vital is one new file implementing [`Vital`] and one line in [`REGISTRY`]
//! (or, for a program that embeds this crate, one call of [`install`]): its parameters, their
//! defaults and units come from its own [`ParamSpec`] table, the shape of its P curve from its
//! [`Curve`], and the profile, the analysis cache, the CSV columns, the Rerun entities and
//! colours, the tuning panel and `fit` all follow from that. `docs/vitals.md` ("Adding a
//! vital") walks through it, and `tests/it/sixth_vital.rs` holds a test-only vital added that way.

mod curve;
mod goal_progress;
mod jerk;
mod laser_noise;
mod localisation;
mod threshold;
mod velocity;

pub use curve::{Curve, Resolved, gaussian, logistic};
pub use goal_progress::GoalProgress;
pub use jerk::Jerk;
pub use laser_noise::{
    LaserNoise, MAX_IMAGE_SIZE_PX, RANGE_IMAGE_GREY_MAX, noise_sigma, noise_sigma_dense, range_image_shape,
    range_image_variance,
};
pub use localisation::Localisation;
pub use threshold::{SignalView, Threshold, ThresholdKey, TickFilter};
pub use velocity::Velocity;

use std::sync::OnceLock;

use crate::inputs::{Input, Ticks};
use crate::settings::{RobotSettings, VitalSettings};

/// The paper's five vitals, in its order (§III-A to §III-E).
pub static REGISTRY: &[&dyn Vital] = &[&GoalProgress, &Jerk, &Localisation, &Velocity, &LaserNoise];

static INSTALLED: OnceLock<Vec<&'static dyn Vital>> = OnceLock::new();

/// Every vital this process computes: the paper's five ([`REGISTRY`]), then those a program
/// added with [`install`]. Its order is the order of the CSV columns, the viewer's rows and the
/// panel's sections; the analysis, the report, the viewer, the panel and `fit` all iterate it.
pub fn registry() -> &'static [&'static dyn Vital] {
    INSTALLED.get_or_init(|| REGISTRY.to_vec())
}

/// Why [`install`] refused.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum InstallError {
    /// The registry was read before: analyses made since would disagree with later ones.
    #[error("vitals can only be installed before the registry is first read")]
    AlreadyInUse,
    /// Two vitals with one id: the profile key and the CSV columns would collide.
    #[error("a vital with id `{0}` is already registered")]
    DuplicateId(String),
}

/// Adds `extra` vitals after the paper's five, for the rest of the process: a program that
/// embeds this crate registers its own vital here, once, before anything reads the registry.
pub fn install(extra: &[&'static dyn Vital]) -> Result<(), InstallError> {
    let mut all = REGISTRY.to_vec();
    for v in extra {
        if all.iter().any(|known| known.id() == v.id()) {
            return Err(InstallError::DuplicateId(v.id().to_owned()));
        }
        all.push(*v);
    }
    INSTALLED.set(all).map_err(|_| InstallError::AlreadyInUse)
}

/// The vital with this id.
pub fn by_id(id: &str) -> Option<&'static dyn Vital> {
    registry().iter().copied().find(|v| v.id() == id)
}

/// The three stages of a vital; a parameter belongs to the stage that reads it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Stage {
    /// Raw signal from the sampled inputs.
    Signal,
    /// Event from the signal.
    Event,
    /// P(suffering | event).
    Probability,
}

impl Stage {
    /// The three, in the order they are computed.
    pub const ALL: [Stage; 3] = [Self::Signal, Self::Event, Self::Probability];

    /// Its name in Rerun entity paths (`signal`, `event`, `p_suffering`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Signal => "signal",
            Self::Event => "event",
            Self::Probability => "p_suffering",
        }
    }

    /// Its name in the CSV columns (`<id>.signal`, `<id>.event`, `<id>.p`) and the JSON export.
    pub fn column(self) -> &'static str {
        match self {
            Self::Signal => "signal",
            Self::Event => "event",
            Self::Probability => "p",
        }
    }
}

/// What kind of value a parameter takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamKind {
    /// A real number.
    Real,
    /// A whole number (a count of ticks or pixels).
    Integer,
    /// On or off (stored as `true`/`false`).
    Flag,
}

/// Where a default value comes from: the brief of every constant is to say so (the YAML
/// comments, `inspect`, the panel's "defaults" and docs/vitals.md all show [`Source::label`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// The paper's text: its section as the paper numbers it, and the equation where the value
    /// is one of an equation's constants.
    Paper {
        /// E.g. `§III-A`.
        section: &'static str,
        /// E.g. `(1)`, the paper's equation number; `None` where the text gives the value.
        equation: Option<&'static str>,
    },
    /// The authors' published code (anikethramesh/robotVitals), where the paper gives no value.
    AuthorsCode {
        /// The file it is read from, relative to that repository.
        file: &'static str,
    },
    /// This tool's own choice, where neither gives one, and why.
    Tool {
        /// Why this value.
        reason: &'static str,
    },
}

impl Source {
    /// One line for a comment or a tooltip: `paper §III-A eq. (1)`, `authors' code: FILE`,
    /// `this tool: REASON`.
    pub fn label(&self) -> String {
        match self {
            Self::Paper { section, equation: Some(eq) } => format!("paper {section} eq. {eq}"),
            Self::Paper { section, equation: None } => format!("paper {section}"),
            Self::AuthorsCode { file } => format!("authors' code: {file}"),
            Self::Tool { reason } => format!("this tool: {reason}"),
        }
    }

    /// The short form, for a table column or a YAML comment: `paper §III-A (1)`, `authors'
    /// code`, `this tool`.
    pub fn short(&self) -> String {
        match self {
            Self::Paper { section, equation: Some(eq) } => format!("paper {section} {eq}"),
            Self::Paper { section, equation: None } => format!("paper {section}"),
            Self::AuthorsCode { .. } => "authors' code".to_owned(),
            Self::Tool { .. } => "this tool".to_owned(),
        }
    }
}

/// One tunable constant of a vital: where it acts, its default and where that comes from, its
/// unit and allowed range.
#[derive(Debug, Clone, Copy)]
pub struct ParamSpec {
    /// Key under `vitals.<id>` in the profile.
    pub key: &'static str,
    /// The stage that reads it.
    pub stage: Stage,
    /// The kind of value.
    pub kind: ParamKind,
    /// The value a profile that leaves the key out gets (flags: 1 on, 0 off).
    pub default: f64,
    /// Where [`default`](ParamSpec::default) comes from.
    pub source: Source,
    /// Unit, for display (`m/s`, `s`, `px`, or empty).
    pub unit: &'static str,
    /// What it does, with the paper's section.
    pub help: &'static str,
    /// Smallest allowed value.
    pub min: f64,
    /// Largest allowed value.
    pub max: f64,
}

/// A profile-wide setting a vital stage reads besides its own parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Global {
    /// `robot.nominal_speed`.
    NominalSpeed,
    /// `robot.max_speed`.
    MaxSpeed,
}

impl Global {
    /// The value in `robot`.
    pub fn value(self, robot: &RobotSettings) -> f64 {
        match self {
            Self::NominalSpeed => robot.nominal_speed,
            Self::MaxSpeed => robot.max_speed,
        }
    }
}

/// What a vital stage reads: the tick period, the robot and the vital's own parameters.
///
/// The parameter values are looked up once, when the context is made, so that a stage reading
/// them once per tick pays a short scan of its own table, not a map lookup. It is made from the
/// vital's own settings and the robot's, not from a whole profile, so that the vitals do not
/// depend on how a profile is read ([`crate::profile::Profile::context`] makes one).
pub struct Context<'a> {
    /// Tick period Δ, seconds.
    pub dt_s: f64,
    /// The robot settings of the profile.
    pub robot: &'a RobotSettings,
    specs: &'static [ParamSpec],
    values: Vec<f64>,
}

impl<'a> Context<'a> {
    /// The context for `vital` with its `settings` (none: every parameter at its default)
    /// on `robot`, ticks `dt_s` apart.
    pub fn new(
        vital: &dyn Vital,
        settings: Option<&VitalSettings>,
        robot: &'a RobotSettings,
        dt_s: f64,
    ) -> Self {
        let specs = vital.params();
        let values = specs
            .iter()
            .map(|s| settings.and_then(|v| v.params.get(s.key)).map_or(s.default, |v| v.as_f64()))
            .collect();
        Self { dt_s, robot, specs, values }
    }

    /// The value of parameter `key`: the profile's, else its default (NaN for a key the vital
    /// does not have).
    ///
    /// A key the vital's [`ParamSpec`] table does not list is a misspelling in code, never
    /// input (a profile's keys are checked against the table when it loads), and its NaN would
    /// pass silently through every comparison: in the test build (`testkit`, which the
    /// integration tests turn on) it panics instead, so that any test running the vital finds it.
    pub fn param(&self, key: &str) -> f64 {
        match self.specs.iter().position(|s| s.key == key) {
            Some(i) => self.values[i],
            None => {
                #[cfg(any(test, feature = "testkit"))]
                panic!("a vital reads the parameter `{key}`, which its ParamSpec table does not list");
                #[cfg(not(any(test, feature = "testkit")))]
                f64::NAN
            }
        }
    }

    /// A flag parameter.
    pub fn flag(&self, key: &str) -> bool {
        self.param(key) != 0.0
    }
}

/// The event of a vital whose event is its signal (jerk, laser noise): the signal's values from
/// tick `earlier.len()` on, for [`Vital::event_from`].
pub fn event_is_signal(signal: &[Option<f64>], earlier: &[Option<f64>]) -> Vec<Option<f64>> {
    signal.get(earlier.len()..).unwrap_or_default().to_vec()
}

/// A robot vital: signal → event → P(suffering | event).
///
/// The model is the paper's (§III): each stage is a pure function of the one before it and of
/// the parameters of that stage, evaluated for every tick of a recording at once. A value is
/// `None` where the vital is unobserved: before its inputs exist, or until its windows are full.
///
/// Contracts, which the analysis relies on to cache each stage:
/// - [`signal`](Vital::signal) and [`event`](Vital::event) return exactly one value per tick
///   (`ticks.len()`, and `signal.len()`), and read only the parameters whose [`ParamSpec::stage`]
///   is theirs and the [`Global`]s they list in [`globals`](Vital::globals).
/// - [`p_suffering`](Vital::p_suffering) maps one event value to a probability in [0, 1], reading
///   only [`Stage::Probability`] parameters; it is also what the tuning panel draws as a curve.
///   [`p_series`](Vital::p_series), what the analysis calls, gives the same P for each event of a
///   series.
/// - None of them panics on any finite or non-finite input; a non-finite result is `None`.
pub trait Vital: Sync {
    /// Stable id: the profile key, the CSV column prefix, the Rerun entity name.
    fn id(&self) -> &'static str;

    /// Human name with the paper's symbol, e.g. `goal progress ḋ_g`.
    fn name(&self) -> &'static str;

    /// The sampled inputs it reads; it is unobserved when one is missing from the recording.
    fn inputs(&self) -> &'static [Input];

    /// Its tunable constants.
    fn params(&self) -> &'static [ParamSpec];

    /// Profile-wide settings that a stage reads besides its own parameters.
    fn globals(&self) -> &'static [(Stage, Global)] {
        &[]
    }

    /// Stage 1 from tick `from` on: the raw signal of ticks `from..ticks.len()`, one value a
    /// tick. The analysis computes a recording's series with `from` = 0 and, as ticks are
    /// appended (`robot-vitals monitor`), only the new ones: so every stage must be causal (a
    /// value at tick k reads ticks ≤ k only), and the values before `from` must not change when
    /// ticks are appended. A vital computes the ticks it is asked for, not the whole history.
    fn signal_from(&self, ctx: &Context<'_>, ticks: &Ticks, from: usize) -> Vec<Option<f64>>;

    /// Stage 2 from tick `earlier.len()` on: the event of those ticks, from the signal, where
    /// `earlier` is the event series computed before the last ticks were appended (empty for a
    /// whole series; a run length carries on from its last value).
    fn event_from(
        &self,
        ctx: &Context<'_>,
        signal: &[Option<f64>],
        earlier: &[Option<f64>],
    ) -> Vec<Option<f64>>;

    /// Stage 1 for every tick: [`signal_from`](Vital::signal_from) from tick 0.
    fn signal(&self, ctx: &Context<'_>, ticks: &Ticks) -> Vec<Option<f64>> {
        self.signal_from(ctx, ticks, 0)
    }

    /// Stage 2 for every tick: [`event_from`](Vital::event_from) with nothing earlier.
    fn event(&self, ctx: &Context<'_>, signal: &[Option<f64>]) -> Vec<Option<f64>> {
        self.event_from(ctx, signal, &[])
    }

    /// The shape of its P(suffering | event) and the keys of the curve's constants (each a
    /// [`Stage::Probability`] parameter of [`params`](Vital::params)).
    fn curve(&self) -> Curve;

    /// The least distance, in event units, that `fit` keeps between the largest nominal event
    /// and the curve's 0.5 point: how close to normal operation an alarm may sit.
    fn fit_min_gap(&self) -> f64 {
        0.1
    }

    /// The event-stage thresholds `fit` sets from this vital's nominal signal before it fits
    /// the P curve, and how each follows from it; none by default (the thresholds stay the
    /// profile's).
    fn fit_thresholds(&self) -> &'static [Threshold] {
        &[]
    }

    /// Stage 3: P(suffering | event), by its [`curve`](Vital::curve).
    fn p_suffering(&self, ctx: &Context<'_>, event: f64) -> f64 {
        self.curve().p(ctx, event)
    }

    /// Stage 3 over a series of events, what the analysis computes: P(suffering | event) of
    /// each, `None` where there is no event or no finite P. By default the curve's, with its
    /// constants read once for the series rather than by key for every event; a vital that
    /// overrides [`p_suffering`](Vital::p_suffering) overrides this too, with the same values.
    fn p_series(&self, ctx: &Context<'_>, events: &[Option<f64>]) -> Vec<Option<f64>> {
        let curve = self.curve().resolve(ctx);
        events.iter().map(|e| e.map(|e| curve.p(e)).filter(|p| p.is_finite())).collect()
    }
}

/// The event shared by the run-length vitals: seconds for which `condition` has held without a
/// break, 0 on a tick where it does not, `None` where the signal is unobserved.
pub fn run_length_s(signal: &[Option<f64>], dt_s: f64, condition: impl Fn(f64) -> bool) -> Vec<Option<f64>> {
    run_length_from(signal, &[], dt_s, condition)
}

/// [`run_length_s`] from tick `earlier.len()` on, carrying on from the run the earlier events
/// end with: the run is the last event's value (0 after a break or a gap), so the values are
/// those of the whole series to the bit.
pub fn run_length_from(
    signal: &[Option<f64>],
    earlier: &[Option<f64>],
    dt_s: f64,
    condition: impl Fn(f64) -> bool,
) -> Vec<Option<f64>> {
    let mut run = earlier.last().copied().flatten().unwrap_or(0.0);
    signal
        .get(earlier.len()..)
        .unwrap_or_default()
        .iter()
        .map(|s| match s {
            Some(v) if condition(*v) => {
                run += dt_s;
                Some(run)
            }
            Some(_) => {
                run = 0.0;
                Some(0.0)
            }
            None => {
                run = 0.0;
                None
            }
        })
        .collect()
}

/// `value` when it is finite.
pub(crate) fn finite(value: f64) -> Option<f64> {
    value.is_finite().then_some(value)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[should_panic(expected = "ParamSpec table does not list")]
    fn a_parameter_key_no_spec_lists_is_caught_in_the_test_build() {
        let profile = crate::profile::Profile::built_in("husky").expect("husky");
        let vital = by_id("velocity").expect("velocity");
        let _ = profile.context(vital, 1.0).param("stall_speed");
    }

    #[test]
    fn every_key_a_vital_reads_is_in_its_table() {
        // Each vital's stages on a drive with every input: a key missing from a table panics.
        let profile = crate::profile::Profile::built_in("husky").expect("husky");
        let ticks = crate::testkit::ticks::patrol(60.0, 1.0, 0.5, Some((20.0, 30.0)), 1);
        for vital in registry() {
            let ctx = profile.context(*vital, ticks.dt_s);
            let signal = vital.signal(&ctx, &ticks);
            let event = vital.event(&ctx, &signal);
            let p: Vec<Option<f64>> = event.iter().map(|e| e.map(|e| vital.p_suffering(&ctx, e))).collect();
            assert_eq!(p.len(), ticks.len(), "{}", vital.id());
            // The series the analysis takes is the per-event P, to the bit.
            let bits = |p: &[Option<f64>]| p.iter().map(|p| p.map(f64::to_bits)).collect::<Vec<_>>();
            let finite: Vec<Option<f64>> = p.iter().map(|p| p.filter(|p| p.is_finite())).collect();
            assert_eq!(bits(&vital.p_series(&ctx, &event)), bits(&finite), "{}", vital.id());
            for spec in vital.params() {
                assert!(!ctx.param(spec.key).is_nan(), "{}.{}", vital.id(), spec.key);
            }
        }
    }

    #[test]
    fn logistic_is_one_half_at_b_and_follows_the_sign_of_a() {
        assert!((logistic(2.5, 1.5, 2.5) - 0.5).abs() < 1e-15);
        assert!(logistic(5.0, 1.5, 2.5) > 0.97);
        assert!(logistic(1.0, -6.0, -0.15) < 0.01);
    }

    #[test]
    fn run_length_counts_seconds_and_resets_on_a_break_or_a_gap() {
        let s = [Some(1.0), Some(1.0), Some(0.0), Some(1.0), None, Some(1.0)];
        let e = run_length_s(&s, 0.5, |v| v > 0.5);
        assert_eq!(e, vec![Some(0.5), Some(1.0), Some(0.0), Some(0.5), None, Some(0.5)]);
    }

    #[test]
    fn registry_ids_are_the_papers_five_in_order_and_unique() {
        let ids: Vec<_> = REGISTRY.iter().map(|v| v.id()).collect();
        assert_eq!(ids, ["goal_progress", "jerk", "localisation", "velocity", "laser_noise"]);
    }

    #[test]
    fn every_default_lies_in_its_allowed_range() {
        for v in REGISTRY {
            for p in v.params() {
                assert!(p.min <= p.default && p.default <= p.max, "{}.{}", v.id(), p.key);
            }
        }
    }
}
