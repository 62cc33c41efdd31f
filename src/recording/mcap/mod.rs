//! MCAP files and rosbag2 directories of MCAP files.
//!
//! An indexed file (one with a summary and chunk indexes, as `ros2 bag record` writes) is read
//! through its chunk index: chunks holding none of the wanted channels are skipped without being
//! read, the rest are read in parallel and their messages delivered in log-time order. What can
//! run beside the delivery does (each chunk read, decompressed in one call, CRC-checked, its
//! message records found and sorted), so that the delivering thread only merges the chunks'
//! sorted messages and hands them on, and reads chunks itself while the next is not read yet
//! (`pipeline`, which keeps what is read and not yet delivered within [`HELD_CHUNK_BYTES`],
//! whatever the number of cores: see [`super::budget`]); chunk buffers are reused from chunk to
//! chunk ([`ChunkBuffers`]). The index is checked at open: each chunk is listed once (an entry
//! repeating an offset is dropped), inside the file, and overlapping no other. A file without
//! a usable summary (unindexed, or truncated before its footer) is read front to back, and its
//! topics are learnt by a first pass at open. The record layer under both (summary, records,
//! chunks) is in `record_layer`, which says why it is not the `mcap` crate's.

mod pipeline;
mod record_layer;

use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::path::{Path, PathBuf};

use mcap::records::{ChunkIndex, Record};

use self::pipeline::Pipeline;
use self::record_layer::{
    McapDamage, codec_of, decompress_chunk, decompress_chunk_into, linear_pass, parse_checked, read_summary,
    schema_of, walk_records,
};
use super::bounded::read_at;
use super::budget::{HELD_CHUNK_BYTES, MAX_TOPICS};
use super::rosbag2::{Metadata, files_with_extension};
use super::{
    Format, MAX_RECORD_BYTES, RawMessage, ReadOutcome, Recording, RecordingError, RecordingInfo, Topic,
    TopicSchema, Warning, same_topic,
};

/// A single MCAP file, or a rosbag2 directory of them, ready to stream.
pub struct McapRecording {
    info: RecordingInfo,
    files: Vec<McapFile>,
    /// Topic name ([`schema_key`]) → the schema of its channel (the first file's, in a rosbag2
    /// directory).
    schemas: HashMap<String, TopicSchema>,
}

struct McapFile {
    path: PathBuf,
    size: u64,
    /// Channel id → index into `info.topics`.
    channels: HashMap<u16, usize>,
    /// Chunk indexes, when the file has a summary that lists them: each chunk once, in the
    /// file, overlapping none other ([`checked_chunks`]).
    chunks: Option<Vec<ChunkIndex>>,
    /// What was wrong with the chunk index at open: reported by every read.
    open_warnings: Vec<Warning>,
}

struct Scanned {
    channels: BTreeMap<u16, (String, String, String)>,
    schemas: BTreeMap<u16, TopicSchema>,
    counts: HashMap<u16, u64>,
    start_ns: Option<u64>,
    end_ns: Option<u64>,
    chunks: Option<Vec<ChunkIndex>>,
    warnings: Vec<String>,
}

impl McapRecording {
    /// Opens a single `.mcap` file.
    pub fn open_file(path: &Path) -> Result<Self, RecordingError> {
        Self::open_files(path, Format::Mcap, vec![path.to_owned()])
    }

    /// Opens a rosbag2 directory of MCAP files: the files its `metadata.yaml` lists, in order
    /// (all `.mcap` files of the directory, sorted, when it lists none). A directory of another
    /// storage goes to its own reader: [`super::open`] tells the storage from `metadata`, which it
    /// parsed, and sends `sqlite3` directories to [`super::db3`].
    pub(crate) fn open_rosbag2(dir: &Path, metadata: Metadata) -> Result<Self, RecordingError> {
        // MCAP compresses its own chunks; rosbag2's file or message compression on top of it
        // is rare, and not read here.
        if let Some(mode) = &metadata.compression_mode {
            return Err(RecordingError::NotARecording {
                path: dir.to_owned(),
                reason: format!(
                    "rosbag2 file compression `{mode}` of MCAP storage is not read; re-record with MCAP chunk \
                     compression"
                ),
            });
        }
        let mut files = metadata.files(dir)?;
        if files.is_empty() {
            files = files_with_extension(dir, "mcap")?;
        }
        if files.is_empty() {
            return Err(RecordingError::NotARecording {
                path: dir.to_owned(),
                reason: "a directory with no bag: no metadata.yaml file list and no .mcap file".into(),
            });
        }
        Self::open_files(dir, Format::Rosbag2, files)
    }

