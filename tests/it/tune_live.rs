//! `tune --live`: the tuning session on a monitor fed over Zenoh on loopback only (the monitor
//! listens on `tcp/127.0.0.1:<free port>`, the test's peer connects to it with multicast
//! scouting off). A sample recording published at 20× real time grows the window's analysis
//! while it plays; a constant changed midway re-analyses the whole history; at the end the
//! window's numbers are `analyze`'s on the recording under the edited profile, tick for tick.
//! The rate and the topics are refused while live, and the panel says so. Every wait is
//! bounded and every monitor stops by itself.

#![cfg(all(feature = "gui", feature = "live"))]

use crate::common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use common::viewer::{SinkLog, Store};
use common::zenoh::{free_port, loopback_options, messages, peer, replay, until_subscribed};
use egui_kittest::Harness;
use egui_kittest::kittest::{NodeT as _, Queryable as _};
use rerun::external::egui;
use rerun::external::egui::accesskit::Role;
use robot_vitals::app::panel::{self, PanelState};
use robot_vitals::app::tuner::{Applied, Tuner};
use robot_vitals::live::MonitorOptions;
use robot_vitals::live::zenoh::Wait as _;

fn sample(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("sample_data").join(format!("{name}.mcap"))
}

/// A live tuning session whose monitor listens on `port` and stops by itself after `limit`.
fn live_tuner(port: u16, record: Option<PathBuf>, limit: Duration) -> Tuner {
    let options = MonitorOptions { record, ..loopback_options(port, limit) };
    Tuner::live(options, format!("loopback :{port}"), None, "husky".into())
}

/// `analyze <recording> --profile <profile> --out x.csv` through the binary, as a user runs it.
fn analyze_csv(recording: &Path, profile: &Path, out: &Path) -> String {
    let run = Command::new(env!("CARGO_BIN_EXE_robot-vitals"))
        .arg("analyze")
        .arg(recording)
        .arg("--profile")
        .arg(profile)
        .arg("--out")
        .arg(out)
        .output()
        .expect("run analyze");
    assert!(run.status.success(), "analyze: {}", String::from_utf8_lossy(&run.stderr));
    std::fs::read_to_string(out).expect("the CSV")
}

/// Where two CSVs first differ, for a failure that names the tick rather than dumping both.
fn first_difference(a: &str, b: &str) -> Option<String> {
    let (mut x, mut y) = (a.lines(), b.lines());
    for line in 1.. {
        match (x.next(), y.next()) {
            (None, None) => return None,
            (l, r) if l == r => {}
            (l, r) => {
                return Some(format!("line {line}:\n  {}\n  {}", l.unwrap_or("(end)"), r.unwrap_or("(end)")));
            }
        }
    }
    None
}

fn csv_of(analysis: &robot_vitals::analysis::Analysis) -> String {
    let mut out = Vec::new();
    robot_vitals::report::write_csv(analysis, &mut out).expect("CSV");
    String::from_utf8(out).expect("UTF-8")
}

