//! The tuning session behind the window: the profile being edited, the profile as in its file,
//! the runs' analyses (one recording, or a whole [`Experiment`]), and what must go to the viewer
//! after each edit.
//!
//! With several runs every edit re-analyses all of them in parallel from their cached stages,
//! recomputes the experiment's figures with `batch`'s and `evaluate`'s functions, and sends the
//! selected run's changed series and the experiment's plots; the selected run is shown in full
//! as a single recording is.
//!
//! The experiment's side is in `experiment` (its figures, frames and runs, the fit from the
//! nominal runs), the background re-read and the live poll in `reread`, undo and redo beside it
//! in [`super::actions`].
//!
//! It knows nothing of egui or of the viewer: the panel edits [`Tuner::profile`] and calls
//! [`Tuner::apply`], which recomputes only what the edit touched and hands the new series to a
//! [`ViewerSink`]. A change of the sampling rate or of the topics needs the recording read
//! again; that runs on a background thread ([`Tuner::poll`] picks it up) so the window never
//! freezes.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use rerun::log::Chunk;

mod experiment;
mod reread;

use super::history::EditHistory;
use crate::analysis::{Analysis, Changes, SeriesKey, Summary, analyze_file_or_empty, needs_resample};
use crate::evaluate::Run;
use crate::experiment::{Experiment, health_moved};
use crate::profile::Profile;
use crate::recording::RecordingInfo;
use crate::viz::{self, VizError};
pub use experiment::{ExperimentState, run_name};
use reread::Resample;

/// Where the tuner sends what changed: the embedded viewer, or a test's recorder.
pub trait ViewerSink {
    /// Replaces each named entity's data with the given chunk: the old rows are dropped first,
    /// so old and new points never mix on one series.
    fn replace(&mut self, chunks: Vec<(String, Chunk)>);

    /// Drops the named entities and everything below them.
    fn drop_entities(&mut self, paths: &[String]);

    /// Moves the viewer's time cursor to `time_ns` on `timeline` (a timestamp on
    /// [`viz::TIMELINE`], a duration on [`viz::TASK_TIMELINE`]).
    fn seek(&mut self, timeline: &'static str, time_ns: i64);

    /// Frames the plots on `frames` again (an edit moved the health out of, or well inside, the
    /// frame they opened on). A viewer that keeps no layout ignores it.
    fn reframe(&mut self, frames: &viz::frames::Frames) {
        let _ = frames;
    }
}

/// A [`ViewerSink`] that shows nothing: for polling a session before its window opens.
pub struct NoViewer;

impl ViewerSink for NoViewer {
    fn replace(&mut self, _: Vec<(String, Chunk)>) {}
    fn drop_entities(&mut self, _: &[String]) {}
    fn seek(&mut self, _: &'static str, _: i64) {}
}

/// Series as (entity path, chunk) pairs, the form a viewer's store takes.
fn chunks_of(series: &[viz::Series]) -> Result<Vec<(String, Chunk)>, VizError> {
    series.iter().map(|s| Ok((s.path.clone(), s.to_chunk()?))).collect()
}

/// One tuning session: a recording (or an experiment's runs) and the profile being fitted to it.
pub struct Tuner {
    /// The recording shown in full (with several runs, the selected one).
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
    /// With several runs: the experiment, its figures and the selected run.
    pub experiment: Option<ExperimentState>,
    /// Which run is shown in full (0 with one recording).
    selected: usize,
    /// Every run; with one recording, that one.
    runs: Experiment,
    sent: HashMap<SeriesKey, Vec<Option<f64>>>,
    resample: Option<Resample>,
    suggested: Option<(PathBuf, Vec<crate::mapping::Choice>)>,
    /// Every edit of the session, for undo and redo (`super::actions`) and the saved header.
    pub(super) history: EditHistory,
    /// The frames the plots were last given, so that an edit reframes them only when what they
    /// must hold moved.
    framed: viz::frames::Frames,
    /// With `tune --live`, the stream the one run grows from.
    #[cfg(feature = "live")]
    live: Option<super::live::LiveFeed>,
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
        Self::load_with(recording, profile, path, profile_spec, progress)
    }

