//! `robot-vitals monitor` as a user runs it, stopped by Ctrl-C (SIGINT): the recording, the CSV
//! and (with the `viz` feature) the `.rrd` it was writing are complete and readable, and give
//! `analyze`'s numbers. A sample recording is published at 20× from a Zenoh session of this test
//! that listens on `tcp/127.0.0.1:<free port>` (multicast scouting off); the monitor connects to
//! it. Every wait is bounded; a monitor that does not stop is killed and the test fails.

#![cfg(all(feature = "live", unix))]

use crate::common;
use std::io::{BufRead as _, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::mpsc::channel;
use std::time::{Duration, Instant};

use robot_vitals::live::keys;
use robot_vitals::live::zenoh::{self, Wait as _};

fn sample(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("sample_data").join(format!("{name}.mcap"))
}

fn analyze_csv(recording: &Path, out: &Path) -> String {
    let status = Command::new(env!("CARGO_BIN_EXE_robot-vitals"))
        .arg("analyze")
        .arg(recording)
        .args(["--profile", "husky", "--out"])
        .arg(out)
        .output()
        .expect("run analyze");
    assert!(status.status.success(), "analyze: {}", String::from_utf8_lossy(&status.stderr));
    std::fs::read_to_string(out).expect("the CSV")
}

fn key(topic: &str, ros_type: &str) -> String {
    format!("0/{}/{}/RIHS01_{}", topic.trim_start_matches('/'), keys::dds_type(ros_type), "0".repeat(64))
}

#[test]
fn ctrl_c_leaves_a_complete_recording_csv_and_rrd_with_analyzes_numbers() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = sample("nominal");
    let offline = analyze_csv(&path, &dir.path().join("offline.csv"));

    let port = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
    let mut config = zenoh::Config::default();
    config.insert_json5("mode", "\"peer\"").unwrap();
    config.insert_json5("scouting/multicast/enabled", "false").unwrap();
    config.insert_json5("listen/endpoints", &format!("[\"tcp/127.0.0.1:{port}\"]")).unwrap();
    let session = zenoh::open(config).wait().expect("the robot's session");

    let (record, csv, rrd) =
        (dir.path().join("live.mcap"), dir.path().join("live.csv"), dir.path().join("live.rrd"));
    let mut command = Command::new(env!("CARGO_BIN_EXE_robot-vitals"));
    command
        .args(["monitor", "--profile", "husky", "--stamps", "header", "--duration", "60", "--connect"])
        .arg(format!("tcp/127.0.0.1:{port}"))
        .arg("--record")
        .arg(&record)
        .arg("--out")
        .arg(&csv)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    if cfg!(feature = "viz") {
        command.arg("--save").arg(&rrd);
    }
    let mut child = command.spawn().expect("start the monitor");
    let (tx, warnings) = channel::<String>();
    let stderr = child.stderr.take().expect("stderr");
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            let _ = tx.send(line);
        }
    });

    // A wrong type on a mapped topic until the monitor says so: then it is subscribed.
    let probe = key("/odometry/filtered", "std_msgs/msg/String");
    let until = Instant::now() + Duration::from_secs(30);
    let mut ready = false;
    while !ready && Instant::now() < until {
        session.put(&probe, vec![0u8, 1, 0, 0]).wait().unwrap();
        while let Ok(line) = warnings.recv_timeout(Duration::from_millis(100)) {
            ready |= line.contains("which its inputs do not take");
        }
    }
    if !ready {
        let _ = child.kill();
        panic!("the monitor never subscribed");
    }

    // The recording at 20× its own pace.
    let mut rec = robot_vitals::recording::open(&path).expect("open");
    let names: Vec<String> = rec.info().topics.iter().map(|t| t.name.clone()).collect();
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    let mut messages = Vec::new();
    rec.read(&names, &mut |m| {
        if let Some(ty) = m.topic.ros_type() {
            messages.push((key(&m.topic.name, ty.ros2_name()), m.log_time_ns, m.data.to_vec()));
        }
    })
    .expect("read");
    let (first, start) = (messages[0].1, Instant::now());
    for (k, t, data) in &messages {
        let due = Duration::from_secs_f64((t - first) as f64 * 1e-9 / 20.0);
        if let Some(wait) = due.checked_sub(start.elapsed()) {
            std::thread::sleep(wait);
        }
        session.put(k, data.clone()).wait().unwrap();
    }
    std::thread::sleep(Duration::from_millis(500));

    // Ctrl-C.
    let pid = child.id().to_string();
    assert!(Command::new("kill").args(["-INT", &pid]).status().expect("kill -INT").success());
    let until = Instant::now() + Duration::from_secs(30);
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait") {
            break status;
        }
        if Instant::now() > until {
            let _ = child.kill();
            panic!("the monitor did not stop on SIGINT");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    session.close().wait().unwrap();
    let mut stdout = String::new();
    std::io::Read::read_to_string(&mut child.stdout.take().unwrap(), &mut stdout).unwrap();
    assert!(status.success(), "monitor exited with {status}: {stdout}");
    assert!(stdout.contains(&format!("{} sampled", messages.len())), "{stdout}");

    assert_eq!(std::fs::read_to_string(&csv).expect("the CSV"), offline, "monitor --out after Ctrl-C");
    let replayed = analyze_csv(&record, &dir.path().join("replayed.csv"));
    assert_eq!(replayed, offline, "analyze of the recording made until Ctrl-C");

    #[cfg(feature = "viz")]
    check_rrd(&rrd, &offline);
}

