//! Robot health (§III-C): the vitals' P(suffering) combined per tick, then an entropy over a
//! window of ticks, and the adverse events where it falls below the alarm level.
//!
//! H(k) = Σ_{i = k−W+1..k} P(i)·log_b P(i), with 0·log 0 = 0. H is ≤ 0 and is lowest when P
//! hovers around 1/e; it is *not* monotonic in P: P = 0 and P = 1 both give 0, so a robot that
//! is certainly suffering over the whole window looks as healthy as one that certainly is not.
//! `docs/vitals.md` says more; the tool keeps the paper's definition and shows P(suffering)
//! beside H so that the case is visible.

use serde::{Deserialize, Serialize};

/// How the vitals' P(suffering) combine into one, before the entropy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Combine {
    /// Σ w_v·P_v / Σ w_v: the paper's η with P(v) = w_v = 1 (§III-C).
    #[default]
    Mean,
    /// The largest P_v: one vital can sound the alarm alone.
    Max,
    /// 1 − Π (1 − P_v): independent causes of suffering.
    NoisyOr,
}

impl Combine {
    /// Every mode, the paper's first.
    pub const ALL: [Combine; 3] = [Self::Mean, Self::Max, Self::NoisyOr];

    /// The profile's spelling (`mean`, `max`, `noisy_or`).
    pub fn key(self) -> &'static str {
        match self {
            Self::Mean => "mean",
            Self::Max => "max",
            Self::NoisyOr => "noisy_or",
        }
    }
}

/// P(suffering) of one tick from the vitals observed at it: (weight, P) pairs.
pub fn combine(mode: Combine, observed: impl Iterator<Item = (f64, f64)>) -> Option<f64> {
    let mut any = false;
    let (mut weighted, mut weights, mut max, mut none_suffer) = (0.0, 0.0, 0.0f64, 1.0);
    for (w, p) in observed {
        any = true;
        weighted += w * p;
        weights += w;
        max = max.max(p);
        none_suffer *= 1.0 - p;
    }
    if !any {
        return None;
    }
    match mode {
        Combine::Mean if weights > 0.0 => Some(weighted / weights),
        Combine::Mean => None,
        Combine::Max => Some(max),
        Combine::NoisyOr => Some(1.0 - none_suffer),
    }
}

/// P·log_b P, with 0·log 0 = 0.
pub fn entropy_term(p: f64, log_base: f64) -> f64 {
    if p <= 0.0 { 0.0 } else { p * p.log(log_base) }
}

/// H(k) over the last `window` ticks, defined once each of them has a P(suffering).
pub fn health(p_suffering: &[Option<f64>], window: usize, log_base: f64) -> Vec<Option<f64>> {
    let window = window.max(1);
    let mut out = Vec::with_capacity(p_suffering.len());
    let (mut sum, mut missing) = (0.0, 0usize);
    // A running sum, re-derived from its terms once every `window` ticks so that rounding
    // cannot accumulate over a long recording (O(n) in all).
    for k in 0..p_suffering.len() {
        match p_suffering[k] {
            Some(p) => sum += entropy_term(p, log_base),
            None => missing += 1,
        }
        if k >= window {
            match p_suffering[k - window] {
                Some(p) => sum -= entropy_term(p, log_base),
                None => missing -= 1,
            }
        }
        if k + 1 < window || missing > 0 {
            out.push(None);
            continue;
        }
        if k % window == 0 {
            sum = p_suffering[k + 1 - window..=k].iter().flatten().map(|p| entropy_term(*p, log_base)).sum();
        }
        out.push(Some(sum));
    }
    out
}

/// A maximal run of ticks with health below the alarm level.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AdverseEvent {
    /// First tick of the run.
    pub start_tick: usize,
    /// Last tick of the run (inclusive).
    pub end_tick: usize,
    /// Start, seconds since t_s.
    pub start_s: f64,
    /// End, seconds since t_s.
    pub end_s: f64,
    /// Lowest health in the run.
    pub lowest_health: f64,
    /// The vital with the highest mean P(suffering) over the run.
    pub dominant_vital: Option<String>,
}

