//! Which files a reader opens, and how: regular files only, opened so that nothing can block
//! the open; a rosbag2 directory's storage files only from inside it, each once; and directory
//! walks that never follow a symbolic link.
//!
//! - A FIFO named `x.mcap` blocks `open(2)` until a writer comes, which in a batch directory is
//!   never; a device reads without end. `open_regular` opens with `O_NONBLOCK` (which a
//!   regular file ignores) and then checks the type of what it opened (`fstat`), so neither can
//!   hold up a read. SQLite opens `.db3` files itself, so they pass through `open_regular`
//!   first.
//! - A `metadata.yaml` names its storage files relative to its own directory. `inside`
//!   refuses a name that is absolute or goes through `..`, and one that resolves (through a
//!   symbolic link) to a file outside the directory: a bag cannot make the tool read a file it
//!   does not hold. A file listed twice, under any spelling, is read once ([`FileId`]).
//! - Walks ([`super::find_recordings`], a directory's storage files) look at each entry's own
//!   type (`lstat`): a symbolic link is never followed, so a link to `.` or to a directory
//!   above can neither loop nor leave the tree.

use std::fs::{File, Metadata};
use std::path::{Component, Path, PathBuf};

use super::RecordingError;

/// A file's identity, whatever it is called: its device and inode on Unix, its canonical path
/// elsewhere. Two names of one file (a hard link, `./a` and `a`, a symbolic link) have the
/// same identity; that is how a file listed twice is read once, and how an output is told to
/// be an input (`crate::output`).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct FileId {
    #[cfg(unix)]
    dev_ino: (u64, u64),
    #[cfg(not(unix))]
    canonical: PathBuf,
}

impl FileId {
    /// The identity of what `path` names (a symbolic link followed); `None` when it is not there.
    pub fn of(path: &Path) -> Option<Self> {
        let meta = std::fs::metadata(path).ok()?;
        Some(Self::from_metadata(path, &meta))
    }

    /// The identity of the file `path` whose metadata is `meta`.
    pub fn from_metadata(path: &Path, meta: &Metadata) -> Self {
        #[cfg(unix)]
        {
            use std::os::unix::fs::MetadataExt;
            let _ = path;
            Self { dev_ino: (meta.dev(), meta.ino()) }
        }
        #[cfg(not(unix))]
        {
            let _ = meta;
            Self { canonical: std::fs::canonicalize(path).unwrap_or_else(|_| path.to_owned()) }
        }
    }
}

/// What kind of file `meta` is, in words, for a refusal.
fn kind(meta: &Metadata) -> &'static str {
    let ty = meta.file_type();
    if ty.is_dir() {
        return "a directory";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if ty.is_fifo() {
            return "a FIFO";
        }
        if ty.is_socket() {
            return "a socket";
        }
        if ty.is_char_device() || ty.is_block_device() {
            return "a device";
        }
    }
    "not a regular file"
}

/// Opens `path` for reading if it is a regular file (a symbolic link to one is followed); a
/// FIFO, device or socket is refused without blocking (see the module doc).
pub(crate) fn open_regular(path: &Path) -> Result<File, RecordingError> {
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        // A FIFO opened for reading without O_NONBLOCK waits for a writer.
        options.custom_flags(libc::O_NONBLOCK);
    }
    let file = options.open(path).map_err(|e| RecordingError::io(path, e))?;
    let meta = file.metadata().map_err(|e| RecordingError::io(path, e))?;
    if !meta.is_file() {
        return Err(RecordingError::NotARecording {
            path: path.to_owned(),
            reason: format!("{}, not a regular file: only regular files are read", kind(&meta)),
        });
    }
    Ok(file)
}

