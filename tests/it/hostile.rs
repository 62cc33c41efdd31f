//! Damaged and hostile recordings: every one must give a clean error or a warning, never a
//! panic, a hang or an allocation sized by a corrupt length.
//!
//! Truncations (every length at a stride, and all of the first and last 200 bytes) and seeded
//! random byte flips (many inside compressed chunks) are run through [`analyze_file`] for an
//! MCAP written here and, where the shared data is present, for the real Jackal bag and its
//! ROS 1 MCAP. Then one case each: an empty file, a wrong magic, a directory with no bag, a chunk
//! whose CRC fails, a message shorter than its type, a scan claiming 4 billion ranges, a NaN goal.

use crate::common::alloc::largest_allocation;
use crate::common::husky;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robot_vitals::analysis::{Analysis, analyze_file};
use robot_vitals::profile::Profile;
use robot_vitals::recording::messages::{self, LaserScan, encode_cdr};
use robot_vitals::recording::{Encoding, RecordingInfo, RosType, Warning};
use robot_vitals::testkit::messages::{self as build, Cdr, Ros1, Wire};
use robot_vitals::testkit::{self, Message, Schema};

// ---- recordings ----

const T0_NS: u64 = 1_700_000_000_000_000_000;

type Msg = Message;

fn odom(topic: &'static str, t_ns: u64, x: f64) -> Msg {
    Cdr::message(topic, RosType::Odometry, t_ns, &build::odometry(Cdr::header(t_ns, 0), x, 0.1 * x, 0.1))
}

fn imu(t_ns: u64, z: f64) -> Msg {
    Cdr::message("/imu/data", RosType::Imu, t_ns, &build::imu(Cdr::header(t_ns, 0), z))
}

/// A scan of `beams` ranges over ±1.5 rad, in `W`'s encoding (ROS 1 headers numbered 1).
fn scan_message<W: Wire>(t_ns: u64, beams: usize) -> LaserScan<W::Header> {
    let ranges = (0..beams).map(|i| 2.0 + (i % 7) as f32 * 0.1).collect();
    LaserScan { range_min: 0.1, ..build::scan(W::header(t_ns, 1), 1.5, ranges) }
}

fn scan(t_ns: u64) -> Msg {
    Cdr::message("/front/scan", RosType::LaserScan, t_ns, &scan_message::<Cdr>(t_ns, 90))
}

fn goal(t_ns: u64, x: f64, y: f64) -> Msg {
    let m = build::pose_stamped(Cdr::header(t_ns, 0), x, y, 0.0);
    Cdr::message("/move_base_simple/goal", RosType::PoseStamped, t_ns, &m)
}

/// Ten seconds of a Husky driving to a goal: fused and raw odometry at 10 Hz, IMU at 20 Hz,
/// a 90-beam scan at 2 Hz and one goal; about 420 messages.
fn drive() -> Vec<Msg> {
    let mut out = vec![goal(T0_NS, 4.0, 0.4)];
    for i in 0..100u64 {
        let t = T0_NS + i * 100_000_000;
        out.push(odom("/odometry/filtered", t, 0.04 * i as f64));
        out.push(odom("/husky_velocity_controller/odom", t, 0.041 * i as f64));
        if i % 5 == 0 {
            out.push(scan(t));
        }
    }
    for i in 0..200u64 {
        out.push(imu(T0_NS + i * 50_000_000, 9.81 + 0.05 * ((i % 5) as f64 - 2.0)));
    }
    out
}

/// Writes `messages` (sorted here) as an indexed MCAP with small chunks.
fn write_mcap(path: &Path, mut messages: Vec<Msg>, compression: Option<mcap::Compression>) {
    messages.sort_by_key(|m| m.t_ns);
    let options = mcap::WriteOptions::new().compression(compression).chunk_size(Some(8 * 1024));
    testkit::mcap::write_file(path, options, Encoding::Cdr, Schema::Placeholder(""), &messages)
        .expect("write");
}

fn shared(name: &str) -> Option<PathBuf> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data").join(name);
    if path.exists() {
        Some(path)
    } else {
        eprintln!("skipping the {name} cases: {} is absent", path.display());
        None
    }
}

