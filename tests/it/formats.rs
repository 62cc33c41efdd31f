//! One drive, written by the test in every container and spelling the readers take, must read
//! as the same recording: single MCAP files (zstd and lz4 chunked, unchunked), a rosbag2
//! directory split into two MCAP files, an MCAP with ROS 1 payloads, a ROS 1 bag (written
//! by the test kit's bag 2.0 writer, laid out as `rosbag record` does), topic names without the leading slash and ROS 1 type
//! spellings in a CDR MCAP, and a goal published as `geometry_msgs/PoseWithCovarianceStamped`.
//! The writers and message builders are the crate's test kit (`robot_vitals::testkit`).
//!
//! Each gives the same analysis as the zstd MCAP (ticks, every vital's signal, event and P,
//! the health) through [`analyze_file`] with the Husky profile, and the binary's `inspect`
//! and `analyze` exit 0 on each, `inspect` naming every topic, its type and the role it fills.

use crate::common;
use crate::common::husky;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use common::run;
use robot_vitals::analysis::{Analysis, Observability, analyze_file};
use robot_vitals::recording::messages::LaserScan;
use robot_vitals::recording::{self, Encoding, Format, RosType};
use robot_vitals::testkit::bag::{ConnectionRecords, Options};
use robot_vitals::testkit::messages::{self as build, Cdr, Ros1, Wire};
use robot_vitals::testkit::{self, Message, Schema, bag};
use robot_vitals::vitals::REGISTRY;

// ---- the drive ----

/// Log time of the first message, nanoseconds.
const T0_NS: u64 = 1_700_000_000_000_000_000;
const MS: u64 = 1_000_000;

/// The profile roles, with the Husky's topics (profiles/husky.yaml).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Role {
    Ekf,
    Raw,
    Imu,
    Scan,
    Goal,
}

impl Role {
    const ALL: [Role; 5] = [Role::Ekf, Role::Raw, Role::Imu, Role::Scan, Role::Goal];

    fn topic(self) -> &'static str {
        match self {
            Role::Ekf => "/odometry/filtered",
            Role::Raw => "/husky_velocity_controller/odom",
            Role::Imu => "/imu/data",
            Role::Scan => "/front/scan",
            Role::Goal => "/move_base_simple/goal",
        }
    }

    /// The profile key `inspect` prints.
    fn key(self) -> &'static str {
        match self {
            Role::Ekf => "ekf_odometry",
            Role::Raw => "raw_odometry",
            Role::Imu => "imu",
            Role::Scan => "scan",
            Role::Goal => "goal",
        }
    }

    fn ros_type(self, goal_with_covariance: bool) -> RosType {
        match self {
            Role::Ekf | Role::Raw => RosType::Odometry,
            Role::Imu => RosType::Imu,
            Role::Scan => RosType::LaserScan,
            Role::Goal if goal_with_covariance => RosType::PoseWithCovarianceStamped,
            Role::Goal => RosType::PoseStamped,
        }
    }
}

/// What a message says, before it is encoded.
#[derive(Debug, Clone)]
enum Body {
    Pose { x: f64, y: f64, yaw: f64 },
    AccelZ(f64),
    Ranges(Vec<f32>),
}

#[derive(Debug, Clone)]
struct Sample {
    role: Role,
    t_ns: u64,
    body: Body,
}

/// Goal of the drive, and where the robot stops for a while on its way.
const GOAL: (f64, f64) = (10.0, 0.5);
const STOP: (f64, f64) = (8.0, 6.0);
const SPEED: f64 = 0.5;
const DURATION_S: u64 = 30;

fn x_at(t: f64) -> f64 {
    let moving = if t > STOP.0 { t - STOP.1.min(t - STOP.0) } else { t };
    (moving * SPEED).min(GOAL.0 + 3.0)
}

