//! `analyze --out`: the extension picks the format, and one the tool does not write is refused
//! (exit code 2) before the recording is read; `--out x.mcap` writes the analysis as ROS 2
//! topics that read back, through the crate's reader, the `mcap` crate, a CDR decoder written
//! here from the CDR rules, the official Python `mcap` + `mcap-ros2-support` decoder and
//! `rerun mcap check` (the last two where installed: `.ci/run` installs them), every value equal
//! to the CSV export's, tick by tick.

use crate::common;
use crate::common::husky;

use common::cdr::{CdrReader, DiagnosticStatus as Status, decode_float64, decode_status};

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use robot_vitals::analysis::{Analysis, analyze_file};
use robot_vitals::export::diagnostics::{self, Level};
use robot_vitals::export::mcap::{DIAGNOSTICS_TOPIC, float_topics};
use robot_vitals::inputs::Input;
use robot_vitals::recording::RecordingInfo;
use robot_vitals::vitals::REGISTRY;

fn sample(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("sample_data").join(name)
}

/// Runs `analyze` and asserts it succeeded; its standard output.
fn analyze(args: &[&std::ffi::OsStr]) -> String {
    let mut all = vec!["analyze".as_ref()];
    all.extend_from_slice(args);
    let (code, stdout, stderr) = common::run(&all);
    assert_eq!(code, 0, "{stdout}{stderr}");
    stdout
}

// ---- the CSV export, as the reference ----

/// The CSV export of an analysis: column name → each tick's cell, as text.
struct Csv {
    columns: BTreeMap<String, Vec<String>>,
    ticks: usize,
}

impl Csv {
    fn of(analysis: &Analysis) -> Self {
        let mut bytes = Vec::new();
        robot_vitals::report::write_csv(analysis, &mut bytes).expect("write csv");
        let mut reader = csv::Reader::from_reader(bytes.as_slice());
        let header: Vec<String> = reader.headers().expect("header").iter().map(str::to_owned).collect();
        let mut columns: BTreeMap<String, Vec<String>> =
            header.iter().map(|h| (h.clone(), Vec::new())).collect();
        let mut ticks = 0;
        for row in reader.records() {
            let row = row.expect("a csv row");
            for (h, cell) in header.iter().zip(row.iter()) {
                columns.get_mut(h).expect("column").push(cell.to_owned());
            }
            ticks += 1;
        }
        assert_eq!(ticks, analysis.len());
        Self { columns, ticks }
    }

    fn cell(&self, column: &str, k: usize) -> &str {
        &self.columns.get(column).unwrap_or_else(|| panic!("no CSV column {column}"))[k]
    }

    fn number(&self, column: &str, k: usize) -> Option<f64> {
        let cell = self.cell(column, k);
        (!cell.is_empty()).then(|| cell.parse().unwrap_or_else(|_| panic!("{column}[{k}] = {cell}")))
    }
}

/// The CSV column a Float64 topic carries (`/robot_vitals/jerk/p_suffering` → `jerk.p`).
fn csv_column(topic: &str) -> String {
    let rest = topic.strip_prefix("/robot_vitals/").expect("a robot_vitals topic");
    match rest.split_once('/') {
        Some((id, "p_suffering")) => format!("{id}.p"),
        Some((id, stage)) => format!("{id}.{stage}"),
        None => rest.to_owned(),
    }
}

/// A decoded `diagnostic_msgs/msg/DiagnosticArray`: the health's status (its fields here) and the
/// statuses after it (the vitals').
struct Diagnostic {
    stamp_ns: u64,
    frame_id: String,
    level: u8,
    name: String,
    message: String,
    hardware_id: String,
    values: Vec<(String, String)>,
    vitals: Vec<Status>,
}

fn decode_diagnostics(data: &[u8]) -> Diagnostic {
    let mut r = CdrReader::new(data);
    let sec = r.i32();
    let nanosec = r.u32();
    let frame_id = r.string();
    let n = r.u32();
    assert_eq!(n as usize, 1 + REGISTRY.len(), "the health's status and one per vital");
    let health = decode_status(&mut r);
    let vitals = (1..n).map(|_| decode_status(&mut r)).collect();
    r.end();
    Diagnostic {
        stamp_ns: sec as u64 * 1_000_000_000 + u64::from(nanosec),
        frame_id,
        level: health.level,
        name: health.name,
        message: health.message,
        hardware_id: health.hardware_id,
        values: health.values,
        vitals,
    }
}

