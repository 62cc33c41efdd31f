//! What goes to Rerun: an [`Analysis`] as Rerun chunks on the recording's own time.
//!
//! Every series is one chunk on the `message_log_time` timeline (a timestamp from the MCAP log
//! time, the timeline Rerun's own MCAP importer writes), so a user who also opens the raw
//! recording sees it line up. The entities:
//!
//! - `vitals/<id>/signal`, `vitals/<id>/event`, `vitals/<id>/p_suffering`: each vital's three
//!   stages.
//! - `health/p_suffering`, `health/health`, `health/alarm` (the alarm level, a constant line),
//!   `health/adverse_markers` (a marker at each adverse event), `health/adverse_events` (a
//!   `TextLog`: start, end, lowest health, dominant vital).
//! - `world/ekf/path`, `world/raw_odometry/path`, `world/robot` (the pose, coloured by health),
//!   `world/goal`, `world/scan` (the scan in the world frame, coloured by time).
//! - `profile` (static `TextDocument`: the profile the analysis ran with).
//!
//! [`series`] builds only the time series a [`Changes`] names, which is what the tuning window
//! puts into its viewer after an edit (as chunks, [`Series::to_chunk`]); [`send_all`] sends
//! everything once, each series with one `send_columns` call.

pub mod blueprint;
pub mod experiment;
pub mod frames;

use rerun::external::nohash_hasher::IntMap;
use rerun::log::{Chunk, ChunkId, TimeColumn};
use rerun::{EntityPath, RecordingStream};

use crate::analysis::{Analysis, Changes, SeriesKey};
use crate::recording::RecordingInfo;
use crate::vitals::{Stage, registry};

/// The timeline every series is on, as Rerun's MCAP importer names it.
pub const TIMELINE: &str = "message_log_time";

/// Task time, seconds since t_s (a duration timeline): the experiment window puts every run on
/// it, so that runs recorded on different days share one axis; the selected run's series carry
/// it beside [`TIMELINE`].
pub const TASK_TIMELINE: &str = "task_time";

/// Most scans drawn in the world view; longer recordings draw every n-th, so that an hour at
/// 10 Hz stays a few million points.
pub const MAX_SCANS_DRAWN: usize = 2000;

/// Why something could not be sent to Rerun.
#[derive(Debug, thiserror::Error)]
pub enum VizError {
    /// Building a chunk failed (a bug: the columns did not line up).
    #[error("building the Rerun chunk for {path}: {reason}")]
    Chunk {
        /// The entity.
        path: String,
        /// What the SDK said.
        reason: String,
    },
    /// The recording stream refused.
    #[error("Rerun: {0}")]
    Stream(String),
}

/// The entity path of a vital's stage.
pub fn vital_path(id: &str, stage: Stage) -> String {
    format!("vitals/{id}/{}", stage.name())
}

/// The entity path of a scalar series of the analysis.
pub fn series_path(key: SeriesKey) -> String {
    match key {
        SeriesKey::Vital { index, stage } => {
            let id = registry().get(index).map_or("unknown", |v| v.id());
            vital_path(id, stage)
        }
        SeriesKey::PSuffering => "health/p_suffering".into(),
        SeriesKey::Health => "health/health".into(),
    }
}

/// The entity path under which the tuning window keeps the previous run of a series.
pub fn previous_path(path: &str) -> String {
    format!("{path}_previous")
}

/// The Okabe–Ito colours (told apart with every common colour-vision deficiency), bar black:
/// the first seven vitals take them in registry order.
const PALETTE: [[u8; 3]; 7] = [
    [86, 180, 233],
    [230, 159, 0],
    [0, 158, 115],
    [204, 121, 167],
    [240, 228, 66],
    [0, 114, 178],
    [213, 94, 0],
];

/// The colour of vital `index` (registry order): the palette, then hues a golden angle apart,
/// so that every registered vital has one without a table to extend.
pub fn vital_colour(index: usize) -> [u8; 3] {
    if let Some(c) = PALETTE.get(index) {
        return *c;
    }
    // HSV with s = 0.65, v = 0.9, the hue stepped by the golden angle.
    let h = (index as f64 * 137.507_764) % 360.0 / 60.0;
    let (v, s) = (0.9, 0.65);
    let c = v * s;
    let x = c * (1.0 - (h % 2.0 - 1.0).abs());
    let (r, g, b) = match h as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let byte = |u: f64| ((u + v - c) * 255.0).round().clamp(0.0, 255.0) as u8;
    [byte(r), byte(g), byte(b)]
}