/// 30 s towards a goal at (10, 0.5) with a 6 s stop at 8 s: fused odometry at 10 Hz, raw
/// odometry drifting 3 cm/s ahead of it, IMU at 50 Hz with a jolt at each end of the stop, a
/// 541-beam scan at 5 Hz whose noise grows during the stop, one goal. Every topic has its own
/// offset, so no two messages share a log time and no reader's order among equals matters.
fn drive() -> Vec<Sample> {
    let mut out = vec![Sample {
        role: Role::Goal,
        t_ns: T0_NS + 7 * MS,
        body: Body::Pose { x: GOAL.0, y: GOAL.1, yaw: 0.0 },
    }];
    for i in 0..=DURATION_S * 10 {
        let t = i as f64 * 0.1;
        let x = x_at(t);
        let yaw = 0.05 * (0.3 * t).sin();
        out.push(Sample {
            role: Role::Ekf,
            t_ns: T0_NS + i * 100 * MS,
            body: Body::Pose { x, y: 0.05 * x, yaw },
        });
        out.push(Sample {
            role: Role::Raw,
            t_ns: T0_NS + i * 100 * MS + MS,
            body: Body::Pose { x: x + 0.03 * t, y: 0.05 * x, yaw },
        });
    }
    for i in 0..=DURATION_S * 50 {
        let t = i as f64 * 0.02;
        let jolt = if (STOP.0..STOP.0 + 0.4).contains(&t) {
            -3.0
        } else if (STOP.0 + STOP.1..STOP.0 + STOP.1 + 0.4).contains(&t) {
            2.5
        } else {
            0.0
        };
        let z = 9.81 + 0.04 * ((i % 7) as f64 - 3.0) + jolt;
        out.push(Sample { role: Role::Imu, t_ns: T0_NS + i * 20 * MS + 3 * MS, body: Body::AccelZ(z) });
    }
    for i in 0..=DURATION_S * 5 {
        let t = i as f64 * 0.2;
        let noise = if (STOP.0..STOP.0 + STOP.1).contains(&t) { 0.3 } else { 0.02 };
        let ranges = (0..541u64)
            .map(|k| {
                if k % 97 == 13 {
                    f32::INFINITY
                } else {
                    (3.0 + 0.5 * (k as f64 * 0.02).sin()
                        + noise * (((k * 31 + i * 17) % 13) as f64 - 6.0) / 6.0) as f32
                }
            })
            .collect();
        out.push(Sample {
            role: Role::Scan,
            t_ns: T0_NS + i * 200 * MS + 5 * MS,
            body: Body::Ranges(ranges),
        });
    }
    out.sort_by_key(|s| s.t_ns);
    out
}

// ---- encoding, through the test kit's builders ----

fn payload<W: Wire>(s: &Sample, seq: u32, goal_with_covariance: bool) -> Vec<u8> {
    let header = W::header(s.t_ns, seq);
    match (&s.body, s.role) {
        (&Body::Pose { x, y, yaw }, Role::Ekf | Role::Raw) => {
            let mut m = build::odometry(header, x, y, yaw);
            m.twist.twist.linear.x = SPEED;
            W::encode(&m)
        }
        (&Body::Pose { x, y, yaw }, Role::Goal) if goal_with_covariance => {
            let mut m = build::pose_with_covariance(header, x, y, yaw);
            m.pose.covariance[0][0] = 0.25;
            m.pose.covariance[1][1] = 0.25;
            W::encode(&m)
        }
        (&Body::Pose { x, y, yaw }, Role::Goal) => W::encode(&build::pose_stamped(header, x, y, yaw)),
        (&Body::AccelZ(z), _) => W::encode(&build::imu(header, z)),
        (Body::Ranges(ranges), _) => {
            W::encode(&LaserScan { scan_time: 0.2, ..build::scan(header, 2.356, ranges.clone()) })
        }
        (body, role) => panic!("{role:?} cannot carry {body:?}"),
    }
}

// ---- the variants ----

#[derive(Debug, Clone, Copy)]
enum Container {
    /// A single MCAP file: chunk compression, chunked or not.
    Mcap { compression: Option<mcap::Compression>, chunked: bool },
    /// A rosbag2 directory of two MCAP files (zstd chunks) and a metadata.yaml listing them.
    Rosbag2Split,
    /// A ROS 1 bag, uncompressed chunks.
    Bag,
}

#[derive(Debug, Clone, Copy)]
struct Variant {
    name: &'static str,
    container: Container,
    /// ROS 1 payloads (always so in a bag).
    ros1: bool,
    /// Topic names with their leading slash.
    slash: bool,
    /// Type names spelt `pkg/Type` rather than `pkg/msg/Type`.
    ros1_spelling: bool,
    /// The goal as a `PoseWithCovarianceStamped`.
    goal_with_covariance: bool,
}

const ZSTD: Container = Container::Mcap { compression: Some(mcap::Compression::Zstd), chunked: true };

