//! Fitting a profile to a new robot from its own recordings.
//!
//! The paper's constants place each vital's thresholds and P(suffering) curve for a Clearpath
//! Husky. On another robot normal operation sits elsewhere (a faster robot cruises at the
//! Husky's top speed, a noisier laser has a higher noise level σ all the time, a slower robot
//! a lower goal-progress event), and the Husky's profile raises false alarms or misses faults.
//! [`fit_nominal`] first sets each vital's event-stage thresholds from its nominal signal,
//! then moves the probability-stage constants so that normal operation sits low on each
//! curve; [`fit`] then, given runs or windows known to be degraded, moves each curve's 0.5
//! point to where it separates degraded from nominal ticks best, and with
//! [`FitOptions::maximise_rho`] searches the constants for the paper's ρ, cross-validated.
//! The signal stage and the sampling are not touched: their constants (windows, image sizes,
//! lags) describe the sensors. Everything a [`FitResult`] says (separations, adverse events,
//! the header, the report) is of the profile it returns, after every step.
//!
//! ## Thresholds, from the nominal signals
//!
//! A vital declares its thresholds ([`Vital::fit_thresholds`], none by default): which setting
//! (its own event parameter or a robot setting), which view of its signal (as is, |s|, −s),
//! which ticks, a quantile and a factor. The threshold becomes factor × that quantile of the
//! nominal signal, rounded to 4 digits, never below a floor (the base's value where that is the
//! sensor's noise floor). The paper's vitals declare:
//!
//! - velocity: `robot.max_speed` = 1.25 × the 99th percentile of the nominal speed (a robot
//!   that cruises at the profile's max speed otherwise counts every tick as a runaway);
//!   `stall_speed_m_per_s` = 0.1 × the median moving speed (above the base's stall speed),
//!   never below the base's (the odometry's noise floor at standstill);
//! - localisation: `drift_rate_threshold_m_per_s` = 1.5 × the 99th percentile of the nominal
//!   |drift rate|, never below the base's;
//! - goal progress: `robot.nominal_speed` = the median approach speed (−signal where the
//!   distance to the goal shrinks), so that a normal approach reads near −1 on any robot.
//!
//! The signals do not depend on these thresholds; the runs are then re-analysed under them
//! ([`Analysis::update`] recomputes the event stage) and the curves fitted on the events
//! they give.
//!
//! ## From nominal runs
//!
//! For each vital, take its events over every analysed tick of the nominal runs, oriented so
//! that larger is worse (goal progress has a < 0: a *lower* event is worse; jerk uses |e|).
//! Let x_q be their `quantile` (0.95), x_h their `half_quantile` (0.99), x_med the median.
//! Then:
//!
//! - the **0.5 point** goes a margin beyond the high quantile:
//!   x_b = x_h + max(`margin`·(x_h − x_med), `min_gap[vital]`). Not beyond the largest event:
//!   one outlier tick (an odometry jump) would carry the curve with it;
//! - the **steepness** is the base profile's, made steeper only where needed so that
//!   P(x_q) ≤ `target_p` (never gentler than the base's curve, so that P falls away below the
//!   0.5 point at least as fast as it did).
//!
//! Each constant is rounded to 4 significant digits in the direction that lowers P, so
//! P(x_q) ≤ `target_p` holds in the saved profile, and P(x_b) is 0.5 to within the rounding.
//! Where a condition cannot be met inside a constant's allowed range (|a| ≤ 100) the constant
//! is clamped to it.
//!
//! The in-sample false-alarm rate (P ≥ 0.5 on the nominal ticks) is at most 1 − `half_quantile`
//! by construction, so the report also gives a **leave-one-run-out** rate: each nominal run in
//! turn scored under the rule fitted on the other runs alone: its thresholds (step 1) and its
//! P constants (step 2) both refitted without it.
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
//! ([`crate::faults::read_fault_windows`]), one inside a window (ticks outside them are left out: effects
//! linger). For each vital the 0.5 point is searched over a grid of the degraded events above
//! every nominal event (so that no nominal tick reaches P ≥ 0.5, each of which the persistence
//! alarm would raise on) for the best
//! *balanced accuracy* of "P ≥ 0.5" between nominal and degraded ticks, the steepness following
//! as above; a candidate too close to x_q for P(x_q) ≤ `target_p` within the allowed steepness
//! is not taken. Unlike the nominal rule the search may go below `min_gap` from the nominal
//! high quantile (a robot that never stalls in its nominal runs may get a velocity 0.5 point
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
//! health and its T_comp (the paper's check, §VI). A run that did not reach its goal takes
//! part as the slowest, tied with every other such run (it took longer than any that
//! arrived), and is listed; a run with no health at all is left out and listed. The health is
//! a window sum of a mean over all vitals, so the objective couples every constant: the search
//! is coordinate-wise (each constant in turn tried at ×¼ … ×4 of its value and at the paper's
//! value, within its allowed range, a change kept only when ρ falls), for a few rounds. It starts from the given profile,
//! so the in-sample ρ never gets worse than there; it finds a better local optimum, not the
//! global one.
//!
//! An in-sample ρ flatters: with few runs the search fits their noise. [`fit_rho_checked`]
//! (what `fit --maximise-rho` runs) therefore also
//!
//! - keeps the fit's constraint: a candidate that lifts P at the `quantile` of a vital's
//!   nominal events above `target_p` (or above the start's P there, where the start already
//!   is) is not taken;
//! - cross-validates over runs: k folds (leave one run out with 20 runs or fewer, else 10,
//!   run i in fold i mod k), each fold's search made on the other runs from the same start and
//!   the held-out runs' average health taken under its result; one Spearman ρ over all runs
//!   pooled. Where that held-out ρ is not below the starting profile's ρ, the search is not
//!   trusted: the starting constants are written, and the header and report say so.
//!
//! ## The files
//!
//! This file is longer than the others because the rules above are stated here, once, beside
//! the types they produce; the work is split by job: `thresholds` (the event-stage
//! thresholds), `curve` (the algebra of each P curve), `events` (the nominal and separation
//! fits of one vital), `rho` (the ρ search and its cross-validation), `report` (the header and
//! `--report`), `faults` (the fault-window file), `alarm` (the alarm's rule and constants,
//! `fit --alarm`, cross-validated on runs with fault windows).
//!
//! Over 600 lines, a third of them the doc above: the steps are the submodules, and this file
//! holds what passes between them (the options, the result types) and the driver.

