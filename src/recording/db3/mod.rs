//! rosbag2 SQLite bags: a bare `.db3` file, or a rosbag2 directory of them
//! (`storage_identifier: sqlite3`, rosbag2's default storage through Humble).
//!
//! Each `.db3` is an SQLite database: `topics` names each topic with its type and
//! serialization format (`cdr`), and `messages` holds one row per message, its topic id, its
//! receive time (`timestamp`, nanoseconds; the log time) and its payload (`data`, CDR as in
//! MCAP). [`Db3Recording::open`] checks each file and learns what it holds (`sqlite`);
//! [`Recording::read`] then selects the wanted topics' rows of each file in timestamp order
//! (through the file's timestamp index when it has one, as recorded bags do) and merges the
//! files of a split bag into one stream: a file's cursor is opened only once the stream reaches
//! its first message, so a bag split into many files in sequence has one open at a time, and
//! files that overlap in time interleave. Nothing is buffered beyond the row at each cursor.
//!
//! rosbag2's own compression (`compression_mode` `FILE` or `MESSAGE`, zstd) is undone in
//! `compression`: a compressed file once at open, to a temporary copy; a compressed message as
//! it is delivered.
//!
//! Damage: a file that is truncated, is not rosbag2's, or has a damaged page in its table or
//! index is refused at open with the file named and what is wrong. In a split bag, such a file
//! is left out with a warning and the others are read; the bag is refused only when none can
//! be. What the open pass cannot see (a damaged overflow page, holding the tail of a large
//! payload; a payload that does not decompress) is a warning of the read, which goes on
//! without it.

mod compression;
mod sqlite;
#[cfg(test)]
mod tests;

use std::collections::HashMap;
use std::path::Path;

use rusqlite::fallible_streaming_iterator::FallibleStreamingIterator;
use rusqlite::types::ValueRef;
use rusqlite::{Rows, Statement};
use tempfile::TempPath;

use self::compression::{Mode, decompress_file, decompress_message, is_zstd};
pub(crate) use self::sqlite::MAGIC;
use self::sqlite::{Db3File, describe, quoted};
pub use super::budget::MAX_TEMP_BYTES as MAX_DECOMPRESSED_FILE_BYTES;
use super::budget::{MAX_TEMP_BYTES, MAX_TOPICS};
use super::rosbag2::{Metadata, files_with_extension};
use super::{
    Format, RawMessage, ReadOutcome, Recording, RecordingError, RecordingInfo, Topic, Warning, same_topic,
};

/// A `.db3` file, or a rosbag2 directory of them, ready to stream.
pub struct Db3Recording {
    info: RecordingInfo,
    files: Vec<Opened>,
    /// Each message's `data` is a zstd frame (`compression_mode: MESSAGE`).
    compressed_messages: bool,
    /// Damage met at open (a file left out, rows that cannot be read): reported by every read.
    open_warnings: Vec<Warning>,
}

/// One file of the bag.
struct Opened {
    file: Db3File,
    /// Topic id in this file → index into `info.topics` (each file numbers its own topics).
    topics: HashMap<i64, usize>,
    /// The decompressed copy of a `.db3.zstd`, removed when dropped: after `file`, whose
    /// connection is closed first.
    _copy: Option<TempPath>,
}

impl Db3Recording {
    /// Opens a bare `.db3` file. Its messages are taken as compressed when the file's own
    /// `metadata` table (rosbag2 from Iron on) says `compression_mode: MESSAGE`.
    pub fn open(path: &Path) -> Result<Self, RecordingError> {
        let size = std::fs::metadata(path).map_err(|e| RecordingError::io(path, e))?.len();
        let file = Db3File::open(path, path, size)?;
        let stored = file.metadata.as_ref().map(super::rosbag2::parse);
        let mode = match &stored {
            Some(m) => {
                compression::mode(path, m.compression_mode.as_deref(), m.compression_format.as_deref())?
            }
            None => Mode::None,
        };
        Self::from_files(path, Format::Db3, vec![(file, None)], mode == Mode::Message, Vec::new())
    }

