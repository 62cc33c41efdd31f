//! The shards' results as Parquet files, through the `parquet` and `arrow` crates at the arrow
//! version `rerun` brings (one arrow in the build).
//!
//! Two tables, each a hive-partitioned directory that DuckDB, Spark, pandas/pyarrow and Ray
//! Data read as one table:
//!
//! - `recordings/shard=I-of-N/part-0.parquet`: one row per recording of shard I
//!   ([`recordings_schema`]): its id, place in the whole list, path, size and modification
//!   time, the profile's hash and source, the tool's version, `status` (`ok` or `error`) and
//!   `error`, then every field of the summary CSV (`batch --out x.csv`), null where it has no
//!   value. The CSV's `file` is `path`.
//! - `ticks/recording=<id>/part-0.parquet`: every column of `analyze --out x.csv`
//!   ([`ticks_schema`]), `Float64` with nulls where unobserved, `alarm` a nullable string.
//!
//! A ticks file also carries, in its key–value metadata (keys `robot_vitals.*`), what its
//! recording's row holds and what it was computed from (path, size, modification time, profile
//! hash, tool version). A rerun of a shard reads only that footer to skip a recording already
//! scored, so a shard killed mid-way loses only the recordings it was writing. Numbers are
//! written there in Rust's shortest round-trip form, so a row read back is the row computed,
//! to the bit, and a rerun writes the same bytes.
//!
//! Every file is written to a hidden temporary name in its directory, synced and renamed
//! ([`write_atomic`]): a reader, or a rerun, sees the whole file or none.

use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use arrow_array::{
    Array, ArrayRef, BooleanArray, Float64Array, Int64Array, RecordBatch, StringArray, UInt64Array,
};
use arrow_schema::{DataType, Field, Schema, SchemaRef};
use parquet::arrow::ArrowWriter;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::basic::Compression;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use parquet::file::reader::{FileReader as _, SerializedFileReader};

use super::{Fingerprint, RecordingRow, Row, Unanalysed};
use crate::analysis::Analysis;
use crate::vitals::{Stage, registry};

/// The name of every data file in a partition (the form Spark and Hive write).
pub const PART: &str = "part-0.parquet";

/// A Parquet file that could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum TableError {
    /// Creating, writing, syncing or renaming the file (or its directory) failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The Parquet or Arrow library refused the data or the file.
    #[error("{}: {reason}", path.display())]
    Parquet {
        /// The file.
        path: PathBuf,
        /// What the library said.
        reason: String,
    },
    /// The file is Parquet but not a table this tool wrote: a column is missing or of another
    /// type.
    #[error("{}: {reason}", path.display())]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
}

/// The hidden temporary name `path` is written under before the rename
/// ([`crate::output::temp_name`]): in the same directory, with a leading dot and no `.parquet`
/// ending so that no reader's glob picks it up, and this process's id so that a second writer
/// of the same partition cannot interleave with the first.
pub fn temp_name(path: &Path) -> PathBuf {
    crate::output::temp_name(path)
}

/// Removes what a killed writer left in `dir`: the temporary files of [`temp_name`] for
/// `name`. One writer per shard is the engines' contract (Kubernetes with
/// `podReplacementPolicy: Failed`, Slurm and Ray retry a task once the previous attempt is gone),
/// so a temporary file found at the start is a dead one.
pub fn remove_stale_temps(dir: &Path, name: &str) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    let prefix = format!(".{name}.tmp-");
    for e in entries.flatten() {
        if e.file_name().to_string_lossy().starts_with(&prefix) {
            // A file that cannot be removed is left; the write after it uses another name.
            let _ = std::fs::remove_file(e.path());
        }
    }
}

/// Writes `path` through `write`, atomically: the parent directories are created, the data
/// goes to [`temp_name`], is synced to disk and the file renamed over `path`.
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(File) -> Result<File, parquet::errors::ParquetError>,
) -> Result<(), TableError> {
    let io = |path: &Path| {
        let path = path.to_owned();
        move |source| TableError::Io { path, source }
    };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io(dir))?;
    }
    // The temporary file goes with `target` if the write fails.
    let target = crate::output::AtomicWrite::new(path);
    let file = target.create().map_err(io(target.temp()))?;
    let file =
        write(file).map_err(|e| TableError::Parquet { path: path.to_owned(), reason: e.to_string() })?;
    target.commit(file).map_err(io(path))
}

