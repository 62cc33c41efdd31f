//! The alarm a robot acts on: a rule that raises it (`health.alarm.rule`) and a latch that
//! holds it, tick by tick, so that a behaviour tree or the control switcher of the paper's §VI
//! ("a simple threshold-based control switcher could be used to initiate recovery behaviours")
//! sees one clean on/off signal. The paper's health is not changed by any of this: the rules
//! read the health, the window mean of P(suffering) and each vital's P as the analysis has
//! them.
//!
//! The rules (docs/vitals.md, "The alarm", gives each with its evidence):
//!
//! - `paper`: H(k) < `health.alarm_below` (§VI's −1.4).
//! - `suffering`: the paper's, or the mean P(suffering) of the health window above
//!   `health.alarm_p_above`: the case the entropy cannot see (H reads P = 1 as healthy).
//! - `persistence`: one vital's P above `p_on` for `ticks` consecutive ticks; it may clear once
//!   every vital's P is at or below `p_off`. Clinical early-warning scores escalate on a single
//!   parameter's extreme value (NEWS2, Royal College of Physicians 2017, the score the paper
//!   cites as its inspiration), and a vital's P is the tool's single parameter.
//! - `cusum`: for each vital a one-sided CUSUM (Page, *Continuous inspection schemes*,
//!   Biometrika 1954) of its P above its nominal level: S_v(k) = max(0, S_v(k−1) + P_v(k) −
//!   ref_v − κ), raised when some S_v > h, cleared when every S_v ≤ h. `ref_v` is the vital's
//!   mean P on nominal runs (`fit --alarm` measures it); an unobserved tick resets S_v.
//!
//! The latch, for every rule: raised on the first tick the rule holds; cleared on the tick its
//! clear condition has held for `clear_ticks` consecutive ticks, once it has been raised for at
//! least `min_duration_s` (a minimum duration, so that a robot is not told "recover" and "carry
//! on" on alternate ticks). With `clear_ticks: 1` and no minimum duration the raised ticks are
//! exactly those where the rule holds: the adverse events of the `paper` and `suffering` rules
//! are then the maximal runs of ticks below the alarm level, as they have always been.
//!
//! [`AlarmState`] carries the rule's and the latch's state from one tick to the next, so that a
//! live analysis adds a tick in O(vitals) and gets the bits of the whole series at once.

use crate::health::AlarmRule;
use crate::settings::{AlarmKind, HealthSettings};

/// What the alarm reads at one tick.
#[derive(Debug, Clone, Copy)]
pub struct TickView<'a> {
    /// The health, where defined.
    pub health: Option<f64>,
    /// The mean P(suffering) of the health window, where defined.
    pub window_mean_p: Option<f64>,
    /// The P of each member vital (enabled and observed), in a fixed order.
    pub p: &'a [Option<f64>],
    /// Each member vital's CUSUM reference, in the same order.
    pub reference: &'a [f64],
}

/// The rule's and the latch's state after a tick.
#[derive(Debug, Clone, PartialEq)]
pub struct AlarmState {
    /// The tick the alarm was raised at, while it is raised.
    raised_at: Option<usize>,
    /// The rule that raised it (or held last): what the tick says.
    label: AlarmRule,
    /// Consecutive ticks the clear condition has held while raised.
    clear_run: usize,
    /// `persistence`: each vital's run of ticks above `p_on`.
    runs: Vec<usize>,
    /// `cusum`: each vital's sum.
    sums: Vec<f64>,
}

impl AlarmState {
    /// Before tick 0, for `members` vitals.
    pub fn new(members: usize) -> Self {
        Self {
            raised_at: None,
            label: AlarmRule::Health,
            clear_run: 0,
            runs: vec![0; members],
            sums: vec![0.0; members],
        }
    }

    /// Whether the alarm is raised after the last tick pushed.
    pub fn raised(&self) -> bool {
        self.raised_at.is_some()
    }

    /// The alarm at tick `k` (the ticks before it pushed in order): the rule that holds it
    /// while raised, `None` while clear. `dt_s` is the tick period.
    pub fn push(
        &mut self,
        settings: &HealthSettings,
        k: usize,
        dt_s: f64,
        tick: TickView<'_>,
    ) -> Option<AlarmRule> {
        let (holds, clear) = self.rule(settings, tick);
        match self.raised_at {
            None => {
                let label = holds?;
                self.raised_at = Some(k);
                self.label = label;
                self.clear_run = 0;
                Some(label)
            }
            Some(since) => {
                if let Some(label) = holds {
                    self.label = label;
                }
                self.clear_run = if clear { self.clear_run + 1 } else { 0 };
                let latch = &settings.alarm;
                let held_s = k.saturating_sub(since) as f64 * dt_s;
                if self.clear_run >= latch.clear_ticks.max(1) && held_s + 1e-9 >= latch.min_duration_s {
                    self.raised_at = None;
                    self.clear_run = 0;
                    None
                } else {
                    Some(self.label)
                }
            }
        }
    }

