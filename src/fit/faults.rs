//! The fault-window file beside a recording (`<recording>.faults.yaml`): when, in seconds
//! since t_s, the run was degraded. `fit` and `evaluate` read it; `simulate` writes it.

use std::path::{Path, PathBuf};

use super::FitError;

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
pub fn read_fault_windows(recording: &Path) -> Result<Option<Vec<(f64, f64)>>, FitError> {
    let Some(path) = fault_windows_path(recording) else { return Ok(None) };
    let text =
        std::fs::read_to_string(&path).map_err(|source| FitError::Io { path: path.clone(), source })?;
    parse_fault_windows(&text, &path).map(Some)
}

/// Parses fault-window YAML (see [`read_fault_windows`]); `path` names it in errors.
pub fn parse_fault_windows(text: &str, path: &Path) -> Result<Vec<(f64, f64)>, FitError> {
    #[derive(serde::Deserialize)]
    #[serde(untagged)]
    enum File {
        List(Vec<Vec<f64>>),
        Map { windows: Vec<Vec<f64>> },
    }
    let bad = |reason: String| FitError::Windows { path: path.to_owned(), reason };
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