const fn variant(name: &'static str, container: Container) -> Variant {
    Variant { name, container, ros1: false, slash: true, ros1_spelling: false, goal_with_covariance: false }
}

/// The reference first, then every other variant.
const VARIANTS: [Variant; 9] = [
    variant("zstd.mcap", ZSTD),
    variant("lz4.mcap", Container::Mcap { compression: Some(mcap::Compression::Lz4), chunked: true }),
    variant("unchunked.mcap", Container::Mcap { compression: None, chunked: false }),
    variant("rosbag2_split", Container::Rosbag2Split),
    Variant { ros1: true, ros1_spelling: true, ..variant("ros1.mcap", ZSTD) },
    Variant { ros1: true, ros1_spelling: true, ..variant("drive.bag", Container::Bag) },
    Variant { slash: false, ros1_spelling: true, ..variant("no_slash_ros1_spelling.mcap", ZSTD) },
    Variant { goal_with_covariance: true, ..variant("goal_with_covariance.mcap", ZSTD) },
    Variant {
        ros1: true,
        ros1_spelling: true,
        goal_with_covariance: true,
        ..variant("goal_with_covariance.bag", Container::Bag)
    },
];

impl Variant {
    fn topic(&self, role: Role) -> String {
        let t = role.topic();
        if self.slash { t.to_owned() } else { t.trim_start_matches('/').to_owned() }
    }

    fn type_name(&self, role: Role) -> String {
        let ros2 = role.ros_type(self.goal_with_covariance).ros2_name();
        if self.ros1_spelling { ros2.replace("/msg/", "/") } else { ros2.to_owned() }
    }

    fn format(&self) -> Format {
        match self.container {
            Container::Mcap { .. } => Format::Mcap,
            Container::Rosbag2Split => Format::Rosbag2,
            Container::Bag => Format::Bag,
        }
    }

    fn encoding(&self) -> &'static str {
        if self.ros1 { "ros1" } else { "cdr" }
    }

    fn encode(&self, samples: &[Sample]) -> Vec<Message> {
        let mut seq: BTreeMap<&str, u32> = BTreeMap::new();
        samples
            .iter()
            .map(|s| {
                let n = seq.entry(s.role.topic()).or_default();
                *n += 1;
                let data = if self.ros1 {
                    payload::<Ros1>(s, *n, self.goal_with_covariance)
                } else {
                    payload::<Cdr>(s, *n, self.goal_with_covariance)
                };
                Message::new(self.topic(s.role), self.type_name(s.role), s.t_ns, data)
            })
            .collect()
    }

    /// Writes the drive in this variant under `dir`; returns the recording's path.
    fn write(&self, dir: &Path, samples: &[Sample]) -> PathBuf {
        let messages = self.encode(samples);
        let path = dir.join(self.name);
        match self.container {
            Container::Mcap { compression, chunked } => {
                let options = mcap::WriteOptions::new()
                    .compression(compression)
                    .use_chunks(chunked)
                    .chunk_size(Some(64 * 1024));
                write_mcap(&path, &messages, options, self.ros1);
            }
            Container::Rosbag2Split => write_rosbag2(&path, &messages, self.ros1),
            Container::Bag => {
                assert!(self.ros1, "a bag holds ROS 1 payloads");
                std::fs::write(&path, write_bag(&messages)).expect("write bag");
            }
        }
        path
    }
}

// ---- MCAP, rosbag2 and bag ----

fn write_mcap(path: &Path, messages: &[Message], options: mcap::WriteOptions, ros1: bool) {
    let encoding = if ros1 { Encoding::Ros1 } else { Encoding::Cdr };
    testkit::mcap::write_file(path, options, encoding, Schema::Real, messages).expect("write mcap");
}

