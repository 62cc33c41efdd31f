//! Robot health (§IV): the vitals' P(suffering) combined per tick, then an entropy over a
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
    /// Σ w_v·P_v / Σ w_v: the paper's η with P(v) = w_v = 1 (§IV).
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
    EntropyTerm::new(log_base).of(p)
}

/// [`entropy_term`] in base b with ln b taken once, for a series of P: `f64::log(p, b)` is
/// ln p / ln b, and taking ln b once per series, not once per term, halves the logarithms and
/// leaves every term's bits as they were (a test holds it to `p * p.log(b)`).
#[derive(Debug, Clone, Copy)]
pub struct EntropyTerm {
    ln_base: f64,
}

impl EntropyTerm {
    /// The term in base `log_base`.
    pub fn new(log_base: f64) -> Self {
        Self { ln_base: log_base.ln() }
    }

    /// P·log_b P, with 0·log 0 = 0.
    pub fn of(self, p: f64) -> f64 {
        if p <= 0.0 { 0.0 } else { p * (p.ln() / self.ln_base) }
    }

    /// Each tick's term, `None` where P is: what [`WindowSum::push`] sums for the health, each
    /// term computed once rather than on entering and again on leaving the window.
    pub fn series(self, p: &[Option<f64>]) -> Vec<Option<f64>> {
        p.iter().map(|p| p.map(|p| self.of(p))).collect()
    }
}

/// H(k) over the last `window` ticks, defined once each of them has a P(suffering).
pub fn health(p_suffering: &[Option<f64>], window: usize, log_base: f64) -> Vec<Option<f64>> {
    window_sums(&EntropyTerm::new(log_base).series(p_suffering), window, |t| t)
}

/// Σ term(p) over the last `window` ticks, defined once each of them has a value: the health's
/// sum and the window mean's. A running sum, re-derived from its terms once every `window`
/// ticks so that rounding cannot accumulate over a long recording (O(n) in all).
fn window_sums(values: &[Option<f64>], window: usize, term: impl Fn(f64) -> f64) -> Vec<Option<f64>> {
    let mut sums = WindowSum::new(window);
    (0..values.len()).map(|k| sums.push(values, k, &term)).collect()
}

/// The state of a windowed sum ([`health`], [`window_mean`]) between two ticks, so that a
/// series that grows tick by tick (a live analysis) is summed in O(1) a tick and to the same
/// bits as the whole series at once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindowSum {
    window: usize,
    sum: f64,
    missing: usize,
}

impl WindowSum {
    /// Before tick 0, for a window of `window` ticks (at least 1).
    pub fn new(window: usize) -> Self {
        Self { window: window.max(1), sum: 0.0, missing: 0 }
    }

    /// The sum at tick `k` of `values`, the ticks before it having been pushed in order.
    /// `values` holds at least `k + 1` values; past its end the result is `None`.
    pub fn push(&mut self, values: &[Option<f64>], k: usize, term: impl Fn(f64) -> f64) -> Option<f64> {
        let window = self.window;
        match values.get(k)? {
            Some(p) => self.sum += term(*p),
            None => self.missing += 1,
        }
        if k >= window {
            match values[k - window] {
                Some(p) => self.sum -= term(p),
                None => self.missing -= 1,
            }
        }
        if k + 1 < window || self.missing > 0 {
            return None;
        }
        if k.is_multiple_of(window) {
            self.sum = values[k + 1 - window..=k].iter().flatten().map(|p| term(*p)).sum();
        }
        Some(self.sum)
    }
}

/// The health's warm-up: whether tick `k` ends it. It ends at the first tick at which every
/// member vital that is *heard* (all its inputs have a value by then) has a P, and one does:
/// before it, a tick combines fewer vitals than the ones that follow it (goal progress waits
/// for two ticks of its goal) and reads on another scale, so a health window that holds such
/// a tick would be biased. A vital whose sensor starts late does not hold the health back; it
/// joins P(suffering) when it comes, as the paper's V^t, the vitals at time t (§IV eq. (5)).
/// `members` are the member vitals' P series with whether each is heard at `k`.
pub fn ends_warm_up(members: &[(&[Option<f64>], bool)], k: usize) -> bool {
    let has_p = |p: &[Option<f64>]| p.get(k).is_some_and(Option::is_some);
    members.iter().any(|(p, _)| has_p(p)) && members.iter().all(|(p, heard)| !heard || has_p(p))
}

