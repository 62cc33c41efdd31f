//! The SQLite reader on bags the test kit writes: both table layouts, with and without the
//! timestamp index, rows out of time order, split bags (in sequence and overlapping), both
//! compression modes; and on hostile files: truncated, not rosbag2's, a damaged page, empty,
//! missing, a payload that does not decompress, a compressed file past its bound.

use std::path::{Path, PathBuf};

use super::*;
use crate::recording::{self, find_recordings};
use crate::testkit::Message;
use crate::testkit::db3::{self as kit, Compression, Layout, Options};

const ODOM: &str = "/odometry/filtered";
const IMU: &str = "/imu/data";
const T0: u64 = 1_700_000_000_000_000_000;

/// `n` messages alternating between odometry and IMU, 10 ms apart, the payload naming its
/// index (long enough that the messages fill many pages).
fn messages(n: usize) -> Vec<Message> {
    (0..n)
        .map(|i| {
            let (topic, ty) =
                if i % 2 == 0 { (ODOM, "nav_msgs/msg/Odometry") } else { (IMU, "sensor_msgs/msg/Imu") };
            let mut data = format!("payload {i} ").into_bytes();
            data.resize(200, b'.');
            Message::new(topic, ty, T0 + i as u64 * 10_000_000, data)
        })
        .collect()
}

type Got = Vec<(String, u64, Vec<u8>)>;

/// Everything a read of `topics` delivers, and the outcome.
fn read_all(path: &Path, topics: &[&str]) -> (Got, ReadOutcome) {
    let mut rec = recording::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut got = Vec::new();
    let outcome =
        rec.read(topics, &mut |m| got.push((m.topic.name.clone(), m.log_time_ns, m.data.to_vec()))).unwrap();
    (got, outcome)
}

fn expected(messages: &[Message]) -> Got {
    let mut e: Got = messages.iter().map(|m| (m.topic.clone(), m.t_ns, m.data.clone())).collect();
    e.sort_by_key(|m| m.1);
    e
}

fn write(dir: &Path, name: &str, messages: &[Message], options: &Options) -> PathBuf {
    let path = dir.join(name);
    kit::write(&path, messages, options).expect("write a .db3");
    path
}

fn open_err(path: &Path) -> String {
    match recording::open(path) {
        Ok(_) => panic!("{} opened", path.display()),
        Err(e) => e.to_string(),
    }
}

#[test]
fn a_bare_db3_of_either_layout_reads_in_time_order_with_its_topics_counts_and_times() {
    let dir = tempfile::tempdir().unwrap();
    let msgs = messages(300);
    for layout in [Layout::Humble, Layout::Jazzy] {
        for timestamp_index in [true, false] {
            let options = Options { layout, timestamp_index, ..Options::default() };
            let path = write(dir.path(), &format!("{layout:?}_{timestamp_index}.db3"), &msgs, &options);
            let rec = recording::open(&path).unwrap();
            let info = rec.info();
            assert_eq!(info.format, Format::Db3);
            let topics: Vec<_> =
                info.topics.iter().map(|t| (t.name.as_str(), t.type_name.as_str())).collect();
            assert_eq!(topics, [(ODOM, "nav_msgs/msg/Odometry"), (IMU, "sensor_msgs/msg/Imu")]);
            assert!(info.topics.iter().all(|t| t.encoding == "cdr" && t.message_count == Some(150)));
            assert_eq!((info.start_ns, info.end_ns), (Some(T0), Some(T0 + 299 * 10_000_000)));
            assert_eq!(info.size_bytes, std::fs::metadata(&path).unwrap().len());
            let (got, outcome) = read_all(&path, &[ODOM, "imu/data"]);
            assert_eq!(got, expected(&msgs), "{layout:?}, index {timestamp_index}");
            assert!(outcome.warnings.is_empty(), "{:?}", outcome.warnings);
            assert_eq!(outcome.messages, 300);
        }
    }
}

