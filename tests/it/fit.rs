//! `fit` on a simulated robot that is not a Husky: slower (0.3 m/s instead of 0.5), lighter
//! (it bounces on the flat floor that a Husky rides over) and with a noisier laser at all
//! times. On its own clean runs the husky profile raises adverse events (the laser's noise
//! level sits at the husky's 0.5 point, the bouncing near the jerk's); a profile fitted on those
//! runs must raise far fewer there, still catch a stall, wheel slip and a failing laser, save
//! to a YAML file that says where it came from, and the command line must report the change.

use crate::common::husky;
use std::path::{Path, PathBuf};
use std::process::Command;

use robot_vitals::analysis::{Analysis, analyze_file};
use robot_vitals::fit::{self, Degraded, FitOptions, FitResult, Outcome};
use robot_vitals::profile::Profile;
use robot_vitals::sim::{self, Scenario, SimConfig, Window};
use robot_vitals::vitals::{self, REGISTRY};

/// The other robot: its cruising speed (m/s), its laser's own range noise (m) and the
/// z-acceleration jolts its light body takes on the flat floor (m/s²).
const SPEED_M_PER_S: f64 = 0.3;
const RANGE_NOISE_M: f64 = 0.12;
const FLOOR_JOLT_M_PER_S2: f64 = 1.5;
/// Seeds of the nominal runs the profile is fitted on, and of nominal runs it has never seen.
const FIT_SEEDS: [u64; 4] = [1, 2, 3, 4];
const HELD_OUT_SEEDS: [u64; 2] = [11, 12];
/// The health sums a 10-tick window, so an alarm can trail its fault by up to 10 s.
const HEALTH_LAG_S: f64 = 10.0;

fn robot(scenario: &str, seed: u64) -> SimConfig {
    SimConfig {
        seed,
        speed_m_per_s: SPEED_M_PER_S,
        range_noise_m: RANGE_NOISE_M,
        floor_jolt_m_per_s2: FLOOR_JOLT_M_PER_S2,
        ..SimConfig::for_scenario(scenario.parse::<Scenario>().expect("scenario"))
    }
}

/// A faulted run: its recording, the fault's window (seconds since the goal) and its name.
struct Faulted {
    path: PathBuf,
    window: Window,
    name: &'static str,
}

/// The faults, each in a window well inside a ~78 s run.
fn faults() -> Vec<(&'static str, SimConfig, Window)> {
    let window = Window::new(20.0, 40.0);
    vec![
        ("stuck", SimConfig { stuck_window: window, ..robot("stuck", 21) }, window),
        ("high-friction", SimConfig { slip_window: window, slip: 0.5, ..robot("high-friction", 22) }, window),
        // A failing laser: half a metre of range noise on top of its own. This laser's clean
        // scans already light nearly every beam as an isolated pixel, near the most noise the
        // paper's 600 px image can show, so under the fitted profile the fault shows mainly as
        // the slow-down its phantom close returns cause (the goal-progress vital).
        (
            "laser-noise",
            SimConfig { noise_window: window, noise_scale_m: 0.5, ..robot("laser-noise", 23) },
            window,
        ),
    ]
}

/// A run's fault windows as `simulate` wrote them beside it, `None` where there is no file.
type FaultWindows = Option<Vec<(f64, f64)>>;

struct Runs {
    dir: tempfile::TempDir,
    nominal: Vec<PathBuf>,
    held_out: Vec<PathBuf>,
    faulted: Vec<Faulted>,
}

fn simulate_runs() -> Runs {
    let dir = tempfile::tempdir().expect("tempdir");
    let write = |name: String, config: &SimConfig| {
        let path = dir.path().join(name);
        sim::simulate(config, &path).expect("simulate");
        path
    };
    std::fs::create_dir_all(dir.path().join("nominal")).expect("mkdir");
    let nominal =
        FIT_SEEDS.iter().map(|s| write(format!("nominal/run_{s}.mcap"), &robot("nominal", *s))).collect();
    let held_out =
        HELD_OUT_SEEDS.iter().map(|s| write(format!("held_out_{s}.mcap"), &robot("nominal", *s))).collect();
    let faulted = faults()
        .into_iter()
        .map(|(name, config, window)| Faulted { path: write(format!("{name}.mcap"), &config), window, name })
        .collect();
    Runs { dir, nominal, held_out, faulted }
}

fn analyse(path: &Path, profile: &Profile) -> Analysis {
    analyze_file(path, profile, &mut |_| {}).expect("analyse").1
}

fn adverse_events(analyses: &[Analysis], profile: &Profile) -> usize {
    analyses
        .iter()
        .map(|a| {
            let mut a = a.clone();
            a.update(profile);
            a.adverse_events().len()
        })
        .sum()
}

