//! The experiment as Rerun chunks, on [`TASK_TIMELINE`] (seconds since each run's t_s), so that
//! runs recorded at different times share one axis:
//!
//! - `experiment/health/<run>`: each run's health, coloured by its label; `experiment/health/alarm`
//!   the alarm level over the longest run;
//! - `experiment/average_health/<run>`: one point per run, its average health at its T_comp (a
//!   scatter of average health against T_comp on the same time axis; a run that did not arrive
//!   is drawn at its end as a cross);
//! - `experiment/faults/<run>/<window>`: each fault window as a short bar just above the health's
//!   0, in the run's colour.
//!
//! Each entity is sent with its static style in the same batch, so a replace drops and re-adds
//! both and the legend never loses a name. Series are named by their run's label, so that the
//! legend holds one entry per label (the plot merges series of one name) rather than one per
//! run; the panel's run list names each run.
//!
//! [`frames`] gives what each plot opens on: every point drawn, the alarm level and a margin,
//! with room above the data for the legend, so that it covers none of it.

use rerun::EntityPath;
use rerun::external::nohash_hasher::IntMap;
use rerun::log::{Chunk, ChunkId, TimeColumn};

use super::blueprint::{EXPERIMENT_FAULTS, EXPERIMENT_HEALTH, EXPERIMENT_SCATTER};
use super::frames::{ExperimentFrames, PlotFrame};
use super::{TASK_TIMELINE, VizError, static_chunk, vital_colour};
use crate::analysis::Analysis;

/// One run as the experiment view draws it.
pub struct RunView<'a> {
    /// Its name (label and file), for the cases the label does not name it.
    pub name: String,
    /// Its label (the experiment's degradation level): its name in the legend.
    pub label: String,
    /// The index of its label among the experiment's labels (its colour).
    pub label_index: usize,
    /// Its analysis.
    pub analysis: &'a Analysis,
    /// Its fault windows, seconds since t_s.
    pub windows: Option<&'a [(f64, f64)]>,
}

/// The entity of run `k`'s health.
pub fn health_path(k: usize) -> String {
    format!("{EXPERIMENT_HEALTH}/run_{k:03}")
}

fn scalar_chunk(path: &str, times_s: &[f64], values: Vec<f64>) -> Result<Chunk, VizError> {
    let err = |e: &dyn std::fmt::Display| VizError::Chunk { path: path.to_owned(), reason: e.to_string() };
    let times: Vec<i64> = times_s.iter().map(|t| (t * 1e9).round() as i64).collect();
    let time = TimeColumn::new_duration_nanos(TASK_TIMELINE, times);
    let timelines: IntMap<_, _> = std::iter::once((*time.timeline().name(), time)).collect();
    let columns = rerun::Scalars::new(values).columns_of_unit_batches().map_err(|e| err(&e))?;
    Chunk::from_auto_row_ids(ChunkId::new(), EntityPath::from(path), timelines, columns.collect())
        .map_err(|e| err(&e))
}

impl RunView<'_> {
    /// The run's name in the legends: its label, or its name without one.
    fn legend(&self) -> &str {
        if self.label.is_empty() { &self.name } else { &self.label }
    }
}

fn colour(label_index: usize) -> rerun::Color {
    let [r, g, b] = vital_colour(label_index);
    rerun::Color::from_rgb(r, g, b)
}

/// The height at which run `k`'s fault windows are drawn: just above the health's 0, stacked a
/// little apart so that overlapping windows of two runs both show.
fn fault_level(k: usize) -> f64 {
    0.05 + 0.03 * k as f64
}

/// T_comp of a run that reached its goal: where its point stands on the scatter (a run that did
/// not stands at its end, as a cross).
fn t_comp_reached(summary: &crate::analysis::Summary) -> Option<f64> {
    summary.t_comp_s.filter(|_| summary.reached_goal)
}

