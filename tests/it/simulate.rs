//! The simulator against the vitals: each scenario writes a recording, the husky profile
//! analyses it, and the vital the scenario degrades must respond at the times it defines (and
//! the others must not). Also the file itself: ROS 2 schemas, index, stamps, determinism.

use crate::common::husky;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use robot_vitals::analysis::{Analysis, analyze_file};
use robot_vitals::sim::{self, Condition, Scenario, SimConfig, SimError, SimReport, Window};
use robot_vitals::vitals::REGISTRY;

fn index(id: &str) -> usize {
    REGISTRY.iter().position(|v| v.id() == id).expect("vital id")
}

struct Run {
    _dir: tempfile::TempDir,
    path: PathBuf,
    report: SimReport,
    analysis: Analysis,
}

fn run(config: &SimConfig) -> Run {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("run.mcap");
    let report = sim::simulate(config, &path).expect("simulate");
    let analysis = analyze_file(&path, &husky(), &mut |_| {}).expect("analyse").1;
    Run { _dir: dir, path, report, analysis }
}

fn scenario(name: &str) -> SimConfig {
    SimConfig::for_scenario(name.parse().expect("scenario"))
}

/// P of vital `id` at tick `k` (ticks are whole seconds from the goal message).
fn p(a: &Analysis, id: &str, k: usize) -> f64 {
    a.vital(index(id)).p[k].unwrap_or_else(|| panic!("{id} unobserved at tick {k}"))
}

fn mean(values: impl Iterator<Item = f64>) -> f64 {
    let v: Vec<f64> = values.collect();
    assert!(!v.is_empty());
    v.iter().sum::<f64>() / v.len() as f64
}

#[test]
fn a_nominal_run_reaches_the_goal_without_an_adverse_event() {
    let r = run(&SimConfig::default());
    let a = &r.analysis;
    let end = a.end();
    assert!(end.reached);
    // 19.5 m at 0.5 m/s after a half-second ramp: within 0.5 m after about 38 s.
    let t_comp = end.t_comp_s.expect("T_comp");
    assert!((37.0..=41.0).contains(&t_comp), "{t_comp}");
    let simulated = r.report.goal_reached_s.expect("reached in the simulation");
    assert!((t_comp - simulated).abs() <= 1.0, "{t_comp} vs {simulated}");
    assert!(a.adverse_events().is_empty(), "{:?}", a.adverse_events());
    let s = a.summary();
    assert!(s.lowest_health.expect("health") > -1.0, "{:?}", s.lowest_health);
    for k in 1..a.len() {
        assert!(p(a, "velocity", k) < 0.05, "velocity at {k}");
        assert_eq!(p(a, "localisation", k), 0.0, "localisation at {k}");
        assert!(p(a, "jerk", k) < 0.01, "jerk at {k}");
    }
    for k in 12..a.len() {
        assert!(p(a, "goal_progress", k) < 0.01, "goal progress at {k}");
    }
    // A clean scan of the hall: the laser vital stays below one half everywhere.
    for k in 0..a.len() {
        assert!(p(a, "laser_noise", k) < 0.5, "laser at {k}: {}", p(a, "laser_noise", k));
    }
}

#[test]
fn five_seconds_stuck_drive_velocity_p_above_0_9_and_raise_an_adverse_event() {
    let config = scenario("stuck");
    assert_eq!(config.stuck_window, Window::new(10.0, 25.0));
    let r = run(&config);
    let a = &r.analysis;
    for k in 1..=10 {
        assert!(p(a, "velocity", k) < 0.05, "tick {k} before the hold");
    }
    // Tick k holds the motion over (k − 1, k]: still from tick 11, five seconds by tick 15.
    for k in 15..=25 {
        assert!(p(a, "velocity", k) > 0.9, "tick {k}: {}", p(a, "velocity", k));
    }
    for k in 27..a.len() {
        assert!(p(a, "velocity", k) < 0.05, "tick {k} after the hold");
    }
    let events = a.adverse_events();
    assert!(!events.is_empty());
    assert!(events.iter().all(|e| e.dominant_vital.as_deref() == Some("velocity")), "{events:?}");
    // The shipped alarm (persistence, p_on 0.5, one tick) raises on the first tick whose
    // velocity P passes 0.5: three seconds still, at tick 13 (P(3 s) = 0.68 with a 1.5, b 2.5).
    let first = (1..a.len()).find(|k| p(a, "velocity", *k) > 0.5).expect("P passes 0.5");
    assert_eq!(first, 13);
    assert!(events.iter().all(|e| e.start_s >= first as f64 && e.end_s <= 30.0), "{events:?}");
    // The hold costs its fifteen seconds.
    let t_comp = a.end().t_comp_s.expect("reached after the hold");
    assert!((52.0..=56.0).contains(&t_comp), "{t_comp}");
}

