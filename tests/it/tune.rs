//! The tuning window's panel, driven through egui_kittest: a changed constant reaches the
//! viewer, marks the profile dirty, saves and reloads; Revert undoes it. And the time from a
//! change to a viewer store holding the new data, on a one-hour simulated recording. Undo and
//! redo through sixty edits, each step against `analyze` under its profile, from the keyboard
//! too, and the edits in the saved profile's header.

#![cfg(feature = "gui")]

use crate::common;

use common::viewer::{SinkLog, State, Store, run_panel, set_drag_value};

use std::time::Instant;

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use rerun::external::egui;
use robot_vitals::analysis::analyze_file;
use robot_vitals::app::actions::Action;
use robot_vitals::app::panel::{self, PanelState};
use robot_vitals::app::tuner::{Tuner, ViewerSink};
use robot_vitals::profile::Profile;
use robot_vitals::vitals;

fn session(dir: &std::path::Path) -> State {
    let rec = dir.join("stop.mcap");
    common::Drive { stop: Some((5.0, 8.0)), goal_x: 14.0, duration_s: 40.0, ..Default::default() }
        .write(&rec);
    let profile_path = dir.join("robot.yaml");
    Profile::built_in("husky").unwrap().save(&profile_path, &[]).unwrap();
    let tuner = Tuner::load(&rec, profile_path.to_str().unwrap(), &mut |_| {}).unwrap();
    State { tuner, panel: PanelState::default(), viewer: SinkLog::default() }
}

/// Types `text` into the DragValue labelled `label`, as a keyboard user does: focus it (egui
/// turns it into a text field with the old text selected), type one character a frame, Enter.
#[test]
fn changing_a_constant_updates_the_viewer_marks_dirty_and_saves() {
    let dir = tempfile::tempdir().unwrap();
    let state = session(dir.path());
    let velocity = vitals::by_id("velocity").unwrap();
    let p_before = state.tuner.analysis().vital(3).p.to_vec();
    let mut harness =
        Harness::builder().with_size(egui::vec2(420.0, 2400.0)).build_ui_state(run_panel, state);
    harness.run();
    assert!(!harness.state().tuner.is_dirty());

    set_drag_value(&mut harness, "velocity a", "3");

    let s = harness.state();
    assert_eq!(s.tuner.profile.param_value(velocity, "a"), 3.0);
    assert!(s.tuner.is_dirty());
    // The analysis moved: P(suffering | e) of velocity under a = 3 instead of 1.5.
    let p_after = s.tuner.analysis().vital(3).p.to_vec();
    assert_ne!(p_before, p_after);
    let e = s.tuner.analysis().vital(3).event[10].unwrap();
    assert!((p_after[10].unwrap() - vitals::logistic(e, 3.0, 2.5)).abs() < 1e-12);
    // Only velocity's P and what follows it went to the viewer.
    let sent: Vec<&str> = s.viewer.replaced.iter().map(|(p, _)| p.as_str()).collect();
    assert!(sent.contains(&"vitals/velocity/p_suffering") && sent.contains(&"health/health"), "{sent:?}");
    assert!(!sent.iter().any(|p| p.starts_with("vitals/jerk") || p.ends_with("velocity/signal")), "{sent:?}");
    let (_, chunk) = s.viewer.replaced.iter().find(|(p, _)| p == "vitals/velocity/p_suffering").unwrap();
    let scalars = rerun::Scalars::descriptor_scalars().component;
    let sent_p: Vec<f64> = chunk.iter_slices::<f64>(scalars).map(|v| v[0]).collect();
    assert_eq!(sent_p, p_after.iter().flatten().copied().collect::<Vec<_>>());

    // Save, reload the file, find the change.
    harness.get_by_label("Save").click();
    harness.run();
    let path = harness.state().tuner.profile_path.clone().unwrap();
    assert!(!harness.state().tuner.is_dirty());
    let reloaded = Profile::from_file(&path).unwrap();
    assert_eq!(reloaded.param_value(velocity, "a"), 3.0);
    assert!(path.with_extension("yaml.bak").exists());
}

