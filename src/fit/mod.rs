//! Fitting a profile to a new robot from its own recordings.
//!
//! The paper's constants place each vital's P(suffering) curve for a Clearpath Husky. On
//! another robot the events of normal operation sit elsewhere (a noisier laser has a higher
//! noise level σ all the time, a slower robot a lower goal-progress event), and the Husky's
//! curves raise false alarms or miss faults. [`fit_nominal`] moves the probability-stage
//! constants of each vital so that normal operation sits low on its curve; [`fit`] then, given
//! runs or windows known to be degraded, moves each curve's 0.5 point to where it separates
//! degraded from nominal ticks best. The signal and event stages are not touched: their
//! constants (windows, image sizes, thresholds) describe the sensors, and changing them would
//! change the events being fitted.
//!
//! ## From nominal runs
//!
//! For each vital, take its events over every analysed tick of the nominal runs, oriented so
//! that larger is worse (goal progress has a < 0: a *lower* event is worse; jerk uses |e|).
//! Let x_q be their `quantile` (0.95) and x_hi the largest, x_med the median. Then:
//!
//! - the **0.5 point** goes a margin beyond the largest nominal event:
//!   x_b = x_hi + max(`margin`·(x_hi − x_med), `min_gap`[vital]);
//! - the **steepness** is the base profile's, made steeper only where needed so that
//!   P(x_q) ≤ `target_p` (never gentler than the base's curve, so that P falls away below the
//!   0.5 point at least as fast as it did).
//!
//! Each constant is rounded to 4 significant digits in the direction that lowers P, so
//! P(x_q) ≤ `target_p` holds in the saved profile, and P(x_b) is 0.5 to within the rounding.
//! Where a condition cannot be met inside a constant's allowed range (|a| ≤ 100) the constant
//! is clamped to it.
//!
//! How that maps onto each P form:
//!
//! - logistic 1/(1 + exp(−a·(e − b))) (`goal_progress`, `velocity`, `laser_noise`): b = ±x_b,
//!   |a| = max(|a_base|, ln((1 − t)/t) / (x_b − x_q)), the sign of a kept;
//! - jerk's 1 − exp(−e²/(2σ₂²)) / (√(2π)·σ₁): σ₂ from P(x_b) = 0.5 with the base σ₁; when that
//!   leaves P(x_q) above the target (σ₁ sets the floor P(0)), both σ₁ and σ₂ from the two
//!   conditions P(x_q) = t, P(x_b) = 0.5;
//! - localisation's min(gain·e, 1): gain = 0.5 / x_b, lowered to t / x_q if that is smaller.
//!
//! With `min_gap` at its defaults, a vital whose nominal events are all zero (a robot that never
//! stalls, never drifts) gets the paper's velocity b = 2.5 s and localisation gain 0.2/s back.
//!
//! ## With degraded runs
//!
//! A degraded tick is one of a run given as degraded, or, when the run has fault windows
//! ([`read_fault_windows`]), one inside a window (ticks outside them are left out: effects
//! linger). For each vital the 0.5 point is searched over a grid of the degraded events above
//! x_q (so that at most 1 − `quantile` of nominal ticks can reach P ≥ 0.5) for the best
//! *balanced accuracy* of "P ≥ 0.5" between nominal and degraded ticks, the steepness following
//! as above; a candidate too close to x_q for P(x_q) ≤ `target_p` within the allowed steepness
//! is not taken. Unlike the nominal rule the search may go below `min_gap` from the largest
//! nominal event (a robot that never stalls in its nominal runs may get a velocity 0.5 point
//! of one second, if its degraded runs say so). The nominal fit is kept unless that improves
//! the balanced accuracy by at least `min_gain`: a vital the faults do not touch should not be
//! retuned to chase noise. (AUC would not do: every P form is monotonic in the oriented event,
//! so the AUC of P does not depend on the constants at all.) Every degraded tick counts for
//! every vital: the windows say when a run was degraded, not which vital should see it.
//!
//! ## Over several trials: −ρ(average health, T_comp)
//!
//! [`fit_rho`] takes trials of one task at several levels of degradation and searches the
//! probability-stage constants for the most negative Spearman ρ between each run's average
//! health and its T_comp, over the runs that reached their goal (the paper's check, §VI). The
//! health is a window sum of a mean over all vitals, so the objective couples every constant:
//! the search is coordinate-wise (each constant in turn tried at ×¼ … ×4 of its value within
//! its allowed range, a change kept only when ρ falls), for a few rounds. It starts from the
//! given profile, so ρ never gets worse than there; it finds a better local optimum, not the
//! global one.

