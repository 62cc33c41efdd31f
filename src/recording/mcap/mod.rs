//! MCAP files and rosbag2 directories of MCAP files.
//!
//! An indexed file (one with a summary and chunk indexes, as `ros2 bag record` writes) is read
//! through its chunk index: chunks holding none of the wanted channels are skipped without being
//! read, the rest are decompressed in parallel batches and their messages delivered in log-time
//! order. A file without a usable summary (unindexed, or truncated before its footer) is read
//! front to back with the streaming reader, and its topics are learnt by a first pass at open.

use std::collections::{BTreeMap, HashMap, HashSet};
use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

use mcap::records::{ChunkIndex, Record};
use rayon::prelude::*;

use super::{
    Format, MAX_RECORD_BYTES, RawMessage, ReadOutcome, Recording, RecordingError, RecordingInfo, Topic,
    Warning, same_topic,
};

/// How many chunks are decompressed at once, per core. Two such batches are in memory at a time
/// (one being delivered while the next is decompressed), so memory stays a few chunks per core.
const CHUNKS_PER_CORE: usize = 2;

/// A single MCAP file, or a rosbag2 directory of them, ready to stream.
pub struct McapRecording {
    info: RecordingInfo,
    files: Vec<McapFile>,
}

struct McapFile {
    path: PathBuf,
    size: u64,
    /// Channel id → index into `info.topics`.
    channels: HashMap<u16, usize>,
    /// Chunk indexes, when the file has a summary that lists them.
    chunks: Option<Vec<ChunkIndex>>,
}

struct Scanned {
    channels: BTreeMap<u16, (String, String, String)>,
    counts: HashMap<u16, u64>,
    start_ns: Option<u64>,
    end_ns: Option<u64>,
    chunks: Option<Vec<ChunkIndex>>,
}

impl McapRecording {
    /// Opens a single `.mcap` file.
    pub fn open_file(path: &Path) -> Result<Self, RecordingError> {
        Self::open_files(path, Format::Mcap, vec![path.to_owned()])
    }

