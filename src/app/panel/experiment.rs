//! The experiment's part of the panel: ρ, the per-label figures and the detection figures, each
//! against the profile as loaded (an arrow green where an edit made it better, red where worse),
//! and the list of runs to show one in full.

use rerun::external::egui;

use super::Action;
use crate::app::tuner::Tuner;

/// Which way is better for a figure, for the colour of its arrow.
#[derive(Clone, Copy)]
pub(super) enum Better {
    Higher,
    Lower,
    /// Neither (T_comp is the recording's, not the profile's): the arrow is grey.
    Neither,
}

/// A figure and how it moved since the profile was loaded: `▲`/`▼` in green where better, red
/// where worse, and the old value.
pub(super) fn moved(
    ui: &mut egui::Ui,
    text: &str,
    now: Option<f64>,
    then: Option<f64>,
    better: Better,
    digits: usize,
) {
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

/// The experiment's figures: ρ, per-label figures and detection against the profile as loaded,
/// and the last fit's report.
pub(super) fn figures(ui: &mut egui::Ui, tuner: &Tuner) {
    let Some(state) = &tuner.experiment else { return };
    let (now, then) = (&state.figures, &state.baseline);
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
}

/// The runs, one line each (T_comp, average health, adverse events); click one to show it in
/// full.
pub(super) fn runs(ui: &mut egui::Ui, tuner: &Tuner, actions: &mut Vec<Action>) {
    let Some(state) = &tuner.experiment else { return };
    let now = &state.figures;
    ui.label("● moved most with the last change; click to show");
    // The three runs whose health moved most, where it moved at all.
    let mut order: Vec<usize> = (0..state.moved.len()).filter(|i| state.moved[*i] > 1e-9).collect();
    order.sort_by(|a, b| state.moved[*b].total_cmp(&state.moved[*a]));
    order.truncate(3);
    egui::Grid::new("runs").striped(true).show(ui, |ui| {
        for (i, (row, info)) in now.rows.iter().zip(tuner.infos()).enumerate() {
            ui.label(if order.contains(&i) { "●" } else { "" });
            let name = crate::app::tuner::run_name(&tuner.runs()[i], info);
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
