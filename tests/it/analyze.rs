//! `analyze` on recordings the tests write: the numbers against the paper's formulas, the
//! unobserved vitals, the fixed goal, the CSV and JSON, and the exit codes.

use crate::common;
use crate::common::husky;

use std::path::Path;
use std::process::Command;

use common::Drive;
use robot_vitals::analysis::{Analysis, analyze_file};
use robot_vitals::profile::Profile;
use robot_vitals::vitals::{REGISTRY, logistic};

fn analyse(path: &Path, profile: &Profile) -> Analysis {
    analyze_file(path, profile, &mut |_| {}).expect("analyse").1
}

fn index(id: &str) -> usize {
    REGISTRY.iter().position(|v| v.id() == id).expect("vital id")
}

#[test]
fn a_nominal_approach_matches_the_formulas_tick_by_tick() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("nominal.mcap");
    Drive::default().write(&path);
    let a = analyse(&path, &husky());

    // Goal at 10 m, 0.5 m/s: within 0.5 m at t = 19 s (ticks at whole seconds from the goal).
    let end = a.end();
    assert!(end.reached);
    assert_eq!(end.t_comp_s, Some(19.0));
    assert_eq!(a.len(), 20);

    let gp = a.vital(index("goal_progress"));
    // s(k) = (d(k) − d(k−L')) / L' with L' = min(3, k): the lag starts no earlier than the
    // goal (tick 0), so −0.5 m/s from tick 1.
    assert_eq!(gp.signal[0], None);
    for k in 1..a.len() {
        assert!((gp.signal[k].unwrap() + 0.5).abs() < 1e-9, "tick {k}: {:?}", gp.signal[k]);
    }
    // The matched filter weighs the taps it has: tick 1 has only the newest tap, whose weight
    // is 0, so its first event is tick 2; an ideal approach normalises to exactly 1 however
    // many taps there are.
    assert_eq!(gp.event[..2], [None, None]);
    for k in 2..a.len() {
        let e = gp.event[k].unwrap();
        assert!((e - 1.0).abs() < 1e-9, "tick {k}: {e}");
        assert!((gp.p[k].unwrap() - logistic(1.0, -6.0, -0.15)).abs() < 1e-12);
    }

    // Velocity: 0.5 m/s, never stalled, never ≥ 1 m/s: event 0, P = logistic(0, 1.5, 2.5).
    let v = a.vital(index("velocity"));
    assert_eq!(v.signal[0], None);
    for k in 1..a.len() {
        assert!((v.signal[k].unwrap() - 0.5).abs() < 1e-9);
        assert_eq!(v.event[k], Some(0.0));
    }

    // Jerk: constant 9.81 m/s² → signal 0 → P = 1 − 1/(√(2π)·0.4).
    let j = a.vital(index("jerk"));
    let p0 = 1.0 - 1.0 / ((2.0 * std::f64::consts::PI).sqrt() * 0.4);
    assert!((j.p[5].unwrap() - p0).abs() < 1e-12);

    // No scan topic: laser noise unobserved, and the health uses the other four.
    let laser = a.observability(index("laser_noise"));
    assert!(format!("{laser:?}").contains("/front/scan"), "{laser:?}");
    for k in 2..a.len() {
        let ps: Vec<f64> = ["goal_progress", "jerk", "localisation", "velocity"]
            .iter()
            .map(|id| a.vital(index(id)).p[k].unwrap())
            .collect();
        let mean = ps.iter().sum::<f64>() / 4.0;
        assert!((a.p_suffering()[k].unwrap() - mean).abs() < 1e-12);
    }
    // Health: the warm-up ends at tick 2, where every heard vital has a P; the first window of
    // ten such ticks ends at tick 11, and from there H(k) = Σ P·log₁₀ P over ticks k−9..k.
    let s = a.summary();
    assert_eq!(s.warm_up_ticks, 11);
    assert!(a.health()[..11].iter().all(Option::is_none));
    for k in 11..a.len() {
        let h: f64 = (k - 9..=k).map(|i| a.p_suffering()[i].unwrap()).map(|p| p * p.log10()).sum();
        assert!((a.health()[k].unwrap() - h).abs() < 1e-12, "tick {k}");
    }
    assert_eq!(s.undefined_after_warm_up, 0);
}

