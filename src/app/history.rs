//! Undo and redo for the tuning session: every edit of the profile is a step, and stepping back
//! or forth puts that step's profile back, to be applied as an edit is.
//!
//! The model is an editor's: a list of profiles, the first the one loaded, and a cursor on the one
//! in force. An edit made after an undo throws away the steps after the cursor. Edits of the same
//! constants one after another (a drag passes through many values) join into one step until
//! [`EditHistory::seal`] closes it, or an edit of other constants, an undo or a redo does; so one
//! drag is one step, as a text editor's run of typing is. What a step changed is said in the
//! profile's vocabulary (`laser_noise b 6.914 → 3.2`), for the panel and for the header of a
//! saved profile ([`EditHistory::notes`]).
//!
//! The list is bounded ([`MAX_STEPS`]): past it the oldest steps are let go (the loaded profile
//! with them, as far as undo goes; the notes say how many were).

use std::collections::BTreeMap;

use crate::profile::Profile;
use crate::vitals;

/// Most steps kept, the loaded profile included. A profile is a few kilobytes.
pub const MAX_STEPS: usize = 1000;

/// One profile of the history and what changed to make it.
#[derive(Debug, Clone)]
struct Step {
    profile: Profile,
    /// The settings changed from the step before, by key (`vitals.b.params.b`), with the old and
    /// the new value as shown; empty for the first.
    changed: BTreeMap<String, (String, String)>,
}

/// The edits of one tuning session, with a cursor for undo and redo.
#[derive(Debug, Clone)]
pub struct EditHistory {
    steps: Vec<Step>,
    /// The step in force.
    at: usize,
    /// Whether the step at the cursor may still take the next edit of the same settings.
    open: bool,
    /// Steps let go at the front, past [`MAX_STEPS`].
    dropped: usize,
}

impl EditHistory {
    /// A history whose first step is `loaded`, the profile as the session began.
    pub fn new(loaded: Profile) -> Self {
        Self {
            steps: vec![Step { profile: loaded, changed: BTreeMap::new() }],
            at: 0,
            open: false,
            dropped: 0,
        }
    }

    /// The profile of the step in force.
    pub fn current(&self) -> &Profile {
        &self.steps[self.at].profile
    }

    /// Records `profile` as an edit, made after the step in force; whether it became a step (or
    /// joined the open one). Nothing is recorded when it equals the step in force.
    pub fn record(&mut self, profile: &Profile) -> bool {
        if *profile == self.steps[self.at].profile {
            return false;
        }
        self.steps.truncate(self.at + 1);
        if self.open && self.at > 0 {
            let before = &self.steps[self.at - 1].profile;
            let changed = changes(before, profile);
            let same_keys = changed.keys().eq(self.steps[self.at].changed.keys());
            if same_keys && !changed.is_empty() {
                self.steps[self.at] = Step { profile: profile.clone(), changed };
                return true;
            }
        }
        let changed = changes(&self.steps[self.at].profile, profile);
        self.steps.push(Step { profile: profile.clone(), changed });
        self.at += 1;
        self.open = true;
        if self.steps.len() > MAX_STEPS {
            let excess = self.steps.len() - MAX_STEPS;
            self.steps.drain(..excess);
            self.at -= excess;
            self.dropped += excess;
        }
        true
    }

    /// Closes the step in force: the next edit is a step of its own, whatever it changes.
    pub fn seal(&mut self) {
        self.open = false;
    }

    /// Whether there is a step before the one in force.
    pub fn can_undo(&self) -> bool {
        self.at > 0
    }

    /// Whether there is a step after the one in force (an undo not yet redone).
    pub fn can_redo(&self) -> bool {
        self.at + 1 < self.steps.len()
    }

    /// Steps back: the profile of the step before, now in force; `None` at the first.
    pub fn undo(&mut self) -> Option<&Profile> {
        self.seal();
        self.at = self.at.checked_sub(1)?;
        Some(&self.steps[self.at].profile)
    }

