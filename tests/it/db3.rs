//! rosbag2 SQLite bags (`.db3`) read as any recording: a simulated run written as MCAP, then
//! as `.db3` (a bare file, a split rosbag2 directory, and both of rosbag2's compression modes),
//! gives the identical analysis (every vital's signal, event and P, P(suffering), the health),
//! whether the test kit wrote the `.db3` or the `rosbags` library converted the MCAP (the
//! second skips, saying so, without Python and rosbags). The real Jackal run converted by
//! `rosbags` reads as the same messages as its MCAP. Hostile files (truncated, not rosbag2's,
//! a damaged page, empty, a listed file missing) are errors naming the file and what is
//! wrong, through the library and the binary; `inspect` and `batch` take `.db3` bags.

use crate::common;
use crate::common::husky;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{assert_same_series, run};
use robot_vitals::analysis::{Analysis, analyze_file};
use robot_vitals::recording::{self, Format};
use robot_vitals::sim::{self, Scenario, SimConfig};
use robot_vitals::testkit::Message;
use robot_vitals::testkit::db3::{self as kit, Compression, Layout, Options};

fn analyse(path: &Path) -> Analysis {
    analyze_file(path, &husky(), &mut |_| {}).unwrap_or_else(|e| panic!("{}: {e}", path.display())).1
}

/// A simulated Husky held still from 10 s to 25 s (every vital has something to say), as MCAP.
fn simulated(dir: &Path) -> PathBuf {
    let path = dir.join("stuck.mcap");
    let config = SimConfig::for_scenario("stuck".parse::<Scenario>().expect("scenario"));
    sim::simulate(&config, &path).expect("simulate");
    path
}

/// Every message of `path`, in the order read: topic, log time, payload.
fn messages(path: &Path) -> Vec<Message> {
    let mut rec = recording::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let topics: Vec<String> = rec.info().topics.iter().map(|t| t.name.clone()).collect();
    let topics: Vec<&str> = topics.iter().map(String::as_str).collect();
    let mut out = Vec::new();
    let outcome = rec
        .read(&topics, &mut |m| {
            out.push(Message::new(&m.topic.name, &m.topic.type_name, m.log_time_ns, m.data.to_vec()))
        })
        .expect("read");
    assert!(outcome.warnings.is_empty(), "{}: {:?}", path.display(), outcome.warnings);
    out
}

/// The analysis of `other` is the analysis of `first`, to the bit.
fn assert_identical(first: &Analysis, other: &Analysis, name: &str) {
    assert_eq!(first.len(), other.len(), "{name}: ticks");
    assert_same_series(first, other, name, &|_| 0.0);
}

#[test]
fn a_simulated_run_written_as_db3_by_the_test_kit_analyses_as_its_mcap() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mcap = simulated(dir.path());
    let reference = analyse(&mcap);
    assert!(reference.len() > 20, "{} ticks", reference.len());
    let msgs = messages(&mcap);
    let third = msgs.len() / 3;
    let in_sequence =
        vec![msgs[..third].to_vec(), msgs[third..2 * third].to_vec(), msgs[2 * third..].to_vec()];
    let alternating: Vec<Vec<Message>> =
        (0..2).map(|k| msgs.iter().skip(k).step_by(2).cloned().collect()).collect();

    let bare = dir.path().join("stuck.db3");
    kit::write(&bare, &msgs, &Options { layout: Layout::Jazzy, ..Options::default() }).expect("write .db3");
    let mut variants = vec![("bare .db3".to_owned(), bare)];
    for (name, files, compression) in [
        ("whole", vec![msgs.clone()], Compression::None),
        ("split_in_sequence", in_sequence.clone(), Compression::None),
        ("split_alternating", alternating, Compression::None),
        ("file_compressed", in_sequence.clone(), Compression::File),
        ("message_compressed", in_sequence, Compression::Message),
    ] {
        let bag = dir.path().join(name);
        kit::write_dir(&bag, &files, &Options { compression, ..Options::default() }).expect("write bag");
        variants.push((name.to_owned(), bag));
    }
    for (name, path) in &variants {
        let (info, analysis) =
            analyze_file(path, &husky(), &mut |_| {}).unwrap_or_else(|e| panic!("{name}: {e}"));
        let expected = if name == "bare .db3" { Format::Db3 } else { Format::Rosbag2Sqlite };
        assert_eq!(info.format, expected, "{name}");
        assert_identical(&reference, &analysis, name);
    }
}

// ---- the rosbags library ----

