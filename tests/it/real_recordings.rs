//! A real Jackal run (IMU and wheel odometry, 61 s) in three containers: a ROS 1 bag, an MCAP
//! with ROS 1 payloads, and a rosbag2 directory with CDR payloads. All three must read as the
//! same recording and give the same analysis, through the library and through the binary.
//!
//! The recordings live in the shared data folder beside the clone (`../shared/data`), not in
//! the project; where it is absent these tests say so and pass.

use crate::common;

use std::path::{Path, PathBuf};

use common::run;
use robot_vitals::analysis::{Analysis, Observability, analyze_file};
use robot_vitals::profile::Profile;
use robot_vitals::recording::{self, Decoded, Format, messages};
use robot_vitals::vitals::REGISTRY;

const IMU: &str = "/imu/data";
const ODOM: &str = "/jackal_velocity_controller/odom";

/// The Jackal's profile: the Husky's constants, with the wheel odometry as the only pose source
/// and no scan, goal or raw odometry (the recording has none).
const JACKAL_PROFILE: &str = r#"
robot:
  name: "Clearpath Jackal (test)"
  nominal_speed: 0.5
  max_speed: 2.0
topics:
  ekf_odometry: /jackal_velocity_controller/odom
  raw_odometry: null
  imu: /imu/data
  scan: null
  goal: null
goal: null
sampling:
  rate_hz: 1.0
task:
  goal_tolerance: 0.5
vitals:
  goal_progress: { enabled: true, weight: 1.0, lag_ticks: 3, normalise: true, a: -6.0, b: -0.15 }
  jerk: { enabled: true, weight: 1.0, imu_window_s: 1.0, sigma1: 0.4, sigma2: -0.9 }
  localisation: { enabled: true, weight: 1.0, drift_rate_threshold_m_per_s: 0.01, gain_per_s: 0.2 }
  velocity: { enabled: true, weight: 1.0, stall_speed_m_per_s: 0.01, a: 1.5, b: 2.5 }
  laser_noise: { enabled: true, weight: 1.0, image_size_px: 600, px_per_m: 40.0, a: 5.0, b: 1.0 }
health:
  combine: mean
  window: 10
  log_base: 10.0
  alarm_below: -1.4
"#;

/// The three recordings, or `None` (said on stderr) when the shared data is absent.
fn recordings() -> Option<[(Format, PathBuf); 3]> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data");
    let all = [
        (Format::Bag, dir.join("jackal_imu_odom.bag")),
        (Format::Mcap, dir.join("jackal_imu_odom_ros1.mcap")),
        (Format::Rosbag2, dir.join("jackal_imu_odom")),
    ];
    if let Some((_, missing)) = all.iter().find(|(_, p)| !p.exists()) {
        eprintln!("skipping: the shared recordings are absent ({} not found)", missing.display());
        return None;
    }
    Some(all)
}

fn profile() -> Profile {
    Profile::from_yaml(JACKAL_PROFILE, Path::new("<jackal test profile>")).expect("test profile")
}

fn index(id: &str) -> usize {
    REGISTRY.iter().position(|v| v.id() == id).expect("vital id")
}

#[test]
fn the_three_containers_list_the_same_topics_counts_and_times() {
    let Some(recordings) = recordings() else { return };
    let mut seen = Vec::new();
    for (format, path) in &recordings {
        let rec = recording::open(path).unwrap_or_else(|e| panic!("{e}"));
        let info = rec.info();
        assert_eq!(info.format, *format);
        let mut topics: Vec<_> = info
            .topics
            .iter()
            .map(|t| (t.name.trim_start_matches('/').to_owned(), t.ros_type(), t.message_count))
            .collect();
        topics.sort_by(|a, b| a.0.cmp(&b.0));
        assert_eq!(
            topics,
            [
                ("imu/data".to_owned(), Some(recording::RosType::Imu), Some(3061)),
                (
                    "jackal_velocity_controller/odom".to_owned(),
                    Some(recording::RosType::Odometry),
                    Some(3060)
                ),
            ],
            "{}",
            path.display()
        );
        let expected_encoding = if *format == Format::Rosbag2 { "cdr" } else { "ros1" };
        assert!(info.topics.iter().all(|t| t.encoding == expected_encoding), "{:?}", info.topics);
        seen.push((info.start_ns, info.end_ns));
    }
    assert!(seen.iter().all(|s| *s == seen[0]), "{seen:?}");
    let (start, end) = seen[0];
    assert_eq!(start, Some(47_580_000_000));
    assert!((end.unwrap() - start.unwrap()) as f64 * 1e-9 > 60.0);
}