// ---- reading the file back ----

/// One message as read back: topic, log time, payload.
type Read = (String, u64, Vec<u8>);

/// Topic → its channel's message encoding, its schema's `name encoding`, and the schema's data.
type Channels = BTreeMap<String, (String, String, Vec<u8>)>;

/// Float64 topic → log time → value.
type Floats = BTreeMap<String, BTreeMap<u64, f64>>;

/// The file through the `mcap` crate: its messages in file order, checking the layout
/// (zstd chunks, a summary with chunk indexes and statistics, every channel's schema).
fn read_with_mcap_crate(path: &Path) -> (String, Vec<Read>, Channels) {
    let bytes = std::fs::read(path).expect("read the export");
    assert!(bytes.starts_with(b"\x89MCAP0\r\n"), "MCAP magic");
    let summary = mcap::Summary::read(&bytes).expect("a readable summary").expect("a summary");
    assert!(!summary.chunk_indexes.is_empty(), "chunk indexes");
    assert!(summary.chunk_indexes.iter().all(|c| c.compression == "zstd"), "zstd chunks");
    let stats = summary.stats.as_ref().expect("statistics");
    let mut profile = String::new();
    for record in mcap::read::LinearReader::new(&bytes).expect("linear reader") {
        if let mcap::records::Record::Header(h) = record.expect("a record") {
            profile = h.profile;
            break;
        }
    }
    let mut messages = Vec::new();
    let mut channels = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).expect("message stream") {
        let m = m.expect("every message reads");
        let schema = m.channel.schema.as_ref().map(|s| (s.name.clone(), s.encoding.clone(), s.data.to_vec()));
        let (name, encoding, data) = schema.unwrap_or_default();
        channels.entry(m.channel.topic.clone()).or_insert((
            m.channel.message_encoding.clone(),
            format!("{name} {encoding}"),
            data,
        ));
        messages.push((m.channel.topic.clone(), m.log_time, m.data.to_vec()));
        assert_eq!(m.publish_time, m.log_time);
    }
    assert_eq!(stats.message_count, messages.len() as u64);
    (profile, messages, channels)
}

/// The file through the crate's own reader: every topic's messages, in log-time order.
fn read_with_crate(path: &Path) -> (RecordingInfo, Vec<Read>) {
    let mut rec = robot_vitals::recording::open(path).expect("the crate opens the export");
    let info = rec.info().clone();
    let topics: Vec<&str> = info.topics.iter().map(|t| t.name.as_str()).collect();
    let mut out = Vec::new();
    let outcome = rec
        .read(&topics, &mut |m| out.push((m.topic.name.clone(), m.log_time_ns, m.data.to_vec())))
        .expect("read the export");
    assert!(outcome.warnings.is_empty(), "{:?}", outcome.warnings);
    (info, out)
}

fn sorted(mut messages: Vec<Read>) -> Vec<Read> {
    messages.sort();
    messages
}

/// The analysis's topics of `messages`, decoded: Float64 per topic (log time → value) and the
/// diagnostics with their log times.
fn decode_analysis(messages: &[Read]) -> (Floats, Vec<(u64, Diagnostic)>) {
    let mut floats = Floats::new();
    let mut diags = Vec::new();
    for (topic, t, data) in messages {
        if topic == DIAGNOSTICS_TOPIC {
            diags.push((*t, decode_diagnostics(data)));
        } else if topic.starts_with("/robot_vitals/") {
            assert!(
                floats.entry(topic.clone()).or_default().insert(*t, decode_float64(data)).is_none(),
                "{topic} twice at {t}"
            );
        }
    }
    diags.sort_by_key(|(t, _)| *t);
    (floats, diags)
}

