//! A bag's record framing: the `name=value` header fields, records in memory and in the file,
//! and [`BagError`], what is wrong with one.
//!
//! Every length read here is checked against the bytes that are there (and the file's against
//! [`MAX_RECORD_BYTES`]) before anything is allocated; [`super::chunks`] and [`super::index`]
//! build on these to read chunks and the index.

use std::fs::File;
use std::io;
use std::path::Path;

use super::super::bounded::read_at;
use super::super::{MAX_RECORD_BYTES, RecordingError};

/// Largest record header accepted, bytes. Headers hold a few short fields (the connection's
/// message definition is in its data, not its header); more is a corrupt length.
const MAX_HEADER_BYTES: usize = 1 << 20;

/// Record opcodes (the `op` header field); the test kit's writer uses them too.
pub(crate) mod op {
    pub const MESSAGE_DATA: u8 = 0x02;
    pub const BAG_HEADER: u8 = 0x03;
    pub const INDEX_DATA: u8 = 0x04;
    pub const CHUNK: u8 = 0x05;
    pub const CHUNK_INFO: u8 = 0x06;
    pub const CONNECTION: u8 = 0x07;
}

/// What is wrong with a part of a bag. It becomes a [`super::super::Warning`] when the read goes
/// on past it, or a [`RecordingError::Corrupt`] when nothing can be read. Each variant prints its
/// own cause (the wrapped ones included) and has no `source`, so the cause is printed once
/// whether the error is shown alone or as a chain.
#[derive(Debug, thiserror::Error)]
pub(crate) enum BagError {
    /// A header field's length prefix is cut short.
    #[error("header field length cut short")]
    FieldLengthCut,
    /// A header field claims more bytes than the header has.
    #[error("header field of {len} bytes with {left} left")]
    FieldPastEnd {
        /// The claimed length.
        len: usize,
        /// Bytes left in the header.
        left: usize,
    },
    /// A header field without its `=`.
    #[error("header field without `=`")]
    FieldWithoutEquals,
    /// A header lacks a field the record needs.
    #[error("no `{0}` field")]
    MissingField(&'static str),
    /// A fixed-size field of the wrong size.
    #[error("`{name}` is {len} bytes, not {expected}")]
    FieldSize {
        /// The field.
        name: &'static str,
        /// Its size.
        len: usize,
        /// The size it must have.
        expected: usize,
    },
    /// A length prefix cut short in a buffer (a chunk, the index).
    #[error("{what} length cut short at byte {pos}")]
    LengthCut {
        /// What the length is of.
        what: &'static str,
        /// Where.
        pos: usize,
    },
    /// A length in a buffer that runs past its end.
    #[error("{what} of {len} bytes at byte {pos} with {left} left")]
    PastEnd {
        /// What the length is of.
        what: &'static str,
        /// The claimed length.
        len: usize,
        /// Where.
        pos: usize,
        /// Bytes left.
        left: usize,
    },
    /// A length prefix cut short by the end of the file.
    #[error("length cut short at byte {0} (end of file)")]
    FileLengthCut(u64),
    /// Reading the file failed.
    #[error("reading byte {pos}: {cause}")]
    Read {
        /// Where.
        pos: u64,
        /// The I/O error.
        cause: io::Error,
    },
    /// A length in the file that runs past its end.
    #[error("{len} bytes at byte {pos} run past the end of the file ({size})")]
    PastEndOfFile {
        /// The claimed length.
        len: u64,
        /// Where.
        pos: u64,
        /// The file's size.
        size: u64,
    },
    /// A record larger than [`MAX_RECORD_BYTES`].
    #[error("a record of {len} bytes at byte {pos} is beyond any real bag's")]
    RecordTooLarge {
        /// The claimed length.
        len: u64,
        /// Where.
        pos: u64,
    },
    /// A record header larger than any real one.
    #[error("record header of {len} bytes at byte {pos}")]
    HeaderTooLarge {
        /// The claimed length.
        len: u64,
        /// Where.
        pos: u64,
    },
    /// The index or a walk points at something that is not a chunk.
    #[error("no chunk record at byte {0}")]
    NotAChunk(u64),
    /// A chunk without its compression field.
    #[error("chunk without `compression`")]
    NoCompression,
    /// A chunk that claims more than [`MAX_RECORD_BYTES`] uncompressed.
    #[error("chunk claims {0} uncompressed bytes")]
    ChunkTooLarge(u64),
    /// The decompressor failed.
    #[error("{codec} decompression failed: {cause}")]
    Decompress {
        /// The compression.
        codec: &'static str,
        /// The decompressor's error.
        cause: io::Error,
    },
    /// A compression this reader does not know.
    #[error("unknown chunk compression `{0}`")]
    UnknownCompression(String),
    /// A chunk that decompresses to less than it claims.
    #[error("chunk holds {got} of its {size} bytes")]
    ChunkShort {
        /// Bytes it holds.
        got: usize,
        /// Bytes it claims.
        size: usize,
    },
    /// A chunk that decompresses to more than it claims.
    #[error("chunk holds more than its {0} bytes")]
    ChunkLong(usize),
    /// A chunk whose data the end of the file cuts.
    #[error("chunk at byte {pos} is cut short by the end of the file ({there} of {len} bytes)")]
    ChunkCut {
        /// The chunk's offset.
        pos: u64,
        /// Bytes of its data in the file.
        there: u64,
        /// Bytes it claims.
        len: u64,
    },
    /// A record a chunk cannot hold.
    #[error("unexpected record op {0:#04x} in a chunk")]
    UnexpectedInChunk(u8),
    /// A record of a chunk is damaged.
    #[error("record at byte {at} of the chunk: {inner}")]
    InChunk {
        /// Offset in the chunk.
        at: usize,
        /// What is wrong.
        inner: Box<BagError>,
    },
    /// A connection record is damaged.
    #[error("connection {id}: {inner}")]
    InConnection {
        /// The connection id.
        id: u32,
        /// What is wrong.
        inner: Box<BagError>,
    },
    /// A chunk info of a version this reader does not know.
    #[error("chunk info version {0}")]
    ChunkInfoVersion(u32),
    /// A chunk info whose data does not hold its count.
    #[error("chunk info lists {count} connections in {bytes} bytes")]
    ChunkInfoSize {
        /// The count it claims.
        count: usize,
        /// Its data's size.
        bytes: usize,
    },
    /// A record the index cannot hold.
    #[error("unexpected record op {op:#04x} in the index at byte {pos}")]
    UnexpectedInIndex {
        /// The op.
        op: u8,
        /// Where.
        pos: u64,
    },
    /// The index and the bag header disagree on the chunks.
    #[error("the index lists {listed} chunks, the bag header {header}")]
    ChunkCount {
        /// Chunk infos in the index.
        listed: usize,
        /// The bag header's `chunk_count`.
        header: u32,
    },
    /// A chunk info that points into the index.
    #[error("a chunk info points at byte {0}, past the chunks")]
    ChunkInfoPastChunks(u64),
    /// A chunk info that points into the bag header.
    #[error("a chunk info points at byte {0}, before the chunks")]
    ChunkInfoBeforeChunks(u64),
    /// More connections than [`crate::recording::budget::MAX_TOPICS`].
    #[error("more than {} connections, beyond any real bag's", crate::recording::budget::MAX_TOPICS)]
    TooManyConnections,
    /// A chunk that does not fit in what the read may still hold
    /// ([`crate::recording::budget::HELD_CHUNK_BYTES`]).
    #[error(
        "its {size} decompressed bytes do not fit beside the {held} bytes of the chunks overlapping it in \
         time (the read holds at most {} MiB at once)",
        crate::recording::budget::HELD_CHUNK_BYTES >> 20
    )]
    OverBudget {
        /// The chunk's decompressed size.
        size: u64,
        /// Bytes already held.
        held: u64,
    },
    /// `index_pos` 0: the recorder did not close the bag.
    #[error("the bag was not closed (no index)")]
    NotClosed,
    /// `index_pos` outside the file.
    #[error("the index position {pos} is outside the file ({size} bytes): truncated?")]
    IndexOutside {
        /// The `index_pos`.
        pos: u64,
        /// The file's size.
        size: u64,
    },
    /// The bag header record is damaged.
    #[error("bag header: {0}")]
    BagHeader(Box<BagError>),
    /// The first record is another record.
    #[error("the first record is not the bag header")]
    FirstNotHeader,
}