/// Snappy (every Parquet reader has it), the rest the library's defaults.
fn properties(metadata: Vec<KeyValue>) -> WriterProperties {
    WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .set_key_value_metadata((!metadata.is_empty()).then_some(metadata))
        .build()
}

fn write_batch(path: &Path, batch: &RecordBatch, metadata: Vec<KeyValue>) -> Result<(), TableError> {
    write_atomic(path, |file| {
        let mut w = ArrowWriter::try_new(file, batch.schema(), Some(properties(metadata)))?;
        w.write(batch)?;
        w.into_inner()
    })
}

fn arrow_err(path: &Path) -> impl Fn(arrow_schema::ArrowError) -> TableError + '_ {
    move |e| TableError::Parquet { path: path.to_owned(), reason: e.to_string() }
}

/// The columns of a ticks file, those of [`crate::report::csv_header`] in the same order:
/// `time_s` (never null), `<vital>.signal|event|p` per vital, `p_suffering`, `health` (all
/// `Float64`, null where unobserved or in the warm-up) and `alarm` (the rule that holds, a
/// string, null where none does).
pub fn ticks_schema() -> Schema {
    let mut fields = vec![Field::new("time_s", DataType::Float64, false)];
    for v in registry() {
        for stage in Stage::ALL {
            fields.push(Field::new(format!("{}.{}", v.id(), stage.column()), DataType::Float64, true));
        }
    }
    fields.push(Field::new("p_suffering", DataType::Float64, true));
    fields.push(Field::new("health", DataType::Float64, true));
    fields.push(Field::new("alarm", DataType::Utf8, true));
    Schema::new(fields)
}

/// The first `n` values (a series longer than the analysis is cut at its end; a shorter one
/// makes the batch fail to build, an error rather than a panic).
fn floats(values: &[Option<f64>], n: usize) -> ArrayRef {
    Arc::new(Float64Array::from(values.iter().take(n).copied().collect::<Vec<_>>()))
}

/// The ticks of `analysis` as one Arrow batch of [`ticks_schema`].
pub fn ticks_batch(analysis: &Analysis) -> Result<RecordBatch, arrow_schema::ArrowError> {
    let ticks = analysis.ticks();
    let n = analysis.len();
    let mut columns: Vec<ArrayRef> =
        vec![Arc::new(Float64Array::from((0..n).map(|k| ticks.time_s(k)).collect::<Vec<_>>()))];
    for i in 0..registry().len() {
        let view = analysis.vital(i);
        for stage in Stage::ALL {
            columns.push(floats(view.stage(stage), n));
        }
    }
    columns.push(floats(analysis.p_suffering(), n));
    columns.push(floats(analysis.health(), n));
    columns.push(Arc::new(StringArray::from(
        analysis.alarms().iter().take(n).map(|a| a.map(|r| r.name())).collect::<Vec<_>>(),
    )));
    RecordBatch::try_new(Arc::new(ticks_schema()), columns)
}

/// The prefix of this tool's keys in a ticks file's key–value metadata.
const KEY: &str = "robot_vitals.";

fn num(v: Option<f64>) -> String {
    v.map(|v| format!("{v}")).unwrap_or_default()
}

/// What a ticks file's footer says about its recording (see the module's documentation).
fn stamp(rec: &RecordingRow, row: &Row) -> Vec<KeyValue> {
    let mut kv: Vec<(String, String)> = vec![
        ("path".into(), rec.path.to_string_lossy().into_owned()),
        ("size_bytes".into(), rec.fingerprint.size_bytes.to_string()),
        ("mtime_ns".into(), rec.fingerprint.mtime_ns.map(|t| t.to_string()).unwrap_or_default()),
        ("profile_hash".into(), rec.profile_hash.clone()),
        ("tool_version".into(), rec.tool_version.clone()),
        ("ticks".into(), row.ticks.to_string()),
        ("duration_s".into(), num(Some(row.duration_s))),
        ("reached".into(), row.reached.to_string()),
        ("t_comp_s".into(), num(row.t_comp_s)),
        ("average_health".into(), num(row.average_health)),
        ("lowest_health".into(), num(row.lowest_health)),
        ("adverse_events".into(), row.adverse_events.to_string()),
        ("adverse_seconds".into(), num(Some(row.adverse_seconds))),
        ("warnings".into(), row.warnings.to_string()),
    ];
    for (id, p) in &row.mean_p {
        kv.push((format!("mean_p.{id}"), num(*p)));
    }
    kv.into_iter().map(|(k, v)| KeyValue::new(format!("{KEY}{k}"), v)).collect()
}