/// Every value of the export equals the CSV's at the same tick (a 1 Hz analysis: one
/// diagnostics message per tick), and the level follows the rule.
fn assert_equals_csv(analysis: &Analysis, messages: &[Read]) {
    let csv = Csv::of(analysis);
    let ticks = analysis.ticks();
    assert_eq!(ticks.dt_s, 1.0, "these checks assume the husky profile's 1 Hz");
    let (floats, diags) = decode_analysis(messages);
    for (topic, _) in float_topics() {
        let column = csv_column(&topic);
        let got = floats.get(&topic).cloned().unwrap_or_default();
        let mut expected = BTreeMap::new();
        for k in 0..csv.ticks {
            if let Some(v) = csv.number(&column, k) {
                expected.insert(ticks.time_ns(k), v);
            }
        }
        // The same ticks (health only where the CSV has one), the same bits.
        assert_eq!(got.keys().collect::<Vec<_>>(), expected.keys().collect::<Vec<_>>(), "{topic}: log times");
        for (t, v) in &expected {
            assert_eq!(got[t].to_bits(), v.to_bits(), "{topic} at {t}: {} vs {v}", got[t]);
        }
    }
    assert_eq!(diags.len(), csv.ticks, "one diagnostics message per tick at 1 Hz");
    let alarm_below = analysis.profile().health.alarm_below;
    for (k, (t, d)) in diags.iter().enumerate() {
        assert_eq!(*t, ticks.time_ns(k), "diagnostics {k}: log time");
        assert_eq!(d.stamp_ns, *t, "diagnostics {k}: header stamp");
        assert_eq!(d.frame_id, "");
        assert_eq!(d.name, "robot_vitals: health");
        // "Clearpath Husky A200" as a slug: no spaces in PlotJuggler's series paths.
        assert_eq!(d.hardware_id, "clearpath_husky_a200");
        for (vital, status) in REGISTRY.iter().zip(&d.vitals) {
            assert_eq!(status.name, format!("robot_vitals: {}", vital.id()));
            assert_eq!(status.hardware_id, "clearpath_husky_a200");
            let cells: Vec<(String, String)> = ["signal", "event", "p"]
                .iter()
                .map(|stage| (stage.to_string(), csv.cell(&format!("{}.{stage}", vital.id()), k).to_owned()))
                .collect();
            assert_eq!(status.values, cells, "diagnostics {k}: {}", vital.id());
            let expected = match csv.number(&format!("{}.p", vital.id()), k) {
                Some(p) if p >= 0.5 => Level::Warn,
                _ => Level::Ok,
            };
            assert_eq!(status.level, expected as u8, "diagnostics {k}: {}: {}", vital.id(), status.message);
        }
        let values: BTreeMap<&str, &str> = d.values.iter().map(|(a, b)| (a.as_str(), b.as_str())).collect();
        assert_eq!(values.len(), d.values.len(), "keys once each");
        for (column, cells) in &csv.columns {
            if column == "time_s" {
                continue;
            }
            assert_eq!(values.get(column.as_str()), Some(&cells[k].as_str()), "diagnostics {k}: {column}");
        }
        assert_eq!(values.get("silent"), Some(&""), "diagnostics {k}: nothing silent in a sample");
        let expected = match (csv.number("health", k), csv.cell("alarm", k)) {
            // The warm-up (no health yet in a sample): OK, saying so, not STALE (the aggregator
            // would turn the whole group to ERROR).
            (None, _) => Level::Ok,
            // ERROR is the alarm (its rule and latch), whatever the health.
            (Some(_), alarm) if !alarm.is_empty() => Level::Error,
            (Some(h), _) if h <= alarm_below + 0.2 => Level::Warn,
            _ => Level::Ok,
        };
        assert_eq!(
            d.level,
            expected as u8,
            "diagnostics {k}: health {:?}: {}",
            csv.number("health", k),
            d.message
        );
    }
}

/// Ticks of `csv` picked by hand for each level: the first warm-up tick (OK, warming up), the
/// first above the warn margin, within it with no alarm, and the first with the alarm raised.
fn hand_picked(analysis: &Analysis) -> [(usize, Level); 4] {
    let csv = Csv::of(analysis);
    let below = analysis.profile().health.alarm_below;
    let quiet = |k: usize| csv.cell("alarm", k).is_empty();
    let first = |f: &dyn Fn(usize, f64) -> bool| {
        (0..csv.ticks)
            .find(|k| csv.number("health", *k).is_some_and(|h| f(*k, h)))
            .expect("the sample has such a tick")
    };
    [
        (0, Level::Ok),
        (first(&|k, h| h > below + 0.2 && quiet(k)), Level::Ok),
        (first(&|k, h| h <= below + 0.2 && quiet(k)), Level::Warn),
        (first(&|k, _| !quiet(k)), Level::Error),
    ]
}

