//! The tuning window on a whole experiment, driven through egui_kittest: a simulated stuck
//! experiment of two labels (no stall, and a 15 s stall with its fault windows) on a robot the
//! husky profile does not fit (slower, lighter, with a noisier laser), so that the husky
//! profile raises false alarms on its nominal runs. A change in the panel moves ρ and the
//! per-label figures to what `batch` computes for the same profile; selecting a run shows that
//! run; fitting from the nominal runs changes the profile and the false-alarm figure.

#![cfg(feature = "gui")]

use crate::common;

use std::path::{Path, PathBuf};

use common::viewer::Recorder;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use rerun::external::egui;
use rerun::external::egui::accesskit::Role;
use robot_vitals::app::panel::{self, Action, PanelState};
use robot_vitals::app::tuner::Tuner;
use robot_vitals::batch::{self, BatchOptions};
use robot_vitals::sim::{self, SimConfig};

struct State {
    tuner: Tuner,
    panel: PanelState,
    viewer: Recorder,
}

fn run_panel(ui: &mut egui::Ui, s: &mut State) {
    for action in panel::show(ui, &mut s.tuner, &mut s.panel) {
        match action {
            Action::Changed => {
                s.tuner.apply(&mut s.viewer).expect("apply");
            }
            Action::FitNominal => {
                s.tuner.fit_as_nominal(&mut s.viewer).expect("fit");
            }
            Action::Select(i) => s.tuner.select(i, &mut s.viewer).expect("select"),
            Action::Seek(t) => s.tuner.seek_task(&mut s.viewer, t),
            other => panic!("not expected here: {other:?}"),
        }
    }
}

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

/// Types `text` into the DragValue labelled `label`, one character a frame, then Enter.
fn set_drag_value(harness: &mut Harness<'_, State>, label: &str, text: &str) {
    harness.get_by_role_and_label(Role::SpinButton, label).focus();
    harness.run();
    for c in text.chars() {
        harness.get_by_role_and_label(Role::SpinButton, label).type_text(&c.to_string());
        harness.run();
    }
    harness.key_press(egui::Key::Enter);
    harness.run();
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
    let state = State { tuner, panel: PanelState::default(), viewer: Recorder::default() };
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
    let state = State { tuner, panel: PanelState::default(), viewer: Recorder::default() };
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
    let mut viewer = Recorder::default();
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
