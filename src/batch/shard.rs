//! Fleet scale: one experiment split into shards that a cluster engine (a Kubernetes Indexed
//! Job, a Slurm job array, Ray tasks) runs as separate processes on separate machines, each
//! writing its part of the results as Parquet under one shared directory; `batch reduce`
//! (`reduce.rs`) then prints and writes what an unsharded `batch` would.
//!
//! The model:
//!
//! - Every shard lists the same recordings, in the same order: the lines of a manifest (one
//!   path a line, `#` comments; a relative path is taken from the manifest's folder) or what
//!   [`super::collect_recordings`] finds under the paths given. A recording's place in that
//!   list ([`Listed::index`]) is the order `batch reduce` restores.
//! - A recording's id is a hash of its path *as given* (the manifest's line, or the path found
//!   under a directory argument), as 16 hex digits ([`recording_id`]): FNV-1a 64 of the path's
//!   bytes, then MurmurHash3's 64-bit finaliser ([`path_hash`]). It is written out here rather
//!   than taken from `std` because std's hasher is seeded at random per process, and the id
//!   must be the same in every shard, on every machine, in every release: it names the
//!   recording's partition (`ticks/recording=<id>`) and decides its shard. It is not a
//!   cryptographic hash; nothing here needs one.
//! - Shard I of N ([`Shard`], 0 ≤ I < N) takes the recordings whose hash is I modulo N: each
//!   recording falls in exactly one shard, and a shard needs no other's list.
//! - A shard is idempotent and resumable, because engines retry: each file is written to a
//!   temporary name and renamed; a recording whose ticks file exists with the same path, size,
//!   modification time, profile hash and tool version in its footer is not analysed again, its
//!   row read back from there. A shard killed mid-way and rerun gives the same files, byte for
//!   byte. A recording that cannot be read is an `error` row, analysed again by the next run
//!   (the cause may have been passing, as storage often is).

use std::path::{Path, PathBuf};

use rayon::prelude::*;

use super::parquet::{self, PART};
use super::{
    BatchError, BatchOptions, Failure, Fingerprint, RecordingRow, Row, Unanalysed, analyze_one, label,
};
use crate::profile::Profile;

/// FNV-1a, 64 bits: a fixed, unseeded hash (see the module's documentation for why).
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
    const PRIME: u64 = 0x0000_0100_0000_01b3;
    bytes.iter().fold(OFFSET, |h, b| (h ^ u64::from(*b)).wrapping_mul(PRIME))
}

/// MurmurHash3's 64-bit finaliser: a bijection that makes every output bit depend on every
/// input bit.
pub fn fmix64(mut h: u64) -> u64 {
    h ^= h >> 33;
    h = h.wrapping_mul(0xff51_afd7_ed55_8ccd);
    h ^= h >> 33;
    h = h.wrapping_mul(0xc4ce_b9fe_1a85_ec53);
    h ^ (h >> 33)
}

/// The hash of a path as given: [`fmix64`] of [`fnv1a64`] of its bytes (on Unix the path's own
/// bytes; elsewhere the platform's encoding of it, stable on that platform). FNV-1a alone
/// will not do for the shard, the hash modulo N: a multiplication carries bits only upwards,
/// so its low bits depend only on the low bits of the bytes (modulo 2, the parity of the
/// characters' codes), and paths that differ in a digit or two fall in a few shards. The
/// finaliser, a bijection, adds no collision.
pub fn path_hash(path: &Path) -> u64 {
    fmix64(fnv1a64(path.as_os_str().as_encoded_bytes()))
}

/// A recording's id: [`path_hash`] of its path as given, as 16 lower-case hex digits.
pub fn recording_id(path: &Path) -> String {
    format!("{:016x}", path_hash(path))
}