    /// Steps forth again: the profile of the step after, now in force; `None` at the last.
    pub fn redo(&mut self) -> Option<&Profile> {
        self.seal();
        if !self.can_redo() {
            return None;
        }
        self.at += 1;
        Some(&self.steps[self.at].profile)
    }

    /// What undo would take back, in words; `None` at the first step.
    pub fn undo_text(&self) -> Option<String> {
        self.can_undo().then(|| describe(&self.steps[self.at].changed))
    }

    /// What redo would make again, in words; `None` at the last step.
    pub fn redo_text(&self) -> Option<String> {
        self.can_redo().then(|| describe(&self.steps[self.at + 1].changed))
    }

    /// The number of edits in force (steps after the loaded profile, up to the cursor).
    pub fn edits(&self) -> usize {
        self.dropped + self.at
    }

    /// The edits in force, one line each, oldest first (`1. laser_noise b 6.914 → 3.2`): what a
    /// saved profile's header says of how it was tuned. Empty when nothing was edited.
    pub fn notes(&self) -> Vec<String> {
        let mut out = Vec::new();
        if self.dropped > 0 {
            out.push(format!("(the first {} edits are not kept)", self.dropped));
        }
        for (k, step) in self.steps[1..=self.at].iter().enumerate() {
            out.push(format!("{}. {}", self.dropped + k + 1, describe(&step.changed)));
        }
        out
    }
}

/// The changes, `a → b` each, joined.
fn describe(changed: &BTreeMap<String, (String, String)>) -> String {
    if changed.is_empty() {
        return "no change".into();
    }
    changed.iter().map(|(k, (old, new))| format!("{} {old} → {new}", short(k))).collect::<Vec<_>>().join(", ")
}

/// A key path as the panel names it: `vitals.laser_noise.params.b` is `laser_noise b`.
fn short(key: &str) -> String {
    match key.strip_prefix("vitals.") {
        Some(rest) => rest.replacen(".params.", " ", 1).replacen('.', " ", 1),
        None => key.to_owned(),
    }
}

/// Every setting that differs between `before` and `after`, by key path, with both values as
/// shown. A vital's constant that one of them leaves unset is shown at its default, which is
/// what the analysis used.
fn changes(before: &Profile, after: &Profile) -> BTreeMap<String, (String, String)> {
    let (a, b) = (leaves(before), leaves(after));
    let keys: std::collections::BTreeSet<&String> = a.keys().chain(b.keys()).collect();
    keys.into_iter()
        .filter_map(|k| {
            let (old, new) = (a.get(k), b.get(k));
            (old != new).then(|| (k.clone(), (shown(k, old), shown(k, new))))
        })
        .collect()
}

/// A value as shown; a missing one is its default where the key is a vital's constant.
fn shown(key: &str, value: Option<&String>) -> String {
    if let Some(v) = value {
        return v.clone();
    }
    let mut parts = key.split('.');
    let (Some("vitals"), Some(id), Some("params"), Some(param)) =
        (parts.next(), parts.next(), parts.next(), parts.next())
    else {
        return "unset".into();
    };
    vitals::by_id(id)
        .and_then(|v| v.params().iter().find(|s| s.key == param))
        .map_or_else(|| "unset".into(), |s| format!("{} (default)", s.default))
}

/// The profile's settings as key paths and their values, every leaf of its YAML form.
fn leaves(profile: &Profile) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    // A profile always serialises (its fields are plain numbers, strings and maps); were it not
    // to, the history would see no change rather than fail the edit.
    if let Ok(value) = serde_yaml::to_value(profile) {
        flatten("", &value, &mut out);
    }
    out
}

