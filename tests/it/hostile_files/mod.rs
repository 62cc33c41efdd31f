//! Hostile recordings at scale, made at test time and small on disk: what issue 23 measured
//! taking gigabytes, hours or forever. Each function writes one case into a directory and gives
//! its path. The large chunks decompress from a few bytes each: a zstd frame is written by hand
//! as RLE blocks ([`zstd_zeros`]), and lz4 compresses zeros some 250 to 1.
//!
//! The MCAP files are written record by record here ([`Mcap`]), as the specification lays them
//! out, because the cases are what no writer would make: a chunk index naming one chunk twenty
//! thousand times, 65 535 channels, chunks of 256 MiB.

// `mkfifo` makes the FIFO case: libc, unsafe by its signature.
#![allow(unsafe_code)]
#![allow(dead_code)]

use std::io::Write as _;
use std::path::{Path, PathBuf};

use robot_vitals::recording::RosType;
use robot_vitals::testkit::bag::{self as bag_kit, Connection};
use robot_vitals::testkit::messages::{self as build, Cdr, Ros1, Wire};
use robot_vitals::testkit::{Message, Schema};

/// Log time of the first message, nanoseconds (2023).
pub const T0_NS: u64 = 1_700_000_000_000_000_000;

/// The husky profile's fused odometry topic: what every case carries, so that it analyses.
pub const ODOM: &str = "/odometry/filtered";

/// One MiB.
pub const MIB: usize = 1 << 20;

/// A fused odometry message at `t_ns`, `x` metres along, in CDR.
pub fn odom_cdr(topic: &str, t_ns: u64, x: f64) -> Message {
    Cdr::message(topic, RosType::Odometry, t_ns, &build::odometry(Cdr::header(t_ns, 0), x, 0.0, 0.0))
}

/// The same in the ROS 1 encoding.
pub fn odom_ros1(t_ns: u64, x: f64) -> Message {
    Ros1::message(ODOM, RosType::Odometry, t_ns, &build::odometry(Ros1::header(t_ns, 1), x, 0.0, 0.0))
}

// ---- zstd, by hand ----

/// A zstd frame that decompresses to `prefix` followed by zeros, `total` bytes in all: the
/// prefix as raw blocks, the zeros as RLE blocks of 128 KiB (4 bytes each), in a window of
/// 128 KiB (decoders refuse a window over 128 MiB by default), the content size given. 256 MiB
/// of zeros take 8 KiB.
pub fn zstd_zeros(prefix: &[u8], total: usize) -> Vec<u8> {
    assert!(prefix.len() <= total);
    const BLOCK: usize = 128 * 1024;
    let mut out = vec![0x28, 0xb5, 0x2f, 0xfd];
    // Frame header descriptor: an 8-byte content size, no single segment, no checksum; then the
    // window descriptor, 2^(10 + 7) bytes.
    out.push(0b1100_0000);
    out.push(7 << 3);
    out.extend_from_slice(&(total as u64).to_le_bytes());
    let mut blocks: Vec<(u8, usize, Option<&[u8]>)> = Vec::new();
    for raw in prefix.chunks(BLOCK) {
        blocks.push((0, raw.len(), Some(raw)));
    }
    let mut zeros = total - prefix.len();
    while zeros > 0 {
        let n = zeros.min(BLOCK);
        blocks.push((1, n, None));
        zeros -= n;
    }
    if blocks.is_empty() {
        blocks.push((0, 0, Some(&[])));
    }
    let last = blocks.len() - 1;
    for (i, (kind, size, raw)) in blocks.into_iter().enumerate() {
        let header = ((size as u32) << 3) | (u32::from(kind) << 1) | u32::from(i == last);
        out.extend_from_slice(&header.to_le_bytes()[..3]);
        match raw {
            Some(bytes) => out.extend_from_slice(bytes),
            None => out.push(0),
        }
    }
    out
}

// ---- MCAP, record by record ----

fn string(s: &str) -> Vec<u8> {
    [&(s.len() as u32).to_le_bytes()[..], s.as_bytes()].concat()
}

