//! The places where the paper's definitions would mislead a careful user, each on a recording
//! that shows the old behaviour: goal changes on a patrol, the warm-up of the health, and
//! saturated suffering that the entropy reads as healthy.

use std::path::Path;

use robot_vitals::analysis::{Analysis, analyse_file};
use robot_vitals::health::{AlarmRule, Combine};
use robot_vitals::profile::Profile;
use robot_vitals::sim::{self, Condition, Scenario, SimConfig};

fn husky() -> Profile {
    Profile::built_in("husky").unwrap()
}

/// A sample recording's info and its analysis under `profile`.
fn read_sample(name: &str, profile: &Profile) -> (robot_vitals::recording::RecordingInfo, Analysis) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("sample_data").join(name);
    analyse_file(&path, profile, &mut |_| {}).expect("analyse the sample")
}

fn sample(name: &str, profile: &Profile) -> Analysis {
    read_sample(name, profile).1
}

const GOAL_PROGRESS: usize = 0;

#[test]
fn a_patrol_s_goal_changes_raise_no_goal_progress_alarm() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("patrol.mcap");
    let mut config = SimConfig::for_scenario(Scenario::of(&[Condition::Patrol]));
    config.duration_s = Some(300.0);
    let report = sim::simulate(&config, &path).expect("simulate a patrol");
    let (_, a) = analyse_file(&path, &husky(), &mut |_| {}).unwrap();
    let ticks = a.ticks();
    let changes: Vec<usize> = (1..a.len()).filter(|k| ticks.goal[*k] != ticks.goal[k - 1]).collect();
    assert!(changes.len() >= 6, "{} goal changes in {} goals", changes.len(), report.goals);
    let gp = a.vital(GOAL_PROGRESS);
    // Around each change the lag (3 ticks) and the filter (10 signals) span it: unobserved.
    for &k in &changes {
        for j in k..(k + 3 + 9).min(a.len()) {
            assert_eq!(gp.event[j], None, "tick {j}, a goal change at {k}");
        }
    }
    let worst = gp.p.iter().flatten().copied().fold(0.0, f64::max);
    assert!(worst <= 0.5, "goal progress P reaches {worst:.3} on a nominal patrol");
    assert!(a.adverse_events().is_empty(), "{:?}", a.adverse_events());
}

#[test]
fn the_health_waits_until_every_observed_vital_fills_its_window() {
    let profile = husky();
    let a = sample("nominal.mcap", &profile);
    // Goal progress is the last to start: its lag (3) and filter (10 signals) make its first
    // event tick 12; the health needs W = 10 ticks of every vital after that: tick 21.
    let first_event = a.vital(GOAL_PROGRESS).event.iter().position(Option::is_some).unwrap();
    assert_eq!(first_event, 12);
    let s = a.summary();
    assert_eq!(s.warm_up_ticks, first_event + profile.health.window - 1);
    assert!(a.health()[..s.warm_up_ticks].iter().all(Option::is_none));
    assert!(a.health()[s.warm_up_ticks].is_some());
    // Every tick of the first defined window has a P from every observed vital.
    for k in s.warm_up_ticks + 1 - profile.health.window..=s.warm_up_ticks {
        for i in 0..robot_vitals::vitals::registry().len() {
            if *a.observability(i) == robot_vitals::analysis::Observability::Observed {
                assert!(a.vital(i).p[k].is_some(), "vital {i} at tick {k}");
            }
        }
    }
    // The average is over defined ticks only, so the warm-up no longer biases it.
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
