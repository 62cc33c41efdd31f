//! The layout the viewer opens with, made from what the analysis holds so that a saved `.rrd`
//! opens useful without dragging: the health on top, one row per observed vital with its
//! signal, event and P, a one-line row saying why for each unobserved vital, and the 2-D world
//! view framed on the robot's path and goals. With several runs (the experiment window) a tab
//! in front holds the experiment: every run's health on task time, the average health against
//! T_comp, and the fault windows.
//!
//! The world view's framing is a view property (`VisualBounds2D`) that the SDK's
//! `Spatial2DView` builder does not expose in 0.36 (only `GraphView` has `with_visual_bounds`).
//! [`Layout::send`] therefore makes the SDK's blueprint, finds the one 2-D view in its messages
//! (the view whose class is `2D`; the SDK keeps view ids private) and logs that one property
//! into the same blueprint store at that view's path. Hand-written because no public API does
//! it; [`Layout::blueprint_messages`] is tested to carry the bounds, so a changed SDK fails a
//! test rather than the user's view.
//!
//! Over 600 lines with its tests, which read the blueprint's messages back through the
//! private lookups of its views.

use rerun::blueprint::components::PanelState;
use rerun::blueprint::{
    Blueprint, BlueprintActivation, BlueprintPanel, ContainerLike, Horizontal, SelectionPanel, Spatial2DView,
    Tabs, TextDocumentView, TextLogView, TimePanel, TimeSeriesView, Vertical,
};
use rerun::external::re_log_types::StoreId;
use rerun::external::re_log_types::{BlueprintActivationCommand, LogMsg};
use rerun::external::re_sdk_types::blueprint::archetypes::{
    PlotLegend, ScalarAxis, TimeAxis, VisualBounds2D,
};
use rerun::external::re_sdk_types::blueprint::components::{Corner2D, LinkAxis};
use rerun::{RecordingStream, RecordingStreamBuilder};

use super::frames::{Frames, PlotFrame};
use super::{VizError, previous_path, vital_path};
use crate::analysis::{Analysis, Observability};
use crate::vitals::{Stage, registry};

/// A rectangle of the world, metres: `[x_min, x_max]` × `[y_min, y_max]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// Left and right edges, m.
    pub x_m: [f64; 2],
    /// Bottom and top edges, m.
    pub y_m: [f64; 2],
}

impl Bounds {
    /// The smallest rectangle around `points`, `None` when there are none (or none finite).
    pub fn around(points: impl IntoIterator<Item = [f64; 2]>) -> Option<Self> {
        let mut b: Option<Bounds> = None;
        for [x, y] in points.into_iter().filter(|p| p[0].is_finite() && p[1].is_finite()) {
            b = Some(match b {
                None => Bounds { x_m: [x, x], y_m: [y, y] },
                Some(b) => Bounds {
                    x_m: [b.x_m[0].min(x), b.x_m[1].max(x)],
                    y_m: [b.y_m[0].min(y), b.y_m[1].max(y)],
                },
            });
        }
        b
    }

    /// The union of two rectangles.
    pub fn union(self, other: Self) -> Self {
        Bounds {
            x_m: [self.x_m[0].min(other.x_m[0]), self.x_m[1].max(other.x_m[1])],
            y_m: [self.y_m[0].min(other.y_m[0]), self.y_m[1].max(other.y_m[1])],
        }
    }

    /// Grown by `fraction` of its larger side on every edge, and by at least `min_m`, so that a
    /// straight path or a robot that never moved still gets a view around it.
    pub fn with_margin(self, fraction: f64, min_m: f64) -> Self {
        let side = (self.x_m[1] - self.x_m[0]).max(self.y_m[1] - self.y_m[0]);
        let m = (side * fraction).max(min_m);
        Bounds { x_m: [self.x_m[0] - m, self.x_m[1] + m], y_m: [self.y_m[0] - m, self.y_m[1] + m] }
    }
}