/// The adverse events of `analysis` under `profile` that overlap its fault window or follow it
/// within the health's lag.
fn caught(analysis: &Analysis, profile: &Profile, window: Window) -> Vec<(f64, f64, Option<String>)> {
    let mut a = analysis.clone();
    a.update(profile);
    a.adverse_events()
        .iter()
        .filter(|e| e.start_s < window.end_s + HEALTH_LAG_S && e.end_s >= window.start_s)
        .map(|e| (e.start_s, e.end_s, e.dominant_vital.clone()))
        .collect()
}

fn print_fit(result: &FitResult) {
    for c in &result.changes {
        println!("vitals.{}.{}: {} -> {}", c.vital, c.key, c.old, c.new);
    }
    print!("{}", result.report_text(&[]));
}

#[test]
fn a_profile_fitted_on_another_robots_nominal_runs_drops_its_false_alarms_and_keeps_its_faults() {
    let runs = simulate_runs();
    let base = husky();
    let nominal: Vec<Analysis> = runs.nominal.iter().map(|p| analyse(p, &base)).collect();
    let refs: Vec<&Analysis> = nominal.iter().collect();
    let result = fit::fit_nominal(&refs, &base, &FitOptions::default());
    print_fit(&result);
    let fitted = &result.profile;

    // The husky profile really is wrong for this robot: its clean runs raise adverse events.
    assert!(nominal.iter().all(|a| a.end().reached), "every nominal run reaches its goal");
    let before = adverse_events(&nominal, &base);
    let after = adverse_events(&nominal, fitted);
    println!("adverse events on the {} nominal runs: husky {before}, fitted {after}", nominal.len());
    assert!(before >= nominal.len(), "the husky profile raises only {before} adverse events");
    assert!(after < before, "fitted {after}, husky {before}");
    assert!(4 * after <= before, "fitted {after} is not far below husky {before}");
    // What the fit reports is what the analyses give.
    assert_eq!(result.nominal_health.0.adverse_events, before);
    assert_eq!(result.nominal_health.1.adverse_events, after);

    // Nominal runs the fit never saw: the same robot, other seeds.
    let held_out: Vec<Analysis> = runs.held_out.iter().map(|p| analyse(p, &base)).collect();
    let (held_before, held_after) = (adverse_events(&held_out, &base), adverse_events(&held_out, fitted));
    println!(
        "adverse events on {} held-out nominal runs: husky {held_before}, fitted {held_after}",
        held_out.len()
    );
    assert!(held_after < held_before, "held out: fitted {held_after}, husky {held_before}");

    // Every fault still raises an adverse event during it (or as the health catches up).
    for f in &runs.faulted {
        let a = analyse(&f.path, &base);
        let with_husky = caught(&a, &base, f.window);
        let with_fitted = caught(&a, fitted, f.window);
        println!("{}: husky {with_husky:?}\n  fitted {with_fitted:?}", f.name);
        assert!(
            !with_fitted.is_empty(),
            "{}: no adverse event near {} with the fitted profile",
            f.name,
            f.window
        );
    }

    // Where the nominal rule put the curves: the laser's 0.5 point moved above every noise level
    // of this robot's clean scans, and the jerk's curve widened for its bouncing.
    let vital = |id: &str| result.vitals.iter().find(|v| v.id == id).expect("vital fitted");
    for id in ["laser_noise", "jerk", "goal_progress"] {
        let v = vital(id);
        assert_eq!(v.outcome, Outcome::Nominal, "{id}");
        let (half, hi) = (v.half_point.expect("half point"), v.nominal_max.expect("max"));
        assert!(half > hi, "{id}: P = 0.5 at {half}, below the largest nominal event {hi}");
        let p_q = v.after.p_at_quantile.expect("P at the quantile");
        assert!(p_q <= 0.05 + 1e-9, "{id}: P at the nominal 95th percentile {p_q}");
        assert_eq!(v.after.false_alarm_rate, Some(0.0), "{id}");
        assert!(v.before.false_alarm_rate > v.after.false_alarm_rate || id == "goal_progress", "{id}");
    }
    let laser = vitals::by_id("laser_noise").expect("laser vital");
    assert!(fitted.param_value(laser, "b") > base.param_value(laser, "b"));
    let jerk = vitals::by_id("jerk").expect("jerk vital");
    assert!(fitted.param_value(jerk, "sigma2").abs() > base.param_value(jerk, "sigma2").abs());
    // This robot never stalls or slips on its clean runs: those curves keep the paper's values.
    for (id, key) in [("velocity", "b"), ("localisation", "gain_per_s")] {
        let v = vitals::by_id(id).expect("vital");
        assert_eq!(fitted.param_value(v, key), base.param_value(v, key), "{id}.{key}");
    }
    drop(runs.dir);
}

