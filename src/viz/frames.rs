//! What each framed plot opens on, made from the points it draws, so that no point and no level
//! it is judged against starts outside the view, with room above the data for the legend (in
//! the top right corner, it then covers none of it). The blueprint logs them as the plots'
//! axis ranges ([`super::blueprint`]); the tuning window logs them again when an edit moves the
//! data out of them.

use crate::analysis::Analysis;

/// A plot's frame: the span of its time axis (task time, seconds) and of its value axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlotFrame {
    /// First and last second of task time shown.
    pub time_s: [f64; 2],
    /// Lowest and highest value shown.
    pub value: [f64; 2],
}

impl PlotFrame {
    /// The smallest frame around `points` (time s, value), `None` without a finite one.
    pub(super) fn around(points: impl IntoIterator<Item = (f64, f64)>) -> Option<Self> {
        points.into_iter().filter(|(t, v)| t.is_finite() && v.is_finite()).fold(None, |f, (t, v)| {
            Some(match f {
                None => PlotFrame { time_s: [t, t], value: [v, v] },
                Some(f) => PlotFrame {
                    time_s: [f.time_s[0].min(t), f.time_s[1].max(t)],
                    value: [f.value[0].min(v), f.value[1].max(v)],
                },
            })
        })
    }

    /// Grown by a margin on every side (5 % of the time span, at least 2 s; 10 % of the value
    /// span, at least 0.05), so that a point's marker is not cut at an edge, and above by
    /// `legend_rows` rows of the legend (`row_share` of the value span each: the plot's height
    /// against a row's, about 0.07 for a tall plot), so that the legend, in the top right
    /// corner, sits over no data.
    pub(super) fn with_margins(self, legend_rows: usize, row_share: f64) -> Self {
        let dt = ((self.time_s[1] - self.time_s[0]) * 0.05).max(2.0);
        let span = (self.value[1] - self.value[0]).max(0.1);
        let dv = (span * 0.1).max(0.05);
        PlotFrame {
            time_s: [self.time_s[0] - dt, self.time_s[1] + dt],
            value: [self.value[0] - dv, self.value[1] + dv + row_share * span * legend_rows as f64],
        }
    }

    /// Whether `(t_s, value)` lies inside the frame.
    pub fn contains(&self, t_s: f64, value: f64) -> bool {
        (self.time_s[0]..=self.time_s[1]).contains(&t_s) && (self.value[0]..=self.value[1]).contains(&value)
    }
}

/// What the experiment tab's two plots open on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExperimentFrames {
    /// Every run's health on task time: each run's whole span, its fault windows and the alarm
    /// level.
    pub health: PlotFrame,
    /// The average health at T_comp: every run's point.
    pub scatter: PlotFrame,
}

/// The frames a layout gives its plots.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Frames {
    /// The value span of the run's health plot (the health, P(suffering) and both alarm levels);
    /// its time axis stays the viewer's, with the time cursor.
    pub run_health: Option<[f64; 2]>,
    /// The experiment tab's two plots.
    pub experiment: Option<ExperimentFrames>,
}

/// Series on the run's health plot, as legend rows: the health and its previous run, P(suffering),
/// the two alarm levels, the adverse events' markers.
const RUN_HEALTH_LEGEND_ROWS: usize = 6;

/// The value span of the health plot of `analysis`: every health and P(suffering), the alarm
/// level and the P(suffering) alarm level where set; `None` without either series.
pub fn run_health(analysis: &Analysis) -> Option<[f64; 2]> {
    let h = &analysis.profile().health;
    let mut values: Vec<(f64, f64)> =
        analysis.health().iter().chain(analysis.p_suffering()).flatten().map(|v| (0.0, *v)).collect();
    if values.is_empty() {
        return None;
    }
    values.push((0.0, h.alarm_below));
    values.extend(h.alarm_p_above.map(|p| (0.0, p)));
    // A plot of the top row, a third of the window's height: a legend row is an eighth of it.
    PlotFrame::around(values).map(|f| f.with_margins(RUN_HEALTH_LEGEND_ROWS, 0.12).value)
}