/// The Jackal profile of the real recordings (see tests/it/real_recordings.rs), from the Husky's.
fn jackal() -> Profile {
    let mut p = husky();
    p.topics.ekf_odometry = Some("/jackal_velocity_controller/odom".into());
    p.topics.raw_odometry = None;
    p.topics.scan = None;
    p.topics.goal = None;
    p
}

// ---- the walk: truncations and flips ----

/// Strided truncations and random flips per recording: the full count in release builds (CI),
/// a third in debug builds, where the C decompressors are unoptimised. The first and last 200
/// truncations are always all run.
const STRIDED: usize = if cfg!(debug_assertions) { 40 } else { 120 };
const FLIPS: usize = if cfg!(debug_assertions) { 100 } else { 300 };

/// What went wrong in one case, if anything.
fn run_case(path: &Path, profile: &Profile) -> Option<String> {
    let started = Instant::now();
    let result = catch_unwind(AssertUnwindSafe(|| analyze_file(path, profile, &mut |_| {})));
    let elapsed = started.elapsed();
    match result {
        Err(panic) => {
            let what = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| (*s).to_owned()))
                .unwrap_or_default();
            Some(format!("panicked: {what}"))
        }
        // A damaged file may read slower, never by orders of magnitude.
        Ok(_) if elapsed > Duration::from_secs(20) => Some(format!("took {elapsed:?}")),
        Ok(Ok(_)) | Ok(Err(_)) => None,
    }
}

/// Every truncation of `bytes` at `stride`, and all of its first and last 200 bytes.
fn truncations(bytes: &[u8], stride: usize) -> Vec<usize> {
    let n = bytes.len();
    let mut cuts: Vec<usize> =
        (0..n.min(200)).chain(n.saturating_sub(200)..n).chain((0..n).step_by(stride.max(1))).collect();
    cuts.sort_unstable();
    cuts.dedup();
    cuts
}

/// `count` seeded cases of 1–3 flipped bytes; half land in `hot` (compressed chunk data).
fn flips(bytes: &[u8], hot: &[(usize, usize)], count: usize, seed: u64) -> Vec<Vec<(usize, u8)>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..count)
        .map(|case| {
            (0..rng.random_range(1..=3))
                .map(|_| {
                    let at = match hot.get(rng.random_range(0..hot.len().max(1))) {
                        Some(&(from, to)) if case % 2 == 0 && to > from => rng.random_range(from..to),
                        _ => rng.random_range(0..bytes.len()),
                    };
                    (at, rng.random_range(1..=255u8))
                })
                .collect()
        })
        .collect()
}

/// Runs every truncation and every flip case of `original` and reports the cases that failed.
fn walk(original: &Path, profile: &Profile, stride: usize, hot: &[(usize, usize)], flip_cases: usize) {
    let bytes = std::fs::read(original).expect("read");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(original.file_name().expect("file name"));
    let mut failures = Vec::new();
    let cuts = truncations(&bytes, stride);
    for &cut in &cuts {
        std::fs::write(&path, &bytes[..cut]).unwrap();
        if let Some(why) = run_case(&path, profile) {
            failures.push(format!("truncated to {cut} bytes: {why}"));
        }
    }
    let cases = flips(&bytes, hot, flip_cases, 0x5eed ^ bytes.len() as u64);
    for (i, case) in cases.iter().enumerate() {
        let mut damaged = bytes.clone();
        for &(at, xor) in case {
            damaged[at] ^= xor;
        }
        std::fs::write(&path, &damaged).unwrap();
        if let Some(why) = run_case(&path, profile) {
            failures.push(format!("flip case {i} {case:?}: {why}"));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases of {} failed:\n{}",
        failures.len(),
        cuts.len() + cases.len(),
        original.display(),
        failures.join("\n")
    );
}

/// Byte ranges of the MCAP's chunk records, from its summary.
fn mcap_chunks(bytes: &[u8]) -> Vec<(usize, usize)> {
    let summary = mcap::Summary::read(bytes).expect("summary").expect("indexed");
    summary
        .chunk_indexes
        .iter()
        .map(|c| (c.chunk_start_offset as usize + 60, (c.chunk_start_offset + c.chunk_length) as usize))
        .collect()
}

/// Byte ranges from each bag chunk header to the next (its compressed data and index data).
fn bag_chunks(bytes: &[u8]) -> Vec<(usize, usize)> {
    let starts: Vec<usize> =
        bytes.windows(12).enumerate().filter(|(_, w)| *w == b"compression=").map(|(i, _)| i + 30).collect();
    starts.iter().zip(starts.iter().skip(1).chain([&bytes.len()])).map(|(a, b)| (*a, *b)).collect()
}

#[test]
fn a_written_mcap_survives_every_truncation_and_random_flips() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("drive.mcap");
    write_mcap(&path, drive(), Some(mcap::Compression::Zstd));
    let bytes = std::fs::read(&path).unwrap();
    let (_, a) = analyze_file(&path, &husky(), &mut |_| {}).expect("the undamaged file reads");
    assert!(a.ticks().warnings.is_empty(), "{:?}", a.ticks().warnings);
    assert!(a.len() >= 8);
    walk(&path, &husky(), bytes.len() / STRIDED, &mcap_chunks(&bytes), FLIPS);
}

