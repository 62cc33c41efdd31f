//! What `analyze` prints and writes: the summary, and the per-tick CSV and JSON.

use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};

use serde_json::{Value, json};

use crate::analysis::{Analysis, Observability};
use crate::export::diagnostics::number_text as cell;
use crate::inputs::{Input, InputStatus};
use crate::recording::RecordingInfo;
use crate::vitals::{Stage, registry};

/// The CSV header: `time_s`, then `<id>.signal`, `<id>.event`, `<id>.p` per vital in registry
/// order, then `p_suffering`, `health` (empty during the warm-up) and `alarm` (the rule that
/// holds at the tick: `health`, `suffering`, or empty).
pub fn csv_header() -> Vec<String> {
    let mut columns = vec!["time_s".to_owned()];
    for v in registry() {
        for stage in Stage::ALL {
            columns.push(format!("{}.{}", v.id(), stage.column()));
        }
    }
    columns.extend(["p_suffering".to_owned(), "health".to_owned(), "alarm".to_owned()]);
    columns
}

/// Writes one row per tick; an unobserved value is an empty cell. Numbers are written in
/// Rust's shortest round-trip form, so that a value read back is the value computed.
pub fn write_csv(analysis: &Analysis, out: &mut dyn Write) -> std::io::Result<()> {
    let mut csv = csv::Writer::from_writer(out);
    csv.write_record(csv_header())?;
    let ticks = analysis.ticks();
    let views: Vec<_> = (0..registry().len()).map(|i| analysis.vital(i)).collect();
    let (p, h, alarm) = (analysis.p_suffering(), analysis.health(), analysis.alarms());
    let mut row = Vec::with_capacity(4 + 3 * views.len());
    for k in 0..analysis.len() {
        row.clear();
        row.push(format!("{}", ticks.time_s(k)));
        for v in &views {
            row.extend(Stage::ALL.map(|s| cell(v.stage(s)[k])));
        }
        row.extend([cell(p[k]), cell(h[k]), alarm[k].map_or("", |r| r.name()).to_owned()]);
        csv.write_record(&row)?;
    }
    csv.flush()
}

fn series(values: &[Option<f64>]) -> Value {
    Value::Array(values.iter().map(|v| v.map_or(Value::Null, |v| json!(v))).collect())
}

/// The same data as the CSV, with the summary, the inputs and the profile's name.
pub fn to_json(analysis: &Analysis, info: &RecordingInfo) -> Value {
    let ticks = analysis.ticks();
    let mut vitals = serde_json::Map::new();
    for (i, v) in registry().iter().enumerate() {
        let view = analysis.vital(i);
        let mut entry = serde_json::Map::new();
        entry.insert("observability".into(), json!(analysis.observability(i)));
        for stage in Stage::ALL {
            entry.insert(stage.column().into(), series(view.stage(stage)));
        }
        vitals.insert(v.id().to_owned(), Value::Object(entry));
    }
    let inputs: serde_json::Map<String, Value> =
        ticks.inputs.iter().map(|(i, s)| (i.role().to_owned(), json!(s.to_string()))).collect();
    json!({
        "recording": info.path.display().to_string(),
        "profile": analysis.profile().robot.name,
        "t_s_log_time_s": ticks.start_ns as f64 * 1e-9,
        "dt_s": ticks.dt_s,
        "summary": analysis.summary(),
        "inputs": inputs,
        "warnings": ticks.warnings.iter().map(|w| w.to_string()).collect::<Vec<_>>(),
        "time_s": (0..analysis.len()).map(|k| ticks.time_s(k)).collect::<Vec<_>>(),
        "vitals": vitals,
        "p_suffering": series(analysis.p_suffering()),
        "health": series(analysis.health()),
        "alarm": analysis.alarms().iter().map(|a| a.map(|r| r.name())).collect::<Vec<_>>(),
    })
}

/// What `analyze --out` writes, chosen by the file's extension (ASCII case ignored).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutFormat {
    /// `.csv`: one row per tick ([`write_csv`]).
    Csv,
    /// `.json`: the ticks with the summary ([`to_json`]).
    Json,
    /// `.mcap`: the analysis as ROS 2 topics ([`crate::export::mcap`]).
    Mcap,
}

