//! The experiment side of a tuning session: its runs by label, the chunks and frames of the
//! experiment tab, the run shown in full, and the fit from the nominal runs.

use super::{Applied, RUN_ROOTS, Tuner, ViewerSink};
use crate::evaluate::Run;
use crate::experiment::Figures;
use crate::recording::RecordingInfo;
use crate::viz::{self, VizError};
use rerun::log::Chunk;

/// The experiment side of a session with several runs.
pub struct ExperimentState {
    /// The figures under the current profile.
    pub figures: Figures,
    /// The figures under the profile as loaded, to show how each edit moved them.
    pub baseline: Figures,
    /// How much each run's health moved with the last change (mean |ΔH| over its ticks).
    pub moved: Vec<f64>,
    /// The grace for detection, seconds (`evaluate`'s default).
    pub grace_s: f64,
    /// What the last fit from the nominal runs reported, one line each.
    pub fit_report: Vec<String>,
}

impl Tuner {
    /// The labels of the runs, in order of first appearance, for their colours.
    pub fn labels(&self) -> Vec<String> {
        let mut labels: Vec<String> = Vec::new();
        for r in &self.runs.runs {
            if !labels.contains(&r.label) {
                labels.push(r.label.clone());
            }
        }
        labels
    }

    /// The experiment's plots (every run's health, the scatter, the faults); none with one run.
    /// Every run as the experiment's plots draw it.
    fn run_views(&self) -> Vec<viz::experiment::RunView<'_>> {
        let labels = self.labels();
        self.runs
            .runs
            .iter()
            .zip(&self.runs.infos)
            .map(|(r, info)| viz::experiment::RunView {
                name: run_name(r, info),
                label: r.label.clone(),
                label_index: labels.iter().position(|l| *l == r.label).unwrap_or(0),
                analysis: &r.analysis,
                windows: r.windows.as_deref(),
            })
            .collect()
    }

    pub(super) fn experiment_chunks(&self) -> Result<Vec<(String, Chunk)>, VizError> {
        if !self.is_experiment() {
            return Ok(Vec::new());
        }
        viz::experiment::chunks(&self.run_views(), self.profile.health.alarm_below)
    }

    /// What the experiment's plots must hold now: every run and the alarm level.
    pub fn experiment_frames(&self) -> Option<viz::frames::ExperimentFrames> {
        self.is_experiment()
            .then(|| viz::experiment::frames(&self.run_views(), self.profile.health.alarm_below))?
    }

    /// What the framed plots must hold now: the shown run's health plot, and the experiment's.
    pub fn frames(&self) -> viz::frames::Frames {
        viz::frames::Frames {
            run_health: viz::frames::run_health(self.analysis()),
            experiment: self.experiment_frames(),
        }
    }

    /// Frames the plots again when what they must hold moved: out of the frame they have, or
    /// into less than half of its value span (a frame that only grew would leave the data a thin
    /// band after an edit that brought it together).
    pub(super) fn reframe(&mut self, viewer: &mut dyn ViewerSink) {
        let now = self.frames();
        if !still_holds(&self.framed, &now) {
            viewer.reframe(&now);
            self.framed = now;
        }
    }

    /// Sends the run shown anew: every entity of a run dropped, the whole run sent, the plots
    /// framed on it. After another run is picked or the recording read again.
    pub(super) fn resend_run(&mut self, viewer: &mut dyn ViewerSink) -> Result<(), VizError> {
        self.sent.clear();
        viewer.drop_entities(&RUN_ROOTS.map(str::to_owned));
        let chunks = self.full_update()?;
        viewer.replace(chunks);
        self.reframe(viewer);
        Ok(())
    }

    pub(super) fn grace_s(&self) -> f64 {
        self.experiment.as_ref().map_or(crate::evaluate::DEFAULT_GRACE_S, |e| e.grace_s)
    }

    /// Shows run `index` in full in place of the one shown: every entity of a run is dropped
    /// and the new run's sent, on both timelines.
    pub fn select(&mut self, index: usize, viewer: &mut dyn ViewerSink) -> Result<(), VizError> {
        if index >= self.runs.runs.len() || index == self.selected {
            return Ok(());
        }
        self.selected = index;
        self.recording_path = self.runs.runs[index].file.clone();
        self.info = self.runs.infos[index].clone();
        self.baseline = self.runs.runs[index].analysis.summary();
        self.resend_run(viewer)?;
        self.status = format!("showing {}", self.info.name());
        Ok(())
    }

    /// Fits the profile with `robot-vitals fit` (default options): with one recording, that
    /// recording taken as nominal operation; with an experiment, its nominal runs (labelled
    /// `nominal`, or with an empty fault file) as nominal and the others, inside their fault
    /// windows, as degraded. Then applies the fitted profile.
    pub fn fit_as_nominal(&mut self, viewer: &mut dyn ViewerSink) -> Result<Applied, VizError> {
        let fitted = match &self.experiment {
            Some(_) => match self.runs.fit_from_nominal(&self.profile) {
                Some(f) => f,
                None => {
                    self.status =
                        "no nominal run (labelled nominal, or with an empty fault file) to fit from".into();
                    return Ok(Applied::Nothing);
                }
            },
            None => {
                crate::fit::fit(&[self.analysis()], &[], &self.profile, &crate::fit::FitOptions::default())
            }
        };
        let moved = fitted.changes.len();
        let report = fit_lines(&fitted);
        let name = std::mem::take(&mut self.profile.robot.name);
        self.history.seal();
        self.profile = fitted.profile;
        self.profile.robot.name = name;
        let applied = self.apply(viewer)?;
        // A step of its own: the next edit does not join it.
        self.history.seal();
        match &mut self.experiment {
            Some(state) => {
                state.fit_report = report;
                self.status = format!(
                    "fitted from {} nominal run(s): {moved} constant(s) moved",
                    self.runs.nominal().len()
                );
            }
            None => self.status = format!("fitted from this recording as nominal: {moved} constant(s) moved"),
        }
        Ok(applied)
    }
}