/// The world an analysis shows: its fused and raw paths and its goals, with a margin of 10 %
/// (at least 1 m). The scans are left out on purpose: a noisy laser's far returns would frame
/// the view on the noise instead of the robot.
pub fn world_bounds(analysis: &Analysis) -> Option<Bounds> {
    let ticks = analysis.ticks();
    let n = analysis.len();
    let poses = ticks.ekf.iter().take(n).chain(ticks.raw.iter().take(n)).flatten().map(|p| [p.x, p.y]);
    let goals = ticks.goal.iter().take(n).flatten().copied();
    Bounds::around(poses.chain(goals)).map(|b| b.with_margin(0.1, 1.0))
}

/// What the layout is made from.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Layout {
    /// Vitals the recording cannot observe, with why: each gets one line instead of three plots.
    pub unobserved: Vec<(String, String)>,
    /// The world view's frame; `None` leaves it to the viewer.
    pub world: Option<Bounds>,
    /// Whether to put the experiment tab in front of the run's view.
    pub experiment: bool,
    /// What the framed plots open on (the run's health, the experiment's two); each `None`
    /// leaves that plot to the viewer.
    pub frames: Frames,
}

/// The names of the experiment tab's plots: how [`Layout::send`] finds them in the blueprint.
pub const EXPERIMENT_HEALTH_VIEW: &str = "every run's health (task time)";
/// The scatter of average health against T_comp.
pub const EXPERIMENT_SCATTER_VIEW: &str = "average health at T_comp";
/// The run's health plot.
pub const RUN_HEALTH_VIEW: &str = "health";

/// The run view's top row, left to right: the health, the world, the adverse events (with the
/// profile in a tab behind them). The world takes the widest share: with the tuning panel beside
/// it ([`PANEL_WIDTH_PX`]), in a 1600 px window it is more than a third of the window's width.
pub const TOP_ROW_SHARES: [f32; 3] = [0.85, 1.45, 0.4];

/// The top row's share of the run view's height, against 1 for each vital's row: the health's
/// legend and the world need the height.
pub const TOP_ROW_HEIGHT: f32 = 3.2;

/// The tuning window's panel as wide as its widest row makes it, px: measured under Xvfb at
/// 1600×900 on an experiment of 24 runs (it opens at 380 and grows to its content).
pub const PANEL_WIDTH_PX: f32 = 530.0;

/// Where a layout went: the blueprint store and the blueprint paths of the views a later
/// [`reframe_messages`] frames again.
#[derive(Debug, Clone)]
pub struct Sent {
    /// The blueprint store the layout was logged to.
    pub blueprint: StoreId,
    /// The run's health plot (`view/<uuid>`).
    pub run_health_view: Option<String>,
    /// The experiment's health plot (`view/<uuid>`), with an experiment tab.
    pub health_view: Option<String>,
    /// The experiment's scatter plot.
    pub scatter_view: Option<String>,
}

/// The entity of the line that says why vital `id` is unobserved.
pub fn unobserved_path(id: &str) -> String {
    format!("vitals/{id}/unobserved")
}

/// The experiment's entities, on the task-time timeline (see `viz::experiment`).
pub const EXPERIMENT_HEALTH: &str = "experiment/health";
/// The average health of each run at its T_comp.
pub const EXPERIMENT_SCATTER: &str = "experiment/average_health";
/// The fault windows.
pub const EXPERIMENT_FAULTS: &str = "experiment/faults";

impl Layout {
    /// The layout for one analysis, its health plot framed on it.
    pub fn of(analysis: &Analysis) -> Self {
        let mut layout = Self::of_runs(std::slice::from_ref(analysis), false);
        layout.frames.run_health = super::frames::run_health(analysis);
        layout
    }