#[test]
fn degraded_windows_keep_or_sharpen_the_separation_and_the_faults_stay_caught() {
    let runs = simulate_runs();
    let base = husky();
    let nominal: Vec<Analysis> = runs.nominal.iter().map(|p| analyse(p, &base)).collect();
    let faulted: Vec<(Analysis, Vec<(f64, f64)>)> = runs
        .faulted
        .iter()
        .map(|f| (analyse(&f.path, &base), vec![(f.window.start_s, f.window.end_s)]))
        .collect();
    let refs: Vec<&Analysis> = nominal.iter().collect();
    let degraded: Vec<Degraded<'_>> =
        faulted.iter().map(|(a, w)| Degraded { analysis: a, windows: Some(w.as_slice()) }).collect();
    // The P curves alone: the separation step is what this test is about, and fitted thresholds
    // (robot.nominal_speed from this robot's own approach) already let the nominal rule separate
    // these faults as well as a search can.
    let options = FitOptions { thresholds: false, ..FitOptions::default() };
    let with_faults = fit::fit(&refs, &degraded, &base, &options);
    print_fit(&with_faults);
    // The nominal rule alone, scored on the same degraded ticks: a gain in balanced accuracy of
    // more than 1 is impossible, so nothing moves by separation.
    let rule_only = fit::fit(&refs, &degraded, &base, &FitOptions { min_gain: 2.0, ..options.clone() });
    assert!(rule_only.vitals.iter().all(|v| v.outcome != Outcome::Separation));
    let mut separated = 0;
    for (v, r) in with_faults.vitals.iter().zip(&rule_only.vitals) {
        let (Some(with), Some(rule)) = (v.after.balanced_accuracy, r.after.balanced_accuracy) else {
            continue;
        };
        println!("{:<14} balanced accuracy: nominal rule {rule:.3}, fitted {with:.3}", v.id);
        if v.outcome == Outcome::Separation {
            separated += 1;
            assert!(with >= rule + options.min_gain - 1e-12, "{}: {rule} → {with}", v.id);
            // Separation places the 0.5 point above every nominal event.
            assert_eq!(v.after.false_alarm_rate, Some(0.0), "{}", v.id);
        } else {
            assert_eq!(with, rule, "{}", v.id);
        }
        // The nominal condition holds whichever way a vital was fitted.
        let p_q = v.after.p_at_quantile.expect("P at the quantile");
        assert!(p_q <= options.target_p + 1e-9, "{}: P at the nominal quantile {p_q}", v.id);
    }
    // Whether any vital moves depends on whether its faults' events lie between the nominal
    // maximum and the nominal rule's 0.5 point (src/fit/tests.rs has a case where they do); here
    // the laser's fault is far above both and the others' within the nominal range.
    println!("{separated} vitals moved by separation");
    let (base_health, fitted_health) = with_faults.degraded_health;
    assert_eq!(fitted_health.runs, 3);
    assert_eq!(fitted_health.runs_caught, 3, "husky caught {} of 3", base_health.runs_caught);
    assert!(with_faults.nominal_health.1.adverse_events < with_faults.nominal_health.0.adverse_events);
    // Moving vitals by separation must not bring back false alarms beyond the nominal fit's.
    assert!(
        with_faults.nominal_health.1.adverse_events <= rule_only.nominal_health.1.adverse_events + 1,
        "{:?} vs {:?}",
        with_faults.nominal_health,
        rule_only.nominal_health
    );
    drop(runs.dir);
}

