//! `robot-vitals monitor` against a robot built as `rmw_zenoh` builds one, on loopback: a router
//! with `rmw_zenoh`'s router settings (router mode, multicast off, `peers_failover_brokering:
//! false`), the robot's nodes as peers that listen on `tcp/127.0.0.1:0`, connect to the router,
//! declare their graph tokens and publish with the 33-byte attachment (`scripts/rmw_zenoh_robot.py`,
//! the eclipse-zenoh Python binding, other processes), and a graph-reading subscriber that does
//! what `ros2 topic echo /diagnostics` does (`scripts/ros2_graph_echo.py`: the type from the
//! liveliness tokens alone, the sequence per GID, the GID against the token's XXH3-128).
//!
//! - The monitor as a client of the router (the default, as from a laptop) and as a peer beside
//!   the nodes: a 10-minute patrol played at 20× gives `analyze`'s CSV byte for byte; the graph
//!   reader finds `/diagnostics`, `/robot_vitals/health` and the monitor's subscriptions with
//!   their types and hashes, loses no message, and sees the tokens go when the monitor exits.
//! - A robot that comes up only after the monitor started is picked up.
//! - A robot that restarts (router and nodes) mid-run is picked up again, and the monitor is back
//!   in the new router's graph.
//! - When the monitor's process vanishes (SIGKILL), its tokens go.
//!
//! The tests skip, saying so, where the venv lacks eclipse-zenoh, mcap or xxhash (`.ci/run`
//! installs them). Every wait is bounded; every child is killed when its test ends.

#![cfg(all(feature = "live", unix))]

