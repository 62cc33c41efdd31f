//! The numbers `analyze` prints and `batch` tabulates, from an [`Analysis`]: T_comp, the
//! health's average and lowest, the adverse events and each vital's mean P.

use serde::Serialize;

use super::{Analysis, Observability};
use crate::health::AdverseEvent;
use crate::vitals::registry;

/// The numbers `analyze` prints and `batch` tabulates.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Ticks analysed.
    pub ticks: usize,
    /// Ticks before the first defined health: the warm-up, until every heard vital has a P
    /// ([`crate::health::ends_warm_up`]) and the window is full of such ticks.
    pub warm_up_ticks: usize,
    /// Ticks after the warm-up whose health is undefined: a window holding a tick where no
    /// vital had a P (every input missing or silent at once).
    pub undefined_after_warm_up: usize,
    /// When `task.abort_after_s` ended the trial, seconds from t_s.
    pub aborted_s: Option<f64>,
    /// From t_s to the last tick analysed, seconds.
    pub duration_s: f64,
    /// Whether the last goal was reached within the tolerance.
    pub reached_goal: bool,
    /// T_comp, seconds, when the goal was reached.
    pub t_comp_s: Option<f64>,
    /// Mean of the health over the ticks where it is defined.
    pub average_health: Option<f64>,
    /// Lowest health.
    pub lowest_health: Option<f64>,
    /// The adverse events.
    pub adverse_events: Vec<AdverseEvent>,
    /// Total length of the adverse events, seconds.
    pub adverse_seconds: f64,
    /// Mean P(suffering) of each vital (registry order), where observed.
    pub mean_p: Vec<(String, Option<f64>)>,
    /// The vitals that could not be computed, and why.
    pub unobserved: Vec<(String, String)>,
}

impl Analysis {
    /// The summary numbers.
    pub fn summary(&self) -> Summary {
        let defined: Vec<f64> = self.health().iter().flatten().copied().collect();
        let average = (!defined.is_empty()).then(|| defined.iter().sum::<f64>() / defined.len() as f64);
        let lowest = defined.iter().copied().reduce(f64::min);
        let mean_p = registry()
            .iter()
            .enumerate()
            .map(|(i, v)| {
                let p: Vec<f64> = self.vital(i).p.iter().flatten().copied().collect();
                (v.id().to_owned(), (!p.is_empty()).then(|| p.iter().sum::<f64>() / p.len() as f64))
            })
            .collect();
        let warm_up_ticks = self.health().iter().position(Option::is_some).unwrap_or(self.len());
        let undefined_after_warm_up =
            self.health().iter().skip(warm_up_ticks).filter(|h| h.is_none()).count();
        Summary {
            ticks: self.len(),
            warm_up_ticks,
            undefined_after_warm_up,
            aborted_s: self.end.aborted_s,
            duration_s: self.len().saturating_sub(1) as f64 * self.ticks.dt_s,
            reached_goal: self.end.reached,
            t_comp_s: self.end.t_comp_s,
            average_health: average,
            lowest_health: lowest,
            adverse_events: self.events.clone(),
            adverse_seconds: self.events.iter().map(|e| e.end_s - e.start_s + self.ticks.dt_s).sum(),
            mean_p,
            unobserved: registry()
                .iter()
                .zip(&self.observability)
                .filter_map(|(v, o)| match o {
                    Observability::Unobserved(why) => Some((v.id().to_owned(), why.clone())),
                    Observability::Observed => None,
                })
                .collect(),
        }
    }
}