#[test]
fn rows_written_out_of_time_order_come_out_in_timestamp_order_with_or_without_the_index() {
    let dir = tempfile::tempdir().unwrap();
    let mut msgs = messages(200);
    // Insertion order is not time order: reverse the second half, swap neighbours in the first.
    msgs[100..].reverse();
    for pair in msgs[..100].chunks_mut(2) {
        pair.swap(0, 1);
    }
    for timestamp_index in [true, false] {
        let options = Options { timestamp_index, ..Options::default() };
        let path = write(dir.path(), &format!("shuffled_{timestamp_index}.db3"), &msgs, &options);
        assert_eq!(read_all(&path, &[ODOM, IMU]).0, expected(&msgs));
    }
}

#[test]
fn only_the_topics_asked_for_are_delivered_and_nothing_is_written_beside_the_bag() {
    let dir = tempfile::tempdir().unwrap();
    let msgs = messages(100);
    let path = write(dir.path(), "bag.db3", &msgs, &Options::default());
    let before: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    let (got, _) = read_all(&path, &["imu/data"]);
    let imu: Vec<_> = msgs.iter().filter(|m| m.topic == IMU).cloned().collect();
    assert_eq!(got, expected(&imu));
    assert!(read_all(&path, &["/nothere"]).0.is_empty());
    let after: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(before, after, "no -journal, -wal or -shm next to the bag");
}

#[test]
fn a_split_bag_merges_its_files_in_timestamp_order_in_sequence_or_overlapping() {
    let dir = tempfile::tempdir().unwrap();
    let msgs = messages(301);
    let sequence = vec![msgs[..120].to_vec(), msgs[120..250].to_vec(), msgs[250..].to_vec()];
    let overlapping: Vec<Vec<Message>> =
        (0..3).map(|k| msgs.iter().skip(k).step_by(3).cloned().collect()).collect();
    for (name, files) in [("sequence", sequence), ("overlapping", overlapping)] {
        let bag = dir.path().join(name);
        kit::write_dir(&bag, &files, &Options::default()).unwrap();
        let rec = recording::open(&bag).unwrap();
        assert_eq!(rec.info().format, Format::Rosbag2Sqlite);
        assert_eq!(
            rec.info().topics.iter().map(|t| t.message_count).collect::<Vec<_>>(),
            [Some(151), Some(150)]
        );
        let (got, outcome) = read_all(&bag, &[ODOM, IMU]);
        assert_eq!(got, expected(&msgs), "{name}");
        assert!(outcome.warnings.is_empty(), "{name}: {:?}", outcome.warnings);
    }
}

#[test]
fn file_and_message_compression_read_as_the_plain_bag() {
    let dir = tempfile::tempdir().unwrap();
    let msgs = messages(200);
    let files = vec![msgs[..90].to_vec(), msgs[90..].to_vec()];
    for compression in [Compression::None, Compression::File, Compression::Message] {
        let bag = dir.path().join(format!("{compression:?}"));
        kit::write_dir(&bag, &files, &Options { compression, ..Options::default() }).unwrap();
        let (got, outcome) = read_all(&bag, &[ODOM, IMU]);
        assert_eq!(got, expected(&msgs), "{compression:?}");
        assert!(outcome.warnings.is_empty(), "{compression:?}: {:?}", outcome.warnings);
    }
    // A bare file whose own metadata table says its messages are compressed (Jazzy).
    let options = Options { layout: Layout::Jazzy, compression: Compression::Message, ..Options::default() };
    let path = write(dir.path(), "compressed_messages.db3", &msgs, &options);
    assert_eq!(read_all(&path, &[ODOM, IMU]).0, expected(&msgs));
}

