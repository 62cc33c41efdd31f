//! `robot-vitals monitor` over Zenoh, on loopback only: a sample recording's messages published
//! through a second Zenoh session in this process (peer mode, multicast scouting off, no
//! router: the monitor listens on `tcp/127.0.0.1:<free port>` and the test's sessions connect
//! to it) at 20× real time give, tick by tick, what `analyze --out x.csv` gives on the
//! recording (with `--stamps header`); the published `/diagnostics` and `/robot_vitals/health`
//! decode, with a CDR decoder written here from the rules, to those values. A malformed
//! payload, a wrong type on a key and a peer that vanishes each give a warning (rate-limited)
//! and the monitor goes on; the inputs of the vanished peer go STALE. Every wait is bounded and
//! every monitor stops by itself.

#![cfg(feature = "live")]

use crate::common;
use crate::common::husky;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, channel};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use common::cdr::{CdrReader, decode_float64};
use common::zenoh::{Recorded, free_port, key, loopback_options, messages, peer, replay};
use robot_vitals::live::zenoh::{self, Wait as _};
use robot_vitals::live::{self, KeyFormat, LiveSession, MonitorOptions, MonitorReport, Stamps};
use robot_vitals::recording::RosType;

const SAMPLES: [&str; 5] = ["nominal", "laser_noise", "uneven_terrain", "high_friction", "stuck"];

fn sample(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("sample_data").join(format!("{name}.mcap"))
}

/// `analyze <recording> --out x.csv` through the binary, as a user runs it.
fn analyze_csv(recording: &Path, dir: &Path) -> String {
    let out = dir.join(format!("{}.offline.csv", recording.file_stem().unwrap().to_string_lossy()));
    let status = Command::new(env!("CARGO_BIN_EXE_robot-vitals"))
        .arg("analyze")
        .arg(recording)
        .args(["--profile", "husky", "--out"])
        .arg(&out)
        .output()
        .expect("run analyze");
    assert!(status.status.success(), "analyze failed: {}", String::from_utf8_lossy(&status.stderr));
    std::fs::read_to_string(&out).expect("the CSV")
}

fn csv_of(analysis: &robot_vitals::analysis::Analysis) -> String {
    let mut out = Vec::new();
    robot_vitals::report::write_csv(analysis, &mut out).expect("CSV");
    String::from_utf8(out).expect("UTF-8")
}

/// The CSV's rows as column name → cell.
fn rows(csv: &str) -> Vec<BTreeMap<String, String>> {
    let mut reader = ::csv::Reader::from_reader(csv.as_bytes());
    let header: Vec<String> = reader.headers().expect("header").iter().map(str::to_owned).collect();
    reader
        .records()
        .map(|r| header.iter().cloned().zip(r.expect("row").iter().map(str::to_owned)).collect())
        .collect()
}

#[test]
fn the_engine_fed_a_recordings_messages_one_by_one_equals_analyze_on_every_sample() {
    let dir = tempfile::tempdir().expect("tempdir");
    for name in SAMPLES {
        let path = sample(name);
        let offline = analyze_csv(&path, dir.path());
        for stamps in [Stamps::Header, Stamps::Receive] {
            let mut live = LiveSession::new(&husky(), stamps);
            for (topic, ty, t, data) in messages(&path) {
                // With receive times, a receive time equal to the log time (a perfect link).
                let ty = keys_type(ty);
                live.offer(&topic, Some(&ty), t, &data);
            }
            live.finish();
            let stats = live.stats();
            assert_eq!(stats.received, stats.used, "{name}: every message sampled: {stats:?}");
            let closed = live.analysis().clone().with_open_end(false);
            assert_eq!(
                csv_of(&closed),
                offline,
                "{name} ({stamps:?}): the live analysis differs from analyze's"
            );
            // A tuning window retunes a snapshot as it retunes a recording's analysis.
            let mut retuned = husky();
            retuned.set_param(robot_vitals::vitals::by_id("velocity").unwrap(), "a", 3.0);
            retuned.health.window = 7;
            let mut snapshot = live.snapshot();
            snapshot.update(&retuned);
            let fresh =
                robot_vitals::analysis::Analysis::new(snapshot.ticks().clone(), &retuned).with_open_end(true);
            assert_eq!(
                csv_of(&snapshot),
                csv_of(&fresh),
                "{name}: a retuned snapshot differs from a fresh analysis"
            );
        }
    }
}