mod alarm;
mod curve;
mod events;
mod report;
mod rho;
#[cfg(test)]
mod tests;
mod thresholds;

use std::borrow::Cow;

use indexmap::IndexMap;
use serde::Serialize;

use crate::analysis::{Analysis, needs_resample};
use crate::profile::Profile;
use crate::vitals::{self, Vital, registry};
pub use alarm::{AlarmFit, AlarmRun, MAX_FALSE_ALARMS_PER_HOUR, fit_alarm};
use events::{Fold, fit_events, leave_one_run_out_false_alarms, separation};
pub use report::{FitSources, utc_timestamp};
pub use rho::{CrossValidated, RhoFit, RhoOptions, RhoTrial, fit_rho, fit_rho_checked};
pub use thresholds::ThresholdChange;

/// The constants of a fit; [`Default`] gives the documented values.
#[derive(Debug, Clone, PartialEq)]
pub struct FitOptions {
    /// The share of nominal events that must sit low on the curve (0.95).
    pub quantile: f64,
    /// The highest P allowed at that quantile (0.05).
    pub target_p: f64,
    /// The high quantile of the nominal events that the 0.5 point is placed from (0.99): not
    /// their largest, so that one outlier tick does not move the curve.
    pub half_quantile: f64,
    /// How far beyond that quantile P reaches 0.5, as a fraction of its distance from the
    /// nominal median (0.5).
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
    /// Set the vitals' event-stage thresholds from the nominal signals first (true).
    pub thresholds: bool,
    /// Then search the P constants for the most negative ρ(average health, T_comp) over every
    /// run given, cross-validated (false).
    pub maximise_rho: bool,
    /// Passes of that search over the constants (3).
    pub rho_rounds: usize,
}

