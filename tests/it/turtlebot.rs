//! The simulated TurtleBot3 Burger (`simulate --robot turtlebot`): its LDS-01 scans, its speeds,
//! the turtlebot profile's topics, the scenarios' fault windows and what laser noise does to its
//! navigation, read back from the files' own bytes; the laser vital's ceiling warning on its
//! recordings; and the Husky's recordings unchanged by the second robot.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

use robot_vitals::analysis::{Analysis, analyze_file};
use robot_vitals::ceiling::{self, Reach};
use robot_vitals::profile::Profile;
use robot_vitals::recording::messages::{Header2, Imu, LaserScan, Odometry};
use robot_vitals::sim::{self, RobotModel, SimConfig, SimReport};
use robot_vitals::vitals;

/// The Burger's top speed, m/s (ROBOTIS e-Manual), and nav2's `max_vel_theta` for it, rad/s.
const BURGER_MAX_SPEED_M_PER_S: f64 = 0.22;
const BURGER_MAX_YAW_RATE_RAD_PER_S: f64 = 1.0;

fn turtle(scenario: &str, seed: u64) -> SimConfig {
    SimConfig {
        seed,
        scenario: scenario.parse().expect("scenario"),
        ..SimConfig::for_robot(RobotModel::TurtleBot)
    }
}

fn simulate(config: &SimConfig, dir: &Path, name: &str) -> SimReport {
    sim::simulate(config, &dir.join(name)).expect("simulate")
}

/// Every message of `topic` as (log time ns, payload), from the file's own bytes by the `mcap`
/// crate's reader.
fn messages(path: &Path, topic: &str) -> Vec<(u64, Vec<u8>)> {
    let bytes = std::fs::read(path).expect("read");
    mcap::MessageStream::new(&bytes)
        .expect("stream")
        .map(|m| m.expect("message"))
        .filter(|m| m.channel.topic == topic)
        .map(|m| (m.log_time, m.data.into_owned()))
        .collect()
}

/// A little-endian CDR payload decoded by `cdr_encoding` itself, not by the crate's readers.
fn cdr<T: serde::de::DeserializeOwned>(data: &[u8]) -> T {
    assert_eq!(&data[..2], &[0, 1], "CDR_LE encapsulation");
    cdr_encoding::from_bytes::<T, byteorder::LittleEndian>(&data[4..]).expect("cdr").0
}

fn turtlebot_profile() -> Profile {
    Profile::built_in("turtlebot").expect("built-in turtlebot")
}

fn analyse(path: &Path, profile: &Profile) -> Analysis {
    analyze_file(path, profile, &mut |_| {}).expect("analyse").1
}

#[test]
fn a_turtlebot_recording_has_the_lds_01s_scans_on_the_turtlebot_profiles_topics() {
    let dir = tempfile::tempdir().expect("tempdir");
    let r = simulate(&turtle("nominal", 1), dir.path(), "run.mcap");
    let bytes = std::fs::read(&r.path).expect("read");
    let summary = mcap::Summary::read(&bytes).expect("summary").expect("a summary");
    let topics: BTreeSet<&str> = summary.channels.values().map(|c| c.topic.as_str()).collect();
    assert_eq!(topics, BTreeSet::from(["/goal_pose", "/imu", "/odom", "/odometry/filtered", "/scan"]));
    // The turtlebot profile fills every role from them.
    let profile = turtlebot_profile();
    let info = robot_vitals::recording::open(&r.path).expect("open").info().clone();
    for (input, status) in robot_vitals::sampling::input_statuses(&info, &profile) {
        assert!(status.available(), "{input:?}: {status}");
    }

    let scans = messages(&r.path, "/scan");
    let step = 2.0 * std::f32::consts::PI / 360.0;
    let (mut finite, mut none) = (0usize, 0usize);
    for (_, data) in &scans {
        let s: LaserScan<Header2> = cdr(data);
        assert_eq!(s.ranges.len(), 360);
        assert_eq!(s.header.frame_id, "base_scan");
        assert_eq!((s.range_min, s.range_max, s.angle_min), (0.12, 3.5, 0.0));
        assert!((s.angle_increment - step).abs() < 1e-6 && (s.angle_max - 359.0 * step).abs() < 1e-4);
        assert!((s.scan_time - 0.2).abs() < 1e-6);
        for r in &s.ranges {
            if r.is_finite() {
                assert!((0.12..=3.5).contains(r), "{r}");
                finite += 1;
            } else {
                assert_eq!(*r, f32::INFINITY);
                none += 1;
            }
        }
    }
    // The walls are within reach across the lane, not along it.
    assert!(finite > 0 && none > 0, "{finite} finite, {none} without a return");
    // 5 Hz: one scan every 200 ms from the first message on.
    let times: Vec<u64> = scans.iter().map(|(t, _)| *t).collect();
    assert!(times.windows(2).all(|w| w[1] - w[0] == 200_000_000), "scan period");
    assert_eq!(scans.len() as f64, (r.duration_s / 0.2).floor() + 1.0);
    // The IMU at 50 Hz, the odometries at 20 Hz, as the Husky's.
    let imu = messages(&r.path, "/imu");
    assert!(imu.windows(2).all(|w| w[1].0 - w[0].0 == 20_000_000));
    let odom = messages(&r.path, "/odom");
    assert!(odom.windows(2).all(|w| w[1].0 - w[0].0 == 50_000_000));

    // 7.8 m at 0.2 m/s (±4 %): T_comp about 38 s, as the Husky's 19.5 m at 0.5 m/s.
    let a = analyse(&r.path, &profile);
    let t_comp = a.end().t_comp_s.expect("T_comp");
    assert!((35.0..=42.0).contains(&t_comp), "{t_comp}");
    let reached = r.goal_reached_s.expect("reached");
    assert!((reached - t_comp).abs() <= 1.0, "{reached} vs {t_comp}");
}