    /// [`Tuner::load`] with the profile already loaded from `path` (named `spec`).
    pub fn load_with(
        recording: &Path,
        profile: Profile,
        path: Option<PathBuf>,
        spec: &str,
        progress: &mut dyn FnMut(f64),
    ) -> anyhow::Result<Self> {
        // A recording where the profile maps nothing opens too: its mapping is mended here.
        let (info, analysis) = analyze_file_or_empty(recording, &profile, progress)?;
        Ok(Self::new(recording.to_owned(), info, analysis, profile, path, spec.to_owned()))
    }

    /// Reads the recordings under `inputs` (files and directories, found and labelled as
    /// `batch` finds and labels them) in parallel; one recording gives the single-run session
    /// of [`Tuner::load`], several an experiment. `done` is called as each recording finishes.
    pub fn load_inputs(
        inputs: &[PathBuf],
        profile_spec: &str,
        done: &(dyn Fn() + Sync),
    ) -> anyhow::Result<Self> {
        let (profile, path) = Profile::load(profile_spec)?;
        Self::load_inputs_with(inputs, profile, path, profile_spec, done)
    }

    /// [`Tuner::load_inputs`] with the profile already loaded from `path` (named `spec`).
    pub fn load_inputs_with(
        inputs: &[PathBuf],
        profile: Profile,
        path: Option<PathBuf>,
        spec: &str,
        done: &(dyn Fn() + Sync),
    ) -> anyhow::Result<Self> {
        let files = crate::batch::collect_recordings(inputs)?;
        if let ([input], [one]) = (inputs, files.as_slice())
            && input == one
        {
            let (info, analysis) = analyze_file_or_empty(one, &profile, &mut |_| {})?;
            done();
            return Ok(Self::new(one.clone(), info, analysis, profile, path, spec.to_owned()));
        }
        let experiment = Experiment::load_files(&files, &profile, done)?;
        Ok(Self::with_experiment(experiment, profile, path, spec.to_owned()))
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
        let run = Run { file: recording_path, label: String::new(), windows: None, analysis };
        let runs = Experiment { runs: vec![run], infos: vec![info], failures: Vec::new() };
        Self::build(runs, None, profile, profile_path, profile_source)
    }

    /// A session over an experiment already analysed (every run under `profile`).
    pub fn with_experiment(
        experiment: Experiment,
        profile: Profile,
        profile_path: Option<PathBuf>,
        profile_source: String,
    ) -> Self {
        let grace_s = crate::evaluate::DEFAULT_GRACE_S;
        let figures = experiment.figures(grace_s);
        let state = ExperimentState {
            baseline: figures.clone(),
            figures,
            moved: vec![0.0; experiment.runs.len()],
            grace_s,
            fit_report: Vec::new(),
        };
        Self::build(experiment, Some(state), profile, profile_path, profile_source)
    }

    fn build(
        runs: Experiment,
        experiment: Option<ExperimentState>,
        profile: Profile,
        profile_path: Option<PathBuf>,
        profile_source: String,
    ) -> Self {
        let first = &runs.runs[0];
        let mut tuner = Self {
            recording_path: first.file.clone(),
            info: runs.infos[0].clone(),
            baseline: first.analysis.summary(),
            file_profile: profile.clone(),
            history: EditHistory::new(profile.clone()),
            profile,
            profile_path,
            profile_source,
            keep_previous: false,
            status: String::new(),
            experiment,
            selected: 0,
            runs,
            sent: HashMap::new(),
            resample: None,
            suggested: None,
            framed: viz::frames::Frames::default(),
            #[cfg(feature = "live")]
            live: None,
        };
        tuner.framed = tuner.frames();
        tuner
    }

    /// A session on a live stream (`tune --live`): the monitor runs on `options` on a thread of
    /// its own, and [`Tuner::poll`] takes what it has analysed so far, retuned under the
    /// profile being edited. It starts empty, under `options.profile`.
    #[cfg(feature = "live")]
    pub fn live(
        options: crate::live::MonitorOptions,
        description: String,
        profile_path: Option<PathBuf>,
        profile_source: String,
    ) -> Self {
        let analysis = crate::live::LiveSession::new(&options.profile, options.stamps).snapshot();
        // What the window names the run after: the recording being written, else the stream.
        let path = options.record.clone().unwrap_or_else(|| PathBuf::from("live"));
        let info = RecordingInfo::empty(&path, crate::recording::Format::Mcap);
        let profile = options.profile.clone();
        let mut tuner = Self::new(info.path.clone(), info, analysis, profile, profile_path, profile_source);
        tuner.live = Some(super::live::LiveFeed::start(options, description));
        tuner.status = WAITING.into();
        tuner
    }