#[test]
fn a_first_header_stamp_far_ahead_of_the_receive_clock_is_refused_and_the_stream_goes_on() {
    let all = messages(&sample("nominal"));
    let mut live = LiveSession::new(&husky(), Stamps::Header);
    let (topic, ty, t, data) = all.iter().find(|m| m.0 == "/odometry/filtered").expect("odometry");
    // Stamped a day after it is received, as a robot with a wrong clock would.
    let mut ahead = data.clone();
    let sec = i32::from_le_bytes(ahead[4..8].try_into().unwrap()) + 86_400;
    ahead[4..8].copy_from_slice(&sec.to_le_bytes());
    let step = live.offer(topic, Some(&keys_type(*ty)), *t, &ahead);
    assert!(step.ticks.is_empty() && step.messages.is_empty());
    assert_eq!(live.stats().undecodable, 1);
    assert!(live.take_warnings().iter().any(|w| w.contains("ahead of the stream's time")));
    // The stream as recorded then gives its ticks: the grid did not start a day ahead.
    for (topic, ty, t, data) in &all {
        live.offer(topic, Some(&keys_type(*ty)), *t, data);
    }
    live.finish();
    assert!(live.analysis().ticks().len() >= 40, "{}", live.analysis().ticks().len());
    // A first stamp behind the receive clock (simulated time from 0) is taken.
    let mut sim = LiveSession::new(&husky(), Stamps::Header);
    sim.offer(topic, Some(&keys_type(*ty)), *t + 86_400_000_000_000, data);
    sim.finish();
    assert_eq!((sim.stats().undecodable, sim.stats().used), (0, 1));
}

#[test]
fn a_header_stamp_far_ahead_is_refused_rather_than_leapt_to() {
    let all = messages(&sample("nominal"));
    let mut live = LiveSession::new(&husky(), Stamps::Header);
    for (topic, ty, t, data) in &all[..500] {
        live.offer(topic, Some(&keys_type(*ty)), *t, data);
    }
    let ticks = live.analysis().ticks().len();
    let (topic, ty, t, data) = all[500..].iter().find(|m| m.0 == "/odometry/filtered").expect("odometry");
    // The same message stamped a day later, received on time.
    let mut ahead = data.clone();
    let sec = i32::from_le_bytes(ahead[4..8].try_into().unwrap()) + 86_400;
    ahead[4..8].copy_from_slice(&sec.to_le_bytes());
    let step = live.offer(topic, Some(&keys_type(*ty)), *t, &ahead);
    assert!(step.ticks.is_empty() && step.messages.is_empty());
    assert_eq!(live.analysis().ticks().len(), ticks, "the grid did not leap");
    assert_eq!(live.stats().undecodable, 1);
    assert!(live.take_warnings().iter().any(|w| w.contains("ahead of the stream's time")));
    // And the stream goes on (the messages held for reordering sampled at the end).
    live.offer(topic, Some(&keys_type(*ty)), *t, data);
    live.finish();
    assert_eq!(live.stats().used, 501);
}

/// The type as an `rmw_zenoh` key names it, read back (`nav_msgs/msg/Odometry`).
fn keys_type(ty: RosType) -> String {
    live::keys::ros_type(&live::keys::dds_type(ty.ros2_name())).expect("a DDS name")
}

// ---- Zenoh on loopback ----

/// A monitor listening on `port` in a thread of its own, stopping by itself after `limit`.
struct Monitor {
    stop: Arc<AtomicBool>,
    warnings: Receiver<String>,
    thread: JoinHandle<MonitorReport>,
}