// ---- the tests ----

#[test]
fn an_out_extension_the_tool_does_not_write_is_refused_with_exit_2_and_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let rec = sample("stuck.mcap");
    for name in ["x.txt", "x", "x.mcap.bak"] {
        let out = dir.path().join(name);
        let (code, stdout, stderr) =
            common::run(&["analyze".as_ref(), rec.as_os_str(), "--out".as_ref(), out.as_os_str()]);
        assert_eq!(code, 2, "{name}: {stdout}{stderr}");
        for ext in ["csv", "json", "mcap"] {
            assert!(stderr.contains(&format!(".{ext}")), "{name}: {stderr}");
        }
        // Refused before the analysis: no summary printed, no file made.
        assert!(stdout.is_empty(), "{name}: {stdout}");
        assert!(!out.exists(), "{name}");
    }
    // --with-input needs an MCAP --out, and --out may not be the recording.
    let csv = dir.path().join("x.csv");
    let (code, _, stderr) = common::run(&[
        "analyze".as_ref(),
        rec.as_os_str(),
        "--out".as_ref(),
        csv.as_os_str(),
        "--with-input".as_ref(),
    ]);
    assert_eq!(code, 2, "{stderr}");
    assert!(!csv.exists());
    let copy = dir.path().join("rec.mcap");
    std::fs::copy(&rec, &copy).unwrap();
    let (code, _, stderr) =
        common::run(&["analyze".as_ref(), copy.as_os_str(), "--out".as_ref(), copy.as_os_str()]);
    assert_eq!(code, 2, "{stderr}");
    assert_eq!(std::fs::read(&copy).unwrap(), std::fs::read(&rec).unwrap(), "the recording is untouched");
}

#[test]
fn out_mcap_reads_back_through_both_readers_with_every_value_the_csv_s() {
    let dir = tempfile::tempdir().unwrap();
    let rec = sample("stuck.mcap");
    let out = dir.path().join("vitals.mcap");
    let stdout = analyze(&[rec.as_os_str(), "--out".as_ref(), out.as_os_str()]);
    assert!(stdout.contains(&format!("wrote {}", out.display())), "{stdout}");
    let (_, analysis) = analyze_file(&rec, &husky(), &mut |_| {}).unwrap();

    let (profile, by_mcap, channels) = read_with_mcap_crate(&out);
    assert_eq!(profile, "ros2");
    // Every channel: CDR under its ros2msg schema, dependencies embedded.
    assert_eq!(channels.len(), 1 + float_topics().len());
    for (topic, (encoding, schema, data)) in &channels {
        let text = String::from_utf8(data.clone()).unwrap();
        assert_eq!(encoding, "cdr", "{topic}");
        if topic == DIAGNOSTICS_TOPIC {
            assert_eq!(schema, "diagnostic_msgs/msg/DiagnosticArray ros2msg");
            for dep in [
                "std_msgs/Header",
                "builtin_interfaces/Time",
                "diagnostic_msgs/DiagnosticStatus",
                "diagnostic_msgs/KeyValue",
            ] {
                assert!(text.contains(&format!("\nMSG: {dep}\n")), "{dep} embedded: {text}");
            }
        } else {
            assert_eq!(schema, "std_msgs/msg/Float64 ros2msg", "{topic}");
            assert_eq!(text, "float64 data\n");
        }
    }
    let (info, by_crate) = read_with_crate(&out);
    assert_eq!(info.topics.len(), channels.len());
    assert!(info.topics.iter().all(|t| t.encoding == "cdr"));
    assert_eq!(sorted(by_crate.clone()), sorted(by_mcap), "both readers read the same messages");
    // Written in log-time order.
    assert!(by_crate.windows(2).all(|w| w[0].1 <= w[1].1));
    assert_equals_csv(&analysis, &by_crate);

    // The level rule at hand-picked ticks.
    let (_, diags) = decode_analysis(&by_crate);
    for (k, level) in hand_picked(&analysis) {
        assert_eq!(diags[k].1.level, level as u8, "tick {k}: {}", diags[k].1.message);
    }
    // The whole analysis knows its warm-up: the ticks before the first health.
    let warm_up = analysis.summary().warm_up_ticks;
    assert!(warm_up > 1);
    assert_eq!(diags[0].1.message, format!("warming up (1 of {warm_up} ticks)"));
}