    /// Opens a rosbag2 directory of `.db3` files: those its `metadata.yaml` lists, in order (all
    /// `.db3` files of the directory, sorted, when it lists none), compressed as it says.
    /// `metadata` is the directory's, parsed and its storage told by [`super::open`].
    pub(crate) fn open_rosbag2(dir: &Path, metadata: Metadata) -> Result<Self, RecordingError> {
        let mode = compression::mode(
            &dir.join("metadata.yaml"),
            metadata.compression_mode.as_deref(),
            metadata.compression_format.as_deref(),
        )?;
        let listed = metadata.files(dir)?;
        let paths = if listed.is_empty() { files_with_extension(dir, "db3")? } else { listed };
        if paths.is_empty() {
            return Err(RecordingError::NotARecording {
                path: dir.to_owned(),
                reason: "a rosbag2 directory with no bag: no metadata.yaml file list and no .db3 file".into(),
            });
        }
        let mut files = Vec::new();
        let mut failures = Vec::new();
        // The recording's share of TMPDIR, spent by the copies of compressed files.
        let mut temp_left = MAX_TEMP_BYTES;
        for path in paths {
            match open_listed(dir, &path, &mut temp_left) {
                Ok(file) => files.push(file),
                Err(e) => failures.push(e),
            }
        }
        if files.is_empty() {
            // Nothing can be read: the first file's reason is the bag's.
            return Err(failures.swap_remove(0));
        }
        let warnings = failures
            .into_iter()
            .map(|e| Warning {
                file: dir.to_owned(),
                topic: None,
                time_s: None,
                message: format!("a file of the bag is not read: {e}"),
            })
            .collect();
        Self::from_files(dir, Format::Rosbag2Sqlite, files, mode == Mode::Message, warnings)
    }

    fn from_files(
        path: &Path,
        format: Format,
        files: Vec<(Db3File, Option<TempPath>)>,
        compressed_messages: bool,
        mut open_warnings: Vec<Warning>,
    ) -> Result<Self, RecordingError> {
        let mut info = RecordingInfo::empty(path, format);
        let mut opened = Vec::new();
        // Topic name → index into `info.topics`: each file lists every topic again.
        let mut by_name: HashMap<String, usize> = HashMap::new();
        for (file, copy) in files {
            let mut topics = HashMap::new();
            for t in &file.topics {
                let index = match by_name.get(&t.name) {
                    Some(&i) => i,
                    None => {
                        if info.topics.len() >= MAX_TOPICS {
                            return Err(too_many_topics(path));
                        }
                        by_name.insert(t.name.clone(), info.topics.len());
                        info.topics.push(Topic {
                            name: t.name.clone(),
                            type_name: t.type_name.clone(),
                            encoding: t.encoding.clone(),
                            message_count: Some(0),
                        });
                        info.topics.len() - 1
                    }
                };
                if let Some(stats) = file.stats.get(&t.id) {
                    if let Some(count) = &mut info.topics[index].message_count {
                        *count += stats.count;
                    }
                    info.start_ns = Some(info.start_ns.map_or(stats.first_ns, |s| s.min(stats.first_ns)));
                    info.end_ns = info.end_ns.max(Some(stats.last_ns));
                }
                topics.insert(t.id, index);
            }
            info.size_bytes += file.size;
            open_warnings.extend(file.damage.iter().map(|message| Warning {
                file: file.path.clone(),
                topic: None,
                time_s: None,
                message: message.clone(),
            }));
            opened.push(Opened { file, topics, _copy: copy });
        }
        Ok(Self { info, files: opened, compressed_messages, open_warnings })
    }
}

/// A bag listing more than [`MAX_TOPICS`] topics, refused.
pub(super) fn too_many_topics(path: &Path) -> RecordingError {
    RecordingError::NotARecording {
        path: path.to_owned(),
        reason: format!("lists more than {MAX_TOPICS} topics, beyond any real bag's; refused"),
    }
}

/// Opens one file listed by a rosbag2 directory, `dir`; a compressed one's copy takes its bytes
/// out of `temp_left`, the recording's share of TMPDIR.
fn open_listed(
    dir: &Path,
    path: &Path,
    temp_left: &mut u64,
) -> Result<(Db3File, Option<TempPath>), RecordingError> {
    let size = match std::fs::metadata(path) {
        Ok(m) => m.len(),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(RecordingError::NotARecording {
                path: dir.to_owned(),
                reason: format!(
                    "metadata.yaml lists `{}`, which is not there",
                    path.strip_prefix(dir).unwrap_or(path).display()
                ),
            });
        }
        Err(e) => return Err(RecordingError::io(path, e)),
    };
    // The bytes say whether a file is compressed, whatever its name or the metadata say: a
    // `.db3.zstd` someone decompressed by hand reads as well.
    if size > 0 && is_zstd(path)? {
        let (copy, bytes) = decompress_file(path, *temp_left)?;
        *temp_left -= bytes;
        let file = Db3File::open(path, &copy, size)?;
        // SQLite holds the copy open: its name can go now, so that nothing is left in TMPDIR
        // however the process ends (see `budget`). Elsewhere, it goes when the recording does.
        #[cfg(unix)]
        {
            let _ = copy.close();
            return Ok((file, None));
        }
        #[cfg(not(unix))]
        return Ok((file, Some(copy)));
    }
    Ok((Db3File::open(path, path, size)?, None))
}