fn monitor(
    port: u16,
    stamps: Stamps,
    record: Option<PathBuf>,
    csv: Option<PathBuf>,
    limit: Duration,
) -> Monitor {
    monitor_keyed(port, KeyFormat::RmwZenoh, stamps, record, csv, limit)
}

fn monitor_keyed(
    port: u16,
    key_format: KeyFormat,
    stamps: Stamps,
    record: Option<PathBuf>,
    csv: Option<PathBuf>,
    limit: Duration,
) -> Monitor {
    let options = MonitorOptions { key_format, stamps, record, csv, ..loopback_options(port, limit) };
    let stop = Arc::new(AtomicBool::new(false));
    let (tx, warnings) = channel();
    let flag = Arc::clone(&stop);
    let thread = std::thread::spawn(move || {
        live::run(&options, &flag, &mut [], &mut |w| {
            let _ = tx.send(w.to_owned());
        })
        .expect("the monitor runs")
    });
    Monitor { stop, warnings, thread }
}

impl Monitor {
    /// Waits for a warning containing `text`, at most `timeout`.
    fn wait_warning(&self, text: &str, timeout: Duration) -> Option<String> {
        let until = Instant::now() + timeout;
        while let Some(left) = until.checked_duration_since(Instant::now()) {
            match self.warnings.recv_timeout(left) {
                Ok(w) if w.contains(text) => return Some(w),
                Ok(_) => {}
                Err(_) => return None,
            }
        }
        None
    }

    fn stop(self) -> (MonitorReport, Vec<String>) {
        self.stop.store(true, Ordering::Relaxed);
        let report = self.thread.join().expect("the monitor's thread");
        (report, self.warnings.try_iter().collect())
    }
}

/// Waits until the monitor's subscriptions, and the test session's own, are in place.
fn until_subscribed(session: &zenoh::Session, monitor: &Monitor) {
    common::zenoh::until_subscribed(session, &mut |wait| {
        monitor.wait_warning("which its inputs do not take", wait).is_some()
    });
}

/// What the test session received from the monitor: key → payloads in order.
type Received = Arc<Mutex<Vec<(String, Vec<u8>)>>>;

fn observe(session: &zenoh::Session) -> (Received, Vec<zenoh::pubsub::Subscriber<()>>) {
    let got: Received = Arc::default();
    let mut subs = Vec::new();
    for k in ["0/diagnostics/*/*", "0/robot_vitals/health/*/*", "0/robot_vitals/alarm/*/*"] {
        let got = Arc::clone(&got);
        subs.push(
            session
                .declare_subscriber(k)
                .callback(move |s| {
                    got.lock()
                        .unwrap()
                        .push((s.key_expr().as_str().to_owned(), s.payload().to_bytes().into_owned()))
                })
                .wait()
                .expect("subscribe"),
        );
    }
    (got, subs)
}

/// A `diagnostic_msgs/msg/DiagnosticArray`: its health status (the vitals' are checked for
/// their layout as it is decoded).
#[derive(Debug)]
struct Diagnostic {
    stamp_ns: u64,
    level: u8,
    name: String,
    message: String,
    hardware_id: String,
    values: BTreeMap<String, String>,
}

fn decode_diagnostics(data: &[u8]) -> Diagnostic {
    let mut r = CdrReader::new(data);
    let sec = r.i32();
    let nanosec = r.u32();
    assert_eq!(r.string(), "", "no frame");
    let statuses = r.u32();
    assert_eq!(
        statuses as usize,
        1 + robot_vitals::vitals::REGISTRY.len(),
        "the health's status, then the vitals'"
    );
    let common::cdr::DiagnosticStatus { level, name, message, hardware_id, values } =
        common::cdr::decode_status(&mut r);
    let values = values.into_iter().collect();
    // The vitals' statuses: each named after its vital, with its signal, event and P.
    for vital in robot_vitals::vitals::REGISTRY.iter() {
        r.u8();
        assert_eq!(r.string(), format!("robot_vitals: {}", vital.id()));
        r.string();
        assert_eq!(r.string(), hardware_id);
        assert_eq!(r.u32(), 3);
        for key in ["signal", "event", "p"] {
            assert_eq!(r.string(), key);
            r.string();
        }
    }
    r.end();
    Diagnostic {
        stamp_ns: sec as u64 * 1_000_000_000 + u64::from(nanosec),
        level,
        name,
        message,
        hardware_id,
        values,
    }
}

