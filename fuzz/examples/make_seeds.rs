//! Writes the committed seeds in `fuzz/seeds/<target>/`: small, well-formed inputs that reach
//! every path of each target (both encodings of every type; indexed MCAP with uncompressed, lz4
//! and zstd chunks, CDR and ROS 1 payloads, and one without a summary; an indexed bag with none,
//! bz2 and lz4 chunks, and one never closed; `.db3` files of Humble's and Jazzy's tables; rosbag2
//! directories of either storage, one listing its file twice and one naming a file outside it;
//! profiles and fault files), and in each container a recording whose log times end near the
//! largest its format holds. Deterministic: rerunning it rewrites the same bytes, except the
//! `.db3` files, which SQLite lays out alike but does not promise to.
//!
//! ```sh
//! cd fuzz && cargo run --example make_seeds
//! ```

use std::path::{Path, PathBuf};

use robot_vitals::recording::RosType;
use robot_vitals::testkit::messages::{self as build, Cdr, Ros1, Wire};
use robot_vitals::testkit::{self, Message, Schema};

const T0_NS: u64 = 1_750_000_000_000_000_000;

/// Every seed's definitions and schemas hold this text.
const SCHEMA: Schema = Schema::Placeholder("# fuzz seed");

/// A header at `t_ns`; a ROS 1 header numbered by the last digits of its time.
fn header<W: Wire>(t_ns: u64) -> W::Header {
    W::header(t_ns, (t_ns % 1000) as u32)
}

fn odometry<W: Wire>(t_ns: u64, x: f64) -> Vec<u8> {
    let mut m = build::odometry(header::<W>(t_ns), x, 0.1 * x, 0.1 * x);
    m.pose.covariance[0][0] = 0.01;
    m.twist.twist.linear.x = 0.5;
    W::encode(&m)
}

fn imu<W: Wire>(t_ns: u64, z: f64) -> Vec<u8> {
    W::encode(&build::imu(header::<W>(t_ns), z))
}

fn scan<W: Wire>(t_ns: u64, beams: usize) -> Vec<u8> {
    let ranges =
        (0..beams).map(|i| if i % 11 == 0 { f32::INFINITY } else { 2.0 + (i % 7) as f32 * 0.1 }).collect();
    let mut m = build::scan(header::<W>(t_ns), 2.35, ranges);
    m.scan_time = 0.1;
    W::encode(&m)
}

fn goal<W: Wire>(t_ns: u64, x: f64, y: f64) -> Vec<u8> {
    W::encode(&build::pose_stamped(header::<W>(t_ns), x, y, 0.3))
}

fn amcl<W: Wire>(t_ns: u64, x: f64) -> Vec<u8> {
    W::encode(&build::pose_with_covariance(header::<W>(t_ns), x, -0.5, -1.0))
}

/// Two seconds of a Husky driving to a goal, on the husky profile's topics: a goal, fused and
/// raw odometry at 10 Hz, IMU at 20 Hz, a 60-beam scan at 4 Hz, an AMCL pose at 2 Hz. Sorted.
fn drive<W: Wire>() -> Vec<Message> {
    let msg = |topic: &str, ty: RosType, t: u64, data: Vec<u8>| {
        Message::new(topic, W::type_name(ty.ros2_name()), t, data)
    };
    let mut out =
        vec![msg("/move_base_simple/goal", RosType::PoseStamped, T0_NS, goal::<W>(T0_NS, 4.0, 0.4))];
    for i in 0..20u64 {
        let t = T0_NS + i * 100_000_000;
        let odom = RosType::Odometry;
        out.push(msg("/odometry/filtered", odom, t, odometry::<W>(t, 0.05 * i as f64)));
        out.push(msg("/husky_velocity_controller/odom", odom, t, odometry::<W>(t, 0.052 * i as f64)));
        if i % 5 == 0 {
            let pose = RosType::PoseWithCovarianceStamped;
            out.push(msg("/amcl_pose", pose, t, amcl::<W>(t, 0.05 * i as f64)));
        }
        if i % 5 == 2 {
            out.push(msg("/front/scan", RosType::LaserScan, t, scan::<W>(t, 60)));
        }
    }
    for i in 0..40u64 {
        let t = T0_NS + i * 50_000_000 + 1;
        out.push(msg("/imu/data", RosType::Imu, t, imu::<W>(t, 9.81 + 0.05 * ((i % 5) as f64 - 2.0))));
    }
    out.sort_by_key(|m| m.t_ns);
    out
}

fn write_file(dir: &Path, name: &str, bytes: &[u8]) {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    println!("{:>7} bytes  {}", bytes.len(), path.display());
}

// ---- decode_messages: the selector byte, then one payload ----

/// One payload of each type, in the target's order of types.
fn payloads<W: Wire>() -> [Vec<u8>; 5] {
    [
        odometry::<W>(T0_NS, 1.5),
        imu::<W>(T0_NS, 9.81),
        scan::<W>(T0_NS, 8),
        goal::<W>(T0_NS, 4.0, 5.0),
        amcl::<W>(T0_NS, -1.0),
    ]
}

