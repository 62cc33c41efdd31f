//! What each fuzz target (`fuzz/fuzz_targets/`) runs on its input, kept here so that
//! `cargo test` replays the committed seeds through the same entry points as libFuzzer does
//! (tests/it/fuzz_seeds.rs). An input may fail to read; it must never panic, hang or allocate a
//! size it claims, and what reads must keep what the readers promise, which the functions here
//! assert.
//!
//! The container readers read files by path, as the tool does: each entry point writes its
//! input under `dir`, a scratch directory the caller owns (one per process under libFuzzer, a
//! temporary one per test).

use std::path::Path;

use crate::analysis::analyze_file;
use crate::profile::Profile;
use crate::recording::{self, Decoded, Encoding, RosType, messages};

/// The five types the vitals read, in the order `decode_messages`'s selector picks them.
pub const TYPES: [RosType; 5] = [
    RosType::Odometry,
    RosType::Imu,
    RosType::LaserScan,
    RosType::PoseStamped,
    RosType::PoseWithCovarianceStamped,
];

/// `decode_messages`: the first byte picks the type (`% 5`, of [`TYPES`]) and the encoding
/// (`/ 5 % 2`: CDR, ROS 1), the rest is the payload. What decodes must be finite, and a scan
/// must have no more ranges than the payload has room for.
pub fn decode(data: &[u8]) {
    let Some((&selector, payload)) = data.split_first() else { return };
    let ty = TYPES[usize::from(selector % 5)];
    let encoding = if (selector / 5) % 2 == 0 { Encoding::Cdr } else { Encoding::Ros1 };
    if ty == RosType::Odometry {
        // What the sampler holds, and the heading it takes at a tick, are decode's.
        let lazy = messages::decode_odometry(encoding, payload).map(|p| p.pose2());
        let whole = messages::decode(ty, encoding, payload);
        match (&lazy, &whole) {
            (Ok(a), Ok(Decoded::Odometry(b))) => assert_eq!(a, b),
            (Err(a), Err(b)) => assert_eq!(a, b),
            _ => panic!("{lazy:?} against {whole:?}"),
        }
    }
    match messages::decode(ty, encoding, payload) {
        Ok(Decoded::Odometry(p) | Decoded::Pose(p)) => {
            assert!(p.x.is_finite() && p.y.is_finite() && p.yaw.is_finite(), "{p:?}");
        }
        Ok(Decoded::Imu { accel_z_m_per_s2 }) => assert!(accel_z_m_per_s2.is_finite()),
        Ok(Decoded::Scan(s)) => {
            assert!(
                s.ranges.len() * 4 <= payload.len(),
                "{} ranges in {} bytes",
                s.ranges.len(),
                payload.len()
            );
            assert!(s.angle_min.is_finite() && s.angle_increment.is_finite());
        }
        Err(_) => {}
    }
}

/// Reads the recording at `path` in full and analyses it with the husky profile: every topic
/// read, every message of a known type decoded; the count delivered must be the count said,
/// no payload larger than [`recording::MAX_RECORD_BYTES`], and with `sorted` (a format that
/// promises log-time order whatever the file says) no message older than the one before.
fn read_and_analyse(path: &Path, sorted: bool) -> Option<recording::RecordingInfo> {
    let husky = Profile::built_in("husky").expect("built-in husky");
    let mut info = None;
    if let Ok(mut rec) = recording::open(path) {
        info = Some(rec.info().clone());
        let topics: Vec<String> = rec.info().topics.iter().map(|t| t.name.clone()).collect();
        let topics: Vec<&str> = topics.iter().map(String::as_str).collect();
        let mut delivered = 0u64;
        let mut last = 0u64;
        let result = rec.read(&topics, &mut |m| {
            delivered += 1;
            assert!(m.data.len() <= recording::MAX_RECORD_BYTES, "{}", m.data.len());
            if sorted {
                assert!(m.log_time_ns >= last, "{} after {last}", m.log_time_ns);
            }
            last = m.log_time_ns;
            if let (Some(ty), Some(wire)) = (m.topic.ros_type(), m.topic.wire()) {
                let _ = messages::decode(ty, wire, m.data);
            }
        });
        if let Ok(outcome) = result {
            assert_eq!(outcome.messages, delivered);
        }
    }
    if let Ok((_, analysis)) = analyze_file(path, &husky, &mut |_| {}) {
        assert!(analysis.len() <= crate::sampling::MAX_TICKS);
    }
    info
}

