//! The tuning session behind the window: the profile being edited, the profile as in its file,
//! the analysis, and what must go to the viewer after each edit.
//!
//! It knows nothing of egui or of the viewer: the panel edits [`Tuner::profile`] and calls
//! [`Tuner::apply`], which recomputes only what the edit touched and hands the new series to a
//! [`ViewerSink`]. A change of the sampling rate or of the topics needs the recording read
//! again; that runs on a background thread ([`Tuner::poll`] picks it up) so the window never
//! freezes.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc;

use rerun::log::Chunk;

use crate::analysis::{Analysis, SeriesKey, Summary, analyse_file, needs_resample};
use crate::profile::Profile;
use crate::recording::RecordingInfo;
use crate::viz::{self, VizError};

/// Where the tuner sends what changed: the embedded viewer, or a test's recorder.
pub trait ViewerSink {
    /// Replaces each named entity's data with the given chunk: the old rows are dropped first,
    /// so old and new points never mix on one series.
    fn replace(&mut self, chunks: Vec<(String, Chunk)>);

    /// Moves the viewer's time cursor to `time_ns` on the `message_log_time` timeline.
    fn seek(&mut self, time_ns: u64);
}

/// Series as (entity path, chunk) pairs, the form a viewer's store takes.
fn chunks_of(series: &[viz::Series]) -> Result<Vec<(String, Chunk)>, VizError> {
    series.iter().map(|s| Ok((s.path.clone(), s.to_chunk()?))).collect()
}

/// A background re-read after the sampling rate or the topics changed.
struct Resample {
    progress: Arc<AtomicU64>,
    result: mpsc::Receiver<Result<(RecordingInfo, Analysis), ResampleError>>,
}

/// Why a background re-read gave no analysis.
#[derive(Debug, thiserror::Error)]
enum ResampleError {
    /// The recording could not be read at the new settings.
    #[error("{0}")]
    Failed(crate::analysis::AnalyseError),
    /// The reading thread ended without an answer (it panicked).
    #[error("the re-read stopped")]
    Stopped,
}

/// One tuning session: a recording and the profile being fitted to it.
pub struct Tuner {
    /// The recording.
    pub recording_path: PathBuf,
    /// What it holds.
    pub info: RecordingInfo,
    /// The profile being edited; the panel writes into it, [`Tuner::apply`] acts on it.
    pub profile: Profile,
    /// The profile as its file holds it (or as built in), for the dirty mark and Revert.
    pub file_profile: Profile,
    /// The profile's file; `None` for a built-in profile until it is saved somewhere.
    pub profile_path: Option<PathBuf>,
    /// How the profile was named on the command line (`husky`, or a path).
    pub profile_source: String,
    /// The summary under the profile as loaded, to show how each edit moved it.
    pub baseline: Summary,
    /// Keep the previous run of each changed series as a faint reference.
    pub keep_previous: bool,
    /// The last message for the user (saved, failed, …).
    pub status: String,
    analysis: Analysis,
    sent: HashMap<SeriesKey, Vec<Option<f64>>>,
    resample: Option<Resample>,
}

/// What [`Tuner::apply`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Applied {
    /// Nothing had changed.
    Nothing,
    /// The analysis was updated and the changed series sent.
    Updated,
    /// A re-read of the recording started in the background.
    Resampling,
}

impl Tuner {
    /// Reads and analyses `recording` under the profile `profile_spec` (a path or a built-in name).
    /// `progress` hears the fraction read, 0 to 1.
    pub fn load(recording: &Path, profile_spec: &str, progress: &mut dyn FnMut(f64)) -> anyhow::Result<Self> {
        let (profile, path) = Profile::load(profile_spec)?;
        let (info, analysis) = analyse_file(recording, &profile, progress)?;
        Ok(Self::new(recording.to_owned(), info, analysis, profile, path, profile_spec.to_owned()))
    }

    /// A session over an analysis already made.
    pub fn new(
        recording_path: PathBuf,
        info: RecordingInfo,
        analysis: Analysis,
        profile: Profile,
        profile_path: Option<PathBuf>,
        profile_source: String,
    ) -> Self {
        Self {
            recording_path,
            info,
            baseline: analysis.summary(),
            file_profile: profile.clone(),
            profile,
            profile_path,
            profile_source,
            keep_previous: false,
            status: String::new(),
            analysis,
            sent: HashMap::new(),
            resample: None,
        }
    }

    /// The current analysis.
    pub fn analysis(&self) -> &Analysis {
        &self.analysis
    }

    /// Whether the edited profile differs from its file.
    pub fn is_dirty(&self) -> bool {
        self.profile.complete() != self.file_profile.complete()
    }

    /// Progress of a background re-read, when one runs.
    pub fn resampling(&self) -> Option<f64> {
        self.resample.as_ref().map(|r| f64::from_bits(r.progress.load(Ordering::Relaxed)))
    }

    /// Every series and the static world, for the first load and after a re-read.
    pub fn full_update(&mut self) -> Result<Vec<(String, Chunk)>, VizError> {
        let mut chunks: Vec<(String, Chunk)> = viz::static_chunks(&self.analysis, &self.info)?
            .into_iter()
            .map(|c| (c.entity_path().to_string(), c))
            .collect();
        let series = viz::series(&self.analysis, None)?;
        self.remember(&series);
        chunks.extend(chunks_of(&series)?);
        Ok(chunks)
    }

    /// Keeps the values of the analysis's series just sent, for "keep the previous run".
    fn remember(&mut self, series: &[viz::Series]) {
        for key in series.iter().filter_map(|s| s.key) {
            self.sent.insert(key, key.values(&self.analysis).to_vec());
        }
    }

