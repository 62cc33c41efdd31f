//! One vital's part of the panel: its switch and weight, its constants (each with where its
//! default comes from), the warnings when its P cannot reach 0.5 on this recording, and its
//! P(suffering | event) curve over the recording's event distribution.

use rerun::external::egui;

use super::Action;
use crate::analysis::Observability;
use crate::app::tuner::Tuner;
use crate::profile::ParamValue;
use crate::vitals::{ParamKind, Vital};

pub(super) fn vital_section(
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