/// The hash of a profile: FNV-1a 64 of its canonical YAML ([`Profile::to_yaml`] without a
/// header, every setting written out), as 16 hex digits. Two profiles that analyse alike
/// hash alike wherever they were loaded from.
pub fn profile_hash(profile: &Profile) -> String {
    format!("{:016x}", fnv1a64(profile.to_yaml(&[]).as_bytes()))
}

/// This tool's version, as written in every row: a row from another version is analysed
/// again.
pub const TOOL_VERSION: &str = env!("CARGO_PKG_VERSION");

/// Why the shard to run could not be worked out.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ShardError {
    /// `--shard` is not `I/N` with 0 ≤ I < N.
    #[error("`{given}`: a shard is I/N with 0 ≤ I < N (e.g. 0/4 … 3/4)")]
    Syntax {
        /// What was given.
        given: String,
    },
    /// An environment variable the shard is read from holds no usable number.
    #[error("{var}={value}: not a shard index (a whole number, and below the shard count {count})")]
    Env {
        /// The variable.
        var: &'static str,
        /// Its value.
        value: String,
        /// The number of shards it must be below (0 where none is known yet).
        count: usize,
    },
    /// `--shards N` was given outside a Kubernetes Indexed Job.
    #[error(
        "--shards {count} takes this shard's index from JOB_COMPLETION_INDEX (a Kubernetes Indexed Job), which is not set; give --shard I/{count}"
    )]
    NoIndex {
        /// The N given.
        count: usize,
    },
    /// Inside a Kubernetes Indexed Job without `--shards N`: every pod would score everything.
    #[error(
        "JOB_COMPLETION_INDEX is set (a Kubernetes Indexed Job) but --shards N is not: give the Job's completions as --shards"
    )]
    NoCount,
    /// `--shards 0`.
    #[error("--shards must be at least 1")]
    ZeroShards,
    /// More shards than [`MAX_SHARDS`].
    #[error("{count} shards: at most {MAX_SHARDS} are run", count = .0)]
    TooManyShards(usize),
}

/// Most shards a run may have: far more than any cluster runs, and few enough that listing a
/// run's shards (`batch reduce`) costs nothing. A directory named `shard=0-of-4000000000` made
/// `reduce` build a list of 4·10⁹ shards.
pub const MAX_SHARDS: usize = 1 << 20;

/// Shard `index` of `count` (0 ≤ index < count).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Shard {
    /// Which shard, from 0.
    pub index: usize,
    /// How many shards.
    pub count: usize,
}

impl Shard {
    /// The whole experiment as one shard.
    pub const ONE: Shard = Shard { index: 0, count: 1 };

    /// Shard `index` of `count`, if 0 ≤ index < count ≤ [`MAX_SHARDS`].
    pub fn new(index: usize, count: usize) -> Option<Self> {
        (index < count && count <= MAX_SHARDS).then_some(Self { index, count })
    }

    /// Whether the recording with hash `hash` ([`path_hash`]) falls in this shard.
    pub fn contains(self, hash: u64) -> bool {
        hash % self.count as u64 == self.index as u64
    }

    /// The partition directory's name, `shard=I-of-N`.
    pub fn partition(self) -> String {
        format!("shard={}-of-{}", self.index, self.count)
    }

    /// Reads a partition name back ([`Shard::partition`]).
    pub fn from_partition(name: &str) -> Option<Self> {
        let (i, n) = name.strip_prefix("shard=")?.split_once("-of-")?;
        Self::new(i.parse().ok()?, n.parse().ok()?)
    }