/// A record header: its `name=value` fields, in order.
pub(super) struct Header<'a>(Vec<(&'a [u8], &'a [u8])>);

impl<'a> Header<'a> {
    pub(super) fn parse(mut bytes: &'a [u8]) -> Result<Self, BagError> {
        let mut fields = Vec::new();
        while !bytes.is_empty() {
            let Some((len, rest)) = bytes.split_first_chunk::<4>() else {
                return Err(BagError::FieldLengthCut);
            };
            let len = u32::from_le_bytes(*len) as usize;
            if len > rest.len() {
                return Err(BagError::FieldPastEnd { len, left: rest.len() });
            }
            let (field, rest) = rest.split_at(len);
            let Some(eq) = field.iter().position(|&b| b == b'=') else {
                return Err(BagError::FieldWithoutEquals);
            };
            fields.push((&field[..eq], &field[eq + 1..]));
            bytes = rest;
        }
        Ok(Self(fields))
    }

    pub(super) fn get(&self, name: &str) -> Option<&'a [u8]> {
        self.0.iter().find(|(n, _)| *n == name.as_bytes()).map(|(_, v)| *v)
    }

    fn fixed<const N: usize>(&self, name: &'static str) -> Result<[u8; N], BagError> {
        let v = self.get(name).ok_or(BagError::MissingField(name))?;
        v.try_into().map_err(|_| BagError::FieldSize { name, len: v.len(), expected: N })
    }

    pub(super) fn op(&self) -> Result<u8, BagError> {
        Ok(self.fixed::<1>("op")?[0])
    }

    pub(super) fn u32(&self, name: &'static str) -> Result<u32, BagError> {
        Ok(u32::from_le_bytes(self.fixed(name)?))
    }

    pub(super) fn u64(&self, name: &'static str) -> Result<u64, BagError> {
        Ok(u64::from_le_bytes(self.fixed(name)?))
    }

    /// A ROS time (u32 seconds, u32 nanoseconds) as nanoseconds; u32::MAX·10⁹ fits in a u64.
    pub(super) fn time(&self, name: &'static str) -> Result<u64, BagError> {
        let b: [u8; 8] = self.fixed(name)?;
        let sec = u32::from_le_bytes([b[0], b[1], b[2], b[3]]);
        let nsec = u32::from_le_bytes([b[4], b[5], b[6], b[7]]);
        Ok(u64::from(sec) * 1_000_000_000 + u64::from(nsec))
    }

    pub(super) fn string(&self, name: &'static str) -> Result<String, BagError> {
        let v = self.get(name).ok_or(BagError::MissingField(name))?;
        Ok(String::from_utf8_lossy(v).into_owned())
    }
}