    fn open_files(path: &Path, format: Format, paths: Vec<PathBuf>) -> Result<Self, RecordingError> {
        let mut info = RecordingInfo::empty(path, format);
        let mut files = Vec::new();
        let mut schemas = HashMap::new();
        // Topic name → index into `info.topics`: 65 535 channels must not cost a search each.
        let mut by_name: HashMap<String, usize> = HashMap::new();
        for file_path in paths {
            let size = std::fs::metadata(&file_path).map_err(|e| RecordingError::io(&file_path, e))?.len();
            let scanned = scan(&file_path, size)?;
            let mut channels = HashMap::new();
            for (id, (topic, type_name, encoding)) in scanned.channels {
                let count = scanned.counts.get(&id).copied();
                if let Some(schema) = scanned.schemas.get(&id) {
                    schemas.entry(schema_key(&topic).to_owned()).or_insert_with(|| schema.clone());
                }
                let index = match by_name.get(&topic).copied() {
                    Some(i) => {
                        let t = &mut info.topics[i];
                        t.message_count = match (t.message_count, count) {
                            (Some(a), Some(b)) => Some(a + b),
                            _ => None,
                        };
                        i
                    }
                    None => {
                        if info.topics.len() >= MAX_TOPICS {
                            return Err(RecordingError::NotARecording {
                                path: path.to_owned(),
                                reason: format!(
                                    "lists more than {MAX_TOPICS} topics, beyond any real recording's; refused"
                                ),
                            });
                        }
                        by_name.insert(topic.clone(), info.topics.len());
                        info.topics.push(Topic { name: topic, type_name, encoding, message_count: count });
                        info.topics.len() - 1
                    }
                };
                channels.insert(id, index);
            }
            info.start_ns = min_opt(info.start_ns, scanned.start_ns);
            info.end_ns = info.end_ns.max(scanned.end_ns);
            info.size_bytes += size;
            let open_warnings = scanned
                .warnings
                .into_iter()
                .map(|message| Warning { file: file_path.clone(), topic: None, time_s: None, message })
                .collect();
            files.push(McapFile { path: file_path, size, channels, chunks: scanned.chunks, open_warnings });
        }
        Ok(Self { info, files, schemas })
    }
}

/// The key of a topic's schema: its name without leading slashes, as [`same_topic`] compares.
fn schema_key(topic: &str) -> &str {
    topic.trim_start_matches('/')
}

fn min_opt(a: Option<u64>, b: Option<u64>) -> Option<u64> {
    match (a, b) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    }
}