    /// The shard to run: `explicit` (`--shard I/N`) if given; else, with `shards`
    /// (`--shards N`), the index in `JOB_COMPLETION_INDEX` (a Kubernetes Indexed Job); else a
    /// Slurm array task's (`SLURM_ARRAY_TASK_ID` less `SLURM_ARRAY_TASK_MIN`, of
    /// `SLURM_ARRAY_TASK_COUNT`); else [`Shard::ONE`]. `env` reads a variable (the process's
    /// environment in the command; a table in tests).
    pub fn resolve(
        explicit: Option<Shard>,
        shards: Option<usize>,
        env: &dyn Fn(&str) -> Option<String>,
    ) -> Result<Shard, ShardError> {
        if let Some(s) = explicit {
            return Ok(s);
        }
        let number = |var: &'static str, count: usize| -> Result<Option<usize>, ShardError> {
            match env(var) {
                None => Ok(None),
                Some(v) => {
                    v.trim().parse().map(Some).map_err(|_| ShardError::Env { var, value: v.clone(), count })
                }
            }
        };
        if let Some(count) = shards {
            if count == 0 {
                return Err(ShardError::ZeroShards);
            }
            if count > MAX_SHARDS {
                return Err(ShardError::TooManyShards(count));
            }
            let index = number("JOB_COMPLETION_INDEX", count)?.ok_or(ShardError::NoIndex { count })?;
            return Shard::new(index, count).ok_or_else(|| ShardError::Env {
                var: "JOB_COMPLETION_INDEX",
                value: index.to_string(),
                count,
            });
        }
        if env("JOB_COMPLETION_INDEX").is_some() {
            return Err(ShardError::NoCount);
        }
        if let (Some(id), Some(count)) =
            (number("SLURM_ARRAY_TASK_ID", 0)?, number("SLURM_ARRAY_TASK_COUNT", 0)?)
        {
            // `--array=1-8` numbers the tasks from 1; a stepped array (`0-15:2`) cannot be
            // mapped onto 0..N and is refused by the range check.
            let min = number("SLURM_ARRAY_TASK_MIN", count)?.unwrap_or(0);
            let bad = || ShardError::Env { var: "SLURM_ARRAY_TASK_ID", value: id.to_string(), count };
            let index = id.checked_sub(min).ok_or_else(bad)?;
            return Shard::new(index, count).ok_or_else(bad);
        }
        Ok(Shard::ONE)
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl std::str::FromStr for Shard {
    type Err = ShardError;

    /// `I/N`, 0 ≤ I < N.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let syntax = || ShardError::Syntax { given: s.to_owned() };
        let (i, n) = s.trim().split_once('/').ok_or_else(syntax)?;
        let (i, n) = (i.trim().parse().map_err(|_| syntax())?, n.trim().parse().map_err(|_| syntax())?);
        Shard::new(i, n).ok_or_else(syntax)
    }
}

/// One recording of the experiment's list.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Listed {
    /// Its place in the list, from 0.
    pub index: usize,
    /// [`path_hash`] of its path as given.
    pub hash: u64,
    /// [`recording_id`]: the same hash in hex.
    pub id: String,
    /// The path it is opened at (a manifest's relative line joined to the manifest's folder).
    pub path: PathBuf,
}

impl Listed {
    fn new(index: usize, given: &Path, path: PathBuf) -> Self {
        let hash = path_hash(given);
        Self { index, hash, id: format!("{hash:016x}"), path }
    }
}

/// The paths of a manifest's text: one a line, blank lines skipped, `#` starting a comment
/// at the start of a line or after a blank (so a `#` inside a file name is kept), the rest
/// trimmed; each path once, in order.
pub fn parse_manifest(text: &str) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    // A manifest of 100 000 lines: a search of the list per line would be quadratic.
    let mut seen: std::collections::HashSet<&str> = std::collections::HashSet::new();
    for line in text.lines() {
        let mut end = line.len();
        let mut prev_blank = true;
        for (i, c) in line.char_indices() {
            if c == '#' && prev_blank {
                end = i;
                break;
            }
            prev_blank = c.is_whitespace();
        }
        let path = line[..end].trim();
        if !path.is_empty() && seen.insert(path) {
            out.push(path.to_owned());
        }
    }
    out
}

