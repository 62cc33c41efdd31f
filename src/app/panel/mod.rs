//! The side panel: with several runs the experiment first (ρ, per-label figures, detection,
//! each against the profile as loaded, and the list of runs to pick one from), then the
//! recording shown and the profile, one section per vital with its constants and its
//! P(suffering | event) curve over the recording's event distribution, the health settings and
//! summary, and the file actions.
//!
//! Each part collapses; the experiment's figures stay above the scrolled part. The experiment's
//! sections are in `experiment`, a vital's in `vital`.
//!
//! The panel only edits [`Tuner::profile`] and returns what the user asked for; the window acts
//! on it. That keeps it drivable from a test without a viewer.

use std::path::PathBuf;

use rerun::external::egui;

use super::tuner::Tuner;
use crate::analysis::Observability;
use crate::profile::{Combine, Profile, SETTINGS, SettingSpec};
use crate::vitals::{ParamKind, registry};

pub use super::actions::Action;

mod experiment;
mod vital;

/// Undo and redo from the keyboard: Ctrl+Z, and Ctrl+Shift+Z or Ctrl+Y (⌘ on a Mac), taken
/// before the viewer sees them (it has an undo of its own, for its layout), except while a text
/// field has the keyboard: there they are the field's own.
pub fn shortcuts(ctx: &egui::Context) -> Vec<Action> {
    use egui::{Key, KeyboardShortcut, Modifiers};
    if ctx.egui_wants_keyboard_input() {
        return Vec::new();
    }
    let redo_shift = KeyboardShortcut::new(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z);
    let redo_y = KeyboardShortcut::new(Modifiers::COMMAND, Key::Y);
    let undo = KeyboardShortcut::new(Modifiers::COMMAND, Key::Z);
    ctx.input_mut(|i| {
        // The shifted one first: Ctrl+Z matches a press of Ctrl+Shift+Z as well.
        if i.consume_shortcut(&redo_shift) || i.consume_shortcut(&redo_y) {
            vec![Action::Redo]
        } else if i.consume_shortcut(&undo) {
            vec![Action::Undo]
        } else {
            Vec::new()
        }
    })
}

/// What the panel keeps between frames.
#[derive(Debug, Default)]
pub struct PanelState {
    /// The path typed for Save as.
    pub save_as: String,
}

fn opt(v: Option<f64>) -> String {
    v.map(|v| format!("{v:.3}")).unwrap_or_else(|| "—".into())
}

fn delta(now: Option<f64>, then: Option<f64>) -> String {
    match (now, then) {
        (Some(a), Some(b)) if (a - b).abs() > 5e-4 => format!(" ({:+.3})", a - b),
        _ => String::new(),
    }
}

/// One numeric setting of [`SETTINGS`] as a labelled drag value, within the limits validation
/// enforces; whether it changed.
fn setting_widget(ui: &mut egui::Ui, profile: &mut Profile, spec: &SettingSpec) -> bool {
    let key = spec.key;
    let name = key.rsplit('.').next().unwrap_or(key);
    let section = key.split('.').next().unwrap_or(key);
    let mut value = (spec.get)(profile);
    ui.horizontal(|ui| {
        let text = if spec.unit.is_empty() {
            format!("{section} {name}")
        } else {
            format!("{section} {name} {}", spec.unit)
        };
        let label = ui.label(text).on_hover_text(spec.help);
        let mut drag = egui::DragValue::new(&mut value).speed(spec.step).range(spec.panel_min()..=spec.max);
        drag = if spec.kind == ParamKind::Integer { drag.fixed_decimals(0) } else { drag.max_decimals(4) };
        let r = ui.add(drag).labelled_by(label.id);
        let default = spec.default.map(|d| format!("default {d} · ")).unwrap_or_default();
        r.on_hover_text(format!("{default}{}", spec.source.label()));
    });
    let changed = value != (spec.get)(profile);
    if changed {
        (spec.set)(profile, value);
    }
    changed
}