#[test]
fn the_saved_profile_loads_back_and_its_header_names_the_data_the_time_and_the_changes() {
    let runs = simulate_runs();
    let base = husky();
    let nominal: Vec<Analysis> = runs.nominal.iter().map(|p| analyse(p, &base)).collect();
    let refs: Vec<&Analysis> = nominal.iter().collect();
    let options = FitOptions::default();
    let result = fit::fit_nominal(&refs, &base, &options);
    assert!(!result.changes.is_empty());
    let sources = fit::FitSources {
        base: "built-in husky".into(),
        nominal: runs.nominal.clone(),
        degraded: Vec::new(),
    };
    let out = runs.dir.path().join("light_robot.yaml");
    let mut profile = result.profile.clone();
    profile.robot.name = "light robot".into();
    profile.save(&out, &result.header(&sources, &options)).expect("save");

    let text = std::fs::read_to_string(&out).expect("read back");
    let header: Vec<&str> = text.lines().take_while(|l| l.starts_with('#')).collect();
    let header = header.join("\n");
    println!("{header}");
    assert!(header.contains("`fit`") && header.contains("built-in husky"), "{header}");
    // When: an ISO 8601 UTC time of this year or later.
    let year = header.split(" at ").nth(1).and_then(|s| s.get(..4)).and_then(|y| y.parse::<u32>().ok());
    assert!(year.is_some_and(|y| y >= 2025), "{header}");
    assert!(header.contains("Nominal runs (4)"), "{header}");
    for path in &runs.nominal {
        assert!(header.contains(&path.display().to_string()), "{} not named in\n{header}", path.display());
    }
    for c in &result.changes {
        let line = format!("vitals.{}.{}: {} -> {}", c.vital, c.key, c.old, c.new);
        assert!(header.contains(&line), "{line} not in\n{header}");
    }
    assert!(header.contains("Adverse events on the nominal runs"), "{header}");

    // It loads with both loaders and holds exactly the fitted constants.
    let loaded = Profile::from_file(&out).expect("the saved profile loads");
    let (by_spec, path) = Profile::load(&out.display().to_string()).expect("load by path");
    assert_eq!(path.as_deref(), Some(out.as_path()));
    assert_eq!(loaded.robot.name, "light robot");
    for c in &result.changes {
        let v = vitals::by_id(&c.vital).expect("vital");
        assert_eq!(loaded.param_value(v, &c.key), c.new, "{}.{}", c.vital, c.key);
        assert_eq!(by_spec.param_value(v, &c.key), c.new, "{}.{}", c.vital, c.key);
    }
    for v in REGISTRY {
        for spec in v.params() {
            assert_eq!(
                loaded.param_value(*v, spec.key),
                result.profile.param_value(*v, spec.key),
                "{}.{}",
                v.id(),
                spec.key
            );
        }
    }
    // The loaded profile gives the same analysis as the one in memory.
    let a = analyse(&runs.nominal[0], &loaded);
    let mut b = nominal[0].clone();
    b.update(&result.profile);
    assert_eq!(a.adverse_events(), b.adverse_events());
    assert_eq!(a.health(), b.health());
}

#[test]
fn fit_on_the_command_line_writes_the_profile_and_reports_before_and_after() {
    let runs = simulate_runs();
    let out = runs.dir.path().join("fitted.yaml");
    // One faulted run as degraded, limited to its window by a sidecar file.
    let stuck = runs.faulted.iter().find(|f| f.name == "stuck").expect("stuck run");
    let sidecar = stuck.path.with_extension("faults.yaml");
    std::fs::write(&sidecar, format!("[[{}, {}]]\n", stuck.window.start_s, stuck.window.end_s))
        .expect("write windows");
    let output = Command::new(env!("CARGO_BIN_EXE_robot-vitals"))
        .arg("fit")
        .arg(runs.dir.path().join("nominal"))
        .arg("--degraded")
        .arg(&stuck.path)
        .args(["--base", "husky", "--report", "--name", "light robot", "--out"])
        .arg(&out)
        .output()
        .expect("run robot-vitals");
    let stdout = String::from_utf8_lossy(&output.stdout);
    let stderr = String::from_utf8_lossy(&output.stderr);
    println!("{stdout}");
    assert!(output.status.success(), "{stdout}\n{stderr}");
    // The moved constants, then the report: a row per vital with before → after.
    assert!(stdout.contains("vitals.laser_noise.b: 6.914 →"), "{stdout}");
    for id in REGISTRY.iter().map(|v| v.id()) {
        let row = stdout.lines().find(|l| l.starts_with(id)).unwrap_or_else(|| panic!("no row for {id}"));
        assert!(row.matches('→').count() >= 4, "{row}");
    }
    assert!(stdout.contains("false alarms") && stdout.contains("bal. accuracy"), "{stdout}");
    assert!(stdout.contains("adverse events on 4 nominal runs"), "{stdout}");
    assert!(
        stdout.contains("degraded runs with an adverse event during or just after their fault: 1 of 1"),
        "{stdout}"
    );
    assert!(stdout.contains(&format!("wrote {}", out.display())), "{stdout}");
    let profile = Profile::from_file(&out).expect("the written profile loads");
    assert_eq!(profile.robot.name, "light robot");
    let text = std::fs::read_to_string(&out).expect("read");
    assert!(text.contains("# Degraded runs (1, 1 with fault windows)"), "{text}");

    // Bad options are refused with the option named, before anything is read.
    let bad = Command::new(env!("CARGO_BIN_EXE_robot-vitals"))
        .arg("fit")
        .arg(&runs.nominal[0])
        .args(["--base", "husky", "--target-p", "0.7", "--out"])
        .arg(runs.dir.path().join("never.yaml"))
        .output()
        .expect("run");
    assert_eq!(bad.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&bad.stderr).contains("target P"),
        "{}",
        String::from_utf8_lossy(&bad.stderr)
    );
    assert!(!runs.dir.path().join("never.yaml").exists());
}