fn record(opcode: u8, body: &[u8]) -> Vec<u8> {
    [&[opcode][..], &(body.len() as u64).to_le_bytes(), body].concat()
}

/// An MCAP message record on `channel` at `t_ns`.
pub fn message_record(channel: u16, t_ns: u64, data: &[u8]) -> Vec<u8> {
    let body =
        [&channel.to_le_bytes()[..], &0u32.to_le_bytes(), &t_ns.to_le_bytes(), &t_ns.to_le_bytes(), data]
            .concat();
    record(0x05, &body)
}

/// The header of a record of `len` bytes that no reader knows (opcode 0x80, which readers
/// skip): the filler that makes a chunk large.
pub fn filler_header(len: usize) -> Vec<u8> {
    [&[0x80u8][..], &(len as u64).to_le_bytes()].concat()
}

struct ChunkIndex {
    start_ns: u64,
    end_ns: u64,
    offset: u64,
    length: u64,
    compression: &'static str,
    compressed: u64,
    uncompressed: u64,
}

/// An MCAP file being written by hand: header, schema, channels, chunks, then the summary
/// (schema, channels, chunk indexes, statistics) and the footer.
pub struct Mcap {
    bytes: Vec<u8>,
    channels: Vec<Vec<u8>>,
    chunks: Vec<ChunkIndex>,
    messages: u64,
    start_ns: u64,
    end_ns: u64,
}

const MAGIC: &[u8] = b"\x89MCAP0\r\n";

impl Mcap {
    /// The header and one schema (id 1, `nav_msgs/msg/Odometry`, no text).
    pub fn new() -> Self {
        let mut bytes = MAGIC.to_vec();
        bytes.extend(record(0x01, &[string("ros2"), string("hostile_files")].concat()));
        bytes.extend(record(0x03, &Self::schema()));
        Self { bytes, channels: Vec::new(), chunks: Vec::new(), messages: 0, start_ns: u64::MAX, end_ns: 0 }
    }

    fn schema() -> Vec<u8> {
        [&1u16.to_le_bytes()[..], &string("nav_msgs/msg/Odometry"), &string("ros2msg"), &0u32.to_le_bytes()]
            .concat()
    }

    /// Channel `id` on `topic`, CDR, schema 1 (odometry).
    pub fn channel(&mut self, id: u16, topic: &str) {
        self.channel_of(id, topic, 1);
    }

    /// Channel `id` on `topic`, CDR, schema `schema` (0: none).
    pub fn channel_of(&mut self, id: u16, topic: &str, schema: u16) {
        let body = [
            &id.to_le_bytes()[..],
            &schema.to_le_bytes(),
            &string(topic),
            &string("cdr"),
            &0u32.to_le_bytes(),
        ]
        .concat();
        let r = record(0x04, &body);
        self.bytes.extend_from_slice(&r);
        self.channels.push(r);
    }

    /// A chunk of `uncompressed` bytes of records, stored as `data` in `compression` (`""`,
    /// `zstd`, `lz4`), holding `messages` messages from `start_ns` to `end_ns`; its CRC is 0
    /// (none). Returns its offset.
    pub fn chunk(
        &mut self,
        (start_ns, end_ns, messages): (u64, u64, u64),
        compression: &'static str,
        uncompressed: usize,
        data: &[u8],
    ) -> u64 {
        let body = [
            &start_ns.to_le_bytes()[..],
            &end_ns.to_le_bytes(),
            &(uncompressed as u64).to_le_bytes(),
            &0u32.to_le_bytes(),
            &string(compression),
            &(data.len() as u64).to_le_bytes(),
            data,
        ]
        .concat();
        let offset = self.bytes.len() as u64;
        let r = record(0x06, &body);
        self.bytes.extend_from_slice(&r);
        self.chunks.push(ChunkIndex {
            start_ns,
            end_ns,
            offset,
            length: r.len() as u64,
            compression,
            compressed: data.len() as u64,
            uncompressed: uncompressed as u64,
        });
        self.messages += messages;
        self.start_ns = self.start_ns.min(start_ns);
        self.end_ns = self.end_ns.max(end_ns);
        offset
    }