    /// Opens a rosbag2 directory: the files its `metadata.yaml` lists, in order (all `.mcap`
    /// files of the directory, sorted, when it lists none).
    pub fn open_rosbag2(dir: &Path) -> Result<Self, RecordingError> {
        let metadata_path = dir.join("metadata.yaml");
        let mut files = Vec::new();
        if metadata_path.is_file() {
            let text =
                std::fs::read_to_string(&metadata_path).map_err(|e| RecordingError::io(&metadata_path, e))?;
            let yaml: serde_yaml::Value = serde_yaml::from_str(&text).map_err(|e| {
                RecordingError::Corrupt { path: metadata_path.clone(), reason: e.to_string() }
            })?;
            let info = &yaml["rosbag2_bagfile_information"];
            if let Some(storage) = info["storage_identifier"].as_str()
                && storage != "mcap"
            {
                return Err(RecordingError::NotARecording {
                    path: dir.to_owned(),
                    reason: format!(
                        "rosbag2 storage `{storage}` is not read; convert it with `ros2 bag convert` to mcap"
                    ),
                });
            }
            if let Some(mode) = info["compression_mode"].as_str()
                && !mode.is_empty()
            {
                return Err(RecordingError::NotARecording {
                    path: dir.to_owned(),
                    reason: format!(
                        "rosbag2 file compression `{mode}` is not read; re-record with MCAP chunk compression"
                    ),
                });
            }
            if let Some(list) = info["relative_file_paths"].as_sequence() {
                files.extend(list.iter().filter_map(|v| v.as_str()).map(|p| dir.join(p)));
            }
        }
        if files.is_empty() {
            let entries = std::fs::read_dir(dir).map_err(|e| RecordingError::io(dir, e))?;
            files = entries
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|e| e == "mcap"))
                .collect();
            files.sort();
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
        let mut info = RecordingInfo {
            path: path.to_owned(),
            format,
            topics: Vec::new(),
            start_ns: None,
            end_ns: None,
            size_bytes: 0,
        };
        let mut files = Vec::new();
        for file_path in paths {
            let size = std::fs::metadata(&file_path).map_err(|e| RecordingError::io(&file_path, e))?.len();
            let scanned = scan(&file_path, size)?;
            let mut channels = HashMap::new();
            for (id, (topic, type_name, encoding)) in scanned.channels {
                let count = scanned.counts.get(&id).copied();
                let index = match info.topics.iter().position(|t| t.name == topic) {
                    Some(i) => {
                        let t = &mut info.topics[i];
                        t.message_count = match (t.message_count, count) {
                            (Some(a), Some(b)) => Some(a + b),
                            _ => None,
                        };
                        i
                    }
                    None => {
                        info.topics.push(Topic { name: topic, type_name, encoding, message_count: count });
                        info.topics.len() - 1
                    }
                };
                channels.insert(id, index);
            }
            info.start_ns = min_opt(info.start_ns, scanned.start_ns);
            info.end_ns = info.end_ns.max(scanned.end_ns);
            info.size_bytes += size;
            files.push(McapFile { path: file_path, size, channels, chunks: scanned.chunks });
        }
        Ok(Self { info, files })
    }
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
        return Ok(Scanned { channels, counts, start_ns, end_ns, chunks: Some(summary.chunk_indexes) });
    }
    // No index: learn the topics by streaming the file once.
    let mut scanned = Scanned {
        channels: BTreeMap::new(),
        counts: HashMap::new(),
        start_ns: None,
        end_ns: None,
        chunks: None,
    };
    let mut first_error = None;
    let mut schemas: HashMap<u16, String> = HashMap::new();
    let mut channel_schema: HashMap<u16, u16> = HashMap::new();
    linear_pass(
        path,
        size,
        |record| match record {
            Record::Schema { header, .. } => {
                schemas.insert(header.id, header.name);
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
        if let Some(name) = channel_schema.get(id).and_then(|s| schemas.get(s)) {
            entry.1 = name.clone();
        }
    }
    if scanned.channels.is_empty()
        && let Some(err) = first_error
    {
        return Err(RecordingError::Corrupt { path: path.to_owned(), reason: err });
    }
    Ok(scanned)
}

/// What a file's summary section says: channels (id → topic, type, encoding), statistics and
/// chunk indexes.
struct Summary {
    channels: BTreeMap<u16, (String, String, String)>,
    stats: Option<mcap::records::Statistics>,
    chunk_indexes: Vec<ChunkIndex>,
}

/// The file's summary, or `None` when it has none that can be read (truncated, unindexed).
///
/// Read here rather than by `mcap`'s `SummaryReader`, which hands every summary record to
/// `mcap::parse_record` unchecked (see [`parse_checked`]): the footer names the summary's start,
/// the section up to the footer is read (bounded by the file and [`MAX_RECORD_BYTES`]), and only
/// the records used here are parsed, each after its lengths are checked.
fn read_summary(path: &Path, size: u64) -> Result<Option<Summary>, RecordingError> {
    // Footer record (opcode, length, summary start, summary offset start, CRC), then the magic.
    const FOOTER_AND_MAGIC: u64 = 1 + 8 + 20 + 8;
    const MAGIC: &[u8] = b"\x89MCAP0\r\n";
    let Some(footer_pos) = size.checked_sub(FOOTER_AND_MAGIC).filter(|&p| p >= MAGIC.len() as u64) else {
        return Ok(None);
    };
    let file = File::open(path).map_err(|e| RecordingError::io(path, e))?;
    let mut footer = [0u8; FOOTER_AND_MAGIC as usize];
    read_at(&file, footer_pos, &mut footer).map_err(|e| RecordingError::io(path, e))?;
    const FOOTER: u8 = 0x02;
    if footer[0] != FOOTER || &footer[29..] != MAGIC {
        return Ok(None);
    }
    let summary_start = u64::from_le_bytes(footer[9..17].try_into().expect("8 bytes"));
    if summary_start < MAGIC.len() as u64 || summary_start > footer_pos {
        return Ok(None);
    }
    let len = footer_pos - summary_start;
    if len > MAX_RECORD_BYTES as u64 {
        return Ok(None);
    }
    let mut section = vec![0u8; len as usize];
    read_at(&file, summary_start, &mut section).map_err(|e| RecordingError::io(path, e))?;
    let mut summary = Summary { channels: BTreeMap::new(), stats: None, chunk_indexes: Vec::new() };
    let mut schemas: HashMap<u16, String> = HashMap::new();
    let mut channel_schema: Vec<(u16, u16)> = Vec::new();
    let mut rest = &section[..];
    while !rest.is_empty() {
        let Some((head, tail)) = rest.split_first_chunk::<9>() else { return Ok(None) };
        let body_len = u64::from_le_bytes(head[1..].try_into().expect("8 bytes"));
        if body_len > tail.len() as u64 {
            return Ok(None);
        }
        let (body, tail) = tail.split_at(body_len as usize);
        rest = tail;
        const SCHEMA: u8 = 0x03;
        const CHANNEL: u8 = 0x04;
        const CHUNK_INDEX: u8 = 0x08;
        const STATISTICS: u8 = 0x0b;
        if !matches!(head[0], SCHEMA | CHANNEL | CHUNK_INDEX | STATISTICS) {
            continue;
        }
        match parse_checked(head[0], body) {
            Ok(Record::Schema { header, .. }) => {
                schemas.insert(header.id, header.name);
            }
            Ok(Record::Channel(c)) => {
                channel_schema.push((c.id, c.schema_id));
                summary.channels.insert(c.id, (c.topic, String::new(), c.message_encoding));
            }
            Ok(Record::ChunkIndex(index)) => summary.chunk_indexes.push(index),
            Ok(Record::Statistics(stats)) => summary.stats = Some(stats),
            Ok(_) => {}
            Err(_) => return Ok(None),
        }
    }
    for (id, schema) in channel_schema {
        if let (Some(name), Some(entry)) = (schemas.get(&schema), summary.channels.get_mut(&id)) {
            entry.1 = name.clone();
        }
    }
    Ok(Some(summary))
}

/// `mcap::parse_record`, once every length inside the record is known to fit in it.
///
/// `mcap` parses records with `binrw`, which reserves a string's claimed length before it reads
/// the string: a corrupt u32 length in a schema name, a topic, a metadata entry or a chunk's
/// compression asked for up to 4 GiB (found by `cargo fuzz`, fuzz/README.md). The walk here
/// follows the record's layout in the MCAP specification and checks each length against the
/// bytes left; records without strings need no walk.
fn parse_checked(opcode: u8, body: &[u8]) -> Result<Record<'_>, String> {
    struct Walk<'a>(&'a [u8]);
    impl Walk<'_> {
        fn skip(&mut self, n: usize) -> Result<(), String> {
            if n > self.0.len() {
                return Err(format!("{n} byte(s) needed, {} left in the record", self.0.len()));
            }
            self.0 = &self.0[n..];
            Ok(())
        }
        fn u32(&mut self) -> Result<u32, String> {
            let Some((n, rest)) = self.0.split_first_chunk::<4>() else {
                return Err("a length cut short by the record's end".into());
            };
            self.0 = rest;
            Ok(u32::from_le_bytes(*n))
        }
        fn string(&mut self) -> Result<(), String> {
            let n = self.u32()?;
            self.skip(n as usize)
                .map_err(|_| format!("a string of {n} bytes, {} left in the record", self.0.len()))
        }
        /// A map<string, string>: its length in bytes, then entries while that many remain
        /// (an entry may run past it, as `mcap` reads it).
        fn string_map(&mut self) -> Result<(), String> {
            let byte_len = self.u32()? as usize;
            let start = self.0.len();
            while start - self.0.len() < byte_len {
                self.string()?;
                self.string()?;
            }
            Ok(())
        }
        /// A map of fixed-size entries: skipped whole.
        fn fixed_map(&mut self) -> Result<(), String> {
            let byte_len = self.u32()? as usize;
            self.skip(byte_len)
        }
    }
    let mut w = Walk(body);
    match opcode {
        // Header: profile, library.
        0x01 => w.string().and_then(|_| w.string()),
        // Schema: id, name, encoding (its data's u32 length `mcap` checks itself).
        0x03 => w.skip(2).and_then(|_| w.string()).and_then(|_| w.string()),
        // Channel: id, schema id, topic, message encoding, metadata.
        0x04 => w.skip(4).and_then(|_| w.string()).and_then(|_| w.string()).and_then(|_| w.string_map()),
        // Chunk: times, uncompressed size and CRC, compression (its data length is checked).
        0x06 => w.skip(28).and_then(|_| w.string()),
        // Chunk index: times, offset, length, message index offsets, index length, compression.
        0x08 => w.skip(32).and_then(|_| w.fixed_map()).and_then(|_| w.skip(8)).and_then(|_| w.string()),
        // Attachment: times, name, media type, then data (u64 length) and a CRC, sliced by `mcap`
        // without a check that the CRC's 4 bytes are there.
        0x09 => w.skip(16).and_then(|_| w.string()).and_then(|_| w.string()).and_then(|_| {
            w.skip(8)?;
            if w.0.len() < 4 { Err("an attachment without its CRC".into()) } else { Ok(()) }
        }),
        // Attachment index: offsets, times, size, name, media type.
        0x0a => w.skip(40).and_then(|_| w.string()).and_then(|_| w.string()),
        // Metadata: name, map.
        0x0c => w.string().and_then(|_| w.string_map()),
        // Metadata index: offset, length, name.
        0x0d => w.skip(16).and_then(|_| w.string()),
        _ => Ok(()),
    }?;
    mcap::parse_record(opcode, body).map_err(|e| e.to_string())
}

