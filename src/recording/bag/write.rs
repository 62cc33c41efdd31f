//! Writing bags, for the tests: enough of the format to exercise every path of the reader.

use std::io::Write;

/// A record header from `name=value` fields.
pub fn header(fields: &[(&str, &[u8])]) -> Vec<u8> {
    let mut out = Vec::new();
    for (name, value) in fields {
        out.extend_from_slice(&((name.len() + 1 + value.len()) as u32).to_le_bytes());
        out.extend_from_slice(name.as_bytes());
        out.push(b'=');
        out.extend_from_slice(value);
    }
    out
}

/// A record: header and data, each with its length.
pub fn record(fields: &[(&str, &[u8])], data: &[u8]) -> Vec<u8> {
    let h = header(fields);
    let mut out = Vec::new();
    out.extend_from_slice(&(h.len() as u32).to_le_bytes());
    out.extend_from_slice(&h);
    out.extend_from_slice(&(data.len() as u32).to_le_bytes());
    out.extend_from_slice(data);
    out
}

fn time(ns: u64) -> [u8; 8] {
    let mut b = [0u8; 8];
    b[..4].copy_from_slice(&((ns / 1_000_000_000) as u32).to_le_bytes());
    b[4..].copy_from_slice(&((ns % 1_000_000_000) as u32).to_le_bytes());
    b
}

/// One message to write: connection, record time, payload.
pub type Message = (u32, u64, Vec<u8>);

/// How to write a bag.
pub struct Options {
    /// Chunk compression: `none`, `bz2` or `lz4`.
    pub compression: &'static str,
    /// Messages per chunk.
    pub per_chunk: usize,
    /// Whether to write the index section and its position (as a closed bag has).
    pub index: bool,
}

/// A bag of `connections` (id, topic, type) and `messages`, chunked in the order given.
pub fn bag(connections: &[(u32, &str, &str)], messages: &[Message], options: &Options) -> Vec<u8> {
    let conn_record = |(id, topic, ty): &(u32, &str, &str)| {
        let data = header(&[
            ("topic", topic.as_bytes()),
            ("type", ty.as_bytes()),
            ("md5sum", b"0123456789abcdef0123456789abcdef"),
            ("message_definition", b"# test"),
        ]);
        record(&[("op", &[0x07]), ("conn", &id.to_le_bytes()), ("topic", topic.as_bytes())], &data)
    };
    let mut chunks = Vec::new();
    let mut chunk_infos = Vec::new();
    let mut body = Vec::new();
    let groups: Vec<&[Message]> = messages.chunks(options.per_chunk.max(1)).collect();
    for (g, group) in groups.iter().enumerate() {
        let mut inner = Vec::new();
        if g == 0 {
            for c in connections {
                inner.extend(conn_record(c));
            }
        }
        let mut offsets: Vec<(u32, u64, u32)> = Vec::new();
        for (conn, t, payload) in group.iter() {
            offsets.push((*conn, *t, inner.len() as u32));
            inner.extend(record(
                &[("op", &[0x02]), ("conn", &conn.to_le_bytes()), ("time", &time(*t))],
                payload,
            ));
        }
        let compressed = match options.compression {
            "bz2" => {
                let mut e = bzip2::write::BzEncoder::new(Vec::new(), bzip2::Compression::best());
                e.write_all(&inner).unwrap();
                e.finish().unwrap()
            }
            "lz4" => {
                let mut e = lz4::EncoderBuilder::new().build(Vec::new()).unwrap();
                e.write_all(&inner).unwrap();
                let (out, r) = e.finish();
                r.unwrap();
                out
            }
            _ => inner.clone(),
        };
        let chunk_pos = body.len() as u64;
        body.extend(record(
            &[
                ("op", &[0x05]),
                ("compression", options.compression.as_bytes()),
                ("size", &(inner.len() as u32).to_le_bytes()),
            ],
            &compressed,
        ));
        let mut per_conn: Vec<(u32, Vec<u8>)> = Vec::new();
        for (conn, t, off) in &offsets {
            let entry: Vec<u8> = [&time(*t)[..], &off.to_le_bytes()].concat();
            match per_conn.iter_mut().find(|(c, _)| c == conn) {
                Some((_, d)) => d.extend(entry),
                None => per_conn.push((*conn, entry)),
            }
        }
        for (conn, data) in &per_conn {
            let count = (data.len() / 12) as u32;
            body.extend(record(
                &[
                    ("op", &[0x04]),
                    ("ver", &1u32.to_le_bytes()),
                    ("conn", &conn.to_le_bytes()),
                    ("count", &count.to_le_bytes()),
                ],
                data,
            ));
        }
        let start = group.iter().map(|m| m.1).min().unwrap_or(0);
        let end = group.iter().map(|m| m.1).max().unwrap_or(0);
        let counts: Vec<u8> = per_conn
            .iter()
            .flat_map(|(c, d)| [c.to_le_bytes(), ((d.len() / 12) as u32).to_le_bytes()].concat())
            .collect();
        chunks.push(chunk_pos);
        chunk_infos.push((start, end, per_conn.len() as u32, counts));
    }
    // The bag header record is padded to 4096 bytes, as rosbag writes it.
    let header_fields = |index_pos: u64| {
        header(&[
            ("op", &[0x03]),
            ("index_pos", &index_pos.to_le_bytes()),
            ("conn_count", &(connections.len() as u32).to_le_bytes()),
            ("chunk_count", &(chunks.len() as u32).to_le_bytes()),
        ])
    };
    let h = header_fields(0);
    let pad = 4096 - h.len() - 8;
    let start = super::MAGIC.len() + 4096;
    let index_pos = if options.index { (start + body.len()) as u64 } else { 0 };
    let mut out = super::MAGIC.to_vec();
    out.extend(record_with(&header_fields(index_pos), &vec![b' '; pad]));
    for c in &mut chunks {
        *c += start as u64;
    }
    out.extend(body);
    if options.index {
        for c in connections {
            out.extend(conn_record(c));
        }
        for (pos, (start, end, count, counts)) in chunks.iter().zip(&chunk_infos) {
            out.extend(record(
                &[
                    ("op", &[0x06]),
                    ("ver", &1u32.to_le_bytes()),
                    ("chunk_pos", &pos.to_le_bytes()),
                    ("start_time", &time(*start)),
                    ("end_time", &time(*end)),
                    ("count", &count.to_le_bytes()),
                ],
                counts,
            ));
        }
    }
    out
}

fn record_with(header: &[u8], data: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    out.extend_from_slice(&(header.len() as u32).to_le_bytes());
    out.extend_from_slice(header);
    out.extend_from_slice(&(data.len() as u32).to_le_bytes());
    out.extend_from_slice(data);
    out
}
