//! A ROS 1 bag (format 2.0) writer: enough of the format to drive every path of the reader in
//! `recording::bag`, laid out as `rosbag record` lays it out. The bag header record is padded to
//! 4096 bytes; each chunk holds connection records and message data records and is followed by
//! one index data record per connection in it; a closed bag ends with the index section (every
//! connection record, then one chunk info per chunk) at the position the header names.
//!
//! Deterministic, so that the fuzz seeds written with it are the same bytes on every run.

use std::io::Write as _;

use super::{Message, Schema};
use crate::recording::bag::op;

/// The first bytes of every bag.
pub const MAGIC: &[u8] = b"#ROSBAG V2.0\n";

/// The MD5 sum a connection carries when the test does not care for it (the reader checks none).
pub const PLACEHOLDER_MD5: &str = "0123456789abcdef0123456789abcdef";

/// A connection: what its connection record says of one topic.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Connection {
    /// Its id, which message records name.
    pub id: u32,
    /// The topic.
    pub topic: String,
    /// The type name (`nav_msgs/Odometry`).
    pub type_name: String,
    /// The MD5 sum of the type's definition.
    pub md5sum: String,
    /// The type's definition.
    pub definition: String,
}

impl Connection {
    /// Connection `id` on `topic` of `type_name`, its definition and MD5 sum from `schema`.
    pub fn new(id: u32, topic: &str, type_name: &str, schema: Schema) -> Self {
        Self {
            id,
            topic: topic.to_owned(),
            type_name: type_name.to_owned(),
            md5sum: schema.md5sum(type_name).to_owned(),
            definition: schema.definition(type_name),
        }
    }

    fn record(&self) -> Vec<u8> {
        let data = fields(&[
            ("topic", self.topic.as_bytes()),
            ("type", self.type_name.as_bytes()),
            ("md5sum", self.md5sum.as_bytes()),
            ("message_definition", self.definition.as_bytes()),
        ]);
        record(
            &[("op", &[op::CONNECTION]), ("conn", &self.id.to_le_bytes()), ("topic", self.topic.as_bytes())],
            &data,
        )
    }
}

/// Where the connection records go inside the chunks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ConnectionRecords {
    /// Every connection's record at the start of the first chunk.
    #[default]
    FirstChunk,
    /// Each connection's record just before its first message, as `rosbag record` writes them.
    BeforeFirstMessage,
}

/// How to write a bag.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Options {
    /// Chunk compression by its name in the chunk header (`none`, `bz2`, `lz4`), cycled through
    /// chunk by chunk. A name the writer does not know is written uncompressed under that name.
    pub compression: Vec<&'static str>,
    /// Messages per chunk.
    pub per_chunk: usize,
    /// Whether to write the index section and its position, as a closed bag has them.
    pub index: bool,
    /// Where the connection records go.
    pub connection_records: ConnectionRecords,
}

impl Options {
    /// A closed bag, every chunk `compression`, `per_chunk` messages to a chunk.
    pub fn new(compression: &'static str, per_chunk: usize) -> Self {
        Self {
            compression: vec![compression],
            per_chunk,
            index: true,
            connection_records: ConnectionRecords::FirstChunk,
        }
    }
}

/// A record header (or a connection record's data): `name=value` fields, each length-prefixed.
pub fn fields(fields: &[(&str, &[u8])]) -> Vec<u8> {
    let mut out = Vec::new();
    for (name, value) in fields {
        out.extend_from_slice(&((name.len() + 1 + value.len()) as u32).to_le_bytes());
        out.extend_from_slice(name.as_bytes());
        out.push(b'=');
        out.extend_from_slice(value);
    }
    out
}

/// A record of the header `fields` and `data`, each with its length.
pub fn record(header: &[(&str, &[u8])], data: &[u8]) -> Vec<u8> {
    record_with(&fields(header), data)
}

fn record_with(header: &[u8], data: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(8 + header.len() + data.len());
    out.extend_from_slice(&(header.len() as u32).to_le_bytes());
    out.extend_from_slice(header);
    out.extend_from_slice(&(data.len() as u32).to_le_bytes());
    out.extend_from_slice(data);
    out
}

/// A ROS time: seconds and nanoseconds, each a little-endian u32.
pub fn time(ns: u64) -> [u8; 8] {
    let mut b = [0u8; 8];
    b[..4].copy_from_slice(&((ns / 1_000_000_000) as u32).to_le_bytes());
    b[4..].copy_from_slice(&((ns % 1_000_000_000) as u32).to_le_bytes());
    b
}

fn compress(compression: &str, inner: &[u8]) -> std::io::Result<Vec<u8>> {
    match compression {
        "bz2" => {
            let mut e = bzip2::write::BzEncoder::new(Vec::new(), bzip2::Compression::best());
            e.write_all(inner)?;
            e.finish()
        }
        "lz4" => {
            let mut e = lz4::EncoderBuilder::new().build(Vec::new())?;
            e.write_all(inner)?;
            let (out, result) = e.finish();
            result.map(|()| out)
        }
        _ => Ok(inner.to_vec()),
    }
}