/// Reads what a file holds: from its summary when it has a usable one, else by a linear pass.
fn scan(path: &Path, size: u64) -> Result<Scanned, RecordingError> {
    if let Some(summary) = read_summary(path, size)?
        && !summary.chunk_indexes.is_empty()
    {
        let channels = summary.channels;
        let (counts, start_ns, end_ns) = match &summary.stats {
            Some(stats) => (
                stats.channel_message_counts.iter().map(|(k, v)| (*k, *v)).collect(),
                (stats.message_count > 0).then_some(stats.message_start_time),
                (stats.message_count > 0).then_some(stats.message_end_time),
            ),
            None => (
                HashMap::new(),
                summary.chunk_indexes.iter().map(|c| c.message_start_time).min(),
                summary.chunk_indexes.iter().map(|c| c.message_end_time).max(),
            ),
        };
        let (chunks, warnings) = checked_chunks(summary.chunk_indexes, size);
        return Ok(Scanned {
            channels,
            schemas: summary.schemas,
            counts,
            start_ns,
            end_ns,
            chunks: Some(chunks),
            warnings,
        });
    }
    // No index: learn the topics by streaming the file once.
    let mut scanned = Scanned {
        channels: BTreeMap::new(),
        schemas: BTreeMap::new(),
        counts: HashMap::new(),
        start_ns: None,
        end_ns: None,
        chunks: None,
        warnings: Vec::new(),
    };
    let mut first_error = None;
    let mut schemas: HashMap<u16, TopicSchema> = HashMap::new();
    let mut channel_schema: HashMap<u16, u16> = HashMap::new();
    linear_pass(
        path,
        size,
        |record| match record {
            Record::Schema { header, data } => {
                schemas.insert(header.id, schema_of(header, &data));
            }
            Record::Channel(c) => {
                channel_schema.insert(c.id, c.schema_id);
                scanned.channels.insert(c.id, (c.topic, String::new(), c.message_encoding));
            }
            Record::Message { header, .. } => {
                *scanned.counts.entry(header.channel_id).or_default() += 1;
                scanned.start_ns = min_opt(scanned.start_ns, Some(header.log_time));
                scanned.end_ns = scanned.end_ns.max(Some(header.log_time));
            }
            _ => {}
        },
        &mut |_, err| {
            first_error.get_or_insert(err);
        },
    )?;
    for (id, entry) in &mut scanned.channels {
        if let Some(schema) = channel_schema.get(id).and_then(|s| schemas.get(s)) {
            entry.1 = schema.name.clone();
            scanned.schemas.insert(*id, schema.clone());
        }
    }
    if scanned.channels.is_empty()
        && let Some(err) = first_error
    {
        return Err(RecordingError::Corrupt { path: path.to_owned(), reason: err.to_string() });
    }
    Ok(scanned)
}

/// The chunk indexes of a file of `size` bytes that can be read, in file order: each chunk once
/// (an entry repeating an offset names a chunk already listed: one index naming a 10 MiB chunk
/// 20 000 times must not decompress it 20 000 times), each inside the file and no larger than
/// [`MAX_RECORD_BYTES`], none overlapping the one before it. What was dropped, and why, in one
/// line per reason.
fn checked_chunks(mut chunks: Vec<ChunkIndex>, size: u64) -> (Vec<ChunkIndex>, Vec<String>) {
    chunks.sort_by_key(|c| (c.chunk_start_offset, c.chunk_length));
    let (mut repeated, mut outside, mut overlapping) = (0usize, Vec::new(), Vec::new());
    let mut kept: Vec<ChunkIndex> = Vec::with_capacity(chunks.len());
    for c in chunks {
        let end = c.chunk_start_offset.checked_add(c.chunk_length);
        if end.is_none_or(|e| e > size)
            || c.chunk_length < 9
            || c.chunk_length > MAX_RECORD_BYTES as u64
            || c.uncompressed_size > MAX_RECORD_BYTES as u64
        {
            outside.push(c.chunk_start_offset);
            continue;
        }
        match kept.last() {
            Some(last) if last.chunk_start_offset == c.chunk_start_offset => repeated += 1,
            Some(last) if last.chunk_start_offset + last.chunk_length > c.chunk_start_offset => {
                overlapping.push(c.chunk_start_offset)
            }
            _ => kept.push(c),
        }
    }
    let mut warnings = Vec::new();
    if repeated > 0 {
        warnings.push(format!(
            "the chunk index lists {repeated} chunk(s) again at an offset already listed; each chunk is read once"
        ));
    }
    if let Some(first) = outside.first() {
        warnings.push(format!(
            "{} chunk index entr(ies) point outside the file or claim more than {} MiB (the first at offset \
             {first}); skipped",
            outside.len(),
            MAX_RECORD_BYTES >> 20
        ));
    }
    if let Some(first) = overlapping.first() {
        warnings.push(format!(
            "{} chunk index entr(ies) overlap the chunk before them (the first at offset {first}); skipped",
            overlapping.len()
        ));
    }
    (kept, warnings)
}

/// What a chunk costs the read budget, bytes: its decompressed records, and while it is being
/// decompressed its compressed bytes too (an uncompressed chunk's records are its bytes).
fn chunk_cost(c: &ChunkIndex) -> u64 {
    let compressed = if c.compression.is_empty() { 0 } else { c.chunk_length };
    c.uncompressed_size.max(c.chunk_length).saturating_add(compressed)
}

