//! The places where the paper's definitions would mislead a careful user, each on a recording
//! that shows the old behaviour: goal changes on a patrol (and a goal re-clicked in place, and
//! a robot that really drives away), the warm-up of the health, and saturated suffering that
//! the entropy reads as healthy.

use std::path::Path;

use robot_vitals::analysis::{Analysis, analyze_file};
use robot_vitals::health::{AlarmRule, Combine};
use robot_vitals::profile::Profile;
use robot_vitals::sim::{self, Condition, Scenario, SimConfig};

fn husky() -> Profile {
    Profile::built_in("husky").unwrap()
}

/// A sample recording's info and its analysis under `profile`.
fn read_sample(name: &str, profile: &Profile) -> (robot_vitals::recording::RecordingInfo, Analysis) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("sample_data").join(name);
    analyze_file(&path, profile, &mut |_| {}).expect("analyse the sample")
}

fn sample(name: &str, profile: &Profile) -> Analysis {
    read_sample(name, profile).1
}

const GOAL_PROGRESS: usize = 0;

#[test]
fn a_patrol_s_goal_changes_raise_no_goal_progress_alarm_and_leave_no_blind_spot() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("patrol.mcap");
    let mut config = SimConfig::for_scenario(Scenario::of(&[Condition::Patrol]));
    config.duration_s = Some(300.0);
    let report = sim::simulate(&config, &path).expect("simulate a patrol");
    let (_, a) = analyze_file(&path, &husky(), &mut |_| {}).unwrap();
    let ticks = a.ticks();
    let changes: Vec<usize> = (1..a.len()).filter(|k| ticks.goal[*k] != ticks.goal[k - 1]).collect();
    assert!(changes.len() >= 6, "{} goal changes in {} goals", changes.len(), report.goals);
    let gp = a.vital(GOAL_PROGRESS);
    // The lag starts no earlier than each change and the filter weighs the taps it has, so
    // the vital is defined on every tick from the second of the run on, turns included.
    for k in 2..a.len() {
        assert!(gp.event[k].is_some(), "goal progress undefined at tick {k} (changes at {changes:?})");
    }
    // On the change's own tick the lag has nothing to difference; the next tick spans one.
    for &k in &changes {
        assert_eq!(gp.signal[k], None, "tick {k}");
        assert!(gp.signal[k + 1].is_some(), "tick {}", k + 1);
    }
    let worst = gp.p.iter().flatten().copied().fold(0.0, f64::max);
    assert!(worst <= 0.5, "goal progress P reaches {worst:.3} on a nominal patrol");
    assert!(a.adverse_events().is_empty(), "{:?}", a.adverse_events());
    // The health, once warm, is defined on every tick to the end.
    let s = a.summary();
    assert!(s.warm_up_ticks < 2 + husky().health.window, "warm-up {}", s.warm_up_ticks);
    assert_eq!(s.undefined_after_warm_up, 0);
    assert!(a.health()[s.warm_up_ticks..].iter().all(Option::is_some));
}

/// A straight drive at 0.5 m/s towards (15, 0), fused and raw odometry at 10 Hz, its goal sent
/// at t = 0 and, with `reclick`, sent again `reclick` metres off at t = 10 s.
fn straight_drive(path: &Path, reclick: Option<f64>) {
    use robot_vitals::recording::{Encoding, RosType};
    use robot_vitals::testkit::messages::{self as build, Cdr, Wire};
    let t0 = 1_000_000_000_000u64;
    let mut messages = vec![Cdr::message(
        "/move_base/current_goal",
        RosType::PoseStamped,
        t0,
        &build::pose_stamped(Cdr::header(t0, 0), 15.0, 0.0, 0.0),
    )];
    for i in 0..=300u64 {
        let t = t0 + i * 100_000_000;
        let x = (0.05 * i as f64).min(15.0);
        for topic in ["/odometry/filtered", "/husky_velocity_controller/odom"] {
            messages.push(Cdr::message(
                topic,
                RosType::Odometry,
                t,
                &build::odometry(Cdr::header(t, 0), x, 0.0, 0.0),
            ));
        }
        if i == 100
            && let Some(off) = reclick
        {
            let pose = build::pose_stamped(Cdr::header(t, 0), 15.0 + off, 0.0, 0.0);
            messages.push(Cdr::message("/move_base/current_goal", RosType::PoseStamped, t, &pose));
        }
    }
    robot_vitals::testkit::mcap::write_file(
        path,
        mcap::WriteOptions::new(),
        Encoding::Cdr,
        robot_vitals::testkit::Schema::Real,
        &messages,
    )
    .unwrap();
}