#[test]
fn laser_noise_raises_laser_p_during_the_noise_and_only_then() {
    let r = run(&scenario("laser-noise"));
    let a = &r.analysis;
    // Noise on the scans stamped in [7, 14): ticks 7 to 13 hold them.
    let inside: Vec<f64> = (7..=13).map(|k| p(a, "laser_noise", k)).collect();
    let outside: Vec<f64> =
        (0..a.len()).filter(|k| !(7..=13).contains(k)).map(|k| p(a, "laser_noise", k)).collect();
    let lowest_inside = inside.iter().copied().fold(f64::INFINITY, f64::min);
    let highest_outside = outside.iter().copied().fold(0.0, f64::max);
    assert!(lowest_inside > highest_outside + 0.1, "{inside:?} vs {outside:?}");
    assert!(mean(inside.into_iter()) > 2.5 * mean(outside.into_iter()));
    // The other sensors are untouched.
    for k in 1..a.len() {
        assert!(p(a, "jerk", k) < 0.01 && p(a, "localisation", k) == 0.0, "tick {k}");
    }
    // Phantom close returns slow the planner: the run takes longer than the nominal one.
    let nominal = run(&SimConfig::default()).analysis.end().t_comp_s.expect("nominal T_comp");
    assert!(a.end().t_comp_s.expect("T_comp") > nominal);
}

#[test]
fn slip_raises_localisation_p_while_the_wheels_slip() {
    let config = scenario("high-friction");
    assert_eq!(config.slip_window, Window::new(10.0, 25.0));
    let r = run(&config);
    let a = &r.analysis;
    for k in 1..=10 {
        assert_eq!(p(a, "localisation", k), 0.0, "tick {k} before the slip");
    }
    // One more second of drift per tick, P = 0.2 per second, certain after five.
    for k in 11..15 {
        assert!(p(a, "localisation", k + 1) > p(a, "localisation", k), "tick {k}");
    }
    for k in 15..=25 {
        assert_eq!(p(a, "localisation", k), 1.0, "tick {k}");
    }
    for k in 27..a.len() {
        assert_eq!(p(a, "localisation", k), 0.0, "tick {k} after the slip");
    }
    let events = a.adverse_events();
    assert!(!events.is_empty());
    assert!(events.iter().all(|e| e.dominant_vital.as_deref() == Some("localisation")), "{events:?}");
    // The raw odometry ran ahead by about half the distance driven in the slip window.
    let ticks = a.ticks();
    let (raw, fused) = (ticks.raw[30].expect("raw"), ticks.ekf[30].expect("fused"));
    let ahead = raw.x - fused.x;
    assert!((3.0..4.5).contains(&ahead), "{ahead}");
}

