//! rosbag2 directories: what `metadata.yaml` says about the bag, and which reader takes it.
//!
//! A rosbag2 directory is a `metadata.yaml` and the storage files it lists in
//! `relative_file_paths`, in recording order. The storage is named by `storage_identifier`:
//! `mcap` (the default from Iron on) goes to [`super::mcap`], `sqlite3` (the default through
//! Humble) to [`super::db3`]. `compression_mode` (`FILE` or `MESSAGE`) and `compression_format`
//! say how the files or the messages in them are compressed; the reader of the storage decides
//! what it takes. The rest of the file (counts, durations, QoS) is not used: the storage files
//! themselves say what they hold, and they are what is read.
//!
//! A directory without `metadata.yaml` is taken as the storage files it holds, sorted: its
//! `.mcap` files, or else its `.db3` files.
//!
//! The files listed must lie inside the directory, and each is read once however often it is
//! listed ([`super::files`]); `metadata.yaml` itself is read no further than
//! [`MAX_METADATA_BYTES`].

use std::collections::HashSet;
use std::io::Read as _;
use std::path::{Path, PathBuf};

use super::RecordingError;
use super::budget::MAX_METADATA_BYTES;
pub(crate) use super::files::files_with_extension;
use super::files::{FileId, inside, open_regular};

/// What a rosbag2 directory's `metadata.yaml` says about its storage.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub(crate) struct Metadata {
    /// `storage_identifier`, when given (`mcap`, `sqlite3`).
    pub storage: Option<String>,
    /// `relative_file_paths`, as listed (see [`Metadata::files`]).
    pub listed: Vec<String>,
    /// `compression_mode` (`FILE`, `MESSAGE`), when given and not empty.
    pub compression_mode: Option<String>,
    /// `compression_format` (`zstd`), when given and not empty.
    pub compression_format: Option<String>,
}

impl Metadata {
    /// The files listed, each inside `dir` ([`inside`]: a name out of it is refused), in the
    /// order listed, each once: a second listing of a file (under any spelling) is dropped, so
    /// that its messages are not read twice nor its copy made twice.
    pub(crate) fn files(&self, dir: &Path) -> Result<Vec<PathBuf>, RecordingError> {
        let mut seen: HashSet<FileId> = HashSet::new();
        let mut out = Vec::new();
        for name in &self.listed {
            let path = inside(dir, name)?;
            // A file not there has no identity yet: it is kept, for the reader to report.
            if FileId::of(&path).is_none_or(|id| seen.insert(id)) {
                out.push(path);
            }
        }
        Ok(out)
    }
}

/// Reads `dir/metadata.yaml`: `None` when there is none.
pub(crate) fn read_metadata(dir: &Path) -> Result<Option<Metadata>, RecordingError> {
    let path = dir.join("metadata.yaml");
    if !path.exists() {
        return Ok(None);
    }
    let file = open_regular(&path)?;
    let mut bytes = Vec::new();
    file.take(MAX_METADATA_BYTES + 1).read_to_end(&mut bytes).map_err(|e| RecordingError::io(&path, e))?;
    if bytes.len() as u64 > MAX_METADATA_BYTES {
        return Err(RecordingError::Corrupt {
            path,
            reason: format!("longer than {} MiB, which no rosbag2 writes", MAX_METADATA_BYTES >> 20),
        });
    }
    let text = String::from_utf8(bytes)
        .map_err(|e| RecordingError::Corrupt { path: path.clone(), reason: format!("not UTF-8: {e}") })?;
    let yaml: serde_yaml::Value = serde_yaml::from_str(&text)
        .map_err(|e| RecordingError::Corrupt { path: path.clone(), reason: e.to_string() })?;
    Ok(Some(parse(&yaml)))
}

/// The storage fields of a bag's metadata: `yaml` is the whole file (under
/// `rosbag2_bagfile_information`) or, as the `metadata` table of an SQLite bag holds it, that
/// key's value alone.
pub(crate) fn parse(yaml: &serde_yaml::Value) -> Metadata {
    let info = match yaml.get("rosbag2_bagfile_information") {
        Some(info) => info,
        None => yaml,
    };
    let text = |key: &str| info[key].as_str().filter(|s| !s.is_empty()).map(str::to_owned);
    Metadata {
        storage: text("storage_identifier"),
        listed: info["relative_file_paths"]
            .as_sequence()
            .map(|list| list.iter().filter_map(|v| v.as_str()).map(str::to_owned).collect())
            .unwrap_or_default(),
        compression_mode: text("compression_mode"),
        compression_format: text("compression_format"),
    }
}

/// The storage of a rosbag2 directory, which says which reader opens it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Storage {
    /// `storage_identifier: sqlite3`: `.db3` files.
    Sqlite3,
    /// `storage_identifier: mcap`: `.mcap` files.
    Mcap,
}

/// Whether `path` is named as a rosbag2 SQLite file (`.db3`, or `.db3.zstd` compressed).
pub(crate) fn is_db3_name(path: &Path) -> bool {
    let name = path.file_name().map(|n| n.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
    name.ends_with(".db3") || name.ends_with(".db3.zstd")
}

/// The storage of the rosbag2 directory `dir`: its `metadata.yaml`'s `storage_identifier`, or,
/// where it names none, what its files are (MCAP first, as rosbag2 has written since Iron).
/// The readers are dispatched in [`super::open`], so that this module, which both readers use
/// for the metadata, imports neither. With it the metadata as parsed (empty where the directory
/// has no `metadata.yaml`), for the reader to take rather than read and check it again.
pub(crate) fn storage(dir: &Path) -> Result<(Storage, Metadata), RecordingError> {
    let metadata = read_metadata(dir)?;
    let storage = storage_of(dir, metadata.as_ref())?;
    Ok((storage, metadata.unwrap_or_default()))
}

/// [`storage`] from what was read.
fn storage_of(dir: &Path, metadata: Option<&Metadata>) -> Result<Storage, RecordingError> {
    match metadata.and_then(|m| m.storage.as_deref()) {
        Some("sqlite3") => Ok(Storage::Sqlite3),
        Some("mcap") => Ok(Storage::Mcap),
        Some(other) => Err(RecordingError::NotARecording {
            path: dir.to_owned(),
            reason: format!("rosbag2 storage `{other}` is not read (mcap and sqlite3 are)"),
        }),
        None => {
            let listed = metadata.map(|m| m.listed.as_slice()).unwrap_or_default();
            let is_db3 = if listed.is_empty() {
                files_with_extension(dir, "mcap")?.is_empty() && !files_with_extension(dir, "db3")?.is_empty()
            } else {
                listed.iter().all(|p| is_db3_name(Path::new(p)))
            };
            Ok(if is_db3 { Storage::Sqlite3 } else { Storage::Mcap })
        }
    }
}
