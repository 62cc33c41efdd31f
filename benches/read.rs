//! Reading to ticks on the one-hour reference patrol (issue 3: at least 10× faster than the
//! official Python readers, `benches/python_reference.py`): open the recording and sample the
//! husky profile's topics onto a 10 Hz grid, the path `analyze_file` takes up to the
//! [`Ticks`](robot_vitals::inputs::Ticks). Reported twice: as MB/s of the file and as
//! messages/s on the mapped topics.
//!
//! Four more groups put that in context (issue 25), from the limit up:
//! - `decompress_only`: the physical limit of a read, every chunk of the file read and
//!   decompressed with zstd's one-shot API, nothing else (written here apart from the reader);
//! - `records_only`: this crate's reader of every topic with a sink that only counts: every chunk
//!   decompressed, CRC-checked and its records walked, no message decoded;
//! - `decode_1hz`: the husky profile's topics decoded and sampled at its own rate (1 Hz, the
//!   paper's), no vital;
//! - `analyze_1hz`: what `robot-vitals analyze` does with that profile: open, sample, analyse.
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

    // The physical limit: every chunk of the file read and decompressed, nothing else. Written
    // here against the `mcap` crate's summary and zstd's one-shot API, not through this crate's
    // reader, so that the limit cannot get slower with the reader it bounds.
    let limit_chunks = chunk_limit::chunks(&path);
    let mut limit = c.benchmark_group("decompress_only");
    limit.sample_size(10).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(8));
    limit.throughput(Throughput::Bytes(size));
    limit.bench_function(&name, |b| b.iter(|| chunk_limit::decompress_all(&path, &limit_chunks)));
    limit.finish();

    // This crate's reader of every topic with a sink that only counts: decompressed, CRC-checked
    // and the records walked, no message decoded.
    let all: Vec<&str> = info.topics.iter().map(|t| t.name.as_str()).collect();
    let mut records = c.benchmark_group("records_only");
    records.sample_size(10).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(8));
    records.throughput(Throughput::Bytes(size));
    records.bench_function(&name, |b| {
        b.iter(|| {
            let mut recording = recording::open(&path).expect("open the patrol");
            let mut n = 0u64;
            recording.read(&all, &mut |_| n += 1).expect("read the patrol");
            n
        })
    });
    records.finish();

    // Decoded and sampled at the husky profile's own rate, no vital: `analyze` less the analysis.
    let husky = Profile::built_in("husky").expect("husky");
    let mut decode = c.benchmark_group("decode_1hz");
    decode.sample_size(10).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(8));
    decode.throughput(Throughput::Bytes(size));
    decode.bench_function(&name, |b| b.iter(|| read_to_ticks(&path, &husky).len()));
    decode.finish();

    // `analyze` at the husky profile's own rate: read, sample and every vital.
    assert_eq!(husky.sampling.rate_hz, 1.0);
    let mut analyze = c.benchmark_group("analyze_1hz");
    analyze.sample_size(10).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(8));
    analyze.throughput(Throughput::Bytes(size));
    analyze.bench_function(&name, |b| {
        b.iter(|| analyze_file(&path, &husky, &mut |_| {}).expect("analyse the patrol").1.len())
    });
    analyze.finish();
}

/// The decompression limit, apart from this crate's reader.
mod chunk_limit {
    use std::fs::File;
    use std::os::unix::fs::FileExt;
    use std::path::Path;

    use rayon::prelude::*;

    /// A chunk's compressed records: where they are in the file, how long, what they hold.
    pub struct Chunk {
        offset: u64,
        len: usize,
        uncompressed: usize,
    }

    /// The chunks of an MCAP file with a summary, their records located by the `mcap` crate.
    pub fn chunks(path: &Path) -> Vec<Chunk> {
        let bytes = std::fs::read(path).expect("read the recording");
        let summary = mcap::Summary::read(&bytes).expect("a summary").expect("an indexed MCAP file");
        summary
            .chunk_indexes
            .iter()
            .map(|c| {
                // A record: opcode, length (u64), body; its data located in `bytes`.
                let start = c.chunk_start_offset as usize;
                let body = &bytes[start + 9..start + c.chunk_length as usize];
                let Ok(mcap::records::Record::Chunk { header, data }) =
                    mcap::parse_record(bytes[start], body)
                else {
                    panic!("no chunk record at {start}");
                };
                assert_eq!(header.compression, "zstd", "a zstd chunk");
                let offset = (data.as_ptr().addr() - bytes.as_ptr().addr()) as u64;
                Chunk { offset, len: data.len(), uncompressed: header.uncompressed_size as usize }
            })
            .collect()
    }

    /// Reads and decompresses every chunk on the rayon pool (one core under `taskset -c 0`),
    /// each thread with one context and two buffers reused: the bytes decompressed.
    pub fn decompress_all(path: &Path, chunks: &[Chunk]) -> usize {
        let file = File::open(path).expect("open the recording");
        chunks
            .par_iter()
            .map_init(
                || (zstd::bulk::Decompressor::new().expect("a zstd context"), Vec::new(), Vec::new()),
                |(dctx, compressed, records), c| {
                    compressed.resize(c.len, 0);
                    file.read_exact_at(compressed, c.offset).expect("read a chunk");
                    records.clear();
                    records.reserve(c.uncompressed);
                    dctx.decompress_to_buffer(&compressed[..], records).expect("decompress a chunk")
                },
            )
            .sum()
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
