//! Choosing the alarm's rule and constants (`fit --alarm`): on runs whose fault windows are
//! known (nominal runs have none), each candidate of a small grid is scored as `evaluate`
//! scores an alarm ([`crate::evaluate::detect`]: a window is caught by an alarm that starts in
//! it or within the grace after it; an alarm that starts in no window is a false alarm), and
//! the best is kept by one order of preference:
//!
//! 1. at most [`MAX_FALSE_ALARMS_PER_HOUR`] false alarms an hour (a robot that is told to
//!    recover twice an hour for nothing stops being listened to); where no candidate meets
//!    it, the fewest;
//! 2. then the most fault windows caught;
//! 3. then the shortest median delay.
//!
//! The choice is cross-validated over runs: k folds (run i in fold i mod k), each fold's
//! candidate chosen on the other runs (the CUSUM references measured on those runs too) and
//! scored on the fold's; the held-out figures pooled over every fold are what the report and
//! the profile's header give. The constants written are those chosen on all the runs: the
//! best rule and its latch, and beside it every other rule's own best constants, so that
//! `evaluate` sets each rule side by side at its best.
//!
//! The grid: the `paper` and `suffering` rules as the profile has them; `persistence` with
//! p_on ∈ {0.5, 0.6, 0.7, 0.8, 0.9} for 1–5 ticks (clearing at 0.6·p_on after 1 or 3 ticks);
//! `cusum` with κ ∈ {0.02, 0.05, 0.1, 0.2} and h ∈ {0.25, 0.5, 1, 2, 4}, each vital's
//! reference its mean P over the ticks outside every fault window (and its grace).

use crate::analysis::Analysis;
use crate::evaluate::{Detection, RunDetection, detect};
use crate::profile::Profile;
use crate::settings::{AlarmKind, AlarmSettings};
use crate::vitals::registry;

/// The false-alarm rate a candidate must stay within to be preferred, per hour.
pub const MAX_FALSE_ALARMS_PER_HOUR: f64 = 1.0;

/// One run for the alarm fit: its analysis and its fault windows (seconds since t_s; empty
/// for a nominal run).
#[derive(Debug, Clone, Copy)]
pub struct AlarmRun<'a> {
    /// The run's analysis (under any profile: it is brought up to date with each candidate).
    pub analysis: &'a Analysis,
    /// Its fault windows.
    pub windows: &'a [(f64, f64)],
}

/// What [`fit_alarm`] chose and how well it does.
#[derive(Debug, Clone, PartialEq)]
pub struct AlarmFit {
    /// The alarm chosen on all the runs.
    pub alarm: AlarmSettings,
    /// Its figures on all the runs (in sample).
    pub in_sample: Detection,
    /// The figures of each fold's choice on that fold's runs, pooled: the held-out figures.
    pub held_out: Detection,
    /// Folds.
    pub folds: usize,
    /// Candidates tried per choice.
    pub candidates: usize,
}

/// The candidates for `base`'s alarm, each vital's CUSUM reference left to [`with_reference`].
fn candidates(base: &AlarmSettings) -> Vec<AlarmSettings> {
    let mut out = vec![
        AlarmSettings { rule: AlarmKind::Paper, clear_ticks: 1, min_duration_s: 0.0, ..base.clone() },
        AlarmSettings { rule: AlarmKind::Suffering, clear_ticks: 1, min_duration_s: 0.0, ..base.clone() },
    ];
    for p_on in [0.5, 0.6, 0.7, 0.8, 0.9] {
        for ticks in 1..=5 {
            for clear_ticks in [1, 3] {
                out.push(AlarmSettings {
                    rule: AlarmKind::Persistence,
                    p_on,
                    ticks,
                    p_off: 0.6 * p_on,
                    clear_ticks,
                    min_duration_s: 0.0,
                    ..base.clone()
                });
            }
        }
    }
    for cusum_slack in [0.02, 0.05, 0.1, 0.2] {
        for cusum_threshold in [0.25, 0.5, 1.0, 2.0, 4.0] {
            out.push(AlarmSettings {
                rule: AlarmKind::Cusum,
                cusum_slack,
                cusum_threshold,
                clear_ticks: 1,
                min_duration_s: 0.0,
                ..base.clone()
            });
        }
    }
    out
}