/// A run's name in the legend and the run list: its label and its recording's name.
pub fn run_name(run: &Run, info: &RecordingInfo) -> String {
    if run.label.is_empty() { info.name() } else { format!("{}/{}", run.label, info.name()) }
}

/// What a fit reports that the panel shows: each vital's in-sample and held-out false-alarm
/// rates (the held-out one refits without each nominal run in turn), and the thresholds moved.
pub(super) fn fit_lines(fit: &crate::fit::FitResult) -> Vec<String> {
    let pct = |v: Option<f64>| v.map_or("–".to_owned(), |v| format!("{:.1} %", 100.0 * v));
    let mut out: Vec<String> = fit
        .vitals
        .iter()
        .map(|v| {
            format!(
                "{}: false alarms {} in sample, {} held out",
                v.id,
                pct(v.after.false_alarm_rate),
                pct(v.loo_false_alarm_rate)
            )
        })
        .collect();
    out.extend(fit.thresholds.iter().map(|t| t.line()));
    out
}

/// Whether the frames `old` still suit what `now` must hold: each span holds the new one, and the
/// new one fills at least half of its value span.
fn still_holds(old: &viz::frames::Frames, now: &viz::frames::Frames) -> bool {
    let values =
        |o: [f64; 2], n: [f64; 2]| o[0] <= n[0] && o[1] >= n[1] && (n[1] - n[0]) * 2.0 >= o[1] - o[0];
    let plot = |o: &viz::frames::PlotFrame, n: &viz::frames::PlotFrame| {
        o.time_s[0] <= n.time_s[0] && o.time_s[1] >= n.time_s[1] && values(o.value, n.value)
    };
    let run = match (old.run_health, now.run_health) {
        (Some(o), Some(n)) => values(o, n),
        (o, n) => o.is_none() == n.is_none(),
    };
    let experiment = match (&old.experiment, &now.experiment) {
        (Some(o), Some(n)) => plot(&o.health, &n.health) && plot(&o.scatter, &n.scatter),
        (o, n) => o.is_none() == n.is_none(),
    };
    run && experiment
}