    /// The live stream, with `tune --live`.
    #[cfg(feature = "live")]
    pub fn live_feed(&mut self) -> Option<&mut super::live::LiveFeed> {
        self.live.as_mut()
    }

    /// Where the live stream comes from, with `tune --live`.
    pub fn live_description(&self) -> Option<&str> {
        #[cfg(feature = "live")]
        return self.live.as_ref().map(|f| f.description.as_str());
        #[cfg(not(feature = "live"))]
        None
    }

    /// Whether the session grows from a live stream: its rate and topics are then fixed.
    pub fn is_live(&self) -> bool {
        #[cfg(feature = "live")]
        return self.live.is_some();
        #[cfg(not(feature = "live"))]
        false
    }

    /// The current analysis (with several runs, the selected run's).
    pub fn analysis(&self) -> &Analysis {
        &self.runs.runs[self.selected].analysis
    }

    /// Every run of the session, in order; one with a single recording.
    pub fn runs(&self) -> &[Run] {
        &self.runs.runs
    }

    /// The recordings of the experiment that could not be read, with why.
    pub fn failures(&self) -> &[crate::batch::Failure] {
        &self.runs.failures
    }

    /// What each run's recording holds, in the order of [`Tuner::runs`].
    pub fn infos(&self) -> &[RecordingInfo] {
        &self.runs.infos
    }

    /// The run shown in full.
    pub fn selected(&self) -> usize {
        self.selected
    }

    /// Whether the session holds an experiment (several runs).
    pub fn is_experiment(&self) -> bool {
        self.experiment.is_some()
    }

    /// Where the layout starts: the run's rows, and the experiment tab with several runs, its
    /// plots framed on every run.
    pub fn layout(&self) -> viz::blueprint::Layout {
        let mut layout =
            viz::blueprint::Layout::of_runs(self.runs.runs.iter().map(|r| &r.analysis), self.is_experiment());
        layout.frames = self.framed;
        // Live, the path grows past any frame drawn now: the viewer frames it as it goes.
        if self.is_live() { viz::blueprint::Layout { world: None, ..layout } } else { layout }
    }

    /// Whether the edited profile differs from its file.
    pub fn is_dirty(&self) -> bool {
        self.profile.complete() != self.file_profile.complete()
    }

    /// Every series and the static world, for the first load and after a re-read.
    pub fn full_update(&mut self) -> Result<Vec<(String, Chunk)>, VizError> {
        let task = self.task_origin();
        let mut chunks: Vec<(String, Chunk)> = viz::static_chunks(self.analysis(), &self.info, task)?
            .into_iter()
            .map(|c| (c.entity_path().to_string(), c))
            .collect();
        let series = self.with_task_time(viz::series(self.analysis(), None)?);
        self.remember(&series);
        chunks.extend(chunks_of(&series)?);
        chunks.extend(self.experiment_chunks()?);
        Ok(chunks)
    }

    /// With several runs, t_s's log time of the selected run: its series also go on task time.
    fn task_origin(&self) -> Option<u64> {
        self.is_experiment().then(|| self.analysis().ticks().time_ns(0))
    }

    fn with_task_time(&self, series: Vec<viz::Series>) -> Vec<viz::Series> {
        match self.task_origin() {
            Some(origin) => series.into_iter().map(|s| s.with_task_time(origin)).collect(),
            None => series,
        }
    }

