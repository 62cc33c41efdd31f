//! The tuning window on a whole experiment, driven through egui_kittest: a simulated stuck
//! experiment of two labels (no stall, and a 15 s stall with its fault windows) on a robot the
//! husky profile does not fit (slower, lighter, with a noisier laser), so that the husky
//! profile raises false alarms on its nominal runs. A change in the panel moves ρ and the
//! per-label figures to what `batch` computes for the same profile; selecting a run shows that
//! run; fitting from the nominal runs changes the profile and the false-alarm figure.

#![cfg(feature = "gui")]

use crate::common;

use std::path::{Path, PathBuf};

use common::viewer::{SinkLog, State, run_panel, set_drag_value};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use rerun::external::egui;
use robot_vitals::app::panel::PanelState;
use robot_vitals::app::tuner::Tuner;
use robot_vitals::batch::{self, BatchOptions};
use robot_vitals::sim::{self, SimConfig};

/// The two labels' folders of a simulated stuck experiment (three trials each).
fn experiment(dir: &Path) -> Vec<PathBuf> {
    let base = SimConfig {
        speed_m_per_s: 0.3,
        range_noise_m: 0.12,
        floor_jolt_m_per_s2: 1.5,
        ..SimConfig::for_scenario("stuck".parse().expect("scenario"))
    };
    sim::experiment(&base, dir, 3).expect("experiment");
    vec![dir.join("stuck_0s"), dir.join("stuck_15s")]
}

/// What `batch` says of the same recordings under the tuner's current profile.
fn batch_of(inputs: &[PathBuf], tuner: &Tuner) -> batch::ExperimentStats {
    let files = batch::collect_recordings(inputs).expect("recordings");
    let result = batch::run(&files, &tuner.profile, &BatchOptions::default(), &|| {});
    batch::experiment_stats(&result.rows)
}

fn has_label(harness: &Harness<'_, State>, text: &str) -> bool {
    harness.query_by_label(text).is_some()
}

#[test]
fn the_experiment_panel_follows_each_change_shows_a_selected_run_and_fits_from_the_nominal_runs() {
    let dir = tempfile::tempdir().expect("tempdir");
    let inputs = experiment(dir.path());
    let tuner = Tuner::load_inputs(&inputs, "husky", &|| {}).expect("load");
    assert!(tuner.is_experiment());
    assert_eq!(tuner.runs().len(), 6);
    assert_eq!(tuner.labels(), ["stuck_0s", "stuck_15s"]);
    let state = State { tuner, panel: PanelState::default(), viewer: SinkLog::default() };
    let mut harness =
        Harness::builder().with_size(egui::vec2(460.0, 4000.0)).build_ui_state(run_panel, state);
    harness.run();

    // As loaded, the panel says what batch says.
    let loaded = batch_of(&inputs, &harness.state().tuner);
    let rho = loaded.spearman.as_ref().expect("rho").rho;
    assert!(has_label(&harness, &format!("ρ(average health, T_comp) {rho:.3}")), "ρ {rho:.3} not shown");

    // A change of the laser noise's half point moves ρ and the per-label medians to batch's
    // values (velocity's would not: this robot's nominal runs never stall, so the order stays).
    set_drag_value(&mut harness, "laser_noise b", "1.5");
    let s = harness.state();
    let after = batch_of(&inputs, &s.tuner);
    let figures = &s.tuner.experiment.as_ref().expect("experiment").figures;
    assert_eq!(figures.stats, after, "the window's figures are batch's");
    let new_rho = after.spearman.as_ref().expect("rho").rho;
    assert!((new_rho - rho).abs() > 1e-6, "ρ did not move: {rho} → {new_rho}");
    assert!(has_label(&harness, &format!("ρ(average health, T_comp) {new_rho:.3}")));
    assert!(
        has_label(&harness, &format!("▲ was {rho:.3}")) || has_label(&harness, &format!("▼ was {rho:.3}"))
    );
    for label in &after.labels {
        let median = label.health.as_ref().expect("health").median;
        assert!(
            has_label(&harness, &format!("{median:.3}")),
            "{}: median {median:.3} not shown",
            label.label
        );
    }
    // The experiment's plots went to the viewer with the change: every run's health.
    let sent: Vec<&str> = s.viewer.replaced.iter().map(|(p, _)| p.as_str()).collect();
    for k in 0..6 {
        assert!(sent.contains(&robot_vitals::viz::experiment::health_path(k).as_str()), "run {k} not resent");
    }

    // Selecting a run shows that run: the recording section and the viewer's data are its.
    let target = 4;
    let name = robot_vitals::app::tuner::run_name(&s.tuner.runs()[target], &s.tuner.infos()[target]);
    let other_name = s.tuner.infos()[target].name();
    harness.get_by_label(&name).click();
    harness.run();
    let s = harness.state();
    assert_eq!(s.tuner.selected(), target);
    assert_eq!(s.tuner.recording_path, s.tuner.runs()[target].file);
    assert!(s.viewer.dropped.iter().any(|p| p == "vitals"), "the previous run's entities were not dropped");
    assert!(has_label(&harness, &other_name), "the recording section does not name the selected run");
    let health_rows: usize = s
        .viewer
        .replaced
        .iter()
        .rev()
        .find(|(p, c)| p == "health/health" && c.num_rows() > 0)
        .map(|(_, c)| c.num_rows())
        .expect("the selected run's health was sent");
    let defined = s.tuner.runs()[target].analysis.health().iter().flatten().count();
    assert_eq!(health_rows, defined);

    // Back to the profile as loaded, then fit from the nominal runs: the profile changes, and
    // so does the false-alarm figure.
    let s = harness.state_mut();
    s.tuner.profile = s.tuner.file_profile.clone();
    s.tuner.apply(&mut s.viewer).expect("apply");
    harness.run();
    let s = harness.state();
    let before = s.tuner.profile.clone();
    let far = |s: &State| {
        s.tuner
            .experiment
            .as_ref()
            .and_then(|e| e.figures.detection.as_ref())
            .and_then(|d| d.false_alarms_per_hour)
    };
    let far_before = far(s).expect("false alarms per hour");
    assert!(far_before > 0.0, "the husky profile should raise false alarms on this robot");
    harness.get_by_label("Fit from the nominal runs").click();
    harness.run();
    let s = harness.state();
    assert_ne!(s.tuner.profile, before, "the fit changed nothing");
    let far_after = far(s).expect("false alarms per hour");
    println!("false alarms per hour: {far_before:.2} → {far_after:.2}");
    assert!(far_after < far_before, "{far_before} → {far_after}");
    assert!(has_label(&harness, &format!("false alarms per hour {far_after:.2}")));
    // Its cross-validated numbers are in the panel.
    let report = &s.tuner.experiment.as_ref().expect("experiment").fit_report;
    assert!(report.iter().any(|l| l.contains("held out")), "{report:?}");
    assert!(has_label(&harness, &report[0]));
    // And the figures are still batch's.
    assert_eq!(s.tuner.experiment.as_ref().expect("experiment").figures.stats, batch_of(&inputs, &s.tuner));
}