#[test]
fn uneven_terrain_shakes_the_jerk_vital_on_the_rough_patches_and_slows_the_run() {
    let r = run(&scenario("uneven-terrain"));
    let a = &r.analysis;
    let rough: Vec<(f64, f64)> = r
        .report
        .episodes
        .iter()
        .filter(|e| e.condition == Condition::UnevenTerrain)
        .map(|e| (e.start_s, e.end_s))
        .collect();
    assert!(!rough.is_empty(), "seed 1 crosses rough patches");
    // Tick k's jerk compares the IMU means over (k − 2, k − 1] and (k − 1, k].
    let on = |k: usize| rough.iter().any(|(s, e)| k as f64 - 2.0 >= *s && (k as f64) < *e);
    let near = |k: usize| rough.iter().any(|(s, e)| k as f64 + 1.0 > *s && (k as f64) - 3.0 < *e);
    let on_patch = mean((1..a.len()).filter(|k| on(*k)).map(|k| p(a, "jerk", k)));
    let off_patch: Vec<f64> = (1..a.len()).filter(|k| !near(*k)).map(|k| p(a, "jerk", k)).collect();
    assert!(on_patch > 0.5, "{on_patch}");
    assert!(off_patch.iter().all(|p| *p < 0.01), "{off_patch:?}");
    let nominal = run(&SimConfig::default()).analysis.end().t_comp_s.expect("nominal T_comp");
    assert!(a.end().t_comp_s.expect("T_comp") > nominal + 5.0);
}

#[test]
fn combined_scenarios_degrade_each_vital_they_name() {
    let r = run(&scenario("laser-noise,uneven-terrain"));
    assert_eq!(r.report.scenario, "laser-noise,uneven-terrain");
    let a = &r.analysis;
    let laser_inside = mean((7..=13).map(|k| p(a, "laser_noise", k)));
    assert!(laser_inside > 0.45, "{laser_inside}");
    let jerk = a.summary().mean_p[index("jerk")].1.expect("jerk observed");
    assert!(jerk > 0.1, "{jerk}");
}

#[test]
fn the_same_seed_writes_the_same_bytes_and_another_seed_does_not() {
    let dir = tempfile::tempdir().expect("tempdir");
    let config = scenario("laser-noise,uneven-terrain");
    let write = |name: &str, seed: u64| {
        let path = dir.path().join(name);
        sim::simulate(&SimConfig { seed, ..config.clone() }, &path).expect("simulate");
        std::fs::read(&path).expect("read back")
    };
    let (a, b, c) = (write("a.mcap", 7), write("b.mcap", 7), write("c.mcap", 8));
    assert!(a == b, "same seed, different bytes");
    assert!(a != c, "different seeds, same bytes");
}

/// Every record of an MCAP file, from its own bytes, by the `mcap` crate's reader.
fn read_mcap(path: &Path) -> (Vec<u8>, mcap::Summary) {
    let bytes = std::fs::read(path).expect("read");
    let summary = mcap::Summary::read(&bytes).expect("summary").expect("the file has a summary");
    (bytes, summary)
}

#[test]
fn recordings_are_ros2_mcap_with_full_schemas_an_index_and_log_time_equal_to_the_stamp() {
    let r = run(&SimConfig::default());
    let (bytes, summary) = read_mcap(&r.path);
    assert!(!summary.chunk_indexes.is_empty());
    assert!(summary.chunk_indexes.iter().all(|c| c.compression == "zstd"));
    let topics: BTreeMap<String, (String, String, String)> = summary
        .channels
        .values()
        .map(|c| {
            let s = c.schema.as_ref().expect("every channel has a schema");
            (c.topic.clone(), (s.name.clone(), s.encoding.clone(), c.message_encoding.clone()))
        })
        .collect();
    let expected = [
        ("/front/scan", "sensor_msgs/msg/LaserScan"),
        ("/husky_velocity_controller/odom", "nav_msgs/msg/Odometry"),
        ("/imu/data", "sensor_msgs/msg/Imu"),
        ("/move_base_simple/goal", "geometry_msgs/msg/PoseStamped"),
        ("/odometry/filtered", "nav_msgs/msg/Odometry"),
    ];
    assert_eq!(topics.keys().map(String::as_str).collect::<Vec<_>>(), expected.map(|e| e.0));
    for (topic, ty) in expected {
        assert_eq!(topics[topic], (ty.to_owned(), "ros2msg".to_owned(), "cdr".to_owned()), "{topic}");
    }
    let odom_schema = summary.schemas.values().find(|s| s.name == "nav_msgs/msg/Odometry").expect("schema");
    let text = String::from_utf8(odom_schema.data.to_vec()).expect("utf-8 schema");
    for dep in ["std_msgs/Header", "builtin_interfaces/Time", "geometry_msgs/TwistWithCovariance"] {
        assert!(text.contains(&format!("\n{}\nMSG: {dep}\n", "=".repeat(80))), "{dep} in\n{text}");
    }

    // Rates: 50 Hz IMU, 20 Hz odometry, 10 Hz scans, one goal.
    let stats = summary.stats.as_ref().expect("statistics");
    let count = |topic: &str| {
        let id = summary.channels.values().find(|c| c.topic == topic).expect("channel").id;
        stats.channel_message_counts[&id] as f64
    };
    let d = r.report.duration_s;
    assert_eq!(count("/move_base_simple/goal"), 1.0);
    for (topic, hz) in [("/imu/data", 50.0), ("/odometry/filtered", 20.0), ("/front/scan", 10.0)] {
        assert!((count(topic) - (hz * d + 1.0)).abs() <= 1.0, "{topic}: {}", count(topic));
    }
    assert_eq!(stats.message_start_time, sim::START_TIME_S * 1_000_000_000);

    // Log time is the header stamp (builtin_interfaces/Time right after the CDR header).
    let mut checked = 0;
    for message in mcap::MessageStream::new(&bytes).expect("stream") {
        let message = message.expect("message");
        let sec = i32::from_le_bytes(message.data[4..8].try_into().expect("sec")) as u64;
        let nanosec = u32::from_le_bytes(message.data[8..12].try_into().expect("nanosec")) as u64;
        assert_eq!(sec * 1_000_000_000 + nanosec, message.log_time, "{}", message.channel.topic);
        assert_eq!(message.publish_time, message.log_time);
        checked += 1;
    }
    assert_eq!(checked as u64, r.report.messages);
}