/// The frames of the experiment's plots, from the points [`chunks`] draws; `None` when no run
/// has a health.
pub fn frames(runs: &[RunView<'_>], alarm_below: f64) -> Option<ExperimentFrames> {
    let mut longest_s: f64 = 0.0;
    let mut health = Vec::new();
    let mut scatter = Vec::new();
    let mut labels: Vec<&str> = Vec::new();
    for (k, run) in runs.iter().enumerate() {
        let a = run.analysis;
        let ticks = a.ticks();
        longest_s = longest_s.max(ticks.time_s(a.len().saturating_sub(1)));
        health.extend(a.health().iter().enumerate().filter_map(|(i, h)| Some((ticks.time_s(i), (*h)?))));
        for (start, end) in run.windows.unwrap_or_default() {
            health.extend([(*start, fault_level(k)), (*end, fault_level(k))]);
        }
        let summary = a.summary();
        let at_s = t_comp_reached(&summary).unwrap_or(summary.duration_s);
        scatter.extend(summary.average_health.map(|h| (at_s, h)));
        if !labels.contains(&run.legend()) {
            labels.push(run.legend());
        }
    }
    if health.is_empty() {
        return None;
    }
    health.extend([(0.0, alarm_below), (longest_s, alarm_below)]);
    // The legend of the health: a line per label, the alarm level, and a fault entry per label
    // with windows.
    let faulty = runs.iter().filter(|r| r.windows.is_some_and(|w| !w.is_empty())).count().min(labels.len());
    let health = PlotFrame::around(health)?.with_margins(labels.len() + 1 + faulty, 0.07);
    let scatter = PlotFrame::around(scatter).map_or(health, |f| f.with_margins(2 * labels.len(), 0.07));
    Some(ExperimentFrames { health, scatter })
}

/// Every experiment entity, as (entity path, chunk) pairs: the data and the static style of
/// each. `alarm_below` is the health's alarm level.
pub fn chunks(runs: &[RunView<'_>], alarm_below: f64) -> Result<Vec<(String, Chunk)>, VizError> {
    let mut out = Vec::new();
    let mut push = |path: String, chunk: Chunk| out.push((path, chunk));
    let mut longest_s: f64 = 0.0;
    for (k, run) in runs.iter().enumerate() {
        let a = run.analysis;
        let ticks = a.ticks();
        longest_s = longest_s.max(ticks.time_s(a.len().saturating_sub(1)));
        let (times, values): (Vec<f64>, Vec<f64>) =
            a.health().iter().enumerate().filter_map(|(i, h)| Some((ticks.time_s(i), (*h)?))).unzip();
        let path = health_path(k);
        let style =
            rerun::SeriesLines::new().with_names([run.legend()]).with_colors([colour(run.label_index)]);
        push(path.clone(), static_chunk(&path, &style)?);
        push(path.clone(), scalar_chunk(&path, &times, values)?);

        let summary = a.summary();
        let scatter = format!("{EXPERIMENT_SCATTER}/run_{k:03}");
        let (at_s, marker, name) = match t_comp_reached(&summary) {
            Some(t) => (t, rerun::components::MarkerShape::Circle, run.legend().to_owned()),
            None => (
                summary.duration_s,
                rerun::components::MarkerShape::Cross,
                format!("{} (not reached)", run.legend()),
            ),
        };
        let style = rerun::SeriesPoints::new()
            .with_names([name])
            .with_colors([colour(run.label_index)])
            .with_markers([marker])
            .with_marker_sizes([6.0f32]);
        push(scatter.clone(), static_chunk(&scatter, &style)?);
        if let Some(h) = summary.average_health {
            push(scatter.clone(), scalar_chunk(&scatter, &[at_s], vec![h])?);
        }

        for (w, (start, end)) in run.windows.unwrap_or_default().iter().enumerate() {
            let path = format!("{EXPERIMENT_FAULTS}/run_{k:03}/window_{w}");
            let level = fault_level(k);
            let style = rerun::SeriesLines::new()
                .with_names([format!("fault · {}", run.legend())])
                .with_colors([colour(run.label_index)])
                .with_widths([4.0f32]);
            push(path.clone(), static_chunk(&path, &style)?);
            push(path.clone(), scalar_chunk(&path, &[*start, *end], vec![level, level])?);
        }
    }
    let alarm = format!("{EXPERIMENT_HEALTH}/alarm");
    let style = rerun::SeriesLines::new()
        .with_names(["alarm level"])
        .with_colors([rerun::Color::from_rgb(220, 40, 40)])
        .with_widths([1.0f32]);
    push(alarm.clone(), static_chunk(&alarm, &style)?);
    push(alarm.clone(), scalar_chunk(&alarm, &[0.0, longest_s], vec![alarm_below, alarm_below])?);
    Ok(out)
}