mod curve;
mod events;
mod faults;
mod report;
mod rho;
#[cfg(test)]
mod tests;

use std::borrow::Cow;
use std::path::PathBuf;

use indexmap::IndexMap;
use serde::Serialize;

use crate::analysis::{Analysis, needs_resample};
use crate::profile::Profile;
use crate::vitals::{self, Vital, registry};
use events::{fit_events, separation};
pub use faults::{fault_windows_path, parse_fault_windows, read_fault_windows};
pub use report::{FitSources, utc_timestamp};
pub use rho::{RhoFit, fit_rho};

/// The constants of a fit; [`Default`] gives the documented values.
#[derive(Debug, Clone, PartialEq)]
pub struct FitOptions {
    /// The share of nominal events that must sit low on the curve (0.95).
    pub quantile: f64,
    /// The highest P allowed at that quantile (0.05).
    pub target_p: f64,
    /// How far beyond the largest nominal event P reaches 0.5, as a fraction of that event's
    /// distance from the nominal median (0.5).
    pub margin: f64,
    /// The least distance from the largest nominal event to the 0.5 point, per vital id, in
    /// the vital's event units; vitals not listed take their [`Vital::fit_min_gap`].
    pub min_gap: IndexMap<String, f64>,
    /// The least gain in balanced accuracy for a fit on degraded ticks to replace the nominal
    /// fit (0.02).
    pub min_gain: f64,
    /// The fewest nominal events a vital needs to be fitted (20).
    pub min_events: usize,
    /// The vitals to fit; empty: every vital the base profile enables.
    pub vitals: Vec<String>,
}

impl Default for FitOptions {
    fn default() -> Self {
        let min_gap = registry().iter().map(|v| (v.id().to_owned(), v.fit_min_gap())).collect();
        Self {
            quantile: 0.95,
            target_p: 0.05,
            margin: 0.5,
            min_gap,
            min_gain: 0.02,
            min_events: 20,
            vitals: Vec::new(),
        }
    }
}

impl FitOptions {
    /// Refuses values a fit cannot use; the message names the option.
    pub fn validate(&self) -> Result<(), FitError> {
        let bad = |what: String| Err(FitError::Options(what));
        if !(self.quantile >= 0.5 && self.quantile < 1.0) {
            return bad(format!("quantile {}: expected 0.5 ≤ quantile < 1", self.quantile));
        }
        if !(self.target_p > 0.0 && self.target_p < 0.5) {
            return bad(format!("target P {}: expected 0 < target < 0.5", self.target_p));
        }
        if !(self.margin.is_finite() && self.margin >= 0.0) {
            return bad(format!("margin {}: expected a finite number ≥ 0", self.margin));
        }
        if !(self.min_gain.is_finite() && self.min_gain >= 0.0) {
            return bad(format!("min gain {}: expected a finite number ≥ 0", self.min_gain));
        }
        for (id, gap) in &self.min_gap {
            if !(gap.is_finite() && *gap > 0.0) {
                return bad(format!("min gap of {id} {gap}: expected a finite number > 0"));
            }
        }
        for id in &self.vitals {
            if vitals::by_id(id).is_none() {
                let known: Vec<_> = registry().iter().map(|v| v.id()).collect();
                return bad(format!("unknown vital {id}; known: {}", known.join(", ")));
            }
        }
        Ok(())
    }

