//! What the user can ask of the tuning session, and the one place that carries it out: the
//! window, the tests and the keyboard all hand an [`Action`] to [`Tuner::act`]. Undo and redo
//! live here too, over the session's [`EditHistory`](super::history::EditHistory): each step puts
//! that step's profile back and applies it, as an edit is applied.

use std::path::PathBuf;

use super::tuner::{Applied, Tuner, ViewerSink};
use crate::viz::VizError;

/// What the user asked for in one frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    /// A constant changed: re-analyse.
    Changed,
    /// The widget being edited let go (a drag ended, a field lost focus): the next change is a
    /// step of the undo history of its own.
    EditEnded,
    /// Step back through the edits (Ctrl+Z).
    Undo,
    /// Step forth again (Ctrl+Shift+Z, Ctrl+Y).
    Redo,
    /// Save the profile to its file.
    Save,
    /// Save the profile to this path.
    SaveAs(PathBuf),
    /// Back to the profile as in its file.
    Revert,
    /// Move the viewer's time cursor to this many seconds after t_s of the run shown.
    Seek(f64),
    /// Fit the profile with this recording as nominal operation (an experiment: its nominal
    /// runs).
    FitNominal,
    /// Show this run (index into [`Tuner::runs`]) in full.
    Select(usize),
    /// Map every role to the topic suggested for the recording (a re-read follows).
    UseSuggestedTopics,
}

impl Tuner {
    /// Carries out `action`, sending what changed to `viewer`. An error is the action's (a save
    /// refused, a series that could not be built); the window shows it as the status.
    pub fn act(&mut self, action: Action, viewer: &mut dyn ViewerSink) -> anyhow::Result<()> {
        match action {
            Action::Changed => {
                self.apply(viewer)?;
            }
            Action::EditEnded => self.history.seal(),
            Action::Undo => {
                self.undo(viewer)?;
            }
            Action::Redo => {
                self.redo(viewer)?;
            }
            Action::Save => {
                self.save()?;
            }
            Action::SaveAs(path) => self.save_as(&path)?,
            Action::Revert => {
                self.revert(viewer)?;
            }
            Action::FitNominal => {
                self.fit_as_nominal(viewer)?;
            }
            Action::Seek(start_s) => self.seek_task(viewer, start_s),
            Action::Select(index) => self.select(index, viewer)?,
            Action::UseSuggestedTopics => {
                self.use_suggested_topics(viewer)?;
            }
        }
        Ok(())
    }

    /// Steps back to the profile before the last edit in force and applies it; `Nothing` when
    /// there is none.
    pub fn undo(&mut self, viewer: &mut dyn ViewerSink) -> Result<Applied, VizError> {
        self.step(viewer, true)
    }

    /// Makes the last undone edit again and applies it; `Nothing` when there is none.
    pub fn redo(&mut self, viewer: &mut dyn ViewerSink) -> Result<Applied, VizError> {
        self.step(viewer, false)
    }

    /// One step of the history, back or forth, applied as an edit is; the status says what.
    fn step(&mut self, viewer: &mut dyn ViewerSink, back: bool) -> Result<Applied, VizError> {
        let what = if back { self.history.undo_text() } else { self.history.redo_text() };
        let profile = if back { self.history.undo() } else { self.history.redo() };
        match profile {
            Some(profile) => self.profile = profile.clone(),
            None => return Ok(Applied::Nothing),
        }
        let applied = self.apply(viewer)?;
        let done = if back { "undone" } else { "redone" };
        self.status = format!("{done}: {}", what.unwrap_or_default());
        Ok(applied)
    }

    /// The session's edits, for undo and redo and the saved profile's header.
    pub fn history(&self) -> &super::history::EditHistory {
        &self.history
    }
}