impl OutFormat {
    /// Every format, with the extension that selects it.
    pub const ALL: [(OutFormat, &'static str); 3] =
        [(Self::Csv, "csv"), (Self::Json, "json"), (Self::Mcap, "mcap")];

    /// The format `path`'s extension names. Anything else is refused rather than written as
    /// CSV, so that `--out x.mcap` can never silently give a CSV file under another name.
    pub fn from_path(path: &Path) -> Result<Self, OutUsage> {
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or_default();
        Self::ALL
            .iter()
            .find(|(_, name)| name.eq_ignore_ascii_case(ext))
            .map(|(format, _)| *format)
            .ok_or_else(|| OutUsage::Extension { path: path.to_owned() })
    }

    /// Checks an `--out` of `recording` before anything is read: its format
    /// ([`Self::from_path`]), `with_input` only with MCAP, and neither the recording itself nor
    /// a file inside it (a rosbag2 directory), by identity ([`crate::output::check`]): the write
    /// would destroy it.
    pub fn check(path: &Path, recording: &Path, with_input: bool) -> Result<Self, OutUsage> {
        let format = Self::from_path(path)?;
        if with_input && format != Self::Mcap {
            return Err(OutUsage::WithInput { path: path.to_owned() });
        }
        crate::output::check(&[path], &[recording])?;
        Ok(format)
    }
}

/// An `--out` the tool will not write: a usage error (exit code 2).
#[derive(Debug, thiserror::Error)]
pub enum OutUsage {
    /// The extension names no format.
    #[error("{}: --out writes {}, chosen by the file's extension; not {}", path.display(), extension_list(), given(path))]
    Extension {
        /// The path given.
        path: PathBuf,
    },
    /// `--with-input` with a format that cannot hold messages.
    #[error("{}: --with-input copies the recording's messages into an .mcap --out only", path.display())]
    WithInput {
        /// The path given.
        path: PathBuf,
    },
    /// `--out` is the recording, or lies inside it.
    #[error(transparent)]
    Overlap(#[from] crate::output::Overlap),
}

/// The extensions written, for messages: `.csv, .json or .mcap`.
pub fn extension_list() -> String {
    let names: Vec<String> = OutFormat::ALL.iter().map(|(_, e)| format!(".{e}")).collect();
    match names.split_last() {
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
        None => String::new(),
    }
}

fn given(path: &Path) -> String {
    match path.extension() {
        Some(e) => format!("`.{}`", e.to_string_lossy()),
        None => "a name without an extension".into(),
    }
}

/// Why `--out` could not be written.
#[derive(Debug, thiserror::Error)]
pub enum OutError {
    /// The path is refused ([`OutFormat::check`]).
    #[error(transparent)]
    Usage(#[from] OutUsage),
    /// Creating or writing the CSV or JSON file failed.
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// The MCAP export failed.
    #[error(transparent)]
    Mcap(#[from] crate::export::mcap::ExportError),
}

/// Writes `--out` in the format its extension names, after [`OutFormat::check`];
/// `with_input` copies the recording's messages into an MCAP. Returns what was written, in
/// words (`wrote x.mcap: …`).
pub fn write_out(
    analysis: &Analysis,
    info: &RecordingInfo,
    path: &Path,
    with_input: bool,
) -> Result<String, OutError> {
    let format = OutFormat::check(path, &info.path, with_input)?;
    let wrote = format!("wrote {}", path.display());
    let write_text = |write: &dyn Fn(&mut dyn Write) -> std::io::Result<()>| -> Result<String, OutError> {
        crate::output::write_atomic(path, |out| write(out))?;
        Ok(wrote.clone())
    };
    match format {
        OutFormat::Csv => write_text(&|out| write_csv(analysis, out)),
        OutFormat::Json => {
            write_text(&|out| Ok(serde_json::to_writer_pretty(out, &to_json(analysis, info))?))
        }
        OutFormat::Mcap => {
            let options = crate::export::mcap::McapOptions { with_input };
            let w = crate::export::mcap::write(analysis, info, path, options)?;
            let mut text = format!("{wrote}: {} messages of the analysis", w.analysis_messages);
            if with_input {
                let _ = write!(text, ", {} copied from the recording", w.copied_messages);
            }
            let _ = write!(text, "; {} topics", w.topics);
            for note in &w.notes {
                let _ = write!(text, "\n  {note}");
            }
            for warning in &w.warnings {
                let _ = write!(text, "\nwarning (copying): {warning}");
            }
            Ok(text)
        }
    }
}

fn opt(v: Option<f64>, unit: &str) -> String {
    v.map(|v| format!("{v:.3}{unit}")).unwrap_or_else(|| "—".into())
}

/// The short summary `analyze` prints.
pub fn summary_text(analysis: &Analysis, info: &RecordingInfo, profile_source: &str) -> String {
    let s = analysis.summary();
    let ticks = analysis.ticks();
    let mut out = String::new();
    let _ = writeln!(
        out,
        "recording   {} ({}, {} ticks at {} Hz)",
        info.path.display(),
        info.format,
        s.ticks,
        1.0 / ticks.dt_s
    );
    let _ = writeln!(out, "profile     {} ({profile_source})", analysis.profile().robot.name);
    let _ = writeln!(out, "duration    {:.1} s analysed", s.duration_s);
    let t_comp = match s.t_comp_s {
        Some(t) => format!("{t:.1} s (goal reached)"),
        None if ticks.goal.iter().any(Option::is_some) => "— (goal not reached)".into(),
        None => "— (no goal)".into(),
    };
    let _ = writeln!(out, "T_comp      {t_comp}");
    let goal = match (ticks.status(Input::Goal), analysis.profile().goal) {
        (InputStatus::Topic(t), _) => format!("from {t}"),
        (InputStatus::FixedGoal(why), Some(g)) => {
            format!("fixed at ({}, {}) m from the profile: {why}", g.x, g.y)
        }
        (status, _) => format!("none: {status}"),
    };
    let _ = writeln!(out, "goal        {goal}");
    let _ = writeln!(
        out,
        "health      average {}, lowest {}",
        opt(s.average_health, ""),
        opt(s.lowest_health, "")
    );
    for (i, v) in registry().iter().enumerate() {
        let state = match analysis.observability(i) {
            Observability::Observed if !analysis.profile().enabled(v.id()) => {
                "observed, disabled in the profile".to_owned()
            }
            Observability::Observed => format!("mean P {}", opt(s.mean_p[i].1, "")),
            Observability::Unobserved(why) => format!("unobserved ({why})"),
        };
        let _ = writeln!(out, "  {:<14} {state}", v.id());
    }
    let _ = writeln!(
        out,
        "warm-up     {} ticks ({:.1} s) before every heard vital has a P over a whole health window",
        s.warm_up_ticks,
        s.warm_up_ticks as f64 * ticks.dt_s
    );
    if s.undefined_after_warm_up > 0 {
        let _ = writeln!(
            out,
            "            health undefined on {} ticks after it: windows holding a tick where no vital had a P",
            s.undefined_after_warm_up
        );
    }
    if let Some(a) = s.aborted_s {
        let _ = writeln!(out, "aborted     at {a:.1} s: stuck for task.abort_after_s (§V)");
    }
    let h = &analysis.profile().health;
    let rules = alarm_rule_text(h);
    if s.adverse_events.is_empty() {
        let _ = writeln!(out, "adverse events: none ({rules})");
    } else {
        let _ = writeln!(out, "adverse events ({rules}):");
        for e in &s.adverse_events {
            let _ = writeln!(
                out,
                "  {:>8.1} s – {:>8.1} s  lowest {:>6}  dominant {}  alarm {}",
                e.start_s,
                e.end_s,
                e.lowest_health_text(3),
                e.dominant_vital.as_deref().unwrap_or("—"),
                e.rules_text()
            );
        }
    }
    for w in &ticks.warnings {
        let _ = writeln!(out, "warning: {w}");
    }
    out
}

/// The alarm rule and its latch in one phrase, as the summary names what raised the adverse
/// events.
pub fn alarm_rule_text(h: &crate::settings::HealthSettings) -> String {
    use crate::settings::AlarmKind;
    let a = &h.alarm;
    let rule = match (a.rule, h.alarm_p_above) {
        (AlarmKind::Paper, _) | (AlarmKind::Suffering, None) => format!("health < {}", h.alarm_below),
        (AlarmKind::Suffering, Some(p)) => {
            format!("health < {}, or window mean P(suffering) > {p}", h.alarm_below)
        }
        (AlarmKind::Persistence, _) => {
            let ticks = if a.ticks == 1 { "a tick".to_owned() } else { format!("{} ticks", a.ticks) };
            format!("persistence: a vital's P > {} for {ticks}, clear at ≤ {}", a.p_on, a.p_off)
        }
        (AlarmKind::Cusum, _) => {
            format!("cusum: a vital's sum over its nominal P > {} (κ {})", a.cusum_threshold, a.cusum_slack)
        }
    };
    let mut latch = Vec::new();
    if a.clear_ticks > 1 {
        latch.push(format!("{} clear ticks", a.clear_ticks));
    }
    if a.min_duration_s > 0.0 {
        latch.push(format!("held ≥ {} s", a.min_duration_s));
    }
    if latch.is_empty() { rule } else { format!("{rule}; {}", latch.join(", ")) }
}