#[test]
fn with_input_copies_every_recorded_message_beside_the_same_analysis() {
    let dir = tempfile::tempdir().unwrap();
    let rec = sample("laser_noise.mcap");
    let out = dir.path().join("both.mcap");
    let stdout = analyze(&[rec.as_os_str(), "--out".as_ref(), out.as_os_str(), "--with-input".as_ref()]);
    assert!(stdout.contains("copied from the recording"), "{stdout}");
    let (_, analysis) = analyze_file(&rec, &husky(), &mut |_| {}).unwrap();
    let (input_info, input) = read_with_crate(&rec);
    let (profile, by_mcap, channels) = read_with_mcap_crate(&out);
    assert_eq!(profile, "ros2");
    let (_, both) = read_with_crate(&out);
    assert_eq!(sorted(both.clone()), sorted(by_mcap));
    assert!(both.windows(2).all(|w| w[0].1 <= w[1].1), "interleaved in log-time order");
    // The recording's messages, byte for byte, under the schemas it gives them.
    let copied: Vec<Read> = both.iter().filter(|(t, _, _)| input_info.topic(t).is_some()).cloned().collect();
    assert_eq!(sorted(copied), sorted(input));
    let source = robot_vitals::recording::open(&rec).unwrap();
    for t in &input_info.topics {
        let schema = source.schema(&t.name).expect("the sample has schemas");
        let (encoding, name, data) = &channels[&t.name];
        assert_eq!(encoding, &t.encoding);
        assert_eq!(name, &format!("{} {}", schema.name, schema.encoding));
        assert_eq!(data, &schema.data);
    }
    assert_equals_csv(&analysis, &both);
}

#[test]
fn with_input_refuses_a_ros_1_bag_saying_why_and_the_analysis_alone_is_written() {
    use robot_vitals::recording::RosType;
    use robot_vitals::testkit::bag::{Options, write_messages};
    use robot_vitals::testkit::messages::{self as build, Ros1, Wire};
    use robot_vitals::testkit::{Message, Schema};
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("drive.bag");
    let t0 = 1_000_000_000u64 * 1_000_000_000;
    let mut messages: Vec<Message> = vec![Ros1::message(
        "/move_base_simple/goal",
        RosType::PoseStamped,
        t0,
        &build::pose_stamped(Ros1::header(t0, 0), 10.0, 0.0, 0.0),
    )];
    for i in 0..=300u32 {
        let t = t0 + u64::from(i) * 100_000_000;
        let x = f64::from(i) * 0.05;
        for topic in ["/odometry/filtered", "/husky_velocity_controller/odom"] {
            messages.push(Ros1::message(
                topic,
                RosType::Odometry,
                t,
                &build::odometry(Ros1::header(t, i), x, 0.0, 0.0),
            ));
        }
    }
    std::fs::write(&rec, write_messages(&messages, Schema::Real, &Options::new("none", 200)).unwrap())
        .unwrap();
    // ROS 1 payloads in a `ros2` file would make `ros2 bag info` and `ros2 bag play` refuse it.
    let out = dir.path().join("both.mcap");
    let (code, stdout, stderr) = common::run(&[
        "analyze".as_ref(),
        rec.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
        "--with-input".as_ref(),
    ]);
    assert_ne!(code, 0, "{stdout}{stderr}");
    assert!(stderr.contains("ROS 1 messages") && stderr.contains("/odometry/filtered"), "{stderr}");
    assert!(!out.exists(), "no half-written file");
    // Without --with-input the analysis is exported, every channel ROS 2.
    analyze(&[rec.as_os_str(), "--out".as_ref(), out.as_os_str()]);
    let (profile, _, channels) = read_with_mcap_crate(&out);
    assert_eq!(profile, "ros2");
    assert!(channels.values().all(|(encoding, schema, _)| encoding == "cdr" && schema.ends_with(" ros2msg")));
}