/// What a chunk info record says of a chunk.
struct ChunkInfo {
    /// Offset of the chunk record from the end of the bag header record.
    pos: u64,
    start_ns: u64,
    end_ns: u64,
    /// Connection and the index entries (time, offset) of its messages in the chunk, in order
    /// of the connection's first message there.
    index: Vec<(u32, Vec<u8>)>,
}

/// A bag of `connections` and `messages` (connection id, record time, payload), chunked in the
/// order given. Errors only where a compressor fails.
pub fn write<D: AsRef<[u8]>>(
    connections: &[Connection],
    messages: &[(u32, u64, D)],
    options: &Options,
) -> std::io::Result<Vec<u8>> {
    let mut body = Vec::new();
    let mut infos: Vec<ChunkInfo> = Vec::new();
    let mut written: Vec<u32> = Vec::new();
    for (g, group) in messages.chunks(options.per_chunk.max(1)).enumerate() {
        let mut inner = Vec::new();
        if options.connection_records == ConnectionRecords::FirstChunk && g == 0 {
            for c in connections {
                inner.extend(c.record());
            }
        }
        let mut index: Vec<(u32, Vec<u8>)> = Vec::new();
        for (conn, t, payload) in group {
            if options.connection_records == ConnectionRecords::BeforeFirstMessage && !written.contains(conn)
            {
                written.push(*conn);
                if let Some(c) = connections.iter().find(|c| c.id == *conn) {
                    inner.extend(c.record());
                }
            }
            let entry = [&time(*t)[..], &(inner.len() as u32).to_le_bytes()].concat();
            match index.iter_mut().find(|(c, _)| c == conn) {
                Some((_, entries)) => entries.extend(entry),
                None => index.push((*conn, entry)),
            }
            inner.extend(record(
                &[("op", &[op::MESSAGE_DATA]), ("conn", &conn.to_le_bytes()), ("time", &time(*t))],
                payload.as_ref(),
            ));
        }
        let compression = options.compression.get(g % options.compression.len().max(1)).unwrap_or(&"none");
        let pos = body.len() as u64;
        body.extend(record(
            &[
                ("op", &[op::CHUNK]),
                ("compression", compression.as_bytes()),
                ("size", &(inner.len() as u32).to_le_bytes()),
            ],
            &compress(compression, &inner)?,
        ));
        for (conn, entries) in &index {
            body.extend(record(
                &[
                    ("op", &[op::INDEX_DATA]),
                    ("ver", &1u32.to_le_bytes()),
                    ("conn", &conn.to_le_bytes()),
                    ("count", &((entries.len() / 12) as u32).to_le_bytes()),
                ],
                entries,
            ));
        }
        let start_ns = group.iter().map(|m| m.1).min().unwrap_or(0);
        let end_ns = group.iter().map(|m| m.1).max().unwrap_or(0);
        infos.push(ChunkInfo { pos, start_ns, end_ns, index });
    }

    let header = |index_pos: u64| {
        fields(&[
            ("op", &[op::BAG_HEADER]),
            ("index_pos", &index_pos.to_le_bytes()),
            ("conn_count", &(connections.len() as u32).to_le_bytes()),
            ("chunk_count", &(infos.len() as u32).to_le_bytes()),
        ])
    };
    // The header record, padded to 4096 bytes, so that the header can be rewritten in place
    // when the bag is closed (which is why rosbag pads it).
    let pad = 4096 - header(0).len() - 8;
    let start = (MAGIC.len() + 4096) as u64;
    let index_pos = if options.index { start + body.len() as u64 } else { 0 };
    let mut out = MAGIC.to_vec();
    out.extend(record_with(&header(index_pos), &vec![b' '; pad]));
    out.extend(body);
    if options.index {
        for c in connections {
            out.extend(c.record());
        }
        for info in &infos {
            let counts: Vec<u8> = info
                .index
                .iter()
                .flat_map(|(c, entries)| {
                    [c.to_le_bytes(), ((entries.len() / 12) as u32).to_le_bytes()].concat()
                })
                .collect();
            out.extend(record(
                &[
                    ("op", &[op::CHUNK_INFO]),
                    ("ver", &1u32.to_le_bytes()),
                    ("chunk_pos", &(start + info.pos).to_le_bytes()),
                    ("start_time", &time(info.start_ns)),
                    ("end_time", &time(info.end_ns)),
                    ("count", &(info.index.len() as u32).to_le_bytes()),
                ],
                &counts,
            ));
        }
    }
    Ok(out)
}

/// A bag of `messages`: one connection per topic, numbered in order of the topic's first
/// message, with its definition and MD5 sum from `schema`.
pub fn write_messages(messages: &[Message], schema: Schema, options: &Options) -> std::io::Result<Vec<u8>> {
    let topics = super::topics(messages);
    let connections: Vec<Connection> = topics
        .iter()
        .enumerate()
        .map(|(id, m)| Connection::new(id as u32, &m.topic, &m.type_name, schema))
        .collect();
    let records: Vec<(u32, u64, &[u8])> = messages
        .iter()
        .map(|m| {
            let conn = topics.iter().position(|t| t.topic == m.topic).unwrap_or(0) as u32;
            (conn, m.t_ns, m.data.as_slice())
        })
        .collect();
    write(&connections, &records, options)
}