    /// An uncompressed chunk of the odometry `messages` on `channel`.
    pub fn message_chunk(&mut self, channel: u16, messages: &[Message]) -> u64 {
        let records: Vec<u8> =
            messages.iter().flat_map(|m| message_record(channel, m.t_ns, &m.data)).collect();
        let start = messages.iter().map(|m| m.t_ns).min().unwrap_or(0);
        let end = messages.iter().map(|m| m.t_ns).max().unwrap_or(0);
        self.chunk((start, end, messages.len() as u64), "", records.len(), &records)
    }

    /// The file, with every chunk index written `repeats` times in the summary.
    pub fn finish(mut self, repeats: usize) -> Vec<u8> {
        self.bytes.extend(record(0x0f, &0u32.to_le_bytes()));
        let summary_start = self.bytes.len() as u64;
        self.bytes.extend(record(0x03, &Self::schema()));
        for c in &self.channels {
            self.bytes.extend_from_slice(c);
        }
        for c in &self.chunks {
            let body = [
                &c.start_ns.to_le_bytes()[..],
                &c.end_ns.to_le_bytes(),
                &c.offset.to_le_bytes(),
                &c.length.to_le_bytes(),
                &0u32.to_le_bytes(),
                &0u64.to_le_bytes(),
                &string(c.compression),
                &c.compressed.to_le_bytes(),
                &c.uncompressed.to_le_bytes(),
            ]
            .concat();
            let r = record(0x08, &body);
            for _ in 0..repeats {
                self.bytes.extend_from_slice(&r);
            }
        }
        let stats = [
            &self.messages.to_le_bytes()[..],
            &1u16.to_le_bytes(),
            &(self.channels.len() as u32).to_le_bytes(),
            &0u32.to_le_bytes(),
            &0u32.to_le_bytes(),
            &(self.chunks.len() as u32).to_le_bytes(),
            &self.start_ns.min(self.end_ns).to_le_bytes(),
            &self.end_ns.to_le_bytes(),
            &0u32.to_le_bytes(),
        ]
        .concat();
        self.bytes.extend(record(0x0b, &stats));
        let footer = [&summary_start.to_le_bytes()[..], &0u64.to_le_bytes(), &0u32.to_le_bytes()].concat();
        self.bytes.extend(record(0x02, &footer));
        self.bytes.extend_from_slice(MAGIC);
        self.bytes
    }
}

impl Default for Mcap {
    fn default() -> Self {
        Self::new()
    }
}

/// `n` odometry messages at 1 Hz from `t0_ns`, driving at 0.5 m/s.
pub fn drive(topic: &str, t0_ns: u64, n: u64) -> Vec<Message> {
    (0..n).map(|i| odom_cdr(topic, t0_ns + i * 1_000_000_000, 0.5 * i as f64)).collect()
}

fn write(path: PathBuf, bytes: &[u8]) -> PathBuf {
    std::fs::write(&path, bytes).expect("write a hostile file");
    path
}

/// `chunks` zstd chunks of `size` bytes each, each holding one odometry message (a second
/// apart) and a filler record: 16 chunks of 256 MiB take 134 KB.
pub fn mcap_large_chunks(dir: &Path, chunks: usize, size: usize) -> PathBuf {
    let mut m = Mcap::new();
    m.channel(1, ODOM);
    for i in 0..chunks as u64 {
        let msg = odom_cdr(ODOM, T0_NS + i * 1_000_000_000, 0.5 * i as f64);
        let mut prefix = message_record(1, msg.t_ns, &msg.data);
        prefix.extend(filler_header(size - prefix.len() - 9));
        m.chunk((msg.t_ns, msg.t_ns, 1), "zstd", size, &zstd_zeros(&prefix, size));
    }
    write(dir.join("large_chunks.mcap"), &m.finish(1))
}

