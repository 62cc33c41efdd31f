//! The side panel: with several runs the experiment first (ρ, per-label figures, detection,
//! each against the profile as loaded, and the list of runs to pick one from), then the
//! recording shown and the profile, one section per vital with its constants and its
//! P(suffering | event) curve over the recording's event distribution, the health settings and
//! summary, and the file actions.
//!
//! The panel only edits [`Tuner::profile`] and returns what the user asked for; the window acts
//! on it. That keeps it drivable from a test without a viewer.

use std::path::PathBuf;

use rerun::external::egui;

use super::tuner::Tuner;
use crate::analysis::Observability;
use crate::profile::{Combine, ParamValue, Profile, SETTINGS, SettingSpec};
use crate::vitals::{ParamKind, Vital, registry};

/// What the user asked for in one frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    /// A constant changed: re-analyse.
    Changed,
    /// Save the profile to its file.
    Save,
    /// Save the profile to this path.
    SaveAs(PathBuf),
    /// Back to the profile as in its file.
    Revert,
    /// Move the viewer's time cursor to this many seconds after t_s of the run shown.
    Seek(f64),
    /// Fit the profile with this recording as nominal operation (an experiment: its nominal
    /// runs).
    FitNominal,
    /// Show this run (index into [`Tuner::runs`]) in full.
    Select(usize),
    /// Map every role to the topic suggested for the recording (a re-read follows).
    UseSuggestedTopics,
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
pub fn show(ui: &mut egui::Ui, tuner: &mut Tuner, state: &mut PanelState) -> Vec<Action> {
    let mut actions = Vec::new();
    egui::ScrollArea::vertical().auto_shrink([false, false]).show(ui, |ui| {
        if tuner.is_experiment() {
            experiment_section(ui, tuner, &mut actions);
            ui.separator();
        }
        recording_section(ui, tuner);
        ui.separator();
        profile_section(ui, tuner, state, &mut actions);
        ui.separator();
        // Each section in an id scope of its own, and every list whose length the analysis
        // decides (adverse events, ceiling warnings) in one too: a widget's automatic id counts
        // the widgets before it, so a list growing above a field being typed into gave the
        // field a new id, and its focus was lost after the first keystroke that grew the list
        // (typing 0.2 where b = 0 raises an alarm).
        ui.push_id("health section", |ui| health_section(ui, tuner, &mut actions));
        // Once a frame for every vital: it reads every scan of the analysis for its beam count.
        let unreachable = crate::ceiling::for_analysis(tuner.analysis());
        for (i, vital) in registry().iter().enumerate() {
            ui.separator();
            ui.push_id(("vital section", vital.id()), |ui| {
                vital_section(ui, tuner, i, *vital, &unreachable, &mut actions)
            });
        }
    });
    actions
}

/// Which way is better for a figure, for the colour of its arrow.
#[derive(Clone, Copy)]
enum Better {
    Higher,
    Lower,
    /// Neither (T_comp is the recording's, not the profile's): the arrow is grey.
    Neither,
}

/// A figure and how it moved since the profile was loaded: `▲`/`▼` in green where better, red
/// where worse, and the old value.
fn moved(ui: &mut egui::Ui, text: &str, now: Option<f64>, then: Option<f64>, better: Better, digits: usize) {
    ui.horizontal(|ui| {
        let value = now.map_or("–".to_owned(), |v| format!("{v:.digits$}"));
        ui.label(if text.is_empty() { value } else { format!("{text} {value}") });
        let step = 0.5 * 10f64.powi(-(digits as i32));
        if let (Some(a), Some(b)) = (now, then)
            && (a - b).abs() >= step
        {
            let up = a > b;
            let colour = match (better, up) {
                (Better::Neither, _) => egui::Color32::GRAY,
                (Better::Higher, true) | (Better::Lower, false) => egui::Color32::from_rgb(60, 190, 90),
                _ => egui::Color32::from_rgb(230, 70, 60),
            };
            let arrow = if up { "▲" } else { "▼" };
            ui.colored_label(colour, format!("{arrow} was {b:.digits$}"));
        }
    });
}