/// Why a row's message was skipped: the first is in the read's warning.
#[derive(Debug, thiserror::Error)]
enum Skip {
    /// The data column holds another type.
    #[error("its data is {0:?}, not a blob")]
    NotABlob(rusqlite::types::Type),
    /// SQLite could not give the column.
    #[error("{0}")]
    Row(rusqlite::Error),
    /// A compressed message that does not decompress.
    #[error("{0}")]
    Decompress(compression::MessageDecompressError),
}

/// A file's rows of the wanted topics, read in timestamp order.
struct Cursor<'s, 'c> {
    /// Index into the recording's files.
    file: usize,
    /// Its first wanted message, nanoseconds: the cursor opens when the stream gets there.
    start_ns: u64,
    state: State<'s, 'c>,
    /// The row the cursor is on: its timestamp and topic (index into `info.topics`).
    head: Option<(u64, usize)>,
    /// The last message delivered, nanoseconds.
    last_ns: Option<u64>,
    /// Messages skipped (a payload that is not a blob or does not decompress), and the first.
    skipped: u64,
    first_skip: Option<(u64, usize, Skip)>,
}

enum State<'s, 'c> {
    /// Not yet queried.
    Waiting(&'s mut Statement<'c>),
    Open(Rows<'s>),
    Done,
}

impl Cursor<'_, '_> {
    fn warning(
        &self,
        opened: &Opened,
        topic: Option<String>,
        time_ns: Option<u64>,
        message: String,
    ) -> Warning {
        Warning { file: opened.file.path.clone(), topic, time_s: time_ns.map(|t| t as f64 * 1e-9), message }
    }

    /// Runs the query and moves to the first row.
    fn start(&mut self, opened: &Opened, warnings: &mut Vec<Warning>) {
        let State::Waiting(stmt) = std::mem::replace(&mut self.state, State::Done) else { return };
        match stmt.query([]) {
            Ok(rows) => {
                self.state = State::Open(rows);
                self.advance(opened, warnings);
            }
            Err(e) => warnings.push(self.warning(
                opened,
                None,
                None,
                format!("not read: {}", describe("reading the messages table", &e)),
            )),
        }
    }

    /// Moves to the next row that names a known topic at a valid time (the open pass counted
    /// the others), or to the end.
    fn advance(&mut self, opened: &Opened, warnings: &mut Vec<Warning>) {
        self.head = None;
        let State::Open(rows) = &mut self.state else { return };
        loop {
            if let Err(e) = rows.advance() {
                let message = format!(
                    "{}; the rest of this file is not read",
                    describe("reading the messages table", &e)
                );
                warnings.push(self.warning(opened, None, self.last_ns, message));
                self.finish(opened);
                return;
            }
            let Some(row) = rows.get() else {
                self.finish(opened);
                return;
            };
            if let (Ok(id), Ok(ts)) = (row.get::<_, i64>(0), row.get::<_, i64>(1))
                && let (Some(&topic), Ok(ts)) = (opened.topics.get(&id), u64::try_from(ts))
            {
                self.head = Some((ts, topic));
                return;
            }
        }
    }

    /// Ends the cursor, and lets its file's connection free the pages it cached: a long split
    /// bag read in sequence then holds one file's cache at a time.
    fn finish(&mut self, opened: &Opened) {
        self.state = State::Done;
        let _ = opened.file.conn.release_memory();
    }

