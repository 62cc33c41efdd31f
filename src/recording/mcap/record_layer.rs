//! The MCAP record layer, read here with every length checked, rather than through the `mcap`
//! crate's readers: the summary section, the records of a file read front to back, and a chunk's
//! header, records and decompression.
//!
//! Only the record structs and `mcap::parse_record` are taken from the crate, and a record is
//! handed to `parse_record` only once every length inside it is known to fit ([`parse_checked`]).
//! `cargo fuzz` (fuzz/README.md) found three ways a corrupt file took the crate's readers down:
//! - `parse_record` (on `binrw`) reserves a string's claimed u32 length before reading it: one
//!   corrupt length in a schema name, a topic or a chunk's compression asked for up to 4 GiB
//!   (1.9 GB was seen). No upstream issue was found for `parse_record` itself; what should be filed
//!   at foxglove/mcap: "`parse_record` reserves a string's or map's claimed length before checking
//!   it against the record body". Upstream limited the same reservation in its readers only:
//!   foxglove/mcap#1404 and #1407 (a record length limit option for the linear and summary
//!   readers) and #1823 (an oversized chunk compression string in `LinearReader`).
//! - `LinearReader` overflowed a subtraction (a panic in debug builds, a wrapped count in release)
//!   on a chunk whose sizes disagree with its records: reported upstream as foxglove/mcap#1479
//!   (fixed by #1480 for an unclosed chunk's `u64::MAX` size) and, for an uncompressed chunk whose
//!   two sizes disagree, #1814. It also sizes its buffer by a record's claimed length.
//! - `ChunkReader` has no record length limit, so a corrupt length inside a chunk (zstd without a
//!   content checksum decodes flipped bytes into garbage; the CRC is only checked at the chunk's
//!   end) made it reserve exabytes and abort.
//!
//! When the crate's readers check every length against the file (or the chunk) they are in, this
//! file can go and [`super`] read through them again.

use std::borrow::Cow;
use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use mcap::records::{ChunkIndex, Record};

use super::super::bounded::{self, Codec, read_at};
use super::super::{MAX_RECORD_BYTES, RecordingError, TopicSchema};

/// What is wrong with a part of an MCAP file. It becomes a [`Warning`](super::super::Warning)
/// when the read goes on past it, or a [`RecordingError::Corrupt`] when nothing can be read.
/// Each variant prints its own cause (the wrapped ones included) and has no `source`, so the
/// cause is printed once whether the error is shown alone or as a chain.
#[derive(Debug, thiserror::Error)]
pub(super) enum McapDamage {
    /// A field needs more bytes than the record has left.
    #[error("{needed} byte(s) needed, {left} left in the record")]
    Short {
        /// Bytes the field needs.
        needed: usize,
        /// Bytes left.
        left: usize,
    },
    /// A length prefix cut short.
    #[error("a length cut short by the record's end")]
    LengthCut,
    /// A string longer than the record.
    #[error("a string of {len} bytes, {left} left in the record")]
    StringPastEnd {
        /// The claimed length.
        len: u32,
        /// Bytes left.
        left: usize,
    },
    /// An attachment record without its CRC.
    #[error("an attachment without its CRC")]
    AttachmentCrc,
    /// `mcap::parse_record` refused the record.
    #[error("{0}")]
    Parse(mcap::McapError),
    /// A chunk header cut short.
    #[error("a chunk header cut short")]
    ChunkHeaderCut,
    /// A chunk's compression name longer than the chunk.
    #[error("a compression name of {len} bytes, {left} left in the chunk")]
    CompressionName {
        /// The claimed length.
        len: usize,
        /// Bytes left.
        left: usize,
    },
    /// A chunk that claims more than [`MAX_RECORD_BYTES`] uncompressed.
    #[error("chunk claims {0} uncompressed bytes")]
    ChunkTooLarge(u64),
    /// A record header cut short inside a chunk.
    #[error("a record header cut short, {0} byte(s) before the chunk's end")]
    RecordHeaderCut(usize),
    /// A record longer than what is left of its chunk.
    #[error("a record of {len} bytes with {left} left in the chunk")]
    RecordPastChunk {
        /// The claimed length.
        len: u64,
        /// Bytes left.
        left: usize,
    },
    /// A chunk index that points outside the file.
    #[error("chunk index points outside the file (offset {offset}, length {len})")]
    IndexOutside {
        /// The chunk's claimed offset.
        offset: u64,
        /// Its claimed length.
        len: u64,
    },
    /// Reading the file failed.
    #[error("{0}")]
    Read(std::io::Error),
    /// A chunk index that points at another record.
    #[error("no chunk record at offset {0}")]
    NotAChunk(u64),
    /// A message record shorter than its fixed header.
    #[error("a message record of {0} bytes, shorter than its header")]
    ShortMessage(usize),
    /// The decompressor failed.
    #[error("{codec}: {cause}")]
    Decompress {
        /// The compression.
        codec: &'static str,
        /// The decompressor's error.
        cause: std::io::Error,
    },
    /// A compression this reader does not know.
    #[error("unsupported chunk compression `{0}`")]
    UnknownCompression(String),
    /// A chunk that decompresses to another size than it claims.
    #[error("chunk decompresses to {got} bytes, not the {size} it claims")]
    SizeMismatch {
        /// Bytes it decompressed to.
        got: usize,
        /// Bytes it claims.
        size: u64,
    },
    /// A chunk whose header says another size or compression than its chunk index.
    #[error(
        "its header says {header_size} bytes `{header_compression}`, its chunk index {index_size} bytes \
         `{index_compression}`"
    )]
    IndexDisagrees {
        /// The uncompressed size the chunk's header claims.
        header_size: u64,
        /// The compression the chunk's header names.
        header_compression: String,
        /// The uncompressed size the chunk index claims.
        index_size: u64,
        /// The compression the chunk index names.
        index_compression: String,
    },
    /// A chunk whose records do not match its CRC.
    #[error("its CRC does not match (stored {stored:#010x}, computed {computed:#010x})")]
    Crc {
        /// The CRC the chunk stores.
        stored: u32,
        /// The CRC of what it decompressed to.
        computed: u32,
    },
    /// No MCAP magic at the start.
    #[error("no MCAP magic")]
    NoMagic,
    /// The file ends before its footer.
    #[error("the file ends without its footer")]
    NoFooter,
    /// A record larger than [`MAX_RECORD_BYTES`].
    #[error("a record of {0} bytes")]
    RecordTooLarge(u64),
    /// A chunk is damaged inside.
    #[error("chunk: {0}")]
    InChunk(Box<McapDamage>),
    /// A chunk cut short by the end of the file.
    #[error("a chunk cut short by the end of the file")]
    ChunkCut,
    /// A record cut short by the end of the file.
    #[error("a record of {0} bytes cut short by the end of the file")]
    RecordCut(u64),
}