#[test]
fn revert_goes_back_to_the_file_and_resends_the_old_series() {
    let dir = tempfile::tempdir().unwrap();
    let state = session(dir.path());
    let original = state.tuner.analysis().vital(3).p.to_vec();
    let mut harness =
        Harness::builder().with_size(egui::vec2(420.0, 2400.0)).build_ui_state(run_panel, state);
    harness.run();
    set_drag_value(&mut harness, "velocity b", "4");
    assert!(harness.state().tuner.is_dirty());
    assert_ne!(harness.state().tuner.analysis().vital(3).p.to_vec(), original);
    harness.state_mut().viewer.replaced.clear();

    harness.get_by_label("Revert to file").click();
    harness.run();
    let s = harness.state();
    assert!(!s.tuner.is_dirty());
    assert_eq!(s.tuner.analysis().vital(3).p.to_vec(), original);
    assert!(s.viewer.replaced.iter().any(|(p, _)| p == "vitals/velocity/p_suffering"));
}

#[test]
fn clicking_an_adverse_event_moves_the_time_cursor_to_it() {
    let dir = tempfile::tempdir().unwrap();
    let mut state = session(dir.path());
    // Make the stop an adverse event whatever the defaults give.
    state.tuner.profile.health.alarm_below = -0.3;
    state.tuner.apply(&mut state.viewer).unwrap();
    let events = state.tuner.analysis().adverse_events().to_vec();
    assert!(!events.is_empty(), "the stop should alarm at −0.3");
    let t = state.tuner.analysis().ticks().time_ns(events[0].start_tick);
    let mut harness =
        Harness::builder().with_size(egui::vec2(420.0, 2400.0)).build_ui_state(run_panel, state);
    harness.run();
    harness.get_by_label_contains(&format!("{:.1}–", events[0].start_s)).click();
    harness.run();
    assert_eq!(harness.state().viewer.seeks, vec![(robot_vitals::viz::TIMELINE, t as i64)]);
}

#[test]
fn change_to_viewer_on_a_one_hour_recording_takes_under_50_ms() {
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("patrol_1h.mcap");
    let mut config = robot_vitals::sim::SimConfig::for_scenario(robot_vitals::sim::Scenario::of(&[
        robot_vitals::sim::Condition::Patrol,
    ]));
    config.duration_s = Some(3600.0);
    robot_vitals::sim::simulate(&config, &rec).expect("simulate one hour");
    let mut profile = Profile::built_in("husky").unwrap();
    profile.sampling.rate_hz = 10.0;
    let (info, analysis) = analyze_file(&rec, &profile, &mut |_| {}).unwrap();
    assert!(analysis.len() > 30_000, "{} ticks", analysis.len());
    let mut tuner = Tuner::new(rec.clone(), info, analysis, profile, None, "husky".into());
    let mut store = Store::new();
    store.replace(tuner.full_update().unwrap());

    let velocity = vitals::by_id("velocity").unwrap();
    let mut worst = 0.0f64;
    for (round, a) in [2.0, 1.0, 3.0, 1.5].into_iter().enumerate() {
        let started = Instant::now();
        tuner.profile.set_param(velocity, "a", a);
        tuner.apply(&mut store).unwrap();
        let ms = started.elapsed().as_secs_f64() * 1e3;
        eprintln!("round {round}: change to store in {ms:.1} ms");
        worst = worst.max(ms);
    }
    // The store holds the new series only: one row per defined P, no old rows beside them.
    let defined = tuner.analysis().vital(3).p.iter().flatten().count() as u64;
    let rows = store.0.storage_engine().store().num_physical_temporal_events_for_component_on_timeline(
        &robot_vitals::viz::TIMELINE.into(),
        &"vitals/velocity/p_suffering".into(),
        rerun::Scalars::descriptor_scalars().component,
    );
    assert_eq!(rows, defined);
    assert!(worst < 50.0, "slowest change took {worst:.1} ms");
}