/// A message in a decompressed chunk, waiting to be delivered in log-time order. Its payload is
/// not copied out: it is `start..end` of its chunk's records (a chunk is at most
/// [`MAX_RECORD_BYTES`], so `u32` offsets).
#[derive(Clone, Copy)]
struct Pending {
    log_time_ns: u64,
    /// Index into `info.topics`.
    topic: u32,
    start: u32,
    end: u32,
}

/// A decompressed chunk's records (the buffer its [`Pending`] ranges index), and its messages on
/// the wanted channels in log-time order (sorted on the pool, stably, where the writer did not
/// write them in order: that is rare, so the delivering thread only merges).
type ReadChunk = (Vec<u8>, Vec<Pending>);

/// The channels a read wants, each with its topic: found by index, not hashed, for every message
/// record of every chunk.
struct Wanted {
    /// Channel id → index into `info.topics`, or [`Wanted::NOT`]; empty when no channel is
    /// wanted.
    topic_of: Vec<u32>,
}

impl Wanted {
    const NOT: u32 = u32::MAX;

    fn any(&self) -> bool {
        !self.topic_of.is_empty()
    }

    fn topic(&self, channel: u16) -> Option<u32> {
        self.topic_of.get(usize::from(channel)).copied().filter(|t| *t != Self::NOT)
    }
}

/// Reads, checks and decompresses one chunk, keeping the messages of `wanted` channels.
///
/// The chunk is decompressed and checked against its CRC here, before any record in it is
/// parsed, rather than through `mcap::read::ChunkReader`: that reader has no record length limit,
/// so a corrupt record length inside a chunk (zstd without a content checksum decodes flipped
/// bytes into garbage; the CRC is only checked at the chunk's end) made it reserve exabytes and
/// abort. Here decompression grows with what really comes out, stops at the size the chunk
/// claims, and every record length is checked against the bytes left in the chunk.
fn read_chunk(
    file: &File,
    size: u64,
    index: &ChunkIndex,
    wanted: &Wanted,
    buffers: &ChunkBuffers,
) -> Result<ReadChunk, McapDamage> {
    let end = index.chunk_start_offset.checked_add(index.chunk_length);
    if index.chunk_length > MAX_RECORD_BYTES as u64 || end.is_none_or(|e| e > size) || index.chunk_length < 9
    {
        return Err(McapDamage::IndexOutside { offset: index.chunk_start_offset, len: index.chunk_length });
    }
    let n = index.chunk_length as usize;
    let mut buf = buffers.take();
    // Filled to `n` by the read: bytes past `n` from an earlier chunk are never looked at, and
    // only a buffer shorter than this chunk is zeroed, once.
    if buf.len() < n {
        buf.resize(n, 0);
    }
    let result = read_at(file, index.chunk_start_offset, &mut buf[..n])
        .map_err(McapDamage::Read)
        .and_then(|()| chunk_records(index, &buf[..n], buffers));
    let (records, range) = match result {
        // An uncompressed chunk's records are a range of `buf`, kept as they are: no copy.
        Ok(ChunkRecords::Within(range)) => (buf, range),
        Ok(ChunkRecords::Decompressed(records)) => {
            buffers.give(buf);
            let n = records.len();
            (records, 0..n)
        }
        Err(damage) => {
            buffers.give(buf);
            return Err(damage);
        }
    };
    let mut out = Vec::new();
    let walked = walk_records(&records[range], |opcode, body| {
        // Message: channel id u16, sequence u32, log time u64, publish time u64, then the data.
        const MESSAGE: u8 = 0x05;
        if opcode != MESSAGE {
            return Ok(());
        }
        let Some((fixed, data)) = body.split_first_chunk::<22>() else {
            return Err(McapDamage::ShortMessage(body.len()));
        };
        let channel = u16::from_le_bytes([fixed[0], fixed[1]]);
        if let Some(topic) = wanted.topic(channel) {
            let log_time_ns = u64::from_le_bytes(fixed[6..14].try_into().expect("8 bytes"));
            // Within the chunk, which is at most MAX_RECORD_BYTES (checked above): fits a u32.
            let start = (data.as_ptr().addr() - records.as_ptr().addr()) as u32;
            out.push(Pending { log_time_ns, topic, start, end: start + data.len() as u32 });
        }
        Ok(())
    });
    // Linear on messages already in order (one run), as writers write them.
    out.sort_by_key(|m| m.log_time_ns);
    match walked {
        Ok(()) => Ok((records, out)),
        Err(damage) => {
            buffers.give(records);
            Err(damage)
        }
    }
}