    /// The rule at one tick: the label it raises with where it holds, and whether its clear
    /// condition holds. Updates the rule's own state (runs, sums).
    fn rule(&mut self, settings: &HealthSettings, tick: TickView<'_>) -> (Option<AlarmRule>, bool) {
        let a = &settings.alarm;
        let below = tick.health.is_some_and(|h| h < settings.alarm_below);
        match a.rule {
            AlarmKind::Paper => {
                let holds = below.then_some(AlarmRule::Health);
                (holds, holds.is_none())
            }
            AlarmKind::Suffering => {
                let above = matches!((settings.alarm_p_above, tick.window_mean_p), (Some(limit), Some(p)) if p > limit);
                let holds =
                    if below { Some(AlarmRule::Health) } else { above.then_some(AlarmRule::Suffering) };
                (holds, holds.is_none())
            }
            AlarmKind::Persistence => {
                self.runs.resize(tick.p.len(), 0);
                let mut holds = false;
                for (run, p) in self.runs.iter_mut().zip(tick.p) {
                    *run = if p.is_some_and(|p| p > a.p_on) { *run + 1 } else { 0 };
                    holds |= *run >= a.ticks.max(1);
                }
                let clear = tick.p.iter().all(|p| p.is_none_or(|p| p <= a.p_off));
                (holds.then_some(AlarmRule::Persistence), clear)
            }
            AlarmKind::Cusum => {
                self.sums.resize(tick.p.len(), 0.0);
                let mut holds = false;
                for (i, (sum, p)) in self.sums.iter_mut().zip(tick.p).enumerate() {
                    let reference = tick.reference.get(i).copied().unwrap_or(0.0);
                    *sum = match p {
                        Some(p) => (*sum + p - reference - a.cusum_slack).max(0.0),
                        None => 0.0,
                    };
                    holds |= *sum > a.cusum_threshold;
                }
                (holds.then_some(AlarmRule::Cusum), !holds)
            }
        }
    }
}

/// The alarm over a whole series, from a fresh state: one value per tick of `health`
/// (`window_mean_p` and each of `members`' P series at least as long), and the state after
/// the last tick, for the ticks a live analysis appends.
pub fn series(
    settings: &HealthSettings,
    dt_s: f64,
    health: &[Option<f64>],
    window_mean_p: &[Option<f64>],
    members: &[(&str, &[Option<f64>])],
) -> (Vec<Option<AlarmRule>>, AlarmState) {
    let mut state = AlarmState::new(members.len());
    let alarms = extend(&mut state, settings, dt_s, 0, health, window_mean_p, members);
    (alarms, state)
}