#[test]
fn a_compressed_file_is_decompressed_no_further_than_its_bound() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bomb.db3.zstd");
    std::fs::write(&path, zstd::encode_all(&vec![0u8; 1 << 20][..], 19).unwrap()).unwrap();
    let err = compression::decompress_file(&path, 1000).unwrap_err().to_string();
    assert!(err.contains("bomb.db3.zstd") && err.contains("decompresses (zstd) to more than"), "{err}");
    // Cut short: named as a damaged file, not read as a short database.
    let whole = zstd::encode_all(
        &std::fs::read(write(dir.path(), "b.db3", &messages(50), &Options::default())).unwrap()[..],
        3,
    )
    .unwrap();
    std::fs::write(&path, &whole[..whole.len() / 2]).unwrap();
    let err = compression::decompress_file(&path, MAX_DECOMPRESSED_FILE_BYTES).unwrap_err().to_string();
    assert!(err.contains("corrupt recording") && err.contains("decompressing (zstd)"), "{err}");
}

#[test]
fn a_truncated_file_is_refused_naming_the_file_and_the_truncation() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "cut.db3", &messages(400), &Options::default());
    let bytes = std::fs::read(&path).unwrap();
    for cut in [bytes.len() / 2, bytes.len() / 2 / 4096 * 4096, 60] {
        std::fs::write(&path, &bytes[..cut]).unwrap();
        let err = open_err(&path);
        assert!(err.contains("cut.db3") && err.contains("truncated"), "cut at {cut}: {err}");
    }
}

#[test]
fn an_sqlite_file_with_other_tables_is_not_a_rosbag2_bag() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("other.db3");
    let conn = rusqlite::Connection::open(&path).unwrap();
    conn.execute_batch("CREATE TABLE readings(id INTEGER PRIMARY KEY, value REAL);").unwrap();
    drop(conn);
    let err = open_err(&path);
    assert!(err.contains("other.db3") && err.contains("not a rosbag2 bag: no `topics` table"), "{err}");
    let conn = rusqlite::Connection::open(&path).unwrap();
    conn.execute_batch(
        "CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT, type TEXT, serialization_format TEXT);
         CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER, stamp INTEGER, data BLOB);",
    )
    .unwrap();
    drop(conn);
    let err = open_err(&path);
    assert!(err.contains("table `messages` has no column `timestamp`"), "{err}");
}

#[test]
fn a_damaged_page_is_refused_at_open_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "damaged.db3", &messages(400), &Options::default());
    let mut bytes = std::fs::read(&path).unwrap();
    let pages = bytes.len() / 4096;
    // Every page but the first (the schema): each damaged alone must be an error or, where it
    // held no b-tree page the open pass reads (none in this file), a clean read.
    for page in [pages / 2, pages / 3, pages - 1] {
        let original = bytes.clone();
        bytes[page * 4096..(page + 1) * 4096].fill(0xA5);
        std::fs::write(&path, &bytes).unwrap();
        let err = open_err(&path);
        assert!(err.contains("damaged.db3") && err.contains("damaged or truncated"), "page {page}: {err}");
        assert!(err.contains("database disk image is malformed"), "page {page}: {err}");
        bytes = original;
    }
}

#[test]
fn empty_missing_and_foreign_files_are_refused_with_their_reason() {
    let dir = tempfile::tempdir().unwrap();
    let empty = dir.path().join("empty.db3");
    std::fs::write(&empty, b"").unwrap();
    assert!(open_err(&empty).contains("empty file"));
    // In a directory, the same files, named by the directory's listing.
    let bag = dir.path().join("bag");
    kit::write_dir(&bag, &[messages(10)], &Options::default()).unwrap();
    let yaml = std::fs::read_to_string(bag.join("metadata.yaml")).unwrap();
    std::fs::write(bag.join("metadata.yaml"), yaml.replace("bag_0.db3", "gone.db3")).unwrap();
    let err = open_err(&bag);
    assert!(err.contains("metadata.yaml lists `gone.db3`, which is not there"), "{err}");
    std::fs::write(bag.join("gone.db3"), b"").unwrap();
    assert!(open_err(&bag).contains("gone.db3: empty file"));
    std::fs::write(bag.join("gone.db3"), b"not a database at all, just text").unwrap();
    let err = open_err(&bag);
    assert!(err.contains("gone.db3") && err.contains("not an SQLite database"), "{err}");
    // Compression this reader does not take.
    std::fs::write(
        bag.join("metadata.yaml"),
        yaml.replace("compression_format: \"\"", "compression_format: lz4")
            .replace("compression_mode: \"\"", "compression_mode: FILE"),
    )
    .unwrap();
    assert!(open_err(&bag).contains("compression format `lz4` is not read"));
}

