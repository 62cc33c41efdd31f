//! Where an analysis ends: T_comp, the first tick at or after the last goal with the robot
//! within the goal tolerance, or the tick at which §V's abort rule (stuck for
//! `task.abort_after_s`) ends the trial; searched for as ticks are appended, so that a live
//! analysis looks at each tick once.

use serde::Serialize;

use crate::inputs::Ticks;
use crate::profile::Profile;

/// Where the analysis ends.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct End {
    /// Number of ticks analysed.
    pub ticks: usize,
    /// Whether the last goal was reached.
    pub reached: bool,
    /// T_comp, seconds from t_s to reaching the last goal, when it was reached.
    pub t_comp_s: Option<f64>,
    /// When the trial was aborted by `task.abort_after_s` (seconds from t_s), if it was.
    pub aborted_s: Option<f64>,
}

/// The search for T_comp as ticks are appended: the last goal's log time it is for, the next
/// tick to look at, and the tick found; and, with `task.abort_after_s`, the search for the
/// tick at which the trial is aborted.
#[derive(Debug, Clone, Default)]
pub(super) struct EndSearch {
    goal_ns: Option<u64>,
    cursor: usize,
    found: Option<usize>,
    abort_cursor: usize,
    aborted: Option<usize>,
}

/// What ends the task under a profile: the goal tolerance and the optional abort rule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct EndRule {
    tolerance_m: f64,
    abort_after_s: Option<f64>,
}

impl EndRule {
    pub(super) fn of(profile: &Profile) -> Self {
        Self { tolerance_m: profile.task.goal_tolerance, abort_after_s: profile.task.abort_after_s }
    }
}

impl EndSearch {
    /// Where the task ends, from where the search stopped: the first tick at or after the last
    /// goal message with the fused position within the tolerance of the goal (T_comp), looked
    /// for among the ticks not yet looked at, and again from the new goal's time when a goal
    /// came; unless the trial was aborted before it (§V: stuck for `abort_after_s`). With
    /// `open_end` the analysis goes on to the last tick.
    pub(super) fn scan(&mut self, ticks: &Ticks, rule: EndRule, open_end: bool) -> End {
        if ticks.last_goal_ns != self.goal_ns || self.cursor > ticks.len() {
            let from_ns = ticks.last_goal_ns.unwrap_or(0);
            self.goal_ns = ticks.last_goal_ns;
            self.found = None;
            // Tick times increase: bisect for the first at or after the goal.
            let (mut lo, mut hi) = (0, ticks.len());
            while lo < hi {
                let mid = lo + (hi - lo) / 2;
                if ticks.time_ns(mid) < from_ns { lo = mid + 1 } else { hi = mid }
            }
            self.cursor = lo;
        }
        if self.found.is_none() {
            self.found = (self.cursor..ticks.len()).find(|&k| {
                matches!((ticks.ekf[k], ticks.goal[k]), (Some(p), Some([gx, gy])) if p.distance_to(gx, gy) <= rule.tolerance_m)
            });
            self.cursor = ticks.len();
        }
        if let Some(after_s) = rule.abort_after_s
            && self.aborted.is_none()
        {
            let span = ((after_s / ticks.dt_s).ceil() as usize).max(1);
            self.aborted =
                (self.abort_cursor..ticks.len()).find(|&k| stuck(ticks, k, span, rule.tolerance_m));
            self.abort_cursor = ticks.len();
        }
        match (self.found, self.aborted) {
            (Some(k), aborted) if aborted.is_none_or(|a| k <= a) => End {
                ticks: if open_end { ticks.len() } else { k + 1 },
                reached: true,
                t_comp_s: Some(ticks.time_s(k)),
                aborted_s: None,
            },
            (_, Some(a)) => End {
                ticks: if open_end { ticks.len() } else { a + 1 },
                reached: false,
                t_comp_s: None,
                aborted_s: Some(ticks.time_s(a)),
            },
            _ => End { ticks: ticks.len(), reached: false, t_comp_s: None, aborted_s: None },
        }
    }
}

/// Whether the fused position has stayed within `tolerance_m` of where it was `span` ticks
/// before tick `k`, on every tick between: the robot stuck (§V's abort rule).
fn stuck(ticks: &Ticks, k: usize, span: usize, tolerance_m: f64) -> bool {
    let Some(first) = k.checked_sub(span) else { return false };
    let Some(origin) = ticks.ekf[first] else { return false };
    (first..=k).all(|i| ticks.ekf[i].is_some_and(|p| p.distance_to(origin.x, origin.y) <= tolerance_m))
}
