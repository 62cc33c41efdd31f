//! A sixth vital, added as docs/vitals.md ("Adding a vital") says: one file (this one) and one
//! registration line. Nothing else in the crate knows it, yet it appears in the profile, the
//! CSV, the health, `fit`, the Rerun entities and the tuning panel.
//!
//! It is a test-only vital: the turn rate |Δψ|/Δ of the fused odometry, whose P rises past
//! 1 rad/s (a robot spinning on the spot). A vital is installed for the rest of the process, so
//! every test here runs alone in a process of its own (`common::run_alone!`) and registers it
//! first.

use crate::common;
use std::path::Path;
use std::sync::Once;

use robot_vitals::analysis::{Analysis, analyze_file};
use robot_vitals::inputs::{Input, Ticks};
use robot_vitals::profile::Profile;
use robot_vitals::recording::RecordingInfo;
use robot_vitals::vitals::{self, Context, Curve, ParamKind, ParamSpec, Source, Stage, Vital};

// --- the vital: what docs/vitals.md shows, verbatim ---
/// Turn rate |Δψ|/Δ of the fused odometry: a robot spinning on the spot.
pub struct Spin;

const SPIN_PARAMS: &[ParamSpec] = &[
    ParamSpec {
        key: "a",
        stage: Stage::Probability,
        kind: ParamKind::Real,
        default: 5.0,
        source: Source::Tool { reason: "a test vital" },
        unit: "s/rad",
        help: "sigmoid steepness",
        min: -100.0,
        max: 100.0,
    },
    ParamSpec {
        key: "b",
        stage: Stage::Probability,
        kind: ParamKind::Real,
        default: 1.0,
        source: Source::Tool { reason: "a test vital" },
        unit: "rad/s",
        help: "turn rate at which P = 0.5",
        min: -100.0,
        max: 100.0,
    },
];

impl Vital for Spin {
    fn id(&self) -> &'static str {
        "spin"
    }
    fn name(&self) -> &'static str {
        "spin |ψ̇|"
    }
    fn inputs(&self) -> &'static [Input] {
        &[Input::EkfOdometry]
    }
    fn params(&self) -> &'static [ParamSpec] {
        SPIN_PARAMS
    }
    fn curve(&self) -> Curve {
        Curve::Logistic { a: "a", b: "b" }
    }
    fn signal_from(&self, ctx: &Context<'_>, ticks: &Ticks, from: usize) -> Vec<Option<f64>> {
        (from..ticks.len())
            .map(|k| {
                let (now, before) = (ticks.ekf[k]?, ticks.ekf[k.checked_sub(1)?]?);
                let turn = (now.yaw - before.yaw + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                    - std::f64::consts::PI;
                Some(turn.abs() / ctx.dt_s).filter(|v| v.is_finite())
            })
            .collect()
    }
    fn event_from(
        &self,
        _ctx: &Context<'_>,
        signal: &[Option<f64>],
        earlier: &[Option<f64>],
    ) -> Vec<Option<f64>> {
        vitals::event_is_signal(signal, earlier)
    }
}
// --- end of the vital ---

fn register() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // --- the registration line ---
        vitals::install(&[&Spin]).expect("install the spin vital");
        // --- end of the registration line ---
    });
}

/// The husky profile, and a sample recording's info and analysis under it.
fn sample(name: &str) -> (Profile, RecordingInfo, Analysis) {
    register();
    let profile = Profile::built_in("husky").unwrap();
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("sample_data").join(name);
    let (info, analysis) = analyze_file(&path, &profile, &mut |_| {}).expect("analyse the sample");
    (profile, info, analysis)
}

/// A simulated patrol: the robot turns round at every goal, so the turn rate has something to
/// measure.
fn patrol(dir: &Path) -> Analysis {
    register();
    let path = dir.join("patrol.mcap");
    let mut config = robot_vitals::sim::SimConfig::for_scenario(robot_vitals::sim::Scenario::of(&[
        robot_vitals::sim::Condition::Patrol,
    ]));
    config.duration_s = Some(120.0);
    robot_vitals::sim::simulate(&config, &path).expect("simulate a patrol");
    analyze_file(&path, &Profile::built_in("husky").unwrap(), &mut |_| {}).expect("analyse the patrol").1
}

fn spin_index() -> usize {
    vitals::registry().iter().position(|v| v.id() == "spin").expect("spin is registered")
}