#[test]
fn every_scenario_keeps_the_turtlebot_within_the_burgers_speed_limits() {
    let dir = tempfile::tempdir().expect("tempdir");
    for (k, scenario) in ["nominal", "laser-noise", "uneven-terrain", "high-friction", "stuck", "patrol"]
        .into_iter()
        .enumerate()
    {
        let config = SimConfig { duration_s: Some(90.0), ..turtle(scenario, 40 + k as u64) };
        let r = simulate(&config, dir.path(), &format!("{scenario}.mcap"));
        for topic in ["/odom", "/odometry/filtered"] {
            let odom: Vec<Odometry<Header2>> = messages(&r.path, topic).iter().map(|(_, d)| cdr(d)).collect();
            assert!(odom.len() > 100, "{scenario} {topic}");
            let v = odom.iter().map(|o| o.twist.twist.linear.x.abs()).fold(0.0, f64::max);
            let w = odom.iter().map(|o| o.twist.twist.angular.z.abs()).fold(0.0, f64::max);
            assert!(v <= BURGER_MAX_SPEED_M_PER_S && v > 0.1, "{scenario} {topic}: {v} m/s");
            assert!(w <= BURGER_MAX_YAW_RATE_RAD_PER_S + 1e-9, "{scenario} {topic}: {w} rad/s");
            // Over each second the fused pose moves no faster either (its 1 mm noise aside).
            if topic == "/odometry/filtered" {
                for pair in odom.windows(20).step_by(20) {
                    let (a, b) = (&pair[0].pose.pose.position, &pair[19].pose.pose.position);
                    let speed = (b.x - a.x).hypot(b.y - a.y) / 0.95;
                    assert!(speed <= BURGER_MAX_SPEED_M_PER_S + 0.01, "{scenario}: {speed} m/s");
                }
            }
        }
    }
    // A speed the motors cannot give is refused for the TurtleBot, not for the Husky.
    let fast = SimConfig { speed_m_per_s: 0.3, ..turtle("nominal", 1) };
    let err = sim::simulate(&fast, &dir.path().join("fast.mcap")).expect_err("too fast");
    assert!(err.to_string().contains("0.22"), "{err}");
    assert!(SimConfig { speed_m_per_s: 0.3, ..SimConfig::default() }.validate().is_ok());
}

