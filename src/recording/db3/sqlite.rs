//! One rosbag2 SQLite file: opened read-only, checked, and what it holds.
//!
//! The file is first checked by hand against the SQLite header (magic, page size, the page
//! count the header claims against the bytes there), so that the common damage, a file cut
//! short, is named as such rather than as SQLite's "database disk image is malformed". Then it
//! is opened read-only and `immutable` (nothing is written beside the bag: no `-journal`, no
//! `-wal`, no lock), with a length limit so that no value larger than [`MAX_RECORD_BYTES`] is
//! ever allocated, and with the checks that make SQLite find a damaged page rather than read
//! garbage from it. Its tables must be rosbag2's: `topics` (id, name, type,
//! serialization_format) and `messages` (topic_id, timestamp, data); the other columns and
//! tables of the versions since Foxy (QoS, type hashes, `schema`, `metadata`,
//! `message_definitions`) are not needed.
//!
//! The open pass then walks the whole `messages` table (its topic ids and timestamps, not the
//! payloads) for each topic's count and time range, and counts the timestamp index's entries,
//! which walks every page of the index: so a truncated file or a damaged page of the table or
//! its index is an error at open, with the file named, rather than a read that stops part way
//! through. What it cannot see is a damaged overflow page (the tail of a payload larger than a
//! page), which a read meets and reports as a warning.

use std::collections::{HashMap, HashSet};
use std::io::Read;
use std::path::{Path, PathBuf};

use rusqlite::limits::Limit;
use rusqlite::{Connection, ErrorCode, OpenFlags};

use crate::recording::budget::MAX_TOPICS;
use crate::recording::{MAX_RECORD_BYTES, RecordingError};

/// The first 16 bytes of every SQLite 3 database.
pub(crate) const MAGIC: &[u8; 16] = b"SQLite format 3\0";

/// Size of the SQLite database header, bytes.
const HEADER_BYTES: usize = 100;

/// A row of the `topics` table.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(super) struct FileTopic {
    /// `id`, what `messages.topic_id` refers to.
    pub id: i64,
    /// `name`.
    pub name: String,
    /// `type` (`nav_msgs/msg/Odometry`).
    pub type_name: String,
    /// `serialization_format` (`cdr`).
    pub encoding: String,
}

/// What the open pass learnt of one topic's messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct TopicStats {
    /// Messages.
    pub count: u64,
    /// Earliest timestamp, nanoseconds.
    pub first_ns: u64,
    /// Latest timestamp, nanoseconds.
    pub last_ns: u64,
}

/// One open `.db3` file and what it holds.
pub(super) struct Db3File {
    /// The file as the bag names it: what every message about it says.
    pub path: PathBuf,
    /// Its size on disk, bytes.
    pub size: u64,
    /// The open database (a decompressed copy, for a file-compressed bag).
    pub conn: Connection,
    /// The rows of `topics`, in id order.
    pub topics: Vec<FileTopic>,
    /// Topic id → its messages, for every topic that has any.
    pub stats: HashMap<i64, TopicStats>,
    /// The timestamp index, when the file has one (real bags do; rosbag2 creates
    /// `timestamp_idx`): reads go through it, in timestamp order, without a sort.
    pub timestamp_index: Option<String>,
    /// Damage the open pass met that does not stop the read, said once per read.
    pub damage: Vec<String>,
    /// The `metadata` table's YAML (rosbag2 from Iron on), when there is one.
    pub metadata: Option<serde_yaml::Value>,
}

/// What went wrong in SQLite, `doing` saying what was being done: a damaged file is named as
/// such, with SQLite's own words kept for a search.
pub(super) fn describe(doing: &str, err: &rusqlite::Error) -> String {
    match err.sqlite_error_code() {
        Some(ErrorCode::DatabaseCorrupt) => {
            format!("{doing}: the file is damaged or truncated (SQLite: {err})")
        }
        Some(ErrorCode::NotADatabase) => format!("{doing}: not an SQLite database (SQLite: {err})"),
        Some(ErrorCode::TooBig) => {
            format!("{doing}: a value larger than {} MiB (SQLite: {err})", MAX_RECORD_BYTES >> 20)
        }
        Some(_) => format!("{doing}: SQLite: {err}"),
        None => format!("{doing}: {err}"),
    }
}