/// Streams the schema, channel and message records of a file, chunks flattened, to `on_record`.
/// Damage stops the pass and is reported to `on_error` with the offset of the record it is in;
/// only an I/O error on open is fatal. A chunk cut short by the end of the file gives the records
/// that are whole before the cut.
///
/// Written here rather than on `mcap`'s `LinearReader`, which `cargo fuzz` showed to overflow a
/// subtraction (a panic in debug builds, a wrapped count in release) when a record inside an
/// uncompressed chunk claims more bytes than the chunk has, and which sizes its buffer by a record's
/// claimed length before reading it. Here every length is checked against the file's size, and
/// chunks are decompressed by [`decompress_chunk`] and walked by [`walk_records`], as in the
/// indexed read.
fn linear_pass(
    path: &Path,
    size: u64,
    mut on_record: impl FnMut(Record<'_>),
    on_error: &mut dyn FnMut(u64, String),
) -> Result<(), RecordingError> {
    const MAGIC: &[u8] = b"\x89MCAP0\r\n";
    const FOOTER: u8 = 0x02;
    const CHUNK: u8 = 0x06;
    macro_rules! stop {
        ($at:expr, $($why:tt)*) => {{
            on_error($at, format!($($why)*));
            return Ok(());
        }};
    }
    let file = File::open(path).map_err(|e| RecordingError::io(path, e))?;
    let mut magic = [0u8; 8];
    if size < 8 || read_at(&file, 0, &mut magic).is_err() || magic != MAGIC {
        stop!(0, "no MCAP magic");
    }
    let mut pos = 8u64;
    loop {
        let mut head = [0u8; 9];
        if size - pos < 9 {
            stop!(pos, "the file ends without its footer");
        }
        if let Err(e) = read_at(&file, pos, &mut head) {
            stop!(pos, "{e}");
        }
        let (opcode, len) = (head[0], u64::from_le_bytes(head[1..].try_into().expect("8 bytes")));
        if opcode == FOOTER {
            return Ok(());
        }
        let body_pos = pos + 9;
        let available = size - body_pos;
        let cut = len > available;
        // Only schemas, channels and messages (and the chunks that hold them) are used.
        if matches!(opcode, 0x03..=0x05 | CHUNK) {
            let n = len.min(available);
            if n > MAX_RECORD_BYTES as u64 {
                stop!(pos, "a record of {len} bytes");
            }
            let mut body = vec![0u8; n as usize];
            if let Err(e) = read_at(&file, body_pos, &mut body) {
                stop!(pos, "{e}");
            }
            if opcode == CHUNK {
                let (header, data) = match chunk_header(&body) {
                    Ok(h) => h,
                    Err(e) => stop!(pos, "{e}"),
                };
                let cut = cut || (data.len() as u64) < header.compressed_size;
                let records = match decompress_chunk(&header, data, cut) {
                    Ok(r) => r,
                    Err(e) => stop!(pos, "chunk: {e}"),
                };
                let walked = walk_records(&records, |op, body| {
                    if matches!(op, 0x03..=0x05) {
                        on_record(parse_checked(op, body)?);
                    }
                    Ok(())
                });
                if cut {
                    stop!(pos, "a chunk cut short by the end of the file");
                }
                if let Err(e) = walked {
                    stop!(pos, "chunk: {e}");
                }
            } else if cut {
                stop!(pos, "a record of {len} bytes cut short by the end of the file");
            } else {
                match parse_checked(opcode, &body) {
                    Ok(record) => on_record(record),
                    Err(e) => stop!(pos, "{e}"),
                }
            }
        } else if cut {
            stop!(pos, "a record of {len} bytes cut short by the end of the file");
        }
        pos = body_pos + len;
    }
}

/// A chunk record's header and its compressed data (as much of it as `body` holds), read here
/// so that a chunk cut short still gives what it has.
fn chunk_header(body: &[u8]) -> Result<(mcap::records::ChunkHeader, &[u8]), String> {
    let u64_at = |b: &[u8], at: usize| u64::from_le_bytes(b[at..at + 8].try_into().expect("8 bytes"));
    // Start and end time, uncompressed size (u64 each), CRC (u32), compression (string).
    let Some((fixed, rest)) = body.split_first_chunk::<32>() else {
        return Err("a chunk header cut short".into());
    };
    let n = u32::from_le_bytes(fixed[28..32].try_into().expect("4 bytes")) as usize;
    if n > rest.len() {
        return Err(format!("a compression name of {n} bytes, {} left in the chunk", rest.len()));
    }
    let (name, rest) = rest.split_at(n);
    let Some((compressed_size, data)) = rest.split_first_chunk::<8>() else {
        return Err("a chunk header cut short".into());
    };
    let header = mcap::records::ChunkHeader {
        message_start_time: u64_at(fixed, 0),
        message_end_time: u64_at(fixed, 8),
        uncompressed_size: u64_at(fixed, 16),
        uncompressed_crc: u32::from_le_bytes(fixed[24..28].try_into().expect("4 bytes")),
        compression: String::from_utf8_lossy(name).into_owned(),
        compressed_size: u64::from_le_bytes(*compressed_size),
    };
    if header.uncompressed_size > MAX_RECORD_BYTES as u64 {
        return Err(format!("chunk claims {} uncompressed bytes", header.uncompressed_size));
    }
    let data = &data[..data.len().min(usize::try_from(header.compressed_size).unwrap_or(usize::MAX))];
    Ok((header, data))
}

/// Calls `each` with the opcode and body of every record in a chunk's decompressed records,
/// every length checked against the bytes left; stops at the first error.
fn walk_records<'a>(
    records: &'a [u8],
    mut each: impl FnMut(u8, &'a [u8]) -> Result<(), String>,
) -> Result<(), String> {
    let mut rest = records;
    while !rest.is_empty() {
        let Some((head, tail)) = rest.split_first_chunk::<9>() else {
            return Err(format!("a record header cut short, {} byte(s) before the chunk's end", rest.len()));
        };
        let len = u64::from_le_bytes(head[1..].try_into().expect("8 bytes"));
        if len > tail.len() as u64 {
            return Err(format!("a record of {len} bytes with {} left in the chunk", tail.len()));
        }
        let (body, tail) = tail.split_at(len as usize);
        rest = tail;
        each(head[0], body)?;
    }
    Ok(())
}

/// A message in a decompressed chunk, waiting to be delivered in log-time order. Its payload is
/// not copied out: it is `data` of the records of chunk `chunk` in its batch.
struct Pending {
    log_time_ns: u64,
    channel: u16,
    chunk: usize,
    data: std::ops::Range<usize>,
}

/// A decompressed chunk's records, and its messages on the wanted channels.
type ReadChunk = (Vec<u8>, Vec<Pending>);

fn read_at(file: &File, offset: u64, buf: &mut [u8]) -> std::io::Result<()> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileExt;
        file.read_exact_at(buf, offset)
    }
    #[cfg(windows)]
    {
        use std::os::windows::fs::FileExt;
        let mut done = 0;
        while done < buf.len() {
            let n = file.seek_read(&mut buf[done..], offset + done as u64)?;
            if n == 0 {
                return Err(std::io::ErrorKind::UnexpectedEof.into());
            }
            done += n;
        }
        Ok(())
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
    wanted: &HashSet<u16>,
) -> Result<ReadChunk, String> {
    let end = index.chunk_start_offset.checked_add(index.chunk_length);
    if index.chunk_length > MAX_RECORD_BYTES as u64 || end.is_none_or(|e| e > size) || index.chunk_length < 9
    {
        return Err(format!(
            "chunk index points outside the file (offset {}, length {})",
            index.chunk_start_offset, index.chunk_length
        ));
    }
    let mut buf = vec![0u8; index.chunk_length as usize];
    read_at(file, index.chunk_start_offset, &mut buf).map_err(|e| e.to_string())?;
    let (opcode, rest) = (buf[0], &buf[9..]);
    let Ok(Record::Chunk { header, data }) = parse_checked(opcode, rest) else {
        return Err(format!("no chunk record at offset {}", index.chunk_start_offset));
    };
    if header.uncompressed_size > MAX_RECORD_BYTES as u64 {
        return Err(format!("chunk claims {} uncompressed bytes", header.uncompressed_size));
    }
    let records = decompress_chunk(&header, &data, false)?.into_owned();
    let mut out = Vec::new();
    walk_records(&records, |opcode, body| {
        // Message: channel id u16, sequence u32, log time u64, publish time u64, then the data.
        const MESSAGE: u8 = 0x05;
        if opcode != MESSAGE {
            return Ok(());
        }
        let Some((fixed, data)) = body.split_first_chunk::<22>() else {
            return Err(format!("a message record of {} bytes, shorter than its header", body.len()));
        };
        let channel = u16::from_le_bytes([fixed[0], fixed[1]]);
        if wanted.contains(&channel) {
            let log_time_ns = u64::from_le_bytes(fixed[6..14].try_into().expect("8 bytes"));
            let start = data.as_ptr().addr() - records.as_ptr().addr();
            out.push(Pending { log_time_ns, channel, chunk: 0, data: start..start + data.len() });
        }
        Ok(())
    })?;
    Ok((records, out))
}