/// The file `listed` (a `metadata.yaml` entry) inside the rosbag2 directory `dir`, refused when
/// it is absolute, goes through `..`, or resolves outside `dir` (see the module doc). A name
/// that is not there is given back joined, for the reader to report as missing.
pub(crate) fn inside(dir: &Path, listed: &str) -> Result<PathBuf, RecordingError> {
    let refuse = |why: &str| RecordingError::NotARecording {
        path: dir.to_owned(),
        reason: format!(
            "metadata.yaml lists `{}`, {why}: only files inside the bag's directory are read",
            listed.escape_debug()
        ),
    };
    let name = Path::new(listed);
    if listed.is_empty() {
        return Err(refuse("an empty name"));
    }
    if name.components().any(|c| !matches!(c, Component::Normal(_) | Component::CurDir)) {
        return Err(refuse(if name.has_root() { "an absolute path" } else { "a path through `..`" }));
    }
    let joined = dir.join(name);
    if let (Ok(file), Ok(root)) = (std::fs::canonicalize(&joined), std::fs::canonicalize(dir))
        && !file.starts_with(&root)
    {
        return Err(refuse("which resolves outside it"));
    }
    Ok(joined)
}

/// The regular files directly in `dir` (not through a symbolic link) whose names end in `.ext`,
/// sorted.
pub(crate) fn files_with_extension(dir: &Path, ext: &str) -> Result<Vec<PathBuf>, RecordingError> {
    let entries = std::fs::read_dir(dir).map_err(|e| RecordingError::io(dir, e))?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(Result::ok)
        .filter(|e| e.file_type().is_ok_and(|t| t.is_file()))
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == ext))
        .collect();
    files.sort();
    Ok(files)
}

/// The directory entries of `dir` that are directories or regular files in their own right
/// (symbolic links, FIFOs and devices left out), sorted by path: what a walk descends into or
/// takes.
pub(crate) fn walk_entries(dir: &Path) -> Vec<(PathBuf, bool)> {
    let Ok(entries) = std::fs::read_dir(dir) else { return Vec::new() };
    let mut out: Vec<(PathBuf, bool)> = entries
        .filter_map(Result::ok)
        .filter_map(|e| {
            let ty = e.file_type().ok()?;
            (ty.is_dir() || ty.is_file()).then(|| (e.path(), ty.is_dir()))
        })
        .collect();
    out.sort();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_out_of_the_directory_are_refused_and_names_in_it_kept() {
        let root = tempfile::tempdir().unwrap();
        let bag = root.path().join("bag");
        std::fs::create_dir(&bag).unwrap();
        std::fs::write(bag.join("a.mcap"), b"x").unwrap();
        std::fs::write(root.path().join("secret.mcap"), b"x").unwrap();
        assert_eq!(inside(&bag, "a.mcap").unwrap(), bag.join("a.mcap"));
        assert_eq!(inside(&bag, "./a.mcap").unwrap(), bag.join("./a.mcap"));
        // Not there: given back for the reader to say so.
        assert_eq!(inside(&bag, "b.mcap").unwrap(), bag.join("b.mcap"));
        for (name, why) in [
            ("../secret.mcap", "through `..`"),
            ("sub/../../secret.mcap", "through `..`"),
            ("/etc/passwd", "absolute"),
            ("", "empty"),
        ] {
            let e = inside(&bag, name).unwrap_err().to_string();
            assert!(e.contains(why) && e.contains("only files inside"), "{name}: {e}");
        }
        #[cfg(unix)]
        {
            std::os::unix::fs::symlink(root.path().join("secret.mcap"), bag.join("link.mcap")).unwrap();
            let e = inside(&bag, "link.mcap").unwrap_err().to_string();
            assert!(e.contains("resolves outside"), "{e}");
        }
    }

    #[cfg(unix)]
    #[test]
    #[allow(unsafe_code, reason = "mkfifo makes the FIFO case: libc, unsafe by its signature")]
    fn a_fifo_is_refused_without_blocking() {
        let dir = tempfile::tempdir().unwrap();
        let fifo = dir.path().join("x.mcap");
        let c = std::ffi::CString::new(fifo.as_os_str().as_encoded_bytes()).unwrap();
        // SAFETY: a valid NUL-terminated path; mkfifo only creates the file.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
        let e = open_regular(&fifo).unwrap_err().to_string();
        assert!(e.contains("a FIFO") && e.contains("x.mcap"), "{e}");
        let e = open_regular(Path::new("/dev/null")).unwrap_err().to_string();
        assert!(e.contains("a device"), "{e}");
        let e = open_regular(dir.path()).unwrap_err().to_string();
        assert!(e.contains("directory"), "{e}");
    }
}