/// The turn rate of each tick computed here from the poses, independently of the vital.
fn turn_rates(ticks: &Ticks) -> Vec<Option<f64>> {
    (0..ticks.len())
        .map(|k| {
            let (a, b) = (ticks.ekf[k]?, ticks.ekf[k.checked_sub(1)?]?);
            let (s, c) = ((a.yaw - b.yaw).sin(), (a.yaw - b.yaw).cos());
            Some(s.atan2(c).abs() / ticks.dt_s)
        })
        .collect()
}

#[test]
fn it_is_registered_after_the_papers_five_and_a_second_install_is_refused() {
    common::run_alone!(it_is_registered_after_the_papers_five_and_a_second_install_is_refused);
    register();
    let ids: Vec<_> = vitals::registry().iter().map(|v| v.id()).collect();
    assert_eq!(ids, ["goal_progress", "jerk", "localisation", "velocity", "laser_noise", "spin"]);
    assert_eq!(vitals::install(&[&Spin]), Err(vitals::InstallError::AlreadyInUse));
}

#[test]
fn the_csv_has_its_columns_with_its_signal_and_curve() {
    common::run_alone!(the_csv_has_its_columns_with_its_signal_and_curve);
    let dir = tempfile::tempdir().unwrap();
    let analysis = patrol(dir.path());
    let mut out = Vec::new();
    robot_vitals::report::write_csv(&analysis, &mut out).unwrap();
    let mut reader = csv::Reader::from_reader(out.as_slice());
    let header = reader.headers().unwrap().clone();
    let col = |name: &str| header.iter().position(|h| h == name).unwrap_or_else(|| panic!("{name}"));
    let (signal, event, p) = (col("spin.signal"), col("spin.event"), col("spin.p"));
    let expected = turn_rates(analysis.ticks());
    let mut turned = 0;
    for (k, row) in reader.records().enumerate() {
        let row = row.unwrap();
        let cell = |i: usize| row[i].parse::<f64>().ok();
        match expected[k] {
            Some(rate) => {
                let s = cell(signal).expect("a signal where the poses exist");
                assert!((s - rate).abs() < 1e-9, "tick {k}: {s} vs {rate}");
                assert_eq!(cell(event), Some(s));
                let want = vitals::logistic(s, 5.0, 1.0);
                assert!((cell(p).unwrap() - want).abs() < 1e-12, "tick {k}");
                turned += usize::from(s > 0.05);
            }
            None => assert_eq!(cell(signal), None, "tick {k}"),
        }
    }
    assert!(turned > 3, "the patrol never turns: the test would not test the signal");
}

#[test]
fn the_health_combines_it_with_the_others() {
    common::run_alone!(the_health_combines_it_with_the_others);
    let (profile, _, with) = sample("nominal.mcap");
    let mut without_profile = profile.clone();
    without_profile.vitals.entry("spin".into()).or_default().enabled = false;
    let mut without = with.clone();
    without.update(&without_profile);
    let i = spin_index();
    let observed: Vec<usize> = (0..vitals::registry().len())
        .filter(|j| *with.observability(*j) == robot_vitals::analysis::Observability::Observed)
        .collect();
    assert!(observed.contains(&i));
    // The paper's mean: P = Σ P_v / n over the vitals observed at the tick, all weights 1.
    let mut compared = 0;
    for k in 0..with.len() {
        let others: Vec<f64> =
            observed.iter().filter(|j| **j != i).filter_map(|j| with.vital(*j).p[k]).collect();
        let (Some(spin), Some(p_without), Some(p_with)) =
            (with.vital(i).p[k], without.p_suffering()[k], with.p_suffering()[k])
        else {
            continue;
        };
        assert!((p_without - others.iter().sum::<f64>() / others.len() as f64).abs() < 1e-12);
        let expected = (others.iter().sum::<f64>() + spin) / (others.len() + 1) as f64;
        assert!((p_with - expected).abs() < 1e-12, "tick {k}");
        compared += 1;
    }
    assert!(compared > 10);
    assert!(with.summary().mean_p.iter().any(|(id, p)| id == "spin" && p.is_some()));
}