#[test]
fn a_patrol_sends_a_new_goal_at_each_turn_and_never_stalls() {
    let config = SimConfig { duration_s: Some(150.0), ..scenario("patrol") };
    let r = run(&config);
    // A leg is 19.5 m, about 40 s plus the turn.
    assert!((3..=4).contains(&r.report.goals), "{}", r.report.goals);
    assert!((r.report.duration_s - 150.0).abs() < 0.02);
    let a = &r.analysis;
    let ticks = a.ticks();
    assert_eq!(
        ticks.goal.iter().flatten().map(|g| g[0].to_bits()).collect::<std::collections::BTreeSet<_>>().len(),
        2
    );
    // Turning at a goal, the robot creeps on rather than spinning on the spot.
    assert!(a.vital(index("velocity")).event.iter().flatten().all(|e| *e == 0.0));
}

#[test]
fn an_experiment_writes_levels_by_trials_and_t_comp_grows_with_the_rough_share() {
    let dir = tempfile::tempdir().expect("tempdir");
    let base = scenario("uneven-terrain");
    let trials = sim::experiment(&base, dir.path(), 2).expect("experiment");
    assert_eq!(trials.len(), 8);
    let levels = ["terrain_0.00", "terrain_0.15", "terrain_0.30", "terrain_0.45"];
    let mut t_comp = vec![vec![0.0; 2]; 4];
    for t in &trials {
        let level = levels.iter().position(|l| *l == t.level).expect("known level");
        let expected = dir.path().join(t.level.as_str()).join(format!("trial_{}.mcap", t.trial));
        assert_eq!(t.report.path, expected);
        let analysis = analyze_file(&expected, &husky(), &mut |_| {}).expect("analyse").1;
        t_comp[level][t.trial - 1] = analysis.end().t_comp_s.expect("every trial reaches the goal");
    }
    // Every trial has its own seed, so the patches of one level no longer nest in the next's
    // and T_comp need not rise trial by trial at each step; over the whole range it clearly
    // rises for every trial.
    for trial in 0..2 {
        assert!(t_comp[3][trial] >= t_comp[0][trial] + 8.0, "{t_comp:?}");
    }
    let csv = std::fs::read_to_string(dir.path().join("experiment.csv")).expect("experiment.csv");
    assert_eq!(csv.lines().count(), 9);
    // Trial k of level i has seed 1 + 2·i + k − 1: the last is 8, and no seed repeats.
    assert!(csv.contains("terrain_0.45,2,8,terrain_0.45/trial_2.mcap,"), "{csv}");
    let seeds: std::collections::BTreeSet<&str> =
        csv.lines().skip(1).map(|l| l.split(',').nth(2).expect("seed")).collect();
    assert_eq!(seeds.len(), 8, "{csv}");
    // Ground truth beside every trial: the rough patches it crossed, none on a clean floor.
    for t in &trials {
        let windows =
            robot_vitals::faults::read_fault_windows(&t.report.path).expect("parse").expect("a file");
        // Written in hundredths of a second, the simulation's step.
        let truth = sim::fault_windows(&t.report);
        assert_eq!(windows.len(), truth.len(), "{}", t.report.path.display());
        for (w, e) in windows.iter().zip(&truth) {
            assert!((w.0 - e.0).abs() < 0.006 && (w.1 - e.1).abs() < 0.006, "{w:?} vs {e:?}");
        }
        assert_eq!(windows.is_empty(), t.level == "terrain_0.00", "{}", t.report.path.display());
    }
}

