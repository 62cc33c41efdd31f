//! Re-reading the recording in the background, after a change of the sampling rate or of the
//! topics (a new tick grid, or other inputs): the window keeps running on the old analysis and
//! [`Tuner::poll`] swaps the new one in. And with `tune --live`, the poll takes the monitor's
//! newest snapshot.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc;

#[cfg(feature = "live")]
use super::WAITING;
use super::{Applied, Tuner, ViewerSink};
use crate::analysis::{Analysis, analyze_file_or_empty};
use crate::evaluate::Run;
use crate::experiment::Experiment;
use crate::viz::VizError;

/// Why a background re-read gave no analysis.
#[derive(Debug, thiserror::Error)]
pub(super) enum ResampleError {
    /// The recording could not be read at the new settings.
    #[error("{0}")]
    Failed(crate::analysis::AnalyseError),
    /// No run of the experiment could be read at the new settings.
    #[error("{0}")]
    Experiment(crate::experiment::ExperimentError),
    /// The reading thread ended without an answer (it panicked).
    #[error("the re-read stopped")]
    Stopped,
}

/// A background re-read after the sampling rate or the topics changed.
pub(super) struct Resample {
    progress: Arc<AtomicU64>,
    result: mpsc::Receiver<Result<Experiment, ResampleError>>,
}

impl Tuner {
    /// The topics [`crate::mapping::suggest`] gives each role for the recording shown, computed
    /// once per recording (it may read an odometry topic's covariance).
    pub fn suggestions(&mut self) -> &[crate::mapping::Choice] {
        let path = self.recording_path.clone();
        if self.suggested.as_ref().is_none_or(|(p, _)| *p != path) {
            let choices = crate::mapping::suggest(
                &self.info,
                &self.profile,
                &mut crate::mapping::pose_variance_of(&path),
            );
            self.suggested = Some((path, choices));
        }
        self.suggested.as_ref().map_or(&[], |(_, c)| c.as_slice())
    }

    /// Where the suggested topics differ from the profile's for a role whose mapped topic the
    /// recording does not have: what "use the suggested topics" would change.
    pub fn suggestion_gains(&mut self) -> Vec<crate::mapping::Choice> {
        let info = self.info.clone();
        let profile = self.profile.clone();
        self.suggestions()
            .iter()
            .filter(|c| {
                let mapped_here = profile.topic_candidates(c.input).iter().any(|m| {
                    crate::mapping::accepted(&info, c.input)
                        .iter()
                        .any(|t| crate::recording::same_topic(m, t))
                });
                c.topic.is_some() && !mapped_here
            })
            .cloned()
            .collect()
    }

    /// Maps every role as [`Tuner::suggestions`] say, then applies (a background re-read).
    pub fn use_suggested_topics(&mut self, viewer: &mut dyn ViewerSink) -> Result<Applied, VizError> {
        let choices = self.suggestions().to_vec();
        crate::mapping::apply(&mut self.profile, &choices);
        self.apply(viewer)
    }

    /// Progress of a background re-read, when one runs.
    pub fn resampling(&self) -> Option<f64> {
        self.resample.as_ref().map(|r| f64::from_bits(r.progress.load(Ordering::Relaxed)))
    }

    pub(super) fn start_resample(&mut self) {
        let progress = Arc::new(AtomicU64::new(0f64.to_bits()));
        let (tx, rx) = mpsc::channel();
        let (profile, p) = (self.profile.clone(), Arc::clone(&progress));
        let files: Vec<PathBuf> = self.runs.runs.iter().map(|r| r.file.clone()).collect();
        let files: Vec<PathBuf> =
            files.into_iter().chain(self.runs.failures.iter().map(|f| f.file.clone())).collect();
        let single = !self.is_experiment();
        std::thread::spawn(move || {
            let result = if single {
                analyze_file_or_empty(&files[0], &profile, &mut |f| p.store(f.to_bits(), Ordering::Relaxed))
                    .map(|(info, analysis)| Experiment {
                        runs: vec![Run {
                            file: files[0].clone(),
                            label: String::new(),
                            windows: None,
                            analysis,
                        }],
                        infos: vec![info],
                        failures: Vec::new(),
                    })
                    .map_err(ResampleError::Failed)
            } else {
                let n = files.len().max(1) as f64;
                let done = std::sync::atomic::AtomicUsize::new(0);
                let tick = || {
                    let k = done.fetch_add(1, Ordering::Relaxed) + 1;
                    p.store((k as f64 / n).to_bits(), Ordering::Relaxed);
                };
                Experiment::load_files(&files, &profile, &tick).map_err(ResampleError::Experiment)
            };
            let _ = tx.send(result);
        });
        self.resample = Some(Resample { progress, result: rx });
        self.status = format!("re-reading {} recording(s)…", self.runs.runs.len());
    }

    /// Picks up a finished background re-read and sends the new analyses whole. Returns whether
    /// one finished.
    pub fn poll(&mut self, viewer: &mut dyn ViewerSink) -> Result<bool, VizError> {
        #[cfg(feature = "live")]
        if self.live.is_some() {
            return self.poll_live(viewer);
        }
        let Some(resample) = &self.resample else { return Ok(false) };
        let result = match resample.result.try_recv() {
            Ok(r) => r,
            Err(mpsc::TryRecvError::Empty) => return Ok(false),
            Err(mpsc::TryRecvError::Disconnected) => Err(ResampleError::Stopped),
        };
        self.resample = None;
        match result {
            Ok(mut runs) => {
                // Edits made while reading apply now.
                runs.update(&self.profile);
                // The run shown stays shown where it was read again.
                let shown = self.recording_path.clone();
                self.selected = runs.runs.iter().position(|r| r.file == shown).unwrap_or(0);
                self.recording_path = runs.runs[self.selected].file.clone();
                self.info = runs.infos[self.selected].clone();
                self.runs = runs;
                if let Some(state) = &mut self.experiment {
                    state.figures = self.runs.figures(state.grace_s);
                    state.moved = vec![0.0; self.runs.runs.len()];
                }
                self.resend_run(viewer)?;
                self.status = format!("re-read at {} Hz", self.profile.sampling.rate_hz);
            }
            Err(e) => {
                self.profile.sampling = self.analysis().profile().sampling.clone();
                self.profile.topics = self.analysis().profile().topics.clone();
                self.status = format!("re-read failed: {e}");
            }
        }
        Ok(true)
    }

    /// Takes the live stream's latest snapshot, if new: retuned under the profile the analysis
    /// is under (the last one applied) and sent whole. The summary's baseline becomes the
    /// snapshot's own, under the monitor's profile, so the panel's deltas say what the edits do
    /// to the same ticks. Returns whether one came.
    #[cfg(feature = "live")]
    fn poll_live(&mut self, viewer: &mut dyn ViewerSink) -> Result<bool, VizError> {
        let Some(feed) = &mut self.live else { return Ok(false) };
        if let Some(w) = feed.warnings().pop() {
            self.status = w;
        }
        if let Some(end) = feed.ended() {
            self.status = end.to_owned();
        }
        let Some(snapshot) = feed.take() else { return Ok(false) };
        let mut analysis = Analysis::clone(&snapshot);
        self.baseline = analysis.summary();
        let applied = self.analysis().profile().clone();
        analysis.update(&applied);
        // The first ticks end the wait that `Tuner::live` announced.
        if self.analysis().is_empty() && !analysis.is_empty() && self.status == WAITING {
            self.status.clear();
        }
        self.runs.runs[0].analysis = analysis;
        let chunks = self.full_update()?;
        viewer.replace(chunks);
        self.reframe(viewer);
        Ok(true)
    }
}
