//! The bag reader against bags the test writer makes: every compression, unclosed and
//! truncated bags, damaged chunks and records, and the `rosbag` crate as a second reader.

use super::*;
use crate::testkit::Schema;
use crate::testkit::bag::{Connection, write};

/// One message to write: connection, record time, payload.
type Message = (u32, u64, Vec<u8>);

/// The layouts these tests write: a compression, messages per chunk, with or without the index.
struct Options {
    compression: &'static str,
    per_chunk: usize,
    index: bool,
}

/// A bag of `msgs` on `connections`, written by the test kit's writer.
fn bag(connections: &[(u32, &str, &str)], msgs: &[Message], o: &Options) -> Vec<u8> {
    let connections: Vec<Connection> = connections
        .iter()
        .map(|(id, topic, ty)| Connection::new(*id, topic, ty, Schema::Placeholder("# test")))
        .collect();
    let options = crate::testkit::bag::Options {
        index: o.index,
        ..crate::testkit::bag::Options::new(o.compression, o.per_chunk)
    };
    write(&connections, msgs, &options).expect("write a bag")
}

const CONNECTIONS: [(u32, &str, &str); 2] =
    [(0, "/odom", "nav_msgs/Odometry"), (1, "/imu/data", "sensor_msgs/Imu")];

/// Messages alternating between the two connections, 10 ms apart, payload naming its index.
fn messages(n: usize) -> Vec<Message> {
    (0..n)
        .map(|i| ((i % 2) as u32, 1_000_000_000 + i as u64 * 10_000_000, format!("payload {i}").into_bytes()))
        .collect()
}

fn options(compression: &'static str) -> Options {
    Options { compression, per_chunk: 7, index: true }
}

fn file_with(bytes: &[u8]) -> tempfile::NamedTempFile {
    let mut f = tempfile::Builder::new().suffix(".bag").tempfile().unwrap();
    std::io::Write::write_all(&mut f, bytes).unwrap();
    f
}

/// Everything a read delivers: (topic, log time, payload), and the outcome.
fn read_all(path: &Path, topics: &[&str]) -> (Vec<(String, u64, Vec<u8>)>, ReadOutcome) {
    let mut bag = BagRecording::open(path).unwrap();
    let mut got = Vec::new();
    let outcome =
        bag.read(topics, &mut |m| got.push((m.topic.name.clone(), m.log_time_ns, m.data.to_vec()))).unwrap();
    (got, outcome)
}

fn expected(msgs: &[Message]) -> Vec<(String, u64, Vec<u8>)> {
    let mut e: Vec<_> =
        msgs.iter().map(|(c, t, d)| (CONNECTIONS[*c as usize].1.to_owned(), *t, d.clone())).collect();
    e.sort_by_key(|m| m.1);
    e
}

#[test]
fn reads_uncompressed_bz2_and_lz4_chunks_with_their_index() {
    let msgs = messages(50);
    for compression in ["none", "bz2", "lz4"] {
        let f = file_with(&bag(&CONNECTIONS, &msgs, &options(compression)));
        let bag = BagRecording::open(f.path()).unwrap();
        let info = bag.info();
        assert_eq!(info.format, Format::Bag);
        let topics: Vec<_> = info
            .topics
            .iter()
            .map(|t| (t.name.as_str(), t.type_name.as_str(), t.encoding.as_str()))
            .collect();
        assert_eq!(
            topics,
            [("/odom", "nav_msgs/Odometry", "ros1"), ("/imu/data", "sensor_msgs/Imu", "ros1")]
        );
        assert_eq!(info.topic("odom").unwrap().message_count, Some(25));
        assert_eq!(info.topic("/imu/data").unwrap().message_count, Some(25));
        assert_eq!((info.start_ns, info.end_ns), (Some(1_000_000_000), Some(1_490_000_000)));
        assert_eq!(bag.chunks.len(), 8, "{compression}");
        let (got, outcome) = read_all(f.path(), &["/odom", "imu/data"]);
        assert_eq!(got, expected(&msgs), "{compression}");
        assert!(outcome.warnings.is_empty(), "{:?}", outcome.warnings);
        assert_eq!(outcome.messages, 50);
        // One topic, asked for without its slash.
        let (got, _) = read_all(f.path(), &["imu/data"]);
        assert_eq!(got.len(), 25);
        assert!(got.iter().all(|m| m.0 == "/imu/data"));
    }
}

#[test]
fn the_test_writer_writes_what_the_rosbag_crate_reads() {
    // An independent reader accepts what the tests write, so the tests test real bags.
    for compression in ["none", "bz2", "lz4"] {
        let f = file_with(&bag(&CONNECTIONS, &messages(20), &options(compression)));
        let crate_bag = rosbag::RosBag::new(f.path()).unwrap();
        let mut n = 0;
        for record in crate_bag.chunk_records() {
            if let rosbag::ChunkRecord::Chunk(chunk) = record.unwrap() {
                for m in chunk.messages() {
                    if let rosbag::MessageRecord::MessageData(_) = m.unwrap() {
                        n += 1;
                    }
                }
            }
        }
        assert_eq!(n, 20, "{compression}");
        let infos =
            crate_bag.index_records().filter(|r| matches!(r, Ok(rosbag::IndexRecord::ChunkInfo(_)))).count();
        assert_eq!(infos, 3);
    }
}