/// One time series on the [`TIMELINE`]: an entity, its times and its component columns.
pub struct Series {
    /// The entity path.
    pub path: String,
    /// Which scalar series of the analysis it is, where it is one.
    pub key: Option<SeriesKey>,
    times_ns: Vec<i64>,
    task_origin_ns: Option<i64>,
    columns: Vec<rerun::SerializedComponentColumn>,
}

impl Series {
    fn new(
        path: &str,
        times_ns: Vec<i64>,
        columns: impl IntoIterator<Item = rerun::SerializedComponentColumn>,
    ) -> Self {
        Self {
            path: path.to_owned(),
            key: None,
            times_ns,
            task_origin_ns: None,
            columns: columns.into_iter().collect(),
        }
    }

    /// The series also on [`TASK_TIMELINE`], its times taken from `origin_ns` (t_s's log time).
    pub fn with_task_time(mut self, origin_ns: u64) -> Self {
        self.task_origin_ns = Some(origin_ns as i64);
        self
    }

    fn time_column(&self) -> TimeColumn {
        TimeColumn::new_timestamp_nanos_since_epoch(TIMELINE, self.times_ns.clone())
    }

    fn time_columns(&self) -> Vec<TimeColumn> {
        let mut out = vec![self.time_column()];
        if let Some(origin) = self.task_origin_ns {
            let task: Vec<i64> = self.times_ns.iter().map(|t| t - origin).collect();
            out.push(TimeColumn::new_duration_nanos(TASK_TIMELINE, task));
        }
        out
    }

    /// The series as one chunk, for a viewer's store.
    pub fn to_chunk(&self) -> Result<Chunk, VizError> {
        let timelines: IntMap<_, _> =
            self.time_columns().into_iter().map(|t| (*t.timeline().name(), t)).collect();
        let components = self.columns.iter().cloned().collect();
        Chunk::from_auto_row_ids(ChunkId::new(), EntityPath::from(self.path.as_str()), timelines, components)
            .map_err(|e| VizError::Chunk { path: self.path.clone(), reason: e.to_string() })
    }

    /// Sends the series with one `send_columns` call.
    pub fn send(self, rec: &RecordingStream) -> Result<(), VizError> {
        let times = self.time_columns();
        rec.send_columns(self.path.as_str(), times, self.columns).map_err(|e| VizError::Stream(e.to_string()))
    }
}

fn static_chunk(path: &str, archetype: &dyn rerun::AsComponents) -> Result<Chunk, VizError> {
    let err = |e: &dyn std::fmt::Display| VizError::Chunk { path: path.to_owned(), reason: e.to_string() };
    Chunk::builder(EntityPath::from(path))
        .with_archetype(rerun::log::RowId::new(), rerun::TimePoint::default(), archetype)
        .build()
        .map_err(|e| err(&e))
}

/// A scalar series: one row per tick where the value is defined.
pub fn scalar_series(analysis: &Analysis, path: &str, values: &[Option<f64>]) -> Result<Series, VizError> {
    let ticks = analysis.ticks();
    let (times, values): (Vec<i64>, Vec<f64>) =
        values.iter().enumerate().filter_map(|(k, v)| Some((ticks.time_ns(k) as i64, (*v)?))).unzip();
    let columns = rerun::Scalars::new(values)
        .columns_of_unit_batches()
        .map_err(|e| VizError::Chunk { path: path.to_owned(), reason: e.to_string() })?;
    Ok(Series::new(path, times, columns))
}

/// The analysis's series `key`, at its entity path.
fn keyed_series(analysis: &Analysis, key: SeriesKey) -> Result<Series, VizError> {
    let mut series = scalar_series(analysis, &series_path(key), key.values(analysis))?;
    series.key = Some(key);
    Ok(series)
}