/// P(suffering) from the end of the warm-up (`warm_start`) on, `None` before: what the health
/// is taken over.
pub fn after_warm_up(p_suffering: &[Option<f64>], warm_start: Option<usize>) -> Vec<Option<f64>> {
    (0..p_suffering.len()).map(|k| after_warm_up_at(p_suffering, warm_start, k)).collect()
}

/// [`after_warm_up`] at tick `k` alone.
pub fn after_warm_up_at(p_suffering: &[Option<f64>], warm_start: Option<usize>, k: usize) -> Option<f64> {
    p_suffering.get(k).copied().flatten().filter(|_| warm_start.is_some_and(|w| k >= w))
}

/// The mean of `p` over the `window` ticks ending at each tick, defined where all of them are.
pub fn window_mean(p: &[Option<f64>], window: usize) -> Vec<Option<f64>> {
    let n = window.max(1) as f64;
    window_sums(p, window, |v| v).into_iter().map(|s| s.map(|s| s / n)).collect()
}

/// Which alarm rule holds at a tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum AlarmRule {
    /// The paper's rule (§VI): the health is below `health.alarm_below`.
    Health,
    /// The window's mean P(suffering) is above `health.alarm_p_above`: the case the entropy
    /// cannot see, since Σ P·log P reads P = 1 as healthy as P = 0.
    Suffering,
    /// One vital's P above a level for consecutive ticks ([`crate::alarm`]).
    Persistence,
    /// A vital's CUSUM over its nominal P above its threshold ([`crate::alarm`]).
    Cusum,
}

impl AlarmRule {
    /// Its name in the CSV and the summary.
    pub fn name(self) -> &'static str {
        match self {
            Self::Health => "health",
            Self::Suffering => "suffering",
            Self::Persistence => "persistence",
            Self::Cusum => "cusum",
        }
    }
}

/// A maximal run of ticks on which the alarm is raised ([`crate::alarm`]).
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
    /// Lowest health in the run where defined; +∞ when the health is undefined on every tick
    /// of it (an alarm of a vital during the health's warm-up, §IV's window not yet full).
    pub lowest_health: f64,
    /// The rules that held on some tick of the run, the paper's first.
    pub rules: Vec<AlarmRule>,
    /// The vital with the largest share of Σ w·P over the ticks whose health windows make up
    /// the event (from W − 1 ticks before its start to its end).
    pub dominant_vital: Option<String>,
}

impl AdverseEvent {
    /// The rules that fired, as the summary and the viewer name them (`health`, `suffering`,
    /// `health+suffering`).
    pub fn rules_text(&self) -> String {
        self.rules.iter().map(|r| r.name()).collect::<Vec<_>>().join("+")
    }

    /// The lowest health to `decimals` places, or `–` when the health is undefined throughout.
    pub fn lowest_health_text(&self, decimals: usize) -> String {
        if self.lowest_health.is_finite() {
            format!("{:.*}", decimals, self.lowest_health)
        } else {
            "–".to_owned()
        }
    }
}

/// One vital as the adverse events see it: id, weight w_v and its P series.
pub type Member<'a> = (&'a str, f64, &'a [Option<f64>]);

