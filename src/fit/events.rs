//! The fit of one vital's P curve to its events: from the nominal events alone, then, where
//! degraded events are given, the 0.5 point moved to separate them best (the rules are in
//! the module doc of [`crate::fit`]).

use super::curve::constants;
use super::{Constants, FitOptions, Separation, with_constants};
use crate::profile::Profile;
use crate::vitals::Vital;

/// What fitting one vital's events gave.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct EventFit {
    /// The oriented nominal events' quantile, median, high quantile (the half point's anchor)
    /// and largest.
    pub(super) x_q: f64,
    pub(super) x_med: f64,
    pub(super) x_top: f64,
    pub(super) x_hi: f64,
    /// The oriented event the 0.5 point was put at.
    pub(super) x_b: f64,
    /// The P-stage constants.
    pub(super) constants: Constants,
    /// Whether the degraded events moved the 0.5 point away from the nominal rule's.
    pub(super) by_separation: bool,
}

/// Fits one vital's P-stage constants to its raw `nominal` events, then, where `degraded`
/// events are given, moves the 0.5 point to separate them best (the module doc has both
/// rules); `None` when there are no nominal events.
pub(super) fn fit_events(
    vital: &dyn Vital,
    base: &Profile,
    nominal: &[f64],
    degraded: &[f64],
    options: &FitOptions,
) -> Option<EventFit> {
    let q = options.quantile.clamp(0.5, 0.9999);
    let t = options.target_p.clamp(1e-6, 0.499);
    let margin = options.margin.max(0.0);
    let curve = vital.curve();
    let ctx = base.context(vital, 1.0);
    let mut x: Vec<f64> = nominal.iter().map(|e| curve.orient(&ctx, *e)).filter(|x| x.is_finite()).collect();
    x.sort_by(f64::total_cmp);
    let x_q = crate::stats::quantile_sorted(&x, q)?;
    let x_med = crate::stats::quantile_sorted(&x, 0.5)?;
    let x_hi = *x.last()?;
    // From a high quantile, not the largest: one odd tick must not carry the curve with it.
    let x_top = crate::stats::quantile_sorted(&x, options.half_quantile.clamp(0.5, 1.0))?.max(x_q);
    let x_b = x_top + (margin * (x_top - x_med)).max(options.gap(vital));
    let mut fit = EventFit {
        x_q,
        x_med,
        x_top,
        x_hi,
        x_b,
        constants: constants(vital, base, x_b, x_q, t),
        by_separation: false,
    };
    if degraded.is_empty() {
        return Some(fit);
    }
    let score = |c: &[(&str, f64)]| {
        separation(vital, base, &with_constants(base, vital, c), nominal, degraded, q)
            .balanced_accuracy
            .unwrap_or(0.0)
    };
    let nominal_score = score(&fit.constants);
    // Candidates above every nominal event only, so that no nominal tick reaches P ≥ 0.5: the
    // shipped alarm (persistence) raises on one such tick, and a 0.5 point among the nominal
    // ticks' upper 5 % (or even 1 %) bought detection with a false alarm every minute or two.
    let mut above: Vec<f64> = degraded.iter().map(|e| curve.orient(&ctx, *e)).filter(|v| *v > x_hi).collect();
    above.sort_by(f64::total_cmp);
    above.dedup();
    // At most 64 candidates, spread over the degraded events' quantiles.
    let grid: Vec<f64> = if above.len() <= 64 {
        above
    } else {
        (0..64).filter_map(|k| crate::stats::quantile_sorted(&above, k as f64 / 63.0)).collect()
    };
    // Where the 0.5 point comes too close to x_q for the steepest allowed curve, P(x_q) would
    // exceed the target: such a candidate buys detection with a raised P on every normal tick
    // (and a lower health everywhere), so the nominal condition stays a constraint.
    let p_at = |c: &[(&str, f64)], x: f64| {
        let profile = with_constants(base, vital, c);
        vital.p_suffering(&profile.context(vital, 1.0), curve.event_at(&ctx, x))
    };
    let mut best: Option<(f64, f64, Constants)> = None;
    for candidate in grid {
        let c = constants(vital, base, candidate, x_q, t);
        if p_at(&c, x_q) > t + 1e-9 {
            continue;
        }
        let s = score(&c);
        // Ties go to the candidate nearest the nominal rule's 0.5 point.
        let better = match &best {
            None => true,
            Some((bs, bx, _)) => {
                s > bs + 1e-12 || ((s - bs).abs() <= 1e-12 && (candidate - x_b).abs() < (bx - x_b).abs())
            }
        };
        if better {
            best = Some((s, candidate, c));
        }
    }
    if let Some((s, candidate, c)) = best
        && s >= nominal_score + options.min_gain
    {
        fit.x_b = candidate;
        fit.constants = c;
        fit.by_separation = true;
    }
    Some(fit)
}