fn message_seeds(dir: &Path) {
    // The selector is type + 5 · encoding, types in the target's order.
    let (cdr, ros1) = (payloads::<Cdr>(), payloads::<Ros1>());
    let names = ["odometry", "imu", "scan", "pose_stamped", "pose_with_covariance"];
    for (e, (encoding, payloads)) in [("cdr", &cdr), ("ros1", &ros1)].into_iter().enumerate() {
        for (t, payload) in payloads.iter().enumerate() {
            let mut bytes = vec![(t + 5 * e) as u8];
            bytes.extend_from_slice(payload);
            write_file(dir, &format!("seed-{}-{encoding}", names[t]), &bytes);
        }
    }
}

// ---- read_mcap ----

fn mcap_seed<W: Wire>(
    messages: &[Message],
    compression: Option<mcap::Compression>,
    summary: bool,
) -> Vec<u8> {
    let profile = match W::ENCODING {
        robot_vitals::recording::Encoding::Ros1 => "ros1",
        robot_vitals::recording::Encoding::Cdr => "ros2",
    };
    let options = mcap::WriteOptions::new()
        .profile(profile)
        .compression(compression)
        .chunk_size(Some(4096))
        .emit_summary_records(summary)
        .emit_summary_offsets(summary);
    testkit::mcap::to_bytes(options, W::ENCODING, SCHEMA, messages).expect("mcap seed")
}

fn mcap_seeds(dir: &Path) {
    use mcap::Compression::{Lz4, Zstd};
    let cdr = drive::<Cdr>();
    let ros1 = drive::<Ros1>();
    write_file(dir, "seed-cdr-none.mcap", &mcap_seed::<Cdr>(&cdr, None, true));
    write_file(dir, "seed-cdr-zstd.mcap", &mcap_seed::<Cdr>(&cdr, Some(Zstd), true));
    write_file(dir, "seed-ros1-lz4.mcap", &mcap_seed::<Ros1>(&ros1, Some(Lz4), true));
    write_file(dir, "seed-cdr-lz4-unindexed.mcap", &mcap_seed::<Cdr>(&cdr[..60], Some(Lz4), false));
}

/// One second of fused odometry at 10 Hz ending near `end_ns`: log times where a sum of a time
/// and a tick period overflows.
fn near_end<W: Wire>(end_ns: u64) -> Vec<Message> {
    (0..10u64)
        .map(|i| {
            let t = end_ns - (10 - i) * 100_000_000;
            Message::new(
                "/odometry/filtered",
                W::type_name("nav_msgs/msg/Odometry"),
                t,
                odometry::<W>(t, 0.1 * i as f64),
            )
        })
        .collect()
}

fn mcap_near_max_seed(dir: &Path) {
    let m = near_end::<Cdr>(u64::MAX - 50_000_000);
    write_file(dir, "seed-times-near-max.mcap", &mcap_seed::<Cdr>(&m, None, true));
}

// ---- read_bag: chunks cycling through every compression ----

/// A bag of `messages` in chunks of `per_chunk`, their compression cycling through none, bz2
/// and lz4; with its index section when `index`.
fn bag_seed(messages: &[Message], per_chunk: usize, index: bool) -> Vec<u8> {
    let options = testkit::bag::Options {
        compression: vec!["none", "bz2", "lz4"],
        index,
        ..testkit::bag::Options::new("none", per_chunk)
    };
    testkit::bag::write_messages(messages, SCHEMA, &options).expect("bag seed")
}

fn bag_seeds(dir: &Path) {
    let ros1 = drive::<Ros1>();
    write_file(dir, "seed-indexed.bag", &bag_seed(&ros1, 25, true));
    write_file(dir, "seed-unclosed.bag", &bag_seed(&ros1[..40], 12, false));
    // A bag's time is u32 seconds and u32 nanoseconds: its largest is about 4.3e18 ns.
    let end = u64::from(u32::MAX) * 1_000_000_000 + 999_999_999;
    write_file(dir, "seed-times-near-max.bag", &bag_seed(&near_end::<Ros1>(end), 4, true));
}

// ---- read_db3 and read_rosbag2 ----

/// `messages` as a `.db3` of `options`, its bytes.
fn db3_bytes(messages: &[Message], options: &testkit::db3::Options) -> Vec<u8> {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("seed.db3");
    testkit::db3::write(&path, messages, options).expect("db3 seed");
    std::fs::read(&path).expect("db3 seed")
}

fn db3_seeds(dir: &Path) {
    use testkit::db3::{Compression, Layout, Options};
    let cdr = drive::<Cdr>();
    write_file(dir, "seed-humble.db3", &db3_bytes(&cdr[..40], &Options::default()));
    let jazzy = Options { layout: Layout::Jazzy, compression: Compression::Message, timestamp_index: false };
    write_file(dir, "seed-jazzy-compressed-messages.db3", &db3_bytes(&cdr[..40], &jazzy));
    // Timestamps are SQLite integers: i64.
    write_file(
        dir,
        "seed-times-near-max.db3",
        &db3_bytes(&near_end::<Cdr>(i64::MAX as u64 - 50_000_000), &Options::default()),
    );
}

