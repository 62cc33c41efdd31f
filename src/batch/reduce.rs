//! `batch reduce DIR`: the shards' recordings files read back into one [`BatchResult`], in the
//! experiment's order, so that the printout, the CSV and the plot are those of one unsharded
//! `batch` on the same recordings, number for number (the rows are stored at full precision
//! and the statistics computed by the same functions).
//!
//! Before it reduces, it checks that the directory holds one whole run: the shards of one N,
//! every one of them written, under one profile and one tool version, each recording once. A
//! partial or mixed directory is an error that says what is missing or mixed, never a
//! silently smaller experiment.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use super::parquet::{self, PART, TableError};
use super::shard::Shard;
use super::{BatchResult, Failure, RecordingRow};

/// Why a directory could not be reduced.
#[derive(Debug, thiserror::Error)]
pub enum ReduceError {
    /// The directory (or its `recordings/`) could not be listed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The directory.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// No shard has written its results.
    #[error("{}: no recordings/shard=I-of-N/{PART} (has a shard run with --out {}?)", dir.display(), dir.display())]
    NoShards {
        /// The directory.
        dir: PathBuf,
    },
    /// A directory under `recordings/` named like a shard's but not one.
    #[error("{}: not a shard partition (shard=I-of-N with I < N ≤ {})", path.display(), super::shard::MAX_SHARDS)]
    BadPartition {
        /// The directory.
        path: PathBuf,
    },
    /// Shards of runs with different N side by side.
    #[error("{}: shards of runs with {counts:?} shards side by side; remove the partitions of the run not wanted", dir.display())]
    MixedCounts {
        /// The directory.
        dir: PathBuf,
        /// The N found.
        counts: Vec<usize>,
    },
    /// Some shards have not written their results (yet).
    #[error("{}: shard(s) {} of {count} have not written their results ({} missing; still running, or failed?)", dir.display(), first_few(missing), missing.len())]
    MissingShards {
        /// The directory.
        dir: PathBuf,
        /// N.
        count: usize,
        /// The missing indices.
        missing: Vec<usize>,
    },
    /// The shards disagree on something that must be one (the profile, the tool's version).
    #[error("{}: the shards were run with different {what}: {values:?}", dir.display())]
    Mixed {
        /// The directory.
        dir: PathBuf,
        /// What differs.
        what: &'static str,
        /// The values found.
        values: Vec<String>,
    },
    /// Two rows claim the same place in the experiment (shards of different lists).
    #[error("{}: two rows at place {index} of the list (were the shards given different recordings?)", dir.display())]
    Duplicate {
        /// The directory.
        dir: PathBuf,
        /// The place.
        index: usize,
    },
    /// A shard's file could not be read.
    #[error(transparent)]
    Table(#[from] TableError),
}

/// The first few of `indices`, for a message: a run of a million shards may miss most of them.
fn first_few(indices: &[usize]) -> String {
    const SHOWN: usize = 10;
    let list: Vec<String> = indices.iter().take(SHOWN).map(usize::to_string).collect();
    let more = if indices.len() > SHOWN { ", …" } else { "" };
    format!("[{}{more}]", list.join(", "))
}

/// A reduced directory.
#[derive(Debug, Clone, PartialEq)]
pub struct Reduced {
    /// The rows and failures, in the experiment's order: what [`super::run`] gives unsharded.
    pub result: BatchResult,
    /// Where the shards' profile came from, as `batch` prints it.
    pub profile_source: String,
    /// How many shards there were.
    pub shards: usize,
    /// The rows as the shards wrote them, in the experiment's order.
    pub rows: Vec<RecordingRow>,
}

/// The shards' recordings files under `dir` (the `--out DIR` of the shards), checked to be one
/// whole run.
pub fn shard_files(dir: &Path) -> Result<(usize, Vec<PathBuf>), ReduceError> {
    let recordings = dir.join("recordings");
    let entries = match std::fs::read_dir(&recordings) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(ReduceError::NoShards { dir: dir.to_owned() });
        }
        Err(source) => return Err(ReduceError::Io { path: recordings, source }),
    };
    let mut shards: Vec<Shard> = Vec::new();
    for e in entries {
        let e = e.map_err(|source| ReduceError::Io { path: recordings.clone(), source })?;
        let name = e.file_name().to_string_lossy().into_owned();
        if !name.starts_with("shard=") {
            continue;
        }
        let shard = Shard::from_partition(&name).ok_or(ReduceError::BadPartition { path: e.path() })?;
        // A partition whose file is not there yet (the shard is writing it, or died first) is
        // a missing shard, found below.
        if e.path().join(PART).is_file() {
            shards.push(shard);
        }
    }
    let counts: BTreeSet<usize> = shards.iter().map(|s| s.count).collect();
    let count = match counts.len() {
        0 => return Err(ReduceError::NoShards { dir: dir.to_owned() }),
        1 => counts.into_iter().next().unwrap_or(1),
        _ => {
            return Err(ReduceError::MixedCounts {
                dir: dir.to_owned(),
                counts: counts.into_iter().collect(),
            });
        }
    };
    let present: std::collections::HashSet<usize> = shards.iter().map(|s| s.index).collect();
    let missing: Vec<usize> = (0..count).filter(|i| !present.contains(i)).collect();
    if !missing.is_empty() {
        return Err(ReduceError::MissingShards { dir: dir.to_owned(), count, missing });
    }
    let files = (0..count)
        .filter_map(|i| Shard::new(i, count))
        .map(|s| super::shard::recordings_path(dir, s))
        .collect();
    Ok((count, files))
}

/// Reads the shards under `dir` back into one experiment (see the module's documentation).
pub fn reduce(dir: &Path) -> Result<Reduced, ReduceError> {
    let (shards, files) = shard_files(dir)?;
    let mut rows: Vec<RecordingRow> = Vec::new();
    for f in &files {
        rows.extend(parquet::read_recordings(f)?);
    }
    for (what, of) in [
        ("profiles", (|r: &RecordingRow| r.profile_hash.clone()) as fn(&RecordingRow) -> String),
        ("tool versions", |r: &RecordingRow| r.tool_version.clone()),
    ] {
        let values: BTreeSet<String> = rows.iter().map(of).collect();
        if values.len() > 1 {
            return Err(ReduceError::Mixed {
                dir: dir.to_owned(),
                what,
                values: values.into_iter().collect(),
            });
        }
    }
    rows.sort_by_key(|r| r.index);
    if let Some(w) = rows.windows(2).find(|w| w[0].index == w[1].index) {
        return Err(ReduceError::Duplicate { dir: dir.to_owned(), index: w[0].index });
    }
    let mut result = BatchResult::default();
    for r in &rows {
        match &r.outcome {
            Ok(row) => result.rows.push(row.clone()),
            Err(reason) => result.failures.push(Failure { file: r.path.clone(), reason: reason.0.clone() }),
        }
    }
    let profile_source = rows.first().map(|r| r.profile_source.clone()).unwrap_or_default();
    Ok(Reduced { result, profile_source, shards, rows })
}