#[test]
fn a_goal_re_clicked_within_the_tolerance_is_the_same_goal() {
    let dir = tempfile::tempdir().unwrap();
    let csv = |reclick: Option<f64>| {
        let path = dir.path().join(format!("drive_{reclick:?}.mcap"));
        straight_drive(&path, reclick);
        let (_, a) = analyze_file(&path, &husky(), &mut |_| {}).unwrap();
        let mut out = Vec::new();
        robot_vitals::report::write_csv(&a, &mut out).unwrap();
        (String::from_utf8(out).unwrap(), a.summary())
    };
    let (once, s_once) = csv(None);
    let (reclicked, s_reclicked) = csv(Some(0.01));
    assert!(s_once.reached_goal && s_once.t_comp_s.is_some());
    assert_eq!(reclicked, once, "a goal re-clicked 1 cm away changed the analysis");
    assert_eq!(s_reclicked, s_once);
    // A goal moved by more than the tolerance is a new goal: T_comp is measured to it.
    let (_, s_moved) = csv(Some(2.0));
    assert_ne!(s_moved.t_comp_s, s_once.t_comp_s);
}

#[test]
fn a_robot_driving_away_from_its_goal_still_raises_goal_progress() {
    let dir = tempfile::tempdir().unwrap();
    let run = |scenario: Scenario, name: &str| {
        let path = dir.path().join(name);
        let config = SimConfig::for_scenario(scenario);
        sim::simulate(&config, &path).expect("simulate");
        analyze_file(&path, &husky(), &mut |_| {}).unwrap().1
    };
    let away = run(Scenario::of(&[Condition::AwayFromGoal]), "away.mcap");
    let window = SimConfig::default().away_window;
    let p_in = |a: &Analysis, from_s: f64, to_s: f64| {
        let gp = a.vital(GOAL_PROGRESS);
        (0..a.len())
            .filter(|k| (from_s..to_s).contains(&a.ticks().time_s(*k)))
            .filter_map(|k| gp.p[k])
            .fold(0.0, f64::max)
    };
    let during = p_in(&away, window.start_s, window.end_s + 3.0);
    assert!(during > 0.9, "goal progress P {during:.3} while the robot drives away");
    let nominal = run(Scenario::nominal(), "nominal.mcap");
    let clean = p_in(&nominal, 0.0, f64::INFINITY);
    assert!(clean <= 0.5, "goal progress P {clean:.3} on a clean run");
}

#[test]
fn the_health_waits_until_every_heard_vital_has_a_p_then_covers_the_run() {
    let profile = husky();
    let a = sample("nominal.mcap", &profile);
    // Goal progress is the last to start: a lag of one tick at tick 1, its first filter tap
    // with a weight at tick 2; the health needs W = 10 ticks from there: tick 11.
    let first_event = a.vital(GOAL_PROGRESS).event.iter().position(Option::is_some).unwrap();
    assert_eq!(first_event, 2);
    let s = a.summary();
    assert_eq!(s.warm_up_ticks, first_event + profile.health.window - 1);
    assert!(a.health()[..s.warm_up_ticks].iter().all(Option::is_none));
    assert!(a.health()[s.warm_up_ticks..].iter().all(Option::is_some));
    assert_eq!(s.undefined_after_warm_up, 0);
    // Every tick of the first defined window has a P from every observed vital.
    for k in s.warm_up_ticks + 1 - profile.health.window..=s.warm_up_ticks {
        for i in 0..robot_vitals::vitals::registry().len() {
            if *a.observability(i) == robot_vitals::analysis::Observability::Observed {
                assert!(a.vital(i).p[k].is_some(), "vital {i} at tick {k}");
            }
        }
    }
    // The average is over defined ticks only, so the warm-up does not bias it.
    let defined: Vec<f64> = a.health().iter().flatten().copied().collect();
    let mean = defined.iter().sum::<f64>() / defined.len() as f64;
    assert!((s.average_health.unwrap() - mean).abs() < 1e-12);
    let csv = {
        let mut out = Vec::new();
        robot_vitals::report::write_csv(&a, &mut out).unwrap();
        String::from_utf8(out).unwrap()
    };
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let h = header.iter().position(|c| *c == "health").unwrap();
    let row = |k: usize| csv.lines().nth(k + 1).unwrap().split(',').nth(h).unwrap().to_owned();
    assert_eq!(row(s.warm_up_ticks - 1), "");
    assert!(!row(s.warm_up_ticks).is_empty());
}