fn split(got: &Received) -> (Vec<Diagnostic>, Vec<f64>) {
    let got = got.lock().unwrap();
    let diagnostics = got
        .iter()
        .filter(|(k, _)| k.starts_with("0/diagnostics/"))
        .map(|(k, p)| {
            assert_eq!(
                k,
                &format!(
                    "0/diagnostics/diagnostic_msgs::msg::dds_::DiagnosticArray_/{}",
                    live::keys::DIAGNOSTIC_ARRAY_HASH
                )
            );
            decode_diagnostics(p)
        })
        .collect();
    let health = got
        .iter()
        .filter(|(k, _)| k.starts_with("0/robot_vitals/health/"))
        .map(|(k, p)| {
            assert_eq!(
                k,
                &format!("0/robot_vitals/health/std_msgs::msg::dds_::Float64_/{}", live::keys::FLOAT64_HASH)
            );
            decode_float64(p)
        })
        .collect();
    (diagnostics, health)
}

/// The alarm's `std_msgs/Bool`s received, in order.
fn alarms(got: &Received) -> Vec<bool> {
    let got = got.lock().unwrap();
    got.iter()
        .filter(|(k, _)| k.starts_with("0/robot_vitals/alarm/"))
        .map(|(k, p)| {
            assert_eq!(
                k,
                &format!("0/robot_vitals/alarm/std_msgs::msg::dds_::Bool_/{}", live::keys::BOOL_HASH)
            );
            common::cdr::decode_bool(p)
        })
        .collect()
}

#[test]
fn a_stuck_robot_through_the_monitor_raises_and_clears_the_alarm_as_the_rule_says() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = sample("stuck");
    let offline_rows = rows(&analyze_csv(&path, dir.path()));
    let recorded = messages(&path);
    let port = free_port();
    let m = monitor(port, Stamps::Header, None, None, Duration::from_secs(60));
    let session = peer(port);
    let (got, _subs) = observe(&session);
    until_subscribed(&session, &m);
    replay(&session, &recorded, 20.0);
    std::thread::sleep(Duration::from_millis(1500));
    let _ = m.stop();
    session.close().wait().expect("close");
    // One Bool a tick, each the CSV's alarm column (tests/it/alarm.rs checks that column against
    // the rule's definition), so every rise and fall is where the rule puts it.
    let published = alarms(&got);
    let expected: Vec<bool> = offline_rows.iter().map(|r| !r["alarm"].is_empty()).collect();
    assert!(published.len() >= expected.len(), "{} alarms for {} ticks", published.len(), expected.len());
    assert_eq!(&published[..expected.len()], expected.as_slice());
    // The stuck hold (10–25 s) raises it once, and it clears once the robot goes on.
    let rises = (1..expected.len()).filter(|&k| expected[k] && !expected[k - 1]).count();
    assert_eq!(rises, 1, "{expected:?}");
    let first = expected.iter().position(|a| *a).expect("raised");
    assert!((10..=15).contains(&first), "raised at tick {first}");
    assert!(!expected[expected.len() - 1], "cleared by the end");
}