#[test]
fn a_stop_builds_the_velocity_event_second_by_second() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("stop.mcap");
    Drive { stop: Some((5.0, 8.0)), goal_x: 20.0, duration_s: 40.0, ..Default::default() }.write(&path);
    let a = analyse(&path, &husky());
    let v = a.vital(index("velocity"));
    // Stopped from 5 s to 13 s: the speed over (k−1, k] is 0 for k = 6..=13.
    for (k, expected) in (6..=13).zip(1..) {
        assert_eq!(v.event[k], Some(expected as f64), "tick {k}");
    }
    assert_eq!(v.event[14], Some(0.0));
    // Five seconds stuck: P above 0.9 (the paper's sigmoid, a = 1.5, b = 2.5).
    assert!(v.p[10].unwrap() > 0.9);
    assert!((v.p[10].unwrap() - logistic(5.0, 1.5, 2.5)).abs() < 1e-12);
    // Goal progress while stopped: only the three oldest signals of the window still moved,
    // s(7) = −1/6, s(6) = −1/3, s(5) = −1/2 m/s under h = −1.5, −1, −0.5; normalised by
    // 0.5 m/s · 11.25 that is (0.25 + 1/3 + 0.25) / 5.625.
    let gp = a.vital(index("goal_progress"));
    let expected = (0.25 + 1.0 / 3.0 + 0.25) / 5.625;
    assert!((gp.event[13].unwrap() - expected).abs() < 1e-9, "{:?}", gp.event[13]);
}

#[test]
fn raw_odometry_drifting_away_raises_localisation() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("slip.mcap");
    Drive { raw_drift_m_per_s: 0.05, ..Default::default() }.write(&path);
    let a = analyse(&path, &husky());
    let l = a.vital(index("localisation"));
    // δ grows 0.05 m per second: the signal is 0.05 m/s > 0.01, so the event counts seconds.
    assert!((l.signal[3].unwrap() - 0.05).abs() < 1e-9);
    assert_eq!(l.event[3], Some(3.0));
    assert!((l.p[3].unwrap() - 0.6).abs() < 1e-12);
    assert_eq!(l.p[6], Some(1.0));
}

#[test]
fn without_a_goal_topic_a_fixed_goal_serves_and_ticks_start_on_the_first_message() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("fixed_goal.mcap");
    Drive { goal_topic: false, ..Default::default() }.write(&path);
    let mut profile = husky();
    profile.topics.goal = None;
    profile.goal = Some(robot_vitals::profile::FixedGoal { x: 10.0, y: 0.0 });
    let a = analyse(&path, &profile);
    assert_eq!(a.end().t_comp_s, Some(19.0));
    assert!(a.vital(index("goal_progress")).event[15].is_some());

    // Without a goal at all, goal progress is unobserved and the analysis runs to the end.
    profile.goal = None;
    let a = analyse(&path, &profile);
    assert!(!a.end().reached);
    assert_eq!(a.len(), 31);
    let why = format!("{:?}", a.observability(index("goal_progress")));
    assert!(why.contains("goal"), "{why}");
}

#[test]
fn with_a_scan_topic_all_five_vitals_are_observed() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("scan.mcap");
    Drive { scan: true, duration_s: 12.0, ..Default::default() }.write(&path);
    let a = analyse(&path, &husky());
    let s = a.vital(index("laser_noise"));
    // The test drive's scan: 541 returns at 3 m. As the husky profile reads it, a range image
    // of equal grey levels: σ² = 0, P at the curve's floor.
    let scan = robot_vitals::recording::Scan {
        angle_min: -2.356,
        angle_increment: 4.712 / 541.0,
        range_min: 0.05,
        range_max: 20.0,
        ranges: vec![3.0; 541],
    };
    assert_eq!(robot_vitals::vitals::range_image_variance(&scan), Some(0.0));
    assert_eq!(s.signal[2], Some(0.0));
    assert!((s.p[2].unwrap() - logistic(0.0, 5.0, 6.914)).abs() < 1e-15);
    // Drawn around the robot instead (range_image: false, the authors' a and b): an arc of lit
    // pixels.
    let mut cartesian = husky();
    let laser = robot_vitals::vitals::by_id("laser_noise").unwrap();
    cartesian.set_param(laser, "range_image", 0.0);
    cartesian.set_param(laser, "b", 1.0);
    let a = analyse(&path, &cartesian);
    let s = a.vital(index("laser_noise"));
    let sigma = robot_vitals::vitals::noise_sigma(&scan, 600, 40.0);
    assert!(sigma > 0.0);
    assert!((s.signal[2].unwrap() - sigma).abs() < 1e-12);
    assert!((s.p[2].unwrap() - logistic(sigma, 5.0, 1.0)).abs() < 1e-12);
}

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_robot-vitals"))
}