#[test]
fn the_scenarios_write_their_fault_windows_and_act_inside_them() {
    let dir = tempfile::tempdir().expect("tempdir");
    let windows = |r: &SimReport| {
        sim::write_fault_windows(r).expect("write");
        robot_vitals::faults::read_fault_windows(&r.path).expect("parse").expect("a fault file")
    };
    let position = |path: &Path, t_s: f64| {
        let odom = messages(path, "/odometry/filtered");
        let start = odom[0].0;
        let (_, data) =
            odom.iter().find(|(t, _)| (*t - start) as f64 * 1e-9 >= t_s - 1e-6).expect("a message");
        let o: Odometry<Header2> = cdr(data);
        (o.pose.pose.position.x, o.pose.pose.position.y)
    };

    let stuck = simulate(&turtle("stuck", 2), dir.path(), "stuck.mcap");
    assert_eq!(windows(&stuck), vec![(10.0, 25.0)]);
    let (a, b) = (position(&stuck.path, 10.5), position(&stuck.path, 24.5));
    assert!((a.0 - b.0).hypot(a.1 - b.1) < 0.005, "moved while held: {a:?} → {b:?}");
    let (c, d) = (position(&stuck.path, 3.0), position(&stuck.path, 8.0));
    assert!((c.0 - d.0).hypot(c.1 - d.1) > 0.8, "did not drive before: {c:?} → {d:?}");

    let slip = simulate(&turtle("high-friction", 3), dir.path(), "slip.mcap");
    assert_eq!(windows(&slip), vec![(10.0, 25.0)]);
    // Half the wheel speed is lost: the raw odometry runs ahead of the fused pose in the window.
    let drift = |t_s: f64| {
        let raw = messages(&slip.path, "/odom");
        let start = raw[0].0;
        let (_, data) =
            raw.iter().find(|(t, _)| (*t - start) as f64 * 1e-9 >= t_s - 1e-6).expect("a message");
        let o: Odometry<Header2> = cdr(data);
        let f = position(&slip.path, t_s);
        (o.pose.pose.position.x - f.0).hypot(o.pose.pose.position.y - f.1)
    };
    assert!(drift(9.5) < 0.03 && drift(24.5) > 1.2, "{} {}", drift(9.5), drift(24.5));

    let noise = simulate(&turtle("laser-noise", 4), dir.path(), "noise.mcap");
    assert_eq!(windows(&noise), vec![(7.0, 14.0)]);

    // Rough patches: the fault windows are where the IMU shakes.
    let rough = simulate(&turtle("uneven-terrain", 5), dir.path(), "rough.mcap");
    let w = windows(&rough);
    assert!(!w.is_empty());
    let imu = messages(&rough.path, "/imu");
    let start = imu[0].0;
    let (mut inside, mut outside) = (Vec::new(), Vec::new());
    for (t, data) in &imu {
        let t_s = (*t - start) as f64 * 1e-9;
        let z = cdr::<Imu<Header2>>(data).linear_acceleration.z - 9.81;
        if w.iter().any(|(a, b)| t_s >= *a && t_s < *b) { inside.push(z) } else { outside.push(z) }
    }
    let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt();
    assert!(
        !inside.is_empty() && rms(&inside) > 5.0 * rms(&outside),
        "rms inside {} outside {}",
        rms(&inside),
        rms(&outside)
    );
    // The TurtleBot's jolts there: σ 5 m/s² (twice the Husky's) with 0.6 m/s² of vibration.
    assert!((rms(&inside) - 5.0).abs() < 1.5, "rms {}", rms(&inside));
}

#[test]
fn an_experiment_on_the_turtlebot_keeps_its_robot_at_every_level() {
    let dir = tempfile::tempdir().expect("tempdir");
    let base = turtle("laser-noise", 100);
    let trials = sim::experiment(&base, dir.path(), 1).expect("experiment");
    assert_eq!(trials.len(), 4);
    for t in &trials {
        assert_eq!(t.report.robot, RobotModel::TurtleBot);
        assert_eq!(messages(&t.report.path, "/scan").len() as f64, (t.report.duration_s / 0.2).floor() + 1.0);
    }
}

/// Seconds from the goal to T_comp, and the mean speed over the noise window, of one seed's
/// run at each of the experiment's noise levels.
fn noise_effect(config: &SimConfig, dir: &Path, profile: &Profile) -> Vec<(f64, f64)> {
    sim::experiment::NOISE_LEVELS
        .iter()
        .map(|&scale| {
            let c = SimConfig {
                noise_scale_m: scale,
                scenario: "laser-noise".parse().expect("scenario"),
                ..config.clone()
            };
            let r = simulate(&c, dir, &format!("{:?}_{scale}.mcap", c.robot));
            let a = analyse(&r.path, profile);
            let velocity = vitals::REGISTRY.iter().position(|v| v.id() == "velocity").expect("velocity");
            let speeds: Vec<f64> = (8..=14).filter_map(|k| a.vital(velocity).signal[k]).collect();
            (a.end().t_comp_s.expect("T_comp"), speeds.iter().sum::<f64>() / speeds.len() as f64)
        })
        .collect()
}