#[test]
fn the_real_bag_survives_every_truncation_and_random_flips() {
    let Some(path) = shared("jackal_imu_odom.bag") else { return };
    let bytes = std::fs::read(&path).unwrap();
    walk(&path, &jackal(), bytes.len() / STRIDED, &bag_chunks(&bytes), FLIPS);
}

#[test]
fn the_real_ros1_mcap_survives_every_truncation_and_random_flips() {
    let Some(path) = shared("jackal_imu_odom_ros1.mcap") else { return };
    let bytes = std::fs::read(&path).unwrap();
    walk(&path, &jackal(), bytes.len() / STRIDED, &mcap_chunks(&bytes), FLIPS);
}

// ---- one case each ----

fn analyse(path: &Path) -> Result<(RecordingInfo, Analysis), robot_vitals::analysis::AnalyseError> {
    analyze_file(path, &husky(), &mut |_| {})
}

fn error_text(path: &Path) -> String {
    match analyse(path) {
        Ok(_) => panic!("{} analysed", path.display()),
        Err(e) => e.to_string(),
    }
}

#[test]
fn an_empty_file_a_wrong_magic_and_a_directory_with_no_bag_are_clean_errors() {
    let dir = tempfile::tempdir().unwrap();
    let empty = dir.path().join("empty.mcap");
    std::fs::write(&empty, b"").unwrap();
    assert_error_says(&empty, "empty.mcap", "empty file");

    let wrong = dir.path().join("wrong.bag");
    std::fs::write(&wrong, b"#ROSBAG V1.2\nthis is no bag of format 2.0").unwrap();
    assert_error_says(&wrong, "wrong.bag", "neither");

    let no_bag = dir.path().join("no_bag");
    std::fs::create_dir(&no_bag).unwrap();
    std::fs::write(no_bag.join("notes.txt"), b"not a recording").unwrap();
    assert_error_says(&no_bag, "no_bag", "no bag");

    let bag_header_only = dir.path().join("header_only.bag");
    std::fs::write(&bag_header_only, b"#ROSBAG V2.0\n").unwrap();
    assert_error_says(&bag_header_only, "header_only.bag", "corrupt");
}

/// Asserts that the error for `path` names `name` and says `what`.
fn assert_error_says(path: &Path, name: &str, what: &str) {
    let e = error_text(path);
    assert!(e.contains(name) && e.contains(what), "{e}");
}

