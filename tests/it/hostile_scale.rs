//! Hostile input at scale (issue 23): each case of `hostile_files` run through the binary as a
//! user runs it, with its bound. A case must end within [`LIMIT`] (the 20 s; a case past
//! it is killed and fails) with exit 1 and a message that names what is wrong, or exit 0, and
//! its peak resident memory (the child's `ru_maxrss`) must stay under [`MEMORY_BYTES`]. Where
//! the bound is about what one read holds, the read is also run in this process and its peak
//! heap measured by the test binary's counting allocator (`common::alloc`), under a rayon pool
//! of 16 threads: the budget does not grow with the cores. Each test runs alone in a process of
//! its own (`common::run_alone!`), so that the heap and what its children inherit are its own.
//!
//! The measurements, for comparison: 5.6 GB and an abort (40 chunk infos for one
//! chunk), 1.07 GB on 2 cores and about 16 GiB on 16 (16 chunks of 256 MiB), 43 s for 4 000
//! entries of one chunk, past 20 s for 65 535 channels, 80 000 connections, 100 000 topics,
//! a 100 000-line manifest, two links to `.`; forever for a FIFO.

#![cfg(unix)]
// `wait4` gives a child's peak memory, and a `pre_exec` hook makes the spawn a fork (see `run`).
#![allow(unsafe_code)]

use crate::common;
use crate::hostile_files;

use crate::common::alloc::peak_heap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use hostile_files as cases;
use hostile_files::MIB;
use robot_vitals::profile::Profile;

/// The time limit for every row.
const LIMIT: Duration = Duration::from_secs(20);

/// The memory bound for every row, bytes.
const MEMORY_BYTES: u64 = 500_000_000;

/// One case at a time: the heap's peak is the whole process's, and the cases are large. Taken
/// before `run_alone!`, so that the parent holds it while the case's own process runs.
static SERIAL: Mutex<()> = Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

/// Reads every topic of the recording at `path` on a pool of 16 threads, as a 16-core machine
/// would: the messages delivered, and the peak heap of the open and the read.
fn read_on_16_threads(path: &Path) -> (u64, usize) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(16).build().expect("pool");
    let (n, peak) = peak_heap(|| {
        pool.install(|| {
            let mut rec = robot_vitals::recording::open(path).expect("opens");
            let topics: Vec<String> = rec.info().topics.iter().map(|t| t.name.clone()).collect();
            let topics: Vec<&str> = topics.iter().map(String::as_str).collect();
            rec.read(&topics, &mut |_| {}).expect("reads").messages
        })
    });
    (n, peak)
}

// ---- the binary, bounded ----

/// How a run of the binary ended.
#[derive(Debug)]
struct Run {
    /// The exit code; `None` when killed (past [`LIMIT`]) or ended by a signal.
    code: Option<i32>,
    stdout: String,
    stderr: String,
    /// Peak resident memory, bytes.
    max_rss_bytes: u64,
    elapsed: Duration,
}