/// Where a chunk's records are, once checked.
enum ChunkRecords {
    /// An uncompressed chunk's: this range of the chunk record's bytes.
    Within(std::ops::Range<usize>),
    /// A compressed chunk's, decompressed into a buffer of the read's [`ChunkBuffers`].
    Decompressed(Vec<u8>),
}

/// The records of the chunk whose record is `bytes` (as the index `index` lists it), checked.
fn chunk_records(
    index: &ChunkIndex,
    bytes: &[u8],
    buffers: &ChunkBuffers,
) -> Result<ChunkRecords, McapDamage> {
    let Ok(Record::Chunk { header, data }) = parse_checked(bytes[0], &bytes[9..]) else {
        return Err(McapDamage::NotAChunk(index.chunk_start_offset));
    };
    if header.uncompressed_size > MAX_RECORD_BYTES as u64 {
        return Err(McapDamage::ChunkTooLarge(header.uncompressed_size));
    }
    // The index's sizes are what the budget counted: the header must agree with them.
    if header.uncompressed_size != index.uncompressed_size || header.compression != index.compression {
        return Err(McapDamage::IndexDisagrees {
            header_size: header.uncompressed_size,
            header_compression: header.compression,
            index_size: index.uncompressed_size,
            index_compression: index.compression.clone(),
        });
    }
    let Some(codec) = codec_of(&header)? else {
        let records = decompress_chunk(&header, &data, false)?;
        let start = records.as_ptr().addr() - bytes.as_ptr().addr();
        return Ok(ChunkRecords::Within(start..start + records.len()));
    };
    let mut out = buffers.take();
    match decompress_chunk_into(&header, codec, &data, &mut out) {
        Ok(()) => Ok(ChunkRecords::Decompressed(out)),
        Err(damage) => {
            buffers.give(out);
            Err(damage)
        }
    }
}

/// Where a read's messages go: the sink, the count and warnings of the read, and the buffers
/// that chunks wholly delivered are given back to.
struct Deliver<'r> {
    info: &'r RecordingInfo,
    buffers: &'r ChunkBuffers,
    outcome: &'r mut ReadOutcome,
    sink: &'r mut dyn FnMut(RawMessage<'_>),
}

/// The chunks read and not yet wholly delivered, merged by log time.
///
/// Each chunk's messages come sorted, and chunks are added in the order of their first message,
/// so a merge of them gives what a stable sort of all of them would: by log time, then chunk,
/// then place in the chunk. A heap holds each chunk's next message; where chunks do not overlap
/// in time (as recorders write them) the same chunk stays on top and a message costs a
/// comparison or two.
#[derive(Default)]
struct Merge {
    /// Chunk number (in the order added) → its records, messages and cost to the read budget
    /// ([`chunk_cost`]), until delivered.
    held: Vec<Option<(ReadChunk, u64)>>,
    /// (log time, chunk number, place in the chunk) of each held chunk's next message.
    heads: std::collections::BinaryHeap<std::cmp::Reverse<(u64, usize, usize)>>,
}

impl Merge {
    /// Adds the chunk `index` lists, as it was read (a warning when it could not be), and
    /// returns its cost if it is done with at once (no wanted message, or damaged), else 0.
    fn add(
        &mut self,
        index: &ChunkIndex,
        read: Result<ReadChunk, McapDamage>,
        path: &Path,
        to: &mut Deliver<'_>,
    ) -> u64 {
        let cost = chunk_cost(index);
        match read {
            // A chunk with no wanted message (its index listed none) is done with at once.
            Ok((records, messages)) if messages.is_empty() => to.buffers.give(records),
            Ok(chunk) => {
                let c = self.held.len();
                self.heads.push(std::cmp::Reverse((chunk.1[0].log_time_ns, c, 0)));
                self.held.push(Some((chunk, cost)));
                return 0;
            }
            Err(reason) => to.outcome.warnings.push(Warning {
                file: path.to_owned(),
                topic: None,
                time_s: Some(index.message_start_time as f64 * 1e-9),
                message: format!("skipped a damaged chunk: {reason}"),
            }),
        }
        cost
    }