/// The Python that has `rosbags` (`ROBOT_VITALS_PYTHON`, else `python3` on the PATH, which
/// `.ci/run` puts its virtual environment first on), or `None`, said on stderr.
fn python_with_rosbags() -> Option<std::ffi::OsString> {
    let python = std::env::var_os("ROBOT_VITALS_PYTHON").unwrap_or_else(|| "python3".into());
    match Command::new(&python).args(["-c", "import rosbags.rosbag2"]).output() {
        Ok(out) if out.status.success() => Some(python),
        _ => {
            robot_vitals::testkit::missing_tool(&format!(
                "no Python with the rosbags library ({}; pip install rosbags)",
                python.to_string_lossy()
            ));
            None
        }
    }
}

/// Converts the recording at `src` (an MCAP file or a rosbag2 directory) to a rosbag2 SQLite
/// directory at `dst` with the rosbags library, compressed as `mode` says (`none`, `file`,
/// `message`).
const CONVERT: &str = r#"
import sys
from pathlib import Path
from rosbags.rosbag2 import CompressionFormat, CompressionMode, Reader, StoragePlugin, Writer

src, dst, mode = Path(sys.argv[1]), Path(sys.argv[2]), sys.argv[3]
writer = Writer(dst, version=8, storage_plugin=StoragePlugin.SQLITE3)
if mode != 'none':
    writer.set_compression(CompressionMode[mode.upper()], CompressionFormat.ZSTD)
with Reader(src) as reader, writer:
    connections = {}
    for c in reader.connections:
        connections[c.id] = writer.add_connection(
            c.topic, c.msgtype, msgdef=c.msgdef.data, rihs01=c.digest or 'RIHS01_' + '0' * 64)
    for c, t, data in reader.messages():
        writer.write(connections[c.id], t, data)
"#;

fn rosbags_convert(python: &std::ffi::OsStr, src: &Path, dst: &Path, mode: &str) {
    let out =
        Command::new(python).args(["-c", CONVERT]).arg(src).arg(dst).arg(mode).output().expect("run python");
    assert!(
        out.status.success(),
        "rosbags conversion of {} ({mode}): {}",
        src.display(),
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn a_simulated_run_converted_by_rosbags_analyses_as_its_mcap() {
    let Some(python) = python_with_rosbags() else { return };
    let dir = tempfile::tempdir().expect("tempdir");
    let mcap = simulated(dir.path());
    let reference = analyse(&mcap);
    for mode in ["none", "message", "file"] {
        let bag = dir.path().join(format!("rosbags_{mode}"));
        rosbags_convert(&python, &mcap, &bag, mode);
        let yaml = std::fs::read_to_string(bag.join("metadata.yaml")).expect("metadata.yaml");
        assert!(yaml.contains("storage_identifier: sqlite3"), "{yaml}");
        assert_identical(&reference, &analyse(&bag), &format!("rosbags {mode}"));
        // The bare file of the uncompressed bag reads alone too.
        if mode == "none" {
            let db3 = recording::find_recordings(&bag);
            assert_eq!(db3, std::slice::from_ref(&bag));
            let file = std::fs::read_dir(&bag)
                .expect("bag")
                .map(|e| e.expect("entry").path())
                .find(|p| p.extension().is_some_and(|e| e == "db3"))
                .expect("a .db3");
            assert_identical(&reference, &analyse(&file), "rosbags bare .db3");
        }
    }
}

#[test]
fn the_real_jackal_run_converted_by_rosbags_reads_as_its_mcap() {
    let jackal = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/jackal_imu_odom");
    if !jackal.join("metadata.yaml").is_file() {
        eprintln!("skipping: no {} (the shared data folder)", jackal.display());
        return;
    }
    let Some(python) = python_with_rosbags() else { return };
    let dir = tempfile::tempdir().expect("tempdir");
    let bag = dir.path().join("jackal_db3");
    rosbags_convert(&python, &jackal, &bag, "none");
    let (a, b) = (recording::open(&jackal).expect("mcap"), recording::open(&bag).expect("db3"));
    let names = |r: &dyn recording::Recording| {
        r.info()
            .topics
            .iter()
            .map(|t| (t.name.clone(), t.type_name.clone(), t.message_count))
            .collect::<Vec<_>>()
    };
    assert_eq!(names(a.as_ref()), names(b.as_ref()));
    assert_eq!((a.info().start_ns, a.info().end_ns), (b.info().start_ns, b.info().end_ns));
    assert_eq!(messages(&jackal), messages(&bag));
}

// ---- hostile files ----

#[test]
fn hostile_db3_files_are_errors_naming_the_file_and_what_is_wrong() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mcap = simulated(dir.path());
    let msgs = messages(&mcap);
    let good = dir.path().join("good.db3");
    kit::write(&good, &msgs, &Options::default()).expect("write");
    let bytes = std::fs::read(&good).expect("read");
    let page = 4096;
    let pages = bytes.len() / page;

    let mut cases: Vec<(PathBuf, &str)> = Vec::new();
    let mut add = |name: &str, data: &[u8], expect: &'static str| {
        let path = dir.path().join(name);
        std::fs::write(&path, data).expect("write");
        cases.push((path, expect));
    };
    add("truncated.db3", &bytes[..bytes.len() / 2], "truncated");
    add("truncated_at_a_page.db3", &bytes[..pages / 2 * page], "truncated");
    let mut damaged = bytes.clone();
    damaged[pages / 2 * page..(pages / 2 + 1) * page].fill(0x5A);
    add("damaged_page.db3", &damaged, "database disk image is malformed");
    add("empty.db3", b"", "empty file");
    let other = dir.path().join("other_tables.db3");
    let conn = rusqlite::Connection::open(&other).expect("sqlite");
    conn.execute_batch("CREATE TABLE readings(id INTEGER PRIMARY KEY, value REAL);").expect("create");
    drop(conn);
    cases.push((other, "not a rosbag2 bag: no `topics` table"));
    let missing = dir.path().join("missing_file");
    kit::write_dir(&missing, &[msgs[..10].to_vec()], &Options::default()).expect("bag");
    std::fs::remove_file(missing.join("missing_file_0.db3")).expect("rm");
    cases.push((missing, "metadata.yaml lists `missing_file_0.db3`, which is not there"));

    for (path, expect) in &cases {
        let name = path.file_name().expect("name").to_string_lossy().into_owned();
        let err = match analyze_file(path, &husky(), &mut |_| {}) {
            Ok(_) => panic!("{name}: analysed"),
            Err(e) => format!("{:#}", anyhow::Error::from(e)),
        };
        assert!(err.contains(&name) && err.contains(expect), "{name}: {err}");
        // The binary says the same and exits 1 (bad input).
        let (code, _, stderr) = run(&["analyze".as_ref(), path.as_os_str()]);
        assert_eq!(code, 1, "{name}: {stderr}");
        assert!(stderr.contains(&name) && stderr.contains(expect), "{name}: {stderr}");
    }
}