#[test]
fn a_recording_published_at_20x_over_zenoh_gives_analyzes_numbers_tick_by_tick() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = sample("nominal");
    let offline = analyze_csv(&path, dir.path());
    let offline_rows = rows(&offline);
    let recorded = messages(&path);
    for (_, _, t, data) in &recorded {
        assert_eq!(
            live::engine::header_stamp_ns(data),
            Some(*t),
            "the sample's header stamps are its log times"
        );
    }
    let port = free_port();
    let (record, csv) = (dir.path().join("live.mcap"), dir.path().join("live.csv"));
    let m = monitor(port, Stamps::Header, Some(record.clone()), Some(csv.clone()), Duration::from_secs(60));
    let session = peer(port);
    let (got, _subs) = observe(&session);
    until_subscribed(&session, &m);
    let started = Instant::now();
    replay(&session, &recorded, 20.0);
    let wall = started.elapsed();
    // Let the last messages through, then Ctrl-C (the stop flag).
    std::thread::sleep(Duration::from_millis(500));
    let (report, _) = m.stop();
    session.close().wait().expect("close");
    let stats = report.stats;
    assert_eq!(
        stats.used,
        recorded.len() as u64,
        "every message sampled: {stats:?}, {} dropped",
        report.dropped
    );
    // Published on a 20× schedule: well under the recording's own span even on a loaded machine.
    let span = Duration::from_nanos(recorded.last().unwrap().2 - recorded[0].2);
    assert!(wall < span / 4, "published at 20× of {span:?}: took {wall:?}");

    // The monitor's own CSV is analyze's, byte for byte.
    let live_csv = std::fs::read_to_string(&csv).expect("the monitor's CSV");
    assert_eq!(live_csv, offline, "monitor --out differs from analyze --out");

    // What it published, decoded here: one array a second (every tick at 1 Hz), each with the
    // CSV row's cells, and the health of each tick where defined.
    let (diagnostics, health) = split(&got);
    assert!(
        diagnostics.len() >= offline_rows.len(),
        "{} arrays for {} ticks",
        diagnostics.len(),
        offline_rows.len()
    );
    let start_ns = recorded.iter().find(|m| m.0 == "/move_base_simple/goal").map(|m| m.2).expect("a goal");
    for (k, (row, d)) in offline_rows.iter().zip(&diagnostics).enumerate() {
        assert_eq!(d.stamp_ns, start_ns + k as u64 * 1_000_000_000, "array {k} is stamped on the 1 Hz grid");
        assert_eq!(d.name, "robot_vitals: health");
        assert_eq!(d.hardware_id, "clearpath_husky_a200");
        for (column, cell) in row {
            if column == "time_s" {
                continue;
            }
            assert_eq!(d.values.get(column), Some(cell), "tick {k}, {column}");
        }
        let expected_level = match row["health"].parse::<f64>() {
            // The warm-up: OK, saying so (a STALE item would turn the aggregator's group ERROR).
            Err(_) => 0,
            // ERROR is the alarm (its rule and latch); below the level without it, a warning.
            Ok(_) if !row["alarm"].is_empty() => 2,
            Ok(h) if h <= -1.2 => 1,
            Ok(_) => 0,
        };
        assert_eq!(d.level, expected_level, "tick {k}: {}", d.message);
        if row["health"].is_empty() {
            // Live, the monitor cannot know yet when the health will be defined.
            let prefix = format!("warming up ({} of at least ", k + 1);
            assert!(d.message.starts_with(&prefix), "tick {k}: {}", d.message);
        }
    }
    let offline_health: Vec<f64> = offline_rows.iter().filter_map(|r| r["health"].parse().ok()).collect();
    assert!(!offline_health.is_empty());
    assert_eq!(
        &health[..offline_health.len()],
        offline_health.as_slice(),
        "the Float64 health, tick by tick"
    );

    // The recording replays to the same numbers.
    let replayed = analyze_csv(&record, dir.path());
    assert_eq!(replayed, offline, "analyze of monitor --record differs");
}

