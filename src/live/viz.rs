//! `monitor --spawn | --connect-rerun URL | --save out.rrd`: the live analysis drawn to Rerun as
//! `replay` draws a recording's, at the same entity paths and under the same blueprint, a tick
//! at a time as the ticks complete.
//!
//! `replay` sends each series whole ([`crate::viz::series`]); live, each completed tick is logged
//! on [`crate::viz::TIMELINE`] at its log time, one row per series where the value is defined
//! (the same rows), and the fused pose on `world/robot` coloured by the health. The blueprint
//! is sent with the first tick, when which vitals are observed is known.

use std::path::Path;

use rerun::RecordingStream;

use super::engine::Step;
use super::monitor::{LiveSink, SinkError};
use crate::analysis::{Analysis, SeriesKey};
use crate::vitals::{Stage, registry};
use crate::viz::{TASK_TIMELINE, TIMELINE, blueprint, health_colour, series_path};

/// The Rerun stream of a monitor.
pub struct RerunSink {
    rec: RecordingStream,
    layout_sent: bool,
    /// The first tick's log time: the task timeline counts from it, whatever history the
    /// session has let go since (its analysis's tick 0 moves on).
    origin_ns: Option<u64>,
}

impl RerunSink {
    /// The stream the flags ask for: a spawned viewer, a viewer at `connect` (a
    /// `rerun+http://…/proxy` URL), or an `.rrd` file at `save`; `None` when none is asked.
    pub fn open(spawn: bool, connect: Option<&str>, save: Option<&Path>) -> anyhow::Result<Option<Self>> {
        let builder = || rerun::RecordingStreamBuilder::new(blueprint::APP_ID).recording_name("live");
        let rec = if let Some(path) = save {
            builder().save(path)?
        } else if let Some(url) = connect {
            builder().connect_grpc_opts(url)?
        } else if spawn {
            builder().spawn()?
        } else {
            return Ok(None);
        };
        Ok(Some(Self { rec, layout_sent: false, origin_ns: None }))
    }

    /// The stream, for whatever else is to be logged to it.
    pub fn stream(&self) -> &RecordingStream {
        &self.rec
    }
}

/// Every scalar series, as `replay` names them.
fn keys() -> Vec<SeriesKey> {
    let mut out = vec![SeriesKey::Health, SeriesKey::PSuffering];
    for index in 0..registry().len() {
        out.extend(Stage::ALL.map(|stage| SeriesKey::Vital { index, stage }));
    }
    out
}

impl LiveSink for RerunSink {
    fn step(&mut self, analysis: &Analysis, step: &Step) -> Result<(), SinkError> {
        if step.ticks.is_empty() {
            return Ok(());
        }
        if !self.layout_sent {
            blueprint::Layout::of(analysis).send(&self.rec)?;
            self.layout_sent = true;
        }
        let ticks = analysis.ticks();
        let alarm = analysis.profile().health.alarm_below;
        let keys = keys();
        let origin = *self.origin_ns.get_or_insert(ticks.time_ns(step.ticks.start));
        for k in step.ticks.clone() {
            let t = ticks.time_ns(k);
            self.rec.set_timestamp_nanos_since_epoch(TIMELINE, t as i64);
            self.rec.set_duration_secs(TASK_TIMELINE, t.saturating_sub(origin) as f64 / 1e9);
            for key in &keys {
                if let Some(Some(v)) = key.values(analysis).get(k) {
                    self.rec.log(series_path(*key), &rerun::Scalars::single(*v))?;
                }
            }
            if let Some(Some(p)) = ticks.ekf.get(k) {
                let h = analysis.health().get(k).copied().flatten();
                let point = rerun::Points2D::new([(p.x as f32, p.y as f32)])
                    .with_colors([health_colour(h, alarm)])
                    .with_radii([0.25f32]);
                self.rec.log("world/robot", &point)?;
            }
        }
        Ok(())
    }

    fn finish(&mut self, _analysis: &Analysis) -> Result<(), SinkError> {
        Ok(self.rec.flush_blocking()?)
    }
}
