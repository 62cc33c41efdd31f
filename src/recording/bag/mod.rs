//! ROS 1 bags (format 2.0), with uncompressed, bz2 and lz4 chunks.
//!
//! A bag is a sequence of records, each a length-prefixed header of `name=value` fields and a
//! length-prefixed data block. Messages sit in chunks (compressed or not); after each chunk come
//! its index data records, and at `index_pos` (named in the bag header) the index section lists
//! every connection and one chunk info per chunk: its position, time range and the connections
//! in it. [`BagRecording::open`] reads only that index. [`Recording::read`] then loads the chunks
//! that hold a wanted connection in time order, a few at a time, and merges their messages into
//! log-time order. A bag whose index cannot be used (a recorder killed before it closed the bag
//! leaves `index_pos` 0; a truncated file loses it) is walked chunk by chunk instead, as far as
//! it is readable, and the same read follows.
//!
//! This reader is written here, on the `bzip2` and `lz4` crates, rather than on the `rosbag`
//! crate (0.6), because that crate slices its memory map with the header's `index_pos` unchecked
//! and so panics on exactly the damaged bags this tool must survive (truncated, or never
//! closed), reserves a chunk's decompressed size from its header before decompressing (up to
//! 4 GiB), decodes lz4 without a bound, and keeps its record parsers private, so the readable
//! part of a damaged bag cannot be read through it. Here, every length read from the file is
//! checked against the bytes that are there and against [`MAX_RECORD_BYTES`](super::MAX_RECORD_BYTES) before anything
//! is allocated, and decompression stops at the size the chunk claims.
//!
//! The parts: `records` frames records and says what is wrong with one (`BagError`), `chunks`
//! loads and walks a chunk, `index` learns what the bag holds at open, and this file is the
//! reader that ties them together.
//!
//! What a read holds is bounded by [`super::budget::HELD_CHUNK_BYTES`] whatever the file says: a chunk is
//! decompressed once however many chunk infos name it (`index`), the merge keeps of a chunk
//! only its wanted messages when they are a small part of it, and a chunk that does not fit
//! beside the chunks overlapping it in time is skipped with a warning (see
//! [`super::budget`]).

mod chunks;
mod index;
mod records;

pub(crate) use records::op;
#[cfg(test)]
mod tests;

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use self::chunks::{Entry, chunk_records, load_chunk};
use self::index::{ChunkEntry, Contents, read_index, walk};
use self::records::{BagError, Header, Source};
use super::{
    Format, RawMessage, ReadOutcome, Recording, RecordingError, RecordingInfo, Topic, TopicSchema, Warning,
    same_topic,
};

/// The first bytes of every bag of format 2.0.
pub(crate) const MAGIC: &[u8] = b"#ROSBAG V2.0\n";

/// A ROS 1 bag, ready to stream.
pub struct BagRecording {
    info: RecordingInfo,
    path: PathBuf,
    size: u64,
    /// Connection id → index into `info.topics` (several connections may share a topic).
    connections: HashMap<u32, usize>,
    /// Every chunk, from the index or from a walk of the file.
    chunks: Vec<ChunkEntry>,
    /// Damage met at open (an unusable index, a walk cut short): reported by every read.
    open_warnings: Vec<Warning>,
    /// Topic name → its first connection's message definition, as a `ros1msg` schema.
    schemas: HashMap<String, TopicSchema>,
}