#[test]
fn a_malformed_payload_and_a_wrong_type_are_warned_of_at_a_limited_rate_and_the_monitor_goes_on() {
    let port = free_port();
    let m = monitor(port, Stamps::Receive, None, None, Duration::from_secs(60));
    let session = peer(port);
    until_subscribed(&session, &m);
    let recorded = messages(&sample("nominal"));
    let odom = key("/odometry/filtered", "nav_msgs/msg/Odometry");
    let imu_on_odom = key("/odometry/filtered", "sensor_msgs/msg/Imu");
    let mut rng = 12345u64;
    for i in 0..200u64 {
        // Malformed: random bytes, a cut message, an absurd string length.
        rng = rng.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        let payload = match i % 3 {
            0 => [vec![0x7f], rng.to_le_bytes().repeat((i % 7) as usize + 1)].concat(),
            1 => recorded.iter().find(|m| m.0 == "/odometry/filtered").unwrap().3[..30].to_vec(),
            _ => [vec![0, 1, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0], vec![0xff; 8]].concat(),
        };
        session.put(&odom, payload).wait().unwrap();
        session.put(&imu_on_odom, vec![0, 1, 0, 0]).wait().unwrap();
    }
    // Then good messages still go in.
    let good = recorded.iter().filter(|m| m.0 == "/odometry/filtered").take(20);
    for m in good {
        session.put(&odom, m.3.clone()).wait().unwrap();
    }
    let decoded = m.wait_warning("does not decode", Duration::from_secs(10));
    assert!(decoded.is_some(), "no warning of the malformed payloads");
    std::thread::sleep(Duration::from_millis(500));
    let (report, later) = m.stop();
    session.close().wait().unwrap();
    let s = report.stats;
    assert_eq!(s.undecodable, 200, "{s:?}");
    assert!(s.wrong_type >= 200, "{s:?}");
    assert_eq!(s.used, 20, "the good messages after the bad are sampled: {s:?}");
    // Rate-limited: a handful of lines for 400 bad messages, not 400.
    let lines = later.len() + 2;
    assert!(lines <= 6, "{lines} warnings: {later:?}");
}