/// One zstd chunk of `size` bytes (20 s of odometry and a filler) whose chunk index entry is
/// written `repeats` times.
pub fn mcap_repeated_chunk(dir: &Path, size: usize, repeats: usize) -> PathBuf {
    let mut m = Mcap::new();
    m.channel(1, ODOM);
    let msgs = drive(ODOM, T0_NS, 20);
    let mut prefix: Vec<u8> = msgs.iter().flat_map(|msg| message_record(1, msg.t_ns, &msg.data)).collect();
    prefix.extend(filler_header(size - prefix.len() - 9));
    let span = (T0_NS, msgs.last().map_or(T0_NS, |x| x.t_ns), msgs.len() as u64);
    m.chunk(span, "zstd", size, &zstd_zeros(&prefix, size));
    write(dir.join("repeated_chunk.mcap"), &m.finish(repeats))
}

/// `channels` channels (ids 1 to `channels`), channel 1 the odometry with 20 s of messages, the
/// others without a schema.
pub fn mcap_many_channels(dir: &Path, channels: u16) -> PathBuf {
    let mut m = Mcap::new();
    m.channel(1, ODOM);
    for id in 2..=channels {
        m.channel_of(id, &format!("/topic_{id}"), 0);
    }
    m.message_chunk(1, &drive(ODOM, T0_NS, 20));
    write(dir.join("many_channels.mcap"), &m.finish(1))
}

/// 20 s of odometry whose log times end half a second before `u64::MAX` ns.
pub fn mcap_times_near_max(dir: &Path) -> PathBuf {
    let mut m = Mcap::new();
    m.channel(1, ODOM);
    m.message_chunk(1, &drive(ODOM, u64::MAX - 19_500_000_000, 20));
    write(dir.join("times_near_max.mcap"), &m.finish(1))
}

/// An MCAP of 20 s of odometry on `topic`, named `name` (any bytes a file name can hold).
pub fn mcap_named(dir: &Path, name: &str, topic: &str) -> PathBuf {
    let mut m = Mcap::new();
    m.channel(1, topic);
    m.message_chunk(1, &drive(topic, T0_NS, 20));
    write(dir.join(name), &m.finish(1))
}

// ---- ROS 1 bags ----

/// lz4 of `prefix` and zeros, `total` bytes in all, compressed a MiB at a time.
fn lz4_zeros(prefix: &[u8], total: usize) -> Vec<u8> {
    let mut e = lz4::EncoderBuilder::new().level(1).build(Vec::new()).expect("lz4 encoder");
    e.write_all(prefix).expect("lz4");
    let zeros = vec![0u8; MIB];
    let mut left = total - prefix.len();
    while left > 0 {
        let n = left.min(MIB);
        e.write_all(&zeros[..n]).expect("lz4");
        left -= n;
    }
    let (out, result) = e.finish();
    result.expect("lz4 finish");
    out
}

/// One lz4 chunk of a bag written by [`bag_lz4`]: odometry messages (connection 0) at
/// `odom_ns`, then a filler message on connection `filler_conn` (1 is `/camera`, 0 the odometry
/// itself) at the first of those times whose payload brings the chunk to `size` bytes
/// decompressed; `infos` chunk infos name it in the index.
pub struct BagChunk {
    pub size: usize,
    pub odom_ns: Vec<u64>,
    pub filler_conn: u32,
    pub infos: usize,
}

