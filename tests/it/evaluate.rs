//! `evaluate` against ground truth written by hand: detection, false alarms and delay from
//! events and fault windows; the Jonckheere–Terpstra test against an independent computation;
//! and the command end to end on a small simulated experiment with faults.

use crate::common;

use std::ffi::OsStr;

use robot_vitals::evaluate::{Detection, RunDetection, detect};
use robot_vitals::stats::jonckheere_decreasing;
use robot_vitals::vitals::REGISTRY;

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn an_event_in_a_window_or_its_grace_detects_it_and_any_other_is_a_false_alarm() {
    let windows = [(10.0, 20.0), (40.0, 45.0)];
    // 12 s: inside the first window (delay 2). 23 s: in the first window's grace (not a false
    // alarm, not a second detection). 30 s: outside both. 47 s: in the second's grace (delay 7).
    // 50.5 s: past 45 + 5.
    let r = detect(&[12.0, 23.0, 30.0, 47.0, 50.5], &windows, 100.0, 5.0);
    assert_eq!(r, RunDetection { delays_s: vec![Some(2.0), Some(7.0)], false_alarms: 2, duration_s: 100.0 });
    // The earliest event of a window gives its delay, whatever the order given.
    assert_eq!(detect(&[18.0, 11.5], &windows, 100.0, 5.0).delays_s, vec![Some(1.5), None]);
    // An event already going before the window starts does not catch it: it is a false alarm.
    let early = detect(&[8.0], &windows, 100.0, 5.0);
    assert_eq!((early.delays_s, early.false_alarms), (vec![None, None], 1));
    // With no grace the end of a window is the last moment.
    assert_eq!(detect(&[20.0, 20.5], &windows, 100.0, 0.0).false_alarms, 1);
    // A window that starts after the analysis ends (past T_comp) cannot be seen: left out.
    let cut = detect(&[12.0], &windows, 30.0, 5.0);
    assert_eq!((cut.delays_s, cut.false_alarms), (vec![Some(2.0)], 0));
    // A nominal run: every event is a false alarm.
    let nominal = detect(&[3.0, 60.0], &[], 100.0, 5.0);
    assert_eq!((nominal.delays_s.len(), nominal.false_alarms), (0, 2));
}

#[test]
fn detection_totals_pool_windows_false_alarms_hours_and_delays() {
    let windows = [(10.0, 20.0), (40.0, 45.0)];
    let runs = [
        detect(&[12.0, 30.0, 47.0], &windows, 100.0, 5.0), // delays 2 and 7, one false alarm
        detect(&[5.0], &[(50.0, 60.0)], 3500.0, 5.0),      // missed, one false alarm
    ];
    let d = Detection::total(&runs);
    assert_eq!((d.windows, d.detected, d.false_alarms), (3, 2, 2));
    assert!(close(d.rate.unwrap(), 2.0 / 3.0, 1e-12));
    // 100 s + 3500 s = one hour.
    assert!(close(d.hours, 1.0, 1e-12) && close(d.false_alarms_per_hour.unwrap(), 2.0, 1e-12));
    // Delays 2 and 7: median 4.5; the 90th percentile interpolates, 2 + 0.9·(7 − 2) = 6.5.
    assert!(close(d.delay_median_s.unwrap(), 4.5, 1e-12));
    assert!(close(d.delay_p90_s.unwrap(), 6.5, 1e-12));
    let none = Detection::total(&[]);
    assert_eq!((none.rate, none.false_alarms_per_hour, none.delay_median_s), (None, None, None));
}