/// The time series that `changes` says were recomputed (all of them when `None`). When the end
/// of the analysis moved, every series is cut at another tick, so all of them go again.
pub fn series(analysis: &Analysis, changes: Option<&Changes>) -> Result<Vec<Series>, VizError> {
    let mut out = Vec::new();
    let all = changes.is_none_or(|c| c.end);
    for index in 0..registry().len() {
        let first = match changes {
            Some(c) if !all => c.vitals.get(index).copied().flatten(),
            _ => Some(Stage::Signal),
        };
        let Some(first) = first else { continue };
        for stage in Stage::ALL.into_iter().filter(|s| *s as usize >= first as usize) {
            out.push(keyed_series(analysis, SeriesKey::Vital { index, stage })?);
        }
    }
    if all || changes.is_some_and(|c| c.health) {
        out.push(keyed_series(analysis, SeriesKey::PSuffering)?);
        out.push(keyed_series(analysis, SeriesKey::Health)?);
        out.push(robot_series(analysis)?);
    }
    if all || changes.is_some_and(|c| c.events || c.health) {
        out.extend(event_series(analysis)?);
    }
    Ok(out)
}

/// The alarm level as a constant line over the analysed span, and the adverse events as
/// markers on the health plot and lines in a text log.
fn event_series(analysis: &Analysis) -> Result<Vec<Series>, VizError> {
    let ticks = analysis.ticks();
    let alarm = analysis.profile().health.alarm_below;
    let n = analysis.len();
    let mut out = Vec::new();
    let span: Vec<Option<f64>> = (0..n).map(|k| (k == 0 || k + 1 == n).then_some(alarm)).collect();
    out.push(scalar_series(analysis, "health/alarm", &span)?);
    // The second rule's level, on the same plot as P(suffering) and the health.
    let limit = analysis.profile().health.alarm_p_above;
    let span_p: Vec<Option<f64>> = (0..n).map(|k| limit.filter(|_| k == 0 || k + 1 == n)).collect();
    out.push(scalar_series(analysis, "health/alarm_p_above", &span_p)?);
    let events = analysis.adverse_events();
    let marker_values: Vec<Option<f64>> = {
        let mut v = vec![None; n];
        for e in events {
            // A suffering alarm can start where the health is high; the marker sits on it then.
            let at = Some(e.lowest_health).filter(|h| h.is_finite());
            if let Some(slot) = v.get_mut(e.start_tick) {
                *slot = at.or(analysis.health().get(e.start_tick).copied().flatten());
            }
        }
        v
    };
    out.push(scalar_series(analysis, "health/adverse_markers", &marker_values)?);
    let times: Vec<i64> = events.iter().map(|e| ticks.time_ns(e.start_tick) as i64).collect();
    let lines: Vec<String> = events
        .iter()
        .map(|e| {
            format!(
                "adverse event {:.1} s – {:.1} s, lowest health {:.3}, dominant vital {}, alarm {}",
                e.start_s,
                e.end_s,
                e.lowest_health,
                e.dominant_vital.as_deref().unwrap_or("—"),
                e.rules_text()
            )
        })
        .collect();
    let log = rerun::TextLog::update_fields()
        .with_many_text(lines)
        .with_many_level(events.iter().map(|_| rerun::TextLogLevel::WARN))
        .columns_of_unit_batches()
        .map_err(|e| VizError::Chunk { path: "health/adverse_events".into(), reason: e.to_string() })?;
    out.push(Series::new("health/adverse_events", times, log));
    Ok(out)
}

/// Colour for a health value: green when healthy (H near 0), red at or below the alarm.
pub fn health_colour(health: Option<f64>, alarm_below: f64) -> rerun::Color {
    match health {
        None => rerun::Color::from_rgb(150, 150, 150),
        Some(h) => {
            let badness = (h / alarm_below).clamp(0.0, 1.0) as f32;
            let r = (60.0 + 195.0 * badness) as u8;
            let g = (200.0 - 150.0 * badness) as u8;
            rerun::Color::from_rgb(r, g, 60)
        }
    }
}

/// The robot's fused pose per tick, coloured by the health at that tick.
fn robot_series(analysis: &Analysis) -> Result<Series, VizError> {
    let ticks = analysis.ticks();
    let alarm = analysis.profile().health.alarm_below;
    let health = analysis.health();
    let mut times = Vec::new();
    let mut positions = Vec::new();
    let mut colours = Vec::new();
    for (k, (pose, h)) in ticks.ekf.iter().zip(health).enumerate().take(analysis.len()) {
        if let Some(p) = pose {
            times.push(ticks.time_ns(k) as i64);
            positions.push((p.x as f32, p.y as f32));
            colours.push(health_colour(*h, alarm));
        }
    }
    let columns = rerun::Points2D::new(positions)
        .with_colors(colours)
        .with_radii(std::iter::repeat_n(0.25f32, times.len()))
        .columns_of_unit_batches()
        .map_err(|e| VizError::Chunk { path: "world/robot".into(), reason: e.to_string() })?;
    Ok(Series::new("world/robot", times, columns))
}