#[test]
fn every_message_decodes_to_the_same_values_from_ros1_and_cdr() {
    let Some(recordings) = recordings() else { return };
    let mut streams = Vec::new();
    for (_, path) in &recordings {
        let mut rec = recording::open(path).unwrap_or_else(|e| panic!("{e}"));
        let mut decoded = Vec::new();
        let outcome = rec
            .read(&[IMU, ODOM], &mut |m| {
                let ty = m.topic.ros_type().expect("known type");
                let wire = m.topic.wire().expect("known encoding");
                let value = messages::decode(ty, wire, m.data)
                    .unwrap_or_else(|e| panic!("{} at {}: {e}", m.topic.name, m.log_time_ns));
                decoded.push((m.topic.name.trim_start_matches('/').to_owned(), m.log_time_ns, value));
            })
            .unwrap_or_else(|e| panic!("{e}"));
        assert!(outcome.warnings.is_empty(), "{}: {:?}", path.display(), outcome.warnings);
        assert_eq!(decoded.len(), 3061 + 3060);
        assert!(decoded.is_sorted_by_key(|d| d.1), "{} not in log-time order", path.display());
        // Stable order within equal times differs between writers: compare per topic.
        decoded.sort_by(|a, b| (a.1, &a.0).cmp(&(b.1, &b.0)));
        streams.push(decoded);
    }
    assert_eq!(streams[0], streams[1], "bag and ROS 1 MCAP differ");
    assert_eq!(streams[0], streams[2], "ROS 1 and CDR payloads decode differently");
    // The values are a real robot's: gravity on the IMU, a pose that moves.
    let accel: Vec<f64> = streams[0]
        .iter()
        .filter_map(|(_, _, d)| match d {
            Decoded::Imu { accel_z_m_per_s2 } => Some(*accel_z_m_per_s2),
            _ => None,
        })
        .collect();
    let mean = accel.iter().sum::<f64>() / accel.len() as f64;
    assert!((mean - 9.8).abs() < 0.5, "mean accel z {mean}");
    let xs: Vec<f64> = streams[0]
        .iter()
        .filter_map(|(_, _, d)| match d {
            Decoded::Odometry(p) => Some(p.x.hypot(p.y)),
            _ => None,
        })
        .collect();
    assert!(xs.iter().copied().fold(0.0, f64::max) > 1.0, "the robot never left the origin");
}

#[test]
fn the_three_containers_give_the_same_analysis() {
    let Some(recordings) = recordings() else { return };
    let profile = profile();
    let analyses: Vec<Analysis> = recordings
        .iter()
        .map(|(_, path)| analyze_file(path, &profile, &mut |_| {}).unwrap_or_else(|e| panic!("{e}")).1)
        .collect();
    let first = &analyses[0];
    assert!(first.len() >= 60, "{} ticks", first.len());
    assert!(first.ticks().warnings.is_empty(), "{:?}", first.ticks().warnings);
    for id in ["jerk", "velocity"] {
        assert_eq!(first.observability(index(id)), &Observability::Observed, "{id}");
        assert!(first.vital(index(id)).p.iter().any(Option::is_some), "{id} has no value");
    }
    for (id, input) in [("goal_progress", "goal"), ("localisation", "raw_odometry"), ("laser_noise", "scan")]
    {
        match first.observability(index(id)) {
            Observability::Unobserved(why) => assert!(why.contains(input), "{id}: {why}"),
            Observability::Observed => panic!("{id} observed without {input}"),
        }
    }
    assert!(first.health().iter().any(Option::is_some), "no health computed");
    assert!(!first.end().reached);
    for (other, (_, path)) in analyses.iter().zip(&recordings).skip(1) {
        let name = path.display().to_string();
        assert_eq!(other.len(), first.len(), "{name}: ticks");
        assert_eq!(other.ticks().start_ns, first.ticks().start_ns, "{name}: t_s");
        common::assert_same_series(first, other, &name, &|x| 1e-9 * x.abs().max(1.0));
    }
}

#[test]
fn analyze_and_inspect_through_the_binary() {
    let Some(recordings) = recordings() else { return };
    let dir = tempfile::tempdir().unwrap();
    let profile_path = dir.path().join("jackal.yaml");
    std::fs::write(&profile_path, JACKAL_PROFILE).unwrap();
    for (_, path) in &recordings {
        let name = path.display().to_string();
        let (code, out, err) =
            run(&["analyze".as_ref(), path.as_os_str(), "--profile".as_ref(), profile_path.as_os_str()]);
        assert_eq!(code, 0, "analyze {name}: {err}");
        assert!(out.contains("Clearpath Jackal (test)"), "{out}");
        assert!(out.contains("T_comp      — (no goal)"), "{out}");
        assert!(out.lines().any(|l| l.starts_with("health      average ") && !l.contains("—")), "{out}");
        for id in ["jerk", "velocity"] {
            assert!(
                out.lines().any(|l| l.trim_start().starts_with(id) && l.contains("mean P")),
                "{id}: {out}"
            );
        }
        for (id, input) in
            [("goal_progress", "goal"), ("localisation", "raw_odometry"), ("laser_noise", "scan")]
        {
            assert!(
                out.lines()
                    .any(|l| l.trim_start().starts_with(id) && l.contains(&format!("unobserved ({input}"))),
                "{id}: {out}"
            );
        }
        assert!(!out.contains("warning:"), "{out}");

        let (code, out, err) =
            run(&["inspect".as_ref(), path.as_os_str(), "--profile".as_ref(), profile_path.as_os_str()]);
        assert_eq!(code, 0, "inspect {name}: {err}");
        for needle in
            [IMU, ODOM, "3061", "3060", "ok     /imu/data", "ok     /jackal_velocity_controller/odom"]
        {
            assert!(out.contains(needle), "inspect {name}: no `{needle}` in\n{out}");
        }
        assert!(out.lines().any(|l| l.trim_start().starts_with("jerk") && l.contains("computable")), "{out}");
        assert!(
            out.lines().any(|l| l.trim_start().starts_with("laser_noise") && l.contains("needs scan")),
            "{out}"
        );
    }
}