#[test]
fn a_live_stream_grows_the_window_and_an_edit_retunes_its_whole_history_as_analyze_would() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = sample("laser_noise");
    let recorded = messages(&path);
    let port = free_port();
    let record = dir.path().join("live.mcap");
    let mut tuner = live_tuner(port, Some(record.clone()), Duration::from_secs(90));
    // A real viewer store, fed as the window feeds it.
    let mut viewer = Store::new();
    assert!(tuner.is_live());
    assert_eq!(tuner.analysis().len(), 0, "it opens empty");

    let session = peer(port);
    until_subscribed(&session, &mut |wait| {
        std::thread::sleep(wait);
        tuner.poll(&mut viewer).expect("poll");
        tuner.status.contains("which its inputs do not take")
    });

    // Publish on another thread while the window's loop polls, as the frames would.
    let publisher = std::thread::spawn({
        let recorded = recorded.clone();
        move || {
            replay(&session, &recorded, 20.0);
            session
        }
    });
    let mut grew: Vec<usize> = Vec::new();
    let mut edited_at = None;
    let started = Instant::now();
    while !publisher.is_finished() {
        assert!(started.elapsed() < Duration::from_secs(60), "the replay never ended");
        if tuner.poll(&mut viewer).expect("poll") {
            grew.push(tuner.analysis().len());
            // The second snapshot in: change a constant of the laser vital and the health.
            if grew.len() == 2 {
                tuner.profile.set_param(robot_vitals::vitals::by_id("laser_noise").unwrap(), "a", 4.0);
                tuner.profile.health.window = 7;
                assert_eq!(tuner.apply(&mut viewer).expect("apply"), Applied::Updated);
                edited_at = Some(tuner.analysis().len());
            }
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let session = publisher.join().expect("the publisher");
    std::thread::sleep(Duration::from_millis(500));
    let end = tuner.live_feed().expect("live").stop().expect("the monitor's end");
    let report = end.expect("the monitor ran");
    session.close().wait().expect("close");
    assert_eq!(report.stats.used, recorded.len() as u64, "every message sampled: {:?}", report.stats);
    // The final snapshot (the monitor's last analysis) comes with the next frame.
    assert!(tuner.poll(&mut viewer).expect("poll"));

    assert!(grew.len() >= 3, "the window grew while the stream played: {grew:?}");
    assert!(grew.windows(2).all(|w| w[0] <= w[1]), "{grew:?}");
    let edited_at = edited_at.expect("an edit midway");
    assert!(edited_at < tuner.analysis().len(), "edited at {edited_at} of {} ticks", tuner.analysis().len());

    // The whole history under the edited profile, the ticks before the edit too: analyze's,
    // byte for byte, on the recording and on what the monitor recorded.
    let profile = dir.path().join("edited.yaml");
    tuner.save_as(&profile).expect("save");
    let closed = tuner.analysis().clone().with_open_end(false);
    let offline = analyze_csv(&path, &profile, &dir.path().join("offline.csv"));
    let differs = first_difference(&csv_of(&closed), &offline);
    assert!(differs.is_none(), "the live window's analysis differs from analyze's at {differs:?}");
    let recorded_csv = analyze_csv(&record, &profile, &dir.path().join("recorded.csv"));
    let differs = first_difference(&recorded_csv, &offline);
    assert!(differs.is_none(), "the --record file's analysis differs at {differs:?}");
    // And the edit moved the numbers: under the profile as loaded they differ.
    let husky_csv = analyze_csv(&path, Path::new("husky"), &dir.path().join("husky.csv"));
    assert_ne!(husky_csv, offline, "the edit changed nothing: the test proves nothing");

    // The viewer's store holds the last snapshot's health, every defined tick, and nothing
    // of the snapshots before.
    for (path, values) in [
        ("health/health", tuner.analysis().health().to_vec()),
        ("vitals/laser_noise/p_suffering", tuner.analysis().vital(4).p.to_vec()),
    ] {
        let rows = viewer.0.storage_engine().store().num_physical_temporal_events_for_component_on_timeline(
            &robot_vitals::viz::TIMELINE.into(),
            &path.into(),
            rerun::Scalars::descriptor_scalars().component,
        );
        assert_eq!(rows, values.iter().flatten().count() as u64, "{path}");
    }
}

#[test]
fn the_rate_and_the_topics_are_refused_while_live_and_the_panel_shows_them_fixed() {
    let mut tuner = live_tuner(free_port(), None, Duration::from_secs(20));
    let mut viewer = SinkLog::default();
    let rate = tuner.profile.sampling.rate_hz;
    tuner.profile.sampling.rate_hz = rate * 2.0;
    assert_eq!(tuner.apply(&mut viewer).expect("apply"), Applied::Nothing);
    assert_eq!(tuner.profile.sampling.rate_hz, rate, "the rate is put back");
    assert!(tuner.status.contains("fixed while live"), "{}", tuner.status);
    let odometry = robot_vitals::inputs::Input::ALL[0];
    let topic = tuner.profile.topic(odometry).map(str::to_owned);
    robot_vitals::mapping::set_topic(&mut tuner.profile, odometry, Some("/elsewhere".into()));
    assert_eq!(tuner.apply(&mut viewer).expect("apply"), Applied::Nothing);
    assert_eq!(tuner.profile.topic(odometry).map(str::to_owned), topic, "the topic is put back");
    assert!(viewer.replaced.is_empty(), "nothing was sent");

    let description = tuner.live_description().expect("live").to_owned();
    struct State {
        tuner: Tuner,
        panel: PanelState,
    }
    let state = State { tuner, panel: PanelState::default() };
    let mut harness = Harness::builder()
        .with_size(egui::vec2(420.0, 2400.0))
        .build_ui_state(|ui, s: &mut State| drop(panel::show(ui, &mut s.tuner, &mut s.panel)), state);
    harness.run();
    harness.get_by_label("Live stream");
    harness.get_by_label("topics (fixed while live)");
    harness.get_by_label(&description);
    // The rate's drag value is disabled; the goal tolerance's is not.
    let rate = harness.get_by_role_and_label(Role::SpinButton, "sampling rate_hz Hz");
    assert!(rate.accesskit_node().is_disabled(), "the rate is editable while live");
    let tolerance = harness.get_by_role_and_label(Role::SpinButton, "task goal_tolerance m");
    assert!(!tolerance.accesskit_node().is_disabled());
}

#[test]
fn tune_takes_the_connection_flags_only_with_live() {
    let run = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_robot-vitals")).arg("tune").args(args).output().expect("run tune")
    };
    let nominal = sample("nominal");
    let nominal = nominal.to_str().unwrap();
    let out = run(&[nominal, "--record", "x.mcap"]);
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stderr).contains("need --live"));
    let out = run(&["--live", nominal]);
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
    let out = run(&[]);
    assert_eq!(out.status.code(), Some(2), "no recording and no --live");
}