/// Draws the panel and returns the actions of this frame.
///
/// With several runs the experiment's figures come first and stay in view, above the scrolled
/// part, since they are what an edit is judged by; below, each section collapses (egui keeps
/// each header's state by its id for the session): the runs, in a list of bounded height, the
/// recording, the profile, the health and one per vital.
pub fn show(ui: &mut egui::Ui, tuner: &mut Tuner, state: &mut PanelState) -> Vec<Action> {
    let mut actions = Vec::new();
    if tuner.is_experiment() {
        section(ui, "experiment", "Experiment".into(), |ui| {
            egui::ScrollArea::vertical()
                .id_salt("figures")
                .max_height(ui.available_height() * 0.45)
                .show(ui, |ui| experiment::figures(ui, tuner));
        });
        ui.separator();
    }
    egui::ScrollArea::vertical().auto_shrink([false, false]).show(ui, |ui| {
        if tuner.is_experiment() {
            let runs = format!("Runs ({})", tuner.runs().len());
            section(ui, "runs", runs, |ui| {
                egui::ScrollArea::vertical()
                    .id_salt("run list")
                    .max_height(260.0)
                    .show(ui, |ui| experiment::runs(ui, tuner, &mut actions));
            });
        }
        let recording = if tuner.is_live() { "Live stream" } else { "Recording" };
        section(ui, "recording", recording.into(), |ui| recording_section(ui, tuner));
        let dirty = if tuner.is_dirty() { " •" } else { "" };
        section(ui, "profile", format!("Profile{dirty}"), |ui| {
            profile_section(ui, tuner, state, &mut actions)
        });
        // Each section in an id scope of its own, and every list whose length the analysis
        // decides (adverse events, ceiling warnings) in one too: a widget's automatic id counts
        // the widgets before it, so a list growing above a field being typed into gave the
        // field a new id, and its focus was lost after the first keystroke that grew the list
        // (typing 0.2 where b = 0 raises an alarm).
        section(ui, "health", "Health".into(), |ui| health_section(ui, tuner, &mut actions));
        // Once a frame for every vital: it reads every scan of the analysis for its beam count.
        let unreachable = crate::ceiling::for_analysis(tuner.analysis());
        // A vital's section collapses by its own header, closed where the vital is unobserved.
        for (i, v) in registry().iter().enumerate() {
            ui.push_id(("section", v.id()), |ui| {
                vital::vital_section(ui, tuner, i, *v, &unreachable, &mut actions)
            });
        }
    });
    // A drag ends with the pointer's release, a typed value with Enter or a click elsewhere:
    // the next change is then a step of the undo history of its own.
    if ui.ctx().input(|i| i.pointer.any_released() || i.key_pressed(egui::Key::Enter)) {
        actions.push(Action::EditEnded);
    }
    actions
}

/// A section that collapses, open at first, under a header named `title`; `id` keeps its
/// state, and scopes its widgets' ids, whatever the title says (a dirty mark, a count).
fn section(ui: &mut egui::Ui, id: &str, title: String, add: impl FnOnce(&mut egui::Ui)) {
    ui.push_id(("section", id), |ui| {
        egui::CollapsingHeader::new(egui::RichText::new(title).heading())
            .id_salt(("section header", id))
            .default_open(true)
            .show(ui, add);
    });
}

fn recording_section(ui: &mut egui::Ui, tuner: &Tuner) {
    let a = tuner.analysis();
    let s = a.summary();
    ui.label(tuner.info.name());
    if let Some(description) = tuner.live_description() {
        ui.label(description);
    }
    ui.label(format!(
        "{:.1} s analysed, {} ticks at {} Hz",
        s.duration_s,
        s.ticks,
        tuner.analysis().profile().sampling.rate_hz
    ));
    ui.label(match s.t_comp_s {
        Some(t) => format!("T_comp {t:.1} s (goal reached)"),
        None => "T_comp — (goal not reached)".into(),
    });
    let observed: Vec<&str> = registry()
        .iter()
        .enumerate()
        .filter(|(i, _)| *a.observability(*i) == Observability::Observed)
        .map(|(_, v)| v.id())
        .collect();
    ui.label(format!("observed: {}", if observed.is_empty() { "none".into() } else { observed.join(", ") }));
    if let Some(progress) = tuner.resampling() {
        ui.add(egui::ProgressBar::new(progress as f32).text("re-reading the recording"));
    }
}