#[test]
fn a_chunk_whose_crc_fails_is_skipped_with_a_warning_and_the_other_chunks_are_read() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("crc.mcap");
    // Uncompressed chunks, so that the flipped byte decompresses and only the CRC can tell.
    write_mcap(&path, drive(), None);
    let mut bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    assert!(summary.chunk_indexes.len() >= 4);
    let victim = &summary.chunk_indexes[2];
    let start_s = victim.message_start_time as f64 * 1e-9;
    // Inside the chunk's records, well past its header: a byte of some message's payload.
    let at = (victim.chunk_start_offset + victim.chunk_length / 2) as usize;
    bytes[at] ^= 0x01;
    std::fs::write(&path, &bytes).unwrap();

    let mut rec = robot_vitals::recording::open(&path).unwrap();
    let mut n = 0;
    let outcome = rec.read(&["/odometry/filtered", "/imu/data"], &mut |_| n += 1).unwrap();
    assert_eq!(outcome.warnings.len(), 1, "{:?}", outcome.warnings);
    let w = &outcome.warnings[0];
    assert_eq!(w.file, path);
    assert!(w.message.contains("damaged chunk") && w.message.to_lowercase().contains("crc"), "{w}");
    assert_eq!(w.time_s, Some(start_s));
    assert!(n > 150 && n < 300, "{n} messages from the other chunks");

    let (_, a) = analyse(&path).expect("the other chunks analyse");
    assert!(a.ticks().warnings.iter().any(|w| w.message.contains("damaged chunk")));
}

/// The warning about `topic`, which must exist.
fn warning_on<'a>(warnings: &'a [Warning], topic: &str) -> &'a Warning {
    warnings
        .iter()
        .find(|w| w.topic.as_deref() == Some(topic))
        .unwrap_or_else(|| panic!("no warning on {topic}: {warnings:?}"))
}

#[test]
fn a_message_shorter_than_its_type_is_a_warning_naming_topic_and_time() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("short.mcap");
    let mut messages = drive();
    let t_bad = T0_NS + 3_000_000_000 + 10_000_000;
    let mut short = odom("/odometry/filtered", t_bad, 1.0);
    short.data.truncate(short.data.len() / 2);
    messages.push(short);
    write_mcap(&path, messages, Some(mcap::Compression::Lz4));
    let (_, a) = analyse(&path).expect("the rest analyses");
    let w = warning_on(&a.ticks().warnings, "/odometry/filtered");
    assert!(w.message.contains("1 message(s) skipped") && w.message.contains("shorter than its type"), "{w}");
    assert_eq!(w.time_s, Some(t_bad as f64 * 1e-9));
    let text = w.to_string();
    assert!(
        text.contains("short.mcap") && text.contains("/odometry/filtered") && text.contains("t = "),
        "{text}"
    );
}

#[test]
fn a_scan_claiming_four_billion_ranges_fails_fast_without_allocating_them() {
    let t = T0_NS + 5_000_000_000 + 20_000_000;
    let mut cdr = encode_cdr(&scan_message::<Cdr>(t, 90));
    // The ranges' length follows the CDR header (4), stamp (8), frame id (4 + "odom\0", padded
    // to 12) and seven floats (28): at byte 52.
    assert_eq!(&cdr[52..56], &90u32.to_le_bytes());
    cdr[52..56].copy_from_slice(&u32::MAX.to_le_bytes());
    let mut ros1 = messages::encode_ros1(&scan_message::<Ros1>(t, 90));
    // ROS 1: header (12 + 4 + 4), seven floats: at byte 48.
    assert_eq!(&ros1[48..52], &90u32.to_le_bytes());
    ros1[48..52].copy_from_slice(&u32::MAX.to_le_bytes());
    for (encoding, bytes) in [(Encoding::Cdr, &cdr), (Encoding::Ros1, &ros1)] {
        let started = Instant::now();
        let (result, largest) = largest_allocation(|| messages::decode(RosType::LaserScan, encoding, bytes));
        assert!(result.is_err(), "{encoding:?}");
        assert!(largest < 1 << 20, "{encoding:?}: an allocation of {largest} bytes");
        assert!(started.elapsed() < Duration::from_secs(1), "{encoding:?}: {:?}", started.elapsed());
    }

    // Through the whole analysis: a warning on the scan topic, the rest analysed.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("huge_scan.mcap");
    let mut messages = drive();
    messages.push(Message::new("/front/scan", "sensor_msgs/msg/LaserScan", t, cdr));
    write_mcap(&path, messages, Some(mcap::Compression::Zstd));
    let (result, largest) = largest_allocation(|| analyse(&path));
    let (_, a) = result.expect("the rest analyses");
    assert!(largest < 64 << 20, "an allocation of {largest} bytes");
    let w = warning_on(&a.ticks().warnings, "/front/scan");
    assert!(w.message.contains("skipped"), "{w}");
    assert_eq!(w.time_s, Some(t as f64 * 1e-9));
}

