//! The fault-window file beside a recording (`<recording>.faults.yaml`): the ground truth of
//! when, in seconds since t_s (the first goal message), the run was degraded. One owner of the
//! path rule, the reader and the writer: `simulate` writes it, `fit`, `evaluate` and the
//! experiment window read it.

use std::path::{Path, PathBuf};

/// A fault-window file that cannot be read or is not a list of windows.
#[derive(Debug, thiserror::Error)]
pub enum FaultsError {
    /// A fault-window file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A fault-window file is not a list of [start_s, end_s] windows.
    #[error("{}: {reason}", path.display())]
    Windows {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
}

/// Where the fault-window file of `recording` is written: `<stem>.faults.yaml` beside it
/// (`run.mcap` → `run.faults.yaml`), the first name [`fault_windows_path`] looks for.
pub fn written_path(recording: &Path) -> PathBuf {
    recording.with_extension("faults.yaml")
}

/// Writes `windows` beside `recording` ([`written_path`]) as the YAML list
/// [`read_fault_windows`] reads, `[]` for none, after `comment` (each line a YAML comment);
/// returns the file written. Hundredths of a second, the simulator's step.
pub fn write_fault_windows(
    recording: &Path,
    windows: &[(f64, f64)],
    comment: &str,
) -> Result<PathBuf, FaultsError> {
    let path = written_path(recording);
    let round = |t: f64| (t * 100.0).round() / 100.0;
    let pairs: Vec<String> = windows.iter().map(|(a, b)| format!("[{}, {}]", round(*a), round(*b))).collect();
    let comment: String = comment.lines().map(|l| format!("# {l}\n")).collect();
    let text = format!("{comment}[{}]\n", pairs.join(", "));
    std::fs::write(&path, text).map_err(|source| FaultsError::Io { path: path.clone(), source })?;
    Ok(path)
}

/// The fault-window file of a recording, if there is one: `<stem>.faults.yaml` or
/// `<name>.faults.yaml` beside it (`run.mcap` → `run.faults.yaml` or `run.mcap.faults.yaml`).
pub fn fault_windows_path(recording: &Path) -> Option<PathBuf> {
    let dir = recording.parent().unwrap_or(Path::new(""));
    let name = recording.file_name()?.to_string_lossy().into_owned();
    let stem = recording.file_stem()?.to_string_lossy().into_owned();
    [format!("{stem}.faults.yaml"), format!("{name}.faults.yaml")]
        .into_iter()
        .map(|n| dir.join(n))
        .find(|p| p.is_file())
}

/// Reads the fault windows of `recording`: `None` when it has no fault-window file. The file
/// holds [start_s, end_s] pairs in seconds since t_s (the first goal message), either as a
/// list (`[[7, 14], [30, 35.5]]`) or under `windows:`.
pub fn read_fault_windows(recording: &Path) -> Result<Option<Vec<(f64, f64)>>, FaultsError> {
    let Some(path) = fault_windows_path(recording) else { return Ok(None) };
    let text =
        std::fs::read_to_string(&path).map_err(|source| FaultsError::Io { path: path.clone(), source })?;
    parse_fault_windows(&text, &path).map(Some)
}

/// Parses fault-window YAML (see [`read_fault_windows`]); `path` names it in errors.
pub fn parse_fault_windows(text: &str, path: &Path) -> Result<Vec<(f64, f64)>, FaultsError> {
    #[derive(serde::Deserialize)]
    #[serde(untagged)]
    enum File {
        List(Vec<Vec<f64>>),
        Map { windows: Vec<Vec<f64>> },
    }
    let bad = |reason: String| FaultsError::Windows { path: path.to_owned(), reason };
    let file: File = serde_yaml::from_str(text).map_err(|e| {
        bad(format!("expected a list of [start_s, end_s] windows, or `windows:` with one ({e})"))
    })?;
    let (File::List(w) | File::Map { windows: w }) = file;
    w.into_iter()
        .enumerate()
        .map(|(i, pair)| match pair.as_slice() {
            [a, b] if a.is_finite() && b.is_finite() && *a >= 0.0 && a <= b => Ok((*a, *b)),
            _ => Err(bad(format!("window {}: {pair:?} is not [start_s, end_s] with 0 ≤ start ≤ end", i + 1))),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fault_windows_parse_in_both_shapes_and_refuse_reversed_ones() {
        let p = Path::new("x.faults.yaml");
        assert_eq!(parse_fault_windows("[[7, 14], [30, 35.5]]", p).unwrap(), vec![(7.0, 14.0), (30.0, 35.5)]);
        assert_eq!(parse_fault_windows("windows:\n  - [1, 2]\n", p).unwrap(), vec![(1.0, 2.0)]);
        let err = parse_fault_windows("[[14, 7]]", p).unwrap_err().to_string();
        assert!(err.contains("x.faults.yaml") && err.contains("window 1"), "{err}");
        assert!(parse_fault_windows("hello", p).is_err());
    }

    #[test]
    fn what_is_written_reads_back_under_the_first_name_looked_for() {
        let dir = tempfile::tempdir().expect("tempdir");
        let recording = dir.path().join("run.mcap");
        let written = write_fault_windows(&recording, &[(7.0, 14.004), (30.0, 35.5)], "a run\nof a test")
            .expect("write");
        assert_eq!(written, dir.path().join("run.faults.yaml"));
        assert_eq!(fault_windows_path(&recording), Some(written.clone()));
        assert_eq!(read_fault_windows(&recording).expect("read"), Some(vec![(7.0, 14.0), (30.0, 35.5)]));
        let text = std::fs::read_to_string(&written).expect("text");
        assert!(text.starts_with("# a run\n# of a test\n"), "{text}");
        assert_eq!(read_fault_windows(&dir.path().join("other.mcap")).expect("none"), None);
    }
}