/// The recordings of the manifest at `manifest`: [`parse_manifest`], each id the hash of the
/// line, a relative line opened from the manifest's folder. A line naming a file that does not
/// exist is listed all the same (it becomes an `error` row: a catalogue may be ahead of the
/// storage, and one bad line must not stop the shard).
pub fn read_manifest(manifest: &Path) -> Result<Vec<Listed>, BatchError> {
    let text = std::fs::read_to_string(manifest)
        .map_err(|source| BatchError::Io { path: manifest.to_owned(), source })?;
    let dir = manifest.parent().unwrap_or(Path::new(""));
    Ok(parse_manifest(&text)
        .iter()
        .enumerate()
        .map(|(index, line)| {
            let given = Path::new(line);
            let path = if given.is_absolute() { given.to_owned() } else { dir.join(given) };
            Listed::new(index, given, path)
        })
        .collect())
}

/// The recordings under `inputs`, as [`super::collect_recordings`] finds them (and with its
/// errors), each id the hash of the path found.
pub fn list_paths(inputs: &[PathBuf]) -> Result<Vec<Listed>, BatchError> {
    Ok(super::collect_recordings(inputs)?
        .into_iter()
        .enumerate()
        .map(|(index, path)| Listed::new(index, &path, path.clone()))
        .collect())
}

/// The recordings of `list` that fall in `shard`, in list order.
pub fn select(list: &[Listed], shard: Shard) -> Vec<&Listed> {
    list.iter().filter(|l| shard.contains(l.hash)).collect()
}

/// `DIR/ticks/recording=<id>/part-0.parquet`.
pub fn ticks_path(out: &Path, id: &str) -> PathBuf {
    out.join("ticks").join(format!("recording={id}")).join(PART)
}

/// `DIR/recordings/shard=I-of-N/part-0.parquet`.
pub fn recordings_path(out: &Path, shard: Shard) -> PathBuf {
    out.join("recordings").join(shard.partition()).join(PART)
}

/// One shard's run.
#[derive(Debug, Clone, Copy)]
pub struct ShardJob<'a> {
    /// The whole experiment's list (every shard's), from [`read_manifest`] or [`list_paths`].
    pub recordings: &'a [Listed],
    /// Which part of it to score.
    pub shard: Shard,
    /// The output directory.
    pub out: &'a Path,
    /// The profile.
    pub profile: &'a Profile,
    /// Where the profile came from, as `batch` prints it (`built-in husky`, a path).
    pub profile_source: &'a str,
    /// How rows are labelled.
    pub options: BatchOptions,
}

/// What a shard did.
#[derive(Debug, Clone, PartialEq)]
pub struct ShardReport {
    /// The shard.
    pub shard: Shard,
    /// Its rows, in list order, as written.
    pub rows: Vec<RecordingRow>,
    /// Recordings analysed in this run.
    pub analysed: usize,
    /// Recordings whose results were already there, up to date.
    pub reused: usize,
    /// The recordings file written.
    pub file: PathBuf,
}

impl ShardReport {
    /// The `error` rows.
    pub fn errors(&self) -> impl Iterator<Item = (&Path, &str)> {
        self.rows.iter().filter_map(|r| r.outcome.as_ref().err().map(|e| (r.path.as_path(), e.0.as_str())))
    }
}