#[test]
fn analyze_writes_the_csv_columns_and_the_json_summary() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("nominal.mcap");
    Drive::default().write(&path);
    let csv = dir.path().join("out.csv");
    let out = bin()
        .args(["analyze", path.to_str().unwrap(), "--profile", "husky", "--out", csv.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("T_comp      19.0 s"), "{stdout}");
    assert!(
        stdout.contains("laser_noise    unobserved (scan: no /front/scan topic in the recording)"),
        "{stdout}"
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    assert_eq!(
        header,
        "time_s,goal_progress.signal,goal_progress.event,goal_progress.p,jerk.signal,jerk.event,jerk.p,\
localisation.signal,localisation.event,localisation.p,velocity.signal,velocity.event,velocity.p,\
laser_noise.signal,laser_noise.event,laser_noise.p,p_suffering,health,alarm"
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 20);
    // First tick: nothing but time and the unobserved-empty cells.
    assert!(rows[0].starts_with("0,,,,"), "{}", rows[0]);
    // Before the end of the warm-up (tick 11) the health and alarm cells are empty; the last
    // tick has a P(suffering) and a health, and no alarm.
    assert!(rows[10].ends_with(",,"), "{}", rows[10]);
    assert!(rows[19].ends_with(','), "{}", rows[19]);
    assert!(rows[19].trim_end_matches(',').ends_with(|c: char| c.is_ascii_digit()));
    let cells: Vec<&str> = rows[19].split(',').collect();
    assert!(cells[17].parse::<f64>().is_ok_and(|h| h < 0.0), "health: {}", rows[19]);
    assert!(rows[19].contains(",,,"), "laser noise stays empty: {}", rows[19]);

    let json_path = dir.path().join("out.json");
    let out = bin()
        .args(["analyze", path.to_str().unwrap(), "--out", json_path.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success());
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json_path).unwrap()).unwrap();
    assert_eq!(json["summary"]["t_comp_s"], 19.0);
    assert_eq!(json["health"].as_array().unwrap().len(), 20);
    assert_eq!(json["vitals"]["laser_noise"]["p"][5], serde_json::Value::Null);
}

#[test]
fn bad_input_exits_1_and_names_the_problem_and_bad_usage_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nope.mcap");
    let out = bin().args(["analyze", missing.to_str().unwrap()]).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("nope.mcap"));

    let rec = dir.path().join("r.mcap");
    Drive::default().write(&rec);
    let profile = dir.path().join("bad.yaml");
    std::fs::write(&profile, robot_vitals::profile::BUILT_IN[0].1.replacen("rate_hz: 1.0", "rate_hz: 0", 1))
        .unwrap();
    let out = bin()
        .args(["analyze", rec.to_str().unwrap(), "--profile", profile.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.yaml") && err.contains("sampling.rate_hz"), "{err}");

    let out = bin().args(["analyze"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let out = bin().args(["frobnicate"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn a_topic_of_the_wrong_type_makes_its_vitals_unobserved_and_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("r.mcap");
    Drive::default().write(&path);
    let mut profile = husky();
    profile.topics.imu = Some("/odometry/filtered".into());
    let a = analyse(&path, &profile);
    let why = format!("{:?}", a.observability(index("jerk")));
    assert!(why.contains("/odometry/filtered is a nav_msgs/msg/Odometry"), "{why}");
}