#[test]
fn the_other_robot_is_three_simulate_flags_away_and_bad_values_are_refused() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (by_flags, by_config) = (dir.path().join("flags.mcap"), dir.path().join("config.mcap"));
    let speed = SPEED_M_PER_S.to_string();
    let noise = RANGE_NOISE_M.to_string();
    let jolt = FLOOR_JOLT_M_PER_S2.to_string();
    let output = Command::new(env!("CARGO_BIN_EXE_robot-vitals"))
        .args(["simulate", "--seed", "1", "--speed", &speed, "--range-noise", &noise, "--floor-jolt", &jolt])
        .arg(&by_flags)
        .output()
        .expect("run robot-vitals");
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    let report = sim::simulate(&robot("nominal", 1), &by_config).expect("simulate");
    assert!(std::fs::read(&by_flags).expect("read") == std::fs::read(&by_config).expect("read"));
    // Slower: 19.5 m at 0.3 m/s, less where the noisy laser's phantom returns slow the planner.
    let reached = report.goal_reached_s.expect("reached");
    assert!(reached > 19.0 / SPEED_M_PER_S, "{reached}");

    for (flag, value, named) in [
        ("--speed", "0", "speed"),
        ("--range-noise", "-0.1", "range noise"),
        ("--floor-jolt", "inf", "floor jolt"),
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_robot-vitals"))
            .args(["simulate", &format!("{flag}={value}")])
            .arg(dir.path().join("bad.mcap"))
            .output()
            .expect("run");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{flag} {value}: {stderr}");
        assert!(stderr.contains(named), "{flag} {value}: {stderr}");
        assert!(!dir.path().join("bad.mcap").exists());
    }
}

#[test]
fn the_rho_search_recovers_the_health_to_t_comp_correlation_a_mistuned_profile_lost() {
    // Terrain experiment: rough patches slow the robot (T_comp grows) and jolt it.
    let dir = tempfile::tempdir().expect("tempdir");
    sim::experiment(&SimConfig::default(), dir.path(), 3).expect("experiment");
    let files = robot_vitals::batch::collect_recordings(&[dir.path().to_owned()]).expect("recordings");
    // A profile whose velocity and laser curves sit at P ≈ 1 whatever happens: the mean P is
    // then above 1/e, where Σ P·log P rises with P (docs/vitals.md), so more suffering reads as
    // better health and ρ turns positive.
    let mut base = Profile::built_in("husky").expect("husky");
    let (velocity, laser) = (vitals::by_id("velocity").expect("v"), vitals::by_id("laser_noise").expect("l"));
    base.set_param(velocity, "b", -5.0);
    base.set_param(laser, "b", -5.0);
    let runs: Vec<_> = files
        .iter()
        .map(|f| robot_vitals::analysis::analyze_file(f, &base, &mut |_| {}).expect("analyse").1)
        .collect();
    let refs: Vec<&robot_vitals::analysis::Analysis> = runs.iter().collect();
    let fitted = robot_vitals::fit::fit_rho(&refs, &base, 3);
    let (before, after) = (fitted.before.expect("ρ before"), fitted.after.expect("ρ after"));
    println!("ρ {before:.3} → {after:.3}; {:?}; unreached {:?}", fitted.changes, fitted.unreached);
    assert!(before > 0.0, "the mistuned profile should invert ρ: {before:.3}");
    assert!(after < before - 0.1, "ρ {before:.3} → {after:.3}");
    assert!(after < -0.7, "ρ after the search: {after:.3}");
    assert!(!fitted.changes.is_empty());
    // The fitted profile really gives that ρ: analyse the runs afresh under it.
    let (mut h, mut t) = (Vec::new(), Vec::new());
    for f in &files {
        let (_, a) = robot_vitals::analysis::analyze_file(f, &fitted.profile, &mut |_| {}).expect("analyse");
        let s = a.summary();
        if let (Some(tc), Some(avg)) = (s.t_comp_s, s.average_health) {
            h.push(avg);
            t.push(tc);
        }
    }
    let rho = robot_vitals::stats::spearman(&h, &t).expect("ρ").rho;
    assert!((rho - after).abs() < 1e-9, "{rho} vs {after}");
}

/// The header's "key: old -> new" lines of a written profile, by key.
fn header_moves(text: &str) -> Vec<(String, f64, f64)> {
    text.lines()
        .take_while(|l| l.starts_with('#'))
        .filter_map(|l| {
            let l = l.trim_start_matches('#').trim();
            let (key, rest) = l.split_once(": ")?;
            let (old, rest) = rest.split_once(" -> ")?;
            let new = rest.split_whitespace().next()?;
            Some((key.to_owned(), old.parse().ok()?, new.parse().ok()?))
        })
        .collect()
}

/// The value of a header key (`robot.max_speed`, `vitals.velocity.b`) in `profile`.
fn value_of(profile: &Profile, key: &str) -> f64 {
    if let Some(spec) = robot_vitals::profile::setting(key) {
        return (spec.get)(profile);
    }
    let mut parts = key.splitn(3, '.');
    let (_, id, k) = (parts.next(), parts.next().expect("vital"), parts.next().expect("key"));
    profile.param_value(vitals::by_id(id).expect("vital"), k)
}