/// Writes the ticks of `analysis` to `path` (a `ticks/recording=<id>/part-0.parquet`),
/// with `rec`'s row, `row`, in its footer.
pub fn write_ticks(
    path: &Path,
    analysis: &Analysis,
    rec: &RecordingRow,
    row: &Row,
) -> Result<(), TableError> {
    let batch = ticks_batch(analysis).map_err(arrow_err(path))?;
    write_batch(path, &batch, stamp(rec, row))
}

/// What a ticks file's footer says: what it was computed from, and its recording's row.
#[derive(Debug, Clone, PartialEq)]
pub struct TicksStamp {
    /// The recording's path, as the shard that wrote it opened it.
    pub path: PathBuf,
    /// Its size and modification time then.
    pub fingerprint: Fingerprint,
    /// The profile's hash ([`super::shard::profile_hash`]).
    pub profile_hash: String,
    /// The tool's version.
    pub tool_version: String,
    /// The recording's row, its label empty (the label depends on the options of the run that
    /// reads it, not on the analysis).
    pub row: Row,
}

/// The stamp in the footer of the ticks file at `path`; `None` where there is no file, or one
/// that is not whole or not this tool's (a rerun then scores the recording again).
pub fn read_ticks_stamp(path: &Path) -> Option<TicksStamp> {
    let reader = SerializedFileReader::new(File::open(path).ok()?).ok()?;
    let kv = reader.metadata().file_metadata().key_value_metadata()?;
    let get = |k: &str| -> Option<&str> {
        kv.iter().find(|e| e.key.strip_prefix(KEY) == Some(k)).map(|e| e.value.as_deref().unwrap_or(""))
    };
    let opt_f64 = |k: &str| -> Option<Option<f64>> {
        let s = get(k)?;
        if s.is_empty() { Some(None) } else { s.parse().ok().map(Some) }
    };
    let path_given = PathBuf::from(get("path")?);
    let mtime = get("mtime_ns")?;
    let mean_p = registry()
        .iter()
        .map(|v| Some((v.id().to_owned(), opt_f64(&format!("mean_p.{}", v.id()))?)))
        .collect::<Option<Vec<_>>>()?;
    Some(TicksStamp {
        fingerprint: Fingerprint {
            size_bytes: get("size_bytes")?.parse().ok()?,
            mtime_ns: if mtime.is_empty() { None } else { Some(mtime.parse().ok()?) },
        },
        profile_hash: get("profile_hash")?.to_owned(),
        tool_version: get("tool_version")?.to_owned(),
        row: Row {
            file: path_given.clone(),
            label: String::new(),
            ticks: get("ticks")?.parse().ok()?,
            duration_s: opt_f64("duration_s")??,
            reached: get("reached")?.parse().ok()?,
            t_comp_s: opt_f64("t_comp_s")?,
            average_health: opt_f64("average_health")?,
            lowest_health: opt_f64("lowest_health")?,
            adverse_events: get("adverse_events")?.parse().ok()?,
            adverse_seconds: opt_f64("adverse_seconds")??,
            mean_p,
            warnings: get("warnings")?.parse().ok()?,
        },
        path: path_given,
    })
}