/// A rosbag2 directory: the first half of the drive (by time) in `<name>_0.mcap`, the rest in
/// `<name>_1.mcap`, and a metadata.yaml as `ros2 bag record` writes it, listing both.
fn write_rosbag2(dir: &Path, messages: &[Message], ros1: bool) {
    std::fs::create_dir_all(dir).expect("create rosbag2 directory");
    let name = dir.file_name().expect("name").to_string_lossy().into_owned();
    let (start, end) = (messages[0].t_ns, messages[messages.len() - 1].t_ns);
    let split = messages.partition_point(|m| m.t_ns < (start + end) / 2);
    let parts = [&messages[..split], &messages[split..]];
    let mut files = String::new();
    let mut paths = String::new();
    for (i, part) in parts.iter().enumerate() {
        let file = format!("{name}_{i}.mcap");
        let options =
            mcap::WriteOptions::new().compression(Some(mcap::Compression::Zstd)).chunk_size(Some(64 * 1024));
        write_mcap(&dir.join(&file), part, options, ros1);
        paths.push_str(&format!("    - {file}\n"));
        let (a, b) = (part[0].t_ns, part[part.len() - 1].t_ns);
        files.push_str(&format!(
            "    - path: {file}\n      starting_time:\n        nanoseconds_since_epoch: {a}\n      \
             duration:\n        nanoseconds: {}\n      message_count: {}\n",
            b - a,
            part.len()
        ));
    }
    let mut topics = String::new();
    let mut seen: Vec<&str> = Vec::new();
    for m in messages {
        if seen.contains(&m.topic.as_str()) {
            continue;
        }
        seen.push(&m.topic);
        let count = messages.iter().filter(|n| n.topic == m.topic).count();
        topics.push_str(&format!(
            "    - topic_metadata:\n        name: {}\n        type: {}\n        serialization_format: {}\n        \
             offered_qos_profiles: \"\"\n        type_description_hash: \"\"\n      message_count: {count}\n",
            m.topic,
            m.type_name,
            if ros1 { "ros1" } else { "cdr" },
        ));
    }
    let yaml = format!(
        "rosbag2_bagfile_information:\n  version: 9\n  storage_identifier: mcap\n  duration:\n    \
         nanoseconds: {}\n  starting_time:\n    nanoseconds_since_epoch: {start}\n  message_count: {}\n  \
         topics_with_message_count:\n{topics}  compression_format: \"\"\n  compression_mode: \"\"\n  \
         relative_file_paths:\n{paths}  files:\n{files}  custom_data: ~\n  ros_distro: humble\n",
        end - start,
        messages.len(),
    );
    std::fs::write(dir.join("metadata.yaml"), yaml).expect("write metadata.yaml");
}

/// A closed ROS 1 bag of `messages` (in time order), 200 messages to an uncompressed chunk,
/// each connection's record before its first message, as `rosbag record` writes it.
fn write_bag(messages: &[Message]) -> Vec<u8> {
    let options =
        Options { connection_records: ConnectionRecords::BeforeFirstMessage, ..Options::new("none", 200) };
    bag::write_messages(messages, Schema::Real, &options).expect("write bag")
}

// ---- helpers ----

fn index(id: &str) -> usize {
    REGISTRY.iter().position(|v| v.id() == id).expect("vital id")
}

/// Every variant, written under `dir`.
fn write_all(dir: &Path) -> Vec<(Variant, PathBuf)> {
    let samples = drive();
    VARIANTS.iter().map(|v| (*v, v.write(dir, &samples))).collect()
}

fn expected_count(role: Role) -> u64 {
    match role {
        Role::Ekf | Role::Raw => DURATION_S * 10 + 1,
        Role::Imu => DURATION_S * 50 + 1,
        Role::Scan => DURATION_S * 5 + 1,
        Role::Goal => 1,
    }
}

/// The values of a series that are defined.
fn defined(s: &[Option<f64>]) -> Vec<f64> {
    s.iter().flatten().copied().collect()
}

fn spread(s: &[Option<f64>]) -> f64 {
    let v = defined(s);
    v.iter().copied().fold(f64::NEG_INFINITY, f64::max) - v.iter().copied().fold(f64::INFINITY, f64::min)
}

// ---- the tests ----

#[test]
fn every_variant_lists_its_topics_types_encodings_counts_and_times() {
    let dir = tempfile::tempdir().unwrap();
    for (v, path) in write_all(dir.path()) {
        let rec = recording::open(&path).unwrap_or_else(|e| panic!("{}: {e}", v.name));
        let info = rec.info();
        assert_eq!(info.format, v.format(), "{}", v.name);
        assert_eq!(info.topics.len(), Role::ALL.len(), "{}: {:?}", v.name, info.topics);
        for role in Role::ALL {
            let topic = info.topic(role.topic()).unwrap_or_else(|| panic!("{}: no {}", v.name, role.topic()));
            assert_eq!(topic.name, v.topic(role), "{}", v.name);
            assert_eq!(topic.type_name, v.type_name(role), "{}", v.name);
            assert_eq!(topic.ros_type(), Some(role.ros_type(v.goal_with_covariance)), "{}", v.name);
            assert_eq!(topic.encoding, v.encoding(), "{}", v.name);
            assert_eq!(topic.message_count, Some(expected_count(role)), "{}: {}", v.name, topic.name);
        }
        assert_eq!(info.start_ns, Some(T0_NS), "{}", v.name);
        assert_eq!(info.end_ns, Some(T0_NS + DURATION_S * 1_000_000_000 + 5 * MS), "{}", v.name);
    }
}