/// A chunk's records: decompressed up to the size it claims (never more), and checked against
/// its CRC where it has one. A chunk `cut` short by the end of the file gives what decompresses
/// before the cut, unchecked (the caller keeps only whole records, and says it was cut).
fn decompress_chunk<'a>(
    header: &mcap::records::ChunkHeader,
    data: &'a [u8],
    cut: bool,
) -> Result<std::borrow::Cow<'a, [u8]>, String> {
    let size = header.uncompressed_size;
    let bounded = |reader: &mut dyn Read| -> Result<Vec<u8>, String> {
        // Room for what the chunk claims, but no more than a few times the compressed bytes at
        // hand: a corrupt size never sizes the buffer, which grows past that only as data comes.
        let mut out = Vec::with_capacity(size.min(data.len() as u64 * 8 + 4096) as usize);
        // `read_to_end` keeps what it read before an error: that is the cut chunk's prefix.
        let result = reader.take(size.saturating_add(1)).read_to_end(&mut out);
        match result {
            Err(e) if !cut => Err(e.to_string()),
            _ => Ok(out),
        }
    };
    let records: std::borrow::Cow<'a, [u8]> = match header.compression.as_str() {
        "" => data.into(),
        "zstd" => {
            let mut decoder = zstd::stream::read::Decoder::new(data).map_err(|e| e.to_string())?;
            bounded(&mut decoder).map_err(|e| format!("zstd: {e}"))?.into()
        }
        "lz4" => {
            let mut decoder = lz4::Decoder::new(data).map_err(|e| e.to_string())?;
            bounded(&mut decoder).map_err(|e| format!("lz4: {e}"))?.into()
        }
        other => return Err(format!("unsupported chunk compression `{other}`")),
    };
    if cut {
        return Ok(records);
    }
    if records.len() as u64 != size {
        return Err(format!("chunk decompresses to {} bytes, not the {size} it claims", records.len()));
    }
    let computed = crc32fast::hash(&records);
    if header.uncompressed_crc != 0 && computed != header.uncompressed_crc {
        return Err(format!(
            "its CRC does not match (stored {:#010x}, computed {computed:#010x})",
            header.uncompressed_crc
        ));
    }
    Ok(records)
}