    /// The layout for several runs: a vital collapses when no run observes it (its reason is the
    /// first run's), and the world frames every run's path. No plot is framed: the caller knows
    /// which run is shown.
    pub fn of_runs<'a>(runs: impl IntoIterator<Item = &'a Analysis> + Clone, experiment: bool) -> Self {
        let unobserved = registry()
            .iter()
            .enumerate()
            .filter_map(|(i, v)| {
                let mut why = None;
                for a in runs.clone() {
                    match a.observability(i) {
                        Observability::Observed => return None,
                        Observability::Unobserved(w) => {
                            why.get_or_insert_with(|| w.clone());
                        }
                    }
                }
                Some((v.id().to_owned(), why?))
            })
            .collect();
        let world = runs.into_iter().filter_map(world_bounds).reduce(Bounds::union);
        Layout { unobserved, world, experiment, frames: Frames::default() }
    }

    fn is_unobserved(&self, id: &str) -> bool {
        self.unobserved.iter().any(|(v, _)| v == id)
    }

    /// The run's view: on top the health, the world and the adverse events side by side (the
    /// world the widest, [`TOP_ROW_SHARES`]), so that the path is seen at a useful size beside
    /// the numbers it explains; below, one row per vital.
    fn run_view(&self) -> ContainerLike {
        let health = TimeSeriesView::new(RUN_HEALTH_VIEW).with_origin("/").with_contents([
            "+ health/health",
            "+ health/health_previous",
            "+ health/alarm",
            "+ health/alarm_p_above",
            "+ health/adverse_markers",
            "+ health/p_suffering",
        ]);
        let world = Spatial2DView::new("world").with_origin("/world");
        let side = Tabs::new([
            ContainerLike::from(TextLogView::new("adverse events").with_origin("/health/adverse_events")),
            TextDocumentView::new("profile").with_origin("/profile").into(),
        ]);
        let top = Horizontal::new([ContainerLike::from(health), world.into(), side.into()])
            .with_column_shares(TOP_ROW_SHARES);
        let mut rows: Vec<ContainerLike> = vec![top.into()];
        // An unobserved vital's one line gets a third of a vital's row.
        let mut shares = vec![TOP_ROW_HEIGHT];
        for vital in registry() {
            if self.is_unobserved(vital.id()) {
                let path = unobserved_path(vital.id());
                rows.push(
                    TextDocumentView::new(format!("{} (unobserved)", vital.id()))
                        .with_origin(path.as_str())
                        .into(),
                );
                shares.push(0.36);
                continue;
            }
            let views: Vec<ContainerLike> = Stage::ALL
                .iter()
                .map(|stage| {
                    let path = vital_path(vital.id(), *stage);
                    TimeSeriesView::new(format!("{} {}", vital.id(), stage.name()))
                        .with_origin("/")
                        .with_contents([format!("+ {path}"), format!("+ {}", previous_path(&path))])
                        .into()
                })
                .collect();
            rows.push(Horizontal::new(views).with_name(vital.name()).into());
            shares.push(1.0);
        }
        Vertical::new(rows).with_row_shares(shares).with_name("run").into()
    }

    /// The experiment's view: every run's health above, the average health against T_comp below.
    fn experiment_view() -> ContainerLike {
        let health = TimeSeriesView::new(EXPERIMENT_HEALTH_VIEW)
            .with_origin("/")
            .with_contents([format!("+ {EXPERIMENT_HEALTH}/**"), format!("+ {EXPERIMENT_FAULTS}/**")]);
        let scatter = TimeSeriesView::new(EXPERIMENT_SCATTER_VIEW)
            .with_origin("/")
            .with_contents([format!("+ {EXPERIMENT_SCATTER}/**")]);
        Vertical::new([ContainerLike::from(health), scatter.into()])
            .with_row_shares([1.6, 1.0])
            .with_name("experiment")
            .into()
    }

    /// The SDK blueprint.
    fn build(&self) -> Blueprint {
        let run = self.run_view();
        let root: ContainerLike = if self.experiment {
            Tabs::new([Self::experiment_view(), run]).with_name("robot-vitals").into()
        } else {
            run
        };
        let timeline = if self.experiment { super::TASK_TIMELINE } else { super::TIMELINE };
        Blueprint::new(root)
            .with_auto_views(false)
            .with_auto_layout(false)
            // The plots need the width; the panels are one click away.
            .with_blueprint_panel(BlueprintPanel::new().with_state(PanelState::Collapsed))
            .with_selection_panel(SelectionPanel::new().with_state(PanelState::Collapsed))
            .with_time_panel(TimePanel::new().with_state(PanelState::Collapsed).with_timeline(timeline))
    }

    /// The blueprint's messages, the world's frame included, and the command that activates it.
    pub fn blueprint_messages(
        &self,
        activation: BlueprintActivation,
    ) -> Result<(Vec<LogMsg>, BlueprintActivationCommand), VizError> {
        self.made(activation).map(|(messages, command, _)| (messages, command))
    }

    /// [`Layout::blueprint_messages`], with where they put the views they frame.
    fn made(
        &self,
        activation: BlueprintActivation,
    ) -> Result<(Vec<LogMsg>, BlueprintActivationCommand, Sent), VizError> {
        let stream = |e: &dyn std::fmt::Display| VizError::Stream(e.to_string());
        let blueprint = self.build();
        let (capture, storage) = RecordingStreamBuilder::new(APP_ID).memory().map_err(|e| stream(&e))?;
        blueprint.send(&capture, activation).map_err(|e| stream(&e))?;
        capture.flush_blocking().map_err(|e| stream(&e))?;
        let mut messages = storage.take();
        let command = messages
            .iter()
            .find_map(|m| match m {
                LogMsg::BlueprintActivationCommand(c) => Some(c.clone()),
                _ => None,
            })
            .ok_or_else(|| VizError::Stream("the SDK sent a blueprint without its activation".into()))?;
        messages.retain(|m| {
            m.store_id() == &command.blueprint_id && !matches!(m, LogMsg::BlueprintActivationCommand(_))
        });
        let sent = self.sent(&messages, &command);
        if let Some(bounds) = self.world {
            let id = world_view_path(&messages)
                .ok_or_else(|| VizError::Stream("the SDK's blueprint has no 2-D view to frame".into()))?;
            let range = rerun::datatypes::Range2D {
                x_range: rerun::datatypes::Range1D([bounds.x_m[0], bounds.x_m[1]]),
                y_range: rerun::datatypes::Range1D([bounds.y_m[0], bounds.y_m[1]]),
            };
            let bounds = VisualBounds2D::new(range);
            messages
                .extend(blueprint_properties(&sent, |rec| rec.log(format!("{id}/VisualBounds2D"), &bounds))?);
        }
        messages.extend(reframe_messages(&sent, &self.frames)?);
        messages.extend(hidden_legends(&sent, &messages)?);
        Ok((messages, command, sent))
    }

    /// Where `messages` (this layout's blueprint) put the views [`reframe_messages`] frames.
    fn sent(&self, messages: &[LogMsg], command: &BlueprintActivationCommand) -> Sent {
        Sent {
            blueprint: command.blueprint_id.clone(),
            run_health_view: view_path(messages, "TimeSeries", RUN_HEALTH_VIEW),
            health_view: self
                .experiment
                .then(|| view_path(messages, "TimeSeries", EXPERIMENT_HEALTH_VIEW))
                .flatten(),
            scatter_view: self
                .experiment
                .then(|| view_path(messages, "TimeSeries", EXPERIMENT_SCATTER_VIEW))
                .flatten(),
        }
    }

    /// Sends the layout to `rec`, active and as the default; where it went, for
    /// [`reframe_messages`].
    pub fn send(&self, rec: &RecordingStream) -> Result<Sent, VizError> {
        let (messages, command, sent) =
            self.made(BlueprintActivation { make_active: true, make_default: true })?;
        rec.send_blueprint(messages, command);
        Ok(sent)
    }
}