    /// Acts on the edited profile: recomputes what changed and sends it to `viewer`, or starts a
    /// background re-read when the tick grid or the topics changed.
    pub fn apply(&mut self, viewer: &mut dyn ViewerSink) -> Result<Applied, VizError> {
        // The panel's limits are validation's, but a combination (log base 1) can still be
        // refused: the analysis keeps the last valid profile and the panel says why.
        if let Err(e) = self.profile.validate() {
            self.status = format!("not applied: {e}");
            return Ok(Applied::Nothing);
        }
        if needs_resample(self.analysis.profile(), &self.profile) {
            self.start_resample();
            return Ok(Applied::Resampling);
        }
        let changes = self.analysis.update(&self.profile);
        if !changes.any() {
            return Ok(Applied::Nothing);
        }
        let series = viz::series(&self.analysis, Some(&changes))?;
        let mut out = Vec::new();
        for s in &series {
            if self.keep_previous
                && let Some(old) = s.key.and_then(|k| self.sent.get(&k))
            {
                let previous = viz::previous_path(&s.path);
                out.push((previous.clone(), viz::scalar_series(&self.analysis, &previous, old)?.to_chunk()?));
            }
        }
        self.remember(&series);
        out.extend(chunks_of(&series)?);
        viewer.replace(out);
        Ok(Applied::Updated)
    }

    fn start_resample(&mut self) {
        let progress = Arc::new(AtomicU64::new(0f64.to_bits()));
        let (tx, rx) = mpsc::channel();
        let (path, profile, p) = (self.recording_path.clone(), self.profile.clone(), Arc::clone(&progress));
        std::thread::spawn(move || {
            let result = analyse_file(&path, &profile, &mut |f| p.store(f.to_bits(), Ordering::Relaxed))
                .map_err(ResampleError::Failed);
            let _ = tx.send(result);
        });
        self.resample = Some(Resample { progress, result: rx });
        self.status = "re-reading the recording…".into();
    }

    /// Picks up a finished background re-read and sends the new analysis whole. Returns whether
    /// one finished.
    pub fn poll(&mut self, viewer: &mut dyn ViewerSink) -> Result<bool, VizError> {
        let Some(resample) = &self.resample else { return Ok(false) };
        let result = match resample.result.try_recv() {
            Ok(r) => r,
            Err(mpsc::TryRecvError::Empty) => return Ok(false),
            Err(mpsc::TryRecvError::Disconnected) => Err(ResampleError::Stopped),
        };
        self.resample = None;
        match result {
            Ok((info, mut analysis)) => {
                // Edits made while reading apply now.
                analysis.update(&self.profile);
                self.info = info;
                self.analysis = analysis;
                self.sent.clear();
                let chunks = self.full_update()?;
                viewer.replace(chunks);
                self.status = format!("re-read at {} Hz", self.profile.sampling.rate_hz);
            }
            Err(e) => {
                self.profile.sampling = self.analysis.profile().sampling.clone();
                self.profile.topics = self.analysis.profile().topics.clone();
                self.status = format!("re-read failed: {e}");
            }
        }
        Ok(true)
    }

    /// Saves the edited profile to its file (atomically, the old one kept as `.bak`).
    pub fn save(&mut self) -> anyhow::Result<PathBuf> {
        let path = self
            .profile_path
            .clone()
            .ok_or_else(|| anyhow::anyhow!("a built-in profile has no file: use Save as"))?;
        self.save_as(&path)?;
        Ok(path)
    }

    /// Saves the edited profile to `path`, which becomes the profile's file.
    pub fn save_as(&mut self, path: &Path) -> anyhow::Result<()> {
        let header = vec![
            format!("{} profile, tuned with robot-vitals tune", self.profile.robot.name),
            format!("on {} (from {})", self.info.path.display(), self.profile_source),
        ];
        self.profile.save(path, &header)?;
        self.file_profile = self.profile.clone();
        self.profile_path = Some(path.to_owned());
        self.status = format!("saved {}", path.display());
        Ok(())
    }

    /// Throws away the edits: back to the profile as in its file.
    pub fn revert(&mut self, viewer: &mut dyn ViewerSink) -> Result<Applied, VizError> {
        self.profile = self.file_profile.clone();
        self.status = "reverted to the file".into();
        self.apply(viewer)
    }

    /// Fits the vitals' P(suffering) constants with this recording taken as nominal operation
    /// (`robot-vitals fit` on this one run, default options), then applies them.
    pub fn fit_as_nominal(&mut self, viewer: &mut dyn ViewerSink) -> Result<Applied, VizError> {
        let fitted =
            crate::fit::fit(&[&self.analysis], &[], &self.profile, &crate::fit::FitOptions::default());
        let moved = fitted.changes.len();
        let name = std::mem::take(&mut self.profile.robot.name);
        self.profile = fitted.profile;
        self.profile.robot.name = name;
        let applied = self.apply(viewer)?;
        self.status = format!("fitted from this recording as nominal: {moved} constant(s) moved");
        Ok(applied)
    }

    /// Puts one vital's parameters (or, for `"health"`, the health settings) back to the paper's.
    pub fn reset_section(&mut self, section: &str) {
        if section == "health" {
            self.profile.health = Default::default();
        } else if let Some(settings) = self.profile.vitals.get_mut(section) {
            settings.params.clear();
            settings.enabled = true;
            settings.weight = 1.0;
        }
    }
}