#[test]
fn saturated_suffering_under_max_is_caught_by_the_second_rule() {
    // The stuck sample: the robot is held still, velocity's P goes to ≈ 1. Under `combine: max`
    // P(suffering) saturates and the entropy reads it as healthy.
    let mut profile = husky();
    profile.health.combine = Combine::Max;
    profile.health.alarm_p_above = None;
    // The health's own rules (the shipped alarm, `persistence`, reads the vitals' P instead).
    profile.health.alarm.rule = robot_vitals::settings::AlarmKind::Suffering;
    let paper_only = sample("stuck.mcap", &profile);
    let saturated = paper_only.window_mean_p().iter().flatten().filter(|p| **p > 0.95).count();
    assert!(saturated > 0, "the stuck sample never saturates under max");
    let health_during: Vec<f64> = paper_only
        .window_mean_p()
        .iter()
        .zip(paper_only.health())
        .filter_map(|(p, h)| Some((*p)?).filter(|p| *p > 0.95).and(*h))
        .collect();
    assert!(health_during.iter().all(|h| *h > -1.4), "{health_during:?}");

    profile.health.alarm_p_above = Some(0.5);
    let (info, both) = read_sample("stuck.mcap", &profile);
    let suffering: Vec<_> =
        both.adverse_events().iter().filter(|e| e.rules.contains(&AlarmRule::Suffering)).collect();
    assert!(!suffering.is_empty(), "{:?}", both.adverse_events());
    assert!(suffering.iter().any(|e| e.dominant_vital.as_deref() == Some("velocity")), "{suffering:?}");
    // Each tick's alarm column says which rule holds there.
    for e in &suffering {
        assert!(both.alarms()[e.start_tick..=e.end_tick].iter().all(Option::is_some));
    }
    // The summary says which rule fired.
    let text = robot_vitals::report::summary_text(&both, &info, "built-in husky");
    assert!(text.contains("alarm suffering"), "{text}");
}

#[test]
fn an_alarm_p_above_outside_zero_to_one_is_refused_and_null_turns_it_off() {
    let text = husky().to_yaml(&[]);
    assert!(text.contains("alarm_p_above: 0.5"), "{text}");
    let off =
        Profile::from_yaml(&text.replace("alarm_p_above: 0.5", "alarm_p_above: null"), Path::new("p.yaml"))
            .unwrap();
    assert_eq!(off.health.alarm_p_above, None);
    let err =
        Profile::from_yaml(&text.replace("alarm_p_above: 0.5", "alarm_p_above: 1.5"), Path::new("p.yaml"))
            .unwrap_err()
            .to_string();
    assert!(err.contains("health.alarm_p_above"), "{err}");
}

#[test]
fn the_goal_topics_are_tried_in_order_and_the_summary_says_which() {
    use robot_vitals::inputs::{Input, InputStatus};
    use robot_vitals::settings::TopicChoice;
    // The built-in husky reads move_base's republished goal first, then RViz's.
    let husky = husky();
    assert_eq!(husky.topic_candidates(Input::Goal), ["/move_base/current_goal", "/move_base_simple/goal"]);
    let a = sample("nominal.mcap", &husky);
    assert_eq!(*a.ticks().status(Input::Goal), InputStatus::Topic("/move_base_simple/goal".into()));
    let mut listed = husky.clone();
    listed.topics.goal = Some(TopicChoice::InOrder(vec!["/nope".into(), "/move_base_simple/goal".into()]));
    let b = sample("nominal.mcap", &listed);
    assert_eq!(b.summary(), a.summary());
}

#[test]
fn a_fixed_goal_stands_in_where_no_goal_topic_is_in_the_recording() {
    use robot_vitals::inputs::{Input, InputStatus};
    use robot_vitals::profile::FixedGoal;
    use robot_vitals::settings::TopicChoice;
    let from_topic = sample("nominal.mcap", &husky());
    let [x, y] = from_topic.ticks().goal.iter().flatten().last().copied().expect("a goal");
    let mut profile = husky();
    profile.topics.goal = Some(TopicChoice::One("/absent".into()));
    profile.goal = Some(FixedGoal { x, y });
    let (info, fixed) = read_sample("nominal.mcap", &profile);
    let status = fixed.ticks().status(Input::Goal).clone();
    assert!(matches!(&status, InputStatus::FixedGoal(why) if why.contains("/absent")), "{status:?}");
    // Goal progress and T_comp read the same goal: every tick holds the fixed one.
    assert!(fixed.ticks().goal.iter().all(|g| *g == Some([x, y])));
    assert_eq!(*fixed.observability(GOAL_PROGRESS), robot_vitals::analysis::Observability::Observed);
    let end = fixed.end();
    assert!(end.reached);
    let k = end.ticks - 1;
    let p = fixed.ticks().ekf[k].unwrap();
    assert!(p.distance_to(x, y) <= profile.task.goal_tolerance);
    let text = robot_vitals::report::summary_text(&fixed, &info, "test");
    assert!(text.contains("goal        fixed at ("), "{text}");
    assert!(text.contains("no /absent topic in the recording"), "{text}");
}