/// Reads the record at `*pos` of an in-memory buffer (a chunk's contents, the index section).
pub(super) fn next_record<'a>(buf: &'a [u8], pos: &mut usize) -> Result<(Header<'a>, &'a [u8]), BagError> {
    let mut take = |what: &'static str| -> Result<&'a [u8], BagError> {
        let rest = buf.get(*pos..).unwrap_or_default();
        let Some((len, rest)) = rest.split_first_chunk::<4>() else {
            return Err(BagError::LengthCut { what, pos: *pos });
        };
        let len = u32::from_le_bytes(*len) as usize;
        if len > rest.len() {
            return Err(BagError::PastEnd { what, len, pos: *pos, left: rest.len() });
        }
        *pos += 4 + len;
        Ok(&rest[..len])
    };
    let header = Header::parse(take("record header")?)?;
    let data = take("record data")?;
    Ok((header, data))
}

/// A record read from the file: its header, and where its data is.
pub(super) struct FileRecord {
    pub(super) header: Vec<u8>,
    pub(super) data_pos: u64,
    /// The data length the record claims (it may run past the end of the file).
    pub(super) data_len: u64,
}

impl FileRecord {
    pub(super) fn end(&self) -> u64 {
        self.data_pos + self.data_len
    }
}

/// The open file, read by offset.
pub(super) struct Source<'a> {
    pub(super) file: File,
    pub(super) size: u64,
    pub(super) path: &'a Path,
}