#[test]
fn messages_out_of_order_within_and_across_chunks_are_merged_into_log_time_order() {
    // Times shuffled so that every chunk's range overlaps the next ones'.
    let mut msgs = messages(60);
    for (i, m) in msgs.iter_mut().enumerate() {
        m.1 = 1_000_000_000 + ((i * 37) % 60) as u64 * 10_000_000;
    }
    let f = file_with(&bag(&CONNECTIONS, &msgs, &Options { compression: "lz4", per_chunk: 9, index: true }));
    let (got, outcome) = read_all(f.path(), &["/odom", "/imu/data"]);
    assert!(outcome.warnings.is_empty());
    assert_eq!(got, expected(&msgs));
}

#[test]
fn an_unclosed_bag_is_walked_chunk_by_chunk_with_a_warning() {
    let msgs = messages(30);
    let f = file_with(&bag(&CONNECTIONS, &msgs, &Options { compression: "bz2", per_chunk: 4, index: false }));
    let bag = BagRecording::open(f.path()).unwrap();
    assert_eq!(bag.info().topic("/odom").unwrap().message_count, Some(15));
    assert_eq!(bag.info().end_ns, Some(1_290_000_000));
    let (got, outcome) = read_all(f.path(), &["/odom", "/imu/data"]);
    assert_eq!(got, expected(&msgs));
    assert_eq!(outcome.warnings.len(), 1);
    assert!(outcome.warnings[0].message.contains("not closed"), "{}", outcome.warnings[0]);
}

#[test]
fn every_truncation_is_a_clean_error_or_a_warned_subset() {
    let msgs = messages(24);
    let full_expected = expected(&msgs);
    for compression in ["none", "lz4", "bz2"] {
        let bytes = bag(&CONNECTIONS, &msgs, &Options { compression, per_chunk: 5, index: true });
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("cut.bag");
        let first_chunk = MAGIC.len() + 4 + 4096;
        // The header's padding at a stride; then every cut of the uncompressed bag, and every
        // third of the compressed ones (a compressed chunk cut anywhere fails alike).
        let stride = if compression == "none" { 1 } else { 3 };
        let cuts = (0..first_chunk).step_by(61).chain((first_chunk..bytes.len()).step_by(stride));
        for cut in cuts {
            std::fs::write(&path, &bytes[..cut]).unwrap();
            let mut bag = match BagRecording::open(&path) {
                Ok(bag) => bag,
                Err(RecordingError::Corrupt { .. } | RecordingError::NotARecording { .. }) => continue,
                Err(e) => panic!("{compression} cut {cut}: {e}"),
            };
            let mut got = Vec::new();
            let outcome = bag
                .read(&["/odom", "/imu/data"], &mut |m| {
                    got.push((m.topic.name.clone(), m.log_time_ns, m.data.to_vec()))
                })
                .unwrap();
            assert!(!outcome.warnings.is_empty(), "{compression} cut {cut}: no warning");
            assert!(got.iter().all(|m| full_expected.contains(m)), "{compression} cut {cut}");
            assert!(got.is_sorted_by_key(|m| m.1), "{compression} cut {cut}");
        }
        // Cut inside the last chunk's data: the chunks before it are whole, and an uncompressed
        // chunk gives the messages that are there.
        let last_size = *find_all(&bytes, b"size=").last().unwrap();
        // Past the chunk header (`size=`, its value, the data length) by one message and a bit.
        std::fs::write(&path, &bytes[..last_size + 5 + 4 + 4 + 70]).unwrap();
        let (got, outcome) = read_all(&path, &["/odom", "/imu/data"]);
        let whole = if compression == "none" { 21 } else { 20 };
        assert_eq!(got, full_expected[..whole], "{compression}: {:?}", outcome.warnings);
    }
}

/// Byte offsets of each occurrence of `needle` in `hay`.
fn find_all(hay: &[u8], needle: &[u8]) -> Vec<usize> {
    hay.windows(needle.len()).enumerate().filter(|(_, w)| *w == needle).map(|(i, _)| i).collect()
}