    fn gap(&self, vital: &dyn Vital) -> f64 {
        self.min_gap.get(vital.id()).copied().unwrap_or_else(|| vital.fit_min_gap())
    }
}

/// Why a fit could not be done or its inputs read.
#[derive(Debug, thiserror::Error)]
pub enum FitError {
    /// An option out of range.
    #[error("fit: {0}")]
    Options(String),
    /// A fault-window file could not be read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A fault-window file is not a list of [start_s, end_s] windows.
    #[error("{}: {reason}", path.display())]
    Windows {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
}

/// A run known to be degraded: wholly, or within time windows.
#[derive(Debug, Clone, Copy)]
pub struct Degraded<'a> {
    /// Its analysis.
    pub analysis: &'a Analysis,
    /// The windows [start_s, end_s) in seconds since t_s (the analysis's tick 0) in which it is
    /// degraded; `None`: the whole run.
    pub windows: Option<&'a [(f64, f64)]>,
}

/// One constant that the fit moved.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParamChange {
    /// The vital.
    pub vital: String,
    /// The parameter key.
    pub key: String,
    /// Its value in the base profile.
    pub old: f64,
    /// Its fitted value.
    pub new: f64,
}

/// How well one vital's P separates degraded from nominal ticks, "P ≥ 0.5" taken as its alarm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Separation {
    /// Nominal ticks with an event.
    pub nominal_ticks: usize,
    /// Share of them with P ≥ 0.5: false alarms.
    pub false_alarm_rate: Option<f64>,
    /// Mean P over them.
    pub nominal_mean_p: Option<f64>,
    /// P at the nominal events' quantile (the oriented event).
    pub p_at_quantile: Option<f64>,
    /// Degraded ticks with an event.
    pub degraded_ticks: usize,
    /// Share of them with P ≥ 0.5.
    pub detection_rate: Option<f64>,
    /// (detection rate + 1 − false-alarm rate) / 2, when there are both kinds of tick.
    pub balanced_accuracy: Option<f64>,
}

/// How one vital was fitted.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "status", content = "detail", rename_all = "snake_case")]
pub enum Outcome {
    /// From the nominal events alone.
    Nominal,
    /// The 0.5 point moved to separate degraded ticks better.
    Separation,
    /// Left as in the base profile; why.
    Skipped(String),
}

/// One vital's fit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VitalFit {
    /// The vital.
    pub id: String,
    /// What was done.
    pub outcome: Outcome,
    /// Nominal events (oriented: larger is worse): their quantile, median and largest.
    pub nominal_quantile: Option<f64>,
    /// The nominal median.
    pub nominal_median: Option<f64>,
    /// The largest nominal event.
    pub nominal_max: Option<f64>,
    /// The oriented event at which the fitted P is 0.5.
    pub half_point: Option<f64>,
    /// Under the base profile.
    pub before: Separation,
    /// Under the fitted profile.
    pub after: Separation,
}

/// Adverse events of a set of runs under one profile.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct HealthCheck {
    /// Runs.
    pub runs: usize,
    /// Adverse events over them.
    pub adverse_events: usize,
    /// Their total length, seconds.
    pub adverse_seconds: f64,
    /// Degraded runs only: runs with an adverse event during a fault window or within the
    /// health's window after it (or anywhere, for a run degraded as a whole).
    pub runs_caught: usize,
}

/// What a fit produced.
#[derive(Debug, Clone, PartialEq)]
pub struct FitResult {
    /// The fitted profile: the base with the moved constants.
    pub profile: Profile,
    /// Every constant that moved, old → new.
    pub changes: Vec<ParamChange>,
    /// Per vital, registry order.
    pub vitals: Vec<VitalFit>,
    /// Nominal runs: adverse events under the base and the fitted profile.
    pub nominal_health: (HealthCheck, HealthCheck),
    /// Degraded runs: adverse events under the base and the fitted profile.
    pub degraded_health: (HealthCheck, HealthCheck),
    /// Things worth knowing about the inputs.
    pub notes: Vec<String>,
}