impl McapFile {
    fn wanted(&self, info: &RecordingInfo, topics: &[&str]) -> HashSet<u16> {
        self.channels
            .iter()
            .filter(|(_, t)| topics.iter().any(|want| same_topic(want, &info.topics[**t].name)))
            .map(|(id, _)| *id)
            .collect()
    }

    fn read_indexed(
        &self,
        info: &RecordingInfo,
        chunks: &[ChunkIndex],
        wanted: &HashSet<u16>,
        outcome: &mut ReadOutcome,
        sink: &mut dyn FnMut(RawMessage<'_>),
    ) -> Result<(), RecordingError> {
        let file = File::open(&self.path).map_err(|e| RecordingError::io(&self.path, e))?;
        // A chunk whose message index lists none of the wanted channels is never read. A writer
        // that wrote no message indexes leaves the map empty: such chunks must be read.
        let mut todo: Vec<&ChunkIndex> = chunks
            .iter()
            .filter(|c| {
                c.message_index_offsets.is_empty()
                    || c.message_index_offsets.keys().any(|id| wanted.contains(id))
            })
            .collect();
        todo.sort_by_key(|c| (c.message_start_time, c.chunk_start_offset));
        let batch = CHUNKS_PER_CORE * rayon::current_num_threads().max(1);
        let groups: Vec<&[&ChunkIndex]> = todo.chunks(batch).collect();
        let read_group = |group: &[&ChunkIndex]| -> Vec<(u64, Result<ReadChunk, String>)> {
            group
                .par_iter()
                .map(|c| (c.message_start_time, read_chunk(&file, self.size, c, wanted)))
                .collect()
        };
        // Each batch is decompressed on the pool while the one before it is delivered here.
        let mut ready = groups.first().map(|g| read_group(g));
        for i in 0..groups.len() {
            let results = ready.take().unwrap_or_default();
            let mut next = None;
            rayon::in_place_scope(|s| {
                if let Some(group) = groups.get(i + 1) {
                    let (next, read_group) = (&mut next, &read_group);
                    s.spawn(move |_| *next = Some(read_group(group)));
                }
                self.deliver(info, results, outcome, sink);
            });
            ready = next;
        }
        Ok(())
    }

    /// Delivers a batch's messages in log-time order, and a warning for each chunk it skipped.
    fn deliver(
        &self,
        info: &RecordingInfo,
        results: Vec<(u64, Result<ReadChunk, String>)>,
        outcome: &mut ReadOutcome,
        sink: &mut dyn FnMut(RawMessage<'_>),
    ) {
        let mut chunks = Vec::with_capacity(results.len());
        let mut pending = Vec::new();
        for (start_ns, result) in results {
            match result {
                Ok((records, messages)) => {
                    let chunk = chunks.len();
                    pending.extend(messages.into_iter().map(|m| Pending { chunk, ..m }));
                    chunks.push(records);
                }
                Err(reason) => outcome.warnings.push(Warning {
                    file: self.path.clone(),
                    topic: None,
                    time_s: Some(start_ns as f64 * 1e-9),
                    message: format!("skipped a damaged chunk: {reason}"),
                }),
            }
        }
        pending.sort_by_key(|m| m.log_time_ns);
        for m in pending {
            if let Some(&t) = self.channels.get(&m.channel) {
                outcome.messages += 1;
                let data = &chunks[m.chunk][m.data];
                sink(RawMessage { topic: &info.topics[t], log_time_ns: m.log_time_ns, data });
            }
        }
    }

    fn read_linear(
        &self,
        info: &RecordingInfo,
        wanted: &HashSet<u16>,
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
                    && wanted.contains(&header.channel_id)
                    && let Some(&t) = self.channels.get(&header.channel_id)
                {
                    delivered += 1;
                    last_time = Some(header.log_time);
                    sink(RawMessage { topic: &info.topics[t], log_time_ns: header.log_time, data: &data });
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

    fn read(
        &mut self,
        topics: &[&str],
        sink: &mut dyn FnMut(RawMessage<'_>),
    ) -> Result<ReadOutcome, RecordingError> {
        let mut outcome = ReadOutcome::default();
        for file in &self.files {
            let wanted = file.wanted(&self.info, topics);
            if wanted.is_empty() {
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