impl BagRecording {
    /// Opens a `.bag` file: reads its header and index, or walks its chunks when the index is
    /// missing or damaged.
    pub fn open(path: &Path) -> Result<Self, RecordingError> {
        let file = super::files::open_regular(path)?;
        let size = file.metadata().map_err(|e| RecordingError::io(path, e))?.len();
        let src = Source { file, size, path };
        let magic = src.bytes_at(0, MAGIC.len() as u64, true).map_err(|e| src.corrupt(e))?;
        if magic != MAGIC {
            return Err(RecordingError::NotARecording {
                path: path.to_owned(),
                reason: "not a ROS 1 bag of format 2.0 (no #ROSBAG V2.0 line)".into(),
            });
        }
        let header_pos = MAGIC.len() as u64;
        let (index_pos, chunk_count, start) = src
            .record_at(header_pos)
            .and_then(|r| {
                let h = Header::parse(&r.header)?;
                if h.op()? != op::BAG_HEADER {
                    return Err(BagError::FirstNotHeader);
                }
                Ok((h.u64("index_pos")?, h.u32("chunk_count")?, r.end()))
            })
            .map_err(|e| src.corrupt(BagError::BagHeader(Box::new(e))))?;
        let mut open_warnings = Vec::new();
        let mut warn = |message: String| {
            open_warnings.push(Warning { file: path.to_owned(), topic: None, time_s: None, message })
        };
        let index = if index_pos == 0 {
            Err(BagError::NotClosed)
        } else if index_pos < start || index_pos >= size {
            Err(BagError::IndexOutside { pos: index_pos, size })
        } else {
            read_index(&src, start, index_pos, chunk_count)
        };
        let contents = match index {
            Ok(contents) => contents,
            // Not damage to walk around: a bag that lists that many is refused.
            Err(BagError::TooManyConnections) => return Err(src.corrupt(BagError::TooManyConnections)),
            Err(why) => {
                // To the end of the file: past the chunks, the index's own records are harmless.
                let (contents, damage) = walk(&src, start, size);
                if let Some((at, reason)) = damage {
                    if contents.connections.is_empty() || matches!(reason, BagError::TooManyConnections) {
                        return Err(src.corrupt(format!("{why}; no readable chunk: {reason} at byte {at}")));
                    }
                    warn(format!(
                        "{why}; read the chunks in file order; damaged or truncated at byte {at} of {size}: \
                         {reason}; nothing after it is read"
                    ));
                } else {
                    warn(format!("{why}; read the chunks in file order"));
                }
                contents
            }
        };
        Ok(Self::from_contents(path, size, contents, open_warnings))
    }

    fn from_contents(path: &Path, size: u64, contents: Contents, open_warnings: Vec<Warning>) -> Self {
        let mut topics: Vec<Topic> = Vec::new();
        let mut connections = HashMap::new();
        let mut schemas = HashMap::new();
        // Topic name → index into `topics`: several connections may share a topic.
        let mut by_name: HashMap<String, usize> = HashMap::new();
        for c in contents.connections {
            if connections.contains_key(&c.id) {
                continue;
            }
            if !c.definition.is_empty() {
                schemas.entry(c.topic.trim_start_matches('/').to_owned()).or_insert_with(|| TopicSchema {
                    name: c.type_name.clone(),
                    encoding: "ros1msg".into(),
                    data: c.definition.into_bytes(),
                });
            }
            let index = match by_name.get(&c.topic) {
                Some(&i) => i,
                None => {
                    by_name.insert(c.topic.clone(), topics.len());
                    topics.push(Topic {
                        name: c.topic,
                        type_name: c.type_name,
                        encoding: "ros1".into(),
                        message_count: Some(0),
                    });
                    topics.len() - 1
                }
            };
            connections.insert(c.id, index);
        }
        for chunk in &contents.chunks {
            for (conn, n) in &chunk.counts {
                if let Some(t) = connections.get(conn).and_then(|&i| topics.get_mut(i))
                    && let Some(count) = &mut t.message_count
                {
                    *count += u64::from(*n);
                }
            }
        }
        let info = RecordingInfo {
            path: path.to_owned(),
            format: Format::Bag,
            topics,
            start_ns: contents.chunks.iter().map(|c| c.start_ns).min(),
            end_ns: contents.chunks.iter().map(|c| c.end_ns).max(),
            size_bytes: size,
        };
        Self {
            info,
            path: path.to_owned(),
            size,
            connections,
            chunks: contents.chunks,
            open_warnings,
            schemas,
        }
    }
}

/// A chunk being delivered: its buffer and its wanted messages, in time order.
struct Open {
    data: Vec<u8>,
    entries: Vec<Entry>,
    next: usize,
}

impl Open {
    fn peek(&self) -> Option<u64> {
        self.entries.get(self.next).map(|e| e.time_ns)
    }
}

/// The chunk `data` cut down to the messages of `entries` (their ranges moved to match) when
/// they are less than half of it: a chunk of camera images held for its odometry would hold the
/// images too.
fn compact(data: Vec<u8>, entries: &mut [Entry]) -> Vec<u8> {
    let wanted: usize = entries.iter().map(|e| e.end - e.start).sum();
    if wanted >= data.len() / 2 {
        return data;
    }
    let mut out = Vec::with_capacity(wanted);
    for e in entries.iter_mut() {
        let start = out.len();
        out.extend_from_slice(&data[e.start..e.end]);
        (e.start, e.end) = (start, out.len());
    }
    out
}

impl Recording for BagRecording {
    fn info(&self) -> &RecordingInfo {
        &self.info
    }

    fn schema(&self, topic: &str) -> Option<&TopicSchema> {
        // Keyed without leading slashes, as `same_topic` compares.
        self.schemas.get(topic.trim_start_matches('/'))
    }