/// Properties logged by `log` into the blueprint store of `sent`, as messages for it.
fn blueprint_properties(
    sent: &Sent,
    log: impl FnOnce(&RecordingStream) -> Result<(), rerun::RecordingStreamError>,
) -> Result<Vec<LogMsg>, VizError> {
    let stream = |e: &dyn std::fmt::Display| VizError::Stream(e.to_string());
    let (extra, storage) = RecordingStreamBuilder::new(APP_ID)
        .recording_id(sent.blueprint.recording_id().clone())
        .blueprint()
        .memory()
        .map_err(|e| stream(&e))?;
    extra.set_time_sequence("blueprint", 0);
    log(&extra).map_err(|e| stream(&e))?;
    extra.flush_blocking().map_err(|e| stream(&e))?;
    Ok(storage.take().into_iter().filter(|m| matches!(m, LogMsg::ArrowMsg(..))).collect())
}

/// The blueprint messages that frame the plots of `sent` on `frames`: the experiment's plots get
/// their time axis (their own, not linked to the time panel's) and their value axis, the run's
/// health its value axis (its time axis stays the time panel's); each its legend in the top right
/// corner, over the room [`super::frames`] leaves above the data. Logged again when an edit moves
/// the data, so the plots keep holding all of it.
pub fn reframe_messages(sent: &Sent, frames: &Frames) -> Result<Vec<LogMsg>, VizError> {
    blueprint_properties(sent, |rec| {
        if let (Some(view), Some(value)) = (&sent.run_health_view, frames.run_health) {
            rec.log(
                format!("{view}/ScalarAxis"),
                &ScalarAxis::new().with_range(rerun::datatypes::Range1D(value)),
            )?;
            rec.log(format!("{view}/PlotLegend"), &PlotLegend::new().with_corner(Corner2D::RightTop))?;
        }
        let Some(experiment) = frames.experiment else { return Ok(()) };
        for (view, frame) in
            [(&sent.health_view, experiment.health), (&sent.scatter_view, experiment.scatter)]
        {
            if let Some(view) = view {
                log_frame(rec, view, &frame)?;
            }
        }
        Ok(())
    })
}