/// What a file's summary section says: channels (id → topic, type, encoding) and their schemas,
/// statistics and chunk indexes.
pub(super) struct Summary {
    pub(super) channels: BTreeMap<u16, (String, String, String)>,
    pub(super) schemas: BTreeMap<u16, TopicSchema>,
    pub(super) stats: Option<mcap::records::Statistics>,
    pub(super) chunk_indexes: Vec<ChunkIndex>,
}

/// The file's summary, or `None` when it has none that can be read (truncated, unindexed).
///
/// Read here rather than by `mcap`'s `SummaryReader`, which hands every summary record to
/// `mcap::parse_record` unchecked (see [`parse_checked`]): the footer names the summary's start,
/// the section up to the footer is read (bounded by the file and [`MAX_RECORD_BYTES`]), and only
/// the records used here are parsed, each after its lengths are checked.
pub(super) fn read_summary(path: &Path, size: u64) -> Result<Option<Summary>, RecordingError> {
    // Footer record (opcode, length, summary start, summary offset start, CRC), then the magic.
    const FOOTER_AND_MAGIC: u64 = 1 + 8 + 20 + 8;
    const MAGIC: &[u8] = b"\x89MCAP0\r\n";
    let Some(footer_pos) = size.checked_sub(FOOTER_AND_MAGIC).filter(|&p| p >= MAGIC.len() as u64) else {
        return Ok(None);
    };
    let file = super::super::files::open_regular(path)?;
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
    let mut summary = Summary {
        channels: BTreeMap::new(),
        schemas: BTreeMap::new(),
        stats: None,
        chunk_indexes: Vec::new(),
    };
    let mut schemas: HashMap<u16, TopicSchema> = HashMap::new();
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
            Ok(Record::Schema { header, data }) => {
                schemas.insert(header.id, schema_of(header, &data));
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
        if let (Some(schema), Some(entry)) = (schemas.get(&schema), summary.channels.get_mut(&id)) {
            entry.1 = schema.name.clone();
            summary.schemas.insert(id, schema.clone());
        }
    }
    Ok(Some(summary))
}

/// A schema record as the recording's [`TopicSchema`].
pub(super) fn schema_of(header: mcap::records::SchemaHeader, data: &[u8]) -> TopicSchema {
    TopicSchema { name: header.name, encoding: header.encoding, data: data.to_vec() }
}