fn profile_section(ui: &mut egui::Ui, tuner: &mut Tuner, state: &mut PanelState, actions: &mut Vec<Action>) {
    ui.label(&tuner.profile.robot.name);
    ui.label(match &tuner.profile_path {
        Some(p) => p.display().to_string(),
        None => format!("{} (built in)", tuner.profile_source),
    });
    ui.horizontal(|ui| {
        if ui.add_enabled(tuner.profile_path.is_some(), egui::Button::new("Save")).clicked() {
            actions.push(Action::Save);
        }
        if ui.add_enabled(tuner.is_dirty(), egui::Button::new("Revert to file")).clicked() {
            actions.push(Action::Revert);
        }
    });
    ui.horizontal(|ui| {
        let history = tuner.history();
        let undo = ui.add_enabled(history.can_undo(), egui::Button::new("⟲ Undo"));
        if let Some(what) = history.undo_text() {
            undo.clone().on_hover_text(format!("Ctrl+Z: {what}"));
        }
        let redo = ui.add_enabled(history.can_redo(), egui::Button::new("⟳ Redo"));
        if let Some(what) = history.redo_text() {
            redo.clone().on_hover_text(format!("Ctrl+Shift+Z: {what}"));
        }
        ui.label(format!("{} edit(s)", history.edits()));
        if undo.clicked() {
            actions.push(Action::Undo);
        }
        if redo.clicked() {
            actions.push(Action::Redo);
        }
    });
    ui.horizontal(|ui| {
        if state.save_as.is_empty() {
            state.save_as = format!("{}_tuned.yaml", tuner.profile_source.trim_end_matches(".yaml"));
        }
        let label = ui.label("Save as");
        ui.add(egui::TextEdit::singleline(&mut state.save_as).desired_width(160.0)).labelled_by(label.id);
        if ui.button("Save as…").clicked() && !state.save_as.trim().is_empty() {
            actions.push(Action::SaveAs(PathBuf::from(state.save_as.trim())));
        }
    });
    let (fit, hover) = if tuner.is_experiment() {
        (
            "Fit from the nominal runs",
            "robot-vitals fit: the nominal runs as nominal, the others as degraded in their fault windows",
        )
    } else {
        (
            "Fit from this recording as nominal",
            "sets each vital's P curve so that this run sits low on it (robot-vitals fit)",
        )
    };
    if ui.button(fit).on_hover_text(hover).clicked() {
        actions.push(Action::FitNominal);
    }
    if ui.checkbox(&mut tuner.keep_previous, "keep the previous run as faint reference").changed() {
        // Nothing to recompute; it applies from the next change.
    }
    if tuner.is_live() {
        live_topics(ui, tuner);
    } else {
        topics_section(ui, tuner, actions);
    }
    // Every setting of the table outside the health, which has a section of its own. Live, the
    // rate is the monitor's: another needs the messages again, which it does not keep.
    for spec in SETTINGS.iter().filter(|s| !s.key.starts_with("health.")) {
        let fixed = tuner.is_live() && spec.key == "sampling.rate_hz";
        let changed = ui.add_enabled_ui(!fixed, |ui| setting_widget(ui, &mut tuner.profile, spec));
        changed.response.on_disabled_hover_text("fixed while live: tune the --record file afterwards");
        if changed.inner {
            actions.push(Action::Changed);
        }
    }
    if !tuner.status.is_empty() {
        ui.label(&tuner.status);
    }
}

/// Live, each role's topic as the monitor subscribes to it: fixed while it runs.
fn live_topics(ui: &mut egui::Ui, tuner: &Tuner) {
    use crate::inputs::Input;
    ui.label("topics (fixed while live)");
    for input in Input::ALL {
        ui.label(format!("{}: {}", input.role(), tuner.profile.topic(input).unwrap_or("none")));
    }
}

/// Each role's topic, picked from the recording's topics of a type it accepts (or none); a
/// change re-reads the recording in the background. Where the profile's topics are absent and
/// others would do, one click maps them all.
fn topics_section(ui: &mut egui::Ui, tuner: &mut Tuner, actions: &mut Vec<Action>) {
    use crate::inputs::Input;
    ui.label("topics");
    for input in Input::ALL {
        let options = crate::mapping::accepted(&tuner.info, input);
        let current = tuner.profile.topic(input).map(str::to_owned);
        let mut picked = current.clone();
        egui::ComboBox::from_label(input.role()).selected_text(current.as_deref().unwrap_or("none")).show_ui(
            ui,
            |ui| {
                ui.selectable_value(&mut picked, None, "none");
                for t in &options {
                    ui.selectable_value(&mut picked, Some(t.clone()), t.as_str());
                }
            },
        );
        if picked != current {
            crate::mapping::set_topic(&mut tuner.profile, input, picked);
            actions.push(Action::Changed);
        }
    }
    let gains = tuner.suggestion_gains();
    if !gains.is_empty() {
        let hover: Vec<String> = gains
            .iter()
            .map(|c| format!("{}: {} ({})", c.input.role(), c.topic.as_deref().unwrap_or("none"), c.rule))
            .collect();
        if ui.button("use the suggested topics").on_hover_text(hover.join("\n")).clicked() {
            actions.push(Action::UseSuggestedTopics);
        }
    }
}

