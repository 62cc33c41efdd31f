//! `analyze --out vitals.mcap`: the analysis as ROS 2 topics in an MCAP file, for Foxglove,
//! PlotJuggler and `ros2 bag play`.
//!
//! The topics, all on the recording's own log times (a tick's log time is t_s + k·Δ, the time
//! the tick samples the inputs at):
//! - [`DIAGNOSTICS_TOPIC`], `diagnostic_msgs/msg/DiagnosticArray`, once a second of the
//!   recording's time from tick 0 ([`DIAGNOSTICS_PERIOD_NS`]), as a diagnostics publisher
//!   would: each carries the latest tick at or before it ([`super::diagnostics`]), stamped with
//!   its own publish time. At the paper's 1 Hz that is every tick.
//! - `std_msgs/msg/Float64` per series, one message per tick where the value is defined (the
//!   CSV's non-empty cells, the same numbers): `/robot_vitals/health`,
//!   `/robot_vitals/p_suffering`, and `/robot_vitals/<id>/{signal,event,p_suffering}` for each
//!   vital ([`float_topics`]). A vital the recording cannot observe has its topics and no message.
//!
//! The file is written as `ros2 bag record -s mcap` writes one ([`super::writer`]): `ros2msg`
//! schemas with their dependencies embedded, CDR payloads, zstd chunks, a summary and index.
//! Messages go out in log-time order as they are made, so memory stays bounded.
//!
//! With [`McapOptions::with_input`] every topic of the recording is copied in too, interleaved
//! in log-time order, so that one file shows the robot and its vitals: each message's CDR bytes
//! as recorded, under the schema the recording gives it, or this tool's own `ros2msg` schema for
//! a type it knows, with rosbag2's channel metadata: the recording's own (its offered QoS and
//! type hash, [`super::source_metadata`]) where it has them, else the type's RIHS01 hash where
//! this tool knows the type (empty otherwise) and the default offered QoS. A topic with no
//! schema at all is not copied (listed in
//! [`Written::notes`]): the file is `ros2`, and rosbag2 refuses a channel without one; a
//! recording of ROS 1 messages is refused ([`ExportError::Ros1Input`]). A copied message's
//! publish time is its log time and its sequence is renumbered per channel. A recording topic
//! named like one of the export's is not copied.

use std::collections::HashMap;
use std::path::Path;

use super::diagnostics::{self, Float64};
use super::writer::{McapWriter, WriteError};
use crate::analysis::{Analysis, SeriesKey};
use crate::recording::{self, RecordingError, RecordingInfo, Warning};
use crate::vitals::{Stage, registry};

/// The diagnostics topic, the ROS convention.
pub const DIAGNOSTICS_TOPIC: &str = "/diagnostics";

/// The namespace of the Float64 topics.
pub const NAMESPACE: &str = "/robot_vitals";

/// Between two diagnostics messages, nanoseconds of the recording's time (1 Hz).
pub const DIAGNOSTICS_PERIOD_NS: u64 = 1_000_000_000;

const FLOAT64: &str = "std_msgs/msg/Float64";
const DIAGNOSTIC_ARRAY: &str = "diagnostic_msgs/msg/DiagnosticArray";

/// What to write besides the analysis.
#[derive(Debug, Clone, Copy, Default)]
pub struct McapOptions {
    /// Copy every topic of the recording in too.
    pub with_input: bool,
}

/// What [`write()`] wrote.
#[derive(Debug, Clone, Default)]
pub struct Written {
    /// Messages of the analysis.
    pub analysis_messages: u64,
    /// Messages copied from the recording.
    pub copied_messages: u64,
    /// Channels in the file.
    pub topics: usize,
    /// Recording topics not copied, or copied without a schema, and why.
    pub notes: Vec<String>,
    /// Damage met while copying (the analysis's own read reported it already).
    pub warnings: Vec<Warning>,
}