/// A `read_rosbag2` input: `yaml`'s length (u16), `yaml`, then the storage file.
fn rosbag2_input(yaml: &str, storage: &[u8]) -> Vec<u8> {
    let len = u16::try_from(yaml.len()).expect("a short metadata.yaml");
    [&len.to_le_bytes()[..], yaml.as_bytes(), storage].concat()
}

fn metadata(storage: &str, files: &[&str]) -> String {
    let mut yaml = format!(
        "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: {storage}\n  relative_file_paths:\n"
    );
    for f in files {
        yaml += &format!("    - {f}\n");
    }
    yaml
}

fn rosbag2_seeds(dir: &Path) {
    let cdr = drive::<Cdr>();
    let mcap = mcap_seed::<Cdr>(&cdr[..40], Some(mcap::Compression::Zstd), true);
    let db3 = db3_bytes(&cdr[..40], &testkit::db3::Options::default());
    write_file(dir, "seed-mcap", &rosbag2_input(&metadata("mcap", &["bag_0.mcap"]), &mcap));
    write_file(dir, "seed-sqlite3", &rosbag2_input(&metadata("sqlite3", &["bag_0.db3"]), &db3));
    write_file(
        dir,
        "seed-listed-twice",
        &rosbag2_input(&metadata("mcap", &["bag_0.mcap", "./bag_0.mcap"]), &mcap),
    );
    write_file(
        dir,
        "seed-no-metadata-list",
        &rosbag2_input("rosbag2_bagfile_information:\n  version: 5\n", &mcap),
    );
    write_file(dir, "regression-outside", &rosbag2_input(&metadata("mcap", &["../outside.mcap"]), &mcap));
    write_file(
        dir,
        "regression-outside-through-dir",
        &rosbag2_input(&metadata("mcap", &["bag_0.mcap", "../bag/../outside.mcap"]), &mcap),
    );
}

// ---- load_profile and read_faults ----

fn profile_seeds(dir: &Path) {
    for (name, text) in robot_vitals::profile::BUILT_IN {
        write_file(dir, &format!("seed-{name}.yaml"), text.as_bytes());
    }
    let mut p = robot_vitals::profile::Profile::built_in("husky").expect("husky");
    p.robot.name = "escapes \\ \" \u{7f} \u{85} \u{2028} \u{feff}".into();
    p.topics.imu = Some("/imu\u{7f}".into());
    let header = ["from a bag named drive\nrobot:\n  name: injected.mcap".to_owned()];
    write_file(dir, "seed-escapes.yaml", p.to_yaml(&header).as_bytes());
    let slow = robot_vitals::profile::BUILT_IN[0].1.replacen("rate_hz: 1.0", "rate_hz: 1.0e-300", 1);
    write_file(dir, "regression-rate-1e-300.yaml", slow.as_bytes());
}

fn fault_seeds(dir: &Path) {
    write_file(dir, "seed-list.yaml", b"[[7, 14], [30, 35.5]]\n");
    write_file(dir, "seed-map.yaml", b"windows:\n  - [0, 2.5]\n  - [10, 10]\n");
    write_file(dir, "seed-bad.yaml", b"[[14, 7], [.nan, 1], [1]]\n");
}

fn main() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("seeds");
    for (target, write) in [
        ("decode_messages", message_seeds as fn(&Path)),
        ("read_mcap", mcap_seeds),
        ("read_mcap", mcap_near_max_seed),
        ("read_bag", bag_seeds),
        ("read_db3", db3_seeds),
        ("read_rosbag2", rosbag2_seeds),
        ("load_profile", profile_seeds),
        ("read_faults", fault_seeds),
    ] {
        let dir = root.join(target);
        std::fs::create_dir_all(&dir).expect("seed dir");
        write(&dir);
    }
    // Each container seed written here must read, and the husky analysis find its inputs (the
    // committed `regression-*` inputs beside them are damaged on purpose).
    let husky = robot_vitals::profile::Profile::built_in("husky").expect("husky");
    for target in ["read_mcap", "read_bag", "read_db3"] {
        let mut paths: Vec<PathBuf> = std::fs::read_dir(root.join(target))
            .expect("seeds")
            .map(|e| e.expect("entry").path())
            .filter(|p| p.file_name().is_some_and(|n| n.to_string_lossy().starts_with("seed-")))
            .collect();
        paths.sort();
        for path in paths {
            let mut rec = robot_vitals::recording::open(&path).expect("a seed opens");
            let topics: Vec<String> = rec.info().topics.iter().map(|t| t.name.clone()).collect();
            let topics: Vec<&str> = topics.iter().map(String::as_str).collect();
            let outcome = rec.read(&topics, &mut |_| {}).expect("a seed reads");
            let analysed = robot_vitals::analysis::analyze_file(&path, &husky, &mut |_| {});
            println!(
                "{}: {} topics, {} messages, {} warning(s), analysis {}",
                path.display(),
                topics.len(),
                outcome.messages,
                outcome.warnings.len(),
                if analysed.is_ok() { "ok" } else { "failed" }
            );
        }
    }
}