fn health_section(ui: &mut egui::Ui, tuner: &mut Tuner, actions: &mut Vec<Action>) {
    let before = tuner.profile.health.clone();
    let h = &mut tuner.profile.health;
    egui::ComboBox::from_label("combine").selected_text(format!("{:?}", h.combine)).show_ui(ui, |ui| {
        for mode in Combine::ALL {
            let paper = if mode == Combine::Mean { " (paper)" } else { "" };
            ui.selectable_value(&mut h.combine, mode, format!("{mode:?}{paper}"));
        }
    });
    // A change here is seen below, with the rest of the section, by comparing the settings.
    for spec in SETTINGS.iter().filter(|s| s.key.starts_with("health.")) {
        setting_widget(ui, &mut tuner.profile, spec);
    }
    let h = &mut tuner.profile.health;
    ui.horizontal(|ui| {
        let mut on = h.alarm_p_above.is_some();
        ui.checkbox(&mut on, "also alarm on mean P above")
            .on_hover_text("the entropy reads P = 1 as healthy as P = 0; this rule sees saturated suffering");
        let mut limit = h.alarm_p_above.unwrap_or(0.5);
        ui.add_enabled(on, egui::DragValue::new(&mut limit).speed(0.01).range(0.0..=1.0).max_decimals(3));
        h.alarm_p_above = on.then_some(limit);
    });
    alarm_widgets(ui, &mut h.alarm);
    if ui
        .small_button("defaults")
        .on_hover_text("every health setting at its default (each shows its source)")
        .clicked()
    {
        tuner.profile.health = Default::default();
    }
    if tuner.profile.health != before {
        actions.push(Action::Changed);
    }
    let s = tuner.analysis().summary();
    let b = &tuner.baseline;
    ui.label(format!(
        "average {}{}, lowest {}{}",
        opt(s.average_health),
        delta(s.average_health, b.average_health),
        opt(s.lowest_health),
        delta(s.lowest_health, b.lowest_health)
    ));
    let change = s.adverse_events.len() as i64 - b.adverse_events.len() as i64;
    let moved = if change != 0 { format!(" ({change:+} since loaded)") } else { String::new() };
    ui.label(format!("{} adverse event(s){moved}", s.adverse_events.len()));
    ui.push_id("adverse events", |ui| {
        for e in &s.adverse_events {
            let text = format!(
                "{:.1}–{:.1} s  H {}  {}  ({})",
                e.start_s,
                e.end_s,
                e.lowest_health_text(2),
                e.dominant_vital.as_deref().unwrap_or("—"),
                e.rules_text()
            );
            if ui.link(text).on_hover_text("move the time cursor here").clicked() {
                actions.push(Action::Seek(e.start_s));
            }
        }
    });
}

/// The alarm's rule and the constants of that rule and of the latch (`health.alarm`): what
/// the adverse events, and so the experiment's detection figures, follow.
fn alarm_widgets(ui: &mut egui::Ui, a: &mut crate::settings::AlarmSettings) {
    use crate::settings::AlarmKind;
    egui::ComboBox::from_label("alarm rule").selected_text(a.rule.key()).show_ui(ui, |ui| {
        for rule in AlarmKind::ALL {
            ui.selectable_value(&mut a.rule, rule, rule.key());
        }
    });
    let real = |ui: &mut egui::Ui,
                label: &str,
                value: &mut f64,
                range: std::ops::RangeInclusive<f64>,
                help: &str| {
        ui.horizontal(|ui| {
            let l = ui.label(label).on_hover_text(help);
            ui.add(egui::DragValue::new(value).speed(0.01).range(range).max_decimals(3)).labelled_by(l.id);
        });
    };
    let count = |ui: &mut egui::Ui, label: &str, value: &mut usize, help: &str| {
        ui.horizontal(|ui| {
            let l = ui.label(label).on_hover_text(help);
            ui.add(egui::DragValue::new(value).speed(0.1).range(1..=1000)).labelled_by(l.id);
        });
    };
    match a.rule {
        AlarmKind::Persistence => {
            real(ui, "alarm p_on", &mut a.p_on, 0.0..=1.0, "one vital's P above this …");
            count(ui, "alarm ticks", &mut a.ticks, "… for this many consecutive ticks");
            real(
                ui,
                "alarm p_off",
                &mut a.p_off,
                0.0..=1.0,
                "clears once every vital's P is at or below this",
            );
            a.p_off = a.p_off.min(a.p_on);
        }
        AlarmKind::Cusum => {
            real(
                ui,
                "alarm cusum κ",
                &mut a.cusum_slack,
                0.0..=1.0,
                "slack taken off each tick's excess of P over its reference",
            );
            real(ui, "alarm cusum h", &mut a.cusum_threshold, 0.01..=1000.0, "the sum that raises the alarm");
        }
        AlarmKind::Paper | AlarmKind::Suffering => {}
    }
    count(ui, "alarm clear ticks", &mut a.clear_ticks, "consecutive clear ticks before the alarm clears");
    real(
        ui,
        "alarm min duration s",
        &mut a.min_duration_s,
        0.0..=86_400.0,
        "once raised, held at least this long",
    );
}
