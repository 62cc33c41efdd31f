//! The default layout: the health on top, one row per vital with its signal, event and P, and
//! the 2-D world view beside them, so that a saved `.rrd` opens useful without dragging.

use rerun::blueprint::components::PanelState;
use rerun::blueprint::{
    Blueprint, BlueprintPanel, ContainerLike, Horizontal, SelectionPanel, Spatial2DView, Tabs,
    TextDocumentView, TextLogView, TimePanel, TimeSeriesView, Vertical,
};

use super::{previous_path, vital_path};
use crate::vitals::{Stage, registry};

/// The blueprint for an analysis.
pub fn default_blueprint() -> Blueprint {
    let health = TimeSeriesView::new("health").with_origin("/").with_contents([
        "+ health/health",
        "+ health/health_previous",
        "+ health/alarm",
        "+ health/alarm_p_above",
        "+ health/adverse_markers",
        "+ health/p_suffering",
    ]);
    let mut rows: Vec<ContainerLike> = vec![health.into()];
    for vital in registry() {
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
    }
    // The health gets a little more height than each vital's row.
    let shares: Vec<f32> = std::iter::once(1.6).chain(std::iter::repeat_n(1.0, registry().len())).collect();
    let plots = Vertical::new(rows).with_row_shares(shares);
    let world = Spatial2DView::new("world").with_origin("/world");
    let side = Tabs::new([
        ContainerLike::from(world),
        TextLogView::new("adverse events").with_origin("/health/adverse_events").into(),
        TextDocumentView::new("profile").with_origin("/profile").into(),
    ]);
    Blueprint::new(Horizontal::new([ContainerLike::from(plots), side.into()]).with_column_shares([2.2, 1.0]))
        .with_auto_views(false)
        .with_auto_layout(false)
        // The plots need the width; the panels are one click away.
        .with_blueprint_panel(BlueprintPanel::new().with_state(PanelState::Collapsed))
        .with_selection_panel(SelectionPanel::new().with_state(PanelState::Collapsed))
        .with_time_panel(TimePanel::new().with_state(PanelState::Collapsed).with_timeline(super::TIMELINE))
}