#[test]
fn a_split_bag_with_one_bad_file_reads_the_others_and_says_which_was_left_out() {
    let dir = tempfile::tempdir().unwrap();
    let msgs = messages(100);
    let bag = dir.path().join("bag");
    kit::write_dir(&bag, &[msgs[..50].to_vec(), msgs[50..].to_vec()], &Options::default()).unwrap();
    let second = bag.join("bag_1.db3");
    let bytes = std::fs::read(&second).unwrap();
    std::fs::write(&second, &bytes[..bytes.len() / 2]).unwrap();
    let (got, outcome) = read_all(&bag, &[ODOM, IMU]);
    assert_eq!(got, expected(&msgs[..50]));
    assert_eq!(outcome.warnings.len(), 1, "{:?}", outcome.warnings);
    let w = outcome.warnings[0].to_string();
    assert!(w.contains("not read") && w.contains("bag_1.db3") && w.contains("truncated"), "{w}");
}

#[test]
fn a_payload_that_does_not_decompress_is_skipped_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let msgs = messages(20);
    let bag = dir.path().join("bag");
    kit::write_dir(
        &bag,
        std::slice::from_ref(&msgs),
        &Options { compression: Compression::Message, ..Options::default() },
    )
    .unwrap();
    let conn = rusqlite::Connection::open(bag.join("bag_0.db3")).unwrap();
    conn.execute("UPDATE messages SET data = x'00010000' WHERE id = 5", []).unwrap();
    drop(conn);
    let (got, outcome) = read_all(&bag, &[ODOM, IMU]);
    let mut want = expected(&msgs);
    want.remove(4);
    assert_eq!(got, want);
    let w: Vec<String> = outcome.warnings.iter().map(ToString::to_string).collect();
    assert!(
        w.len() == 1 && w[0].contains("1 message(s) skipped") && w[0].contains("not a zstd frame"),
        "{w:?}"
    );
}

#[test]
fn find_recordings_finds_bare_db3_files_and_sqlite_rosbag2_directories() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "a.db3", &messages(4), &Options::default());
    kit::write_dir(&dir.path().join("runs/b"), &[messages(4), messages(4)], &Options::default()).unwrap();
    let found = find_recordings(dir.path());
    assert_eq!(found, [dir.path().join("a.db3"), dir.path().join("runs/b")]);
    // A directory of .db3 files without metadata.yaml is taken as its files, sorted.
    let loose = dir.path().join("loose");
    std::fs::create_dir(&loose).unwrap();
    write(&loose, "x_1.db3", &messages(6)[3..], &Options::default());
    write(&loose, "x_0.db3", &messages(6)[..3], &Options::default());
    assert_eq!(read_all(&loose, &[ODOM, IMU]).0, expected(&messages(6)));
}

#[test]
fn an_mcap_rosbag2_directory_is_still_read_by_the_mcap_reader() {
    let dir = tempfile::tempdir().unwrap();
    let bag = dir.path().join("bag");
    std::fs::create_dir(&bag).unwrap();
    let msgs = messages(30);
    crate::testkit::mcap::write_file(
        &bag.join("bag_0.mcap"),
        ::mcap::WriteOptions::new(),
        crate::recording::Encoding::Cdr,
        crate::testkit::Schema::Placeholder(""),
        &msgs,
    )
    .unwrap();
    std::fs::write(
        bag.join("metadata.yaml"),
        "rosbag2_bagfile_information:\n  storage_identifier: mcap\n  relative_file_paths: [bag_0.mcap]\n",
    )
    .unwrap();
    let rec = recording::open(&bag).unwrap();
    assert_eq!(rec.info().format, Format::Rosbag2);
    assert_eq!(read_all(&bag, &[ODOM, IMU]).0, expected(&msgs));
}