impl Source<'_> {
    fn u32_at(&self, pos: u64) -> Result<u32, BagError> {
        if pos.saturating_add(4) > self.size {
            return Err(BagError::FileLengthCut(pos));
        }
        let mut b = [0u8; 4];
        read_at(&self.file, pos, &mut b).map_err(|cause| BagError::Read { pos, cause })?;
        Ok(u32::from_le_bytes(b))
    }

    /// Reads `len` bytes at `pos`, or as many as the file holds when `partial`.
    pub(super) fn bytes_at(&self, pos: u64, len: u64, partial: bool) -> Result<Vec<u8>, BagError> {
        let there = self.size.saturating_sub(pos);
        let len = if partial { len.min(there) } else { len };
        if len > there {
            return Err(BagError::PastEndOfFile { len, pos, size: self.size });
        }
        if len > MAX_RECORD_BYTES as u64 {
            return Err(BagError::RecordTooLarge { len, pos });
        }
        let mut buf = vec![0u8; len as usize];
        read_at(&self.file, pos, &mut buf).map_err(|cause| BagError::Read { pos, cause })?;
        Ok(buf)
    }

    /// The record at `pos`: its header is read; its data length is only checked for sanity.
    pub(super) fn record_at(&self, pos: u64) -> Result<FileRecord, BagError> {
        let header_len = self.u32_at(pos)? as u64;
        if header_len > MAX_HEADER_BYTES as u64 {
            return Err(BagError::HeaderTooLarge { len: header_len, pos });
        }
        let header = self.bytes_at(pos + 4, header_len, false)?;
        let data_len_pos = pos + 4 + header_len;
        let data_len = self.u32_at(data_len_pos)? as u64;
        Ok(FileRecord { header, data_pos: data_len_pos + 4, data_len })
    }

    /// A damage that stops the bag from being opened, as the error for it.
    pub(super) fn corrupt(&self, reason: impl std::fmt::Display) -> RecordingError {
        RecordingError::Corrupt { path: self.path.to_owned(), reason: reason.to_string() }
    }
}

/// A connection record: which topic and type a connection id stands for, and the type's
/// message definition (empty when the record has none).
pub(super) struct Connection {
    pub(super) id: u32,
    pub(super) topic: String,
    pub(super) type_name: String,
    pub(super) definition: String,
}

/// Reads a connection record (in a chunk or in the index).
pub(super) fn connection(header: &Header<'_>, body: &[u8]) -> Result<Connection, BagError> {
    let id = header.u32("conn")?;
    let storage_topic = header.string("topic")?;
    let in_connection = |inner| BagError::InConnection { id, inner: Box::new(inner) };
    let fields = Header::parse(body).map_err(in_connection)?;
    let type_name = fields.string("type").map_err(in_connection)?;
    // `topic` in the data is the original topic; the header's is where it was stored. They
    // differ only after `rosbag filter` renames, and the stored one is what readers ask for.
    // Only a copy into another file needs the definition, so a record without one still opens.
    let definition = fields.string("message_definition").unwrap_or_default();
    Ok(Connection { id, topic: storage_topic, type_name, definition })
}