#[test]
fn a_goal_at_nan_is_a_warning_and_the_analysis_goes_on() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("nan_goal.mcap");
    let mut messages = drive();
    let t_nan = T0_NS + 2_000_000_000;
    messages.push(goal(t_nan, f64::NAN, 0.0));
    write_mcap(&path, messages, Some(mcap::Compression::Zstd));
    let (_, a) = analyse(&path).expect("analyses");
    let w = warning_on(&a.ticks().warnings, "/move_base_simple/goal");
    assert!(w.message.contains("non-finite"), "{w}");
    assert_eq!(w.time_s, Some(t_nan as f64 * 1e-9));
    // The first goal holds: no tick's goal is NaN.
    assert!(a.ticks().goal.iter().flatten().all(|g| g[0] == 4.0 && g[1] == 0.4));

    // The only goal at NaN: no usable goal message, and still an analysis (goal progress unobserved).
    let path = dir.path().join("only_nan_goal.mcap");
    let mut messages: Vec<Msg> = drive().into_iter().filter(|m| !m.topic.contains("goal")).collect();
    messages.push(goal(T0_NS, f64::NAN, f64::NAN));
    write_mcap(&path, messages, Some(mcap::Compression::Zstd));
    let (_, a) = analyse(&path).expect("analyses");
    assert!(!a.is_empty());
    warning_on(&a.ticks().warnings, "/move_base_simple/goal");
}

#[test]
fn a_log_time_that_jumps_decades_ahead_gives_a_bounded_grid_and_a_warning() {
    // A well-formed file (valid CRCs) whose clock jumps: nothing but the grid's length can tell.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("jump.mcap");
    let mut messages = drive();
    let t_jump = T0_NS + 20 * 365 * 86_400 * 1_000_000_000;
    messages.push(imu(t_jump, 9.81));
    write_mcap(&path, messages, None);
    let started = Instant::now();
    let (_, a) = analyse(&path).expect("analyses");
    assert!(started.elapsed() < Duration::from_secs(60), "{:?}", started.elapsed());
    assert!(a.ticks().len() <= robot_vitals::sampling::MAX_TICKS);
    let w = a.ticks().warnings.iter().find(|w| w.message.contains("limit")).expect("a warning on the grid");
    assert_eq!(w.time_s, Some(t_jump as f64 * 1e-9));
}

/// An MCAP record: opcode, u64 length, body.
fn mcap_record(opcode: u8, body: &[u8]) -> Vec<u8> {
    let mut out = vec![opcode];
    out.extend_from_slice(&(body.len() as u64).to_le_bytes());
    out.extend_from_slice(body);
    out
}