#[test]
fn jonckheere_terpstra_matches_an_exact_enumeration_of_four_levels_with_ties() {
    // Average health at four levels, two runs each, falling with ties across levels (−0.6 and
    // −0.8 twice). Reference from an independent Python brute force: J counted pair by pair,
    // E and Var the mean and variance of J over all 8! = 40320 assignments of the values to
    // the groups, Φ from math.erf: J = 1, E = 12, Var = 14.904761904761905,
    // z = −2.8492474203936395, p = 0.0021911393093557718.
    let groups = vec![vec![-0.5, -0.6], vec![-0.6, -0.8], vec![-0.9, -0.8], vec![-1.2, -1.0]];
    let j = jonckheere_decreasing(&groups).expect("defined");
    assert_eq!((j.statistic, j.mean, j.n, j.groups), (1.0, 12.0, 8, 4));
    assert!(close(j.variance, 14.904_761_904_761_905, 1e-12), "{}", j.variance);
    assert!(close(j.z, -2.849_247_420_393_639_5, 1e-12), "{}", j.z);
    assert!(close(j.p_value, 0.002_191_139_309_355_772, 1e-12), "{}", j.p_value);
}

/// Runs the binary.
fn run(args: &[&OsStr]) -> (i32, String, String) {
    common::run(args)
}