/// The alarm at ticks `from..health.len()`, `state` being that after tick `from − 1`.
pub fn extend(
    state: &mut AlarmState,
    settings: &HealthSettings,
    dt_s: f64,
    from: usize,
    health: &[Option<f64>],
    window_mean_p: &[Option<f64>],
    members: &[(&str, &[Option<f64>])],
) -> Vec<Option<AlarmRule>> {
    let reference: Vec<f64> =
        members.iter().map(|(id, _)| settings.alarm.reference.get(*id).copied().unwrap_or(0.0)).collect();
    let mut p = vec![None; members.len()];
    (from..health.len())
        .map(|k| {
            for (slot, (_, series)) in p.iter_mut().zip(members) {
                *slot = series.get(k).copied().flatten();
            }
            let tick = TickView {
                health: health[k],
                window_mean_p: window_mean_p.get(k).copied().flatten(),
                p: &p,
                reference: &reference,
            };
            state.push(settings, k, dt_s, tick)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::settings::AlarmSettings;

    fn settings(alarm: AlarmSettings) -> HealthSettings {
        HealthSettings { alarm, ..Default::default() }
    }

    #[test]
    fn unlatched_paper_and_suffering_rules_raise_exactly_where_they_hold() {
        let h = [None, Some(-1.0), Some(-1.5), Some(-1.6), Some(-1.2), Some(-0.1), Some(-0.1)];
        let m = [None, Some(0.1), Some(0.2), Some(0.2), Some(0.3), Some(0.9), Some(0.2)];
        let paper = settings(AlarmSettings { rule: AlarmKind::Paper, ..Default::default() });
        let (a, _) = series(&paper, 1.0, &h, &m, &[]);
        let r = Some(AlarmRule::Health);
        assert_eq!(a, [None, None, r, r, None, None, None]);
        let suffering = settings(AlarmSettings::default());
        let (a, _) = series(&suffering, 1.0, &h, &m, &[]);
        assert_eq!(a, [None, None, r, r, None, Some(AlarmRule::Suffering), None]);
    }

    #[test]
    fn persistence_needs_one_vital_above_for_k_ticks_and_clears_below_p_off() {
        let on = AlarmSettings {
            rule: AlarmKind::Persistence,
            p_on: 0.5,
            ticks: 3,
            p_off: 0.3,
            ..Default::default()
        };
        let s = settings(on);
        // Vital a goes 0.6 for two ticks only, b for three; then b falls to 0.4 (not yet clear),
        // then 0.2 (clear).
        let a = [Some(0.6), Some(0.6), Some(0.1), Some(0.1), Some(0.1), Some(0.1), Some(0.1)];
        let b = [Some(0.1), Some(0.6), Some(0.6), Some(0.6), Some(0.4), Some(0.2), Some(0.2)];
        let h = [Some(-0.5); 7];
        let (alarms, _) = series(&s, 1.0, &h, &h, &[("a", &a), ("b", &b)]);
        let p = Some(AlarmRule::Persistence);
        assert_eq!(alarms, [None, None, None, p, p, None, None]);
        // Two vitals above on alternate ticks never make a run of three.
        let x = [Some(0.9), Some(0.1), Some(0.9), Some(0.1), Some(0.9), Some(0.1), Some(0.9)];
        let y = [Some(0.1), Some(0.9), Some(0.1), Some(0.9), Some(0.1), Some(0.9), Some(0.1)];
        assert!(series(&s, 1.0, &h, &h, &[("x", &x), ("y", &y)]).0.iter().all(Option::is_none));
    }

    #[test]
    fn cusum_sums_the_excess_over_reference_and_slack() {
        let mut alarm = AlarmSettings {
            rule: AlarmKind::Cusum,
            cusum_slack: 0.1,
            cusum_threshold: 0.5,
            ..Default::default()
        };
        alarm.reference.insert("v".into(), 0.1);
        let s = settings(alarm);
        // Excess per tick 0.4 − 0.1 − 0.1 = 0.2: S = 0.2, 0.4, 0.6 (raised at tick 2), then
        // P = 0 takes 0.2 a tick off: 0.4 (cleared).
        let v = [Some(0.4), Some(0.4), Some(0.4), Some(0.0), Some(0.4)];
        let h = [Some(-0.5); 5];
        let (alarms, state) = series(&s, 1.0, &h, &h, &[("v", &v)]);
        let c = Some(AlarmRule::Cusum);
        assert_eq!(alarms, [None, None, c, None, c]);
        assert!((state.sums[0] - 0.6).abs() < 1e-12);
    }

    #[test]
    fn the_latch_holds_for_its_minimum_and_its_clear_ticks_and_extends_to_the_same_bits() {
        let latch = AlarmSettings {
            rule: AlarmKind::Paper,
            clear_ticks: 2,
            min_duration_s: 3.0,
            ..Default::default()
        };
        let s = settings(latch);
        let h: Vec<Option<f64>> =
            [-1.5, -0.5, -0.5, -0.5, -0.5, -1.5, -1.5, -0.5, -1.5, -0.5, -0.5, -0.5].map(Some).to_vec();
        let (whole, _) = series(&s, 1.0, &h, &h, &[]);
        let r = Some(AlarmRule::Health);
        // Raised at 0; clear from 1, twice by 2, but held until 3 s have passed: cleared at 3.
        // Raised at 5; a clear tick at 7 alone does not clear; clear at 9 and 10: cleared at 10.
        assert_eq!(whole, [r, r, r, None, None, r, r, r, r, r, None, None]);
        // Tick by tick, as a live analysis adds them.
        let mut state = AlarmState::new(0);
        let mut grown = Vec::new();
        for k in 0..h.len() {
            grown.extend(extend(&mut state, &s, 1.0, k, &h[..=k], &h[..=k], &[]));
        }
        assert_eq!(grown, whole);
    }
}