/// Every threshold and constant `fit` may move, as header keys.
fn fittable_keys() -> Vec<String> {
    let mut keys = vec!["robot.max_speed".to_owned(), "robot.nominal_speed".to_owned()];
    for v in REGISTRY {
        keys.extend(v.params().iter().map(|s| format!("vitals.{}.{}", v.id(), s.key)));
    }
    keys
}

/// The written file's header moves exactly the keys that differ from `base`, to the values
/// the file holds.
fn assert_header_agrees(out: &Path, base: &Profile) {
    let text = std::fs::read_to_string(out).expect("read");
    let written = Profile::from_file(out).expect("the written profile loads");
    let moves = header_moves(&text);
    assert!(!moves.is_empty(), "{text}");
    for (key, old, new) in &moves {
        assert_eq!(value_of(&written, key), *new, "{key} in the file vs the header\n{text}");
        assert_eq!(value_of(base, key), *old, "{key} in the base vs the header\n{text}");
    }
    for key in fittable_keys() {
        if value_of(&written, &key) != value_of(base, &key) {
            assert!(
                moves.iter().any(|(k, _, _)| *k == key),
                "{key} moved but the header does not say so\n{text}"
            );
        }
    }
}

/// A robot that cruises at the husky's top speed (1.0 m/s).
fn fast(scenario: &str, seed: u64) -> SimConfig {
    SimConfig {
        seed,
        speed_m_per_s: 1.0,
        ..SimConfig::for_scenario(scenario.parse::<Scenario>().expect("scenario"))
    }
}

#[test]
fn a_robot_cruising_at_the_husky_top_speed_gets_a_higher_max_speed_and_still_shows_a_stall() {
    let dir = tempfile::tempdir().expect("tempdir");
    let base = husky();
    let nominal: Vec<Analysis> = (1..=6)
        .map(|s| {
            let path = dir.path().join(format!("fast_{s}.mcap"));
            sim::simulate(&fast("nominal", s), &path).expect("simulate");
            analyse(&path, &base)
        })
        .collect();
    let refs: Vec<&Analysis> = nominal.iter().collect();
    let velocity = vitals::by_id("velocity").expect("velocity");
    // Curves alone (the old fit): the runaway limit is the cruise, so the velocity events of
    // normal driving run long and the fit pushes the stall's half point far out.
    let curves_only = fit::fit_nominal(&refs, &base, &FitOptions { thresholds: false, ..Default::default() });
    let old_b = curves_only.profile.param_value(velocity, "b");
    let result = fit::fit_nominal(&refs, &base, &FitOptions::default());
    print_fit(&result);
    let fitted = &result.profile;
    let b = fitted.param_value(velocity, "b");
    println!(
        "max_speed {} -> {}; velocity b: curves only {old_b}, with thresholds {b}",
        base.robot.max_speed, fitted.robot.max_speed
    );
    assert!(fitted.robot.max_speed > 1.0, "max_speed {}", fitted.robot.max_speed);
    assert!(old_b > 5.0, "curves only: b {old_b} (the problem this fixes)");
    assert!((1.25..=5.0).contains(&b), "velocity b {b}: not within 2× of the paper's 2.5 s");
    let moved = result.thresholds.iter().find(|t| t.key == "robot.max_speed").expect("max_speed moved");
    assert_eq!(moved.new, fitted.robot.max_speed);
    assert_eq!(moved.distribution, "nominal speed");
    assert_eq!(moved.quantile, 0.99);
    // Independently: 1.25 × the 99th percentile of every nominal speed signal, to 4 digits.
    let index = REGISTRY.iter().position(|v| v.id() == "velocity").expect("index");
    let speeds: Vec<f64> =
        nominal.iter().flat_map(|a| a.vital(index).signal.iter().flatten().copied()).collect();
    let q99 = robot_vitals::stats::quantile(&speeds, 0.99).expect("q");
    assert!(
        (fitted.robot.max_speed - 1.25 * q99).abs() <= 1e-3 * q99,
        "{} vs 1.25 × {q99}",
        fitted.robot.max_speed
    );
    // The stall speed sits between the standstill noise floor and normal driving.
    let stall = fitted.param_value(velocity, "stall_speed_m_per_s");
    assert!(stall >= base.param_value(velocity, "stall_speed_m_per_s") && stall < 0.5, "stall {stall}");

    // A 10-second stall at that speed is still caught.
    let window = Window::new(8.0, 18.0);
    let path = dir.path().join("stuck.mcap");
    sim::simulate(&SimConfig { stuck_window: window, ..fast("stuck", 7) }, &path).expect("simulate");
    let mut stuck = analyse(&path, &base);
    stuck.update(fitted);
    let events = caught(&stuck, fitted, window);
    let dt = stuck.ticks().dt_s;
    let p_high = stuck.vital(index).p.iter().enumerate().any(|(k, p)| {
        let t = k as f64 * dt;
        t >= window.start_s && t < window.end_s && p.is_some_and(|p| p > 0.5)
    });
    println!("stall: adverse events {events:?}, velocity P > 0.5 in the window: {p_high}");
    assert!(!events.is_empty() || p_high, "the fitted profile misses a 10 s stall");

    // The header says which threshold moved, from what distribution and quantile.
    let sources = fit::FitSources { base: "built-in husky".into(), ..Default::default() };
    let out = dir.path().join("fast.yaml");
    fitted.save(&out, &result.header(&sources, &FitOptions::default())).expect("save");
    let text = std::fs::read_to_string(&out).expect("read");
    let line = text.lines().find(|l| l.contains("robot.max_speed: 1 ->")).expect("max_speed line");
    assert!(line.contains("99th percentile") && line.contains("nominal speed"), "{line}");
    assert_header_agrees(&out, &base);
}