/// The vitals' plots without their legends: each plot's title names its one series (the faint
/// previous run beside it is named on hover), and a legend would cover a third of a small plot.
fn hidden_legends(sent: &Sent, messages: &[LogMsg]) -> Result<Vec<LogMsg>, VizError> {
    let views: Vec<String> = registry()
        .iter()
        .flat_map(|v| Stage::ALL.iter().map(move |s| format!("{} {}", v.id(), s.name())))
        .filter_map(|name| view_path(messages, "TimeSeries", &name))
        .collect();
    blueprint_properties(sent, |rec| {
        for view in &views {
            rec.log(format!("{view}/PlotLegend"), &PlotLegend::new().with_visible(false))?;
        }
        Ok(())
    })
}

/// One experiment plot's frame as its view properties.
fn log_frame(
    rec: &RecordingStream,
    view: &str,
    frame: &PlotFrame,
) -> Result<(), rerun::RecordingStreamError> {
    let ns = |s: f64| rerun::datatypes::TimeInt((s * 1e9).round() as i64);
    let range = rerun::datatypes::TimeRange {
        start: rerun::datatypes::TimeRangeBoundary::Absolute(ns(frame.time_s[0])),
        end: rerun::datatypes::TimeRangeBoundary::Absolute(ns(frame.time_s[1])),
    };
    rec.log(
        format!("{view}/TimeAxis"),
        &TimeAxis::new().with_link(LinkAxis::Independent).with_view_range(range),
    )?;
    rec.log(
        format!("{view}/ScalarAxis"),
        &ScalarAxis::new().with_range(rerun::datatypes::Range1D(frame.value)),
    )?;
    rec.log(
        format!("{view}/PlotLegend"),
        &PlotLegend::new().with_corner(Corner2D::RightTop).with_visible(true),
    )
}

/// The application id every stream of this tool uses.
pub const APP_ID: &str = "robot_vitals";

/// The blueprint path (`view/<uuid>`) of the one view of class `2D` in `messages`.
fn world_view_path(messages: &[LogMsg]) -> Option<String> {
    view_path_where(messages, |class, _| class == "2D")
}

/// The blueprint path of the view of class `class` named `name` in `messages`.
fn view_path(messages: &[LogMsg], class: &str, name: &str) -> Option<String> {
    view_path_where(messages, |c, n| c == class && n == Some(name))
}