/// The P-stage constants of one vital, (key, value).
type Constants = Vec<(&'static str, f64)>;

/// A run's fault windows, [start_s, end_s) in seconds since t_s; `None`: the whole run.
type Windows<'a> = Option<&'a [(f64, f64)]>;

pub(super) fn with_constants(base: &Profile, vital: &dyn Vital, constants: &[(&str, f64)]) -> Profile {
    let mut p = base.clone();
    for (k, v) in constants {
        p.set_param(vital, k, *v);
    }
    p
}

fn in_windows(t_s: f64, windows: &[(f64, f64)]) -> bool {
    windows.iter().any(|(a, b)| t_s >= *a && t_s < *b)
}

/// The events of vital `i` of an analysis, optionally only at the ticks `keep` admits.
fn events(analysis: &Analysis, i: usize, keep: &dyn Fn(f64) -> bool) -> Vec<f64> {
    let dt = analysis.ticks().dt_s;
    analysis
        .vital(i)
        .event
        .iter()
        .enumerate()
        .filter(|(k, _)| keep(*k as f64 * dt))
        .filter_map(|(_, e)| *e)
        .filter(|e| e.is_finite())
        .collect()
}

/// An analysis brought up to `profile` where it was made under another one (same sampling).
pub(super) fn under<'a>(analysis: &'a Analysis, profile: &Profile) -> Cow<'a, Analysis> {
    if analysis.profile() == profile || needs_resample(analysis.profile(), profile) {
        Cow::Borrowed(analysis)
    } else {
        let mut a = analysis.clone();
        a.update(profile);
        Cow::Owned(a)
    }
}