/// What went wrong in SQLite, as a [`RecordingError`] on `path` (see [`describe`]).
pub(super) fn sqlite_error(path: &Path, doing: &str, err: rusqlite::Error) -> RecordingError {
    let reason = describe(doing, &err);
    match err.sqlite_error_code() {
        Some(ErrorCode::SystemIoFailure | ErrorCode::CannotOpen | ErrorCode::PermissionDenied) => {
            RecordingError::io(path, std::io::Error::other(reason))
        }
        _ => RecordingError::Corrupt { path: path.to_owned(), reason },
    }
}

/// Checks the first bytes of `path` (`size` bytes long) as an SQLite database header: the
/// magic, and a page count that the file has room for.
pub(super) fn check_header(path: &Path, size: u64) -> Result<(), RecordingError> {
    if size == 0 {
        return Err(RecordingError::NotARecording { path: path.to_owned(), reason: "empty file".into() });
    }
    let mut header = [0u8; HEADER_BYTES];
    let mut n = 0;
    let mut file = crate::recording::files::open_regular(path)?;
    while n < HEADER_BYTES {
        match file.read(&mut header[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) => return Err(RecordingError::io(path, e)),
        }
    }
    if !header[..n].starts_with(&MAGIC[..n.min(MAGIC.len())]) {
        return Err(RecordingError::NotARecording {
            path: path.to_owned(),
            reason: "not an SQLite database (no `SQLite format 3` header), so not a rosbag2 .db3 bag".into(),
        });
    }
    let corrupt = |reason: String| RecordingError::Corrupt { path: path.to_owned(), reason };
    if n < HEADER_BYTES {
        return Err(corrupt(format!(
            "truncated: {n} bytes, less than an SQLite header ({HEADER_BYTES} bytes)"
        )));
    }
    // Page size: big-endian at 16, a power of two from 512 to 32768, or 1 for 65536.
    let page_size = match u16::from_be_bytes([header[16], header[17]]) {
        1 => 65536u64,
        p if p >= 512 && p.is_power_of_two() => u64::from(p),
        p => return Err(corrupt(format!("SQLite header: page size {p} is not one SQLite writes"))),
    };
    // The page count at 28 is valid when the change counter at 24 equals the one at 92 (every
    // SQLite since 3.7.0 keeps it so); then the file must hold that many pages.
    let change_counter = &header[24..28];
    let valid_for = &header[92..96];
    let pages = u64::from(u32::from_be_bytes([header[28], header[29], header[30], header[31]]));
    if change_counter == valid_for && pages > 0 && pages.saturating_mul(page_size) > size {
        return Err(corrupt(format!(
            "truncated: the SQLite header says {pages} pages of {page_size} bytes ({} bytes), the file has {size}",
            pages * page_size
        )));
    }
    if !size.is_multiple_of(page_size) {
        return Err(corrupt(format!(
            "truncated: {size} bytes is not a whole number of {page_size}-byte SQLite pages"
        )));
    }
    Ok(())
}

/// The SQLite URI of `path`, read-only and immutable. Every byte outside the unreserved set is
/// percent-encoded, so that `?`, `#` and `%` in a name are taken as part of it.
fn uri(path: &Path) -> String {
    let mut out = String::from("file:");
    for &b in path.as_os_str().as_encoded_bytes() {
        if b.is_ascii_alphanumeric() || matches!(b, b'/' | b'-' | b'_' | b'.' | b'~') {
            out.push(char::from(b));
        } else {
            out.push_str(&format!("%{b:02X}"));
        }
    }
    out.push_str("?mode=ro&immutable=1");
    out
}

/// Opens the database at `db` (the file itself, or its decompressed copy) read-only; errors
/// name `path`, the file as the bag names it.
fn connect(path: &Path, db: &Path) -> Result<Connection, RecordingError> {
    let flags =
        OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX | OpenFlags::SQLITE_OPEN_URI;
    let conn = Connection::open_with_flags(uri(db), flags).map_err(|e| sqlite_error(path, "opening", e))?;
    // No value (a payload) larger than a record this tool accepts is ever materialised.
    conn.set_limit(Limit::SQLITE_LIMIT_LENGTH, MAX_RECORD_BYTES as i32)
        .map_err(|e| sqlite_error(path, "opening", e))?;
    // `cell_size_check`: a damaged page is found when it is read, not walked into. A bag's schema
    // is not trusted (no functions from its views or triggers), nothing is written, and a sort
    // (a bag without a timestamp index) spills to temporary files, not to memory.
    conn.execute_batch(
        "PRAGMA cell_size_check = ON; PRAGMA trusted_schema = OFF; PRAGMA query_only = ON; \
         PRAGMA temp_store = FILE;",
    )
    .map_err(|e| sqlite_error(path, "opening", e))?;
    Ok(conn)
}