#[test]
fn the_bag_writer_writes_what_the_rosbag_crate_reads() {
    // An independent reader (the `rosbag` crate) sees every message of the bag written here,
    // with its topic, time and payload, so the bag variants test a real bag layout.
    let v = VARIANTS.iter().find(|v| matches!(v.container, Container::Bag)).unwrap();
    let messages = v.encode(&drive());
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("check.bag");
    std::fs::write(&path, write_bag(&messages)).unwrap();
    let crate_bag = rosbag::RosBag::new(&path).unwrap();
    let mut topics = BTreeMap::new();
    let mut chunk_infos = 0;
    for record in crate_bag.index_records() {
        match record.unwrap() {
            rosbag::IndexRecord::Connection(c) => {
                topics.insert(c.id, (c.topic.to_owned(), c.tp.to_owned()));
            }
            rosbag::IndexRecord::ChunkInfo(_) => chunk_infos += 1,
            _ => {}
        }
    }
    assert_eq!(topics.len(), Role::ALL.len());
    assert_eq!(chunk_infos, messages.len().div_ceil(200));
    let mut theirs = Vec::new();
    for record in crate_bag.chunk_records() {
        if let rosbag::ChunkRecord::Chunk(chunk) = record.unwrap() {
            for m in chunk.messages() {
                if let rosbag::MessageRecord::MessageData(m) = m.unwrap() {
                    let (topic, ty) = &topics[&m.conn_id];
                    theirs.push((topic.clone(), ty.clone(), m.time, m.data.to_vec()));
                }
            }
        }
    }
    let ours: Vec<_> =
        messages.iter().map(|m| (m.topic.clone(), m.type_name.clone(), m.t_ns, m.data.clone())).collect();
    assert_eq!(theirs.len(), ours.len());
    assert!(theirs == ours, "the rosbag crate reads other messages than were written");
}

#[test]
fn every_variant_gives_the_analysis_of_the_zstd_mcap() {
    let dir = tempfile::tempdir().unwrap();
    let profile = husky();
    let recordings = write_all(dir.path());
    let analyses: Vec<Analysis> = recordings
        .iter()
        .map(|(v, path)| {
            analyze_file(path, &profile, &mut |_| {}).unwrap_or_else(|e| panic!("{}: {e}", v.name)).1
        })
        .collect();

    // The reference: every vital observed, the goal reached after the stop, vitals that move.
    let first = &analyses[0];
    assert!(first.ticks().warnings.is_empty(), "{:?}", first.ticks().warnings);
    for (i, vital) in REGISTRY.iter().enumerate() {
        assert_eq!(first.observability(i), &Observability::Observed, "{}", vital.id());
        assert!(first.vital(i).p.iter().any(Option::is_some), "{} has no P", vital.id());
    }
    let end = first.end();
    assert!(end.reached, "{end:?}");
    // 9.5 m from the start at 0.5 m/s with a 6 s stop: about 25 s, at the next whole tick.
    let t_comp = end.t_comp_s.expect("T_comp");
    assert!((24.0..=26.0).contains(&t_comp), "T_comp {t_comp}");
    assert!(first.len() >= 20, "{} ticks", first.len());
    for id in ["velocity", "goal_progress", "jerk", "laser_noise"] {
        assert!(
            spread(first.vital(index(id)).p) > 1e-6,
            "{id}: P does not move: {:?}",
            first.vital(index(id)).p
        );
    }
    assert!(spread(first.health()) > 1e-6, "health does not move: {:?}", first.health());

    for ((v, _), other) in recordings.iter().zip(&analyses).skip(1) {
        let name = v.name;
        assert!(other.ticks().warnings.is_empty(), "{name}: {:?}", other.ticks().warnings);
        assert_eq!(other.len(), first.len(), "{name}: ticks");
        assert_eq!(other.ticks().start_ns, first.ticks().start_ns, "{name}: tick start");
        assert_eq!(other.end(), end, "{name}: end");
        common::assert_same_series(first, other, name, &|_| 1e-9);
    }
}