/// `mcap::parse_record`, once every length inside the record is known to fit in it.
///
/// `mcap` parses records with `binrw`, which reserves a string's claimed length before it reads
/// the string: a corrupt u32 length in a schema name, a topic, a metadata entry or a chunk's
/// compression asked for up to 4 GiB (found by `cargo fuzz`, fuzz/README.md). The walk here
/// follows the record's layout in the MCAP specification and checks each length against the
/// bytes left; records without strings need no walk.
pub(super) fn parse_checked(opcode: u8, body: &[u8]) -> Result<Record<'_>, McapDamage> {
    struct Walk<'a>(&'a [u8]);
    impl Walk<'_> {
        fn skip(&mut self, n: usize) -> Result<(), McapDamage> {
            if n > self.0.len() {
                return Err(McapDamage::Short { needed: n, left: self.0.len() });
            }
            self.0 = &self.0[n..];
            Ok(())
        }
        fn u32(&mut self) -> Result<u32, McapDamage> {
            let Some((n, rest)) = self.0.split_first_chunk::<4>() else {
                return Err(McapDamage::LengthCut);
            };
            self.0 = rest;
            Ok(u32::from_le_bytes(*n))
        }
        fn string(&mut self) -> Result<(), McapDamage> {
            let n = self.u32()?;
            self.skip(n as usize).map_err(|_| McapDamage::StringPastEnd { len: n, left: self.0.len() })
        }
        /// A map<string, string>: its length in bytes, then entries while that many remain
        /// (an entry may run past it, as `mcap` reads it).
        fn string_map(&mut self) -> Result<(), McapDamage> {
            let byte_len = self.u32()? as usize;
            let start = self.0.len();
            while start - self.0.len() < byte_len {
                self.string()?;
                self.string()?;
            }
            Ok(())
        }
        /// A map of fixed-size entries: skipped whole.
        fn fixed_map(&mut self) -> Result<(), McapDamage> {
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
            if w.0.len() < 4 { Err(McapDamage::AttachmentCrc) } else { Ok(()) }
        }),
        // Attachment index: offsets, times, size, name, media type.
        0x0a => w.skip(40).and_then(|_| w.string()).and_then(|_| w.string()),
        // Metadata: name, map.
        0x0c => w.string().and_then(|_| w.string_map()),
        // Metadata index: offset, length, name.
        0x0d => w.skip(16).and_then(|_| w.string()),
        _ => Ok(()),
    }?;
    mcap::parse_record(opcode, body).map_err(McapDamage::Parse)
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
pub(super) fn linear_pass(
    path: &Path,
    size: u64,
    mut on_record: impl FnMut(Record<'_>),
    on_error: &mut dyn FnMut(u64, McapDamage),
) -> Result<(), RecordingError> {
    const MAGIC: &[u8] = b"\x89MCAP0\r\n";
    const FOOTER: u8 = 0x02;
    const CHUNK: u8 = 0x06;
    macro_rules! stop {
        ($at:expr, $why:expr) => {{
            on_error($at, $why);
            return Ok(());
        }};
    }
    let file = super::super::files::open_regular(path)?;
    let mut magic = [0u8; 8];
    if size < 8 || read_at(&file, 0, &mut magic).is_err() || magic != MAGIC {
        stop!(0, McapDamage::NoMagic);
    }
    let mut pos = 8u64;
    loop {
        let mut head = [0u8; 9];
        if size - pos < 9 {
            stop!(pos, McapDamage::NoFooter);
        }
        if let Err(e) = read_at(&file, pos, &mut head) {
            stop!(pos, McapDamage::Read(e));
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
                stop!(pos, McapDamage::RecordTooLarge(len));
            }
            let mut body = vec![0u8; n as usize];
            if let Err(e) = read_at(&file, body_pos, &mut body) {
                stop!(pos, McapDamage::Read(e));
            }
            if opcode == CHUNK {
                let (header, data) = match chunk_header(&body) {
                    Ok(h) => h,
                    Err(e) => stop!(pos, e),
                };
                let cut = cut || (data.len() as u64) < header.compressed_size;
                let records = match decompress_chunk(&header, data, cut) {
                    Ok(r) => r,
                    Err(e) => stop!(pos, McapDamage::InChunk(Box::new(e))),
                };
                let walked = walk_records(&records, |op, body| {
                    if matches!(op, 0x03..=0x05) {
                        on_record(parse_checked(op, body)?);
                    }
                    Ok(())
                });
                if cut {
                    stop!(pos, McapDamage::ChunkCut);
                }
                if let Err(e) = walked {
                    stop!(pos, McapDamage::InChunk(Box::new(e)));
                }
            } else if cut {
                stop!(pos, McapDamage::RecordCut(len));
            } else {
                match parse_checked(opcode, &body) {
                    Ok(record) => on_record(record),
                    Err(e) => stop!(pos, e),
                }
            }
        } else if cut {
            stop!(pos, McapDamage::RecordCut(len));
        }
        pos = body_pos + len;
    }
}