/// Every channel as rosbag2 (Jazzy) writes one and needs one to read it: a `ros2msg` schema, and
/// the metadata keys `offered_qos_profiles` (a YAML list of profiles in version 9's layout) and
/// `topic_type_hash` (the type's RIHS01, as the ROS packages publish it); the file a `rosbag2`
/// metadata record naming the distribution.
#[test]
fn every_channel_has_a_schema_and_rosbag2s_two_metadata_keys() {
    let dir = tempfile::tempdir().unwrap();
    let rec = sample("laser_noise.mcap");
    let out = dir.path().join("both.mcap");
    analyze(&[rec.as_os_str(), "--out".as_ref(), out.as_os_str(), "--with-input".as_ref()]);
    let bytes = std::fs::read(&out).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary");
    let published: BTreeMap<&str, &str> = [
        ("std_msgs/msg/Float64", "RIHS01_705ba9c3d1a09df43737eb67095534de36fd426c0587779bda2bc51fe790182a"),
        (
            "diagnostic_msgs/msg/DiagnosticArray",
            "RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e",
        ),
        ("nav_msgs/msg/Odometry", "RIHS01_3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0"),
        ("sensor_msgs/msg/Imu", "RIHS01_7d9a00ff131080897a5ec7e26e315954b8eae3353c3f995c55faf71574000b5b"),
        (
            "sensor_msgs/msg/LaserScan",
            "RIHS01_64c191398013af96509d518dac71d5164f9382553fce5c1f8cca5be7924bd828",
        ),
        (
            "geometry_msgs/msg/PoseStamped",
            "RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8",
        ),
    ]
    .into_iter()
    .collect();
    assert!(summary.channels.len() > 20, "the analysis's topics and the recording's");
    for channel in summary.channels.values() {
        let schema = channel.schema.as_ref().unwrap_or_else(|| panic!("{}: no schema", channel.topic));
        assert_eq!(schema.encoding, "ros2msg", "{}", channel.topic);
        assert_eq!(channel.message_encoding, "cdr", "{}", channel.topic);
        assert_eq!(
            channel.metadata.get("topic_type_hash").map(String::as_str),
            Some(published[schema.name.as_str()]),
            "{}",
            channel.topic
        );
        let qos = channel.metadata.get("offered_qos_profiles").expect("offered_qos_profiles");
        let profiles: Vec<BTreeMap<String, serde_yaml::Value>> =
            serde_yaml::from_str(qos).expect("a YAML list");
        assert_eq!(profiles.len(), 1, "{qos}");
        let p = &profiles[0];
        for (key, value) in [
            ("history", "keep_last"),
            ("reliability", "reliable"),
            ("durability", "volatile"),
            ("liveliness", "automatic"),
        ] {
            assert_eq!(p[key].as_str(), Some(value), "{key}: {qos}");
        }
        for key in ["deadline", "lifespan", "liveliness_lease_duration"] {
            assert_eq!(p[key]["sec"].as_u64(), Some(9_223_372_036), "{key}: {qos}");
            assert_eq!(p[key]["nsec"].as_u64(), Some(854_775_807), "{key}: {qos}");
        }
        assert_eq!(p["avoid_ros_namespace_conventions"].as_bool(), Some(false));
    }
    let metadata: Vec<mcap::records::Metadata> = mcap::read::LinearReader::new(&bytes)
        .unwrap()
        .filter_map(|r| match r.unwrap() {
            mcap::records::Record::Metadata(m) => Some(m),
            _ => None,
        })
        .collect();
    assert_eq!(metadata.len(), 1);
    assert_eq!(metadata[0].name, "rosbag2");
    assert_eq!(metadata[0].metadata.get("ROS_DISTRO").map(String::as_str), Some("jazzy"));
}

