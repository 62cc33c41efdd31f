//! Stand-ins for the tuning window's viewer, for the tests that drive a `Tuner`: one that
//! records what it was sent, and one that is a real viewer store fed as the window feeds it.

use std::sync::Arc;

use rerun::external::re_entity_db::EntityDb;
use rerun::external::re_log_types::{StoreId, StoreKind};
use rerun::log::Chunk;
use robot_vitals::app::tuner::ViewerSink;

/// Records what the panel would send to the viewer.
#[derive(Default)]
pub struct SinkLog {
    /// Every (entity, chunk) replaced, in order.
    pub replaced: Vec<(String, Chunk)>,
    /// Every entity dropped, in order.
    pub dropped: Vec<String>,
    /// Every seek: the timeline and the time.
    pub seeks: Vec<(&'static str, i64)>,
    /// Every frame the experiment's plots were given again.
    pub reframes: Vec<robot_vitals::viz::frames::Frames>,
}

impl ViewerSink for SinkLog {
    fn replace(&mut self, chunks: Vec<(String, Chunk)>) {
        self.replaced.extend(chunks);
    }
    fn drop_entities(&mut self, paths: &[String]) {
        self.dropped.extend(paths.iter().cloned());
    }
    fn seek(&mut self, timeline: &'static str, time_ns: i64) {
        self.seeks.push((timeline, time_ns));
    }
    fn reframe(&mut self, frames: &robot_vitals::viz::frames::Frames) {
        self.reframes.push(*frames);
    }
}

/// The viewer's store, fed as the window feeds it: drop each replaced entity, then add.
pub struct Store(pub EntityDb);

impl Store {
    /// An empty recording store.
    pub fn new() -> Self {
        Self(EntityDb::new(StoreId::random(StoreKind::Recording, "robot_vitals")))
    }
}

impl ViewerSink for Store {
    fn replace(&mut self, chunks: Vec<(String, Chunk)>) {
        for (path, _) in &chunks {
            self.0.drop_entity_path_recursive(&path.as_str().into());
        }
        for (_, c) in chunks {
            self.0.add_chunk(&Arc::new(c)).expect("add chunk");
        }
    }
    fn drop_entities(&mut self, paths: &[String]) {
        for path in paths {
            self.0.drop_entity_path_recursive(&path.as_str().into());
        }
    }
    fn seek(&mut self, _: &'static str, _: i64) {}
}

/// A tuning session driven through its panel, as the window drives it: what a kittest harness
/// holds.
pub struct State {
    /// The session.
    pub tuner: robot_vitals::app::tuner::Tuner,
    /// The panel's own state.
    pub panel: robot_vitals::app::panel::PanelState,
    /// What the session sent.
    pub viewer: SinkLog,
}

/// One frame of the panel, its actions carried out as the window carries them out.
pub fn run_panel(ui: &mut rerun::external::egui::Ui, s: &mut State) {
    for action in robot_vitals::app::panel::show(ui, &mut s.tuner, &mut s.panel) {
        s.tuner.act(action, &mut s.viewer).expect("act");
    }
}

/// Types `text` into the DragValue labelled `label`, one character a frame, then Enter.
pub fn set_drag_value(harness: &mut egui_kittest::Harness<'_, State>, label: &str, text: &str) {
    use egui_kittest::kittest::Queryable as _;
    use rerun::external::egui::accesskit::Role;
    harness.get_by_role_and_label(Role::SpinButton, label).focus();
    harness.run();
    for c in text.chars() {
        harness.get_by_role_and_label(Role::SpinButton, label).type_text(&c.to_string());
        harness.run();
    }
    harness.key_press(rerun::external::egui::Key::Enter);
    harness.run();
}