/// A chunk record's header and its compressed data (as much of it as `body` holds), read here
/// so that a chunk cut short still gives what it has.
fn chunk_header(body: &[u8]) -> Result<(mcap::records::ChunkHeader, &[u8]), McapDamage> {
    let u64_at = |b: &[u8], at: usize| u64::from_le_bytes(b[at..at + 8].try_into().expect("8 bytes"));
    // Start and end time, uncompressed size (u64 each), CRC (u32), compression (string).
    let Some((fixed, rest)) = body.split_first_chunk::<32>() else {
        return Err(McapDamage::ChunkHeaderCut);
    };
    let n = u32::from_le_bytes(fixed[28..32].try_into().expect("4 bytes")) as usize;
    if n > rest.len() {
        return Err(McapDamage::CompressionName { len: n, left: rest.len() });
    }
    let (name, rest) = rest.split_at(n);
    let Some((compressed_size, data)) = rest.split_first_chunk::<8>() else {
        return Err(McapDamage::ChunkHeaderCut);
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
        return Err(McapDamage::ChunkTooLarge(header.uncompressed_size));
    }
    let data = &data[..data.len().min(usize::try_from(header.compressed_size).unwrap_or(usize::MAX))];
    Ok((header, data))
}

/// Calls `each` with the opcode and body of every record in a chunk's decompressed records,
/// every length checked against the bytes left; stops at the first error.
pub(super) fn walk_records<'a>(
    records: &'a [u8],
    mut each: impl FnMut(u8, &'a [u8]) -> Result<(), McapDamage>,
) -> Result<(), McapDamage> {
    let mut rest = records;
    while !rest.is_empty() {
        let Some((head, tail)) = rest.split_first_chunk::<9>() else {
            return Err(McapDamage::RecordHeaderCut(rest.len()));
        };
        let len = u64::from_le_bytes(head[1..].try_into().expect("8 bytes"));
        if len > tail.len() as u64 {
            return Err(McapDamage::RecordPastChunk { len, left: tail.len() });
        }
        let (body, tail) = tail.split_at(len as usize);
        rest = tail;
        each(head[0], body)?;
    }
    Ok(())
}

/// A chunk's records: decompressed up to the size it claims (never more), and checked against
/// its CRC where it has one. A chunk `cut` short by the end of the file gives what decompresses
/// before the cut, unchecked (the caller keeps only whole records, and says it was cut).
pub(super) fn decompress_chunk<'a>(
    header: &mcap::records::ChunkHeader,
    data: &'a [u8],
    cut: bool,
) -> Result<Cow<'a, [u8]>, McapDamage> {
    let size = header.uncompressed_size;
    let codec = codec_of(header)?;
    let records: Cow<'a, [u8]> = match codec {
        None => data.into(),
        Some(codec) => match bounded::decompress(codec, data, size) {
            (_, Some(cause)) if !cut => return Err(McapDamage::Decompress { codec: codec.name(), cause }),
            (out, _) => out.into(),
        },
    };
    if cut {
        return Ok(records);
    }
    check_whole(header, &records)?;
    Ok(records)
}

/// A compressed chunk's records decompressed into `out` (its capacity reused from chunk to
/// chunk) and checked as [`decompress_chunk`] checks a chunk that is not cut; `data` is the
/// chunk's compressed bytes, in `codec` ([`codec_of`] its header). See
/// [`bounded::decompress_whole_into`].
pub(super) fn decompress_chunk_into(
    header: &mcap::records::ChunkHeader,
    codec: Codec,
    data: &[u8],
    out: &mut Vec<u8>,
) -> Result<(), McapDamage> {
    if let Some(cause) = bounded::decompress_whole_into(codec, data, header.uncompressed_size, out) {
        return Err(McapDamage::Decompress { codec: codec.name(), cause });
    }
    check_whole(header, out)
}

/// The chunk's compression: `None` for none, an error for one this reader does not know.
pub(super) fn codec_of(header: &mcap::records::ChunkHeader) -> Result<Option<Codec>, McapDamage> {
    match header.compression.as_str() {
        "" => Ok(None),
        "zstd" => Ok(Some(Codec::Zstd)),
        "lz4" => Ok(Some(Codec::Lz4)),
        other => Err(McapDamage::UnknownCompression(other.to_owned())),
    }
}

/// A whole chunk's records against its header: the size it claims, and its CRC.
fn check_whole(header: &mcap::records::ChunkHeader, records: &[u8]) -> Result<(), McapDamage> {
    let size = header.uncompressed_size;
    if records.len() as u64 != size {
        return Err(McapDamage::SizeMismatch { got: records.len(), size });
    }
    // A CRC of 0 is none (the specification's): nothing to compute it for.
    if header.uncompressed_crc != 0 {
        let computed = crc32fast::hash(records);
        if computed != header.uncompressed_crc {
            return Err(McapDamage::Crc { stored: header.uncompressed_crc, computed });
        }
    }
    Ok(())
}