    /// Keeps the values of the analysis's series just sent, for "keep the previous run".
    fn remember(&mut self, series: &[viz::Series]) {
        for key in series.iter().filter_map(|s| s.key) {
            self.sent.insert(key, key.values(self.analysis()).to_vec());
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
        if let Err(e) = crate::mapping::check_odometry(&self.profile) {
            self.status = format!("not applied: {e}");
            return Ok(Applied::Nothing);
        }
        if needs_resample(self.analysis().profile(), &self.profile) {
            if self.is_live() {
                // The monitor keeps ticks, not messages: another grid needs them again.
                self.profile.sampling = self.analysis().profile().sampling.clone();
                self.profile.topics = self.analysis().profile().topics.clone();
                self.profile.goal = self.analysis().profile().goal;
                self.status = "the rate and the topics are fixed while live: tune the --record \
                               file afterwards to change them"
                    .into();
                return Ok(Applied::Nothing);
            }
            self.history.record(&self.profile);
            self.start_resample();
            return Ok(Applied::Resampling);
        }
        self.history.record(&self.profile);
        let before: Vec<Vec<Option<f64>>> = match &self.experiment {
            Some(_) => self.runs.runs.iter().map(|r| r.analysis.health().to_vec()).collect(),
            None => Vec::new(),
        };
        let all_changes = self.runs.update(&self.profile);
        if !all_changes.iter().any(Changes::any) {
            return Ok(Applied::Nothing);
        }
        let changes = &all_changes[self.selected];
        let series = self.with_task_time(viz::series(self.analysis(), Some(changes))?);
        let mut out = Vec::new();
        for s in &series {
            if self.keep_previous
                && let Some(old) = s.key.and_then(|k| self.sent.get(&k))
            {
                let previous = viz::previous_path(&s.path);
                let mut p = viz::scalar_series(self.analysis(), &previous, old)?;
                if let Some(origin) = self.task_origin() {
                    p = p.with_task_time(origin);
                }
                out.push((previous.clone(), p.to_chunk()?));
            }
        }
        self.remember(&series);
        out.extend(chunks_of(&series)?);
        if self.experiment.is_some() {
            let figures = self.runs.figures(self.grace_s());
            let moved: Vec<f64> = before
                .iter()
                .zip(&self.runs.runs)
                .map(|(b, r)| health_moved(b, r.analysis.health()))
                .collect();
            if let Some(state) = &mut self.experiment {
                state.figures = figures;
                state.moved = moved;
            }
            if all_changes.iter().any(|c| c.health || c.events || c.end) {
                out.extend(self.experiment_chunks()?);
            }
        }
        viewer.replace(out);
        // The frames hold the health, P(suffering), the alarm levels and T_comp: nothing else
        // moves them.
        if all_changes.iter().any(|c| c.health || c.events || c.end) {
            self.reframe(viewer);
        }
        Ok(Applied::Updated)
    }

    /// Moves the viewer to `start_s` seconds after t_s of the run shown, on the timeline the
    /// window plots against.
    pub fn seek_task(&self, viewer: &mut dyn ViewerSink, start_s: f64) {
        let offset_ns = (start_s * 1e9).round() as i64;
        match self.task_origin() {
            Some(_) => viewer.seek(viz::TASK_TIMELINE, offset_ns),
            None => viewer.seek(viz::TIMELINE, self.analysis().ticks().time_ns(0) as i64 + offset_ns),
        }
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
        let mut header = vec![
            format!("{} profile, tuned with robot-vitals tune", self.profile.robot.name),
            format!("on {} (from {})", self.info.path.display(), self.profile_source),
        ];
        let notes = self.history.notes();
        if !notes.is_empty() {
            header.push("the edits of the session, oldest first:".into());
            header.extend(notes.into_iter().map(|n| format!("  {n}")));
        }
        self.profile.save(path, &header)?;
        self.file_profile = self.profile.clone();
        self.profile_path = Some(path.to_owned());
        self.status = format!("saved {}", path.display());
        Ok(())
    }

    /// Throws away the edits: back to the profile as in its file.
    /// Undoable, as an edit is: a step of its own.
    pub fn revert(&mut self, viewer: &mut dyn ViewerSink) -> Result<Applied, VizError> {
        self.history.seal();
        self.profile = self.file_profile.clone();
        self.status = "reverted to the file".into();
        let applied = self.apply(viewer);
        self.history.seal();
        applied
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

/// The entity roots of the run shown in full; selecting another run drops them first, so that
/// nothing of the previous run (its scans, its goal) stays.
/// The status of a live session before its first tick.
#[cfg(feature = "live")]
const WAITING: &str = "waiting for the first tick…";

const RUN_ROOTS: [&str; 4] = ["vitals", "health", "world", "profile"];