/// `read_mcap`, `read_bag`, `read_db3`: `bytes` as a file `input.<extension>` in `dir`, read
/// and analysed (see `read_and_analyse`); its size must be what the recording says it read.
pub fn container(dir: &Path, bytes: &[u8], extension: &str, sorted: bool) {
    let path = dir.join(format!("input.{extension}"));
    std::fs::write(&path, bytes).expect("write the input");
    if let Some(info) = read_and_analyse(&path, sorted) {
        assert_eq!(info.size_bytes, bytes.len() as u64);
    }
}

/// The topic of the recording [`rosbag2`] puts beside the bag: a read that lists it read a
/// file outside the bag's directory.
pub const OUTSIDE_TOPIC: &str = "/outside_the_bag";

/// `read_rosbag2`: a rosbag2 directory. `bytes` is a `metadata.yaml` (its length first, a
/// little-endian `u16`), then a storage file, written as both `bag_0.mcap` and `bag_0.db3` in
/// `dir/bag/`; beside the directory lies an MCAP recording of [`OUTSIDE_TOPIC`], which no read
/// may list however the metadata names files, and no read may count its file twice.
pub fn rosbag2(dir: &Path, bytes: &[u8]) {
    let Some((len, rest)) = bytes.split_first_chunk::<2>() else { return };
    let len = usize::from(u16::from_le_bytes(*len)).min(rest.len());
    let (yaml, storage) = rest.split_at(len);
    let bag = dir.join("bag");
    let _ = std::fs::remove_dir_all(&bag);
    std::fs::create_dir_all(&bag).expect("bag directory");
    std::fs::write(bag.join("metadata.yaml"), yaml).expect("metadata.yaml");
    std::fs::write(bag.join("bag_0.mcap"), storage).expect("bag_0.mcap");
    std::fs::write(bag.join("bag_0.db3"), storage).expect("bag_0.db3");
    let outside = dir.join("outside.mcap");
    if !outside.exists() {
        let m = super::Message::new(OUTSIDE_TOPIC, "nav_msgs/msg/Odometry", 1, vec![0; 8]);
        let bytes = super::mcap::to_bytes(
            mcap::WriteOptions::new(),
            Encoding::Cdr,
            super::Schema::Placeholder(""),
            &[m],
        )
        .expect("the outside recording");
        std::fs::write(&outside, bytes).expect("outside.mcap");
    }
    if let Some(info) = read_and_analyse(&bag, false) {
        assert!(!info.topics.iter().any(|t| t.name == OUTSIDE_TOPIC), "a file outside the bag was read");
        // One of the two files can be read (the storage is one format), and once however
        // often it is listed.
        assert!(
            info.size_bytes <= storage.len() as u64,
            "{} bytes read of {}",
            info.size_bytes,
            storage.len()
        );
    }
}

/// `load_profile`: `bytes` as profile YAML. A profile that loads must write back (with the
/// input's first lines as its header comments) to YAML that loads to the same profile.
pub fn profile(bytes: &[u8]) {
    let Ok(text) = std::str::from_utf8(bytes) else { return };
    let Ok(profile) = Profile::from_yaml(text, Path::new("fuzz.yaml")) else { return };
    let header: Vec<String> = text.lines().take(3).map(str::to_owned).collect();
    let written = profile.to_yaml(&header);
    match Profile::from_yaml(&written, Path::new("written.yaml")) {
        Ok(back) => assert_eq!(back, profile.complete(), "{written}"),
        Err(e) => panic!("a written profile does not load: {e}\n{written}"),
    }
}

/// `read_faults`: `bytes` as a fault-window file. The windows read must be what the parser
/// promises: finite, 0 ≤ start ≤ end.
pub fn faults(bytes: &[u8]) {
    let Ok(text) = std::str::from_utf8(bytes) else { return };
    if let Ok(windows) = crate::faults::parse_fault_windows(text, Path::new("fuzz.faults.yaml")) {
        for (a, b) in windows {
            assert!(a.is_finite() && b.is_finite() && 0.0 <= a && a <= b, "[{a}, {b}]");
        }
    }
}