/// Why the MCAP export failed.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// Writing the file failed.
    #[error(transparent)]
    Write(#[from] WriteError),
    /// The recording could not be read again to copy its messages.
    #[error("copying the recording's messages: {0}")]
    Recording(RecordingError),
    /// `--with-input` on a recording whose messages are not CDR (a ROS 1 bag).
    #[error(
        "--with-input: {} hold ROS 1 messages, which a ROS 2 MCAP file cannot carry \
         (`ros2 bag info` and `ros2 bag play` would refuse it); export without --with-input, \
         or convert the bag to ROS 2 first (e.g. `rosbags-convert`)",
        topics.join(", ")
    )]
    Ros1Input {
        /// The topics that are not CDR.
        topics: Vec<String>,
    },
}

/// The Float64 topics and the series each carries, in the order their channels are written.
pub fn float_topics() -> Vec<(String, SeriesKey)> {
    let mut out = vec![
        (format!("{NAMESPACE}/health"), SeriesKey::Health),
        (format!("{NAMESPACE}/p_suffering"), SeriesKey::PSuffering),
    ];
    for (index, v) in registry().iter().enumerate() {
        for stage in Stage::ALL {
            out.push((format!("{NAMESPACE}/{}/{}", v.id(), stage.name()), SeriesKey::Vital { index, stage }));
        }
    }
    out
}

/// The analysis's messages in log-time order, written up to a given time on request, so that
/// they interleave with copied messages without being held in memory.
struct AnalysisStream<'a> {
    analysis: &'a Analysis,
    diagnostics: u16,
    series: Vec<(u16, &'a [Option<f64>])>,
    next_tick: usize,
    /// Index of the next diagnostics message: published at t_s + n·[`DIAGNOSTICS_PERIOD_NS`].
    next_diagnostics: u64,
    written: u64,
}

impl AnalysisStream<'_> {
    fn diagnostics_time_ns(&self, n: u64) -> Option<u64> {
        let ticks = self.analysis.ticks();
        let last_tick_ns = ticks.time_ns(self.analysis.len().checked_sub(1)?);
        n.checked_mul(DIAGNOSTICS_PERIOD_NS)
            .and_then(|offset| ticks.start_ns.checked_add(offset))
            .filter(|t| *t <= last_tick_ns)
    }

    /// Writes every message with log time ≤ `until_ns`; a tick before a diagnostics message at
    /// the same time, so that the diagnostics carry it.
    fn write_until(&mut self, out: &mut McapWriter, until_ns: u64) -> Result<(), WriteError> {
        let ticks = self.analysis.ticks();
        loop {
            let tick_ns = (self.next_tick < self.analysis.len()).then(|| ticks.time_ns(self.next_tick));
            let diag_ns = self.diagnostics_time_ns(self.next_diagnostics);
            match (tick_ns, diag_ns) {
                (Some(t), d) if t <= until_ns && d.is_none_or(|d| t <= d) => {
                    let k = self.next_tick;
                    for (channel, values) in &self.series {
                        if let Some(v) = values[k] {
                            out.write_cdr(*channel, t, &Float64 { data: v })?;
                            self.written += 1;
                        }
                    }
                    self.next_tick += 1;
                }
                (_, Some(d)) if d <= until_ns => {
                    // Every tick at or before `d` is written: the latest is the one before next.
                    let k = self.next_tick.saturating_sub(1);
                    out.write_cdr(self.diagnostics, d, &diagnostics::diagnostic_array(self.analysis, k, d))?;
                    self.written += 1;
                    self.next_diagnostics += 1;
                }
                _ => return Ok(()),
            }
        }
    }
}

/// A ROS 2 type name with its `msg` part (`nav_msgs/Odometry` → `nav_msgs/msg/Odometry`).
fn full_type_name(name: &str) -> String {
    match name.split('/').collect::<Vec<_>>()[..] {
        [package, type_name] => format!("{package}/msg/{type_name}"),
        _ => name.to_owned(),
    }
}

