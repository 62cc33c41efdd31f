//! What a bag holds, learnt at open: from its index section when the bag was closed, or by a
//! walk of its chunks when the index is missing (a recorder killed before it closed the bag) or
//! damaged (a truncated file).
//!
//! Either way each chunk is listed once, at a position among the chunks, and no more than
//! [`MAX_TOPICS`] connections are taken (see [`crate::recording::budget`]).

use std::collections::{HashMap, HashSet};

use super::chunks::{chunk_records, load_chunk};
use super::records::{BagError, Connection, Header, Source, connection, op};
use crate::recording::budget::MAX_TOPICS;

/// Where a chunk is and what it holds.
#[derive(Debug, Clone)]
pub(super) struct ChunkEntry {
    /// Offset of the chunk record.
    pub(super) pos: u64,
    /// Earliest record time in it, nanoseconds.
    pub(super) start_ns: u64,
    /// Latest record time in it, nanoseconds.
    pub(super) end_ns: u64,
    /// (connection, message count) for each connection with messages in it.
    pub(super) counts: Vec<(u32, u32)>,
}

/// What the index section or a walk of the file says the bag holds.
pub(super) struct Contents {
    pub(super) connections: Vec<Connection>,
    pub(super) chunks: Vec<ChunkEntry>,
}

/// Reads the index section: every connection and chunk info record from `index_pos` on. The
/// chunks start at `chunks_pos`, after the bag header; a chunk info must point between the two,
/// and several infos for one chunk are one (the first): a chunk is read once, however often the
/// index names it.
pub(super) fn read_index(
    src: &Source<'_>,
    chunks_pos: u64,
    index_pos: u64,
    chunk_count: u32,
) -> Result<Contents, BagError> {
    let mut contents = Contents { connections: Vec::new(), chunks: Vec::new() };
    let mut pos = index_pos;
    while pos < src.size {
        let record = src.record_at(pos)?;
        let header = Header::parse(&record.header)?;
        let data = src.bytes_at(record.data_pos, record.data_len, false)?;
        match header.op()? {
            op::CONNECTION if contents.connections.len() >= MAX_TOPICS => {
                return Err(BagError::TooManyConnections);
            }
            op::CONNECTION => contents.connections.push(connection(&header, &data)?),
            op::CHUNK_INFO => {
                let ver = header.u32("ver")?;
                if ver != 1 {
                    return Err(BagError::ChunkInfoVersion(ver));
                }
                let count = header.u32("count")? as usize;
                if data.len() != count.saturating_mul(8) {
                    return Err(BagError::ChunkInfoSize { count, bytes: data.len() });
                }
                let counts = data
                    .chunks_exact(8)
                    .map(|e| {
                        let conn = u32::from_le_bytes([e[0], e[1], e[2], e[3]]);
                        (conn, u32::from_le_bytes([e[4], e[5], e[6], e[7]]))
                    })
                    .collect();
                contents.chunks.push(ChunkEntry {
                    pos: header.u64("chunk_pos")?,
                    start_ns: header.time("start_time")?,
                    end_ns: header.time("end_time")?,
                    counts,
                });
            }
            other => return Err(BagError::UnexpectedInIndex { op: other, pos }),
        }
        pos = record.end();
    }
    if contents.chunks.len() != chunk_count as usize {
        return Err(BagError::ChunkCount { listed: contents.chunks.len(), header: chunk_count });
    }
    if let Some(c) = contents.chunks.iter().find(|c| c.pos >= index_pos) {
        return Err(BagError::ChunkInfoPastChunks(c.pos));
    }
    if let Some(c) = contents.chunks.iter().find(|c| c.pos < chunks_pos) {
        return Err(BagError::ChunkInfoBeforeChunks(c.pos));
    }
    let mut seen = HashSet::new();
    contents.chunks.retain(|c| seen.insert(c.pos));
    Ok(contents)
}