#[test]
fn the_rho_search_overfits_a_small_training_set_and_the_cross_validated_rho_says_so() {
    // Two trials per level of the terrain experiment: eight runs, few enough that the search
    // fits their noise.
    let dir = tempfile::tempdir().expect("tempdir");
    sim::experiment(&SimConfig::default(), dir.path(), 2).expect("experiment");
    let base = husky();
    let nominal_dir = dir.path().join("terrain_0.00");
    let level_dirs: Vec<PathBuf> =
        ["terrain_0.15", "terrain_0.30", "terrain_0.45"].iter().map(|l| dir.path().join(l)).collect();
    let files = |d: &Path| robot_vitals::batch::collect_recordings(&[d.to_owned()]).expect("recordings");
    let nominal: Vec<Analysis> = files(&nominal_dir).iter().map(|p| analyse(p, &base)).collect();
    // With the fault windows `simulate` wrote beside them, as the command line reads them.
    let degraded_runs: Vec<(Analysis, FaultWindows)> = level_dirs
        .iter()
        .flat_map(|d| files(d))
        .map(|p| (analyse(&p, &base), robot_vitals::faults::read_fault_windows(&p).expect("fault windows")))
        .collect();
    let refs: Vec<&Analysis> = nominal.iter().collect();
    let degraded: Vec<Degraded<'_>> =
        degraded_runs.iter().map(|(a, w)| Degraded { analysis: a, windows: w.as_deref() }).collect();
    let options = FitOptions { maximise_rho: true, ..Default::default() };
    let result = fit::fit(&refs, &degraded, &base, &options);
    print_fit(&result);
    let rho = result.rho.as_ref().expect("ρ search");
    let cv = rho.cross_validated.as_ref().expect("cross-validated");
    let (in_sample, held_out) = (rho.after.expect("in-sample ρ"), cv.rho.expect("held-out ρ"));
    println!("ρ: start {:?}, in-sample {in_sample:.3}, cross-validated {held_out:.3}", rho.before);
    assert_eq!(cv.folds, 8);
    // Each fold's search fits its seven runs' noise, and the held-out runs pay for it.
    assert!(held_out > in_sample, "cross-validated {held_out} vs in-sample {in_sample}");
    // The search kept the nominal bound: P at the 95th percentile of the nominal events.
    for v in &result.vitals {
        if let Some(p) = v.after.p_at_quantile {
            assert!(p <= options.target_p + 1e-9 || v.before.p_at_quantile >= Some(p), "{}: {p}", v.id);
        }
    }
    // Where the held-out ρ is no better than the start's, the start is what is written.
    if !cv.better_than_start {
        assert!(result.changes.iter().all(|c| c.by != fit::Step::RhoSearch), "{:?}", result.changes);
    }

    // The same on the command line: the header gives both ρ and agrees with the constants.
    let out = dir.path().join("rho.yaml");
    let output = Command::new(env!("CARGO_BIN_EXE_robot-vitals"))
        .arg("fit")
        .arg(&nominal_dir)
        .arg("--degraded")
        .args(&level_dirs)
        .args(["--base", "husky", "--maximise-rho", "--report", "--out"])
        .arg(&out)
        .output()
        .expect("run robot-vitals");
    let stdout = String::from_utf8_lossy(&output.stdout);
    println!("{stdout}");
    assert!(output.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&output.stderr));
    let text = std::fs::read_to_string(&out).expect("read");
    let line = text.lines().find(|l| l.contains("ρ(average health, T_comp) search")).expect("ρ line");
    assert!(line.contains(&format!("in-sample {in_sample:.3}")), "{line}");
    assert!(line.contains(&format!("cross-validated (8 folds over runs) {held_out:.3}")), "{line}");
    assert!(stdout.contains(line.trim_start_matches("# ")), "{stdout}");
    assert_header_agrees(&out, &base);
}