/// A closed bag of lz4 `chunks` (see [`BagChunk`]), named `name`.
pub fn bag_lz4(dir: &Path, name: &str, chunks: &[BagChunk]) -> PathBuf {
    let connections = [
        Connection::new(0, ODOM, "nav_msgs/Odometry", Schema::Placeholder("")),
        Connection::new(1, "/camera", "sensor_msgs/Image", Schema::Placeholder("")),
    ];
    let op = |o: u8| [o];
    let connection_record = |c: &Connection| {
        let data = bag_kit::fields(&[
            ("topic", c.topic.as_bytes()),
            ("type", c.type_name.as_bytes()),
            ("md5sum", c.md5sum.as_bytes()),
            ("message_definition", c.definition.as_bytes()),
        ]);
        bag_kit::record(
            &[("op", &op(0x07)), ("conn", &c.id.to_le_bytes()), ("topic", c.topic.as_bytes())],
            &data,
        )
    };
    let message = |conn: u32, t: u64, data: &[u8]| {
        bag_kit::record(
            &[("op", &op(0x02)), ("conn", &conn.to_le_bytes()), ("time", &bag_kit::time(t))],
            data,
        )
    };
    let start = (bag_kit::MAGIC.len() + 4096) as u64;
    let mut body = Vec::new();
    let mut infos = Vec::new();
    for (k, c) in chunks.iter().enumerate() {
        let mut inner: Vec<u8> =
            if k == 0 { connections.iter().flat_map(connection_record).collect() } else { Vec::new() };
        for (i, &t) in c.odom_ns.iter().enumerate() {
            inner.extend(message(0, t, &odom_ros1(t, 0.5 * i as f64).data));
        }
        // The filler's payload runs to the chunk's end, given to the compressor as zeros.
        let first = c.odom_ns.first().copied().unwrap_or(T0_NS);
        let mut filler = message(c.filler_conn, first, &[]);
        let payload = c.size - inner.len() - filler.len();
        let data_len_at = filler.len() - 4;
        filler[data_len_at..].copy_from_slice(&(payload as u32).to_le_bytes());
        inner.extend(filler);
        let pos = start + body.len() as u64;
        body.extend(bag_kit::record(
            &[("op", &op(0x05)), ("compression", b"lz4"), ("size", &(c.size as u32).to_le_bytes())],
            &lz4_zeros(&inner, c.size),
        ));
        let end = c.odom_ns.iter().copied().max().unwrap_or(first);
        let odom = c.odom_ns.len() as u32 + u32::from(c.filler_conn == 0);
        let mut counts = [0u32.to_le_bytes(), odom.to_le_bytes()].concat();
        if c.filler_conn == 1 {
            counts.extend([1u32.to_le_bytes(), 1u32.to_le_bytes()].concat());
        }
        let info = bag_kit::record(
            &[
                ("op", &op(0x06)),
                ("ver", &1u32.to_le_bytes()),
                ("chunk_pos", &pos.to_le_bytes()),
                ("start_time", &bag_kit::time(first)),
                ("end_time", &bag_kit::time(end)),
                ("count", &((counts.len() / 8) as u32).to_le_bytes()),
            ],
            &counts,
        );
        infos.extend(std::iter::repeat_n(info, c.infos));
    }
    let index_pos = start + body.len() as u64;
    let header = bag_kit::fields(&[
        ("op", &op(0x03)),
        ("index_pos", &index_pos.to_le_bytes()),
        ("conn_count", &2u32.to_le_bytes()),
        ("chunk_count", &(infos.len() as u32).to_le_bytes()),
    ]);
    let mut out = bag_kit::MAGIC.to_vec();
    let pad = vec![b' '; 4096 - header.len() - 8];
    out.extend_from_slice(&(header.len() as u32).to_le_bytes());
    out.extend_from_slice(&header);
    out.extend_from_slice(&(pad.len() as u32).to_le_bytes());
    out.extend_from_slice(&pad);
    out.extend(body);
    for c in &connections {
        out.extend(connection_record(c));
    }
    for info in infos {
        out.extend(info);
    }
    write(dir.join(name), &out)
}

/// A closed bag whose index holds `infos` chunk infos for its one lz4 chunk of `size` bytes
/// decompressed: 20 s of odometry and a filler message on `/camera`. 40 infos for a 256 MiB
/// chunk take 1.1 MB.
pub fn bag_repeated_chunk_infos(dir: &Path, size: usize, infos: usize) -> PathBuf {
    let odom_ns = (0..20).map(|i| T0_NS + i * 1_000_000_000).collect();
    bag_lz4(dir, "repeated_chunk_infos.bag", &[BagChunk { size, odom_ns, filler_conn: 1, infos }])
}

/// A closed bag of `chunks` lz4 chunks of `size` bytes each, whose times overlap (each starts
/// 5 s after the one before and lasts 10 s), each filled with an odometry message of its size:
/// more than the read may hold at once.
pub fn bag_overlapping_chunks(dir: &Path, chunks: usize, size: usize) -> PathBuf {
    let list: Vec<BagChunk> = (0..chunks as u64)
        .map(|k| BagChunk {
            size,
            odom_ns: (0..10).map(|i| T0_NS + (5 * k + i) * 1_000_000_000).collect(),
            filler_conn: 0,
            infos: 1,
        })
        .collect();
    bag_lz4(dir, "overlapping_chunks.bag", &list)
}