/// The columns of a shard's recordings file, one row per recording: `id`, `index` (its place
/// in the whole list, the order `batch reduce` restores), `path`, `size_bytes`, `mtime_ns`
/// (nanoseconds since the Unix epoch), `profile_hash`, `profile_source`, `tool_version`,
/// `status` (`ok` or `error`), `error` (the reason, on an error row), then the summary CSV's
/// fields in its order (`label`, `reached`, `t_comp_s`, `average_health`, `lowest_health`,
/// `adverse_events`, `adverse_seconds`, `ticks`, `duration_s`, `warnings`,
/// `<vital>.mean_p`), null on an error row and where a value does not exist.
pub fn recordings_schema() -> Schema {
    let f = |name: &str, t: DataType, nullable: bool| Field::new(name, t, nullable);
    let mut fields = vec![
        f("id", DataType::Utf8, false),
        f("index", DataType::UInt64, false),
        f("path", DataType::Utf8, false),
        f("size_bytes", DataType::UInt64, false),
        f("mtime_ns", DataType::Int64, true),
        f("profile_hash", DataType::Utf8, false),
        f("profile_source", DataType::Utf8, false),
        f("tool_version", DataType::Utf8, false),
        f("status", DataType::Utf8, false),
        f("error", DataType::Utf8, true),
        f("label", DataType::Utf8, false),
        f("reached", DataType::Boolean, true),
        f("t_comp_s", DataType::Float64, true),
        f("average_health", DataType::Float64, true),
        f("lowest_health", DataType::Float64, true),
        f("adverse_events", DataType::UInt64, true),
        f("adverse_seconds", DataType::Float64, true),
        f("ticks", DataType::UInt64, true),
        f("duration_s", DataType::Float64, true),
        f("warnings", DataType::UInt64, true),
    ];
    for v in registry() {
        fields.push(f(&format!("{}.mean_p", v.id()), DataType::Float64, true));
    }
    Schema::new(fields)
}

/// `rows` as one Arrow batch of [`recordings_schema`].
pub fn recordings_batch(rows: &[RecordingRow]) -> Result<RecordBatch, arrow_schema::ArrowError> {
    let schema: SchemaRef = Arc::new(recordings_schema());
    let text = |f: &dyn Fn(&RecordingRow) -> String| -> ArrayRef {
        Arc::new(StringArray::from(rows.iter().map(f).collect::<Vec<_>>()))
    };
    let ok = |r: &RecordingRow| r.outcome.as_ref().ok().cloned();
    let oks: Vec<Option<Row>> = rows.iter().map(ok).collect();
    let float = |f: &dyn Fn(&Row) -> Option<f64>| -> ArrayRef {
        Arc::new(Float64Array::from(oks.iter().map(|r| r.as_ref().and_then(f)).collect::<Vec<_>>()))
    };
    let count = |f: &dyn Fn(&Row) -> usize| -> ArrayRef {
        Arc::new(UInt64Array::from(oks.iter().map(|r| r.as_ref().map(|r| f(r) as u64)).collect::<Vec<_>>()))
    };
    let mut columns: Vec<ArrayRef> = vec![
        text(&|r| r.id.clone()),
        Arc::new(UInt64Array::from(rows.iter().map(|r| r.index as u64).collect::<Vec<_>>())),
        text(&|r| r.path.to_string_lossy().into_owned()),
        Arc::new(UInt64Array::from(rows.iter().map(|r| r.fingerprint.size_bytes).collect::<Vec<_>>())),
        Arc::new(Int64Array::from(rows.iter().map(|r| r.fingerprint.mtime_ns).collect::<Vec<_>>())),
        text(&|r| r.profile_hash.clone()),
        text(&|r| r.profile_source.clone()),
        text(&|r| r.tool_version.clone()),
        text(&|r| if r.outcome.is_ok() { "ok" } else { "error" }.to_owned()),
        Arc::new(StringArray::from(
            rows.iter().map(|r| r.outcome.as_ref().err().map(|e| e.0.clone())).collect::<Vec<_>>(),
        )),
        text(&|r| r.label.clone()),
        Arc::new(BooleanArray::from(oks.iter().map(|r| r.as_ref().map(|r| r.reached)).collect::<Vec<_>>())),
        float(&|r| r.t_comp_s),
        float(&|r| r.average_health),
        float(&|r| r.lowest_health),
        count(&|r| r.adverse_events),
        float(&|r| Some(r.adverse_seconds)),
        count(&|r| r.ticks),
        float(&|r| Some(r.duration_s)),
        count(&|r| r.warnings),
    ];
    for v in registry() {
        columns.push(float(&|r| r.mean_p.iter().find(|(id, _)| id == v.id()).and_then(|(_, p)| *p)));
    }
    RecordBatch::try_new(schema, columns)
}