/// Runs one shard: the recordings of `job.shard` analysed in parallel on rayon's pool (each
/// task holds one recording's analysis, written as its ticks file and dropped before the
/// next: memory does not grow with the number of recordings), the up-to-date ones skipped,
/// then the shard's recordings file. `done` is called as each recording analysed finishes.
/// An error is only an output that could not be written; a recording that cannot be read is
/// an `error` row.
pub fn run_shard(job: &ShardJob<'_>, done: &(dyn Fn() + Sync)) -> Result<ShardReport, BatchError> {
    let profile_hash = profile_hash(job.profile);
    let mine = select(job.recordings, job.shard);
    let row_of = |l: &Listed, fingerprint: Fingerprint, outcome: Result<Row, Unanalysed>| RecordingRow {
        id: l.id.clone(),
        index: l.index,
        path: l.path.clone(),
        label: label(&l.path, job.options.label_depth),
        fingerprint,
        profile_hash: profile_hash.clone(),
        profile_source: job.profile_source.to_owned(),
        tool_version: TOOL_VERSION.to_owned(),
        outcome,
    };
    // Up to date: the footer of the ticks file says it was computed from this very file under
    // this profile by this version.
    let reused = |l: &Listed, fingerprint: &Fingerprint| -> Option<Row> {
        let stamp = parquet::read_ticks_stamp(&ticks_path(job.out, &l.id))?;
        let same = stamp.path == l.path
            && stamp.fingerprint == *fingerprint
            && stamp.profile_hash == profile_hash
            && stamp.tool_version == TOOL_VERSION;
        same.then_some(stamp.row)
    };
    let results: Vec<(RecordingRow, bool)> = mine
        .par_iter()
        .map(|l| -> Result<(RecordingRow, bool), BatchError> {
            let ticks = ticks_path(job.out, &l.id);
            if let Some(dir) = ticks.parent() {
                parquet::remove_stale_temps(dir, PART);
            }
            // A file that is not there has no fingerprint; its row says why it was not read.
            let fingerprint = Fingerprint::of(&l.path).unwrap_or_default();
            if let Some(mut row) = reused(l, &fingerprint) {
                row.file = l.path.clone();
                row.label = label(&l.path, job.options.label_depth);
                return Ok((row_of(l, fingerprint, Ok(row)), false));
            }
            let outcome = analyze_one(&l.path, job.profile, &|file, _info, analysis| {
                let row = Row::new(file, label(&l.path, job.options.label_depth), &analysis);
                let rec = row_of(l, fingerprint, Ok(row.clone()));
                parquet::write_ticks(&ticks, &analysis, &rec, &row)?;
                Ok::<_, BatchError>(rec)
            });
            done();
            match outcome {
                Ok(written) => Ok((written?, true)),
                Err(Failure { reason, .. }) => {
                    // Ticks left from an earlier, readable version of the file would be
                    // stale: the table holds no ticks for an `error` row.
                    remove_ticks(&ticks)?;
                    Ok((row_of(l, fingerprint, Err(Unanalysed(reason))), true))
                }
            }
        })
        .collect::<Result<_, _>>()?;
    let analysed = results.iter().filter(|(_, a)| *a).count();
    let rows: Vec<RecordingRow> = results.into_iter().map(|(r, _)| r).collect();
    let file = recordings_path(job.out, job.shard);
    if let Some(dir) = file.parent() {
        parquet::remove_stale_temps(dir, PART);
    }
    parquet::write_recordings(&file, &rows)?;
    Ok(ShardReport { shard: job.shard, reused: rows.len() - analysed, analysed, rows, file })
}