/// Everything that does not change with the vital constants: series styles, paths, goal, scans,
/// the line that says why each unobserved vital is, and the profile document. With
/// `task_origin_ns` the scans are also on [`TASK_TIMELINE`].
pub fn static_chunks(
    analysis: &Analysis,
    info: &RecordingInfo,
    task_origin_ns: Option<u64>,
) -> Result<Vec<Chunk>, VizError> {
    let mut out = Vec::new();
    for (i, vital) in registry().iter().enumerate() {
        if let crate::analysis::Observability::Unobserved(why) = analysis.observability(i) {
            let text = format!("**{}** is unobserved in {}: {why}", vital.name(), info.name());
            out.push(static_chunk(
                &blueprint::unobserved_path(vital.id()),
                &rerun::TextDocument::from_markdown(text),
            )?);
        }
        let [r, g, b] = vital_colour(i);
        for stage in Stage::ALL {
            let name = format!("{} {}", vital.id(), stage.name());
            let style = rerun::SeriesLines::new()
                .with_names([name.as_str()])
                .with_colors([rerun::Color::from_rgb(r, g, b)]);
            out.push(static_chunk(&vital_path(vital.id(), stage), &style)?);
            let previous = rerun::SeriesLines::new()
                .with_names([format!("{name} (previous)")])
                .with_colors([rerun::Color::from_unmultiplied_rgba(r, g, b, 90)])
                .with_widths([1.0f32]);
            out.push(static_chunk(&previous_path(&vital_path(vital.id(), stage)), &previous)?);
        }
    }
    let style = |name: &str, rgb: [u8; 3], width: f32| {
        rerun::SeriesLines::new()
            .with_names([name])
            .with_colors([rerun::Color::from_rgb(rgb[0], rgb[1], rgb[2])])
            .with_widths([width])
    };
    out.push(static_chunk("health/health", &style("health H", [255, 255, 255], 2.5))?);
    out.push(static_chunk("health/p_suffering", &style("P(suffering)", [255, 120, 80], 1.5))?);
    out.push(static_chunk("health/alarm", &style("alarm level", [220, 40, 40], 1.0))?);
    out.push(static_chunk("health/alarm_p_above", &style("P(suffering) alarm level", [255, 120, 80], 1.0))?);
    out.push(static_chunk(
        "health/adverse_markers",
        &rerun::SeriesPoints::new()
            .with_names(["adverse event"])
            .with_colors([rerun::Color::from_rgb(220, 40, 40)])
            .with_markers([rerun::components::MarkerShape::Diamond])
            .with_marker_sizes([8.0f32]),
    )?);
    out.push(static_chunk("health/health_previous", &style("health H (previous)", [140, 140, 140], 1.0))?);

    let ticks = analysis.ticks();
    let path = |poses: &[Option<crate::recording::Pose2>]| -> Vec<(f32, f32)> {
        poses.iter().flatten().map(|p| (p.x as f32, p.y as f32)).collect()
    };
    for (entity, poses, rgb) in [
        ("world/ekf/path", &ticks.ekf, [86, 180, 233]),
        ("world/raw_odometry/path", &ticks.raw, [230, 159, 0]),
    ] {
        let strip = path(&poses[..analysis.len().min(poses.len())]);
        if !strip.is_empty() {
            let lines = rerun::LineStrips2D::new([strip])
                .with_colors([rerun::Color::from_rgb(rgb[0], rgb[1], rgb[2])])
                .with_radii([0.03f32]);
            out.push(static_chunk(entity, &lines)?);
        }
    }
    let goals: Vec<(f32, f32)> = {
        let mut g: Vec<[f64; 2]> = ticks.goal.iter().flatten().copied().collect();
        g.dedup();
        g.into_iter().map(|[x, y]| (x as f32, y as f32)).collect()
    };
    if !goals.is_empty() {
        let points = rerun::Points2D::new(goals)
            .with_colors([rerun::Color::from_rgb(255, 215, 0)])
            .with_radii([0.35f32])
            .with_labels(["goal"]);
        out.push(static_chunk("world/goal", &points)?);
    }
    if let Some(mut scan) = scan_series(analysis)? {
        if let Some(origin) = task_origin_ns {
            scan = scan.with_task_time(origin);
        }
        out.push(scan.to_chunk()?);
    }
    let doc = format!(
        "# {} on {}\n\nProfile as analysed (YAML):\n\n```yaml\n{}```\n",
        analysis.profile().robot.name,
        info.name(),
        analysis.profile().to_yaml(&[])
    );
    out.push(static_chunk("profile", &rerun::TextDocument::from_markdown(doc))?);
    Ok(out)
}