#[test]
fn laser_noise_slows_the_turtlebot_in_its_hall_as_it_slows_the_husky_in_its_own() {
    let dir = tempfile::tempdir().expect("tempdir");
    let husky = noise_effect(
        &SimConfig { seed: 7, ..SimConfig::default() },
        dir.path(),
        &Profile::built_in("husky").expect("husky"),
    );
    let turtlebot = noise_effect(&turtle("nominal", 7), dir.path(), &turtlebot_profile());
    for (robot, effect, cruise) in [("husky", &husky, 0.5), ("turtlebot", &turtlebot, 0.2)] {
        // The noisier, the later: the phantom close returns hold the planner back.
        assert!(effect.windows(2).all(|w| w[1].0 >= w[0].0), "{robot}: {effect:?}");
        let slowed = effect[3].1 / effect[0].1;
        assert!(effect[0].1 > 0.9 * cruise && slowed < 0.6, "{robot}: {effect:?}");
        assert!(effect[3].0 >= effect[0].0 + 3.0, "{robot}: {effect:?}");
    }
    // The same noise per metre of range slows both alike: the TurtleBot's hall is the Husky's
    // at 0.4 × the size, and so are its planner's distances.
    for level in 1..4 {
        let (h, t) = (husky[level].1 / husky[0].1, turtlebot[level].1 / turtlebot[0].1);
        assert!((h - t).abs() < 0.2, "level {level}: husky {h:.2}, turtlebot {t:.2}");
    }
}

fn cli() -> Command {
    Command::new(env!("CARGO_BIN_EXE_robot-vitals"))
}

/// The turtlebot profile as it shipped before it was fitted: the Husky's laser constants
/// (a = 5, b = 1, §III-E) on the 360-beam LDS.
fn unfitted_turtlebot(dir: &Path) -> (Profile, PathBuf) {
    let mut p = turtlebot_profile();
    let laser = vitals::by_id("laser_noise").expect("laser_noise");
    p.set_param(laser, "a", 5.0);
    p.set_param(laser, "b", 1.0);
    let path = dir.join("unfitted.yaml");
    p.save(&path, &["the turtlebot profile with the paper's laser constants".to_owned()]).expect("save");
    (p, path)
}

#[test]
fn the_laser_ceiling_warns_under_the_husky_constants_on_a_turtlebot_and_not_under_the_fitted_profile() {
    let dir = tempfile::tempdir().expect("tempdir");
    let r = simulate(&turtle("laser-noise", 8), dir.path(), "noise.mcap");
    let (unfitted, unfitted_path) = unfitted_turtlebot(dir.path());

    let w = ceiling::for_analysis(&analyse(&r.path, &unfitted));
    assert_eq!(w.len(), 1, "{w:?}");
    assert_eq!(
        (w[0].vital, w[0].reach, w[0].key.as_str()),
        ("laser_noise", Reach::NeverAlarms, "vitals.laser_noise.b")
    );
    // 360 beams × one isolated pixel's σ on the 600 px image: √(π/2)/(6·598²)·16·255 each.
    let ceiling = 360.0 * (std::f64::consts::PI / 2.0).sqrt() / (6.0 * 598.0 * 598.0) * 16.0 * 255.0;
    assert!((w[0].limit.expect("a limit") - ceiling).abs() < 1e-12);
    assert!(w[0].p_bound < 0.5);
    // No tick of the run, noise or not, got above the ceiling or to P = 0.5.
    let a = analyse(&r.path, &unfitted);
    let laser = vitals::REGISTRY.iter().position(|v| v.id() == "laser_noise").expect("laser");
    assert!(a.vital(laser).signal.iter().flatten().all(|s| *s <= ceiling));
    assert!(a.vital(laser).p.iter().flatten().all(|p| *p < 0.5));

    // The fitted profile puts P = 0.5 within the LDS's reach.
    assert!(ceiling::for_analysis(&analyse(&r.path, &turtlebot_profile())).is_empty());

    // analyze and inspect print it, naming the constant and the value that would do.
    for command in ["analyze", "inspect"] {
        let out = cli().arg(command).arg(&r.path).arg("--profile").arg(&unfitted_path).output().expect("run");
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(
            text.contains("laser_noise cannot alarm")
                && text.contains("vitals.laser_noise.b (now 1) ≤ 0.858"),
            "{command}: {text}"
        );
        let out = cli().arg(command).arg(&r.path).args(["--profile", "turtlebot"]).output().expect("run");
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(out.status.success() && !text.contains("warnings"), "{command}: {text}");
    }
}

#[test]
fn the_husky_sample_data_is_regenerated_byte_for_byte() {
    // The shipped sample recordings were written before the simulator had a second robot.
    let dir = tempfile::tempdir().expect("tempdir");
    sim::sample_data(dir.path()).expect("sample data");
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("sample_data");
    for (stem, _) in sim::experiment::sample_configs() {
        for ext in ["mcap", "faults.yaml"] {
            let name = format!("{stem}.{ext}");
            let (a, b) = (std::fs::read(dir.path().join(&name)), std::fs::read(shipped.join(&name)));
            assert!(a.expect("written") == b.expect("shipped"), "{name} differs from the shipped file");
        }
    }
}