#[test]
fn evaluate_on_a_simulated_stuck_experiment_prints_the_table_and_writes_the_json() {
    let dir = tempfile::tempdir().expect("tempdir");
    let exp = dir.path().join("exp");
    let (code, out, err) = run(&[
        "simulate".as_ref(),
        "--scenario".as_ref(),
        "stuck".as_ref(),
        "--trials".as_ref(),
        "2".as_ref(),
        "--experiment".as_ref(),
        exp.as_os_str(),
    ]);
    assert_eq!(code, 0, "{out}\n{err}");
    // Ground truth beside every trial: nothing at 0 s stuck, the hold from 10 s otherwise.
    let faults = |level: &str, trial: usize| {
        std::fs::read_to_string(exp.join(level).join(format!("trial_{trial}.faults.yaml"))).expect("faults")
    };
    assert!(faults("stuck_0s", 1).trim_end().ends_with("[]"), "{}", faults("stuck_0s", 1));
    assert!(faults("stuck_15s", 2).contains("[[10, 25]]"), "{}", faults("stuck_15s", 2));
    // One trial without its fault file, and a run cut short before its goal (no level).
    std::fs::remove_file(exp.join("stuck_5s").join("trial_2.faults.yaml")).expect("remove");
    let short = dir.path().join("exp").join("short");
    std::fs::create_dir_all(&short).expect("mkdir");
    let short_run = short.join("run.mcap");
    let (code, out, err) = run(&[
        "simulate".as_ref(),
        "--scenario".as_ref(),
        "stuck".as_ref(),
        "--duration".as_ref(),
        "20".as_ref(),
        short_run.as_os_str(),
    ]);
    assert_eq!(code, 0, "{out}\n{err}");

    let json = dir.path().join("report.json");
    let (code, out, err) = run(&["evaluate".as_ref(), exp.as_os_str(), "--out".as_ref(), json.as_os_str()]);
    println!("{out}");
    assert_eq!(code, 0, "{out}\n{err}");
    for needle in [
        "evaluated 9 recordings",
        "did not reach their goal (left out of ρ, kept in detection): 1",
        "short/run.mcap",
        "no fault file (counted for ρ and the trend only): 1",
        "stuck_5s/trial_2.mcap",
        "health (profile)",
        "without velocity",
        "noisy_or, health+suffering>0.5",
        "Jonckheere–Terpstra J =",
        "one-sided p",
    ] {
        assert!(out.contains(needle), "`{needle}` missing from\n{out}");
    }
    for v in REGISTRY {
        assert!(out.contains(&format!("{} P > 0.5", v.id())), "{}", v.id());
    }

    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).expect("json")).expect("valid JSON");
    assert_eq!(report["runs"], 9);
    assert_eq!(report["reached"], 8);
    assert_eq!(report["not_reached"].as_array().expect("list").len(), 1);
    assert_eq!(report["without_faults"].as_array().expect("list").len(), 1);
    // Windows: 5, 10 and 15 s held in two trials each, less the one without its file, and the
    // short run's hold from 10 s (its analysis runs to 20 s).
    let health = &report["health"]["detection"];
    assert_eq!(health["windows"], 6, "{health}");
    assert_eq!(report["vitals"].as_array().expect("vitals").len(), REGISTRY.len());
    let velocity = report["vitals"]
        .as_array()
        .expect("vitals")
        .iter()
        .find(|v| v["vital"] == "velocity")
        .expect("velocity");
    // Velocity alone catches every hold of the robot, within a few seconds of its start.
    assert_eq!(velocity["detection"]["detected"], 6, "{velocity}");
    let delay = velocity["detection"]["delay_median_s"].as_f64().expect("delay");
    assert!((0.0..=6.0).contains(&delay), "{delay}");
    let modes = report["modes"].as_array().expect("modes");
    assert_eq!(modes.len(), 6);
    assert!(modes.iter().all(|m| m["figures"]["detection"]["windows"] == 6));
    assert!(report["health"]["spearman"]["rho"].is_number(), "{}", report["health"]);
    // ρ with velocity left out, recomputed here from the runs with velocity disabled: average
    // ranks for ties, Pearson's r on the ranks.
    let mut husky = robot_vitals::profile::Profile::built_in("husky").expect("husky");
    husky.vitals.entry("velocity".into()).or_default().enabled = false;
    let mut points = Vec::new();
    for level in std::fs::read_dir(&exp).expect("levels") {
        let level = level.expect("entry").path();
        for f in std::fs::read_dir(&level).into_iter().flatten().flatten() {
            if f.path().extension().is_some_and(|e| e == "mcap") {
                let (_, a) =
                    robot_vitals::analysis::analyze_file(&f.path(), &husky, &mut |_| {}).expect("analyse");
                let s = a.summary();
                if let (Some(t), Some(h)) = (s.t_comp_s, s.average_health) {
                    points.push((h, t));
                }
            }
        }
    }
    assert_eq!(points.len(), 8);
    let ranks = |v: Vec<f64>| -> Vec<f64> {
        v.iter()
            .map(|x| {
                let below = v.iter().filter(|y| *y < x).count() as f64;
                let equal = v.iter().filter(|y| *y == x).count() as f64;
                below + (equal + 1.0) / 2.0
            })
            .collect()
    };
    let (rx, ry) = (ranks(points.iter().map(|p| p.0).collect()), ranks(points.iter().map(|p| p.1).collect()));
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (mx, my) = (mean(&rx), mean(&ry));
    let cov: f64 = rx.iter().zip(&ry).map(|(a, b)| (a - mx) * (b - my)).sum();
    let var = |v: &[f64], m: f64| v.iter().map(|a| (a - m) * (a - m)).sum::<f64>();
    let rho = cov / (var(&rx, mx) * var(&ry, my)).sqrt();
    let reported = velocity["spearman_without"]["rho"].as_f64().expect("rho without velocity");
    assert!(close(reported, rho, 1e-12), "reported {reported}, recomputed {rho}");
    let trend = &report["trend"];
    assert_eq!(trend["levels"].as_array().expect("levels").len(), 4, "{trend}");
    assert_eq!(trend["runs"], 8);
    for key in ["statistic", "mean", "variance", "z", "p_value"] {
        assert!(trend["jonckheere"][key].is_number(), "{key}: {trend}");
    }
}

#[test]
fn evaluate_refuses_a_negative_grace_and_a_missing_path() {
    let dir = tempfile::tempdir().expect("tempdir");
    let missing = dir.path().join("nothing_here");
    let (code, _, err) = run(&["evaluate".as_ref(), missing.as_os_str()]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("nothing_here"), "{err}");
    let (code, _, err) = run(&["evaluate".as_ref(), dir.path().as_os_str(), "--grace=-1".as_ref()]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("--grace"), "{err}");
}