    /// Delivers, in order, the messages held before `final_before` (all of them for `None`),
    /// gives back the buffer of each chunk wholly delivered, and returns what those chunks cost.
    fn deliver(&mut self, final_before: Option<u64>, to: &mut Deliver<'_>) -> u64 {
        let mut freed = 0u64;
        while let Some(mut top) = self.heads.peek_mut() {
            let std::cmp::Reverse((t, c, k)) = *top;
            if final_before.is_some_and(|f| t >= f) {
                break;
            }
            let Some(((records, messages), cost)) = &self.held[c] else {
                std::collections::binary_heap::PeekMut::pop(top);
                continue;
            };
            let (m, cost) = (messages[k], *cost);
            let last = k + 1 == messages.len();
            match messages.get(k + 1) {
                Some(next) => *top = std::cmp::Reverse((next.log_time_ns, c, k + 1)),
                None => {
                    std::collections::binary_heap::PeekMut::pop(top);
                }
            }
            to.outcome.messages += 1;
            let data = &records[m.start as usize..m.end as usize];
            (to.sink)(RawMessage {
                topic: &to.info.topics[m.topic as usize],
                log_time_ns: m.log_time_ns,
                data,
            });
            if last {
                freed = freed.saturating_add(cost);
                if let Some(((records, _), _)) = self.held[c].take() {
                    to.buffers.give(records);
                }
            }
        }
        freed
    }
}

/// Buffers for chunks, handed back after a chunk's messages are delivered and taken again for the
/// next chunk of the read: a fresh buffer for every chunk cost a page fault per 4 KiB of
/// decompressed records (faults and zeroed pages were about a tenth of `analyze`'s cycles on one
/// core, issue 25). What waits here is bounded apart
/// from the read budget ([`HELD_CHUNK_BYTES`] counts the chunks in use): at most [`Self::HELD`]
/// bytes, none larger than [`Self::LARGEST`], so a file of a few huge chunks keeps none.
#[derive(Default)]
struct ChunkBuffers {
    free: std::sync::Mutex<(Vec<Vec<u8>>, usize)>,
}

impl ChunkBuffers {
    /// Most bytes of capacity waiting.
    const HELD: usize = 64 << 20;
    /// Largest buffer kept: ROS recorders write chunks of a few MiB.
    const LARGEST: usize = 16 << 20;

    fn take(&self) -> Vec<u8> {
        let mut free = self.free.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        let buf = free.0.pop().unwrap_or_default();
        free.1 -= buf.capacity();
        buf
    }

    fn give(&self, buf: Vec<u8>) {
        let mut free = self.free.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        if buf.capacity() <= Self::LARGEST && free.1 + buf.capacity() <= Self::HELD {
            free.1 += buf.capacity();
            free.0.push(buf);
        }
    }
}

impl McapFile {
    fn wanted(&self, info: &RecordingInfo, topics: &[&str]) -> Wanted {
        let mut wanted = Wanted { topic_of: Vec::new() };
        for (&id, &t) in &self.channels {
            if topics.iter().any(|want| same_topic(want, &info.topics[t].name)) {
                if wanted.topic_of.is_empty() {
                    // Every channel id: 256 KiB once per read, whatever the file claims.
                    wanted.topic_of = vec![Wanted::NOT; 1 << 16];
                }
                wanted.topic_of[usize::from(id)] = t as u32;
            }
        }
        wanted
    }