fn flatten(prefix: &str, value: &serde_yaml::Value, out: &mut BTreeMap<String, String>) {
    use serde_yaml::Value;
    let join = |k: &str| if prefix.is_empty() { k.to_owned() } else { format!("{prefix}.{k}") };
    match value {
        Value::Mapping(m) => {
            for (k, v) in m {
                let k = match k {
                    Value::String(s) => s.clone(),
                    other => serde_yaml::to_string(other).unwrap_or_default().trim().to_owned(),
                };
                flatten(&join(&k), v, out);
            }
        }
        Value::Sequence(s) => {
            for (i, v) in s.iter().enumerate() {
                flatten(&join(&i.to_string()), v, out);
            }
        }
        Value::Tagged(t) => flatten(prefix, &t.value, out),
        Value::Null => {
            out.insert(prefix.to_owned(), "null".into());
        }
        Value::Bool(b) => {
            out.insert(prefix.to_owned(), b.to_string());
        }
        Value::Number(n) => {
            // As the panel shows a number: 2 rather than YAML's 2.0.
            out.insert(prefix.to_owned(), n.as_f64().map_or_else(|| n.to_string(), |f| f.to_string()));
        }
        Value::String(s) => {
            out.insert(prefix.to_owned(), s.clone());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn husky() -> Profile {
        Profile::built_in("husky").expect("husky")
    }

    fn with_b(b: f64) -> Profile {
        let mut p = husky();
        p.set_param(vitals::by_id("laser_noise").expect("laser noise"), "b", b);
        p
    }

    fn with_a(a: f64) -> Profile {
        let mut p = husky();
        p.set_param(vitals::by_id("velocity").expect("velocity"), "a", a);
        p
    }

    #[test]
    fn undo_and_redo_walk_the_steps_and_an_edit_after_an_undo_drops_the_rest() {
        let mut h = EditHistory::new(husky());
        assert!(!h.can_undo() && !h.can_redo());
        assert!(h.record(&with_b(3.0)));
        h.seal();
        assert!(h.record(&with_b(4.0)));
        assert_eq!(h.edits(), 2);
        assert_eq!(h.undo(), Some(&with_b(3.0)));
        assert_eq!(h.undo(), Some(&husky()));
        assert_eq!(h.undo(), None);
        assert_eq!(h.redo(), Some(&with_b(3.0)));
        assert!(h.can_redo());
        assert!(h.record(&with_a(2.0)));
        assert!(!h.can_redo(), "an edit after an undo drops the steps after it");
        assert_eq!(h.current(), &with_a(2.0));
        assert!(!h.record(&with_a(2.0)), "the profile in force is no edit");
    }

    #[test]
    fn a_drag_of_one_constant_is_one_step_and_another_constant_starts_a_new_one() {
        let mut h = EditHistory::new(husky());
        for b in [2.0, 2.5, 3.0, 3.2] {
            h.record(&with_b(b));
        }
        assert_eq!(h.edits(), 1);
        assert_eq!(h.notes(), ["1. laser_noise b 6.914 → 3.2"]);
        let mut both = with_b(3.2);
        both.set_param(vitals::by_id("velocity").expect("velocity"), "a", 2.0);
        h.record(&both);
        assert_eq!(h.edits(), 2);
        h.seal();
        let mut again = both.clone();
        again.set_param(vitals::by_id("velocity").expect("velocity"), "a", 2.5);
        h.record(&again);
        assert_eq!(h.edits(), 3, "sealed: the next edit of the same constant is a step of its own");
        assert_eq!(h.undo_text().as_deref(), Some("velocity a 2 → 2.5"));
    }

    #[test]
    fn the_history_is_bounded_and_says_how_many_edits_it_let_go() {
        let mut h = EditHistory::new(husky());
        for k in 0..MAX_STEPS + 10 {
            h.record(&with_b(k as f64 + 0.5));
            h.seal();
        }
        assert_eq!(h.steps.len(), MAX_STEPS);
        assert_eq!(h.edits(), MAX_STEPS + 10);
        let notes = h.notes();
        assert_eq!(notes[0], "(the first 11 edits are not kept)");
        assert_eq!(
            notes.last().map(String::as_str),
            Some(
                format!(
                    "{}. laser_noise b {} → {}",
                    MAX_STEPS + 10,
                    MAX_STEPS as f64 + 8.5,
                    MAX_STEPS as f64 + 9.5
                )
                .as_str()
            )
        );
    }
}