impl Default for FitOptions {
    fn default() -> Self {
        let min_gap = registry().iter().map(|v| (v.id().to_owned(), v.fit_min_gap())).collect();
        Self {
            quantile: 0.95,
            target_p: 0.05,
            half_quantile: 0.99,
            margin: 0.5,
            min_gap,
            min_gain: 0.02,
            min_events: 20,
            vitals: Vec::new(),
            thresholds: true,
            maximise_rho: false,
            rho_rounds: 3,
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
        if !(self.half_quantile >= self.quantile && self.half_quantile <= 1.0) {
            return bad(format!(
                "half quantile {}: expected quantile ({}) ≤ half quantile ≤ 1",
                self.half_quantile, self.quantile
            ));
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

/// Which step of a fit moved a constant last.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Step {
    /// The nominal rule.
    NominalRule,
    /// The separation of degraded ticks.
    Separation,
    /// The ρ search.
    RhoSearch,
}

impl Step {
    /// As the header and the report say it.
    pub fn name(self) -> &'static str {
        match self {
            Self::NominalRule => "nominal rule",
            Self::Separation => "separation",
            Self::RhoSearch => "ρ search",
        }
    }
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
    /// The step that set it.
    pub by: Step,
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
    /// The high quantile ([`FitOptions::half_quantile`]) the 0.5 point was placed from.
    pub nominal_high: Option<f64>,
    /// The largest nominal event.
    pub nominal_max: Option<f64>,
    /// The oriented event at which the fitted P is 0.5.
    pub half_point: Option<f64>,
    /// Under the base profile.
    pub before: Separation,
    /// Under the fitted profile.
    pub after: Separation,
    /// The fit's rule scored on nominal runs it did not see: each run left out in turn (see
    /// the module doc); `None` with fewer than two nominal runs.
    pub loo_false_alarm_rate: Option<f64>,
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
    /// Every event-stage threshold that moved, old → new, and from what.
    pub thresholds: Vec<ThresholdChange>,
    /// Every P-stage constant that moved, old (the base's) → new (the written profile's).
    pub changes: Vec<ParamChange>,
    /// The ρ search, where it was asked for.
    pub rho: Option<RhoFit>,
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

/// Fits `base` to a robot from its nominal runs alone: every enabled vital's event-stage
/// thresholds from its nominal signal, then its P-stage constants so that normal operation
/// sits low on its curve (see the module doc for the rules). The analyses may have been made
/// under any profile with the same sampling and topics as `base`. Never fails: a vital that
/// cannot be fitted (unobserved, too few events) keeps the base's constants and says why in
/// [`FitResult::vitals`]. Options out of range are used clamped; check them first with
/// [`FitOptions::validate`] to report them.
pub fn fit_nominal(nominal: &[&Analysis], base: &Profile, options: &FitOptions) -> FitResult {
    fit(nominal, &[], base, options)
}

/// Why vital `id` is not fitted, if it is not.
fn skip_reason(id: &str, base: &Profile, nominal_events: usize, options: &FitOptions) -> Option<String> {
    let least = options.min_events.max(1);
    if !options.vitals.is_empty() && !options.vitals.iter().any(|v| v == id) {
        Some("not asked for".to_owned())
    } else if !base.enabled(id) {
        Some("disabled in the base profile".to_owned())
    } else if nominal_events < least {
        Some(format!("{nominal_events} nominal events (unobserved?); at least {least} needed"))
    } else {
        None
    }
}

/// Every run brought up to `profile`.
fn all_under<'a>(runs: &[&'a Analysis], profile: &Profile) -> Vec<Cow<'a, Analysis>> {
    runs.iter().map(|a| under(a, profile)).collect()
}