    fn read_indexed(
        &self,
        info: &RecordingInfo,
        chunks: &[ChunkIndex],
        wanted: &Wanted,
        outcome: &mut ReadOutcome,
        sink: &mut dyn FnMut(RawMessage<'_>),
    ) -> Result<(), RecordingError> {
        let file = super::files::open_regular(&self.path)?;
        // A chunk whose message index lists none of the wanted channels is never read. A writer
        // that wrote no message indexes leaves the map empty: such chunks must be read.
        let mut todo: Vec<&ChunkIndex> = chunks
            .iter()
            .filter(|c| {
                c.message_index_offsets.is_empty()
                    || c.message_index_offsets.keys().any(|id| wanted.topic(*id).is_some())
            })
            .collect();
        todo.sort_by_key(|c| (c.message_start_time, c.chunk_start_offset));
        // This thread reads chunks too (see `pipeline`): one helper fewer than the pool's
        // threads keeps every core busy with no two threads on one. Two chunks ahead per
        // thread, as many as the batches of the reader before, kept the cores busy there.
        let threads = rayon::current_num_threads().max(1);
        let helpers = (threads - 1).min(todo.len());
        let buffers = ChunkBuffers::default();
        let cost = |c: &&ChunkIndex| chunk_cost(c);
        let read = |c: &&ChunkIndex| read_chunk(&file, self.size, c, wanted, &buffers);
        let pipeline = Pipeline::new(&todo, &cost, HELD_CHUNK_BYTES, 2 * threads);
        let mut merge = Merge::default();
        let mut to = Deliver { info, buffers: &buffers, outcome, sink };
        rayon::in_place_scope(|s| {
            for _ in 0..helpers {
                s.spawn(|_| pipeline.help(&read));
            }
            let _stop = pipeline.stop_when_dropped();
            for (k, index) in todo.iter().enumerate() {
                // Chunks still held (overlapping later ones in time) leave no room for the next:
                // what is held goes now, in order among itself.
                let mut make_room = |p: &Pipeline<'_, _, _>| p.release(merge.deliver(None, &mut to));
                let Some(chunk) = pipeline.next_read(k, &read, &mut make_room) else { break };
                let done = merge.add(index, chunk, &self.path, &mut to);
                // No chunk after this one has a message before its first message's log time.
                let delivered = merge.deliver(todo.get(k + 1).map(|c| c.message_start_time), &mut to);
                pipeline.release(done.saturating_add(delivered));
            }
        });
        merge.deliver(None, &mut to);
        Ok(())
    }

    fn read_linear(
        &self,
        info: &RecordingInfo,
        wanted: &Wanted,
        outcome: &mut ReadOutcome,
        sink: &mut dyn FnMut(RawMessage<'_>),
    ) -> Result<(), RecordingError> {
        let mut delivered = 0u64;
        let mut last_time = None;
        let mut damage = None;
        linear_pass(
            &self.path,
            self.size,
            |record| {
                if let Record::Message { header, data } = record
                    && let Some(t) = wanted.topic(header.channel_id)
                {
                    delivered += 1;
                    last_time = Some(header.log_time);
                    sink(RawMessage {
                        topic: &info.topics[t as usize],
                        log_time_ns: header.log_time,
                        data: &data,
                    });
                }
            },
            &mut |offset, reason| damage = Some((offset, reason)),
        )?;
        outcome.messages += delivered;
        if let Some((offset, reason)) = damage {
            outcome.warnings.push(Warning {
                file: self.path.clone(),
                topic: None,
                time_s: last_time.map(|t| t as f64 * 1e-9),
                message: format!(
                    "damaged or truncated near byte {offset} of {}: {reason}; read stopped there",
                    self.size
                ),
            });
        }
        Ok(())
    }
}

impl Recording for McapRecording {
    fn info(&self) -> &RecordingInfo {
        &self.info
    }

    fn schema(&self, topic: &str) -> Option<&TopicSchema> {
        self.schemas.get(schema_key(topic))
    }

    fn read(
        &mut self,
        topics: &[&str],
        sink: &mut dyn FnMut(RawMessage<'_>),
    ) -> Result<ReadOutcome, RecordingError> {
        let mut outcome = ReadOutcome::default();
        for file in &self.files {
            outcome.warnings.extend(file.open_warnings.iter().cloned());
            let wanted = file.wanted(&self.info, topics);
            if !wanted.any() {
                continue;
            }
            match &file.chunks {
                Some(chunks) => file.read_indexed(&self.info, chunks, &wanted, &mut outcome, sink)?,
                None => file.read_linear(&self.info, &wanted, &mut outcome, sink)?,
            }
        }
        Ok(outcome)
    }
}