#[test]
fn the_profile_writes_and_reads_its_constants() {
    common::run_alone!(the_profile_writes_and_reads_its_constants);
    register();
    let mut profile = Profile::built_in("husky").unwrap();
    profile.set_param(&Spin, "b", 0.7);
    let text = profile.to_yaml(&[]);
    assert!(text.contains("  spin:  # spin |ψ̇|"), "{text}");
    let back = Profile::from_yaml(&text, Path::new("spin.yaml")).expect("the written profile reads back");
    assert_eq!(back.param_value(&Spin, "b"), 0.7);
    assert_eq!(back, profile.complete());
    let bad = text.replace("    b: 0.7", "    b: 700");
    let err = Profile::from_yaml(&bad, Path::new("spin.yaml")).unwrap_err().to_string();
    assert!(err.contains("vitals.spin.b"), "{err}");
}

#[test]
fn fit_moves_its_curve_like_any_other() {
    common::run_alone!(fit_moves_its_curve_like_any_other);
    let (profile, _, nominal) = sample("nominal.mcap");
    let options = robot_vitals::fit::FitOptions { min_events: 5, ..Default::default() };
    let fitted = robot_vitals::fit::fit_nominal(&[&nominal], &profile, &options);
    let spin = fitted.vitals.iter().find(|v| v.id == "spin").expect("spin is fitted");
    assert_eq!(spin.outcome, robot_vitals::fit::Outcome::Nominal, "{:?}", spin.outcome);
    // P = 0.5 a margin beyond the largest nominal turn rate; P at its 95th percentile ≤ 0.05.
    let b = fitted.profile.param_value(&Spin, "b");
    let max = spin.nominal_max.unwrap();
    assert!(b > max, "b {b} ≤ largest nominal event {max}");
    let mut events: Vec<f64> = nominal.vital(spin_index()).event.iter().flatten().copied().collect();
    events.sort_by(f64::total_cmp);
    let h = (events.len() - 1) as f64 * 0.95;
    let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
    let q95 = events[lo] + (h - lo as f64) * (events[hi] - events[lo]);
    assert!((spin.nominal_quantile.unwrap() - q95).abs() < 1e-12);
    let ctx = fitted.profile.context(&Spin, 1.0);
    assert!(Spin.p_suffering(&ctx, q95) <= 0.05 + 1e-9);
}

#[cfg(feature = "viz")]
#[test]
fn the_viewer_gets_its_three_series_and_their_styles() {
    common::run_alone!(the_viewer_gets_its_three_series_and_their_styles);
    let (_, info, analysis) = sample("nominal.mcap");
    let paths: Vec<String> =
        robot_vitals::viz::series(&analysis, None).unwrap().into_iter().map(|s| s.path).collect();
    for stage in ["signal", "event", "p_suffering"] {
        assert!(paths.contains(&format!("vitals/spin/{stage}")), "{paths:?}");
    }
    let styled: Vec<String> = robot_vitals::viz::static_chunks(&analysis, &info, None)
        .unwrap()
        .iter()
        .map(|c| c.entity_path().to_string())
        .collect();
    assert!(styled.iter().any(|p| p.contains("vitals/spin/p_suffering")), "{styled:?}");
    // Its colour is its own: not one of the paper vitals'.
    let colours: Vec<_> = (0..6).map(robot_vitals::viz::vital_colour).collect();
    assert!(!colours[..5].contains(&colours[5]));
}