    fn read(
        &mut self,
        topics: &[&str],
        sink: &mut dyn FnMut(RawMessage<'_>),
    ) -> Result<ReadOutcome, RecordingError> {
        let mut outcome = ReadOutcome { warnings: self.open_warnings.clone(), messages: 0 };
        let wanted: HashMap<u32, usize> = self
            .connections
            .iter()
            .filter(|(_, t)| topics.iter().any(|want| same_topic(want, &self.info.topics[**t].name)))
            .map(|(c, t)| (*c, *t))
            .collect();
        if wanted.is_empty() {
            return Ok(outcome);
        }
        let file = super::files::open_regular(&self.path)?;
        let src = Source { file, size: self.size, path: &self.path };
        let mut todo: Vec<&ChunkEntry> = self
            .chunks
            .iter()
            .filter(|c| c.counts.iter().any(|(conn, _)| wanted.contains_key(conn)))
            .collect();
        todo.sort_by_key(|c| (c.start_ns, c.pos));
        let is_wanted = |conn: u32| wanted.contains_key(&conn);
        let mut open: Vec<Open> = Vec::new();
        // Bytes of the chunks in `open`: what the read holds (see the module doc).
        let mut held = 0u64;
        let mut next = 0;
        loop {
            // Load every chunk that may hold a message earlier than the earliest one pending:
            // chunks overlap in time when a bag was merged or recorded by several threads.
            let earliest = open.iter().filter_map(Open::peek).min();
            if let Some(chunk) = todo.get(next)
                && earliest.is_none_or(|t| chunk.start_ns <= t)
            {
                next += 1;
                let warn = |message: String| Warning {
                    file: self.path.clone(),
                    topic: None,
                    time_s: Some(chunk.start_ns as f64 * 1e-9),
                    message,
                };
                match load_chunk(&src, chunk.pos, held) {
                    Ok(loaded) => {
                        let (_, mut entries, inner) = chunk_records(&loaded.data, Some(&is_wanted));
                        // The index's range is the recorder's min and max of the record times
                        // in the chunk: a time outside it is a damaged record (an uncompressed
                        // chunk has no checksum), and would stretch the tick grid by years.
                        let range = chunk.start_ns..=chunk.end_ns;
                        if let Some(odd) = entries.iter().find(|e| !range.contains(&e.time_ns)) {
                            let n = entries.iter().filter(|e| !range.contains(&e.time_ns)).count();
                            outcome.warnings.push(Warning {
                                file: self.path.clone(),
                                topic: wanted.get(&odd.conn).map(|&t| self.info.topics[t].name.clone()),
                                time_s: Some(odd.time_ns as f64 * 1e-9),
                                message: format!(
                                    "{n} message(s) of the chunk at byte {} skipped: record time outside \
                                     the chunk's indexed range {:.3}–{:.3} s",
                                    chunk.pos,
                                    chunk.start_ns as f64 * 1e-9,
                                    chunk.end_ns as f64 * 1e-9
                                ),
                            });
                            entries.retain(|e| range.contains(&e.time_ns));
                        }
                        if let Some(damage) = loaded.damage.or(inner) {
                            outcome.warnings.push(warn(format!(
                                "chunk at byte {} is damaged: {damage}; {} message(s) before the damage \
                                 were read, the rest of the chunk skipped",
                                chunk.pos,
                                entries.len()
                            )));
                        }
                        if !entries.is_empty() {
                            let data = compact(loaded.data, &mut entries);
                            held += data.len() as u64;
                            open.push(Open { data, entries, next: 0 });
                        }
                    }
                    Err(reason @ BagError::OverBudget { .. }) => outcome
                        .warnings
                        .push(warn(format!("skipped the chunk at byte {}: {reason}", chunk.pos))),
                    Err(reason) => outcome
                        .warnings
                        .push(warn(format!("skipped a damaged chunk at byte {}: {reason}", chunk.pos))),
                }
                continue;
            }
            let Some(t) = earliest else { break };
            let Some(i) = open.iter().position(|c| c.peek() == Some(t)) else { break };
            let chunk = &mut open[i];
            let e = chunk.entries[chunk.next];
            chunk.next += 1;
            if let Some(&topic) = wanted.get(&e.conn) {
                outcome.messages += 1;
                sink(RawMessage {
                    topic: &self.info.topics[topic],
                    log_time_ns: e.time_ns,
                    data: &chunk.data[e.start..e.end],
                });
            }
            if chunk.peek().is_none() {
                // `remove`, not `swap_remove`: equal times go in load order.
                held -= open.remove(i).data.len() as u64;
            }
        }
        Ok(outcome)
    }
}