/// The columns of `table`, or none when there is no such table.
fn columns(conn: &Connection, path: &Path, table: &str) -> Result<Vec<String>, RecordingError> {
    let doing = format!("reading the schema of `{table}`");
    let is_table: bool = conn
        .query_row("SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = ?1", [table], |r| {
            r.get::<_, i64>(0)
        })
        .map(|n| n > 0)
        .map_err(|e| sqlite_error(path, &doing, e))?;
    if !is_table {
        return Ok(Vec::new());
    }
    let mut stmt =
        conn.prepare(&format!("PRAGMA table_info({table})")).map_err(|e| sqlite_error(path, &doing, e))?;
    let names = stmt
        .query_map([], |r| r.get::<_, String>(1))
        .and_then(|rows| rows.collect::<Result<Vec<_>, _>>())
        .map_err(|e| sqlite_error(path, &doing, e))?;
    Ok(names)
}

/// Checks that the tables rosbag2 reads are there, with the columns it reads.
fn check_schema(conn: &Connection, path: &Path) -> Result<(), RecordingError> {
    const NEEDED: [(&str, &[&str]); 2] = [
        ("topics", &["id", "name", "type", "serialization_format"]),
        ("messages", &["topic_id", "timestamp", "data"]),
    ];
    for (table, needed) in NEEDED {
        let have = columns(conn, path, table)?;
        let not_rosbag2 = |what: String| RecordingError::NotARecording {
            path: path.to_owned(),
            reason: format!("an SQLite database but not a rosbag2 bag: {what}"),
        };
        if have.is_empty() {
            return Err(not_rosbag2(format!("no `{table}` table")));
        }
        if let Some(missing) = needed.iter().find(|c| !have.iter().any(|h| h.eq_ignore_ascii_case(c))) {
            return Err(not_rosbag2(format!("table `{table}` has no column `{missing}`")));
        }
    }
    Ok(())
}

/// The rows of `topics`, in id order; more than [`MAX_TOPICS`] are refused, before they are
/// all read.
fn read_topics(conn: &Connection, path: &Path) -> Result<Vec<FileTopic>, RecordingError> {
    let doing = "reading the topics table";
    let mut stmt = conn
        .prepare("SELECT id, name, type, serialization_format FROM topics ORDER BY id LIMIT ?1")
        .map_err(|e| sqlite_error(path, doing, e))?;
    let rows = stmt
        .query_map([MAX_TOPICS as i64 + 1], |r| {
            Ok(FileTopic { id: r.get(0)?, name: r.get(1)?, type_name: r.get(2)?, encoding: r.get(3)? })
        })
        .and_then(|rows| rows.collect::<Result<Vec<_>, _>>())
        .map_err(|e| sqlite_error(path, doing, e))?;
    if rows.len() > MAX_TOPICS {
        return Err(super::too_many_topics(path));
    }
    Ok(rows)
}

/// The index on `messages` whose first column is `timestamp`, when there is one.
fn timestamp_index(conn: &Connection, path: &Path) -> Result<Option<String>, RecordingError> {
    let doing = "reading the indexes of `messages`";
    let mut stmt = conn.prepare("PRAGMA index_list(messages)").map_err(|e| sqlite_error(path, doing, e))?;
    let names = stmt
        .query_map([], |r| r.get::<_, String>(1))
        .and_then(|rows| rows.collect::<Result<Vec<_>, _>>())
        .map_err(|e| sqlite_error(path, doing, e))?;
    for name in names {
        let first: Option<String> = conn
            .query_row("SELECT name FROM pragma_index_info(?1) WHERE seqno = 0", [&name], |r| r.get(0))
            .map(Some)
            .or_else(|e| match e {
                rusqlite::Error::QueryReturnedNoRows => Ok(None),
                e => Err(e),
            })
            .map_err(|e| sqlite_error(path, doing, e))?;
        if first.as_deref() == Some("timestamp") {
            return Ok(Some(name));
        }
    }
    Ok(None)
}

/// SQL for a name (an index's), quoted.
pub(super) fn quoted(name: &str) -> String {
    format!("\"{}\"", name.replace('"', "\"\""))
}