/// Writes `analysis` (of the recording `info`) to `path` as MCAP (see the module doc).
pub fn write(
    analysis: &Analysis,
    info: &RecordingInfo,
    path: &Path,
    options: McapOptions,
) -> Result<Written, ExportError> {
    let mut source = if options.with_input {
        Some(recording::open(&info.path).map_err(ExportError::Recording)?)
    } else {
        None
    };
    let floats = float_topics();
    let ours: Vec<&str> =
        std::iter::once(DIAGNOSTICS_TOPIC).chain(floats.iter().map(|(t, _)| t.as_str())).collect();
    let mut written = Written::default();
    // The recording's topics to copy, and the schema each is copied under.
    let mut copies = Vec::new();
    let mut ros1 = Vec::new();
    if let Some(source) = &source {
        for topic in &source.info().topics {
            if ours.iter().any(|t| recording::same_topic(t, &topic.name)) {
                written
                    .notes
                    .push(format!("{}: not copied, the export writes a topic of that name", topic.name));
                continue;
            }
            let schema = source.schema(&topic.name).cloned().or_else(|| {
                let text =
                    (topic.encoding == "cdr").then(|| super::schema::ros2msg(&topic.type_name)).flatten()?;
                Some(recording::TopicSchema {
                    name: topic.type_name.clone(),
                    encoding: "ros2msg".into(),
                    data: text.into_bytes(),
                })
            });
            if topic.encoding != "cdr" {
                ros1.push(topic.name.clone());
                continue;
            }
            let Some(schema) = schema else {
                written.notes.push(format!(
                    "{}: not copied: the recording gives no schema for {} (rosbag2 refuses a channel without one)",
                    topic.name, topic.type_name
                ));
                continue;
            };
            copies.push((topic.clone(), schema));
        }
    }
    if !ros1.is_empty() {
        return Err(ExportError::Ros1Input { topics: ros1 });
    }
    let library = concat!("robot-vitals ", env!("CARGO_PKG_VERSION"), " analyze");
    let mut out = McapWriter::create(path, "ros2", library)?;
    let diagnostics = out.add_ros2_channel(DIAGNOSTICS_TOPIC, DIAGNOSTIC_ARRAY)?;
    let mut series = Vec::with_capacity(floats.len());
    for (topic, key) in &floats {
        series.push((out.add_ros2_channel(topic, FLOAT64)?, key.values(analysis)));
    }
    let mut channels: HashMap<String, u16> = HashMap::new();
    let recorded = if copies.is_empty() { HashMap::new() } else { super::source_metadata::read(info) };
    for (topic, schema) in &copies {
        // The recording's own hash and QoS where it has them, else this tool's hash of the type
        // and the default offer.
        let own = recorded.get(&topic.name).cloned().unwrap_or_default();
        let hash = own
            .type_hash
            .or_else(|| super::type_hash::rihs01(&full_type_name(&topic.type_name)))
            .unwrap_or_default();
        let mut metadata = super::writer::ros2_metadata(&hash);
        if let Some(qos) = own.offered_qos_profiles {
            metadata.insert("offered_qos_profiles".to_owned(), qos);
        }
        channels.insert(
            topic.name.clone(),
            out.add_channel(&topic.name, &topic.encoding, Some(schema), &metadata)?,
        );
    }
    written.topics = 1 + floats.len() + copies.len();
    let mut stream =
        AnalysisStream { analysis, diagnostics, series, next_tick: 0, next_diagnostics: 0, written: 0 };
    if let Some(source) = &mut source {
        let names: Vec<&str> = copies.iter().map(|(t, _)| t.name.as_str()).collect();
        let mut failed: Option<WriteError> = None;
        let mut copied = 0u64;
        let outcome = source
            .read(&names, &mut |msg| {
                if failed.is_some() {
                    return;
                }
                let Some(channel) = channels.get(&msg.topic.name) else { return };
                let result = stream
                    .write_until(&mut out, msg.log_time_ns)
                    .and_then(|()| out.write(*channel, msg.log_time_ns, msg.data));
                match result {
                    Ok(()) => copied += 1,
                    Err(e) => failed = Some(e),
                }
            })
            .map_err(ExportError::Recording)?;
        if let Some(e) = failed {
            return Err(e.into());
        }
        written.copied_messages = copied;
        written.warnings = outcome.warnings;
    }
    stream.write_until(&mut out, u64::MAX)?;
    written.analysis_messages = stream.written;
    out.finish()?;
    Ok(written)
}