#[test]
fn clean_runs_of_different_seeds_differ_by_more_than_the_start_delay() {
    // Each seed drives at its own speed (±4 %) from its own heading, so over six seeds the
    // arrival times spread wider than the planner's 0.1–0.5 s start delay could make them,
    // and the analysis's T_comp (whole ticks) is not one value for all.
    let runs: Vec<Run> = (1..=6).map(|seed| run(&SimConfig { seed, ..SimConfig::default() })).collect();
    let arrivals: Vec<f64> = runs.iter().map(|r| r.report.goal_reached_s.expect("reached")).collect();
    let spread =
        arrivals.iter().copied().fold(f64::MIN, f64::max) - arrivals.iter().copied().fold(f64::MAX, f64::min);
    assert!(spread > 1.0, "{arrivals:?}");
    let t_comp: std::collections::BTreeSet<u64> =
        runs.iter().map(|r| r.analysis.end().t_comp_s.expect("T_comp").to_bits()).collect();
    assert!(t_comp.len() >= 2, "{arrivals:?}");
    // And still none of them is an adverse event.
    assert!(runs.iter().all(|r| r.analysis.adverse_events().is_empty()));
}

#[test]
fn the_fault_file_of_a_stuck_run_covers_exactly_the_ticks_where_the_robot_is_held_still() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("stuck.mcap");
    let report = sim::simulate(&scenario("stuck"), &path).expect("simulate");
    let written = sim::write_fault_windows(&report).expect("write the fault windows");
    assert_eq!(written, dir.path().join("stuck.faults.yaml"));
    let windows = robot_vitals::faults::read_fault_windows(&path).expect("parse").expect("found beside it");
    assert_eq!(windows, vec![(10.0, 25.0)]);
    // In the analysis's time (seconds since the goal message): the raw odometry, which has no
    // noise, stays put over (k − 1, k] exactly on the ticks whose second lies in the window.
    let a = analyze_file(&path, &husky(), &mut |_| {}).expect("analyse").1;
    let ticks = a.ticks();
    let at = |k: usize| ticks.raw[k].map(|p| (p.x, p.y)).expect("raw odometry");
    let still: Vec<usize> = (1..a.len()).filter(|&k| at(k) == at(k - 1)).collect();
    let (start, end) = windows[0];
    let inside: Vec<usize> = (1..a.len()).filter(|&k| (k - 1) as f64 >= start && k as f64 <= end).collect();
    assert_eq!(still, inside);
    // A nominal run's file is an empty list.
    let nominal = dir.path().join("nominal.mcap");
    let report = sim::simulate(&SimConfig::default(), &nominal).expect("simulate");
    sim::write_fault_windows(&report).expect("write");
    assert_eq!(robot_vitals::faults::read_fault_windows(&nominal).expect("parse"), Some(vec![]));
}

#[test]
fn overlapping_episodes_merge_into_one_fault_window() {
    let config = SimConfig {
        stuck_window: Window::new(12.0, 16.0),
        slip_window: Window::new(15.0, 20.0),
        noise_window: Window::new(30.0, 31.0),
        ..scenario("laser-noise,high-friction,stuck")
    };
    let r = run(&config);
    assert_eq!(sim::fault_windows(&r.report), vec![(12.0, 20.0), (30.0, 31.0)]);
}