/// Runs the binary with `args` (and `env`), killed at [`LIMIT`]; its peak memory from
/// `wait4`.
///
/// Linux counts in a child's `ru_maxrss` the memory of what it was before `exec`: with the
/// `vfork` that `Command` uses by default, this test process's own peak (the in-process reads
/// hold 256 MiB). A `pre_exec` hook makes it `fork`, whose copy counts only what this process
/// holds at the spawn; so the figure is an upper bound of the binary's own peak, and a tight
/// one, since that is little.
fn run(args: &[&std::ffi::OsStr], env: &[(&str, &Path)]) -> Run {
    use std::os::unix::process::CommandExt;
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_robot-vitals"));
    cmd.args(args).stdin(Stdio::null()).stdout(Stdio::piped()).stderr(Stdio::piped());
    // SAFETY: the hook does nothing, so it is async-signal-safe.
    unsafe {
        cmd.pre_exec(|| Ok(()));
    }
    for (k, v) in env {
        cmd.env(k, v);
    }
    let started = Instant::now();
    #[allow(clippy::zombie_processes, reason = "reaped by the wait4 below, which gives its rusage")]
    let mut child = cmd.spawn().expect("spawn the binary");
    let pipe = |mut r: Box<dyn std::io::Read + Send>| {
        std::thread::spawn(move || {
            let mut s = String::new();
            let _ = r.read_to_string(&mut s);
            s
        })
    };
    let out = pipe(Box::new(child.stdout.take().expect("stdout")));
    let err = pipe(Box::new(child.stderr.take().expect("stderr")));
    let pid = child.id() as libc::pid_t;
    let mut status = 0;
    // SAFETY: a zeroed rusage is a valid value for wait4 to fill.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let mut killed = false;
    loop {
        // SAFETY: `pid` is our child, not yet reaped; status and usage are valid pointers.
        let r = unsafe { libc::wait4(pid, &mut status, libc::WNOHANG, &mut usage) };
        if r == pid {
            break;
        }
        assert!(r == 0, "wait4: {}", std::io::Error::last_os_error());
        if started.elapsed() > LIMIT && !killed {
            let _ = child.kill();
            killed = true;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let elapsed = started.elapsed();
    let code = (!killed && libc::WIFEXITED(status)).then(|| libc::WEXITSTATUS(status));
    Run {
        code,
        stdout: out.join().unwrap_or_default(),
        stderr: err.join().unwrap_or_default(),
        max_rss_bytes: usage.ru_maxrss as u64 * 1024,
        elapsed,
    }
}

fn os<P: AsRef<std::ffi::OsStr> + ?Sized>(p: &P) -> &std::ffi::OsStr {
    p.as_ref()
}

/// Asserts the run's bounds: its exit code, time and memory; and that stderr says `says`.
fn assert_bounded(what: &str, r: &Run, code: i32, says: &[&str]) {
    assert_eq!(r.code, Some(code), "{what}: {r:?}");
    assert!(r.elapsed < LIMIT, "{what}: {:?}", r.elapsed);
    assert!(r.max_rss_bytes < MEMORY_BYTES, "{what}: {} bytes resident", r.max_rss_bytes);
    for s in says {
        assert!(r.stderr.contains(s) || r.stdout.contains(s), "{what}: no `{s}` in {r:?}");
    }
    eprintln!(
        "{what}: exit {code} in {:.2} s, {:.0} MB resident",
        r.elapsed.as_secs_f64(),
        r.max_rss_bytes as f64 / 1e6
    );
}

fn analyze(path: &Path) -> Run {
    run(&[os("analyze"), path.as_os_str()], &[])
}

// ---- the cases ----

#[test]
fn forty_chunk_infos_for_one_256_mib_chunk_decompress_it_once() {
    let _one = serial();
    common::run_alone!(forty_chunk_infos_for_one_256_mib_chunk_decompress_it_once);
    let dir = tempfile::tempdir().unwrap();
    let bag = cases::bag_repeated_chunk_infos(dir.path(), 256 * MIB, 40);
    assert!(std::fs::metadata(&bag).unwrap().len() < 2_000_000, "small on disk");
    let r = analyze(&bag);
    assert_bounded("40 chunk infos", &r, 0, &["20 ticks"]);
    // Once, not forty times: the read holds about one decompressed chunk.
    let (messages, peak) = read_on_16_threads(&bag);
    assert_eq!(messages, 21, "20 odometry messages and the camera's, each once");
    assert!(peak < 300 * MIB, "{peak} bytes of heap");
}

#[test]
fn bag_chunks_overlapping_in_time_past_the_budget_are_skipped_with_a_warning() {
    let _one = serial();
    common::run_alone!(bag_chunks_overlapping_in_time_past_the_budget_are_skipped_with_a_warning);
    let dir = tempfile::tempdir().unwrap();
    // Three chunks of 200 MiB of wanted messages, each overlapping the next in time: merged in
    // order, they would all be held at once.
    let bag = cases::bag_overlapping_chunks(dir.path(), 3, 200 * MIB);
    let r = analyze(&bag);
    assert_bounded("overlapping chunks", &r, 0, &["skipped the chunk at byte", "do not fit beside"]);
    let (messages, peak) = read_on_16_threads(&bag);
    assert!((11..33).contains(&messages), "{messages}: the first chunk's, not every chunk's");
    assert!(peak < 256 * MIB, "{peak} bytes of heap");
}

#[test]
fn sixteen_chunks_of_256_mib_are_held_within_the_budget_whatever_the_cores() {
    let _one = serial();
    common::run_alone!(sixteen_chunks_of_256_mib_are_held_within_the_budget_whatever_the_cores);
    let dir = tempfile::tempdir().unwrap();
    let path = cases::mcap_large_chunks(dir.path(), 16, 256 * MIB);
    assert!(std::fs::metadata(&path).unwrap().len() < 200_000, "small on disk");
    let r = analyze(&path);
    assert_bounded("16 chunks of 256 MiB", &r, 0, &["16 ticks"]);
    let (messages, peak) = read_on_16_threads(&path);
    assert_eq!(messages, 16);
    // HELD_CHUNK_BYTES (256 MiB) and what the decompressors keep beside it; 2 × 16 cores × 2
    // chunks would be 16 GiB.
    let budget = robot_vitals::recording::budget::HELD_CHUNK_BYTES as usize;
    assert!(peak < budget + 32 * MIB, "{peak} bytes of heap");
}

#[test]
fn one_chunk_listed_twenty_thousand_times_is_decompressed_once() {
    let _one = serial();
    common::run_alone!(one_chunk_listed_twenty_thousand_times_is_decompressed_once);
    let dir = tempfile::tempdir().unwrap();
    let path = cases::mcap_repeated_chunk(dir.path(), 10 * MIB, 20_000);
    let r = analyze(&path);
    assert_bounded("20 000 entries", &r, 0, &["20 ticks", "19999 chunk(s) again", "each chunk is read once"]);
    let (messages, _) = read_on_16_threads(&path);
    assert_eq!(messages, 20, "each message once");
}

#[test]
fn topics_are_merged_by_hash_map_and_refused_past_the_bound() {
    let _one = serial();
    common::run_alone!(topics_are_merged_by_hash_map_and_refused_past_the_bound);
    let dir = tempfile::tempdir().unwrap();
    let max = robot_vitals::recording::budget::MAX_TOPICS;
    let r = analyze(&cases::mcap_many_channels(dir.path(), u16::MAX));
    assert_bounded("65 535 MCAP channels", &r, 0, &["20 ticks"]);
    let r = run(&[os("inspect"), cases::mcap_many_channels(dir.path(), u16::MAX).as_os_str()], &[]);
    assert_bounded("inspect of 65 535 channels", &r, 0, &["/topic_65535"]);
    let r = analyze(&cases::bag_many_connections(dir.path(), 80_000));
    assert_bounded(
        "80 000 bag connections",
        &r,
        1,
        &["many_connections.bag", &format!("more than {max} connections")],
    );
    let r = analyze(&cases::db3_many_topics(dir.path(), 100_000));
    assert_bounded("100 000 .db3 topics", &r, 1, &["topics_100000.db3", &format!("more than {max} topics")]);
    // Below the bound, as fast: 40 000 topics took 16 s through the linear merge.
    let r = analyze(&cases::db3_many_topics(dir.path(), 60_000));
    assert_bounded("60 000 .db3 topics", &r, 0, &["20 ticks"]);
}

#[test]
fn a_manifest_of_100000_lines_is_listed_in_linear_time_on_every_shard() {
    let _one = serial();
    common::run_alone!(a_manifest_of_100000_lines_is_listed_in_linear_time_on_every_shard);
    let dir = tempfile::tempdir().unwrap();
    let manifest = cases::manifest(dir.path(), 100_000);
    let out = dir.path().join("results");
    let r = run(
        &[
            os("batch"),
            os("--manifest"),
            manifest.as_os_str(),
            os("--shard"),
            os("0/1000"),
            os("--out"),
            out.as_os_str(),
        ],
        &[],
    );
    assert_bounded("100 000-line manifest", &r, 0, &["of 100000 recordings"]);
}

#[test]
fn links_to_dot_and_fifos_neither_loop_nor_block_a_walk() {
    let _one = serial();
    common::run_alone!(links_to_dot_and_fifos_neither_loop_nor_block_a_walk);
    let dir = tempfile::tempdir().unwrap();
    let exp = cases::symlink_loops(dir.path());
    let fifo = cases::fifo(&exp.join("x.mcap"));
    let r = run(&[os("batch"), exp.as_os_str()], &[]);
    assert_bounded("two links to . and a FIFO", &r, 0, &["analysed 1 of 1 recordings"]);
    assert!(!r.stdout.contains("x.mcap") && !r.stdout.contains("loops/a/"), "{}", r.stdout);
    // Named directly, the FIFO is refused without blocking its open.
    let r = analyze(&fifo);
    assert_bounded("a FIFO named x.mcap", &r, 1, &["x.mcap", "a FIFO, not a regular file"]);
    // And listed by a rosbag2 directory.
    let bag = cases::rosbag2_listing(dir.path(), "fifo_bag", "pipe.mcap");
    cases::fifo(&bag.join("pipe.mcap"));
    let r = analyze(&bag);
    assert_bounded("a FIFO in metadata.yaml", &r, 1, &["pipe.mcap", "a FIFO"]);
}

#[test]
fn metadata_yaml_may_name_only_files_inside_its_directory() {
    let _one = serial();
    common::run_alone!(metadata_yaml_may_name_only_files_inside_its_directory);
    let dir = tempfile::tempdir().unwrap();
    let outside = cases::mcap_named(dir.path(), "x.mcap", cases::ODOM);
    std::fs::create_dir(dir.path().join("deep")).unwrap();
    for (name, listed) in
        [("deep/up", "../../x.mcap".to_owned()), ("absolute", outside.display().to_string())]
    {
        let bag = cases::rosbag2_listing(dir.path(), name, &listed);
        let r = analyze(&bag);
        assert_bounded(name, &r, 1, &[&listed, "only files inside the bag's directory are read"]);
    }
}

#[test]
fn a_db3_zstd_listed_forty_times_is_copied_once_and_leaves_no_copy_behind() {
    let _one = serial();
    common::run_alone!(a_db3_zstd_listed_forty_times_is_copied_once_and_leaves_no_copy_behind);
    let dir = tempfile::tempdir().unwrap();
    let bag = cases::db3_zstd_listed(dir.path(), 40);
    let tmp = dir.path().join("tmp");
    std::fs::create_dir(&tmp).unwrap();
    let r = run(&[os("analyze"), bag.as_os_str()], &[("TMPDIR", &tmp)]);
    assert_bounded("a .db3.zstd listed 40 times", &r, 0, &["20 ticks"]);
    assert_eq!(std::fs::read_dir(&tmp).unwrap().count(), 0, "nothing left in TMPDIR");
    // Read once: the counts are the file's, not forty times them.
    let rec = robot_vitals::recording::open(&bag).expect("opens");
    assert_eq!(rec.info().topics[0].message_count, Some(1000));
    let one = std::fs::metadata(bag.join("listed_0.db3.zstd")).unwrap().len();
    assert_eq!(rec.info().size_bytes, one);
    // While the recording is open, it holds one copy, open and already without a name: what this
    // process has open under a `robot-vitals-` name is one file, deleted.
    #[cfg(target_os = "linux")]
    {
        let copies: Vec<String> = std::fs::read_dir("/proc/self/fd")
            .unwrap()
            .filter_map(|e| std::fs::read_link(e.ok()?.path()).ok())
            .map(|t| t.to_string_lossy().into_owned())
            .filter(|t| t.contains("robot-vitals-"))
            .collect();
        assert!(!copies.is_empty(), "no copy open");
        assert!(copies.iter().all(|t| t.ends_with(" (deleted)")), "{copies:?}");
        let distinct: std::collections::BTreeSet<&String> = copies.iter().collect();
        assert_eq!(distinct.len(), 1, "one copy, not one per listing: {copies:?}");
    }
    drop(rec);
}

#[test]
fn batch_reduce_of_a_partition_claiming_4e9_shards_is_refused_at_once() {
    let _one = serial();
    common::run_alone!(batch_reduce_of_a_partition_claiming_4e9_shards_is_refused_at_once);
    let dir = tempfile::tempdir().unwrap();
    let results = cases::huge_partition(dir.path());
    let r = run(&[os("batch"), os("reduce"), results.as_os_str()], &[]);
    assert_bounded("shard=0-of-4000000000", &r, 1, &["shard=0-of-4000000000", "not a shard partition"]);
}

#[test]
fn log_times_near_u64_max_give_their_grid_and_a_rate_of_1e_300_is_refused() {
    let _one = serial();
    common::run_alone!(log_times_near_u64_max_give_their_grid_and_a_rate_of_1e_300_is_refused);
    let dir = tempfile::tempdir().unwrap();
    // 20 s of data, 20 ticks: the tick after the last would pass u64::MAX, and ends the grid.
    let r = analyze(&cases::mcap_times_near_max(dir.path()));
    assert_bounded("log times near u64::MAX", &r, 0, &["20 ticks"]);
    let profile = cases::profile_rate(dir.path());
    let path = cases::mcap_named(dir.path(), "drive.mcap", cases::ODOM);
    let r = run(&[os("analyze"), path.as_os_str(), os("--profile"), profile.as_os_str()], &[]);
    assert_bounded("rate_hz: 1e-300", &r, 1, &["slow.yaml", "sampling.rate_hz", "[0.01, 1000]"]);
    // Past the profile check (a profile built in code), the grid stays bounded: no wrap.
    let mut p = Profile::built_in("husky").unwrap();
    p.sampling.rate_hz = 1e-300;
    let (_, a) = robot_vitals::analysis::analyze_file(&path, &p, &mut |_| {}).expect("analyses");
    assert!(a.len() <= 2, "{} ticks from 20 s", a.len());
}

#[test]
fn scans_of_ten_million_beams_analyse_within_the_bounds_with_either_laser_estimator() {
    // The bounds are the release binary's; unoptimised, 30 million beams take longer
    // than 20 s to decode alone.
    if cfg!(debug_assertions) {
        eprintln!("skipped: a debug build; the bounds are measured with `cargo test --release`");
        return;
    }
    let _one = serial();
    common::run_alone!(scans_of_ten_million_beams_analyse_within_the_bounds_with_either_laser_estimator);
    let dir = tempfile::tempdir().unwrap();
    let path = cases::mcap_huge_scans(dir.path(), 10_000_000);
    // The range image (the default), then the Cartesian image at the largest side a profile
    // may ask (10 000 px: a 12.5 MB bitmap, not a 100-million-pixel image).
    let r = analyze(&path);
    assert_bounded("10 M beams, range image", &r, 0, &["laser_noise"]);
    let profile = cases::profile_largest_image(dir.path());
    let r = run(&[os("analyze"), path.as_os_str(), os("--profile"), profile.as_os_str()], &[]);
    assert_bounded("10 M beams, 10 000 px Cartesian image", &r, 0, &["laser_noise"]);
}

#[test]
fn an_export_into_the_bag_it_copies_is_refused_and_the_bag_kept() {
    let _one = serial();
    common::run_alone!(an_export_into_the_bag_it_copies_is_refused_and_the_bag_kept);
    let dir = tempfile::tempdir().unwrap();
    let bag = cases::rosbag2_listing(dir.path(), "bag", "bag_0.mcap");
    let inside = bag.join("bag_0.mcap");
    let before = std::fs::read(&inside).unwrap();
    let r = run(&[os("analyze"), bag.as_os_str(), os("--out"), inside.as_os_str(), os("--with-input")], &[]);
    assert_bounded("--out bag/bag_0.mcap --with-input", &r, 2, &["bag_0.mcap", "inside the input"]);
    assert_eq!(std::fs::read(&inside).unwrap(), before, "the input is untouched");
}

#[test]
fn written_profiles_load_back_for_a_topic_with_del_and_a_file_name_with_newlines() {
    let _one = serial();
    common::run_alone!(written_profiles_load_back_for_a_topic_with_del_and_a_file_name_with_newlines);
    let dir = tempfile::tempdir().unwrap();
    let path = cases::mcap_named(dir.path(), "drive\nrobot:\n  name: injected\n.mcap", "/odom\x7f");
    let out = dir.path().join("written.yaml");
    let r = run(&[os("inspect"), path.as_os_str(), os("--write-profile"), out.as_os_str()], &[]);
    assert_bounded("inspect --write-profile", &r, 0, &["wrote"]);
    let p = Profile::from_file(&out)
        .unwrap_or_else(|e| panic!("{e}: {}", std::fs::read_to_string(&out).unwrap()));
    assert_eq!(p.topics.ekf_odometry.as_deref(), Some("/odom\x7f"));
    assert_ne!(p.robot.name, "injected");
    let text = std::fs::read_to_string(&out).unwrap();
    assert_eq!(text.lines().take_while(|l| l.starts_with('#')).count(), 2, "{text}");
}

/// For the report: the path of a case's file, so that the release binary can be measured on it
/// (`ROBOT_VITALS_HOSTILE_DIR=dir cargo test --test hostile_scale write_the_cases -- --ignored`).
#[test]
#[ignore = "writes the cases to $ROBOT_VITALS_HOSTILE_DIR for measuring another binary"]
fn write_the_cases() {
    common::run_alone!(write_the_cases);
    let Some(dir) = std::env::var_os("ROBOT_VITALS_HOSTILE_DIR").map(PathBuf::from) else { return };
    std::fs::create_dir_all(&dir).unwrap();
    cases::bag_repeated_chunk_infos(&dir, 256 * MIB, 40);
    cases::bag_overlapping_chunks(&dir, 3, 200 * MIB);
    cases::mcap_large_chunks(&dir, 16, 256 * MIB);
    cases::mcap_repeated_chunk(&dir, 10 * MIB, 20_000);
    cases::mcap_many_channels(&dir, u16::MAX);
    cases::bag_many_connections(&dir, 80_000);
    cases::db3_many_topics(&dir, 100_000);
    cases::db3_zstd_listed(&dir, 40);
    cases::manifest(&dir, 100_000);
    cases::symlink_loops(&dir);
    cases::huge_partition(&dir);
    cases::mcap_times_near_max(&dir);
    cases::profile_rate(&dir);
    cases::rosbag2_listing(&dir, "up", "../../x.mcap");
    cases::rosbag2_listing(&dir, "bag", "bag_0.mcap");
    cases::mcap_named(&dir, "drive\nrobot:\n  name: injected\n.mcap", "/odom\x7f");
}