/// Writes a shard's rows to `path` (a `recordings/shard=I-of-N/part-0.parquet`).
pub fn write_recordings(path: &Path, rows: &[RecordingRow]) -> Result<(), TableError> {
    let batch = recordings_batch(rows).map_err(arrow_err(path))?;
    write_batch(path, &batch, Vec::new())
}

/// The column `name` of `batch` as an array of type `T`, or a [`TableError::Format`].
fn column<'a, T: 'static>(batch: &'a RecordBatch, name: &str, path: &Path) -> Result<&'a T, TableError> {
    let format = |reason: String| TableError::Format { path: path.to_owned(), reason };
    let col = batch.column_by_name(name).ok_or_else(|| format(format!("no column `{name}`")))?;
    col.as_any()
        .downcast_ref::<T>()
        .ok_or_else(|| format(format!("column `{name}` is {}, not the type written", col.data_type())))
}

/// Reads the rows of a shard's recordings file.
pub fn read_recordings(path: &Path) -> Result<Vec<RecordingRow>, TableError> {
    let file = File::open(path).map_err(|source| TableError::Io { path: path.to_owned(), source })?;
    let parquet_err = |e: parquet::errors::ParquetError| TableError::Parquet {
        path: path.to_owned(),
        reason: e.to_string(),
    };
    let reader =
        ParquetRecordBatchReaderBuilder::try_new(file).map_err(parquet_err)?.build().map_err(parquet_err)?;
    let mut out = Vec::new();
    for batch in reader {
        let batch = batch.map_err(arrow_err(path))?;
        let s = |name: &str| column::<StringArray>(&batch, name, path);
        let u = |name: &str| column::<UInt64Array>(&batch, name, path);
        let f = |name: &str| column::<Float64Array>(&batch, name, path);
        let (id, index, p, size) = (s("id")?, u("index")?, s("path")?, u("size_bytes")?);
        let mtime = column::<Int64Array>(&batch, "mtime_ns", path)?;
        let (hash, source, version, status, error, label) = (
            s("profile_hash")?,
            s("profile_source")?,
            s("tool_version")?,
            s("status")?,
            s("error")?,
            s("label")?,
        );
        let reached = column::<BooleanArray>(&batch, "reached", path)?;
        let (t_comp, avg, low, adv_s, dur) = (
            f("t_comp_s")?,
            f("average_health")?,
            f("lowest_health")?,
            f("adverse_seconds")?,
            f("duration_s")?,
        );
        let (events, ticks, warnings) = (u("adverse_events")?, u("ticks")?, u("warnings")?);
        let mean_p: Vec<(&str, &Float64Array)> = registry()
            .iter()
            .map(|v| Ok((v.id(), f(&format!("{}.mean_p", v.id()))?)))
            .collect::<Result<_, TableError>>()?;
        let opt = |a: &Float64Array, k: usize| (!a.is_null(k)).then(|| a.value(k));
        let bad = |k: usize, what: &str| TableError::Format {
            path: path.to_owned(),
            reason: format!("row {k}: {what} is null on an `ok` row"),
        };
        for k in 0..batch.num_rows() {
            let file = PathBuf::from(p.value(k));
            let outcome = match status.value(k) {
                "ok" => {
                    let need_u = |a: &UInt64Array, what: &str| {
                        (!a.is_null(k)).then(|| a.value(k) as usize).ok_or_else(|| bad(k, what))
                    };
                    let need_f = |a: &Float64Array, what: &str| opt(a, k).ok_or_else(|| bad(k, what));
                    Ok(Row {
                        file: file.clone(),
                        label: label.value(k).to_owned(),
                        ticks: need_u(ticks, "ticks")?,
                        duration_s: need_f(dur, "duration_s")?,
                        reached: (!reached.is_null(k))
                            .then(|| reached.value(k))
                            .ok_or_else(|| bad(k, "reached"))?,
                        t_comp_s: opt(t_comp, k),
                        average_health: opt(avg, k),
                        lowest_health: opt(low, k),
                        adverse_events: need_u(events, "adverse_events")?,
                        adverse_seconds: need_f(adv_s, "adverse_seconds")?,
                        mean_p: mean_p.iter().map(|(id, a)| ((*id).to_owned(), opt(a, k))).collect(),
                        warnings: need_u(warnings, "warnings")?,
                    })
                }
                "error" => {
                    Err(Unanalysed(if error.is_null(k) { String::new() } else { error.value(k).to_owned() }))
                }
                other => {
                    return Err(TableError::Format {
                        path: path.to_owned(),
                        reason: format!("row {k}: status `{other}` (neither `ok` nor `error`)"),
                    });
                }
            };
            out.push(RecordingRow {
                id: id.value(k).to_owned(),
                index: index.value(k) as usize,
                path: file,
                label: label.value(k).to_owned(),
                fingerprint: Fingerprint {
                    size_bytes: size.value(k),
                    mtime_ns: (!mtime.is_null(k)).then(|| mtime.value(k)),
                },
                profile_hash: hash.value(k).to_owned(),
                profile_source: source.value(k).to_owned(),
                tool_version: version.value(k).to_owned(),
                outcome,
            });
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows() -> Vec<RecordingRow> {
        let ok = Row {
            file: "exp/level_1/trial_1.mcap".into(),
            label: "level_1".into(),
            ticks: 61,
            duration_s: 60.0,
            reached: true,
            t_comp_s: Some(48.0),
            average_health: Some(-0.823_456_789_012_345_6),
            lowest_health: Some(-1.5),
            adverse_events: 2,
            adverse_seconds: 7.0,
            mean_p: registry()
                .iter()
                .enumerate()
                .map(|(i, v)| (v.id().to_owned(), (i != 1).then_some(0.1 * i as f64)))
                .collect(),
            warnings: 1,
        };
        let base = RecordingRow {
            id: "0123456789abcdef".into(),
            index: 3,
            path: ok.file.clone(),
            label: ok.label.clone(),
            fingerprint: Fingerprint { size_bytes: 1234, mtime_ns: Some(-5) },
            profile_hash: "feedfacecafebeef".into(),
            profile_source: "built-in husky".into(),
            tool_version: "0.1.0".into(),
            outcome: Ok(ok),
        };
        let error = RecordingRow {
            id: "fedcba9876543210".into(),
            index: 0,
            path: "exp/bad.mcap".into(),
            label: "exp".into(),
            fingerprint: Fingerprint::default(),
            outcome: Err(Unanalysed("not a recording".into())),
            ..base.clone()
        };
        vec![base, error]
    }

    #[test]
    fn recordings_rows_read_back_as_written() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("recordings/shard=0-of-1").join(PART);
        write_recordings(&path, &rows()).expect("write");
        assert_eq!(read_recordings(&path).expect("read"), rows());
        // Written through a temporary name, and nothing of it left.
        let left: Vec<_> = std::fs::read_dir(path.parent().expect("dir"))
            .expect("ls")
            .flatten()
            .map(|e| e.file_name())
            .collect();
        assert_eq!(left, [PART]);
    }

    #[test]
    fn a_file_that_is_not_a_shards_is_an_error_not_a_panic() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join(PART);
        std::fs::write(&path, b"PAR1 not really").expect("write");
        assert!(matches!(read_recordings(&path), Err(TableError::Parquet { .. })));
        assert_eq!(read_ticks_stamp(&path), None);
        // A Parquet file of another table: a column is missing.
        let batch = RecordBatch::try_new(
            Arc::new(Schema::new(vec![Field::new("id", DataType::Utf8, false)])),
            vec![Arc::new(StringArray::from(vec!["x"]))],
        )
        .expect("batch");
        write_batch(&path, &batch, Vec::new()).expect("write");
        let err = read_recordings(&path).expect_err("not ours");
        assert!(err.to_string().contains("no column `index`"), "{err}");
    }
}