#[test]
fn a_silent_input_makes_its_ticks_stale() {
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("imu_dies.mcap");
    // The IMU (50 Hz) stops at t = 10 s; the rest goes on.
    let stop_ns = (1_000_000_000.0 + 10.0) as u64 * 1_000_000_000;
    let drive = common::Drive { duration_s: 25.0, goal_x: 50.0, ..Default::default() };
    let messages: Vec<_> =
        drive.messages().into_iter().filter(|m| m.topic != "/imu/data" || m.t_ns <= stop_ns).collect();
    common::write_mcap(&rec, messages);
    let (_, analysis) = analyze_file(&rec, &husky(), &mut |_| {}).unwrap();
    let ticks = analysis.ticks();
    for k in 0..analysis.len() {
        let t = ticks.time_s(k);
        let silent: Vec<Input> = ticks.silent_inputs(k).collect();
        let status = diagnostics::diagnostic_status(&analysis, k);
        let value = |key: &str| status.values.iter().find(|v| v.key == key).map(|v| v.value.clone());
        if (11.0..13.0).contains(&t) {
            continue; // the IMU's last message is within one period of 10 s
        }
        if t < 11.0 {
            // Silent for less than 2 s: not yet.
            assert!(silent.is_empty(), "t = {t}: {silent:?}");
            assert_eq!(value("silent").as_deref(), Some(""));
        } else {
            assert_eq!(silent, [Input::Imu], "t = {t}");
            assert_eq!(status.level, Level::Stale as u8, "t = {t}");
            assert_eq!(value("silent").as_deref(), Some("imu"));
            assert!(status.message.contains("imu (/imu/data)"), "{}", status.message);
        }
    }
}

// ---- the official decoders ----

/// The Python interpreter of the tools' virtual environment (`$ROBOT_VITALS_VENV`, else
/// `~/.cache/robot-vitals/venv`, as `.ci/run` makes it), when it has `mcap` and `mcap_ros2`.
fn python_with_mcap() -> Option<PathBuf> {
    common::venv_python_with("mcap, mcap_ros2.decoder")
}

/// Decodes every message with `mcap_ros2.decoder.DecoderFactory` and prints one JSON line per
/// message: topic, log time, and the decoded fields (Float64's `data`; a DiagnosticArray's
/// stamp and its statuses).
const DECODE_PY: &str = r#"
import json, sys
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

with open(sys.argv[1], "rb") as f:
    reader = make_reader(f, decoder_factories=[DecoderFactory()])
    for schema, channel, message, m in reader.iter_decoded_messages():
        row = {"topic": channel.topic, "log_time": message.log_time, "schema": schema.name}
        if schema.name == "std_msgs/msg/Float64":
            row["data"] = float(m.data).hex()
        elif schema.name == "diagnostic_msgs/msg/DiagnosticArray":
            row["stamp"] = [m.header.stamp.sec, m.header.stamp.nanosec]
            row["status"] = [
                {"level": s.level, "name": s.name, "message": s.message, "hardware_id": s.hardware_id,
                 "values": [[kv.key, kv.value] for kv in s.values]}
                for s in m.status
            ]
        print(json.dumps(row))
"#;

#[test]
fn the_official_python_ros2_decoder_reads_every_message_as_the_csv_says() {
    let Some(python) = python_with_mcap() else {
        robot_vitals::testkit::missing_tool(
            "the Python decoder check: no venv with `mcap` and `mcap-ros2-support` \
             (pip install mcap mcap-ros2-support into ~/.cache/robot-vitals/venv; .ci/run does)",
        );
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let rec = sample("stuck.mcap");
    let out = dir.path().join("vitals.mcap");
    analyze(&[rec.as_os_str(), "--out".as_ref(), out.as_os_str(), "--with-input".as_ref()]);
    let script = dir.path().join("decode.py");
    std::fs::write(&script, DECODE_PY).unwrap();
    let run = Command::new(&python).arg(&script).arg(&out).output().expect("run python");
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let (_, analysis) = analyze_file(&rec, &husky(), &mut |_| {}).unwrap();
    let (_, by_crate) = read_with_crate(&out);
    let rows: Vec<serde_json::Value> = String::from_utf8_lossy(&run.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).expect("a JSON line"))
        .collect();
    // Every message decoded, the recording's copies too.
    assert_eq!(rows.len(), by_crate.len());
    // Rebuild the messages from what Python decoded and check them as the CSV says, so that the
    // two decoders are held to the same values.
    let csv = Csv::of(&analysis);
    let (floats, diags) = decode_analysis(&by_crate);
    let mut python_floats = Floats::new();
    let mut python_diags = Vec::new();
    for row in &rows {
        let topic = row["topic"].as_str().unwrap().to_owned();
        let t = row["log_time"].as_u64().unwrap();
        if let Some(hex) = row["data"].as_str() {
            python_floats.entry(topic).or_default().insert(t, parse_hex_float(hex));
        } else if topic == DIAGNOSTICS_TOPIC {
            python_diags.push((t, row.clone()));
        }
    }
    assert_eq!(python_floats.len(), floats.len());
    for (topic, values) in &floats {
        let got = &python_floats[topic];
        assert_eq!(got.len(), values.len(), "{topic}");
        for (t, v) in values {
            assert_eq!(got[t].to_bits(), v.to_bits(), "{topic} at {t}");
        }
    }
    assert_eq!(python_diags.len(), diags.len());
    for (k, ((t, row), (_, d))) in python_diags.iter().zip(&diags).enumerate() {
        assert_eq!(*t, analysis.ticks().time_ns(k));
        let status = &row["status"][0];
        assert_eq!(status["level"].as_u64(), Some(u64::from(d.level)), "tick {k}");
        assert_eq!(status["name"], "robot_vitals: health");
        assert_eq!(status["message"].as_str(), Some(d.message.as_str()));
        let values: Vec<(String, String)> = status["values"]
            .as_array()
            .unwrap()
            .iter()
            .map(|kv| (kv[0].as_str().unwrap().to_owned(), kv[1].as_str().unwrap().to_owned()))
            .collect();
        assert_eq!(values, d.values, "tick {k}");
        let health = values.iter().find(|(key, _)| key == "health").map(|(_, v)| v.as_str());
        assert_eq!(health, Some(csv.cell("health", k)), "tick {k}");
    }
}