/// The adverse events: the maximal runs of ticks with an alarm, each with the rules that fired
/// and its dominant vital among `vitals` over the health windows of its ticks (`window` W).
pub fn adverse_events(
    alarms: &[Option<AlarmRule>],
    health: &[Option<f64>],
    dt_s: f64,
    window: usize,
    vitals: &[Member<'_>],
) -> Vec<AdverseEvent> {
    let mut events = Vec::new();
    let mut k = 0;
    while k < alarms.len() {
        if alarms[k].is_none() {
            k += 1;
            continue;
        }
        let start = k;
        let (mut lowest, mut rules) = (f64::INFINITY, Vec::new());
        while let Some(Some(rule)) = alarms.get(k) {
            lowest = lowest.min(health.get(k).copied().flatten().unwrap_or(f64::INFINITY));
            if !rules.contains(rule) {
                rules.push(*rule);
            }
            k += 1;
        }
        rules.sort();
        let end = k - 1;
        let from = start.saturating_sub(window.max(1) - 1);
        let dominant = vitals
            .iter()
            .filter_map(|(id, w, p)| {
                let share: f64 = p.get(from..=end)?.iter().flatten().map(|p| w * p).sum();
                (share > 0.0).then_some((*id, share))
            })
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(id, _)| id.to_owned());
        events.push(AdverseEvent {
            start_tick: start,
            end_tick: end,
            start_s: start as f64 * dt_s,
            end_s: end as f64 * dt_s,
            lowest_health: lowest,
            rules,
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
    fn the_entropy_term_with_ln_b_taken_once_is_p_log_b_p_to_the_bit() {
        let mut rng = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            (rng >> 11) as f64 / (1u64 << 53) as f64
        };
        for base in [std::f64::consts::E, 2.0, 10.0, 1.5, 0.5, 100.0] {
            for _ in 0..10_000 {
                let p = next();
                assert_eq!(entropy_term(p, base).to_bits(), (p * p.log(base)).to_bits(), "p {p} base {base}");
            }
            for p in [1e-300, 5e-324, 1.0 - f64::EPSILON, 1.0, 0.5] {
                assert_eq!(entropy_term(p, base).to_bits(), (p * p.log(base)).to_bits(), "p {p} base {base}");
            }
        }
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

    /// The `suffering` rule, unlatched (the default latch), at these levels.
    fn alarms(
        h: &[Option<f64>],
        mean: &[Option<f64>],
        below: f64,
        above: Option<f64>,
    ) -> Vec<Option<AlarmRule>> {
        let s = crate::settings::HealthSettings {
            alarm_below: below,
            alarm_p_above: above,
            ..Default::default()
        };
        crate::alarm::series(&s, 1.0, h, mean, &[]).0
    }

    #[test]
    fn adverse_events_are_maximal_runs_below_the_alarm_with_their_dominant_vital() {
        let h = [Some(-1.0), Some(-1.5), Some(-1.6), Some(-1.0), None, Some(-1.45)];
        let a = [Some(0.9); 6];
        let b = [Some(0.1), Some(0.1), Some(0.1), Some(0.1), Some(0.1), Some(0.95)];
        let alarm = alarms(&h, &[None; 6], -1.4, None);
        let events = adverse_events(&alarm, &h, 1.0, 1, &[("a", 1.0, &a), ("b", 1.0, &b)]);
        assert_eq!(events.len(), 2);
        assert_eq!((events[0].start_tick, events[0].end_tick, events[0].lowest_health), (1, 2, -1.6));
        assert_eq!(events[0].dominant_vital.as_deref(), Some("a"));
        assert_eq!(events[1].dominant_vital.as_deref(), Some("b"));
        assert_eq!(events[0].rules, [AlarmRule::Health]);
    }

    #[test]
    fn the_dominant_vital_is_weighed_over_the_health_windows_of_the_event() {
        // A rose over the ticks before the alarm, whose P made up its health windows; B rose only
        // on the event's own tick. Over the event alone B dominates; over its windows (W = 4:
        // ticks 2 to 5) A does, Σ A = 0.9·3 + 0.2 = 2.9 against Σ B = 0.1·3 + 0.8 = 1.1.
        let h = [Some(-1.0), Some(-1.0), Some(-1.0), Some(-1.0), Some(-1.0), Some(-1.5)];
        let a = [Some(0.1), Some(0.1), Some(0.9), Some(0.9), Some(0.9), Some(0.2)];
        let b = [Some(0.1), Some(0.1), Some(0.1), Some(0.1), Some(0.1), Some(0.8)];
        let alarm = alarms(&h, &[None; 6], -1.4, None);
        let one = adverse_events(&alarm, &h, 1.0, 1, &[("a", 1.0, &a), ("b", 1.0, &b)]);
        assert_eq!(one[0].dominant_vital.as_deref(), Some("b"));
        let four = adverse_events(&alarm, &h, 1.0, 4, &[("a", 1.0, &a), ("b", 1.0, &b)]);
        assert_eq!(four[0].dominant_vital.as_deref(), Some("a"));
        // The weights count: B at weight 3 outweighs A (3.3 against 2.9).
        let heavy = adverse_events(&alarm, &h, 1.0, 4, &[("a", 1.0, &a), ("b", 3.0, &b)]);
        assert_eq!(heavy[0].dominant_vital.as_deref(), Some("b"));
    }

    #[test]
    fn saturated_suffering_reads_healthy_but_raises_the_suffering_alarm() {
        // P = 0.98 on every tick of a 10-tick window: H = 10·0.98·log10(0.98) ≈ −0.086, far above
        // −1.4, yet the robot is certainly suffering; the window's mean P (0.98) is above 0.5.
        let p = vec![Some(0.98); 12];
        let h = health(&p, 10, 10.0);
        let h9 = h[9].unwrap();
        assert!((h9 - 10.0 * 0.98 * 0.98f64.log10()).abs() < 1e-12 && h9 > -0.1);
        let mean = window_mean(&p, 10);
        assert_eq!(mean[8], None);
        assert!((mean[9].unwrap() - 0.98).abs() < 1e-12);
        let alarm = alarms(&h, &mean, -1.4, Some(0.5));
        assert_eq!(alarm[9], Some(AlarmRule::Suffering));
        assert!(alarm[..9].iter().all(Option::is_none));
        let events = adverse_events(&alarm, &h, 1.0, 10, &[("v", 1.0, &p)]);
        assert_eq!((events.len(), events[0].start_tick, events[0].end_tick), (1, 9, 11));
        assert_eq!(events[0].rules, [AlarmRule::Suffering]);
        // Turned off, only the paper's rule is left, and it does not fire.
        assert!(alarms(&h, &mean, -1.4, None).iter().all(Option::is_none));
    }

    #[test]
    fn window_mean_matches_the_direct_mean_and_waits_for_a_full_window() {
        let p: Vec<Option<f64>> =
            (0..40).map(|k| if k == 17 { None } else { Some(((k * 7) % 11) as f64 / 11.0) }).collect();
        let m = window_mean(&p, 5);
        for k in 0..40 {
            let direct = (k + 1 >= 5)
                .then(|| p[k + 1 - 5..=k].iter().copied().collect::<Option<Vec<f64>>>())
                .flatten()
                .map(|v| v.iter().sum::<f64>() / 5.0);
            match (m[k], direct) {
                (Some(a), Some(b)) => assert!((a - b).abs() < 1e-12, "tick {k}"),
                (a, b) => assert_eq!(a, b, "tick {k}"),
            }
        }
    }

    #[test]
    fn the_warm_up_ends_once_every_heard_member_has_a_p_and_a_late_sensor_does_not_hold_it() {
        let a = [Some(0.1), Some(0.1), Some(0.1), Some(0.1)];
        let b = [None, None, Some(0.7), Some(0.1)];
        let late = [None, None, None, Some(0.3)];
        // b is heard from tick 0 but has no P before tick 2: the warm-up ends at 2.
        let ends = |k| ends_warm_up(&[(&a, true), (&b, true), (&late, k >= 3)], k);
        assert_eq!((0..4).map(ends).collect::<Vec<_>>(), [false, false, true, true]);
        // A member heard with no P keeps it going; no member at all never ends it.
        assert!(!ends_warm_up(&[(&a, true), (&late, true)], 2));
        assert!(!ends_warm_up(&[], 0));
        let p = [Some(0.2), Some(0.3), Some(0.4), None];
        assert_eq!(after_warm_up(&p, Some(1)), vec![None, Some(0.3), Some(0.4), None]);
        assert_eq!(after_warm_up(&p, None), vec![None; 4]);
    }
}