fn health_check(runs: &[(&Analysis, Windows<'_>)], profile: &Profile, degraded: bool) -> HealthCheck {
    let mut out = HealthCheck { runs: runs.len(), ..Default::default() };
    for (analysis, windows) in runs {
        let a = under(analysis, profile);
        let events = a.adverse_events();
        let dt = a.ticks().dt_s;
        out.adverse_events += events.len();
        out.adverse_seconds += events.iter().map(|e| e.end_s - e.start_s + dt).sum::<f64>();
        if degraded {
            // The health sums a window of ticks, so it can cross the alarm up to window − 1
            // ticks after the fault's last tick and still be about the fault.
            let lag = profile.health.window.saturating_sub(1) as f64 * dt;
            let caught = match windows {
                None => !events.is_empty(),
                Some(w) => {
                    events.iter().any(|e| w.iter().any(|(s, t)| e.start_s < *t + lag && e.end_s >= *s))
                }
            };
            out.runs_caught += usize::from(caught);
        }
    }
    out
}

/// Fits `base` to a robot from its nominal runs alone: every enabled vital's P-stage
/// constants move so that normal operation sits low on its curve (see the module doc for
/// the rule). The analyses may have been made under any profile with the same sampling and
/// topics as `base`; their events are taken under `base`. Never fails: a vital that cannot be
/// fitted (unobserved, too few events) keeps the base's constants and says why in
/// [`FitResult::vitals`]. Options out of range are used clamped; check them first with
/// [`FitOptions::validate`] to report them.
pub fn fit_nominal(nominal: &[&Analysis], base: &Profile, options: &FitOptions) -> FitResult {
    fit(nominal, &[], base, options)
}

/// [`fit_nominal`], then, where `degraded` runs are given, each vital's 0.5 point moved to
/// separate degraded from nominal ticks best (see the module doc).
pub fn fit(
    nominal: &[&Analysis],
    degraded: &[Degraded<'_>],
    base: &Profile,
    options: &FitOptions,
) -> FitResult {
    let q = options.quantile.clamp(0.5, 0.9999);
    let mut notes = Vec::new();
    let nominal: Vec<Cow<'_, Analysis>> = nominal.iter().map(|a| under(a, base)).collect();
    let degraded_runs: Vec<(Cow<'_, Analysis>, Windows<'_>)> =
        degraded.iter().map(|d| (under(d.analysis, base), d.windows)).collect();
    if nominal.iter().chain(degraded_runs.iter().map(|(a, _)| a)).any(|a| needs_resample(a.profile(), base)) {
        notes.push(
            "some runs were analysed with other sampling, topics or goal than the base profile; their events are taken as they are"
                .into(),
        );
    }
    let mut profile = base.clone();
    let mut changes = Vec::new();
    let mut fits = Vec::new();
    for (i, vital) in registry().iter().enumerate() {
        let vital = *vital;
        let id = vital.id();
        let nominal_events: Vec<f64> = nominal.iter().flat_map(|a| events(a, i, &|_| true)).collect();
        let degraded_events: Vec<f64> = degraded_runs
            .iter()
            .flat_map(|(a, w)| events(a, i, &|t_s| w.is_none_or(|w| in_windows(t_s, w))))
            .collect();
        let mut fit = VitalFit {
            id: id.to_owned(),
            outcome: Outcome::Nominal,
            nominal_quantile: None,
            nominal_median: None,
            nominal_max: None,
            half_point: None,
            before: Separation::default(),
            after: Separation::default(),
        };
        let skip = if !options.vitals.is_empty() && !options.vitals.iter().any(|v| v == id) {
            Some("not asked for".to_owned())
        } else if !base.enabled(id) {
            Some("disabled in the base profile".to_owned())
        } else if nominal_events.len() < options.min_events.max(1) {
            Some(format!(
                "{} nominal events (unobserved?); at least {} needed",
                nominal_events.len(),
                options.min_events.max(1)
            ))
        } else {
            None
        };
        fit.before = separation(vital, base, base, &nominal_events, &degraded_events, q);
        if let Some(why) = skip {
            fit.after = fit.before;
            fit.outcome = Outcome::Skipped(why);
            fits.push(fit);
            continue;
        }
        let Some(ef) = fit_events(vital, base, &nominal_events, &degraded_events, options) else {
            fit.after = fit.before;
            fit.outcome = Outcome::Skipped("no nominal events".into());
            fits.push(fit);
            continue;
        };
        fit.nominal_quantile = Some(ef.x_q);
        fit.nominal_median = Some(ef.x_med);
        fit.nominal_max = Some(ef.x_hi);
        if ef.by_separation {
            fit.outcome = Outcome::Separation;
        }
        let chosen = ef.constants;
        // The fit keeps the sign of a logistic's steepness, so this is oriented as the events.
        let fitted = with_constants(base, vital, &chosen);
        fit.half_point = vital.curve().half_point(&fitted.context(vital, 1.0));
        for (key, new) in &chosen {
            let old = base.param_value(vital, key);
            profile.set_param(vital, key, *new);
            if (old - new).abs() > 1e-12 * old.abs().max(1.0) {
                changes.push(ParamChange { vital: id.to_owned(), key: (*key).to_owned(), old, new: *new });
            }
        }
        fit.after = separation(vital, base, &profile, &nominal_events, &degraded_events, q);
        fits.push(fit);
    }

    let nominal_refs: Vec<(&Analysis, Windows<'_>)> = nominal.iter().map(|a| (a.as_ref(), None)).collect();
    let degraded_refs: Vec<(&Analysis, Windows<'_>)> =
        degraded_runs.iter().map(|(a, w)| (a.as_ref(), *w)).collect();
    FitResult {
        nominal_health: (
            health_check(&nominal_refs, base, false),
            health_check(&nominal_refs, &profile, false),
        ),
        degraded_health: (
            health_check(&degraded_refs, base, true),
            health_check(&degraded_refs, &profile, true),
        ),
        profile,
        changes,
        vitals: fits,
        notes,
    }
}