/// The `.rrd` decodes whole, and its health series is the CSV's health, tick by tick.
#[cfg(feature = "viz")]
fn check_rrd(rrd: &Path, csv: &str) {
    use rerun::external::re_log_encoding::DecoderApp;
    use rerun::external::re_log_types::{LogMsg, StoreKind};

    let file = BufReader::new(std::fs::File::open(rrd).expect("the .rrd"));
    let scalars = rerun::Scalars::descriptor_scalars().component;
    let timeline = rerun::TimelineName::from(robot_vitals::viz::TIMELINE);
    let mut health: Vec<(i64, f64)> = Vec::new();
    for msg in DecoderApp::decode_eager(file).expect("an rrd file") {
        let msg = msg.expect("every message decodes: the file is complete");
        let LogMsg::ArrowMsg(store, arrow) = msg else { continue };
        if store.kind() != StoreKind::Recording {
            continue;
        }
        let chunk = rerun::log::Chunk::from_arrow_msg(&arrow).expect("a chunk");
        if chunk.entity_path().to_string().trim_start_matches('/') != "health/health" {
            continue;
        }
        let times: Vec<i64> =
            chunk.iter_component_indices(timeline, scalars).map(|(t, _)| t.as_i64()).collect();
        let values: Vec<f64> = chunk.iter_slices::<f64>(scalars).map(|s| s[0]).collect();
        health.extend(times.into_iter().zip(values));
    }
    health.sort_by_key(|(t, _)| *t);
    let mut reader = csv::Reader::from_reader(csv.as_bytes());
    let column = reader.headers().unwrap().iter().position(|h| h == "health").unwrap();
    let expected: Vec<f64> = reader.records().filter_map(|r| r.unwrap()[column].parse().ok()).collect();
    assert!(health.len() >= expected.len(), "{} health rows for {} in the CSV", health.len(), expected.len());
    let got: Vec<f64> = health.iter().take(expected.len()).map(|(_, v)| *v).collect();
    assert_eq!(got, expected, "the .rrd's health is the CSV's");
}

/// The Python interpreter of the tools' virtual environment (`$ROBOT_VITALS_VENV`, else
/// `~/.cache/robot-vitals/venv`, as `.ci/run` makes it), when it has `zenoh` (eclipse-zenoh) and
/// `mcap`.
fn python_with_zenoh() -> Option<PathBuf> {
    common::venv_python_with("zenoh, mcap")
}

/// Another program's Zenoh publishing, as a robot's would be: `scripts/zenoh_play.py` (the
/// eclipse-zenoh Python binding, its own process) plays a sample at 20× in each key format, and
/// `monitor` connected to it gives `analyze`'s CSV byte for byte.
#[test]
fn a_recording_played_by_the_python_zenoh_binding_gives_analyzes_numbers_in_both_key_formats() {
    let Some(python) = python_with_zenoh() else {
        robot_vitals::testkit::missing_tool(
            "no venv with eclipse-zenoh and mcap (pip install eclipse-zenoh mcap into \
             ~/.cache/robot-vitals/venv; .ci/run does)",
        );
        return;
    };
    let dir = tempfile::tempdir().expect("tempdir");
    let path = sample("laser_noise");
    let offline = analyze_csv(&path, &dir.path().join("offline.csv"));
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/zenoh_play.py");
    for format in ["rmw_zenoh", "ros2dds"] {
        let port = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
        let endpoint = format!("tcp/127.0.0.1:{port}");
        let mut player = Command::new(&python)
            .arg(&script)
            .arg(&path)
            .args(["--speed", "20", "--wait", "30", "--key-format", format, "--listen", &endpoint])
            .stderr(Stdio::piped())
            .spawn()
            .expect("start the player");
        let csv = dir.path().join(format!("{format}.csv"));
        // The player plays for about 2.5 s once the monitor subscribes; 40 s bounds it all.
        let monitor = Command::new(env!("CARGO_BIN_EXE_robot-vitals"))
            .args(["monitor", "--stamps", "header", "--duration", "40", "--key-format", format])
            .args(["--connect", &endpoint, "--out"])
            .arg(&csv)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start the monitor");
        let until = Instant::now() + Duration::from_secs(40);
        let played = loop {
            if let Some(status) = player.try_wait().expect("wait") {
                break status;
            }
            assert!(Instant::now() < until, "the player never finished");
            std::thread::sleep(Duration::from_millis(50));
        };
        let mut said = String::new();
        std::io::Read::read_to_string(&mut player.stderr.take().unwrap(), &mut said).unwrap();
        let pid = monitor.id().to_string();
        assert!(Command::new("kill").args(["-INT", &pid]).status().expect("kill -INT").success());
        let out = monitor.wait_with_output().expect("the monitor");
        assert!(played.success(), "{format}: the player failed: {said}");
        assert!(out.status.success(), "{format}: {}", String::from_utf8_lossy(&out.stderr));
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(stdout.contains("0 undecodable, 0 of a wrong type, 0 dropped"), "{format}: {stdout}");
        let live = std::fs::read_to_string(&csv).expect("the monitor's CSV");
        assert_eq!(live.lines().count(), offline.lines().count(), "{format}: {stdout}");
        assert!(live == offline, "{format}: monitor's CSV differs from analyze's");
    }
}