use crate::common;
use std::io::{BufRead as _, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{Receiver, channel};
use std::time::{Duration, Instant};

use robot_vitals::live::keys;

fn manifest() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn sample(name: &str) -> PathBuf {
    manifest().join("sample_data").join(format!("{name}.mcap"))
}

/// The venv's Python, when it has what the scripts import.
fn python() -> Option<PathBuf> {
    common::venv_python_with("zenoh, mcap, xxhash")
}

/// One test at a time: each runs a router, the robot's nodes, a graph reader and the monitor,
/// which side by side would starve a small machine and the 20× playback with it.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

macro_rules! python_or_skip {
    () => {
        match python() {
            Some(p) => p,
            None => {
                robot_vitals::testkit::missing_tool("no venv with eclipse-zenoh, mcap and xxhash (~/.cache/robot-vitals/venv; .ci/run installs them)");
                return;
            }
        }
    };
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").expect("a free port").local_addr().expect("its address").port()
}

/// A child process killed when dropped, its standard output's lines on a channel.
struct Proc {
    name: String,
    child: Child,
    lines: Receiver<String>,
}

impl Proc {
    fn spawn(name: &str, command: &mut Command) -> Self {
        let mut child = command
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("start {name}: {e}"));
        let (tx, lines) = channel();
        let stdout = child.stdout.take().expect("stdout");
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines().map_while(Result::ok) {
                let _ = tx.send(line);
            }
        });
        let stderr = child.stderr.take().expect("stderr");
        let label = name.to_owned();
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                eprintln!("[{label}] {line}");
            }
        });
        Self { name: name.to_owned(), child, lines }
    }

    /// The first line (JSON) whose `event` is `event`, waiting at most `timeout`.
    fn event(&self, event: &str, timeout: Duration) -> serde_json::Value {
        let until = Instant::now() + timeout;
        while let Some(left) = until.checked_duration_since(Instant::now()) {
            match self.lines.recv_timeout(left) {
                Ok(line) => {
                    if let Ok(v) = serde_json::from_str::<serde_json::Value>(&line)
                        && v["event"] == event
                    {
                        return v;
                    }
                }
                Err(_) => break,
            }
        }
        panic!("{}: no `{event}` within {timeout:?}", self.name);
    }

    fn signal(&self, signal: &str) {
        let pid = self.child.id().to_string();
        assert!(Command::new("kill").args([signal, &pid]).status().expect("kill").success());
    }

    /// Waits for the process to end by itself, at most `timeout`; its exit status.
    fn wait(&mut self, timeout: Duration) -> std::process::ExitStatus {
        let until = Instant::now() + timeout;
        loop {
            if let Some(status) = self.child.try_wait().expect("wait") {
                return status;
            }
            if Instant::now() > until {
                let _ = self.child.kill();
                panic!("{} did not end within {timeout:?}", self.name);
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// Every line left on standard output, once the process has ended.
    fn rest(&self) -> Vec<String> {
        self.lines.try_iter().collect()
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn script(name: &str) -> PathBuf {
    manifest().join("scripts").join(name)
}

fn router(python: &Path, port: u16) -> Proc {
    let p = Proc::spawn(
        "router",
        Command::new(python).arg(script("rmw_zenoh_robot.py")).args(["router", "--listen", &endpoint(port)]),
    );
    p.event("router", Duration::from_secs(20));
    p
}

fn endpoint(port: u16) -> String {
    format!("tcp/127.0.0.1:{port}")
}

fn robot(python: &Path, port: u16, recording: &Path, extra: &[&str]) -> Proc {
    Proc::spawn(
        "robot",
        Command::new(python)
            .arg(script("rmw_zenoh_robot.py"))
            .arg("play")
            .arg(recording)
            .args(["--router", &endpoint(port), "--speed", "20", "--wait", "60"])
            .args(extra),
    )
}

fn echo(python: &Path, port: u16, duration_s: u32) -> Proc {
    Proc::spawn(
        "echo",
        Command::new(python).arg(script("ros2_graph_echo.py")).args([
            "/diagnostics",
            "/robot_vitals/health",
            "--router",
            &endpoint(port),
            "--watch-node",
            "robot_vitals",
            "--duration",
            &duration_s.to_string(),
        ]),
    )
}

fn monitor(port: u16, mode: &str, csv: &Path) -> Proc {
    Proc::spawn(
        "monitor",
        Command::new(env!("CARGO_BIN_EXE_robot-vitals"))
            .args(["monitor", "--stamps", "header", "--duration", "300", "--mode", mode])
            .args(["--connect", &endpoint(port), "--out"])
            .arg(csv),
    )
}

fn analyze_csv(recording: &Path, out: &Path) -> String {
    let (code, stdout, stderr) =
        run(&["analyze".as_ref(), recording.as_os_str(), "--out".as_ref(), out.as_os_str()]);
    assert_eq!(code, 0, "analyze: {stdout}{stderr}");
    std::fs::read_to_string(out).expect("the CSV")
}

fn run(args: &[&std::ffi::OsStr]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_robot-vitals")).args(args).output().expect("run the binary");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The ticks of an `analyze` CSV with a health.
fn health_cells(csv: &str) -> u64 {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let column = header.iter().position(|c| *c == "health").expect("a health column");
    lines.filter(|l| l.split(',').nth(column).is_some_and(|c| !c.is_empty())).count() as u64
}

/// A 10-minute patrol, written by the simulator.
fn patrol(dir: &Path) -> PathBuf {
    let out = dir.join("patrol.mcap");
    let (code, stdout, stderr) =
        run(&["simulate".as_ref(), out.as_os_str(), "--scenario".as_ref(), "patrol".as_ref()]);
    assert_eq!(code, 0, "simulate: {stdout}{stderr}");
    out
}

/// Whether the graph reader's `graph` shows the monitor's two publishers (node, type from the
/// token alone, hash, QoS) and its subscription to each profile topic with its type.
fn graph_complete(graph: &serde_json::Value) -> Result<(), String> {
    for (topic, ty, hash) in [
        ("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", keys::DIAGNOSTIC_ARRAY_HASH),
        ("/robot_vitals/health", "std_msgs/msg/Float64", keys::FLOAT64_HASH),
    ] {
        let publishers = graph["publishers"][topic].as_array().ok_or("no publishers")?;
        let want = serde_json::json!([{
            "node": "robot_vitals", "type": ty, "hash": hash,
            "qos": {"reliability": "reliable", "durability": "volatile",
                    "depth": if topic == "/diagnostics" { 1 } else { 10 }},
        }]);
        if serde_json::Value::Array(publishers.clone()) != want {
            return Err(format!("{topic}: {publishers:?}"));
        }
    }
    let subscriptions: Vec<(String, String)> = graph["subscriptions"]
        .as_array()
        .ok_or("no subscriptions")?
        .iter()
        .map(|s| (s[0].as_str().unwrap_or("").to_owned(), s[1].as_str().unwrap_or("").to_owned()))
        .collect();
    for (topic, ty) in [
        ("/odometry/filtered", "nav_msgs/msg/Odometry"),
        ("/husky_velocity_controller/odom", "nav_msgs/msg/Odometry"),
        ("/imu/data", "sensor_msgs/msg/Imu"),
        ("/front/scan", "sensor_msgs/msg/LaserScan"),
        ("/move_base_simple/goal", "geometry_msgs/msg/PoseStamped"),
    ] {
        if !subscriptions.contains(&(topic.to_owned(), ty.to_owned())) {
            return Err(format!("{topic} {ty} not among {subscriptions:?}"));
        }
    }
    Ok(())
}

/// Waits for the reader's graph to show the monitor whole (the tokens come one by one).
fn check_graph(echo: &Proc, timeout: Duration) {
    let until = Instant::now() + timeout;
    let mut last = String::from("no graph");
    while let Some(left) = until.checked_duration_since(Instant::now()) {
        let graph = echo.event("graph", left);
        match graph_complete(&graph) {
            Ok(()) => return,
            Err(e) => last = e,
        }
    }
    panic!("the graph never showed the monitor whole: {last}");
}

/// The graph reader's summary: every message of each topic from one GID (its token's hash),
/// numbered 1, 2, 3 … with no gap; and no token it could not parse.
fn check_no_loss(summary: &serde_json::Value, from_one: bool) {
    assert_eq!(summary["invalid_tokens"].as_array().map(Vec::len), Some(0), "{summary}");
    for topic in ["/diagnostics", "/robot_vitals/health"] {
        let s = &summary["topics"][topic];
        let messages = s["messages"].as_u64().unwrap_or(0);
        assert!(messages > 0, "{topic}: nothing received: {s}");
        assert_eq!(s["lost"], 0, "{topic}: lost messages: {s}");
        assert_eq!(s["bad_attachments"], 0, "{topic}: {s}");
        let gids = s["gids"].as_object().expect("gids");
        assert_eq!(gids.len(), 1, "{topic}: one publisher, one GID: {s}");
        let (_, g) = gids.iter().next().expect("a GID");
        assert_eq!(g["matches_token"], true, "{topic}: the GID is the XXH3-128 of the publisher's token");
        if from_one {
            assert_eq!(g["first"], 1, "{topic}: a publisher counts from 1: {s}");
            assert_eq!(g["last"].as_u64(), Some(messages), "{topic}: 1..n, no gap: {s}");
        }
    }
}

#[test]
fn through_the_router_as_a_client_and_as_a_peer_the_monitor_gives_analyzes_numbers_and_a_clean_graph() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let python = python_or_skip!();
    let dir = tempfile::tempdir().expect("tempdir");
    let recording = patrol(dir.path());
    let offline = analyze_csv(&recording, &dir.path().join("offline.csv"));
    for mode in ["client", "peer"] {
        let port = free_port();
        let _router = router(&python, port);
        let echo = echo(&python, port, 240);
        let csv = dir.path().join(format!("{mode}.csv"));
        let mut monitor = monitor(port, mode, &csv);
        check_graph(&echo, Duration::from_secs(60));
        let mut robot = robot(&python, port, &recording, &[]);
        let played = robot.event("played", Duration::from_secs(180));
        assert!(robot.wait(Duration::from_secs(30)).success(), "{mode}: the robot failed");
        // Ctrl-C: the monitor writes its CSV and leaves the graph.
        monitor.signal("-INT");
        let status = monitor.wait(Duration::from_secs(60));
        assert!(status.success(), "{mode}: monitor exited with {status}");
        let said = monitor.rest().join("\n");
        assert!(said.contains(&format!("{} sampled", played["messages"])), "{mode}: played {played}: {said}");
        echo.event("gone", Duration::from_secs(20));
        echo.signal("-INT");
        let summary = echo.event("summary", Duration::from_secs(20));
        check_no_loss(&summary, true);
        // One array a second and a health a tick where defined, for the whole 10 minutes.
        let rows = offline.lines().count() as u64 - 1;
        let defined = health_cells(&offline);
        let got = |topic: &str| summary["topics"][topic]["messages"].as_u64().unwrap_or(0);
        assert!(got("/diagnostics") >= rows, "{mode}: {rows} ticks: {summary}");
        assert!(
            got("/robot_vitals/health") >= defined && defined > 0,
            "{mode}: {defined} healths: {summary}"
        );
        let live = std::fs::read_to_string(&csv).expect("the monitor's CSV");
        assert!(live == offline, "{mode}: the monitor's CSV differs from analyze's");
    }
}

#[test]
fn a_robot_that_comes_up_after_the_monitor_is_picked_up() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let python = python_or_skip!();
    let dir = tempfile::tempdir().expect("tempdir");
    let recording = sample("nominal");
    let offline = analyze_csv(&recording, &dir.path().join("offline.csv"));
    let port = free_port();
    let csv = dir.path().join("late.csv");
    // No router yet: the monitor waits for one.
    let mut monitor = monitor(port, "client", &csv);
    std::thread::sleep(Duration::from_secs(3));
    let _router = router(&python, port);
    let mut robot = robot(&python, port, &recording, &[]);
    robot.event("played", Duration::from_secs(120));
    assert!(robot.wait(Duration::from_secs(30)).success());
    monitor.signal("-INT");
    assert!(monitor.wait(Duration::from_secs(60)).success());
    assert!(
        std::fs::read_to_string(&csv).expect("the CSV") == offline,
        "late robot: CSV differs from analyze's"
    );
}

#[test]
fn a_robot_that_restarts_mid_run_is_picked_up_again() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let python = python_or_skip!();
    let dir = tempfile::tempdir().expect("tempdir");
    let recording = sample("stuck");
    let port = free_port();
    let csv = dir.path().join("restart.csv");
    let mut router1 = router(&python, port);
    let mut monitor = monitor(port, "client", &csv);
    let mut first = robot(&python, port, &recording, &["--until", "20"]);
    let first_count = first.event("played", Duration::from_secs(120))["messages"].as_u64().expect("a count");
    assert!(first.wait(Duration::from_secs(30)).success());
    drop(first);
    // The robot goes down, router and all, and comes back on the same port.
    router1.signal("-TERM");
    router1.wait(Duration::from_secs(20));
    drop(router1);
    std::thread::sleep(Duration::from_secs(2));
    let _router2 = router(&python, port);
    let echo = echo(&python, port, 240);
    // The monitor is back in the new router's graph, with its subscriptions; the robot plays
    // only once a subscriber (the monitor's, the only one of its topics) matches.
    check_graph(&echo, Duration::from_secs(60));
    let mut second = robot(&python, port, &recording, &["--from", "20"]);
    let second_count =
        second.event("played", Duration::from_secs(120))["messages"].as_u64().expect("a count");
    assert!(second.wait(Duration::from_secs(30)).success());
    monitor.signal("-INT");
    assert!(monitor.wait(Duration::from_secs(60)).success());
    let said = monitor.rest().join("\n");
    assert!(
        said.contains(&format!("{} sampled", first_count + second_count)),
        "both halves sampled ({first_count} + {second_count}): {said}"
    );
    echo.event("gone", Duration::from_secs(20));
    echo.signal("-INT");
    // The reader joined after the restart: no gap from then on, whatever number it began at.
    check_no_loss(&echo.event("summary", Duration::from_secs(20)), false);
}

#[test]
fn a_monitor_whose_process_vanishes_leaves_the_graph() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let python = python_or_skip!();
    let dir = tempfile::tempdir().expect("tempdir");
    let port = free_port();
    let _router = router(&python, port);
    let echo = echo(&python, port, 120);
    let mut monitor = monitor(port, "peer", &dir.path().join("vanish.csv"));
    check_graph(&echo, Duration::from_secs(60));
    // No Ctrl-C, no undeclaring: the router sees the session drop and removes its tokens.
    monitor.signal("-KILL");
    monitor.wait(Duration::from_secs(20));
    echo.event("gone", Duration::from_secs(30));
    echo.signal("-INT");
    let summary = echo.event("summary", Duration::from_secs(20));
    let tokens = summary["tokens"].as_array().expect("tokens");
    assert!(tokens.iter().all(|t| !t.as_str().unwrap_or("").contains("/robot_vitals")), "{summary}");
}