    /// Delivers the row the cursor is on, decompressed if `compressed`.
    fn deliver(
        &mut self,
        info: &RecordingInfo,
        compressed: bool,
        outcome: &mut ReadOutcome,
        sink: &mut dyn FnMut(RawMessage<'_>),
    ) {
        let (Some((ts, topic)), State::Open(rows)) = (self.head, &self.state) else { return };
        let Some(row) = rows.get() else { return };
        let payload = match row.get_ref(2) {
            Ok(ValueRef::Blob(b) | ValueRef::Text(b)) => Ok(b),
            Ok(other) => Err(Skip::NotABlob(other.data_type())),
            Err(e) => Err(Skip::Row(e)),
        };
        let decompressed;
        let data = match payload {
            Ok(b) if compressed => match decompress_message(b) {
                Ok(d) => {
                    decompressed = d;
                    Ok(decompressed.as_slice())
                }
                Err(why) => Err(Skip::Decompress(why)),
            },
            other => other,
        };
        match data {
            Ok(data) => {
                outcome.messages += 1;
                self.last_ns = Some(ts);
                sink(RawMessage { topic: &info.topics[topic], log_time_ns: ts, data });
            }
            Err(why) => {
                self.skipped += 1;
                self.first_skip.get_or_insert((ts, topic, why));
            }
        }
    }
}

impl Recording for Db3Recording {
    fn info(&self) -> &RecordingInfo {
        &self.info
    }

    fn read(
        &mut self,
        topics: &[&str],
        sink: &mut dyn FnMut(RawMessage<'_>),
    ) -> Result<ReadOutcome, RecordingError> {
        let this = &*self;
        let mut outcome = ReadOutcome { warnings: this.open_warnings.clone(), messages: 0 };
        // Each file that holds a wanted message, by its first one.
        let mut plans = Vec::new();
        for (i, opened) in this.files.iter().enumerate() {
            let mut ids: Vec<i64> = opened
                .topics
                .iter()
                .filter(|(_, t)| topics.iter().any(|want| same_topic(want, &this.info.topics[**t].name)))
                .map(|(id, _)| *id)
                .collect();
            ids.sort_unstable();
            let start = ids.iter().filter_map(|id| opened.file.stats.get(id)).map(|s| s.first_ns).min();
            if let Some(start) = start {
                plans.push((start, i, ids));
            }
        }
        plans.sort_by_key(|(start, i, _)| (*start, *i));
        let mut statements = Vec::new();
        for (start, i, ids) in plans {
            let opened = &this.files[i];
            let index = opened.file.timestamp_index.as_deref().map(|n| format!(" INDEXED BY {}", quoted(n)));
            let ids: Vec<String> = ids.iter().map(i64::to_string).collect();
            let sql = format!(
                "SELECT topic_id, timestamp, data FROM messages{} WHERE topic_id IN ({}) ORDER BY timestamp, rowid",
                index.unwrap_or_default(),
                ids.join(", ")
            );
            match opened.file.conn.prepare(&sql) {
                Ok(stmt) => statements.push((i, start, stmt)),
                Err(e) => outcome.warnings.push(Warning {
                    file: opened.file.path.clone(),
                    topic: None,
                    time_s: None,
                    message: format!("not read: {}", describe("reading the messages table", &e)),
                }),
            }
        }
        let mut cursors: Vec<Cursor<'_, '_>> = statements
            .iter_mut()
            .map(|(file, start_ns, stmt)| Cursor {
                file: *file,
                start_ns: *start_ns,
                state: State::Waiting(stmt),
                head: None,
                last_ns: None,
                skipped: 0,
                first_skip: None,
            })
            .collect();
        let mut next = 0;
        loop {
            let earliest = cursors.iter().filter_map(|c| c.head).map(|(t, _)| t).min();
            // Open every file whose first wanted message may come before the earliest pending.
            if let Some(cursor) = cursors.get_mut(next)
                && earliest.is_none_or(|t| cursor.start_ns <= t)
            {
                next += 1;
                cursor.start(&this.files[cursor.file], &mut outcome.warnings);
                continue;
            }
            let Some(t) = earliest else { break };
            // Equal times go in file order (the cursors are in order of their files' starts).
            let Some(cursor) = cursors.iter_mut().find(|c| c.head.is_some_and(|(h, _)| h == t)) else {
                break;
            };
            cursor.deliver(&this.info, this.compressed_messages, &mut outcome, sink);
            cursor.advance(&this.files[cursor.file], &mut outcome.warnings);
        }
        for cursor in &cursors {
            if let Some((ts, topic, why)) = &cursor.first_skip {
                let opened = &this.files[cursor.file];
                let message = format!("{} message(s) skipped; the first: {why}", cursor.skipped);
                let topic = Some(this.info.topics[*topic].name.clone());
                outcome.warnings.push(cursor.warning(opened, topic, Some(*ts), message));
            }
        }
        Ok(outcome)
    }
}
