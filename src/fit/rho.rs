//! The search of the P(suffering) constants for the most negative Spearman ρ between each
//! run's average health and its T_comp (the paper's check, §VI), coordinate-wise, and its
//! cross-validation over runs.

use serde::Serialize;

use super::curve::{Round, clamp_to_spec, round4};
use super::{ParamChange, Step, under};
use crate::analysis::Analysis;
use crate::profile::Profile;
use crate::vitals::{Stage, Vital, registry};

/// A run taking part in the search.
#[derive(Debug, Clone, Copy)]
pub struct RhoTrial<'a> {
    /// Its analysis.
    pub analysis: &'a Analysis,
    /// Whether it is a nominal run: its events bound the search (P at their quantile).
    pub nominal: bool,
}

/// How [`fit_rho_checked`] searches.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RhoOptions {
    /// Passes over the constants (3).
    pub rounds: usize,
    /// The quantile of each vital's nominal events that must stay low on its curve (0.95).
    pub quantile: f64,
    /// The highest P allowed there (0.05); a starting profile already above it may not rise.
    pub target_p: f64,
}

impl Default for RhoOptions {
    fn default() -> Self {
        Self { rounds: 3, quantile: 0.95, target_p: 0.05 }
    }
}

/// The search scored on runs it did not see.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CrossValidated {
    /// Folds: one per run with 20 runs or fewer (leave one out), else 10.
    pub folds: usize,
    /// ρ over every run, each run's average health taken under the profile its fold's search
    /// found without it; `None` where undefined.
    pub rho: Option<f64>,
    /// Whether that is better (lower) than the starting profile's ρ: if not, the starting
    /// constants are kept.
    pub better_than_start: bool,
}

/// What [`fit_rho`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct RhoFit {
    /// The profile written: the search's, or the starting one where the cross-validated ρ was
    /// not better than the start's.
    pub profile: Profile,
    /// ρ(average health, T_comp) under the starting profile; `None` with fewer than 3 runs
    /// with a health or no spread.
    pub before: Option<f64>,
    /// ρ under the searched profile, in sample (on the runs it was searched on).
    pub after: Option<f64>,
    /// The search on held-out runs, where it was asked for.
    pub cross_validated: Option<CrossValidated>,
    /// Every constant of [`RhoFit::profile`] that differs from the start.
    pub changes: Vec<ParamChange>,
    /// The trials (indices) that did not reach their goal: ranked as the slowest, tied.
    pub unreached: Vec<usize>,
    /// The trials (indices) left out for having no average health (too short).
    pub no_health: Vec<usize>,
}

/// Spearman's ρ of the average healths and T_comp, a run that did not reach its goal taking
/// the slowest rank (tied with every other such run); runs without a health left out.
pub(super) fn rho_of(health: &[Option<f64>], t_comp: &[Option<f64>]) -> Option<f64> {
    let (mut h, mut t) = (Vec::new(), Vec::new());
    for (health, time) in health.iter().zip(t_comp) {
        if let Some(hv) = health {
            h.push(*hv);
            // Slower than any run that arrived, and the same for all that did not.
            t.push(time.unwrap_or(f64::MAX));
        }
    }
    crate::stats::spearman(&h, &t).map(|s| s.rho)
}

/// The average health of `run` under `profile`.
fn average_health(run: &mut Analysis, profile: &Profile) -> Option<f64> {
    run.update(profile);
    run.summary().average_health
}

/// ρ of the runs `members` under `profile`.
fn rho_under(
    runs: &mut [Analysis],
    members: &[usize],
    t_comp: &[Option<f64>],
    profile: &Profile,
) -> Option<f64> {
    let health: Vec<Option<f64>> = members.iter().map(|&i| average_health(&mut runs[i], profile)).collect();
    let times: Vec<Option<f64>> = members.iter().map(|&i| t_comp[i]).collect();
    rho_of(&health, &times)
}

/// For each vital, the raw event at the `quantile` of the nominal runs' events (oriented
/// under `start`), and the highest P allowed there: the target, or the start's P where that is
/// already higher (the search may not make it worse).
fn bounds(
    runs: &[Analysis],
    members: &[usize],
    nominal: &[bool],
    start: &Profile,
    options: &RhoOptions,
) -> Vec<Option<(f64, f64)>> {
    registry()
        .iter()
        .enumerate()
        .map(|(i, vital)| {
            let ctx = start.context(*vital, 1.0);
            let curve = vital.curve();
            let oriented: Vec<f64> = members
                .iter()
                .filter(|&&r| nominal[r])
                .flat_map(|&r| super::events(&runs[r], i, &|_| true))
                .map(|e| curve.orient(&ctx, e))
                .collect();
            let x = crate::stats::quantile(&oriented, options.quantile)?;
            let e = curve.event_at(&ctx, x);
            Some((e, options.target_p.max(vital.p_suffering(&ctx, e))))
        })
        .collect()
}

fn allowed(vital: &dyn Vital, index: usize, bounds: &[Option<(f64, f64)>], candidate: &Profile) -> bool {
    bounds[index]
        .is_none_or(|(e, limit)| vital.p_suffering(&candidate.context(vital, 1.0), e) <= limit + 1e-9)
}