/// The `metadata` table's last YAML (rosbag2 from Iron on writes the bag's metadata there too).
fn stored_metadata(conn: &Connection, path: &Path) -> Result<Option<serde_yaml::Value>, RecordingError> {
    if !columns(conn, path, "metadata")?.iter().any(|c| c == "metadata") {
        return Ok(None);
    }
    let text: Option<String> = conn
        .query_row("SELECT metadata FROM metadata ORDER BY rowid DESC LIMIT 1", [], |r| r.get(0))
        .map(Some)
        .or_else(|e| match e {
            rusqlite::Error::QueryReturnedNoRows | rusqlite::Error::InvalidColumnType(..) => Ok(None),
            e => Err(e),
        })
        .map_err(|e| sqlite_error(path, "reading the metadata table", e))?;
    // Metadata that does not parse is no reason not to read the messages.
    Ok(text.and_then(|t| serde_yaml::from_str(&t).ok()))
}

impl Db3File {
    /// Opens the `.db3` at `db` (`path` itself, or its decompressed copy), named `path` in
    /// every error: checks it, and learns what it holds by the open pass.
    pub(super) fn open(path: &Path, db: &Path, size: u64) -> Result<Self, RecordingError> {
        let db_size = std::fs::metadata(db).map_err(|e| RecordingError::io(path, e))?.len();
        check_header(db, db_size).map_err(|e| match e {
            // The copy's path means nothing to the user: name the bag's file.
            RecordingError::NotARecording { reason, .. } => {
                RecordingError::NotARecording { path: path.to_owned(), reason }
            }
            RecordingError::Corrupt { reason, .. } => {
                RecordingError::Corrupt { path: path.to_owned(), reason }
            }
            e => e,
        })?;
        let conn = connect(path, db)?;
        check_schema(&conn, path)?;
        let topics = read_topics(&conn, path)?;
        let timestamp_index = timestamp_index(&conn, path)?;
        let metadata = stored_metadata(&conn, path)?;
        let mut file = Self {
            path: path.to_owned(),
            size,
            conn,
            topics,
            stats: HashMap::new(),
            timestamp_index,
            damage: Vec::new(),
            metadata,
        };
        file.scan()?;
        // The pages the pass cached are not needed again until a read.
        let _ = file.conn.release_memory();
        Ok(file)
    }

    /// The open pass: every row's topic and timestamp, and the timestamp index walked.
    fn scan(&mut self) -> Result<(), RecordingError> {
        let path = &self.path;
        let doing = "reading the messages table";
        let mut stmt = self
            .conn
            .prepare("SELECT topic_id, timestamp FROM messages")
            .map_err(|e| sqlite_error(path, doing, e))?;
        let mut rows = stmt.query([]).map_err(|e| sqlite_error(path, doing, e))?;
        let listed: HashSet<i64> = self.topics.iter().map(|t| t.id).collect();
        let (mut rows_seen, mut not_integer, mut negative, mut orphans) = (0u64, 0u64, 0u64, 0u64);
        while let Some(row) = rows.next().map_err(|e| sqlite_error(path, doing, e))? {
            rows_seen += 1;
            let (Ok(id), Ok(ts)) = (row.get::<_, i64>(0), row.get::<_, i64>(1)) else {
                not_integer += 1;
                continue;
            };
            let Ok(ts) = u64::try_from(ts) else {
                negative += 1;
                continue;
            };
            if !listed.contains(&id) {
                orphans += 1;
                continue;
            }
            self.stats
                .entry(id)
                .and_modify(|s| {
                    s.count += 1;
                    s.first_ns = s.first_ns.min(ts);
                    s.last_ns = s.last_ns.max(ts);
                })
                .or_insert(TopicStats { count: 1, first_ns: ts, last_ns: ts });
        }
        drop(rows);
        drop(stmt);
        if let Some(index) = &self.timestamp_index {
            // Counting through the index visits each of its pages: a damaged one is found here.
            let doing = "reading the timestamp index of the messages table";
            let entries: i64 = self
                .conn
                .query_row(&format!("SELECT count(*) FROM messages INDEXED BY {}", quoted(index)), [], |r| {
                    r.get(0)
                })
                .map_err(|e| sqlite_error(path, doing, e))?;
            if u64::try_from(entries).ok() != Some(rows_seen) {
                self.damage.push(format!(
                    "the timestamp index lists {entries} messages, the table holds {rows_seen}: the index is \
                     damaged, and messages are read in its order"
                ));
            }
        }
        for (n, what) in [
            (not_integer, "a topic id or timestamp that is not an integer"),
            (negative, "a negative timestamp"),
            (orphans, "a topic id that the topics table does not list"),
        ] {
            if n > 0 {
                self.damage.push(format!("{n} message(s) with {what} skipped"));
            }
        }
        Ok(())
    }
}
