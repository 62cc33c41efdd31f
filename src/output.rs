//! Where results are written: atomically, and never over or inside an input.
//!
//! Every file this tool writes (`analyze`'s CSV, JSON and MCAP, the batch CSV and plot, the
//! shards' Parquet, the evaluation's JSON, a profile, the simulator's and the monitor's MCAP
//! recordings, which go through the same MCAP writer) is written to a hidden temporary name
//! beside it ([`temp_name`]), synced and renamed over its path ([`AtomicWrite`]). A reader sees
//! the old file or the new one whole; a write that fails leaves the path as it was, and one
//! killed part way leaves only the hidden temporary file.
//!
//! Before anything is read, [`check`] refuses an output that is, or lies inside, one of the
//! command's inputs. It compares file identities (device and inode, [`FileId`]), not names, so
//! that `./x`, `bag/../bag/x`, a hard link or a symbolic link are all seen to be the input:
//! `analyze bag/ --out bag/bag_0.mcap --with-input` wrote the export over the file it was
//! copying from.

use std::collections::HashMap;
use std::fs::File;
use std::io;
use std::path::{Path, PathBuf};

use crate::recording::files::FileId;

/// The hidden temporary name `path` is written under before the rename: in the same directory
/// (a rename across file systems is not atomic), with a leading dot and no extension of its own
/// so that no reader's glob picks it up, and this process's id so that two writers of one path
/// cannot interleave.
pub fn temp_name(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// A file being written under its [`temp_name`], renamed over its path by
/// [`AtomicWrite::commit`]; dropped without a commit, the temporary file is removed.
#[derive(Debug)]
pub struct AtomicWrite {
    path: PathBuf,
    temp: PathBuf,
    committed: bool,
}

impl AtomicWrite {
    /// The write of `path`, under [`temp_name`].
    pub fn new(path: &Path) -> Self {
        Self { path: path.to_owned(), temp: temp_name(path), committed: false }
    }

    /// The write of `path` under [`temp_name`] with `path`'s extension after it, for a writer
    /// that picks its format by the extension (the plot's PNG).
    pub fn keeping_extension(path: &Path) -> Self {
        let mut temp = temp_name(path).into_os_string();
        if let Some(ext) = path.extension() {
            temp.push(".");
            temp.push(ext);
        }
        Self { path: path.to_owned(), temp: temp.into(), committed: false }
    }

    /// The path the file will have.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The temporary path it is written at.
    pub fn temp(&self) -> &Path {
        &self.temp
    }

    /// Creates (or empties) the temporary file.
    pub fn create(&self) -> io::Result<File> {
        File::create(&self.temp)
    }

    /// Syncs `file` (the one [`Self::create`] gave, written), renames it over the path, and syncs
    /// the directory so that the rename survives a crash.
    pub fn commit(mut self, file: File) -> io::Result<()> {
        file.sync_all()?;
        drop(file);
        std::fs::rename(&self.temp, &self.path)?;
        self.committed = true;
        let dir = self.path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
        if let Ok(d) = File::open(dir) {
            // Not every file system syncs a directory; the rename is done either way.
            let _ = d.sync_all();
        }
        Ok(())
    }

    /// [`Self::commit`] of a temporary file that another writer wrote and closed (by
    /// [`Self::temp`]).
    pub fn commit_written(self) -> io::Result<()> {
        let file = File::options().read(true).write(true).open(&self.temp)?;
        self.commit(file)
    }
}

impl Drop for AtomicWrite {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_file(&self.temp);
        }
    }
}

/// Writes `path` atomically ([`AtomicWrite`]) through `write`.
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut io::BufWriter<File>) -> io::Result<()>,
) -> io::Result<()> {
    let target = AtomicWrite::new(path);
    let mut out = io::BufWriter::new(target.create()?);
    write(&mut out)?;
    let file = out.into_inner().map_err(io::IntoInnerError::into_error)?;
    target.commit(file)
}

/// An output refused because writing it would touch an input.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum Overlap {
    /// Two outputs of one command name one file.
    #[error("{} and {}: two outputs in one file; give each its own", first.display(), second.display())]
    TwoOutputs {
        /// The first as given.
        first: PathBuf,
        /// The second as given.
        second: PathBuf,
    },
    /// The output is an input (by identity).
    #[error(
        "{}: is the input {}; refused, so that the input is not destroyed",
        output.display(),
        input.display()
    )]
    IsAnInput {
        /// The output as given.
        output: PathBuf,
        /// The input as given.
        input: PathBuf,
    },
    /// The output lies inside an input directory (a rosbag2 directory, a batch's directory).
    #[error(
        "{}: lies inside the input {}; write it elsewhere, so that the input is not changed",
        output.display(),
        input.display()
    )]
    InsideAnInput {
        /// The output as given.
        output: PathBuf,
        /// The input directory as given.
        input: PathBuf,
    },
}