/// Removes a recording's ticks file and its partition directory, where they exist.
fn remove_ticks(ticks: &Path) -> Result<(), BatchError> {
    match std::fs::remove_file(ticks) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(source) => return Err(BatchError::Io { path: ticks.to_owned(), source }),
    }
    if let Some(dir) = ticks.parent() {
        // Only if empty: anything else in it is not ours to delete.
        let _ = std::fs::remove_dir(dir);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a64_is_the_published_function() {
        // The reference values of the FNV specification (draft-eastlake-fnv).
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn ids_are_the_hash_of_the_path_as_given() {
        assert_eq!(recording_id(Path::new("a")), format!("{:016x}", fmix64(0xaf63_dc4c_8601_ec8c)));
        // MurmurHash3's finaliser: 0 stays 0, and it is not the identity.
        assert_eq!(fmix64(0), 0);
        assert_ne!(fmix64(1), 1);
        // As given: another spelling of the same file is another id.
        assert_ne!(recording_id(Path::new("./a")), recording_id(Path::new("a")));
    }

    #[test]
    fn paths_spread_evenly_over_the_shards_even_where_fnv_alone_would_not() {
        // Characters of odd codes only: plain FNV-1a modulo 2 would put every path in one shard.
        let odd = "acegikmoqsuwy";
        let mut paths: Vec<PathBuf> = Vec::new();
        for a in odd.chars() {
            for d in "13579".chars() {
                for e in odd.chars() {
                    paths.push(format!("fleet/robot_{a}/day_{d}/run_{e}.mcap").into());
                }
            }
        }
        let fnv_even =
            paths.iter().filter(|p| fnv1a64(p.as_os_str().as_encoded_bytes()).is_multiple_of(2)).count();
        assert!(fnv_even == 0 || fnv_even == paths.len(), "the case FNV-1a alone gets wrong");
        let total = paths.len() as f64;
        for n in [2, 3, 4, 8] {
            let mut counts = vec![0usize; n];
            for p in &paths {
                counts[(path_hash(p) % n as u64) as usize] += 1;
            }
            // Binomial: a standard deviation of at most √(845·¼) ≈ 15; 4σ is 58.
            let mean = total / n as f64;
            assert!(counts.iter().all(|&c| (c as f64 - mean).abs() < 58.0), "N = {n}: {counts:?}");
        }
    }

    #[test]
    fn shards_parse_and_print() {
        assert_eq!("1/4".parse::<Shard>(), Ok(Shard { index: 1, count: 4 }));
        assert_eq!(Shard { index: 1, count: 4 }.to_string(), "1/4");
        assert_eq!(Shard::from_partition("shard=3-of-4"), Some(Shard { index: 3, count: 4 }));
        assert_eq!(Shard::from_partition(&Shard { index: 2, count: 3 }.partition()), Shard::new(2, 3));
        for bad in ["4/4", "1", "a/2", "0/0", "-1/2", ""] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
    }

    fn env(vars: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> {
        let vars: Vec<(String, String)> = vars.iter().map(|(k, v)| ((*k).into(), (*v).into())).collect();
        move |k| vars.iter().find(|(n, _)| n == k).map(|(_, v)| v.clone())
    }

    #[test]
    fn the_shard_comes_from_the_flag_then_kubernetes_then_slurm() {
        let s = |i, n| Shard::new(i, n).expect("shard");
        let k8s = env(&[("JOB_COMPLETION_INDEX", "2")]);
        assert_eq!(Shard::resolve(Some(s(1, 3)), None, &k8s), Ok(s(1, 3)));
        assert_eq!(Shard::resolve(None, Some(4), &k8s), Ok(s(2, 4)));
        assert!(matches!(Shard::resolve(None, Some(2), &k8s), Err(ShardError::Env { .. })));
        assert_eq!(Shard::resolve(None, None, &k8s), Err(ShardError::NoCount));
        assert_eq!(Shard::resolve(None, Some(4), &env(&[])), Err(ShardError::NoIndex { count: 4 }));
        let slurm = env(&[("SLURM_ARRAY_TASK_ID", "3"), ("SLURM_ARRAY_TASK_COUNT", "4")]);
        assert_eq!(Shard::resolve(None, None, &slurm), Ok(s(3, 4)));
        // `--array=1-4`: the tasks count from SLURM_ARRAY_TASK_MIN.
        let from_one = env(&[
            ("SLURM_ARRAY_TASK_ID", "4"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
        ]);
        assert_eq!(Shard::resolve(None, None, &from_one), Ok(s(3, 4)));
        assert_eq!(Shard::resolve(None, None, &env(&[])), Ok(Shard::ONE));
    }

    #[test]
    fn manifests_skip_comments_and_blank_lines() {
        let text =
            "# catalogue export\n/data/a.mcap\n\n  /data/b.mcap   # robot 7\n/data/c#1.mcap\n/data/a.mcap\n";
        assert_eq!(parse_manifest(text), ["/data/a.mcap", "/data/b.mcap", "/data/c#1.mcap"]);
    }
}