/// Walks the chunk section from `pos` to `end`, learning connections and chunks from the chunks
/// themselves. Stops at the first damage, which it returns with what it learnt before.
pub(super) fn walk(src: &Source<'_>, mut pos: u64, end: u64) -> (Contents, Option<(u64, BagError)>) {
    let mut contents = Contents { connections: Vec::new(), chunks: Vec::new() };
    let mut known: HashSet<u32> = HashSet::new();
    while pos < end {
        if known.len() > MAX_TOPICS {
            return (contents, Some((pos, BagError::TooManyConnections)));
        }
        let record = match src.record_at(pos) {
            Ok(r) => r,
            Err(e) => return (contents, Some((pos, e))),
        };
        let op = match Header::parse(&record.header).and_then(|h| h.op()) {
            Ok(op) => op,
            Err(e) => return (contents, Some((pos, e))),
        };
        match op {
            op::CHUNK => {
                // The index data records after a chunk say what it holds: when they name only
                // connections already known, the chunk need not be decompressed to be listed.
                if let (Some(listed), after) = index_data_after(src, pos, record.end())
                    && listed.counts.iter().all(|(c, _)| known.contains(c))
                {
                    contents.chunks.push(listed);
                    pos = after;
                    continue;
                }
                let chunk = match load_chunk(src, pos, 0) {
                    Ok(c) => c,
                    Err(e) => return (contents, Some((pos, e))),
                };
                let (connections, entries, inner) = chunk_records(&chunk.data, None);
                // The first record of each connection is the one kept (as `from_contents` does).
                contents.connections.extend(connections.into_iter().filter(|c| known.insert(c.id)));
                if !entries.is_empty() {
                    // In order of each connection's first message, as the index data lists them.
                    let mut counts: Vec<(u32, u32)> = Vec::new();
                    let mut slot: HashMap<u32, usize> = HashMap::new();
                    for e in &entries {
                        let i = *slot.entry(e.conn).or_insert_with(|| {
                            counts.push((e.conn, 0));
                            counts.len() - 1
                        });
                        counts[i].1 += 1;
                    }
                    contents.chunks.push(ChunkEntry {
                        pos,
                        start_ns: entries.iter().map(|e| e.time_ns).min().unwrap_or(0),
                        end_ns: entries.iter().map(|e| e.time_ns).max().unwrap_or(0),
                        counts,
                    });
                }
                if let Some(damage) = chunk.damage.or(inner) {
                    return (contents, Some((pos, damage)));
                }
                pos = chunk.next_pos;
            }
            op::CONNECTION => {
                match src
                    .bytes_at(record.data_pos, record.data_len, false)
                    .and_then(|data| connection(&Header::parse(&record.header)?, &data))
                {
                    Ok(c) => {
                        if known.insert(c.id) {
                            contents.connections.push(c);
                        }
                    }
                    Err(e) => return (contents, Some((pos, e))),
                }
                pos = record.end();
            }
            // Index data repeats what the chunk says, and past the chunks come the index's chunk
            // infos; a record of another kind is framed like any other, so it is skipped too.
            _ => pos = record.end(),
        }
    }
    (contents, None)
}

/// The chunk at `chunk_pos` as the index data records after it (from `pos` on) list it: each
/// connection's message count and the time range; with the position after them. `None` when
/// there are none, or when one is damaged (the chunk must then be read to know what it holds).
fn index_data_after(src: &Source<'_>, chunk_pos: u64, mut pos: u64) -> (Option<ChunkEntry>, u64) {
    let mut counts = Vec::new();
    let (mut start, mut end) = (u64::MAX, 0);
    while pos < src.size {
        let Ok(record) = src.record_at(pos) else { return (None, pos) };
        let Ok(header) = Header::parse(&record.header) else { return (None, pos) };
        if header.op().ok() != Some(op::INDEX_DATA) {
            break;
        }
        let (Ok(1), Ok(conn), Ok(count)) = (header.u32("ver"), header.u32("conn"), header.u32("count"))
        else {
            return (None, pos);
        };
        if record.data_len != u64::from(count) * 12 {
            return (None, pos);
        }
        let Ok(data) = src.bytes_at(record.data_pos, record.data_len, false) else { return (None, pos) };
        for e in data.chunks_exact(12) {
            let sec = u32::from_le_bytes([e[0], e[1], e[2], e[3]]);
            let nsec = u32::from_le_bytes([e[4], e[5], e[6], e[7]]);
            let t = u64::from(sec) * 1_000_000_000 + u64::from(nsec);
            (start, end) = (start.min(t), end.max(t));
        }
        if count > 0 {
            counts.push((conn, count));
        }
        pos = record.end();
    }
    let listed =
        (!counts.is_empty()).then_some(ChunkEntry { pos: chunk_pos, start_ns: start, end_ns: end, counts });
    (listed, pos)
}