#[test]
fn bad_configurations_are_refused_before_anything_is_written() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("x.mcap");
    for config in [
        SimConfig { slip: 1.0, ..SimConfig::default() },
        SimConfig { terrain_share: 1.5, ..SimConfig::default() },
        SimConfig { noise_scale_m: -0.1, ..SimConfig::default() },
        SimConfig { duration_s: Some(0.0), ..SimConfig::default() },
        SimConfig { duration_s: Some(f64::NAN), ..SimConfig::default() },
        SimConfig { stuck_window: Window::new(5.0, 1.0), ..SimConfig::default() },
    ] {
        assert!(matches!(sim::simulate(&config, &path), Err(SimError::Config(_))), "{config:?}");
        assert!(!path.exists());
    }
    let missing = dir.path().join("no/such/dir/x.mcap");
    let err = sim::simulate(&SimConfig::default(), &missing).expect_err("unwritable");
    assert!(matches!(err, SimError::Io { .. }) && err.to_string().contains("no/such/dir"), "{err}");
    assert_eq!(Scenario::of(&[Condition::Stuck, Condition::LaserNoise]).to_string(), "laser-noise,stuck");
}

fn cli() -> Command {
    Command::new(env!("CARGO_BIN_EXE_robot-vitals"))
}

#[test]
fn simulate_on_the_command_line_writes_what_analyze_reads() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("cli.mcap");
    let out = cli()
        .args([
            "simulate",
            "--scenario",
            "high-friction",
            "--slip",
            "0.4",
            "--slip-window",
            "5:15",
            "--seed",
            "3",
        ])
        .arg(&path)
        .output()
        .expect("run");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("high-friction") && text.contains("wheels slip 40 %"), "{text}");
    let analysis = analyze_file(&path, &husky(), &mut |_| {}).expect("analyse").1;
    assert_eq!(p(&analysis, "localisation", 10), 1.0);
    // The ground truth beside it, in the format `fit` and `evaluate` read.
    let faults = dir.path().join("cli.faults.yaml");
    assert!(text.contains(&format!("wrote {}", faults.display())), "{text}");
    assert_eq!(robot_vitals::faults::read_fault_windows(&path).expect("parse"), Some(vec![(5.0, 15.0)]));

    let bad = cli().args(["simulate", "--scenario", "mud"]).arg(&path).output().expect("run");
    assert_eq!(bad.status.code(), Some(2), "{}", String::from_utf8_lossy(&bad.stderr));
    let bad = cli().args(["simulate", "--slip", "1.5"]).arg(&path).output().expect("run");
    assert_eq!(bad.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("slip"));
}

#[test]
fn the_shipped_sample_data_shows_each_condition_on_its_vital() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("sample_data");
    let analyse = |stem: &str| {
        let path = dir.join(format!("{stem}.mcap"));
        let size = std::fs::metadata(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).len();
        assert!(size < 2_000_000, "{stem}: {size} bytes");
        analyze_file(&path, &husky(), &mut |_| {}).expect("analyse").1
    };
    let nominal = analyse("nominal");
    assert!(nominal.end().reached && nominal.adverse_events().is_empty());
    for (stem, vital) in [("stuck", "velocity"), ("high_friction", "localisation")] {
        let a = analyse(stem);
        assert!(!a.adverse_events().is_empty(), "{stem}");
        assert!(a.adverse_events().iter().all(|e| e.dominant_vital.as_deref() == Some(vital)), "{stem}");
    }
    // Laser noise on the scans stamped 7–14 s; rough patches along the lane.
    let laser = analyse("laser_noise");
    let window = |a: &Analysis| mean((7..=13).map(|k| p(a, "laser_noise", k)));
    assert!(window(&laser) > window(&nominal) + 0.2, "{} vs {}", window(&laser), window(&nominal));
    let jerk = |a: &Analysis| a.summary().mean_p[index("jerk")].1.expect("jerk observed");
    assert!(jerk(&analyse("uneven_terrain")) > jerk(&nominal) + 0.1);
}