/// The scan held at each drawn tick, in the world frame (through the fused pose), coloured by
/// the tick's time along the recording.
fn scan_series(analysis: &Analysis) -> Result<Option<Series>, VizError> {
    let ticks = analysis.ticks();
    let n = analysis.len();
    let stride = n.div_ceil(MAX_SCANS_DRAWN).max(1);
    let mut times = Vec::new();
    let mut lengths = Vec::new();
    let mut positions = Vec::new();
    let mut colours = Vec::new();
    for k in (0..n).step_by(stride) {
        let (Some(i), Some(pose)) = (ticks.scan[k], ticks.ekf[k]) else { continue };
        let Some(scan) = ticks.scans.get(i as usize) else { continue };
        let fraction = k as f32 / n.max(1) as f32;
        let colour =
            rerun::Color::from_rgb((40.0 + 200.0 * fraction) as u8, 120, (240.0 - 200.0 * fraction) as u8);
        let (sin, cos) = pose.yaw.sin_cos();
        let before = positions.len();
        for (b, &r) in scan.ranges.iter().enumerate() {
            if !r.is_finite() || r < scan.range_min || r > scan.range_max {
                continue;
            }
            let theta = scan.angle_min as f64 + b as f64 * scan.angle_increment as f64;
            let (lx, ly) = (r as f64 * theta.cos(), r as f64 * theta.sin());
            positions.push(((pose.x + cos * lx - sin * ly) as f32, (pose.y + sin * lx + cos * ly) as f32));
            colours.push(colour);
        }
        times.push(ticks.time_ns(k) as i64);
        lengths.push(positions.len() - before);
    }
    if times.is_empty() {
        return Ok(None);
    }
    let columns = rerun::Points2D::new(positions)
        .with_colors(colours)
        .columns(lengths)
        .map_err(|e| VizError::Chunk { path: "world/scan".into(), reason: e.to_string() })?;
    let radii = rerun::Points2D::update_fields()
        .with_radii(std::iter::repeat_n(0.04f32, times.len()))
        .columns_of_unit_batches()
        .map_err(|e| VizError::Chunk { path: "world/scan".into(), reason: e.to_string() })?;
    Ok(Some(Series::new("world/scan", times, columns.chain(radii))))
}

/// The recording's name in Rerun: the bag and the profile.
pub fn recording_name(info: &RecordingInfo, analysis: &Analysis) -> String {
    format!("{} · {}", info.name(), analysis.profile().robot.name)
}

/// Sends the whole analysis to `rec`: static styles and world, then every series.
pub fn send_all(rec: &RecordingStream, analysis: &Analysis, info: &RecordingInfo) -> Result<(), VizError> {
    rec.send_recording_name(recording_name(info, analysis)).map_err(|e| VizError::Stream(e.to_string()))?;
    rec.send_chunks(static_chunks(analysis, info, None)?);
    for s in series(analysis, None)? {
        s.send(rec)?;
    }
    Ok(())
}

/// The MCAP files behind a recording, for `--with-raw` (Rerun imports MCAP, not ROS 1 bags nor
/// rosbag2 SQLite files).
pub fn raw_files(info: &RecordingInfo) -> Vec<std::path::PathBuf> {
    use crate::recording::Format;
    match info.format {
        Format::Mcap => vec![info.path.clone()],
        Format::Rosbag2 => {
            let mut files: Vec<_> = std::fs::read_dir(&info.path)
                .map(|d| {
                    d.filter_map(|e| e.ok().map(|e| e.path()))
                        .filter(|p| p.extension().is_some_and(|e| e == "mcap"))
                        .collect()
                })
                .unwrap_or_default();
            files.sort();
            files
        }
        Format::Bag | Format::Db3 | Format::Rosbag2Sqlite => Vec::new(),
    }
}