#[test]
fn a_profile_compared_on_the_same_runs_scores_as_if_evaluated_alone() {
    // A small laser-noise experiment (2 trials a level), the husky profile (the range image)
    // against one with the Cartesian estimator and the authors' b: the compared figures, made by
    // updating the runs' analyses, must be those of an evaluation under that profile from a
    // fresh read, and the vitals it does not change must score as under husky.
    let dir = tempfile::tempdir().expect("tempdir");
    let exp = dir.path().join("exp");
    let (code, out, err) = run(&[
        "simulate".as_ref(),
        "--scenario".as_ref(),
        "laser-noise".as_ref(),
        "--trials".as_ref(),
        "2".as_ref(),
        "--experiment".as_ref(),
        exp.as_os_str(),
    ]);
    assert_eq!(code, 0, "{out}\n{err}");
    let husky = include_str!("../../profiles/husky.yaml");
    let cartesian =
        husky.replace("range_image: true ", "range_image: false").replace("    b: 6.914 ", "    b: 1.0 ");
    assert_eq!(cartesian.matches("false").count(), husky.matches("false").count() + 1);
    assert!(cartesian.contains("    b: 1.0 "), "{cartesian}");
    let cartesian_path = dir.path().join("cartesian.yaml");
    std::fs::write(&cartesian_path, cartesian).expect("write profile");

    let both = dir.path().join("both.json");
    let (code, out, err) = run(&[
        "evaluate".as_ref(),
        exp.as_os_str(),
        "--compare".as_ref(),
        cartesian_path.as_os_str(),
        "--out".as_ref(),
        both.as_os_str(),
    ]);
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(out.contains("profiles compared on the same runs"), "{out}");
    assert!(out.contains("[2] laser_noise P > 0.5"), "{out}");
    let alone = dir.path().join("alone.json");
    let (code, out, err) = run(&[
        "evaluate".as_ref(),
        exp.as_os_str(),
        "--profile".as_ref(),
        cartesian_path.as_os_str(),
        "--out".as_ref(),
        alone.as_os_str(),
    ]);
    assert_eq!(code, 0, "{out}\n{err}");
    let read = |p: &std::path::Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(p).expect("json")).expect("valid JSON")
    };
    let (both, alone) = (read(&both), read(&alone));
    let compared = &both["compared"][0];
    assert_eq!(compared["profile"].as_str().expect("name"), cartesian_path.display().to_string());
    assert_eq!(compared["health"], alone["health"]);
    assert_eq!(compared["vitals"], alone["vitals"]);
    let vitals = |r: &serde_json::Value| r.as_array().expect("vitals").clone();
    for (h, c) in vitals(&both["vitals"]).iter().zip(vitals(&compared["vitals"])) {
        if h["vital"] != "laser_noise" {
            assert_eq!(h["detection"], c["detection"], "{}", h["vital"]);
        }
    }
    // Under husky, the range image's σ² under the two strongest noise levels (σ = 0.15·r and
    // 0.225·r) is tens of grey levels², far above b: those four windows at least are caught.
    let laser =
        |v: &[serde_json::Value]| v.iter().find(|x| x["vital"] == "laser_noise").expect("laser").clone();
    let caught = laser(&vitals(&both["vitals"]))["detection"]["detected"].as_u64().expect("count");
    assert!(caught >= 4, "{}", both["vitals"]);

    // A profile that samples otherwise would need the runs read again: refused.
    let other = husky.replace("rate_hz: 1.0 ", "rate_hz: 2.0 ");
    assert_ne!(other, husky);
    let other_path = dir.path().join("other.yaml");
    std::fs::write(&other_path, other).expect("write profile");
    let (code, _, err) =
        run(&["evaluate".as_ref(), exp.as_os_str(), "--compare".as_ref(), other_path.as_os_str()]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("--compare") && err.contains("sampling"), "{err}");
}