/// The experiment: ρ, per-label figures and detection against the profile as loaded, the fit's
/// held-out figures, and the runs (click one to show it in full).
fn experiment_section(ui: &mut egui::Ui, tuner: &Tuner, actions: &mut Vec<Action>) {
    let Some(state) = &tuner.experiment else { return };
    let (now, then) = (&state.figures, &state.baseline);
    ui.heading("Experiment");
    let labels = tuner.labels();
    ui.label(format!("{} runs, {} label(s): {}", tuner.runs().len(), labels.len(), labels.join(", ")));
    if !tuner.failures().is_empty() {
        egui::CollapsingHeader::new(format!("{} recording(s) left out", tuner.failures().len()))
            .id_salt("failures")
            .show(ui, |ui| {
                for f in tuner.failures() {
                    ui.label(format!("{}: {}", f.file.display(), f.reason));
                }
            });
    }
    let rho = |f: &crate::experiment::Figures| f.stats.spearman.as_ref().map(|s| s.rho);
    let p = |f: &crate::experiment::Figures| f.stats.spearman.as_ref().map(|s| s.p_value);
    // The paper's claim is a negative ρ: the lower the health, the longer the task.
    moved(ui, "ρ(average health, T_comp)", rho(now), rho(then), Better::Lower, 3);
    ui.label(format!(
        "p = {}, over {} reached run(s)",
        p(now).map_or("–".into(), |p| format!("{p:.2e}")),
        now.stats.reached_runs
    ));
    egui::Grid::new("labels").striped(true).show(ui, |ui| {
        ui.label("label");
        ui.label("runs");
        ui.label("median health");
        ui.label("median T_comp s");
        ui.end_row();
        for stats in &now.stats.labels {
            let old = then.stats.labels.iter().find(|l| l.label == stats.label);
            let nominal = stats.label.to_ascii_lowercase().contains("nominal");
            ui.label(&stats.label);
            ui.label(stats.runs.to_string());
            let h =
                |l: Option<&crate::batch::LabelStats>| l.and_then(|l| l.health.as_ref()).map(|f| f.median);
            let t =
                |l: Option<&crate::batch::LabelStats>| l.and_then(|l| l.t_comp.as_ref()).map(|f| f.median);
            // A nominal label should read healthier, a faulty one less so.
            let better = if nominal { Better::Higher } else { Better::Lower };
            moved(ui, "", h(Some(stats)), h(old), better, 3);
            moved(ui, "", t(Some(stats)), t(old), Better::Neither, 1);
            ui.end_row();
        }
    });
    if let (Some(d), Some(old)) = (&now.detection, &then.detection) {
        let rule = tuner.profile.health.alarm.rule.key();
        ui.label(format!(
            "alarm ({rule} rule) against {} fault window(s), grace {} s",
            d.windows, state.grace_s
        ));
        moved(ui, "detection rate", d.rate, old.rate, Better::Higher, 2);
        moved(
            ui,
            "false alarms per hour",
            d.false_alarms_per_hour,
            old.false_alarms_per_hour,
            Better::Lower,
            2,
        );
        moved(ui, "median delay s", d.delay_median_s, old.delay_median_s, Better::Lower, 1);
    } else {
        ui.label("no fault files (<recording>.faults.yaml): no detection figures");
    }
    if !state.fit_report.is_empty() {
        egui::CollapsingHeader::new("last fit from the nominal runs")
            .id_salt("fit_report")
            .default_open(true)
            .show(ui, |ui| {
                for line in &state.fit_report {
                    ui.label(line);
                }
            });
    }
    ui.label("runs (● moved most with the last change; click to show)");
    // The three runs whose health moved most, where it moved at all.
    let mut order: Vec<usize> = (0..state.moved.len()).filter(|i| state.moved[*i] > 1e-9).collect();
    order.sort_by(|a, b| state.moved[*b].total_cmp(&state.moved[*a]));
    order.truncate(3);
    egui::Grid::new("runs").striped(true).show(ui, |ui| {
        for (i, (row, info)) in now.rows.iter().zip(tuner.infos()).enumerate() {
            ui.label(if order.contains(&i) { "●" } else { "" });
            let name = super::tuner::run_name(&tuner.runs()[i], info);
            if ui.selectable_label(i == tuner.selected(), name).clicked() {
                actions.push(Action::Select(i));
            }
            ui.label(row.t_comp_s.map_or("T_comp –".into(), |t| format!("{t:.1} s")));
            ui.label(row.average_health.map_or("H –".into(), |h| format!("H {h:.3}")));
            ui.label(format!("{} ev", row.adverse_events));
            ui.end_row();
        }
    });
}