#[test]
fn a_recording_that_cannot_be_read_is_listed_and_left_out() {
    let dir = tempfile::tempdir().expect("tempdir");
    let inputs = experiment(dir.path());
    std::fs::write(inputs[1].join("broken.mcap"), b"\x89MCAP0\r\nnot really").expect("write");
    let tuner = Tuner::load_inputs(&inputs, "husky", &|| {}).expect("load");
    assert_eq!(tuner.runs().len(), 6);
    let failures = tuner.failures();
    assert_eq!(failures.len(), 1);
    assert!(failures[0].file.ends_with("broken.mcap"));
    let state = State { tuner, panel: PanelState::default(), viewer: SinkLog::default() };
    let mut harness =
        Harness::builder().with_size(egui::vec2(460.0, 4000.0)).build_ui_state(run_panel, state);
    harness.run();
    assert!(has_label(&harness, "1 recording(s) left out"));
}

#[test]
fn a_new_sampling_rate_rereads_every_run_in_the_background_and_keeps_the_run_shown() {
    let dir = tempfile::tempdir().expect("tempdir");
    let inputs = experiment(dir.path());
    let mut tuner = Tuner::load_inputs(&inputs, "husky", &|| {}).expect("load");
    let mut viewer = SinkLog::default();
    tuner.select(3, &mut viewer).expect("select");
    let shown = tuner.recording_path.clone();
    let ticks_before: Vec<usize> = tuner.runs().iter().map(|r| r.analysis.len()).collect();
    tuner.profile.sampling.rate_hz = 2.0;
    assert_eq!(tuner.apply(&mut viewer).expect("apply"), robot_vitals::app::tuner::Applied::Resampling);
    let started = std::time::Instant::now();
    while !tuner.poll(&mut viewer).expect("poll") {
        assert!(started.elapsed().as_secs() < 120, "the re-read never finished");
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    assert_eq!(tuner.runs().len(), 6);
    for (run, before) in tuner.runs().iter().zip(&ticks_before) {
        assert!(run.analysis.len() > 3 * before / 2, "{} → {} ticks", before, run.analysis.len());
        assert_eq!(run.analysis.profile().sampling.rate_hz, 2.0);
    }
    assert_eq!(tuner.recording_path, shown, "the run shown changed with the re-read");
    // The figures are batch's at the new rate.
    assert_eq!(
        tuner.experiment.as_ref().expect("experiment").figures.stats,
        batch_of_profile(&inputs, &tuner.profile)
    );
}

fn batch_of_profile(inputs: &[PathBuf], profile: &robot_vitals::profile::Profile) -> batch::ExperimentStats {
    let files = batch::collect_recordings(inputs).expect("recordings");
    batch::experiment_stats(&batch::run(&files, profile, &BatchOptions::default(), &|| {}).rows)
}

/// Every (task time s, value) the experiment's chunks in `sent` draw under `prefix`.
fn drawn(sent: &[(String, rerun::log::Chunk)], prefix: &str) -> Vec<(f64, f64)> {
    let scalars = rerun::Scalars::descriptor_scalars().component;
    let task = rerun::TimelineName::from(robot_vitals::viz::TASK_TIMELINE);
    let mut out = Vec::new();
    for (path, chunk) in sent.iter().filter(|(p, c)| p.starts_with(prefix) && !c.is_static()) {
        let times = chunk.timelines().get(&task).unwrap_or_else(|| panic!("{path}: no task time"));
        let values: Vec<f64> = chunk.iter_slices::<f64>(scalars).map(|v| v[0]).collect();
        let times: Vec<i64> = times.times_raw().to_vec();
        assert_eq!(times.len(), values.len(), "{path}");
        out.extend(times.iter().zip(values).map(|(t, v)| (*t as f64 * 1e-9, v)));
    }
    out
}

/// Asserts that `frame` holds every point of `points`, with a margin, and the alarm level.
fn assert_holds(what: &str, frame: &robot_vitals::viz::frames::PlotFrame, points: &[(f64, f64)]) {
    assert!(!points.is_empty(), "{what}: nothing drawn, the test proves nothing");
    for (t, v) in points {
        assert!(frame.contains(*t, *v), "{what}: ({t:.2} s, {v:.3}) outside {frame:?}");
    }
    let lowest = points.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
    let first = points.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
    assert!(frame.value[0] < lowest && frame.time_s[0] < first, "{what}: no margin: {frame:?}");
}

#[test]
fn both_experiment_plots_open_on_every_runs_data_and_the_alarm_level_and_reframe_when_it_moves() {
    let dir = tempfile::tempdir().expect("tempdir");
    let inputs = experiment(dir.path());
    let mut tuner = Tuner::load_inputs(&inputs, "husky", &|| {}).expect("load");
    let frames = tuner.layout().frames.experiment.expect("the experiment's plots are framed");
    let sent = tuner.full_update().expect("full update");
    // What the plots draw, read back from the chunks the viewer gets, and checked against each
    // run's own analysis: every tick of health on task time, and each run's average at T_comp.
    let health = drawn(&sent, "experiment/health/run_");
    let ticks: usize = tuner.runs().iter().map(|r| r.analysis.health().iter().flatten().count()).sum();
    assert_eq!(health.len(), ticks, "every defined health of every run is drawn");
    let alarm = drawn(&sent, "experiment/health/alarm");
    assert!(alarm.iter().all(|(_, v)| *v == tuner.profile.health.alarm_below));
    assert_holds(
        "every run's health",
        &frames.health,
        &[health.clone(), alarm, drawn(&sent, "experiment/faults/")].concat(),
    );
    let scatter = drawn(&sent, "experiment/average_health/");
    assert_eq!(
        scatter.len(),
        tuner.runs().iter().filter(|r| r.analysis.summary().average_health.is_some()).count()
    );
    assert_holds("average health at T_comp", &frames.scatter, &scatter);
    // The nominal runs' first seconds and the alarm level are inside too (the view cut
    // both).
    let nominal_start = tuner.runs()[0].analysis.ticks().time_s(0);
    assert!(frames.health.time_s[0] < nominal_start.min(0.0));

    // An edit that drags the health down past the frame reframes the plots on the new data.
    let mut viewer = SinkLog::default();
    tuner.profile.health.alarm_below = frames.health.value[0] - 0.5;
    let velocity = robot_vitals::vitals::by_id("velocity").expect("velocity");
    tuner.profile.set_param(velocity, "b", -5.0);
    tuner.apply(&mut viewer).expect("apply");
    let again = viewer.reframes.last().and_then(|f| f.experiment).expect("the plots were framed again");
    let health = drawn(&tuner.full_update().expect("full update"), "experiment/health/");
    assert_holds("every run's health after the edit", &again.health, &health);
    assert!(again.health.value[0] < frames.health.value[0]);
}
