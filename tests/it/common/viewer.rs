//! Stand-ins for the tuning window's viewer, for the tests that drive a `Tuner`: one that
//! records what it was sent, and one that is a real viewer store fed as the window feeds it.

use std::sync::Arc;

use rerun::external::re_entity_db::EntityDb;
use rerun::external::re_log_types::{StoreId, StoreKind};
use rerun::log::Chunk;
use robot_vitals::app::tuner::ViewerSink;

/// Records what the panel would send to the viewer.
#[derive(Default)]
pub struct Recorder {
    /// Every (entity, chunk) replaced, in order.
    pub replaced: Vec<(String, Chunk)>,
    /// Every entity dropped, in order.
    pub dropped: Vec<String>,
    /// Every seek: the timeline and the time.
    pub seeks: Vec<(&'static str, i64)>,
}

impl ViewerSink for Recorder {
    fn replace(&mut self, chunks: Vec<(String, Chunk)>) {
        self.replaced.extend(chunks);
    }
    fn drop_entities(&mut self, paths: &[String]) {
        self.dropped.extend(paths.iter().cloned());
    }
    fn seek(&mut self, timeline: &'static str, time_ns: i64) {
        self.seeks.push((timeline, time_ns));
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