#[test]
fn runs_that_did_not_reach_their_goal_rank_as_the_slowest_and_are_listed() {
    let dir = tempfile::tempdir().expect("tempdir");
    let base = husky();
    let mut runs = Vec::new();
    // Four runs that arrive, and two held still long enough that the recording ends first.
    for s in 1..=4u64 {
        let path = dir.path().join(format!("run_{s}.mcap"));
        sim::simulate(&robot("nominal", s), &path).expect("simulate");
        runs.push(analyse(&path, &base));
    }
    for s in 5..=6u64 {
        let path = dir.path().join(format!("stuck_{s}.mcap"));
        let config =
            SimConfig { stuck_window: Window::new(10.0, 200.0), duration_s: Some(60.0), ..robot("stuck", s) };
        sim::simulate(&config, &path).expect("simulate");
        runs.push(analyse(&path, &base));
    }
    assert!(runs[4..].iter().all(|a| !a.end().reached), "the stuck runs must not arrive");
    let refs: Vec<&Analysis> = runs.iter().collect();
    let r = fit::fit_rho(&refs, &base, 0);
    assert_eq!(r.unreached, vec![4, 5]);
    // Independently: the unreached runs take the two largest (tied) T_comp ranks.
    let health: Vec<f64> = runs.iter().map(|a| a.summary().average_health.expect("health")).collect();
    let t: Vec<f64> = runs.iter().map(|a| a.summary().t_comp_s.unwrap_or(1e9)).collect();
    let expected = robot_vitals::stats::spearman(&health, &t).expect("ρ").rho;
    assert!((r.before.expect("ρ") - expected).abs() < 1e-12, "{:?} vs {expected}", r.before);
    // And the report names them.
    let options = FitOptions { maximise_rho: true, rho_rounds: 0, ..Default::default() };
    let result = fit::fit_nominal(&refs, &base, &options);
    let paths: Vec<PathBuf> = (1..=6).map(|i| PathBuf::from(format!("r{i}.mcap"))).collect();
    let report = result.report_text(&paths);
    assert!(
        report.contains("did not reach their goal, ranked as the slowest (tied) (2): r5.mcap, r6.mcap"),
        "{report}"
    );
}

#[test]
fn the_held_out_false_alarm_rate_refits_the_thresholds_without_the_held_out_run() {
    // Four runs cruise at 1.0 m/s and one at 1.3 m/s. Fitted on all five, max_speed clears the
    // fast run and nothing alarms in sample; fitted without it, max_speed sits below 1.3 m/s and
    // the fast run runs away the whole way. A held-out rate that kept the thresholds fitted on
    // all runs would not see that.
    let dir = tempfile::tempdir().expect("tempdir");
    let base = husky();
    let mut configs: Vec<SimConfig> = (1..=4).map(|s| fast("nominal", s)).collect();
    configs.push(SimConfig { speed_m_per_s: 1.3, ..fast("nominal", 5) });
    let runs: Vec<Analysis> = configs
        .iter()
        .enumerate()
        .map(|(k, c)| {
            let path = dir.path().join(format!("run_{k}.mcap"));
            sim::simulate(c, &path).expect("simulate");
            analyse(&path, &base)
        })
        .collect();
    let refs: Vec<&Analysis> = runs.iter().collect();
    let options = FitOptions { vitals: vec!["velocity".into()], ..Default::default() };
    let result = fit::fit_nominal(&refs, &base, &options);
    let index = REGISTRY.iter().position(|v| v.id() == "velocity").expect("index");
    let reported = result.vitals[index].loo_false_alarm_rate.expect("held-out rate");

    // Independently: each run scored under the whole fit made on the other four.
    let (mut alarms, mut ticks) = (0usize, 0usize);
    for (held, run) in runs.iter().enumerate() {
        let others: Vec<&Analysis> =
            refs.iter().enumerate().filter(|(j, _)| *j != held).map(|(_, a)| *a).collect();
        let fold = fit::fit_nominal(&others, &base, &options);
        let mut a = run.clone();
        a.update(&fold.profile);
        let v = a.vital(index);
        for (e, p) in v.event.iter().zip(v.p.iter()) {
            if e.is_some_and(f64::is_finite) {
                ticks += 1;
                alarms += usize::from(p.is_some_and(|p| p >= 0.5));
            }
        }
        if held == 4 {
            assert!(
                fold.profile.robot.max_speed < 1.3,
                "max_speed without the fast run {}",
                fold.profile.robot.max_speed
            );
        }
    }
    let expected = alarms as f64 / ticks as f64;
    println!("held-out false alarms: reported {reported}, recomputed {expected} ({alarms}/{ticks})");
    assert!(result.profile.robot.max_speed > 1.3, "in-sample max_speed {}", result.profile.robot.max_speed);
    assert!(expected > 0.05, "the fast run should alarm when held out: {expected}");
    assert!((reported - expected).abs() < 1e-9, "reported {reported}, recomputed {expected}");
}
