//! Reading to ticks on the one-hour reference patrol (issue 3: at least 10× faster than the
//! official Python readers, `benches/python_reference.py`): open the recording and sample the
//! husky profile's topics onto a 10 Hz grid, the path `analyse_file` takes up to the
//! [`Ticks`](robot_vitals::inputs::Ticks). Reported twice: as MB/s of the file and as
//! messages/s on the mapped topics.
//!
//! The recording (~69 MB) is simulated once into `$TMPDIR/robot-vitals-bench/patrol_1h.mcap`
//! and reused from there; delete it to regenerate it.

use std::path::{Path, PathBuf};
use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use robot_vitals::inputs::{Input, Ticks};
use robot_vitals::profile::Profile;
use robot_vitals::recording;
use robot_vitals::sampling;
use robot_vitals::sim::{self, Condition, Scenario, SimConfig};

/// The one-hour patrol, simulated on first use.
fn patrol_hour() -> PathBuf {
    let dir = std::env::temp_dir().join("robot-vitals-bench");
    let path = dir.join("patrol_1h.mcap");
    if !path.is_file() {
        std::fs::create_dir_all(&dir).expect("bench cache directory");
        let mut config = SimConfig::for_scenario(Scenario::of(&[Condition::Patrol]));
        config.duration_s = Some(3600.0);
        // Write beside the cache file and rename, so that an interrupted run leaves no half file.
        let partial = dir.join("patrol_1h.mcap.partial");
        eprintln!("simulating the one-hour patrol into {} (once)", path.display());
        sim::simulate(&config, &partial).expect("simulate the one-hour patrol");
        std::fs::rename(&partial, &path).expect("move the recording into the cache");
    }
    path
}

/// What `analyse_file` does before the vitals: open, then sample.
fn read_to_ticks(path: &Path, profile: &Profile) -> Ticks {
    let mut recording = recording::open(path).expect("open the patrol");
    sampling::sample(recording.as_mut(), profile, &mut |_| {}).expect("sample the patrol")
}

fn bench(c: &mut Criterion) {
    let path = patrol_hour();
    let mut profile = Profile::built_in("husky").expect("husky");
    profile.sampling.rate_hz = 10.0;

    let size = std::fs::metadata(&path).expect("patrol size").len();
    let info = recording::open(&path).expect("open the patrol").info().clone();
    let messages: u64 = Input::ALL
        .iter()
        .filter_map(|i| profile.topic(*i))
        .filter_map(|t| info.topic(t)?.message_count)
        .sum();
    let ticks = read_to_ticks(&path, &profile);
    assert!(ticks.warnings.is_empty(), "{:?}", ticks.warnings);
    assert!(ticks.len() > 35_000, "{} ticks", ticks.len());
    eprintln!(
        "patrol_1h: {:.1} MB, {messages} messages on the mapped topics, {} ticks, {} scans kept",
        size as f64 * 1e-6,
        ticks.len(),
        ticks.scans.len()
    );
    drop(ticks);

    let mut bytes = c.benchmark_group("read_to_ticks_bytes");
    bytes.sample_size(10).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(8));
    bytes.throughput(Throughput::Bytes(size));
    bytes.bench_function("patrol_1h_10hz", |b| b.iter(|| read_to_ticks(&path, &profile)));
    bytes.finish();

    let mut elements = c.benchmark_group("read_to_ticks_messages");
    elements.sample_size(10).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(8));
    elements.throughput(Throughput::Elements(messages));
    elements.bench_function("patrol_1h_10hz", |b| b.iter(|| read_to_ticks(&path, &profile)));
    elements.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