fn recording_section(ui: &mut egui::Ui, tuner: &Tuner) {
    let a = tuner.analysis();
    let s = a.summary();
    ui.heading(if tuner.is_live() { "Live stream" } else { "Recording" });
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
    let dirty = if tuner.is_dirty() { " •" } else { "" };
    ui.heading(format!("Profile{dirty}"));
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
    ui.heading("Health");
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

fn vital_section(
    ui: &mut egui::Ui,
    tuner: &mut Tuner,
    i: usize,
    vital: &dyn Vital,
    unreachable: &[crate::ceiling::Unreachable],
    actions: &mut Vec<Action>,
) {
    let id = vital.id();
    let observed = *tuner.analysis().observability(i) == Observability::Observed;
    let title = if observed { vital.name().to_owned() } else { format!("{} (unobserved)", vital.name()) };
    egui::CollapsingHeader::new(title).id_salt(id).default_open(observed).show(ui, |ui| {
        if let Observability::Unobserved(why) = tuner.analysis().observability(i) {
            ui.label(why.clone());
        }
        // The constants the sensors put out of the alarm's reach (src/ceiling.rs), as
        // `inspect` and `analyze` warn of them.
        ui.push_id("ceiling warnings", |ui| {
            for w in unreachable.iter().filter(|w| w.vital == id) {
                ui.colored_label(egui::Color32::from_rgb(230, 160, 40), format!("⚠ {w}"));
            }
        });
        let settings = tuner.profile.vitals.entry(id.to_owned()).or_default();
        let before = settings.clone();
        ui.horizontal(|ui| {
            ui.checkbox(&mut settings.enabled, "enabled");
            let label = ui.label("weight");
            ui.add(egui::DragValue::new(&mut settings.weight).speed(0.05).range(0.0..=100.0))
                .labelled_by(label.id);
        });
        egui::Grid::new(("params", id)).num_columns(3).show(ui, |ui| {
            for spec in vital.params() {
                let current = settings.params.get(spec.key).copied().map_or(spec.default, ParamValue::as_f64);
                let label = ui.label(format!("{id} {}", spec.key)).on_hover_text(spec.help);
                let mut value = current;
                let response = match spec.kind {
                    ParamKind::Flag => {
                        let mut on = value != 0.0;
                        let r = ui.checkbox(&mut on, "");
                        value = f64::from(u8::from(on));
                        r
                    }
                    ParamKind::Integer => ui.add(
                        egui::DragValue::new(&mut value)
                            .speed(1.0)
                            .range(spec.min..=spec.max)
                            .fixed_decimals(0),
                    ),
                    ParamKind::Real => {
                        let speed = (spec.default.abs() * 0.01).max(0.001);
                        ui.add(
                            egui::DragValue::new(&mut value)
                                .speed(speed)
                                .range(spec.min..=spec.max)
                                .max_decimals(4),
                        )
                    }
                };
                response.labelled_by(label.id);
                let unit = if spec.unit.is_empty() { String::new() } else { format!("{} · ", spec.unit) };
                ui.weak(format!("{unit}default {} ({})", spec.default, spec.source.short()))
                    .on_hover_text(spec.source.label());
                ui.end_row();
                if value != current {
                    let value = if spec.kind == ParamKind::Flag {
                        ParamValue::Flag(value != 0.0)
                    } else {
                        ParamValue::Number(value)
                    };
                    settings.params.insert(spec.key.to_owned(), value);
                }
            }
        });
        let changed = *settings != before;
        if ui.small_button("defaults").on_hover_text("every constant of this vital at its default").clicked()
        {
            tuner.reset_section(id);
            actions.push(Action::Changed);
        }
        if changed {
            actions.push(Action::Changed);
        }
        if observed {
            curve(ui, tuner, i, vital);
        }
    });
}

/// P(suffering | e) with the current constants, over a histogram of the recording's events.
fn curve(ui: &mut egui::Ui, tuner: &Tuner, i: usize, vital: &dyn Vital) {
    let events: Vec<f64> = tuner.analysis().vital(i).event.iter().flatten().copied().collect();
    let (mut lo, mut hi) =
        events.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &e| (a.min(e), b.max(e)));
    if !lo.is_finite() {
        (lo, hi) = (0.0, 1.0);
    }
    // Keep the 0.5 point in view, on the side of the events where P grows.
    let ctx = tuner.profile.context(vital, tuner.analysis().ticks().dt_s);
    if let Some(x) = vital.curve().half_point(&ctx) {
        let b = vital.curve().event_at(&ctx, x);
        lo = lo.min(b);
        hi = hi.max(b);
    }
    let pad = ((hi - lo) * 0.1).max(0.5);
    let (lo, hi) = (lo - pad, hi + pad);
    let width = ui.available_width().clamp(120.0, 400.0);
    let (rect, _) = ui.allocate_exact_size(egui::vec2(width, 90.0), egui::Sense::hover());
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 2.0, ui.visuals().extreme_bg_color);
    let x_of = |e: f64| rect.left() + ((e - lo) / (hi - lo)) as f32 * rect.width();
    let y_of = |p: f64| rect.bottom() - p.clamp(0.0, 1.0) as f32 * rect.height();
    const BINS: usize = 40;
    let mut counts = [0usize; BINS];
    for e in &events {
        let bin = (((e - lo) / (hi - lo)) * BINS as f64).floor().clamp(0.0, BINS as f64 - 1.0) as usize;
        counts[bin] += 1;
    }
    let max = counts.iter().copied().max().unwrap_or(1).max(1) as f32;
    let bar_w = rect.width() / BINS as f32;
    for (k, &c) in counts.iter().enumerate() {
        if c == 0 {
            continue;
        }
        let h = (c as f32 / max) * rect.height() * 0.8;
        let x = rect.left() + k as f32 * bar_w;
        painter.rect_filled(
            egui::Rect::from_min_max(
                egui::pos2(x, rect.bottom() - h),
                egui::pos2(x + bar_w - 1.0, rect.bottom()),
            ),
            0.0,
            egui::Color32::from_rgba_unmultiplied(120, 160, 220, 90),
        );
    }
    let points: Vec<egui::Pos2> = (0..=100)
        .map(|k| {
            let e = lo + (hi - lo) * k as f64 / 100.0;
            egui::pos2(x_of(e), y_of(vital.p_suffering(&ctx, e)))
        })
        .collect();
    painter.line(points, egui::Stroke::new(2.0, egui::Color32::from_rgb(255, 140, 60)));
    let label = |pos, align, text: String| {
        painter.text(pos, align, text, egui::FontId::proportional(10.0), ui.visuals().weak_text_color());
    };
    label(rect.left_top(), egui::Align2::LEFT_TOP, "P = 1".into());
    label(rect.left_bottom(), egui::Align2::LEFT_BOTTOM, format!("{lo:.2}"));
    label(rect.right_bottom(), egui::Align2::RIGHT_BOTTOM, format!("{hi:.2}"));
    ui.weak(format!("{} events; bars: how often the recording's event falls there", events.len()));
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