/// [`fit_nominal`], then, where `degraded` runs are given, each vital's 0.5 point moved to
/// separate degraded from nominal ticks best, then, with [`FitOptions::maximise_rho`], the
/// cross-validated ρ search over every run (see the module doc). Everything the result says
/// (separations, adverse events, changes) is of the profile it returns.
#[allow(
    clippy::too_many_lines,
    reason = "the fit's steps in their order (each a function of its own) and what passes between them"
)]
pub fn fit(
    nominal: &[&Analysis],
    degraded: &[Degraded<'_>],
    base: &Profile,
    options: &FitOptions,
) -> FitResult {
    let q = options.quantile.clamp(0.5, 0.9999);
    let mut notes = Vec::new();
    let degraded_runs: Vec<&Analysis> = degraded.iter().map(|d| d.analysis).collect();
    let windows: Vec<Windows<'_>> = degraded.iter().map(|d| d.windows).collect();
    if nominal.iter().chain(&degraded_runs).any(|a| needs_resample(a.profile(), base)) {
        notes.push(
            "some runs were analysed with other sampling, topics or goal than the base profile; their events are taken as they are"
                .into(),
        );
    }
    let nominal_base = all_under(nominal, base);
    let degraded_base = all_under(&degraded_runs, base);
    let events_of = |runs: &[Cow<'_, Analysis>], i: usize, w: Option<&[Windows<'_>]>| -> Vec<Vec<f64>> {
        runs.iter()
            .enumerate()
            .map(|(r, a)| {
                let w = w.and_then(|w| w[r]);
                events(a, i, &|t_s| w.is_none_or(|w| in_windows(t_s, w)))
            })
            .collect()
    };

    // Step 1: the thresholds, each vital's from its own nominal signal (the signals do not
    // depend on them, so the base's analyses serve).
    let mut thresholded = base.clone();
    let mut threshold_changes = Vec::new();
    let base_refs: Vec<&Analysis> = nominal_base.iter().map(|a| a.as_ref()).collect();
    let mut skips = Vec::new();
    for (i, vital) in registry().iter().enumerate() {
        let n: usize = events_of(&nominal_base, i, None).iter().map(Vec::len).sum();
        let skip = skip_reason(vital.id(), base, n, options);
        if skip.is_none() && options.thresholds {
            threshold_changes.extend(thresholds::fit_thresholds(
                *vital,
                i,
                &base_refs,
                base,
                &mut thresholded,
                options.min_events,
            ));
        }
        skips.push(skip);
    }

    // Step 2: the P curves, on the events those thresholds give.
    let nominal_t = all_under(nominal, &thresholded);
    let degraded_t = all_under(&degraded_runs, &thresholded);
    let mut profile = thresholded.clone();
    let mut outcomes = Vec::new();
    for (i, vital) in registry().iter().enumerate() {
        let vital = *vital;
        let per_run = events_of(&nominal_t, i, None);
        let nominal_events: Vec<f64> = per_run.iter().flatten().copied().collect();
        let degraded_events: Vec<f64> = events_of(&degraded_t, i, Some(&windows)).concat();
        let mut fit = VitalFit {
            id: vital.id().to_owned(),
            outcome: Outcome::Nominal,
            nominal_quantile: None,
            nominal_median: None,
            nominal_high: None,
            nominal_max: None,
            half_point: None,
            before: Separation::default(),
            after: Separation::default(),
            loo_false_alarm_rate: None,
        };
        let ef = match &skips[i] {
            Some(why) => Err(why.clone()),
            None => fit_events(vital, &thresholded, &nominal_events, &degraded_events, options)
                .ok_or_else(|| "no nominal events".to_owned()),
        };
        match ef {
            Err(why) => fit.outcome = Outcome::Skipped(why),
            Ok(ef) => {
                fit.nominal_quantile = Some(ef.x_q);
                fit.nominal_median = Some(ef.x_med);
                fit.nominal_high = Some(ef.x_top);
                fit.nominal_max = Some(ef.x_hi);
                if ef.by_separation {
                    fit.outcome = Outcome::Separation;
                }
                for (key, new) in &ef.constants {
                    profile.set_param(vital, key, *new);
                }
                // Each fold refits this vital's thresholds without the held-out run, so the
                // rate scores the whole fit (step 1 and step 2) on a run it did not see.
                let fold = |held: usize| -> Fold {
                    let same = || Fold {
                        profile: thresholded.clone(),
                        per_run: per_run.clone(),
                        degraded: degraded_events.clone(),
                    };
                    if !options.thresholds || vital.fit_thresholds().is_empty() {
                        return same();
                    }
                    let others: Vec<&Analysis> =
                        base_refs.iter().enumerate().filter(|(j, _)| *j != held).map(|(_, a)| *a).collect();
                    let mut p = thresholded.clone();
                    thresholds::reset_thresholds(vital, base, &mut p);
                    thresholds::fit_thresholds(vital, i, &others, base, &mut p, options.min_events);
                    if p == thresholded {
                        return same();
                    }
                    let nominal_p = all_under(nominal, &p);
                    let degraded_p = all_under(&degraded_runs, &p);
                    Fold {
                        per_run: events_of(&nominal_p, i, None),
                        degraded: events_of(&degraded_p, i, Some(&windows)).concat(),
                        profile: p,
                    }
                };
                fit.loo_false_alarm_rate =
                    leave_one_run_out_false_alarms(vital, per_run.len(), &fold, options);
            }
        }
        outcomes.push(fit);
    }

    // Step 3: the ρ search over every run, from the fitted profile.
    let rho = options.maximise_rho.then(|| {
        let mut trials: Vec<RhoTrial<'_>> =
            nominal_t.iter().map(|a| RhoTrial { analysis: a.as_ref(), nominal: true }).collect();
        trials.extend(degraded_t.iter().map(|a| RhoTrial { analysis: a.as_ref(), nominal: false }));
        let rho_options = RhoOptions { rounds: options.rho_rounds, quantile: q, target_p: options.target_p };
        fit_rho_checked(&trials, &profile, &rho_options)
    });
    let fitted = profile.clone();
    if let Some(r) = &rho {
        profile = r.profile.clone();
    }

    // What the written profile does, against the base.
    let mut changes = Vec::new();
    let nominal_f = all_under(nominal, &profile);
    let degraded_f = all_under(&degraded_runs, &profile);
    for (i, vital) in registry().iter().enumerate() {
        let vital = *vital;
        let fit = &mut outcomes[i];
        let base_events = (
            events_of(&nominal_base, i, None).concat(),
            events_of(&degraded_base, i, Some(&windows)).concat(),
        );
        fit.before = separation(vital, base, base, &base_events.0, &base_events.1, q);
        let after_events =
            (events_of(&nominal_f, i, None).concat(), events_of(&degraded_f, i, Some(&windows)).concat());
        fit.after = separation(vital, base, &profile, &after_events.0, &after_events.1, q);
        if !matches!(fit.outcome, Outcome::Skipped(_)) {
            // The fit keeps the sign of a logistic's steepness, so this is oriented as the events.
            fit.half_point = vital.curve().half_point(&profile.context(vital, 1.0));
        }
        for spec in vital.params().iter().filter(|s| s.stage == vitals::Stage::Probability) {
            let (old, new) = (base.param_value(vital, spec.key), profile.param_value(vital, spec.key));
            if (old - new).abs() <= 1e-12 * old.abs().max(1.0) {
                continue;
            }
            let by = if new != fitted.param_value(vital, spec.key) {
                Step::RhoSearch
            } else if fit.outcome == Outcome::Separation {
                Step::Separation
            } else {
                Step::NominalRule
            };
            changes.push(ParamChange {
                vital: vital.id().to_owned(),
                key: spec.key.to_owned(),
                old,
                new,
                by,
            });
        }
    }

    let nominal_refs: Vec<(&Analysis, Windows<'_>)> = nominal.iter().map(|a| (*a, None)).collect();
    let degraded_refs: Vec<(&Analysis, Windows<'_>)> =
        degraded_runs.iter().zip(&windows).map(|(a, w)| (*a, *w)).collect();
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
        thresholds: threshold_changes,
        changes,
        rho,
        vitals: outcomes,
        notes,
    }
}
