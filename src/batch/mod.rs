//! Scoring a whole experiment: every recording analysed under one profile, one row each, and
//! the paper's comparison of the health with the time taken (Fig. Exp I): Spearman's ρ between
//! the average health and T_comp over the runs that reached their goal, and per label (the
//! degradation level, from the folder a recording sits in) the median and interquartile range
//! of both.
//!
//! Recordings are analysed in parallel on rayon's pool, one recording per task. A recording
//! that cannot be read, or whose analysis fails for any reason, is a [`Failure`] naming the
//! file and the reason, and the others go on.
//!
//! This file collects the recordings, analyses them and computes the statistics; the rows are
//! written as CSV in `csv.rs` and drawn as a PNG in `plot.rs`.
//!
//! At fleet scale the same experiment runs as shards on a cluster engine (`shard.rs`: the
//! manifest, the stable ids, a shard's run), each writing Parquet under one directory
//! (`parquet.rs`: the tables and their files), and `reduce.rs` reads them back into the rows
//! and figures this file computes, the same numbers as one unsharded run.

use std::cmp::Ordering;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::Serialize;

use crate::analysis::{Analysis, analyze_file};
use crate::profile::Profile;
use crate::recording::{self, RecordingInfo};
use crate::stats::{FiveNumbers, PValueMethod, Spearman, spearman};

mod csv;
pub mod parquet;
mod plot;
pub mod reduce;
pub mod shard;

pub use csv::{csv_header, save_csv, write_csv};
pub use plot::{FontError, plot};

/// Why a batch could not start or its output could not be written.
#[derive(Debug, thiserror::Error)]
pub enum BatchError {
    /// A path given does not exist.
    #[error("{}: no such file or directory", path.display())]
    Missing {
        /// The path.
        path: PathBuf,
    },
    /// A path given holds no recording.
    #[error("{}: no recording found (searched for rosbag2 directories, .mcap and .bag files)", path.display())]
    NoRecordings {
        /// The path.
        path: PathBuf,
    },
    /// An output file could not be written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A Parquet file of a sharded run could not be written or read.
    #[error(transparent)]
    Table(#[from] parquet::TableError),
    /// The plot's font could not be loaded.
    #[error("{}: drawing the plot", path.display())]
    Font {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: plot::FontError,
    },
    /// The plot could not be drawn or saved.
    #[error("{}: drawing the plot: {reason}", path.display())]
    Plot {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        reason: String,
    },
}

/// A recording that was skipped, and why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Failure {
    /// The recording.
    pub file: PathBuf,
    /// Why it could not be analysed.
    pub reason: String,
}

/// How rows are labelled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BatchOptions {
    /// How many folders above a recording make its label: 1 is the folder it sits in
    /// (`noise_0.10m/trial_1.mcap` → `noise_0.10m`), 2 adds the one above, 0 labels nothing.
    pub label_depth: usize,
}

impl Default for BatchOptions {
    fn default() -> Self {
        Self { label_depth: 1 }
    }
}

/// One recording's row.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    /// The recording.
    pub file: PathBuf,
    /// Its label (see [`BatchOptions::label_depth`]).
    pub label: String,
    /// Ticks analysed.
    pub ticks: usize,
    /// Seconds analysed.
    pub duration_s: f64,
    /// Whether the goal was reached.
    pub reached: bool,
    /// T_comp, seconds, when reached.
    pub t_comp_s: Option<f64>,
    /// Mean health over the analysed ticks where it is defined.
    pub average_health: Option<f64>,
    /// Lowest health.
    pub lowest_health: Option<f64>,
    /// Number of adverse events.
    pub adverse_events: usize,
    /// Total length of the adverse events, seconds.
    pub adverse_seconds: f64,
    /// Mean P(suffering) of each vital, registry order; `None` where unobserved.
    pub mean_p: Vec<(String, Option<f64>)>,
    /// Warnings the read met (damage that did not stop it).
    pub warnings: usize,
}

impl Row {
    /// The row of an analysed recording.
    pub fn new(file: &Path, label: String, analysis: &Analysis) -> Self {
        let s = analysis.summary();
        Self {
            file: file.to_owned(),
            label,
            ticks: s.ticks,
            duration_s: s.duration_s,
            reached: s.reached_goal,
            t_comp_s: s.t_comp_s,
            average_health: s.average_health,
            lowest_health: s.lowest_health,
            adverse_events: s.adverse_events.len(),
            adverse_seconds: s.adverse_seconds,
            mean_p: s.mean_p,
            warnings: analysis.ticks().warnings.len(),
        }
    }
}

/// What a recording's results were computed from, to tell whether they are still up to date:
/// its size and modification time (nanoseconds since the Unix epoch, negative before it). For a
/// rosbag2 directory, the total size of the files in it and the latest modification time among
/// them. A file that is not there has the default, size 0 and no time.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Fingerprint {
    /// Bytes.
    pub size_bytes: u64,
    /// Last modification, where the file system keeps one.
    pub mtime_ns: Option<i64>,
}

