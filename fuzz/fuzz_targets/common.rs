//! What the container targets share: a scratch directory for this process, in which the input is
//! written (the readers read files by path, as the tool does). The work of each target is in the
//! library (`robot_vitals::testkit::fuzz`), so that `cargo test` replays the seeds through it.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// This process's scratch directory.
pub fn dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("robot-vitals-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        dir
    })
}