/// The blueprint path of the first view whose class and display name `pick` takes. A view's
/// class and name are logged in one chunk at its path.
fn view_path_where(messages: &[LogMsg], pick: impl Fn(&str, Option<&str>) -> bool) -> Option<String> {
    let class = rerun::ComponentIdentifier::from("ViewBlueprint:class_identifier");
    let name = rerun::ComponentIdentifier::from("ViewBlueprint:display_name");
    messages.iter().find_map(|m| {
        let LogMsg::ArrowMsg(_, arrow) = m else { return None };
        let chunk = rerun::log::Chunk::from_arrow_msg(arrow).ok()?;
        let path = chunk.entity_path();
        let is_view = path.len() == 2 && path.iter().next().is_some_and(|p| p.unescaped_str() == "view");
        let classes: Vec<String> =
            chunk.iter_slices::<String>(class).flatten().map(|s| s.to_string()).collect();
        let names: Vec<String> = chunk.iter_slices::<String>(name).flatten().map(|s| s.to_string()).collect();
        let picked = classes.iter().any(|c| pick(c, names.first().map(String::as_str)));
        (is_view && picked).then(|| path.to_string().trim_start_matches('/').to_owned())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chunks(messages: &[LogMsg]) -> Vec<rerun::log::Chunk> {
        messages
            .iter()
            .filter_map(|m| match m {
                LogMsg::ArrowMsg(_, a) => rerun::log::Chunk::from_arrow_msg(a).ok(),
                _ => None,
            })
            .collect()
    }

    fn texts(chunks: &[rerun::log::Chunk], component: &'static str) -> Vec<String> {
        let id = rerun::ComponentIdentifier::from(component);
        chunks.iter().flat_map(|c| c.iter_slices::<String>(id).flatten().map(|s| s.to_string())).collect()
    }

    #[test]
    fn the_world_view_is_framed_on_the_bounds_and_unobserved_vitals_take_one_line() {
        let layout = Layout {
            unobserved: vec![("laser_noise".into(), "scan: no topic mapped".into())],
            world: Some(Bounds { x_m: [-1.5, 21.5], y_m: [-3.0, 4.0] }),
            experiment: false,
            frames: Frames::default(),
        };
        let (messages, command) =
            layout.blueprint_messages(BlueprintActivation { make_active: true, make_default: true }).unwrap();
        assert!(messages.iter().all(|m| m.store_id() == &command.blueprint_id));
        let all = chunks(&messages);
        // The bounds sit under the 2-D view's own blueprint path.
        let world = world_view_path(&messages).expect("a 2-D view");
        let bounds = all
            .iter()
            .find(|c| {
                c.entity_path().to_string().trim_start_matches('/') == format!("{world}/VisualBounds2D")
            })
            .expect("the world view's bounds");
        let component = rerun::ComponentIdentifier::from("VisualBounds2D:range");
        type Range = rerun::external::re_sdk_types::blueprint::components::VisualBounds2D;
        let range = bounds.component_batch::<Range>(component, 0).expect("range column").expect("decode")[0];
        assert_eq!(range.0.x_range.0, [-1.5, 21.5]);
        assert_eq!(range.0.y_range.0, [-3.0, 4.0]);
        // Views by name: laser noise has its one line and none of its three plots.
        let names = texts(&all, "ViewBlueprint:display_name");
        assert!(names.iter().any(|n| n == "laser_noise (unobserved)"), "{names:?}");
        assert!(
            !names.iter().any(|n| n.starts_with("laser_noise ") && !n.ends_with("(unobserved)")),
            "{names:?}"
        );
        assert!(names.iter().any(|n| n == "velocity p_suffering"), "{names:?}");
        assert!(!names.iter().any(|n| n.starts_with("every run")), "no experiment tab for one run");

        let experiment = Layout { experiment: true, ..layout };
        let (messages, _) = experiment.blueprint_messages(BlueprintActivation::default()).unwrap();
        let names = texts(&chunks(&messages), "ViewBlueprint:display_name");
        assert!(names.iter().any(|n| n.starts_with("every run's health")), "{names:?}");
        assert!(names.iter().any(|n| n.starts_with("average health at T_comp")), "{names:?}");
    }

    #[test]
    fn the_experiment_plots_get_their_frames_their_own_time_axis_and_the_legend_top_right() {
        let frames = crate::viz::frames::ExperimentFrames {
            health: PlotFrame { time_s: [-3.0, 250.0], value: [-1.7, 0.4] },
            scatter: PlotFrame { time_s: [40.0, 260.0], value: [-1.6, -0.5] },
        };
        let layout = Layout {
            experiment: true,
            frames: Frames { run_health: None, experiment: Some(frames) },
            ..Layout::default()
        };
        let (messages, _) = layout.blueprint_messages(BlueprintActivation::default()).unwrap();
        let all = chunks(&messages);
        for (name, frame) in
            [(EXPERIMENT_HEALTH_VIEW, frames.health), (EXPERIMENT_SCATTER_VIEW, frames.scatter)]
        {
            let view = view_path(&messages, "TimeSeries", name).expect(name);
            let at = |property: &str| {
                all.iter()
                    .find(|c| {
                        c.entity_path().to_string().trim_start_matches('/') == format!("{view}/{property}")
                    })
                    .unwrap_or_else(|| panic!("{name}: no {property}"))
            };
            type Range = rerun::external::re_sdk_types::components::Range1D;
            let range = at("ScalarAxis")
                .component_batch::<Range>(ScalarAxis::descriptor_range().component, 0)
                .expect("range column")
                .expect("decode")[0];
            assert_eq!(range.0.0, frame.value, "{name}");
            type Time = rerun::external::re_sdk_types::blueprint::components::TimeRange;
            let time = at("TimeAxis")
                .component_batch::<Time>(TimeAxis::descriptor_view_range().component, 0)
                .expect("view range column")
                .expect("decode")[0];
            let ns = |s: f64| {
                rerun::datatypes::TimeRangeBoundary::Absolute(rerun::datatypes::TimeInt((s * 1e9) as i64))
            };
            assert_eq!((time.0.start, time.0.end), (ns(frame.time_s[0]), ns(frame.time_s[1])), "{name}");
            type Link = rerun::external::re_sdk_types::blueprint::components::LinkAxis;
            let link = at("TimeAxis")
                .component_batch::<Link>(TimeAxis::descriptor_link().component, 0)
                .expect("link column")
                .expect("decode")[0];
            assert_eq!(link, LinkAxis::Independent, "{name}: a linked axis would ignore the range");
            type Corner = rerun::external::re_sdk_types::blueprint::components::Corner2D;
            let corner = at("PlotLegend")
                .component_batch::<Corner>(PlotLegend::descriptor_corner().component, 0)
                .expect("corner column")
                .expect("decode")[0];
            assert_eq!(corner, Corner2D::RightTop, "{name}");
        }
    }

    #[test]
    fn the_world_is_beside_the_health_on_top_and_wider_than_a_third_of_a_1600_px_window() {
        let layout =
            Layout { world: Some(Bounds { x_m: [0.0, 30.0], y_m: [-2.0, 2.0] }), ..Layout::default() };
        let (messages, _) = layout.blueprint_messages(BlueprintActivation::default()).unwrap();
        let all = chunks(&messages);
        // The container that holds the world view lists it with the health and the events, in
        // that order, with the top row's shares.
        let world = world_view_path(&messages).expect("a 2-D view");
        let contents = rerun::ComponentIdentifier::from("ContainerBlueprint:contents");
        let shares = rerun::ComponentIdentifier::from("ContainerBlueprint:col_shares");
        let top = all
            .iter()
            .find(|c| c.iter_slices::<String>(contents).flatten().any(|s| s.trim_start_matches('/') == world))
            .expect("the world's container");
        let children: Vec<String> = top
            .iter_slices::<String>(contents)
            .flatten()
            .map(|s| s.trim_start_matches('/').to_owned())
            .collect();
        assert_eq!(children.len(), 3, "{children:?}");
        assert_eq!(children[1], world, "the world between the health and the events: {children:?}");
        let got: Vec<f32> = top.iter_slices::<f32>(shares).flatten().copied().collect();
        assert_eq!(got, TOP_ROW_SHARES.to_vec());
        // The viewer's width beside the panel as wide as it grows, in a 1600 px window.
        let fraction = TOP_ROW_SHARES[1] / TOP_ROW_SHARES.iter().sum::<f32>();
        assert!(
            fraction * (1600.0 - PANEL_WIDTH_PX) >= 1600.0 / 3.0,
            "the world is {fraction} of the viewer"
        );
    }

    #[test]
    fn bounds_take_every_finite_point_and_a_margin_of_at_least_a_metre() {
        let b = Bounds::around([[0.0, 0.0], [10.0, 2.0], [f64::NAN, 5.0]]).unwrap();
        assert_eq!(b, Bounds { x_m: [0.0, 10.0], y_m: [0.0, 2.0] });
        assert_eq!(b.with_margin(0.1, 1.0), Bounds { x_m: [-1.0, 11.0], y_m: [-1.0, 3.0] });
        let still = Bounds::around([[3.0, 4.0]]).unwrap().with_margin(0.1, 1.0);
        assert_eq!(still, Bounds { x_m: [2.0, 4.0], y_m: [3.0, 5.0] });
        assert!(Bounds::around(std::iter::empty()).is_none());
    }
}