/// The coordinate search over the runs `members`, from `start`: the profile with the lowest ρ
/// and that ρ.
fn search(
    runs: &mut [Analysis],
    members: &[usize],
    t_comp: &[Option<f64>],
    nominal: &[bool],
    start: &Profile,
    options: &RhoOptions,
) -> (Profile, Option<f64>) {
    let bounds = bounds(runs, members, nominal, start, options);
    let mut best = start.clone();
    let mut best_rho = rho_under(runs, members, t_comp, start);
    for _ in 0..options.rounds {
        let mut moved = false;
        for (index, vital) in registry().iter().copied().enumerate() {
            for spec in vital.params().iter().filter(|s| s.stage == Stage::Probability) {
                let current = best.param_value(vital, spec.key);
                // Steps of ×¼ … ×4, and the paper's value: a factor never changes a sign, so a
                // 0.5 point put on the wrong side of zero could not come back without it.
                let steps = [0.25, 0.5, 0.75, 0.9, 1.1, 1.25, 1.5, 2.0, 4.0].map(|f| current * f);
                for target in steps.into_iter().chain([spec.default]) {
                    let value = round4(clamp_to_spec(vital, spec.key, target), Round::Nearest);
                    if value == current || !value.is_finite() {
                        continue;
                    }
                    let mut candidate = best.clone();
                    candidate.set_param(vital, spec.key, value);
                    if !allowed(vital, index, &bounds, &candidate) {
                        continue;
                    }
                    let rho = rho_under(runs, members, t_comp, &candidate);
                    if let Some(r) = rho
                        && best_rho.is_none_or(|b| r < b - 1e-9)
                    {
                        best = candidate;
                        best_rho = Some(r);
                        moved = true;
                    }
                }
            }
        }
        if !moved {
            break;
        }
    }
    (best, best_rho)
}

/// Folds of `n` runs: leave one out up to 20 runs, else 10, run i in fold i mod k.
fn folds(n: usize) -> usize {
    if n <= 20 { n } else { 10 }
}

/// Searches the probability-stage constants of `base` for the most negative ρ(average health,
/// T_comp) over `trials` (see the module doc), in `rounds` passes over the constants; no
/// bound from nominal runs and no cross-validation: the in-sample search alone.
pub fn fit_rho(trials: &[&Analysis], base: &Profile, rounds: usize) -> RhoFit {
    let trials: Vec<RhoTrial<'_>> = trials.iter().map(|a| RhoTrial { analysis: a, nominal: false }).collect();
    run(&trials, base, &RhoOptions { rounds, ..Default::default() }, false)
}

/// [`fit_rho`] bounded by the nominal trials (P at their quantile ≤ the target) and
/// cross-validated over runs: each fold's search is made on the other runs and scored on its
/// own, their average healths pooled into one ρ over every run. Where that ρ is not better
/// than the starting profile's, the starting constants are kept ([`RhoFit::profile`]).
pub fn fit_rho_checked(trials: &[RhoTrial<'_>], base: &Profile, options: &RhoOptions) -> RhoFit {
    run(trials, base, options, true)
}

fn run(trials: &[RhoTrial<'_>], base: &Profile, options: &RhoOptions, cross_validate: bool) -> RhoFit {
    // T_comp does not depend on the vital constants; the sampling of `base` must be the trials'.
    let mut runs: Vec<Analysis> = trials.iter().map(|t| under(t.analysis, base).into_owned()).collect();
    let t_comp: Vec<Option<f64>> = runs.iter().map(|a| a.summary().t_comp_s).collect();
    let nominal: Vec<bool> = trials.iter().map(|t| t.nominal).collect();
    let all: Vec<usize> = (0..runs.len()).collect();
    let start_health: Vec<Option<f64>> = runs.iter_mut().map(|r| average_health(r, base)).collect();
    let before = rho_of(&start_health, &t_comp);
    let (searched, after) = search(&mut runs, &all, &t_comp, &nominal, base, options);

    let cross_validated = (cross_validate && runs.len() >= 4).then(|| {
        let k = folds(runs.len());
        let mut held_health = vec![None; runs.len()];
        for fold in 0..k {
            let train: Vec<usize> = all.iter().copied().filter(|i| i % k != fold).collect();
            let (profile, _) = search(&mut runs, &train, &t_comp, &nominal, base, options);
            for i in all.iter().copied().filter(|i| i % k == fold) {
                held_health[i] = average_health(&mut runs[i], &profile);
            }
        }
        let rho = rho_of(&held_health, &t_comp);
        let better_than_start = match (rho, before) {
            (Some(r), Some(b)) => r < b - 1e-9,
            (Some(_), None) => true,
            (None, _) => false,
        };
        CrossValidated { folds: k, rho, better_than_start }
    });
    let profile = match &cross_validated {
        Some(cv) if !cv.better_than_start => base.clone(),
        _ => searched,
    };
    let mut changes = Vec::new();
    for vital in registry().iter().copied() {
        for spec in vital.params() {
            let (old, new) = (base.param_value(vital, spec.key), profile.param_value(vital, spec.key));
            if old != new {
                changes.push(ParamChange {
                    vital: vital.id().to_owned(),
                    key: spec.key.to_owned(),
                    old,
                    new,
                    by: Step::RhoSearch,
                });
            }
        }
    }
    RhoFit {
        profile,
        before,
        after,
        cross_validated,
        changes,
        unreached: (0..runs.len()).filter(|&i| t_comp[i].is_none()).collect(),
        no_health: (0..runs.len()).filter(|&i| start_health[i].is_none()).collect(),
    }
}
