//! A whole experiment held in memory for tuning: every run's analysis, its label and its fault
//! windows, re-analysed together on each change of the profile.
//!
//! The model: runs are read once ([`Experiment::load`], in parallel, as `batch` reads them);
//! a change of the profile is an [`Analysis::update`] of every run from its cached stages, in
//! parallel ([`Experiment::update`]); the figures ([`Experiment::figures`]) are computed by the
//! functions `batch` and `evaluate` use (their rows, ρ, per-label figures and detection), so
//! the tuning window shows the numbers those commands print. A run that cannot be read, or
//! whose fault file cannot be, is a [`Failure`] listed with its reason, never a stop.

use std::path::{Path, PathBuf};

use rayon::prelude::*;

use crate::analysis::{Analysis, Changes};
use crate::batch::{self, ExperimentStats, Failure, Row};
use crate::evaluate::{self, Detection, Run};
use crate::profile::Profile;
use crate::recording::RecordingInfo;

/// Why an experiment could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    /// The recordings could not be collected.
    #[error(transparent)]
    Batch(#[from] batch::BatchError),
    /// Not one recording could be analysed.
    #[error("no recording could be analysed ({} failed)", failures.len())]
    NothingAnalysed {
        /// Each recording's reason.
        failures: Vec<Failure>,
    },
}

/// The experiment: the runs analysed, and the ones that could not be.
pub struct Experiment {
    /// Every run analysed, in the order found (as `batch` orders them).
    pub runs: Vec<Run>,
    /// What each run's recording holds, in the order of `runs`.
    pub infos: Vec<RecordingInfo>,
    /// The recordings left out, with why.
    pub failures: Vec<Failure>,
}

/// The experiment's figures under the profile its runs were last updated to.
#[derive(Debug, Clone, PartialEq)]
pub struct Figures {
    /// One row per run, as `batch` writes them.
    pub rows: Vec<Row>,
    /// ρ(average health, T_comp) and the per-label figures, as `batch` prints them.
    pub stats: ExperimentStats,
    /// The health's detection figures over the runs with fault windows, as `evaluate` prints
    /// them; `None` when no run has a fault file.
    pub detection: Option<Detection>,
}

impl Experiment {
    /// Finds the recordings under `inputs` as `batch` does, and analyses them in parallel under
    /// `profile`, labelled as `batch` labels them, each with its fault windows where it has a
    /// fault file; `done` is called as each finishes (from any thread).
    pub fn load(
        inputs: &[PathBuf],
        profile: &Profile,
        done: &(dyn Fn() + Sync),
    ) -> Result<Self, ExperimentError> {
        let files = batch::collect_recordings(inputs)?;
        Self::load_files(&files, profile, done)
    }

    /// [`Experiment::load`] on recordings already found.
    pub fn load_files(
        files: &[PathBuf],
        profile: &Profile,
        done: &(dyn Fn() + Sync),
    ) -> Result<Self, ExperimentError> {
        let depth = batch::BatchOptions::default().label_depth;
        let results = batch::analyze_all(files, profile, done, &|file: &Path, info, analysis| {
            (file.to_owned(), info, analysis)
        });
        let mut out = Experiment { runs: Vec::new(), infos: Vec::new(), failures: Vec::new() };
        for result in results {
            match result {
                Ok((file, info, analysis)) => match crate::faults::read_fault_windows(&file) {
                    Ok(windows) => {
                        out.runs.push(Run { label: batch::label(&file, depth), file, windows, analysis });
                        out.infos.push(info);
                    }
                    Err(e) => out.failures.push(Failure { file, reason: format!("fault windows: {e}") }),
                },
                Err(failure) => out.failures.push(failure),
            }
        }
        if out.runs.is_empty() {
            return Err(ExperimentError::NothingAnalysed { failures: out.failures });
        }
        Ok(out)
    }

    /// Brings every run up to `profile`, in parallel, from its cached stages; what changed in
    /// each. The profile must have the sampling and topics the runs were read with (see
    /// [`crate::analysis::needs_resample`]); a change of those needs the runs read again.
    pub fn update(&mut self, profile: &Profile) -> Vec<Changes> {
        self.runs.par_iter_mut().map(|r| r.analysis.update(profile)).collect()
    }

    /// The figures as the runs stand, with `grace_s` for detection (`evaluate`'s `--grace`).
    pub fn figures(&self, grace_s: f64) -> Figures {
        let rows = evaluate::rows(&self.runs);
        let stats = batch::experiment_stats(&rows);
        let detection = self
            .runs
            .iter()
            .any(|r| r.windows.is_some())
            .then(|| evaluate::health_detection(&self.runs, grace_s));
        Figures { rows, stats, detection }
    }

    /// The runs taken as nominal operation: labelled `nominal` (any part of the label), or with
    /// an empty fault file.
    pub fn nominal(&self) -> Vec<usize> {
        (0..self.runs.len()).filter(|i| is_nominal(&self.runs[*i])).collect()
    }

    /// Fits the profile `base` from the nominal runs with `fit`'s rules (`robot-vitals fit`,
    /// default options), the other runs with fault windows taken as degraded inside them.
    /// `None` when no run is nominal.
    pub fn fit_from_nominal(&self, base: &Profile) -> Option<crate::fit::FitResult> {
        let nominal: Vec<&Analysis> = self.nominal().into_iter().map(|i| &self.runs[i].analysis).collect();
        if nominal.is_empty() {
            return None;
        }
        let degraded: Vec<crate::fit::Degraded<'_>> = self
            .runs
            .iter()
            .filter(|r| !is_nominal(r))
            .map(|r| crate::fit::Degraded { analysis: &r.analysis, windows: r.windows.as_deref() })
            .collect();
        Some(crate::fit::fit(&nominal, &degraded, base, &crate::fit::FitOptions::default()))
    }
}

/// Whether a run is nominal operation (see [`Experiment::nominal`]).
pub fn is_nominal(run: &Run) -> bool {
    run.label.split('/').any(|part| part.to_ascii_lowercase().contains("nominal"))
        || run.windows.as_ref().is_some_and(Vec::is_empty)
}

/// How much a run's health moved between two analyses: the mean absolute change over the ticks
/// where both define it (0 when none do).
pub fn health_moved(before: &[Option<f64>], after: &[Option<f64>]) -> f64 {
    let (sum, n) = before
        .iter()
        .zip(after)
        .filter_map(|(a, b)| Some((a.as_ref()? - b.as_ref()?).abs()))
        .fold((0.0, 0usize), |(s, n), d| (s + d, n + 1));
    if n == 0 { 0.0 } else { sum / n as f64 }
}