/// The adverse events of `health` below `alarm_below`, each with its dominant vital among
/// `vitals` (id, P series).
pub fn adverse_events(
    health: &[Option<f64>],
    alarm_below: f64,
    dt_s: f64,
    vitals: &[(&str, &[Option<f64>])],
) -> Vec<AdverseEvent> {
    let mut events = Vec::new();
    let mut k = 0;
    while k < health.len() {
        if !health[k].is_some_and(|h| h < alarm_below) {
            k += 1;
            continue;
        }
        let start = k;
        let mut lowest = f64::INFINITY;
        while k < health.len() && health[k].is_some_and(|h| h < alarm_below) {
            lowest = lowest.min(health[k].unwrap_or(f64::INFINITY));
            k += 1;
        }
        let end = k - 1;
        let dominant = vitals
            .iter()
            .filter_map(|(id, p)| {
                let values: Vec<f64> = p.get(start..=end)?.iter().flatten().copied().collect();
                (!values.is_empty()).then(|| (*id, values.iter().sum::<f64>() / values.len() as f64))
            })
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(id, _)| id.to_owned());
        events.push(AdverseEvent {
            start_tick: start,
            end_tick: end,
            start_s: start as f64 * dt_s,
            end_s: end as f64 * dt_s,
            lowest_health: lowest,
            dominant_vital: dominant,
        });
    }
    events
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn combine_modes_follow_their_formulas() {
        let ps = [(1.0, 0.2), (3.0, 0.6)];
        assert!((combine(Combine::Mean, ps.into_iter()).unwrap() - (0.2 + 1.8) / 4.0).abs() < 1e-12);
        assert_eq!(combine(Combine::Max, ps.into_iter()), Some(0.6));
        assert!((combine(Combine::NoisyOr, ps.into_iter()).unwrap() - (1.0 - 0.8 * 0.4)).abs() < 1e-12);
        assert_eq!(combine(Combine::Mean, std::iter::empty()), None);
    }

    #[test]
    fn entropy_term_is_zero_at_both_ends_and_lowest_at_one_over_e() {
        assert_eq!(entropy_term(0.0, 10.0), 0.0);
        assert_eq!(entropy_term(1.0, 10.0), 0.0);
        let at = |p: f64| entropy_term(p, 10.0);
        let e = 1.0 / std::f64::consts::E;
        assert!(at(e) < at(e - 0.05) && at(e) < at(e + 0.05));
    }

    #[test]
    fn health_is_the_window_sum_and_undefined_until_the_window_is_full() {
        let p: Vec<Option<f64>> =
            (0..30).map(|k| if k == 15 { None } else { Some(0.05 + 0.03 * k as f64) }).collect();
        let h = health(&p, 10, 10.0);
        for k in 0..30 {
            let window = k + 1 >= 10 && p[k + 1 - 10..=k].iter().all(Option::is_some);
            if !window {
                assert_eq!(h[k], None, "tick {k}");
                continue;
            }
            let expected: f64 = p[k + 1 - 10..=k].iter().flatten().map(|p| p * p.log10()).sum();
            assert!((h[k].unwrap() - expected).abs() < 1e-12, "tick {k}");
        }
        assert!(h[9].is_some() && h[15].is_none() && h[24].is_none() && h[25].is_some());
    }

    #[test]
    fn adverse_events_are_maximal_runs_below_the_alarm_with_their_dominant_vital() {
        let h = [Some(-1.0), Some(-1.5), Some(-1.6), Some(-1.0), None, Some(-1.45)];
        let a = [Some(0.9); 6];
        let b = [Some(0.1), Some(0.1), Some(0.1), Some(0.1), Some(0.1), Some(0.95)];
        let events = adverse_events(&h, -1.4, 1.0, &[("a", &a), ("b", &b)]);
        assert_eq!(events.len(), 2);
        assert_eq!((events[0].start_tick, events[0].end_tick, events[0].lowest_health), (1, 2, -1.6));
        assert_eq!(events[0].dominant_vital.as_deref(), Some("a"));
        assert_eq!(events[1].dominant_vital.as_deref(), Some("b"));
    }
}