#[test]
fn a_new_sampling_rate_rereads_in_the_background_and_then_replaces_everything() {
    let dir = tempfile::tempdir().unwrap();
    let mut s = session(dir.path());
    let ticks_at_1_hz = s.tuner.analysis().len();
    s.tuner.profile.sampling.rate_hz = 4.0;
    let applied = s.tuner.apply(&mut s.viewer).unwrap();
    assert_eq!(applied, robot_vitals::app::tuner::Applied::Resampling);
    // The call returned at once; the re-read runs on its own thread, with its progress shown.
    assert!(s.tuner.resampling().is_some());
    let started = Instant::now();
    while !s.tuner.poll(&mut s.viewer).unwrap() {
        assert!(started.elapsed().as_secs() < 60, "the re-read never finished");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    assert!(s.tuner.resampling().is_none());
    let ticks_at_4_hz = s.tuner.analysis().len();
    assert!(ticks_at_4_hz > 3 * ticks_at_1_hz, "{ticks_at_1_hz} → {ticks_at_4_hz} ticks");
    // Every series went to the viewer again, at the new rate.
    let (_, health) = s.viewer.replaced.iter().rfind(|(p, _)| p == "health/health").expect("health resent");
    let defined = s.tuner.analysis().health().iter().flatten().count();
    assert_eq!(health.num_rows(), defined);
}

#[test]
fn fit_from_this_recording_as_nominal_moves_the_constants_and_sends_the_new_analysis() {
    let dir = tempfile::tempdir().unwrap();
    let state = session(dir.path());
    let before = state.tuner.profile.complete();
    let mut harness =
        Harness::builder().with_size(egui::vec2(420.0, 2400.0)).build_ui_state(run_panel, state);
    harness.run();
    harness.get_by_label("Fit from this recording as nominal").click();
    harness.run();
    let s = harness.state();
    assert_ne!(s.tuner.profile.complete(), before, "no constant moved");
    assert!(s.tuner.is_dirty());
    assert!(s.tuner.status.contains("constant(s) moved"), "{}", s.tuner.status);
    // The analysis in the tuner is the fitted profile's, and it went to the viewer.
    assert_eq!(s.tuner.analysis().profile().complete(), s.tuner.profile.complete());
    assert!(s.viewer.replaced.iter().any(|(p, _)| p == "health/health"));
}

#[test]
fn a_new_goal_tolerance_resends_every_series_cut_at_the_new_end() {
    let dir = tempfile::tempdir().unwrap();
    let mut s = session(dir.path());
    let end_before = s.tuner.analysis().end();
    assert!(end_before.reached, "the session's drive should reach its goal");
    // A wider tolerance reaches the goal earlier: the analysis ends at another tick. The
    // tolerance also says which goal messages are one goal (the sampler merges those within
    // it), so the recording is read again, in the background.
    s.tuner.profile.task.goal_tolerance = 3.0;
    let applied = s.tuner.apply(&mut s.viewer).unwrap();
    assert_eq!(applied, robot_vitals::app::tuner::Applied::Resampling);
    let started = Instant::now();
    while !s.tuner.poll(&mut s.viewer).unwrap() {
        assert!(started.elapsed().as_secs() < 60, "the re-read never finished");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let a = s.tuner.analysis();
    assert!(a.len() < end_before.ticks, "{} → {} ticks", end_before.ticks, a.len());
    for (i, vital) in vitals::registry().iter().enumerate() {
        let view = a.vital(i);
        for (stage, values) in [("signal", view.signal), ("event", view.event), ("p_suffering", view.p)] {
            let path = format!("vitals/{}/{stage}", vital.id());
            let (_, chunk) = s
                .viewer
                .replaced
                .iter()
                .rfind(|(p, _)| *p == path)
                .unwrap_or_else(|| panic!("{path} was not resent when the end moved"));
            assert_eq!(chunk.num_rows(), values.iter().flatten().count(), "{path}");
        }
    }
}

/// The CSV `analyze --out x.csv` writes for `analysis`.
fn csv_of(analysis: &robot_vitals::analysis::Analysis) -> String {
    let mut out = Vec::new();
    robot_vitals::report::write_csv(analysis, &mut out).expect("CSV");
    String::from_utf8(out).expect("UTF-8")
}

/// The `k`-th edit of a sequence that walks the P constants of every vital `analysis` observes in
/// turn: each constant moved by a growing amount from its default, so that no two steps give the
/// same profile, and each moves the numbers.
fn edit(profile: &mut Profile, analysis: &robot_vitals::analysis::Analysis, k: usize) {
    let observed = |i: usize| *analysis.observability(i) == robot_vitals::analysis::Observability::Observed;
    let constants: Vec<(&'static dyn vitals::Vital, &'static str, f64)> = vitals::registry()
        .iter()
        .enumerate()
        .filter(|(i, _)| observed(*i))
        .map(|(_, v)| v)
        .flat_map(|v| {
            v.params()
                .iter()
                .filter(|p| p.stage == vitals::Stage::Probability && p.kind == vitals::ParamKind::Real)
                .map(move |p| (*v, p.key, p.default))
        })
        .collect();
    let (vital, key, default) = constants[k % constants.len()];
    let step = 0.05 * (k + 1) as f64 * default.abs().max(0.1);
    profile.set_param(vital, key, default + step);
}

#[test]
fn sixty_edits_undo_and_redo_each_to_the_analysis_of_its_profile_and_the_saved_header_lists_them() {
    let dir = tempfile::tempdir().unwrap();
    let mut s = session(dir.path());
    let rec = s.tuner.recording_path.clone();
    // The profile of every step, the loaded one first, and the CSV `analyze` gives under it.
    let mut steps = vec![s.tuner.profile.clone()];
    for k in 0..60 {
        let analysis = s.tuner.analysis().clone();
        edit(&mut s.tuner.profile, &analysis, k);
        s.tuner.act(Action::Changed, &mut s.viewer).unwrap();
        s.tuner.act(Action::EditEnded, &mut s.viewer).unwrap();
        steps.push(s.tuner.profile.clone());
    }
    assert_eq!(s.tuner.history().edits(), 60);
    let expected: Vec<String> = steps
        .iter()
        .map(|p| csv_of(&robot_vitals::analysis::analyze_file(&rec, p, &mut |_| {}).unwrap().1))
        .collect();
    let still: Vec<usize> = (1..=60).filter(|k| expected[k - 1] == expected[*k]).collect();
    // Some constants move nothing on this drive (no drift for the localisation's gain to act on):
    // most must, or the comparisons below prove little.
    assert!(still.len() <= 20, "the edits must move the numbers; these did not: {still:?}");
    assert_eq!(csv_of(s.tuner.analysis()), expected[60]);

    for k in (0..60).rev() {
        s.tuner.act(Action::Undo, &mut s.viewer).unwrap();
        assert_eq!(s.tuner.profile, steps[k], "undo to step {k}");
        assert!(csv_of(s.tuner.analysis()) == expected[k], "undo to step {k}: not analyze's numbers");
    }
    assert!(!s.tuner.history().can_undo());
    assert!(!s.tuner.is_dirty());
    for k in 1..=60 {
        s.tuner.act(Action::Redo, &mut s.viewer).unwrap();
        assert_eq!(s.tuner.profile, steps[k], "redo to step {k}");
        assert!(csv_of(s.tuner.analysis()) == expected[k], "redo to step {k}: not analyze's numbers");
    }
    assert!(!s.tuner.history().can_redo());

    // Back three, and the header of the saved file says the 57 edits in force, in order.
    for _ in 0..3 {
        s.tuner.act(Action::Undo, &mut s.viewer).unwrap();
    }
    s.tuner.act(Action::Save, &mut s.viewer).unwrap();
    let path = s.tuner.profile_path.clone().unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(Profile::from_file(&path).unwrap(), steps[57]);
    let header: Vec<&str> = text.lines().take_while(|l| l.starts_with('#')).collect();
    assert!(header.iter().any(|l| l.contains("the edits of the session, oldest first")), "{header:#?}");
    let numbered: Vec<&str> = header
        .iter()
        .filter(|l| l.trim_start_matches(['#', ' ']).starts_with(char::is_numeric))
        .copied()
        .collect();
    assert_eq!(numbered.len(), 57, "{header:#?}");
    let first = vitals::registry()[0];
    let spec = first
        .params()
        .iter()
        .find(|p| p.stage == vitals::Stage::Probability && p.kind == vitals::ParamKind::Real)
        .unwrap();
    assert!(numbered[0].contains(&format!("1. {} {} ", first.id(), spec.key)), "{}", numbered[0]);
    assert!(numbered[56].contains("57. "), "{}", numbered[56]);

    // An edit after an undo drops what could be redone.
    let analysis = s.tuner.analysis().clone();
    edit(&mut s.tuner.profile, &analysis, 99);
    s.tuner.act(Action::Changed, &mut s.viewer).unwrap();
    assert!(!s.tuner.history().can_redo());
    assert_eq!(s.tuner.history().edits(), 58);
}

#[test]
fn ctrl_z_undoes_and_ctrl_shift_z_redoes_from_the_keyboard_and_a_typed_value_is_one_step() {
    let dir = tempfile::tempdir().unwrap();
    let state = session(dir.path());
    let loaded = state.tuner.profile.clone();
    let mut harness = Harness::builder().with_size(egui::vec2(420.0, 2400.0)).build_ui_state(
        |ui, s: &mut State| {
            for action in panel::shortcuts(ui.ctx()) {
                s.tuner.act(action, &mut s.viewer).expect("act");
            }
            run_panel(ui, s);
        },
        state,
    );
    harness.run();
    // Three keystrokes (2, 2., 2.5), two of them changes: one step.
    set_drag_value(&mut harness, "velocity a", "2.5");
    let edited = harness.state().tuner.profile.clone();
    assert_eq!(edited.param_value(vitals::by_id("velocity").unwrap(), "a"), 2.5);
    assert_eq!(harness.state().tuner.history().edits(), 1);
    // Off the field, so that the keys are the window's and not the text field's.
    harness.key_press(egui::Key::Escape);
    harness.run();
    harness.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    harness.run();
    assert_eq!(harness.state().tuner.profile, loaded, "Ctrl+Z: back to the loaded profile");
    harness.key_press_modifiers(egui::Modifiers::COMMAND | egui::Modifiers::SHIFT, egui::Key::Z);
    harness.run();
    assert_eq!(harness.state().tuner.profile, edited, "Ctrl+Shift+Z: the edit again");
    assert!(
        harness.state().tuner.status.starts_with("redone: velocity a"),
        "{}",
        harness.state().tuner.status
    );
}

#[test]
fn the_world_view_of_one_run_frames_its_whole_path_and_the_health_plot_every_value_and_level() {
    let dir = tempfile::tempdir().unwrap();
    let mut s = session(dir.path());
    let layout = s.tuner.layout();
    let world = layout.world.expect("the world is framed");
    let a = s.tuner.analysis();
    let ticks = a.ticks();
    let n = a.len();
    let path: Vec<[f64; 2]> =
        ticks.ekf.iter().take(n).chain(ticks.raw.iter().take(n)).flatten().map(|p| [p.x, p.y]).collect();
    assert!(path.len() > 20, "a path to frame");
    let span_x = path.iter().map(|p| p[0]).fold(f64::NEG_INFINITY, f64::max)
        - path.iter().map(|p| p[0]).fold(f64::INFINITY, f64::min);
    for [x, y] in &path {
        assert!(
            world.x_m[0] < *x && *x < world.x_m[1] && world.y_m[0] < *y && *y < world.y_m[1],
            "({x}, {y}) outside {world:?}"
        );
    }
    // The frame is the path's, not the scans': at most the path and its margin.
    assert!(world.x_m[1] - world.x_m[0] <= span_x * 1.2 + 2.0 + 1e-9, "{world:?}");
    // The health plot holds the health, P(suffering) and the alarm level.
    let value = layout.frames.run_health.expect("the health plot is framed");
    let h = &s.tuner.profile.health;
    for v in a.health().iter().chain(a.p_suffering()).flatten().chain([&h.alarm_below]) {
        assert!(value[0] < *v && *v < value[1], "{v} outside {value:?}");
    }
    // An alarm level moved below the frame reframes the plot.
    s.tuner.profile.health.alarm_below = value[0] - 1.0;
    s.tuner.apply(&mut s.viewer).unwrap();
    let again = s.viewer.reframes.last().and_then(|f| f.run_health).expect("reframed");
    assert!(again[0] < s.tuner.profile.health.alarm_below);
}