/// A closed bag of `connections` connections, connection 0 the odometry with 20 s of messages.
pub fn bag_many_connections(dir: &Path, connections: u32) -> PathBuf {
    let conns: Vec<Connection> = (0..connections)
        .map(|id| {
            let topic = if id == 0 { ODOM.to_owned() } else { format!("/topic_{id}") };
            Connection::new(id, &topic, "nav_msgs/Odometry", Schema::Placeholder(""))
        })
        .collect();
    let records: Vec<(u32, u64, Vec<u8>)> = (0..20)
        .map(|i| (0, T0_NS + i * 1_000_000_000, odom_ros1(T0_NS + i * 1_000_000_000, 0.5 * i as f64).data))
        .collect();
    let bytes = bag_kit::write(&conns, &records, &bag_kit::Options::new("none", 1000)).expect("bag");
    write(dir.join("many_connections.bag"), &bytes)
}

// ---- rosbag2 SQLite ----

/// A `.db3` of `topics` topics (ids from 1; topic 1 the odometry, with 20 s of messages), in
/// Humble's tables.
pub fn db3_many_topics(dir: &Path, topics: u32) -> PathBuf {
    let path = dir.join(format!("topics_{topics}.db3"));
    let mut conn = rusqlite::Connection::open(&path).expect("sqlite");
    conn.execute_batch(
        "CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL,
           serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL);
         CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL, timestamp INTEGER NOT NULL,
           data BLOB NOT NULL);
         CREATE INDEX timestamp_idx ON messages (timestamp ASC);",
    )
    .expect("tables");
    let tx = conn.transaction().expect("transaction");
    {
        let mut topic = tx
            .prepare("INSERT INTO topics VALUES (?1, ?2, 'nav_msgs/msg/Odometry', 'cdr', '')")
            .expect("sql");
        for id in 1..=topics {
            let name = if id == 1 { ODOM.to_owned() } else { format!("/topic_{id}") };
            topic.execute((id, name)).expect("topic");
        }
        let mut message =
            tx.prepare("INSERT INTO messages (topic_id, timestamp, data) VALUES (1, ?1, ?2)").expect("sql");
        for m in drive(ODOM, T0_NS, 20) {
            message.execute((m.t_ns as i64, m.data)).expect("message");
        }
    }
    tx.commit().expect("commit");
    path
}

/// A rosbag2 directory of one file-compressed `.db3.zstd`, which its `metadata.yaml` lists
/// `times` times under several spellings.
pub fn db3_zstd_listed(dir: &Path, times: usize) -> PathBuf {
    use robot_vitals::testkit::db3::{Compression, Options, write_dir};
    let bag = dir.join("listed");
    let options = Options { compression: Compression::File, ..Options::default() };
    // Enough messages for a copy of some size: 20 s of odometry at 50 Hz.
    let msgs: Vec<Message> =
        (0..1000).map(|i| odom_cdr(ODOM, T0_NS + i * 20_000_000, 0.01 * i as f64)).collect();
    write_dir(&bag, &[msgs], &options).expect("rosbag2 directory");
    let spellings = ["listed_0.db3.zstd", "./listed_0.db3.zstd", "././listed_0.db3.zstd"];
    let mut yaml = String::from(
        "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: sqlite3\n  compression_format: zstd\n  \
         compression_mode: FILE\n  relative_file_paths:\n",
    );
    for i in 0..times {
        yaml += &format!("    - {}\n", spellings[i % spellings.len()]);
    }
    std::fs::write(bag.join("metadata.yaml"), yaml).expect("metadata.yaml");
    bag
}

/// A rosbag2 directory (MCAP storage) whose `metadata.yaml` lists `listed`.
pub fn rosbag2_listing(dir: &Path, name: &str, listed: &str) -> PathBuf {
    let bag = dir.join(name);
    std::fs::create_dir_all(&bag).expect("bag directory");
    mcap_named(&bag, "bag_0.mcap", ODOM);
    let yaml = format!(
        "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: mcap\n  relative_file_paths:\n    - {}\n",
        robot_vitals::profile::yaml_string(listed)
    );
    std::fs::write(bag.join("metadata.yaml"), yaml).expect("metadata.yaml");
    bag
}