#[test]
fn an_mcap_string_claiming_gigabytes_is_refused_without_allocating_it() {
    // Found by `cargo fuzz run read_mcap` (fuzz/README.md): `mcap` parses records with `binrw`,
    // which reserved a string's claimed length before reading it, so a corrupt u32 in a header's
    // profile, a schema's name or a channel's topic asked for up to 4 GiB and aborted.
    let huge = u32::MAX.to_le_bytes();
    let magic = b"\x89MCAP0\r\n";
    let dir = tempfile::tempdir().unwrap();
    let mut cases: Vec<(&str, Vec<u8>)> = Vec::new();
    // The fuzzer's case: a header record whose profile claims 0x72727272 bytes.
    let mut header = 0x7272_7272u32.to_le_bytes().to_vec();
    header.extend_from_slice(&[b'r'; 64]);
    cases.push(("header.mcap", [&magic[..], &mcap_record(0x01, &header)].concat()));
    // A schema's name, then a channel's topic, in an unindexed file read by the linear pass.
    let schema = [&1u16.to_le_bytes()[..], &huge, b"nav_msgs/msg/Odometry"].concat();
    cases.push(("schema.mcap", [&magic[..], &mcap_record(0x03, &schema)].concat()));
    let channel =
        [&1u16.to_le_bytes()[..], &0u16.to_le_bytes(), &5u32.to_le_bytes(), b"/odom", &huge].concat();
    cases.push(("channel.mcap", [&magic[..], &mcap_record(0x04, &channel)].concat()));
    // The same channel in the summary of an indexed file: the topic's length of the first
    // channel record after the summary start.
    let indexed = dir.path().join("indexed.mcap");
    write_mcap(&indexed, drive(), Some(mcap::Compression::Zstd));
    let mut bytes = std::fs::read(&indexed).unwrap();
    let footer = bytes.len() - 8 - 29;
    let summary_start = u64::from_le_bytes(bytes[footer + 9..footer + 17].try_into().unwrap()) as usize;
    let mut pos = summary_start;
    while bytes[pos] != 0x04 {
        pos += 9 + u64::from_le_bytes(bytes[pos + 1..pos + 9].try_into().unwrap()) as usize;
    }
    bytes[pos + 13..pos + 17].copy_from_slice(&huge);
    cases.push(("summary.mcap", bytes));

    for (name, bytes) in cases {
        let path = dir.path().join(name);
        std::fs::write(&path, &bytes).unwrap();
        let (result, largest) = largest_allocation(|| run_case(&path, &husky()));
        assert_eq!(result, None, "{name}");
        assert!(largest < 64 << 20, "{name}: an allocation of {largest} bytes");
    }
    // The damaged summary is not used: the file is read front to back, in full.
    let (_, a) = analyse(&dir.path().join("summary.mcap")).expect("read without its summary");
    assert!(a.len() >= 8);
}

#[test]
fn an_unindexed_mcap_whose_chunk_holds_a_record_longer_than_itself_stops_with_a_warning() {
    // Found by `cargo fuzz run read_mcap`: `mcap`'s linear reader subtracted such a record's
    // length from the bytes left in an uncompressed chunk, and overflowed (a panic in debug
    // builds). The file is the written one cut after its third chunk, so it has no summary and
    // is read front to back; the first chunk's first record then claims a megabyte.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("long_record.mcap");
    write_mcap(&path, drive(), None);
    let bytes = std::fs::read(&path).unwrap();
    let chunks = mcap::Summary::read(&bytes).unwrap().unwrap().chunk_indexes;
    let third = &chunks[2];
    let whole = bytes[..(third.chunk_start_offset + third.chunk_length) as usize].to_vec();
    let read = |bytes: &[u8]| {
        std::fs::write(&path, bytes).unwrap();
        let mut rec = robot_vitals::recording::open(&path).expect("opens");
        let mut n = 0;
        let outcome = rec.read(&["/odometry/filtered", "/imu/data"], &mut |_| n += 1).expect("reads");
        (n, outcome.warnings)
    };
    let (all, warnings) = read(&whole);
    assert!(all > 0 && warnings.len() == 1, "{all} {warnings:?}");

    // Opcode, length, then start and end time, uncompressed size, CRC, compression "", size.
    let first_record = chunks[0].chunk_start_offset as usize + 9 + 8 * 3 + 4 + 4 + 8;
    let mut damaged = whole.clone();
    damaged[first_record + 1..first_record + 9].copy_from_slice(&1_000_000u64.to_le_bytes());
    // CRC 0 (none), as the fuzzer's case had: else the CRC would tell first.
    let crc = chunks[0].chunk_start_offset as usize + 9 + 8 * 3;
    damaged[crc..crc + 4].fill(0);
    std::fs::write(&path, &damaged).unwrap();
    let (result, largest) = largest_allocation(|| run_case(&path, &husky()));
    assert_eq!(result, None);
    assert!(largest < 64 << 20, "an allocation of {largest} bytes");
    // Nothing was learnt before the damage: a clean error that says what is wrong.
    let e = robot_vitals::recording::open(&path).err().expect("an error");
    assert!(e.to_string().contains("a record of 1000000 bytes"), "{e}");

    // Cut inside the third chunk: the first two are read whole, and the third up to the cut.
    let cut = (third.chunk_start_offset + third.chunk_length / 2) as usize;
    let (n, warnings) = read(&whole[..cut]);
    assert!(n < all && n > all / 2, "{n} of {all}");
    assert!(warnings[0].message.contains("cut short"), "{warnings:?}");
}