#[cfg(feature = "gui")]
#[test]
fn the_panel_shows_its_constants_and_an_edit_reanalyses_it() {
    common::run_alone!(the_panel_shows_its_constants_and_an_edit_reanalyses_it);
    use egui_kittest::Harness;
    use egui_kittest::kittest::Queryable as _;
    use rerun::external::egui;
    use rerun::external::egui::accesskit::Role;
    use robot_vitals::app::panel::{self, PanelState};
    use robot_vitals::app::tuner::{Tuner, ViewerSink};

    #[derive(Default)]
    struct Sent(Vec<String>);
    impl ViewerSink for Sent {
        fn replace(&mut self, chunks: Vec<(String, rerun::log::Chunk)>) {
            self.0.extend(chunks.into_iter().map(|(p, _)| p));
        }
        fn drop_entities(&mut self, _: &[String]) {}
        fn seek(&mut self, _: &'static str, _: i64) {}
    }
    let (profile, info, analysis) = sample("nominal.mcap");
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("sample_data/nominal.mcap");
    let tuner = Tuner::new(path, info, analysis, profile, None, "husky".into());
    let state = (tuner, PanelState::default(), Sent::default());
    let mut harness = Harness::builder().with_size(egui::vec2(420.0, 3000.0)).build_ui_state(
        |ui, (tuner, panel, sent): &mut (Tuner, PanelState, Sent)| {
            for action in panel::show(ui, tuner, panel) {
                tuner.act(action, sent).expect("act");
            }
        },
        state,
    );
    harness.run();
    let before = harness.state().0.analysis().vital(spin_index()).p.to_vec();
    harness.get_by_role_and_label(Role::SpinButton, "spin b").focus();
    harness.run();
    // Typed a key at a time, as a user types: at the first keystroke b = 0, under which the
    // spin vital alarms on every tick and an adverse event appears above in the panel; the
    // field keeps its focus for the rest of the number (it did not, before each section had
    // an id scope of its own).
    for c in "0.2".chars() {
        harness.get_by_role_and_label(Role::SpinButton, "spin b").type_text(&c.to_string());
        harness.run();
        if c == '0' {
            assert!(!harness.state().0.analysis().adverse_events().is_empty(), "b = 0 raises an alarm");
        }
        assert!(harness.get_by_role_and_label(Role::SpinButton, "spin b").is_focused(), "after {c:?}");
    }
    harness.key_press(egui::Key::Enter);
    harness.run();
    let (tuner, _, sent) = harness.state();
    assert_eq!(tuner.profile.param_value(&Spin, "b"), 0.2);
    assert_ne!(tuner.analysis().vital(spin_index()).p, before.as_slice());
    assert!(sent.0.contains(&"vitals/spin/p_suffering".to_owned()), "{:?}", sent.0);
}

#[test]
fn grown_a_tick_at_a_time_it_gives_the_whole_series_values() {
    common::run_alone!(grown_a_tick_at_a_time_it_gives_the_whole_series_values);
    // As `monitor` grows an analysis: the stages of each new tick alone (`signal_from`,
    // `event_from`) must be the whole series' values at those ticks.
    let dir = tempfile::tempdir().expect("tempdir");
    let whole = patrol(dir.path());
    let ticks = whole.ticks().clone();
    // The first k ticks of the patrol: every input's status, scans and IMU samples as they are
    // (a tick reads the scans it holds and the IMU samples before it).
    let first = |k: usize| Ticks {
        ekf: ticks.ekf[..k].to_vec(),
        raw: ticks.raw[..k].to_vec(),
        goal: ticks.goal[..k].to_vec(),
        scan: ticks.scan[..k].to_vec(),
        silent: ticks.silent.get(..k).map(<[u8]>::to_vec).unwrap_or_default(),
        ..ticks.as_ref().clone()
    };
    let mut grown = Analysis::new(std::sync::Arc::new(first(0)), whole.profile()).with_open_end(true);
    let whole = whole.with_open_end(true);
    for k in 1..=ticks.len() {
        grown.extend(|t| *t = first(k));
    }
    let i = spin_index();
    assert_eq!(grown.vital(i).signal, whole.vital(i).signal);
    assert_eq!(grown.vital(i).event, whole.vital(i).event);
    assert_eq!(grown.vital(i).p, whole.vital(i).p);
    assert!(whole.vital(i).signal.iter().flatten().any(|v| *v > 0.5), "the patrol turns");
}

#[test]
fn docs_show_this_vital_verbatim() {
    common::run_alone!(docs_show_this_vital_verbatim);
    let docs = include_str!("../../docs/vitals.md");
    let this = include_str!("sixth_vital.rs");
    let section =
        docs.split("## Adding a vital").nth(1).expect("docs/vitals.md has an 'Adding a vital' section");
    let mut blocks = section.split("```rust").skip(1).map(|b| b.split("```").next().unwrap_or(""));
    let vital = blocks.next().expect("the section shows the vital's file");
    let line = blocks.next().expect("the section shows the registration line");
    for (what, block) in [("vital", vital), ("registration line", line)] {
        for l in block.lines().map(str::trim).filter(|l| !l.is_empty()) {
            assert!(this.contains(l), "docs/vitals.md shows a {what} line this test does not have: {l}");
        }
    }
    assert!(vital.contains("impl Vital for Spin"), "the section's first block is the vital");
}