#[test]
fn a_peer_that_vanishes_leaves_its_inputs_stale_and_the_monitor_running() {
    let port = free_port();
    let m = monitor(port, Stamps::Receive, None, None, Duration::from_secs(60));
    let observer = peer(port);
    let (got, _subs) = observe(&observer);
    let robot = peer(port);
    until_subscribed(&robot, &m);
    // One and a half seconds of the nominal run, at its own pace, then the robot's session ends.
    let recorded: Vec<Recorded> = {
        let all = messages(&sample("nominal"));
        let t0 = all[0].2;
        all.into_iter().filter(|m| m.2 - t0 < 1_500_000_000).collect()
    };
    replay(&robot, &recorded, 1.0);
    robot.close().wait().expect("close the robot's session");
    // Silent for more than 2 s: the next arrays are STALE, naming the silent inputs.
    let until = Instant::now() + Duration::from_secs(10);
    let stale = loop {
        let (diagnostics, _) = split(&got);
        if let Some(d) = diagnostics.iter().find(|d| d.level == 3 && d.message.contains("no message on")) {
            break Some(d.message.clone());
        }
        if Instant::now() > until {
            break None;
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    let (report, _) = m.stop();
    observer.close().wait().unwrap();
    let message = stale.expect("no STALE diagnostics after the robot vanished");
    for topic in ["/odometry/filtered", "/imu/data", "/front/scan"] {
        assert!(message.contains(topic), "{message}");
    }
    // The monitor kept ticking on the clock after the robot went.
    assert!(report.analysis.ticks().len() >= 4, "{} ticks", report.analysis.ticks().len());
}

#[test]
fn zenoh_bridge_ros2dds_keys_are_the_topic_names_alone() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = sample("stuck");
    let offline = analyze_csv(&path, dir.path());
    let port = free_port();
    let csv = dir.path().join("live.csv");
    let m = monitor_keyed(
        port,
        KeyFormat::Ros2Dds,
        Stamps::Header,
        None,
        Some(csv.clone()),
        Duration::from_secs(60),
    );
    let session = peer(port);
    let health: Received = Arc::default();
    let got = Arc::clone(&health);
    let _sub = session
        .declare_subscriber("robot_vitals/health")
        .callback(move |s| {
            got.lock().unwrap().push((s.key_expr().as_str().to_owned(), s.payload().to_bytes().into_owned()))
        })
        .wait()
        .expect("subscribe");
    // No type in a bridge's key to get wrong: a payload too short to hold a header stamp is the probe.
    let until = Instant::now() + Duration::from_secs(20);
    while m.wait_warning("no readable header stamp", Duration::from_millis(100)).is_none() {
        assert!(Instant::now() < until, "the monitor never answered on loopback");
        session.put("odometry/filtered", vec![0u8, 1, 0, 0]).wait().unwrap();
    }
    let recorded = messages(&path);
    let publishers: BTreeMap<String, zenoh::pubsub::Publisher<'static>> = recorded
        .iter()
        .map(|m| m.0.trim_start_matches('/').to_owned())
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .map(|k| (k.clone(), session.declare_publisher(k).wait().expect("publisher")))
        .collect();
    let (first, start) = (recorded[0].2, Instant::now());
    for (topic, _, t, data) in &recorded {
        let due = Duration::from_secs_f64((t - first) as f64 * 1e-9 / 20.0);
        if let Some(wait) = due.checked_sub(start.elapsed()) {
            std::thread::sleep(wait);
        }
        publishers[topic.trim_start_matches('/')].put(data.clone()).wait().expect("put");
    }
    std::thread::sleep(Duration::from_millis(500));
    let (report, _) = m.stop();
    session.close().wait().unwrap();
    assert_eq!(report.stats.used, recorded.len() as u64, "{:?}", report.stats);
    assert_eq!(
        std::fs::read_to_string(&csv).expect("CSV"),
        offline,
        "the bridge's keys give analyze's numbers"
    );
    let health = health.lock().unwrap();
    assert!(
        !health.is_empty()
            && health.iter().all(|(k, p)| k == "robot_vitals/health" && decode_float64(p).is_finite())
    );
}

#[test]
fn the_queue_to_the_engine_holds_at_most_its_bytes_and_counts_what_it_drops() {
    use robot_vitals::live::session::{Inbox, QUEUE_BYTES};
    let port = free_port();
    let connection = live::Connection {
        mode: live::Mode::Peer,
        connect: Vec::new(),
        listen: vec![format!("tcp/127.0.0.1:{port}")],
        config: None,
    };
    let session = connection.open().expect("the monitor's session");
    let inbox = Inbox::subscribe(&session, &["big".to_owned()]).expect("subscribe");
    let robot = peer(port);
    let payload = vec![7u8; 1 << 20];
    let put = |p: &[u8]| {
        robot
            .put("big", p.to_vec())
            .congestion_control(zenoh::qos::CongestionControl::Block)
            .wait()
            .expect("put")
    };
    // Until the subscription has reached the robot's session, nothing arrives.
    let started = Instant::now();
    loop {
        put(&payload);
        if inbox.recv_timeout(Duration::from_millis(50)).is_some() {
            break;
        }
        assert!(started.elapsed() < Duration::from_secs(10), "the peer never connected");
    }
    while inbox.try_recv().is_some() {}
    // 48 MiB in 1 MiB samples with nobody taking them: the queue keeps 16 MiB and drops the rest.
    let before = inbox.dropped();
    for _ in 0..48 {
        put(&payload);
    }
    let settle = Instant::now();
    while inbox.dropped() - before < 32 && settle.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(20));
    }
    let mut held = 0;
    while let Some(sample) = inbox.recv_timeout(Duration::from_millis(200)) {
        held += sample.payload.len();
    }
    assert!(held <= QUEUE_BYTES, "{held} bytes queued");
    assert!(held >= QUEUE_BYTES - (1 << 20), "{held} bytes queued: the bound, not less");
    assert_eq!(inbox.dropped() - before, 48 - (held >> 20) as u64, "every sample not queued is counted");
}