// ---- the commands ----

#[test]
fn inspect_lists_a_db3_bag_s_topics_and_batch_scores_db3_bags_beside_mcap() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mcap = simulated(dir.path());
    let msgs = messages(&mcap);
    let runs = dir.path().join("runs");
    std::fs::create_dir(&runs).expect("mkdir");
    let bare = runs.join("bare.db3");
    kit::write(&bare, &msgs, &Options::default()).expect("write");
    let bag = runs.join("split");
    kit::write_dir(
        &bag,
        &[msgs[..msgs.len() / 2].to_vec(), msgs[msgs.len() / 2..].to_vec()],
        &Options::default(),
    )
    .expect("bag");
    std::fs::copy(&mcap, runs.join("stuck.mcap")).expect("copy");
    std::fs::write(runs.join("broken.db3"), &std::fs::read(&bare).expect("read")[..5000]).expect("write");

    for path in [&bare, &bag] {
        let (code, stdout, stderr) = run(&["inspect".as_ref(), path.as_os_str()]);
        assert_eq!(code, 0, "{stderr}");
        let format = if path == &bare { "rosbag2 SQLite file" } else { "rosbag2 directory (SQLite)" };
        assert!(stdout.contains(format), "{stdout}");
        for t in recording::open(&mcap).expect("mcap").info().topics.iter() {
            let line = stdout
                .lines()
                .find(|l| l.starts_with(&t.name))
                .unwrap_or_else(|| panic!("{}: {stdout}", t.name));
            assert!(
                line.contains(&t.type_name) && line.contains(&t.message_count.expect("count").to_string()),
                "{line}"
            );
        }
    }

    let csv = dir.path().join("summary.csv");
    let (code, stdout, stderr) =
        run(&["batch".as_ref(), runs.as_os_str(), "--out".as_ref(), csv.as_os_str()]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    let table = std::fs::read_to_string(&csv).expect("csv");
    let rows: Vec<&str> = table.lines().skip(1).collect();
    assert_eq!(rows.len(), 3, "{table}");
    for name in ["bare.db3", "split", "stuck.mcap"] {
        assert!(rows.iter().any(|r| r.contains(name)), "{name}: {table}");
    }
    // The three rows are the same run: the same numbers after the file name.
    let numbers: Vec<&str> = rows.iter().map(|r| r.split_once(',').expect("columns").1).collect();
    assert!(numbers.windows(2).all(|w| w[0] == w[1]), "{table}");
    let said = format!("{stdout}{stderr}");
    assert!(said.contains("broken.db3") && said.contains("truncated"), "{said}");
}