/// Refuses two of `outputs` that name one file, and any of `outputs` that is, or lies inside,
/// one of `inputs`, by identity (see the module doc). An output or input that does not exist yet is no input's; an output's
/// directories are compared from the deepest one that exists, resolved, up to the root.
pub fn check(outputs: &[&Path], inputs: &[&Path]) -> Result<(), Overlap> {
    // By name, since outputs need not exist yet: two that resolve to one path would overwrite
    // each other.
    for (i, first) in outputs.iter().enumerate() {
        let same = |second: &&&Path| lexical(first).is_some() && lexical(first) == lexical(second);
        if let Some(second) = outputs[i + 1..].iter().find(same) {
            return Err(Overlap::TwoOutputs { first: first.to_path_buf(), second: second.to_path_buf() });
        }
    }
    let ids: HashMap<FileId, &Path> = inputs.iter().filter_map(|p| Some((FileId::of(p)?, *p))).collect();
    if ids.is_empty() {
        return Ok(());
    }
    for &output in outputs {
        if let Some(input) = FileId::of(output).and_then(|id| ids.get(&id)) {
            return Err(Overlap::IsAnInput { output: output.to_owned(), input: input.to_path_buf() });
        }
        // The deepest existing directory holding the output, with every link and `..` resolved,
        // so that its ancestors are the directories the output really lies in.
        let Ok(absolute) = std::path::absolute(output) else { continue };
        let Some(dir) = absolute.ancestors().skip(1).find_map(|a| std::fs::canonicalize(a).ok()) else {
            continue;
        };
        for a in dir.ancestors() {
            if let Some(input) = FileId::of(a).and_then(|id| ids.get(&id)) {
                return Err(Overlap::InsideAnInput { output: output.to_owned(), input: input.to_path_buf() });
            }
        }
    }
    Ok(())
}

/// `path` made absolute with `.` and `..` taken out by name (what `std::path::absolute` keeps on
/// Unix); `None` when there is no current directory to make it absolute from.
fn lexical(path: &Path) -> Option<PathBuf> {
    use std::path::Component;
    let mut out = PathBuf::new();
    for c in std::path::absolute(path).ok()?.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_outputs_in_one_file_are_refused_however_spelt() {
        let root = tempfile::tempdir().unwrap();
        let (a, b) = (root.path().join("out.csv"), root.path().join("sub/../out.csv"));
        assert!(matches!(
            check(&[&a, &root.path().join("x.mcap"), &a], &[]),
            Err(Overlap::TwoOutputs { .. })
        ));
        assert!(matches!(check(&[&a, &b], &[]), Err(Overlap::TwoOutputs { .. })));
        assert_eq!(check(&[&a, &root.path().join("out.mcap")], &[]), Ok(()));
    }

    #[test]
    fn an_output_over_or_inside_an_input_is_refused_by_identity_not_by_name() {
        let root = tempfile::tempdir().unwrap();
        let bag = root.path().join("bag");
        std::fs::create_dir(&bag).unwrap();
        let file = bag.join("bag_0.mcap");
        std::fs::write(&file, b"x").unwrap();
        let elsewhere = root.path().join("out.csv");
        assert_eq!(check(&[&elsewhere], &[&bag]), Ok(()));
        assert_eq!(check(&[&root.path().join("bag/../out.csv")], &[&bag]), Ok(()));
        // Inside the directory, not yet there, or there.
        for out in [bag.join("new.csv"), bag.join("sub/deeper/new.csv"), file.clone()] {
            assert!(
                matches!(check(&[&out], &[&bag]), Err(Overlap::InsideAnInput { .. })),
                "{}",
                out.display()
            );
        }
        // The file itself, under another spelling and through a hard link.
        let spelled = root.path().join("bag/./../bag/bag_0.mcap");
        assert!(matches!(check(&[&spelled], &[&file]), Err(Overlap::IsAnInput { .. })));
        let linked = root.path().join("hard.mcap");
        std::fs::hard_link(&file, &linked).unwrap();
        assert!(matches!(check(&[&linked], &[&file]), Err(Overlap::IsAnInput { .. })));
        #[cfg(unix)]
        {
            let link = root.path().join("link");
            std::os::unix::fs::symlink(&bag, &link).unwrap();
            assert!(matches!(check(&[&link.join("x.csv")], &[&bag]), Err(Overlap::InsideAnInput { .. })));
        }
        let e = check(&[&file], &[&bag]).unwrap_err().to_string();
        assert!(e.contains("bag_0.mcap") && e.contains("inside the input"), "{e}");
    }

    #[test]
    fn an_atomic_write_leaves_the_old_file_until_its_commit_and_nothing_when_dropped() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.csv");
        std::fs::write(&path, b"old").unwrap();
        let target = AtomicWrite::new(&path);
        let mut f = target.create().unwrap();
        std::io::Write::write_all(&mut f, b"new").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"old");
        target.commit(f).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"new");
        let dropped = AtomicWrite::new(&path);
        let temp = dropped.temp().to_owned();
        drop(dropped.create().unwrap());
        assert!(temp.exists());
        drop(dropped);
        assert!(!temp.exists());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "only out.csv is left");
    }
}