impl Fingerprint {
    /// The fingerprint of the recording at `path`; `None` where it cannot be read.
    pub fn of(path: &Path) -> Option<Self> {
        fn mtime_ns(meta: &std::fs::Metadata) -> Option<i64> {
            let t = meta.modified().ok()?;
            match t.duration_since(std::time::UNIX_EPOCH) {
                Ok(d) => i64::try_from(d.as_nanos()).ok(),
                Err(e) => i64::try_from(e.duration().as_nanos()).ok().map(|n| -n),
            }
        }
        fn walk(dir: &Path, acc: &mut Fingerprint) {
            let Ok(entries) = std::fs::read_dir(dir) else { return };
            for e in entries.flatten() {
                let Ok(meta) = e.metadata() else { continue };
                if meta.is_dir() {
                    walk(&e.path(), acc);
                } else {
                    acc.size_bytes += meta.len();
                    acc.mtime_ns = acc.mtime_ns.max(mtime_ns(&meta));
                }
            }
        }
        let meta = std::fs::metadata(path).ok()?;
        if meta.is_dir() {
            let mut acc = Fingerprint::default();
            walk(path, &mut acc);
            Some(acc)
        } else {
            Some(Fingerprint { size_bytes: meta.len(), mtime_ns: mtime_ns(&meta) })
        }
    }
}

/// One recording's row of a sharded run (`recordings/shard=I-of-N/part-0.parquet`): where it
/// sits in the experiment, what it was computed from, and its [`Row`] or why there is none.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordingRow {
    /// [`shard::recording_id`]: the hash of its path as given.
    pub id: String,
    /// Its place in the experiment's list, from 0: the order of an unsharded `batch`.
    pub index: usize,
    /// The path it was opened at.
    pub path: PathBuf,
    /// Its label (see [`BatchOptions::label_depth`]), on an `error` row too.
    pub label: String,
    /// Its size and modification time when analysed.
    pub fingerprint: Fingerprint,
    /// [`shard::profile_hash`] of the profile.
    pub profile_hash: String,
    /// Where the profile came from, as `batch` prints it.
    pub profile_source: String,
    /// The version of this tool that wrote the row.
    pub tool_version: String,
    /// The row (`status` `ok`), or why the recording could not be analysed (`error`).
    pub outcome: Result<Row, Unanalysed>,
}

/// Why a recording of a batch could not be analysed: the text of its row's `error` column. A
/// shard's Parquet keeps only the text, so a row read back has nothing more to give.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct Unanalysed(pub String);

/// The rows, and the recordings skipped.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct BatchResult {
    /// One per recording analysed, in the order the recordings were given.
    pub rows: Vec<Row>,
    /// The recordings that could not be analysed.
    pub failures: Vec<Failure>,
}

/// The recordings under `inputs`: each path itself when it is a recording, or every rosbag2
/// directory, `.mcap` and `.bag` file below it ([`recording::find_recordings`]), in order,
/// each once. A path that does not exist or holds no recording is an error, so that a typo is
/// not mistaken for an empty experiment.
pub fn collect_recordings(inputs: &[PathBuf]) -> Result<Vec<PathBuf>, BatchError> {
    let mut out: Vec<PathBuf> = Vec::new();
    // Each once: a search of the list per recording would be quadratic in a large experiment.
    let mut seen: std::collections::HashSet<PathBuf> = std::collections::HashSet::new();
    for input in inputs {
        if !input.exists() {
            return Err(BatchError::Missing { path: input.clone() });
        }
        let found = recording::find_recordings(input);
        if found.is_empty() {
            return Err(BatchError::NoRecordings { path: input.clone() });
        }
        for f in found {
            if seen.insert(f.clone()) {
                out.push(f);
            }
        }
    }
    Ok(out)
}

/// The label of the recording at `path`: the names of the `depth` folders above it, joined
/// by `/`. A relative path without enough folders is resolved against the working directory.
pub fn label(path: &Path, depth: usize) -> String {
    if depth == 0 {
        return String::new();
    }
    let names = |p: &Path| -> Vec<String> {
        p.parent()
            .map(|d| {
                d.components()
                    .filter_map(|c| match c {
                        std::path::Component::Normal(n) => Some(n.to_string_lossy().into_owned()),
                        _ => None,
                    })
                    .collect()
            })
            .unwrap_or_default()
    };
    let mut parts = names(path);
    if parts.len() < depth
        && let Ok(abs) = path.canonicalize()
    {
        parts = names(&abs);
    }
    let from = parts.len().saturating_sub(depth);
    parts[from..].join("/")
}