/// Python's `float.hex()` text (`0x1.8000000000000p+0`, `-0x0.0p+0`, `inf`, `nan`) as an f64.
fn parse_hex_float(text: &str) -> f64 {
    match text {
        "inf" => return f64::INFINITY,
        "-inf" => return f64::NEG_INFINITY,
        "nan" => return f64::NAN,
        _ => {}
    }
    let (negative, rest) = match text.strip_prefix('-') {
        Some(r) => (true, r),
        None => (false, text),
    };
    let rest = rest.strip_prefix("0x").expect("0x");
    let (mantissa, exponent) = rest.split_once('p').expect("p");
    let (int, frac) = mantissa.split_once('.').unwrap_or((mantissa, ""));
    let mut value = u64::from_str_radix(int, 16).expect("hex") as f64;
    for (i, digit) in frac.chars().enumerate() {
        value += f64::from(digit.to_digit(16).expect("hex digit")) * 16f64.powi(-(i as i32 + 1));
    }
    let value = value * 2f64.powi(exponent.parse().expect("exponent"));
    if negative { -value } else { value }
}

#[test]
fn rerun_mcap_check_finds_no_issue() {
    let bin = std::env::var_os("RERUN_BIN")
        .map(PathBuf::from)
        .or_else(|| python_with_mcap().map(|p| p.with_file_name("rerun")))
        .unwrap_or_else(|| "rerun".into());
    let has_check =
        Command::new(&bin).args(["mcap", "check", "--help"]).output().is_ok_and(|o| o.status.success());
    if !has_check {
        robot_vitals::testkit::missing_tool(
            "`rerun mcap check`: no `rerun` command with it (pip install rerun-sdk==0.36.3)",
        );
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let rec = sample("uneven_terrain.mcap");
    for (name, with_input) in [("vitals.mcap", false), ("both.mcap", true)] {
        let out = dir.path().join(name);
        let mut args = vec![rec.as_os_str(), "--out".as_ref(), out.as_os_str()];
        if with_input {
            args.push("--with-input".as_ref());
        }
        analyze(&args);
        // --full decodes the payloads too (the ROS 2 header stamps become a timeline).
        let run = Command::new(&bin).args(["mcap", "check", "--full"]).arg(&out).output().expect("run rerun");
        let text = String::from_utf8_lossy(&run.stdout).into_owned() + &String::from_utf8_lossy(&run.stderr);
        assert!(run.status.success(), "{name}: {text}");
        let rows: Vec<&str> = text.lines().filter(|l| l.contains(" /")).collect();
        assert_eq!(rows.len(), 1 + float_topics().len() + if with_input { 5 } else { 0 }, "{name}: {text}");
        for row in rows {
            assert!(row.starts_with("ok ") && row.trim_end().ends_with('—'), "{name}: {row}");
        }
    }
}