// ---- the file system ----

/// A FIFO at `path` (Unix).
#[cfg(unix)]
pub fn fifo(path: &Path) -> PathBuf {
    let c = std::ffi::CString::new(path.as_os_str().as_encoded_bytes()).expect("no NUL in the path");
    // SAFETY: a valid NUL-terminated path; mkfifo only creates the file.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0, "mkfifo {}", path.display());
    path.to_owned()
}

/// An experiment directory holding one recording and two symbolic links to itself (Unix).
#[cfg(unix)]
pub fn symlink_loops(dir: &Path) -> PathBuf {
    let exp = dir.join("loops");
    std::fs::create_dir_all(&exp).expect("directory");
    mcap_named(&exp, "run.mcap", ODOM);
    std::os::unix::fs::symlink(".", exp.join("a")).expect("symlink");
    std::os::unix::fs::symlink(".", exp.join("b")).expect("symlink");
    exp
}

/// A shards' directory with one partition named `shard=0-of-4000000000`.
pub fn huge_partition(dir: &Path) -> PathBuf {
    let results = dir.join("results");
    let partition = results.join("recordings").join("shard=0-of-4000000000");
    std::fs::create_dir_all(&partition).expect("directory");
    std::fs::write(partition.join("part-0.parquet"), b"").expect("file");
    results
}

/// A manifest of `lines` distinct lines, naming recordings that are not there.
pub fn manifest(dir: &Path, lines: usize) -> PathBuf {
    let text: String = (0..lines).map(|i| format!("missing/run_{i}.mcap\n")).collect();
    write(dir.join("fleet.txt"), text.as_bytes())
}

/// The husky profile with `sampling.rate_hz: 1e-300`.
pub fn profile_rate(dir: &Path) -> PathBuf {
    let text = robot_vitals::profile::BUILT_IN[0].1.replacen("rate_hz: 1.0", "rate_hz: 1.0e-300", 1);
    assert!(text.contains("1.0e-300"));
    write(dir.join("slow.yaml"), text.as_bytes())
}

/// 20 s of odometry and, at 5, 10 and 15 s, a LaserScan of `beams` beams (ranges 1–6 m in a
/// repeating pattern, so that the file compresses): what a profile's largest image and a
/// sensor claiming millions of beams make of the laser vital.
pub fn mcap_huge_scans(dir: &Path, beams: usize) -> PathBuf {
    let mut msgs = drive(ODOM, T0_NS, 20);
    for s in [5u64, 10, 15] {
        let t = T0_NS + s * 1_000_000_000;
        let ranges: Vec<f32> = (0..beams).map(|i| 1.0 + (i % 100) as f32 * 0.05).collect();
        let scan = build::scan(Cdr::header(t, 0), std::f32::consts::PI, ranges);
        msgs.push(Cdr::message("/front/scan", RosType::LaserScan, t, &scan));
    }
    msgs.sort_by_key(|m| m.t_ns);
    let path = dir.join("huge_scans.mcap");
    let options = mcap::WriteOptions::new().compression(Some(mcap::Compression::Zstd));
    robot_vitals::testkit::mcap::write_file(
        &path,
        options,
        robot_vitals::recording::Encoding::Cdr,
        Schema::Real,
        &msgs,
    )
    .expect("write the huge scans");
    path
}

/// The husky profile with the laser vital's Cartesian image at its largest (`image_size_px:
/// 10000`).
pub fn profile_largest_image(dir: &Path) -> PathBuf {
    let text = robot_vitals::profile::BUILT_IN[0]
        .1
        .replacen("range_image: true ", "range_image: false", 1)
        .replacen("image_size_px: 600 ", "image_size_px: 10000 ", 1);
    assert!(text.contains("range_image: false") && text.contains("image_size_px: 10000"), "{text}");
    write(dir.join("largest_image.yaml"), text.as_bytes())
}