/// Analyses every file of `files` under `profile` in parallel and hands each analysis to `f`;
/// `done` is called as each file finishes (from any thread). A file whose read or analysis
/// fails, or panics, gives a [`Failure`] in its place, never a stop. Results come in the order
/// of `files`.
pub fn analyze_all<T: Send>(
    files: &[PathBuf],
    profile: &Profile,
    done: &(dyn Fn() + Sync),
    f: &(dyn Fn(&Path, RecordingInfo, Analysis) -> T + Sync),
) -> Vec<Result<T, Failure>> {
    files
        .par_iter()
        .map(|file| {
            let outcome = analyze_one(file, profile, f);
            done();
            outcome
        })
        .collect()
}

/// Analyses the recording at `file` under `profile` and hands the analysis to `f`, on this
/// thread; a read or analysis that fails, or panics, is a [`Failure`].
pub fn analyze_one<T>(
    file: &Path,
    profile: &Profile,
    f: &dyn Fn(&Path, RecordingInfo, Analysis) -> T,
) -> Result<T, Failure> {
    // A panic is a bug, but one recording's bug must not cost the user the rest of the batch:
    // it is reported as that file's failure.
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        analyze_file(file, profile, &mut |_| {})
            .map(|(info, analysis)| f(file, info, analysis))
            .map_err(|e| e.to_string())
    }));
    let reason = match outcome {
        Ok(Ok(value)) => return Ok(value),
        Ok(Err(reason)) => reason,
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| (*s).to_owned())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown".into());
            format!("internal error while analysing (please report): {what}")
        }
    };
    let reason = strip_path_prefix(&reason, file);
    Err(Failure { file: file.to_owned(), reason })
}

/// Errors name their file first; the failure names it already.
fn strip_path_prefix(reason: &str, file: &Path) -> String {
    let prefix = format!("{}: ", file.display());
    reason.strip_prefix(&prefix).unwrap_or(reason).to_owned()
}

/// Analyses every recording of `files` (see [`collect_recordings`]) under `profile`, in
/// parallel, one [`Row`] each; `done` is called as each finishes.
pub fn run(
    files: &[PathBuf],
    profile: &Profile,
    options: &BatchOptions,
    done: &(dyn Fn() + Sync),
) -> BatchResult {
    let depth = options.label_depth;
    let results = analyze_all(files, profile, done, &|file, _info, analysis| {
        Row::new(file, label(file, depth), &analysis)
    });
    let mut out = BatchResult::default();
    for r in results {
        match r {
            Ok(row) => out.rows.push(row),
            Err(failure) => out.failures.push(failure),
        }
    }
    out
}

/// The health and T_comp of one label.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LabelStats {
    /// The label.
    pub label: String,
    /// Recordings analysed.
    pub runs: usize,
    /// Of which reached their goal.
    pub reached: usize,
    /// Average health over every run of the label that has one (a run that never arrived is
    /// often the most degraded; leaving it out would flatter the level).
    pub health: Option<FiveNumbers>,
    /// T_comp over the runs that reached their goal.
    pub t_comp: Option<FiveNumbers>,
}

/// The experiment's statistics.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExperimentStats {
    /// Runs that reached their goal and have an average health.
    pub reached_runs: usize,
    /// Spearman's ρ between average health and T_comp over those runs; `None` with fewer than
    /// three, or when either is constant.
    pub spearman: Option<Spearman>,
    /// Per label, in natural order of the labels (`stuck_5s` before `stuck_10s`).
    pub labels: Vec<LabelStats>,
}

/// The pairs (T_comp, average health) of the runs that reached their goal.
pub fn reached_pairs(rows: &[Row]) -> Vec<(f64, f64)> {
    rows.iter()
        .filter(|r| r.reached)
        .filter_map(|r| Some((r.t_comp_s?, r.average_health?)))
        .filter(|(t, h)| t.is_finite() && h.is_finite())
        .collect()
}

/// Spearman's ρ over the reached runs and the per-label summaries.
pub fn experiment_stats(rows: &[Row]) -> ExperimentStats {
    let pairs = reached_pairs(rows);
    let (t, h): (Vec<f64>, Vec<f64>) = pairs.iter().copied().unzip();
    let mut labels: Vec<String> = Vec::new();
    for r in rows {
        if !labels.contains(&r.label) {
            labels.push(r.label.clone());
        }
    }
    labels.sort_by(|a, b| natural_cmp(a, b));
    let labels = labels
        .into_iter()
        .map(|label| {
            let of: Vec<&Row> = rows.iter().filter(|r| r.label == label).collect();
            let health: Vec<f64> = of.iter().filter_map(|r| r.average_health).collect();
            let t_comp: Vec<f64> = of.iter().filter(|r| r.reached).filter_map(|r| r.t_comp_s).collect();
            LabelStats {
                runs: of.len(),
                reached: of.iter().filter(|r| r.reached).count(),
                health: FiveNumbers::of(&health),
                t_comp: FiveNumbers::of(&t_comp),
                label,
            }
        })
        .collect();
    ExperimentStats { reached_runs: pairs.len(), spearman: spearman(&h, &t), labels }
}