#[test]
fn inspect_and_analyze_through_the_binary_on_every_variant() {
    let dir = tempfile::tempdir().unwrap();
    for (v, path) in write_all(dir.path()) {
        let name = v.name;
        let (code, out, err) = run(&["inspect".as_ref(), path.as_os_str()]);
        assert_eq!(code, 0, "inspect {name}: {err}");
        for role in Role::ALL {
            let (topic, ty) = (v.topic(role), v.type_name(role));
            assert!(
                out.lines().any(|l| l.split_whitespace().take(3).eq([
                    topic.as_str(),
                    ty.as_str(),
                    v.encoding()
                ])),
                "inspect {name}: no line `{topic} {ty} {}` in\n{out}",
                v.encoding()
            );
            let filled = format!("  {:<13} ok     {topic}", role.key());
            assert!(out.lines().any(|l| l == filled), "inspect {name}: no `{filled}` in\n{out}");
        }
        for vital in REGISTRY {
            assert!(
                out.lines().any(|l| l.trim_start().starts_with(vital.id()) && l.ends_with("computable")),
                "inspect {name}: {} not computable in\n{out}",
                vital.id()
            );
        }

        let (code, out, err) = run(&["analyze".as_ref(), path.as_os_str()]);
        assert_eq!(code, 0, "analyze {name}: {err}");
        assert!(out.contains("Clearpath Husky A200"), "analyze {name}:\n{out}");
        assert!(!out.contains("warning:") && !err.contains("warning:"), "analyze {name}:\n{out}\n{err}");
        assert!(!out.contains("unobserved"), "analyze {name}:\n{out}");
    }
}

/// Chunks that overlap in time (a writer that wrote one topic's messages, then another's) are
/// merged across the reader's batches: the messages come out in log-time order, each once, on
/// one thread or many, compressed or not.
#[test]
fn mcap_chunks_overlapping_in_time_are_delivered_in_log_time_order() {
    let dir = tempfile::tempdir().unwrap();
    // Topic /a at even milliseconds, then all of /b at odd ones: every chunk of /b overlaps
    // chunks of /a, and with 1 KiB chunks there are far more chunks than a batch holds.
    let n = 600u64;
    let message = |topic: &str, t_ms: u64| Message {
        topic: topic.into(),
        type_name: "std_msgs/msg/String".into(),
        t_ns: 1_000_000_000 + t_ms * 1_000_000,
        data: format!("{topic} {t_ms:>6} {}", "x".repeat(t_ms as usize % 40)).into_bytes(),
    };
    let mut messages: Vec<Message> = (0..n).map(|i| message("/a", 2 * i)).collect();
    messages.extend((0..n).map(|i| message("/b", 2 * i + 1)));
    for compression in [Some(mcap::Compression::Zstd), Some(mcap::Compression::Lz4), None] {
        let path = dir.path().join(format!("overlap_{compression:?}.mcap"));
        let options = mcap::WriteOptions::new().compression(compression).chunk_size(Some(1024));
        testkit::mcap::write_file(
            &path,
            options,
            Encoding::Cdr,
            Schema::Placeholder("string data"),
            &messages,
        )
        .unwrap();
        for threads in [1, 3] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let (read, outcome) = pool.install(|| {
                let mut recording = recording::open(&path).unwrap();
                let mut read: Vec<(String, u64, Vec<u8>)> = Vec::new();
                let outcome = recording
                    .read(&["/a", "/b"], &mut |m| {
                        read.push((m.topic.name.clone(), m.log_time_ns, m.data.to_vec()))
                    })
                    .unwrap();
                (read, outcome)
            });
            let what = format!("{compression:?} on {threads} thread(s)");
            assert!(outcome.warnings.is_empty(), "{what}: {:?}", outcome.warnings);
            assert_eq!(outcome.messages, 2 * n, "{what}");
            let mut want: Vec<(String, u64, Vec<u8>)> =
                messages.iter().map(|m| (m.topic.clone(), m.t_ns, m.data.clone())).collect();
            want.sort_by_key(|m| m.1);
            assert_eq!(read.len(), want.len(), "{what}");
            assert!(read == want, "{what}: not the messages in log-time order");
        }
    }
}