#[test]
fn a_damaged_chunk_is_skipped_with_a_warning_and_the_others_are_read() {
    let msgs = messages(40);
    let mut bytes = bag(&CONNECTIONS, &msgs, &Options { compression: "bz2", per_chunk: 10, index: true });
    // The second chunk's compressed data starts after its header's `size` field.
    let size_at = find_all(&bytes, b"size=")[1] + 5;
    for b in &mut bytes[size_at + 20..size_at + 40] {
        *b ^= 0x5a;
    }
    let f = file_with(&bytes);
    let (got, outcome) = read_all(f.path(), &["/odom", "/imu/data"]);
    assert_eq!(got.len(), 30);
    assert_eq!(outcome.warnings.len(), 1);
    let w = &outcome.warnings[0];
    assert!(w.message.contains("damaged"), "{w}");
    assert_eq!(w.time_s, Some(1.1));
}

#[test]
fn a_chunk_claiming_four_gib_is_refused_before_any_allocation() {
    let msgs = messages(20);
    for compression in ["none", "lz4"] {
        let mut bytes = bag(&CONNECTIONS, &msgs, &Options { compression, per_chunk: 10, index: true });
        let size_at = find_all(&bytes, b"size=")[0] + 5;
        bytes[size_at..size_at + 4].copy_from_slice(&u32::MAX.to_le_bytes());
        let f = file_with(&bytes);
        let (got, outcome) = read_all(f.path(), &["/odom", "/imu/data"]);
        assert_eq!(got.len(), 10, "{compression}");
        assert!(outcome.warnings[0].message.contains("claims 4294967295"), "{}", outcome.warnings[0]);
    }
}

#[test]
fn a_record_length_past_the_end_of_the_file_is_refused() {
    let msgs = messages(20);
    let mut bytes = bag(&CONNECTIONS, &msgs, &options("none"));
    // The first message's data length, inside the first (uncompressed) chunk.
    let time_at = find_all(&bytes, b"time=")[0];
    let len_at = time_at + 5 + 8;
    bytes[len_at..len_at + 4].copy_from_slice(&u32::MAX.to_le_bytes());
    let f = file_with(&bytes);
    let (got, outcome) = read_all(f.path(), &["/odom", "/imu/data"]);
    assert!(got.len() < 20 && got.len() >= 13, "{}", got.len());
    assert!(outcome.warnings.iter().any(|w| w.message.contains("damaged")), "{:?}", outcome.warnings);
}

#[test]
fn a_record_time_outside_its_chunks_indexed_range_is_skipped_with_a_warning() {
    let msgs = messages(20);
    let mut bytes = bag(&CONNECTIONS, &msgs, &options("none"));
    // The seconds of the fourth message's record time (an /imu/data one), made 136 years.
    let time_at = find_all(&bytes, b"time=")[3] + 5;
    bytes[time_at + 3] = 0xff;
    let f = file_with(&bytes);
    let (got, outcome) = read_all(f.path(), &["/odom", "/imu/data"]);
    let mut want = expected(&msgs);
    want.remove(3);
    assert_eq!(got, want);
    assert_eq!(outcome.warnings.len(), 1, "{:?}", outcome.warnings);
    let w = &outcome.warnings[0];
    assert_eq!(w.topic.as_deref(), Some("/imu/data"));
    assert!(w.message.contains("outside the chunk's indexed range"), "{w}");
}

#[test]
fn not_a_bag_and_a_bag_without_a_header_are_errors() {
    let f = file_with(b"#ROSBAG V1.2\n");
    assert!(matches!(BagRecording::open(f.path()), Err(RecordingError::NotARecording { .. })));
    let f = file_with(MAGIC);
    assert!(matches!(BagRecording::open(f.path()), Err(RecordingError::Corrupt { .. })));
    let mut bytes = MAGIC.to_vec();
    bytes.extend(u32::MAX.to_le_bytes());
    let f = file_with(&bytes);
    assert!(matches!(BagRecording::open(f.path()), Err(RecordingError::Corrupt { .. })));
}

#[test]
fn the_real_jackal_bag_reads_as_the_rosbag_crate_reads_it() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/jackal_imu_odom.bag");
    if !path.is_file() {
        eprintln!("skipped: {} is absent", path.display());
        return;
    }
    let (ours, outcome) = read_all(&path, &["/imu/data", "/jackal_velocity_controller/odom"]);
    assert!(outcome.warnings.is_empty(), "{:?}", outcome.warnings);
    assert_eq!(ours.len(), 3061 + 3060);
    let crate_bag = rosbag::RosBag::new(&path).unwrap();
    let mut topics = HashMap::new();
    for record in crate_bag.index_records() {
        if let rosbag::IndexRecord::Connection(c) = record.unwrap() {
            topics.insert(c.id, c.topic.to_owned());
        }
    }
    let mut theirs = Vec::new();
    for record in crate_bag.chunk_records() {
        if let rosbag::ChunkRecord::Chunk(chunk) = record.unwrap() {
            for m in chunk.messages() {
                if let rosbag::MessageRecord::MessageData(m) = m.unwrap() {
                    theirs.push((topics[&m.conn_id].clone(), m.time, m.data.to_vec()));
                }
            }
        }
    }
    theirs.sort_by_key(|m| m.1);
    assert_eq!(ours, theirs);
}