/// Compares strings with their runs of digits (and decimal points) as numbers, so that levels
/// sort by intensity.
pub fn natural_cmp(a: &str, b: &str) -> Ordering {
    fn chunks(s: &str) -> Vec<(bool, &str)> {
        let mut out = Vec::new();
        let mut start = 0;
        let mut numeric = None;
        for (i, c) in s.char_indices() {
            let n = c.is_ascii_digit() || (c == '.' && numeric == Some(true));
            match numeric {
                Some(m) if m == n => {}
                Some(m) => {
                    out.push((m, &s[start..i]));
                    start = i;
                }
                None => {}
            }
            numeric = Some(n);
        }
        if let Some(m) = numeric {
            out.push((m, &s[start..]));
        }
        out
    }
    let (ca, cb) = (chunks(a), chunks(b));
    for ((na, sa), (nb, sb)) in ca.iter().zip(&cb) {
        let ord = match (
            na,
            nb,
            sa.trim_end_matches('.').parse::<f64>(),
            sb.trim_end_matches('.').parse::<f64>(),
        ) {
            (true, true, Ok(x), Ok(y)) => x.total_cmp(&y).then_with(|| sa.cmp(sb)),
            _ => sa.cmp(sb),
        };
        if ord != Ordering::Equal {
            return ord;
        }
    }
    ca.len().cmp(&cb.len())
}

fn five(f: &Option<FiveNumbers>, digits: usize) -> String {
    match f {
        Some(f) => format!("{:.d$} (IQR {:.d$} – {:.d$}, {:.d$})", f.median, f.q1, f.q3, f.iqr(), d = digits),
        None => "–".into(),
    }
}

/// What `batch` prints: the failures, Spearman's ρ and the per-label table.
pub fn summary_text(result: &BatchResult, stats: &ExperimentStats, profile_source: &str) -> String {
    let mut out = String::new();
    let total = result.rows.len() + result.failures.len();
    let _ = writeln!(
        out,
        "analysed {} of {} recordings with {profile_source}{}",
        result.rows.len(),
        total,
        if result.failures.is_empty() {
            String::new()
        } else {
            format!(" ({} skipped)", result.failures.len())
        }
    );
    for f in &result.failures {
        let _ = writeln!(out, "  skipped {}: {}", f.file.display(), f.reason);
    }
    match &stats.spearman {
        Some(s) => {
            let how = match s.method {
                PValueMethod::Exact => "exact permutation test".to_owned(),
                PValueMethod::TDistribution => format!("t approximation, {} d.f.", s.n - 2),
            };
            let _ = writeln!(
                out,
                "Spearman ρ(average health, T_comp) over {} reached runs: {:.3}, p = {:.3e} ({how})",
                s.n, s.rho, s.p_value
            );
        }
        None => {
            let _ = writeln!(
                out,
                "Spearman ρ(average health, T_comp): undefined ({} reached runs; needs 3 with varying values)",
                stats.reached_runs
            );
        }
    }
    if stats.labels.iter().any(|l| !l.label.is_empty()) || stats.labels.len() > 1 {
        let width = stats.labels.iter().map(|l| l.label.chars().count()).max().unwrap_or(5).max(5);
        let _ = writeln!(
            out,
            "{:<width$}  runs  reached  average health: median (IQR q1 – q3, IQR)   T_comp s: median (IQR q1 – q3, IQR)",
            "label"
        );
        for l in &stats.labels {
            let _ = writeln!(
                out,
                "{:<width$}  {:>4}  {:>7}  {:<42}  {}",
                if l.label.is_empty() { "(none)" } else { &l.label },
                l.runs,
                l.reached,
                five(&l.health, 3),
                five(&l.t_comp, 1)
            );
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_are_the_folders_above() {
        assert_eq!(label(Path::new("/x/exp/noise_0.10m/trial_1.mcap"), 1), "noise_0.10m");
        assert_eq!(label(Path::new("/x/exp/noise_0.10m/trial_1.mcap"), 2), "exp/noise_0.10m");
        assert_eq!(label(Path::new("/x/exp/noise_0.10m/trial_1.mcap"), 0), "");
    }

    #[test]
    fn natural_order_sorts_numbers_by_value() {
        let mut v = vec!["stuck_10s", "stuck_5s", "stuck_0s", "noise_0.30m", "noise_0.05m"];
        v.sort_by(|a, b| natural_cmp(a, b));
        assert_eq!(v, ["noise_0.05m", "noise_0.30m", "stuck_0s", "stuck_5s", "stuck_10s"]);
    }
}
