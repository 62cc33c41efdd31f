//! A bag's chunks: read from the file, decompressed no further than the size they claim, and
//! walked for their connections and messages.

use super::records::{BagError, Connection, Header, Source, connection, next_record, op};
use crate::recording::MAX_RECORD_BYTES;
use crate::recording::bounded::{self, Codec};
use crate::recording::budget::{HELD_CHUNK_BYTES, MAX_TOPICS};

/// A chunk's records, decompressed as far as they could be.
pub(super) struct LoadedChunk {
    pub(super) data: Vec<u8>,
    /// What cut the chunk short, if anything did.
    pub(super) damage: Option<BagError>,
    /// Offset of the record after the chunk.
    pub(super) next_pos: u64,
}

/// Decompresses a chunk's data, stopping at the size it claims. Gives what could be decompressed
/// and, when that is not the whole chunk, why.
fn decompress(compression: &[u8], data: Vec<u8>, size: u64) -> (Vec<u8>, Option<BagError>) {
    if size > MAX_RECORD_BYTES as u64 {
        return (Vec::new(), Some(BagError::ChunkTooLarge(size)));
    }
    let size = size as usize;
    let codec = match compression {
        b"none" => None,
        b"bz2" => Some(Codec::Bz2),
        b"lz4" => Some(Codec::Lz4),
        other => {
            let name = String::from_utf8_lossy(other).into_owned();
            return (Vec::new(), Some(BagError::UnknownCompression(name)));
        }
    };
    let (mut out, error) = match codec {
        None => (data, None),
        Some(codec) => {
            let (out, error) = bounded::decompress(codec, &data, size as u64);
            (out, error.map(|cause| BagError::Decompress { codec: codec.name(), cause }))
        }
    };
    let damage = match (error, out.len().cmp(&size)) {
        (Some(e), _) => Some(e),
        (None, std::cmp::Ordering::Equal) => None,
        (None, std::cmp::Ordering::Less) => Some(BagError::ChunkShort { got: out.len(), size }),
        (None, std::cmp::Ordering::Greater) => Some(BagError::ChunkLong(size)),
    };
    out.truncate(size);
    (out, damage)
}

/// Reads the chunk record at `pos` and decompresses it, unless its decompressed size does not fit
/// beside the `held` bytes of the chunks already held ([`HELD_CHUNK_BYTES`]; a chunk alone always
/// fits, [`MAX_RECORD_BYTES`] being the larger bound). A chunk cut short by the end of the file
/// gives what it holds, with the damage said.
pub(super) fn load_chunk(src: &Source<'_>, pos: u64, held: u64) -> Result<LoadedChunk, BagError> {
    let record = src.record_at(pos)?;
    let header = Header::parse(&record.header)?;
    if header.op()? != op::CHUNK {
        return Err(BagError::NotAChunk(pos));
    }
    let compression = header.get("compression").ok_or(BagError::NoCompression)?;
    let size = u64::from(header.u32("size")?);
    if held > 0 && held.saturating_add(size) > HELD_CHUNK_BYTES {
        return Err(BagError::OverBudget { size, held });
    }
    let there = src.size.saturating_sub(record.data_pos);
    let data = src.bytes_at(record.data_pos, record.data_len, true)?;
    let (data, mut damage) = decompress(compression, data, size);
    if record.data_len > there {
        damage = Some(BagError::ChunkCut { pos, there, len: record.data_len });
    }
    Ok(LoadedChunk { data, damage, next_pos: record.end() })
}

/// One message in a loaded chunk.
#[derive(Clone, Copy)]
pub(super) struct Entry {
    pub(super) time_ns: u64,
    pub(super) conn: u32,
    pub(super) start: usize,
    pub(super) end: usize,
}

/// The records of a decompressed chunk: its connections, and its messages (those of `want`, or
/// all when `want` is `None`) sorted by time, stable for equal times. A damaged record ends the
/// walk; what came before it is kept and the damage returned.
pub(super) fn chunk_records(
    data: &[u8],
    want: Option<&dyn Fn(u32) -> bool>,
) -> (Vec<Connection>, Vec<Entry>, Option<BagError>) {
    let mut connections = Vec::new();
    let mut entries = Vec::new();
    let mut pos = 0;
    let mut damage = None;
    while pos < data.len() {
        let at = pos;
        let result = next_record(data, &mut pos).and_then(|(header, body)| match header.op()? {
            op::MESSAGE_DATA => {
                let conn = header.u32("conn")?;
                let time_ns = header.time("time")?;
                if want.is_none_or(|w| w(conn)) {
                    // The body ends where the record does: its range locates it for the sink.
                    entries.push(Entry { time_ns, conn, start: pos - body.len(), end: pos });
                }
                Ok(())
            }
            // A chunk of 256 MiB holds millions of connection records: they are not all kept.
            op::CONNECTION if connections.len() >= MAX_TOPICS => Err(BagError::TooManyConnections),
            op::CONNECTION => {
                connections.push(connection(&header, body)?);
                Ok(())
            }
            other => Err(BagError::UnexpectedInChunk(other)),
        });
        if let Err(e) = result {
            damage = Some(BagError::InChunk { at, inner: Box::new(e) });
            break;
        }
    }
    entries.sort_by_key(|e| e.time_ns);
    (connections, entries, damage)
}
