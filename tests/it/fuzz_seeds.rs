//! The fuzz targets' committed seeds (`fuzz/seeds/<target>/`: well-formed inputs, and the
//! `regression-*` inputs of bugs found and fixed) replayed through the targets' own entry
//! points (`robot_vitals::testkit::fuzz`), so that `cargo test` fails where a fuzz run would,
//! without cargo-fuzz or a nightly toolchain.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use robot_vitals::testkit::fuzz;

/// The seeds of `target`, sorted.
fn seeds(target: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/seeds").join(target);
    let mut out: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("entry").path())
        .collect();
    out.sort();
    assert!(!out.is_empty(), "no seeds in {}", dir.display());
    out
}

/// Runs every seed of `target` through `run`; a seed that panics or takes more than the
/// targets' 20 s timeout fails the test, named.
fn replay(target: &str, run: &dyn Fn(&Path, &[u8])) {
    let scratch = tempfile::tempdir().expect("scratch");
    let mut failures = Vec::new();
    for seed in seeds(target) {
        let bytes = std::fs::read(&seed).expect("seed");
        let started = Instant::now();
        if let Err(panic) = catch_unwind(AssertUnwindSafe(|| run(scratch.path(), &bytes))) {
            let what = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| (*s).to_owned()))
                .unwrap_or_default();
            failures.push(format!("{}: panicked: {what}", seed.display()));
        } else if started.elapsed() > Duration::from_secs(20) {
            failures.push(format!("{}: took {:?}", seed.display(), started.elapsed()));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn decode_messages_seeds() {
    replay("decode_messages", &|_, b| fuzz::decode(b));
}

#[test]
fn read_mcap_seeds() {
    replay("read_mcap", &|dir, b| fuzz::container(dir, b, "mcap", false));
}

#[test]
fn read_bag_seeds() {
    replay("read_bag", &|dir, b| fuzz::container(dir, b, "bag", true));
}

#[test]
fn read_db3_seeds() {
    replay("read_db3", &|dir, b| fuzz::container(dir, b, "db3", true));
}

#[test]
fn read_rosbag2_seeds() {
    replay("read_rosbag2", &|dir, b| fuzz::rosbag2(dir, b));
}

#[test]
fn load_profile_seeds() {
    replay("load_profile", &|_, b| fuzz::profile(b));
}

#[test]
fn read_faults_seeds() {
    replay("read_faults", &|_, b| fuzz::faults(b));
}

#[test]
fn a_rosbag2_seed_naming_a_file_outside_is_refused_not_read() {
    // What `fuzz::rosbag2` asserts is only that no outside file was read; here, that the bag
    // is refused, saying why.
    let scratch = tempfile::tempdir().expect("scratch");
    let seed = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/seeds/read_rosbag2/regression-outside");
    fuzz::rosbag2(scratch.path(), &std::fs::read(seed).expect("seed"));
    let e = robot_vitals::recording::open(&scratch.path().join("bag")).err().expect("refused");
    assert!(e.to_string().contains("only files inside the bag's directory"), "{e}");
}
