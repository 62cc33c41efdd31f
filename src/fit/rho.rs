//! The search of the P(suffering) constants for the most negative Spearman ρ between each
//! run's average health and its T_comp (the paper's check, §VI), coordinate-wise.

use super::curve::{Round, clamp_to_spec, round4};
use super::{ParamChange, under};
use crate::analysis::Analysis;
use crate::profile::Profile;
use crate::vitals::{Stage, registry};

/// What [`fit_rho`] found.
#[derive(Debug, Clone)]
pub struct RhoFit {
    /// The profile with the constants that gave the lowest ρ.
    pub profile: Profile,
    /// ρ(average health, T_comp) under the starting profile; `None` with fewer than 3 reached
    /// runs or no spread.
    pub before: Option<f64>,
    /// ρ under the fitted profile.
    pub after: Option<f64>,
    /// Every constant that moved.
    pub changes: Vec<ParamChange>,
}

/// ρ(average health, T_comp) of `runs` under `profile` (each run re-analysed from its cache).
fn rho_under(runs: &mut [Analysis], t_comp: &[Option<f64>], profile: &Profile) -> Option<f64> {
    let (mut health, mut times) = (Vec::new(), Vec::new());
    for (run, t) in runs.iter_mut().zip(t_comp) {
        run.update(profile);
        if let (Some(t), Some(h)) = (t, run.summary().average_health) {
            health.push(h);
            times.push(*t);
        }
    }
    crate::stats::spearman(&health, &times).map(|s| s.rho)
}

/// Searches the probability-stage constants of `base` for the most negative ρ(average health,
/// T_comp) over `trials` (see the module doc), in `rounds` passes over the constants.
pub fn fit_rho(trials: &[&Analysis], base: &Profile, rounds: usize) -> RhoFit {
    // T_comp does not depend on the vital constants; the sampling of `base` must be the trials'.
    let mut runs: Vec<Analysis> = trials.iter().map(|a| under(a, base).into_owned()).collect();
    let t_comp: Vec<Option<f64>> = runs.iter().map(|a| a.summary().t_comp_s).collect();
    let before = rho_under(&mut runs, &t_comp, base);
    let mut best = base.clone();
    let mut best_rho = before;
    for _ in 0..rounds {
        let mut moved = false;
        for vital in registry().iter().copied() {
            for spec in vital.params().iter().filter(|s| s.stage == Stage::Probability) {
                let current = best.param_value(vital, spec.key);
                for factor in [0.25, 0.5, 0.75, 0.9, 1.1, 1.25, 1.5, 2.0, 4.0] {
                    let value = round4(clamp_to_spec(vital, spec.key, current * factor), Round::Nearest);
                    if value == current || !value.is_finite() {
                        continue;
                    }
                    let mut candidate = best.clone();
                    candidate.set_param(vital, spec.key, value);
                    let rho = rho_under(&mut runs, &t_comp, &candidate);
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
    let mut changes = Vec::new();
    for vital in registry().iter().copied() {
        for spec in vital.params() {
            let (old, new) = (base.param_value(vital, spec.key), best.param_value(vital, spec.key));
            if old != new {
                changes.push(ParamChange {
                    vital: vital.id().to_owned(),
                    key: spec.key.to_owned(),
                    old,
                    new,
                });
            }
        }
    }
    RhoFit { profile: best, before, after: best_rho, changes }
}
