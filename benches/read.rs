//! Reading to ticks on the one-hour reference patrol (issue 3: at least 10× faster than the
//! official Python readers, `benches/python_reference.py`): open the recording and sample the
//! husky profile's topics onto a 10 Hz grid, the path `analyze_file` takes up to the
//! [`Ticks`](robot_vitals::inputs::Ticks). Reported twice: as MB/s of the file and as
//! messages/s on the mapped topics.
//!
//! Two more groups put that in context: `decompress_only`, the physical limit of a read (every
//! chunk of the file decompressed and its records walked, no message decoded: `Recording::read`
//! of every topic with a sink that does nothing), and `analyze_1hz`, what `robot-vitals analyze`
//! does with the husky profile as shipped (1 Hz, the paper's rate): open, sample, analyse.
//!
//! The recording (~69 MB) is simulated once into `$TMPDIR/robot-vitals-bench/patrol_1h.mcap`
//! and reused from there; delete it to regenerate it. `ROBOT_VITALS_BENCH_RECORDING=FILE` reads
//! another recording instead, such as the patrol rewritten by another writer
//! (`benches/third_party_writer.py`, issue 25); the groups are then named after that file.

use std::path::{Path, PathBuf};
use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use robot_vitals::analysis::analyze_file;
use robot_vitals::inputs::{Input, Ticks};
use robot_vitals::profile::Profile;
use robot_vitals::recording;
use robot_vitals::sampling;

/// The one-hour patrol, simulated on first use.
fn patrol_hour() -> PathBuf {
    robot_vitals::testkit::cached_patrol_hour()
}

/// What `analyze_file` does before the vitals: open, then sample.
fn read_to_ticks(path: &Path, profile: &Profile) -> Ticks {
    let mut recording = recording::open(path).expect("open the patrol");
    sampling::sample(recording.as_mut(), profile, &mut |_| {}).expect("sample the patrol")
}

fn bench(c: &mut Criterion) {
    let other = std::env::var_os("ROBOT_VITALS_BENCH_RECORDING").map(PathBuf::from);
    let path = other.clone().unwrap_or_else(patrol_hour);
    let name = match &other {
        Some(p) => p.file_stem().map_or("recording".into(), |s| s.to_string_lossy().into_owned()),
        None => "patrol_1h".to_owned(),
    };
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
    assert!(other.is_some() || ticks.len() > 35_000, "{} ticks", ticks.len());
    eprintln!(
        "{name}: {:.1} MB, {messages} messages on the mapped topics, {} ticks, {} scans kept",
        size as f64 * 1e-6,
        ticks.len(),
        ticks.scans.len()
    );
    drop(ticks);

    let mut bytes = c.benchmark_group("read_to_ticks_bytes");
    bytes.sample_size(10).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(8));
    bytes.throughput(Throughput::Bytes(size));
    bytes.bench_function(format!("{name}_10hz"), |b| b.iter(|| read_to_ticks(&path, &profile)));
    bytes.finish();

    let mut elements = c.benchmark_group("read_to_ticks_messages");
    elements.sample_size(10).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(8));
    elements.throughput(Throughput::Elements(messages));
    elements.bench_function(format!("{name}_10hz"), |b| b.iter(|| read_to_ticks(&path, &profile)));
    elements.finish();

    // Every chunk decompressed, nothing decoded: no read of this file can be faster than this.
    let all: Vec<&str> = info.topics.iter().map(|t| t.name.as_str()).collect();
    let mut limit = c.benchmark_group("decompress_only");
    limit.sample_size(10).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(8));
    limit.throughput(Throughput::Bytes(size));
    limit.bench_function(&name, |b| {
        b.iter(|| {
            let mut recording = recording::open(&path).expect("open the patrol");
            let mut n = 0u64;
            recording.read(&all, &mut |_| n += 1).expect("read the patrol");
            n
        })
    });
    limit.finish();

    // `analyze` at the husky profile's own rate: read, sample and every vital.
    let husky = Profile::built_in("husky").expect("husky");
    assert_eq!(husky.sampling.rate_hz, 1.0);
    let mut analyze = c.benchmark_group("analyze_1hz");
    analyze.sample_size(10).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(8));
    analyze.throughput(Throughput::Bytes(size));
    analyze.bench_function(&name, |b| {
        b.iter(|| analyze_file(&path, &husky, &mut |_| {}).expect("analyse the patrol").1.len())
    });
    analyze.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