/// Each vital's mean P over the ticks of `runs` outside every fault window and its grace: the
/// CUSUM's nominal level.
fn nominal_reference(runs: &[AlarmRun<'_>], grace_s: f64) -> indexmap::IndexMap<String, f64> {
    let mut out = indexmap::IndexMap::new();
    for (i, v) in registry().iter().enumerate() {
        let (mut sum, mut n) = (0.0, 0usize);
        for run in runs {
            let a = run.analysis;
            for (k, p) in a.vital(i).p.iter().enumerate() {
                let t = a.ticks().time_s(k);
                let faulty = run.windows.iter().any(|(s, e)| t >= *s && t <= e + grace_s);
                if let (Some(p), false) = (p, faulty) {
                    sum += p;
                    n += 1;
                }
            }
        }
        if n > 0 {
            // Rounded to 4 decimals (up: a reference a hair high only slows the sum), so the
            // profile reads cleanly.
            out.insert(v.id().to_owned(), ((sum / n as f64) * 1e4).ceil() / 1e4);
        }
    }
    out
}

/// `alarm` with the CUSUM references measured on `runs` (other rules keep theirs).
fn with_reference(mut alarm: AlarmSettings, reference: &indexmap::IndexMap<String, f64>) -> AlarmSettings {
    if alarm.rule == AlarmKind::Cusum {
        alarm.reference = reference.clone();
    }
    alarm
}

/// Each run's detection under `profile` with `alarm` (each analysis a working copy).
fn score(
    runs: &mut [Analysis],
    windows: &[&[(f64, f64)]],
    profile: &Profile,
    alarm: &AlarmSettings,
    grace_s: f64,
) -> Vec<RunDetection> {
    let mut p = profile.clone();
    p.health.alarm = alarm.clone();
    runs.iter_mut()
        .zip(windows)
        .map(|(a, w)| {
            a.update(&p);
            let starts: Vec<f64> = a.adverse_events().iter().map(|e| e.start_s).collect();
            detect(&starts, w, a.summary().duration_s, grace_s)
        })
        .collect()
}

/// The order of preference of the module doc, as a sort key (smaller is better).
fn rank(d: &Detection) -> (bool, f64, f64, f64) {
    let fa = d.false_alarms_per_hour.unwrap_or(0.0);
    let over = fa > MAX_FALSE_ALARMS_PER_HOUR;
    (over, if over { fa } else { 0.0 }, -d.rate.unwrap_or(0.0), d.delay_median_s.unwrap_or(f64::INFINITY))
}

/// The best candidate on `members` (indices into the runs), and the best of each rule, each
/// with its references measured there: one settings that holds every rule's own best constants,
/// its `rule` and latch the overall best's.
fn choose(
    work: &[Analysis],
    runs: &[AlarmRun<'_>],
    members: &[usize],
    profile: &Profile,
    grid: &[AlarmSettings],
    grace_s: f64,
) -> AlarmSettings {
    let chosen: Vec<AlarmRun<'_>> = members.iter().map(|&i| runs[i]).collect();
    let reference = nominal_reference(&chosen, grace_s);
    let windows: Vec<&[(f64, f64)]> = members.iter().map(|&i| runs[i].windows).collect();
    let mut sub: Vec<Analysis> = members.iter().map(|&i| work[i].clone()).collect();
    type Best = Option<((bool, f64, f64, f64), AlarmSettings)>;
    let mut best: Best = None;
    let mut per_rule: Vec<(AlarmKind, Best)> = AlarmKind::ALL.iter().map(|r| (*r, None)).collect();
    for candidate in grid {
        let candidate = with_reference(candidate.clone(), &reference);
        let d = Detection::total(&score(&mut sub, &windows, profile, &candidate, grace_s));
        let r = rank(&d);
        let better = |b: &Best| b.as_ref().is_none_or(|(b, _)| r.partial_cmp(b).is_some_and(|o| o.is_lt()));
        if let Some((_, slot)) = per_rule.iter_mut().find(|(rule, _)| *rule == candidate.rule)
            && better(slot)
        {
            *slot = Some((r, candidate.clone()));
        }
        if better(&best) {
            best = Some((r, candidate));
        }
    }
    let mut out = best.map_or_else(|| profile.health.alarm.clone(), |(_, a)| a);
    for (rule, slot) in per_rule {
        let Some((_, a)) = slot else { continue };
        match rule {
            AlarmKind::Persistence => (out.p_on, out.ticks, out.p_off) = (a.p_on, a.ticks, a.p_off),
            AlarmKind::Cusum => {
                (out.cusum_slack, out.cusum_threshold) = (a.cusum_slack, a.cusum_threshold);
                out.reference = a.reference;
            }
            AlarmKind::Paper | AlarmKind::Suffering => {}
        }
    }
    out
}

/// Chooses the alarm for `profile` on `runs` (see the module doc), cross-validated over
/// `folds` folds (at least 2, at most the number of runs).
pub fn fit_alarm(runs: &[AlarmRun<'_>], profile: &Profile, grace_s: f64, folds: usize) -> AlarmFit {
    let grid = candidates(&profile.health.alarm);
    let mut work: Vec<Analysis> = runs.iter().map(|r| r.analysis.clone()).collect();
    let all: Vec<usize> = (0..runs.len()).collect();
    let alarm = choose(&work, runs, &all, profile, &grid, grace_s);
    let windows: Vec<&[(f64, f64)]> = runs.iter().map(|r| r.windows).collect();
    let in_sample = Detection::total(&score(&mut work, &windows, profile, &alarm, grace_s));
    let folds = folds.clamp(2, runs.len().max(2));
    let mut held = Vec::new();
    for fold in 0..folds {
        let train: Vec<usize> = all.iter().copied().filter(|i| i % folds != fold).collect();
        let test: Vec<usize> = all.iter().copied().filter(|i| i % folds == fold).collect();
        if train.is_empty() || test.is_empty() {
            continue;
        }
        let chosen = choose(&work, runs, &train, profile, &grid, grace_s);
        let mut sub: Vec<Analysis> = test.iter().map(|&i| work[i].clone()).collect();
        let w: Vec<&[(f64, f64)]> = test.iter().map(|&i| runs[i].windows).collect();
        held.extend(score(&mut sub, &w, profile, &chosen, grace_s));
    }
    AlarmFit { alarm, in_sample, held_out: Detection::total(&held), folds, candidates: grid.len() }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_order_prefers_few_false_alarms_then_detection_then_delay() {
        let d = |fa: f64, rate: f64, delay: f64| Detection {
            windows: 10,
            detected: (rate * 10.0) as usize,
            rate: Some(rate),
            false_alarms: 0,
            hours: 1.0,
            false_alarms_per_hour: Some(fa),
            delay_median_s: Some(delay),
            delay_p90_s: None,
        };
        // Within the false-alarm budget, detection wins over delay …
        assert!(rank(&d(0.5, 1.0, 9.0)) < rank(&d(0.0, 0.9, 1.0)));
        // … and delay breaks a tie in detection.
        assert!(rank(&d(0.5, 1.0, 3.0)) < rank(&d(0.0, 1.0, 4.0)));
        // Over the budget, any candidate within it wins, and the fewer false alarms the better.
        assert!(rank(&d(1.0, 0.1, 20.0)) < rank(&d(1.5, 1.0, 1.0)));
        assert!(rank(&d(2.0, 0.1, 1.0)) < rank(&d(3.0, 1.0, 1.0)));
    }

    #[test]
    fn the_grid_holds_every_rule_and_clears_below_where_it_rises() {
        let grid = candidates(&AlarmSettings::default());
        for rule in AlarmKind::ALL {
            assert!(grid.iter().any(|c| c.rule == rule), "{rule:?}");
        }
        assert!(grid.iter().all(|c| c.p_off <= c.p_on));
    }
}