/// What one fold of [`leave_one_run_out_false_alarms`] scores: the profile whose thresholds
/// were fitted without the held-out run, every nominal run's events under it, and the
/// degraded events under it.
pub(super) struct Fold {
    /// The base for the P fit: thresholds from the other runs.
    pub profile: Profile,
    /// Events of every nominal run (the held-out one included) under `profile`.
    pub per_run: Vec<Vec<f64>>,
    /// Degraded events under `profile`.
    pub degraded: Vec<f64>,
}

/// The false-alarm rate ("P ≥ 0.5") of the whole fit on runs it did not see: each of the
/// `runs` nominal runs in turn is left out, [`Fold`] gives the thresholds fitted on the others
/// and the events they make, the P curve is fitted on the others' events (and every degraded
/// event), and the held-out run's events are scored under that fit; the alarms pooled over all
/// held-out ticks. `None` with fewer than two runs with events.
pub(super) fn leave_one_run_out_false_alarms(
    vital: &dyn Vital,
    runs: usize,
    fold: &dyn Fn(usize) -> Fold,
    options: &FitOptions,
) -> Option<f64> {
    let (mut alarms, mut ticks) = (0usize, 0usize);
    let mut with_events = 0;
    for held in 0..runs {
        let f = fold(held);
        let Some(own) = f.per_run.get(held) else { continue };
        with_events += usize::from(!own.is_empty());
        let others: Vec<f64> = f
            .per_run
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != held)
            .flat_map(|(_, r)| r.iter().copied())
            .collect();
        let Some(fit) = fit_events(vital, &f.profile, &others, &f.degraded, options) else { continue };
        let profile = with_constants(&f.profile, vital, &fit.constants);
        let ctx = profile.context(vital, 1.0);
        alarms += own.iter().filter(|e| vital.p_suffering(&ctx, **e) >= 0.5).count();
        ticks += own.len();
    }
    (with_events >= 2 && ticks > 0).then(|| alarms as f64 / ticks as f64)
}

/// Separation of the raw events `nominal` and `degraded` under `profile`.
pub(super) fn separation(
    vital: &dyn Vital,
    base: &Profile,
    profile: &Profile,
    nominal: &[f64],
    degraded: &[f64],
    q: f64,
) -> Separation {
    let ctx = profile.context(vital, 1.0);
    let p = |e: f64| vital.p_suffering(&ctx, e);
    let alarm = |e: &&f64| p(**e) >= 0.5;
    let share = |v: &[f64]| (!v.is_empty()).then(|| v.iter().filter(alarm).count() as f64 / v.len() as f64);
    let far = share(nominal);
    let det = share(degraded);
    // Oriented as under the base profile, so that before and after are the same quantile.
    let curve = vital.curve();
    let base_ctx = base.context(vital, 1.0);
    let oriented: Vec<f64> = nominal.iter().map(|e| curve.orient(&base_ctx, *e)).collect();
    let p_at_quantile = crate::stats::quantile(&oriented, q).map(|x| p(curve.event_at(&base_ctx, x)));
    Separation {
        nominal_ticks: nominal.len(),
        false_alarm_rate: far,
        nominal_mean_p: (!nominal.is_empty())
            .then(|| nominal.iter().map(|e| p(*e)).sum::<f64>() / nominal.len() as f64),
        p_at_quantile,
        degraded_ticks: degraded.len(),
        detection_rate: det,
        balanced_accuracy: match (far, det) {
            (Some(f), Some(d)) => Some((d + 1.0 - f) / 2.0),
            _ => None,
        },
    }
}
