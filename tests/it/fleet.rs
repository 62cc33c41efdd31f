//! `batch` at fleet scale, through the binary as a cluster runs it: shards that cover every
//! recording once, a reduce that prints and writes what the unsharded `batch` does, a shard
//! killed mid-way and rerun that leaves the same files, unreadable recordings as error rows,
//! the ticks Parquet equal to `analyze --out x.csv`, and `deploy/`'s Kubernetes Job, Slurm
//! script and Ray driver run for real (the Ray and DuckDB ones where the Python packages are
//! installed; `.ci/run` installs them).

use crate::common;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use arrow_array::{Array, Float64Array, StringArray};
use arrow_schema::DataType;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use robot_vitals::batch::{self, BatchOptions, parquet as table, reduce, shard};
use robot_vitals::profile::Profile;
use robot_vitals::sim::{self, SimConfig};

const BIN: &str = env!("CARGO_BIN_EXE_robot-vitals");

/// Runs the binary in `cwd` with `args` and extra `env`: exit code (None if killed), stdout,
/// stderr.
fn run_in(cwd: &Path, args: &[&str], env: &[(&str, &str)]) -> (Option<i32>, String, String) {
    let out = Command::new(BIN)
        .args(args)
        .current_dir(cwd)
        // The shard comes from the flags and `env` here, never from the machine the tests run on.
        .env_remove("JOB_COMPLETION_INDEX")
        .env_remove("SLURM_ARRAY_TASK_ID")
        .env_remove("SLURM_ARRAY_TASK_COUNT")
        .env_remove("SLURM_ARRAY_TASK_MIN")
        .envs(env.iter().copied())
        .output()
        .expect("run robot-vitals");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Runs the binary and asserts it succeeded; its stdout.
fn ok(cwd: &Path, args: &[&str], env: &[(&str, &str)]) -> String {
    let (code, stdout, stderr) = run_in(cwd, args, env);
    assert_eq!(code, Some(0), "robot-vitals {args:?}\n{stdout}\n{stderr}");
    stdout
}

/// What `batch` printed, less the `wrote <file>` lines (their paths differ between runs).
fn figures(stdout: &str) -> String {
    stdout.lines().filter(|l| !l.starts_with("wrote ")).map(|l| format!("{l}\n")).collect()
}

/// A simulated experiment in `<tmp>/exp` (4 levels × `trials`), with an unreadable file in
/// `exp/bad/`.
fn experiment(trials: usize) -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("tempdir");
    sim::experiment(&SimConfig::default(), &dir.path().join("exp"), trials).expect("experiment");
    std::fs::create_dir_all(dir.path().join("exp/bad")).expect("mkdir");
    std::fs::write(dir.path().join("exp/bad/garbage.mcap"), b"this is not a recording").expect("write");
    dir
}

/// The recordings `batch exp` finds from `cwd`, as it spells them (`exp/...`).
fn found(cwd: &Path) -> Vec<PathBuf> {
    robot_vitals::recording::find_recordings(&cwd.join("exp"))
        .into_iter()
        .map(|p| p.strip_prefix(cwd).expect("under cwd").to_owned())
        .collect()
}

/// Every file under `dir`, by its path relative to `dir`, with its bytes.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<PathBuf, Vec<u8>>) {
        for e in std::fs::read_dir(dir).expect("ls").flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                out.insert(
                    p.strip_prefix(root).expect("under root").to_owned(),
                    std::fs::read(&p).expect("read"),
                );
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

/// The partitions under `dir/ticks`: the recordings' ids.
fn ticks_ids(dir: &Path) -> BTreeSet<String> {
    match std::fs::read_dir(dir.join("ticks")) {
        Ok(entries) => entries
            .flatten()
            .filter_map(|e| e.file_name().to_string_lossy().strip_prefix("recording=").map(str::to_owned))
            .collect(),
        Err(_) => BTreeSet::new(),
    }
}

/// The ids whose ticks file is there, whole (renamed into place).
fn ticks_written(dir: &Path) -> BTreeSet<String> {
    ticks_ids(dir).into_iter().filter(|id| shard::ticks_path(dir, id).is_file()).collect()
}

#[test]
fn shards_of_1_2_3_cover_every_recording_once_and_reduce_to_what_unsharded_batch_prints() {
    let tmp = experiment(2);
    let cwd = tmp.path();
    let listed = found(cwd);
    assert_eq!(listed.len(), 9);
    let unsharded = ok(cwd, &["batch", "exp", "--out", "unsharded.csv", "--plot", "unsharded.png"], &[]);
    let unsharded_csv = std::fs::read(cwd.join("unsharded.csv")).expect("csv");
    let unsharded_png = std::fs::read(cwd.join("unsharded.png")).expect("png");
    // ρ as the library computes it unsharded, to compare with the reduced rows' (the CSV
    // rounds; this is every bit).
    let files: Vec<PathBuf> = listed.iter().map(|p| cwd.join(p)).collect();
    let husky = Profile::built_in("husky").expect("husky");
    let direct = batch::run(&files, &husky, &BatchOptions::default(), &|| {});
    let direct_stats = batch::experiment_stats(&direct.rows);
    assert!(direct_stats.spearman.is_some(), "ρ defined on the experiment");

    for n in 1..=3usize {
        let out = format!("res{n}");
        for i in 0..n {
            let stdout = ok(cwd, &["batch", "exp", "--shard", &format!("{i}/{n}"), "--out", &out], &[]);
            assert!(stdout.contains(&format!("shard {i} of {n}:")), "{stdout}");
        }
        // Every recording in exactly one shard, the one its id's hash names.
        let mut seen: Vec<usize> = Vec::new();
        let mut ok_ids = BTreeSet::new();
        for i in 0..n {
            let s = shard::Shard::new(i, n).expect("shard");
            let rows =
                table::read_recordings(&shard::recordings_path(&cwd.join(&out), s)).expect("read shard");
            for r in rows {
                assert!(s.contains(shard::path_hash(&r.path)), "{} in shard {i}/{n}", r.path.display());
                assert_eq!(r.id, shard::recording_id(&r.path));
                assert_eq!(r.path, listed[r.index], "index {} is the list's", r.index);
                seen.push(r.index);
                if r.outcome.is_ok() {
                    ok_ids.insert(r.id.clone());
                }
            }
        }
        seen.sort_unstable();
        assert_eq!(seen, (0..listed.len()).collect::<Vec<_>>(), "N = {n}: each recording once");
        assert_eq!(ticks_ids(&cwd.join(&out)), ok_ids, "N = {n}: ticks for every ok row, and only those");

        // Reduced: the same printout, the same CSV and PNG, byte for byte, and the same ρ.
        let reduced = ok(
            cwd,
            &["batch", "reduce", &out, "--out", &format!("{out}.csv"), "--plot", &format!("{out}.png")],
            &[],
        );
        assert_eq!(figures(&reduced), figures(&unsharded), "N = {n}");
        assert!(
            reduced.contains("analysed 8 of 9 recordings")
                && reduced.contains("skipped exp/bad/garbage.mcap")
        );
        assert_eq!(std::fs::read(cwd.join(format!("{out}.csv"))).expect("csv"), unsharded_csv, "N = {n}");
        assert_eq!(std::fs::read(cwd.join(format!("{out}.png"))).expect("png"), unsharded_png, "N = {n}");
        let lib = reduce::reduce(&cwd.join(&out)).expect("reduce");
        assert_eq!(lib.shards, n);
        assert_eq!(
            batch::experiment_stats(&lib.result.rows),
            direct_stats,
            "N = {n}: ρ and per-label figures"
        );
    }

    // A directory with a shard missing, or shards of two runs, is refused, saying so.
    std::fs::remove_file(shard::recordings_path(&cwd.join("res3"), shard::Shard::new(1, 3).expect("shard")))
        .expect("rm");
    let (code, _, stderr) = run_in(cwd, &["batch", "reduce", "res3"], &[]);
    assert_eq!(code, Some(1));
    assert!(stderr.contains("[1] of 3"), "{stderr}");
    ok(cwd, &["batch", "exp", "--shard", "0/1", "--out", "res2"], &[]);
    let (code, _, stderr) = run_in(cwd, &["batch", "reduce", "res2"], &[]);
    assert_eq!(code, Some(1));
    assert!(stderr.contains("[1, 2] shards side by side"), "{stderr}");
}

#[test]
fn a_shard_killed_mid_way_and_rerun_gives_the_same_files() {
    let tmp = experiment(2);
    let cwd = tmp.path();
    ok(cwd, &["batch", "exp", "--out", "whole"], &[]);
    let whole = snapshot(&cwd.join("whole"));
    assert_eq!(whole.len(), 9, "8 ticks files and the shard's: {:?}", whole.keys().collect::<Vec<_>>());

    // Killed (SIGABRT, as the fault injection does) after 3 recordings, others mid-write.
    let (code, _, _) =
        run_in(cwd, &["batch", "exp", "--out", "killed"], &[("ROBOT_VITALS_TEST_KILL_AFTER", "3")]);
    assert_eq!(code, None, "the shard died of a signal");
    let killed = cwd.join("killed");
    assert!(!shard::recordings_path(&killed, shard::Shard::ONE).exists(), "no shard file yet");
    let done = ticks_written(&killed).len();
    assert!((1..=5).contains(&done), "{done} recordings written before the kill");
    // What a killed writer leaves: temporary files, in a partition not written and in the
    // shard's own.
    let pending = found(cwd)
        .into_iter()
        .filter(|p| !p.starts_with("exp/bad"))
        .map(|p| shard::recording_id(&p))
        .find(|id| !ticks_written(&killed).contains(id));
    let pending = pending.expect("a recording not yet written");
    for dir in [killed.join(format!("ticks/recording={pending}")), killed.join("recordings/shard=0-of-1")] {
        std::fs::create_dir_all(&dir).expect("mkdir");
        std::fs::write(dir.join(".part-0.parquet.tmp-4000000"), b"half a file").expect("write");
    }

    let stdout = ok(cwd, &["batch", "exp", "--out", "killed"], &[]);
    assert!(stdout.contains(&format!("({} analysed, {done} up to date, 1 error)", 9 - done)), "{stdout}");
    assert_eq!(snapshot(&killed), whole, "the rerun leaves the files of a whole run, and nothing else");
    assert_eq!(ticks_ids(&killed), ticks_ids(&cwd.join("whole")), "and no other partition");

    // Rerun again: nothing analysed but the unreadable file (it may have been a passing fault),
    // and the same files.
    let stdout = ok(cwd, &["batch", "exp", "--out", "killed"], &[]);
    assert!(stdout.contains("(1 analysed, 8 up to date, 1 error)"), "{stdout}");
    assert_eq!(snapshot(&killed), whole);

    // A recording modified since: scored again (its ticks and the shard's row change: the
    // modification time), the others not.
    let touched = cwd.join("exp/terrain_0.15/trial_2.mcap");
    let later = std::time::SystemTime::now() + Duration::from_secs(3600);
    std::fs::File::options().write(true).open(&touched).expect("open").set_modified(later).expect("touch");
    let stdout = ok(cwd, &["batch", "exp", "--out", "killed"], &[]);
    assert!(stdout.contains("(2 analysed, 7 up to date, 1 error)"), "{stdout}");
    let after = snapshot(&killed);
    let changed: Vec<&PathBuf> = after.keys().filter(|k| after.get(*k) != whole.get(*k)).collect();
    let touched_ticks = PathBuf::from(format!(
        "ticks/recording={}/part-0.parquet",
        shard::recording_id(Path::new("exp/terrain_0.15/trial_2.mcap"))
    ));
    assert_eq!(changed, [&PathBuf::from("recordings/shard=0-of-1/part-0.parquet"), &touched_ticks]);

    // Another profile: everything scored again.
    let stdout = ok(cwd, &["batch", "exp", "--out", "killed", "--profile", "turtlebot"], &[]);
    assert!(stdout.contains("(9 analysed, 0 up to date, 1 error)"), "{stdout}");
}

/// Reads a whole Parquet file with the `parquet` crate (not this crate's reader).
fn read_parquet(path: &Path) -> Vec<arrow_array::RecordBatch> {
    let file = std::fs::File::open(path).expect("open parquet");
    let reader = ParquetRecordBatchReaderBuilder::try_new(file).expect("parquet").build().expect("reader");
    reader.collect::<Result<Vec<_>, _>>().expect("batches")
}

#[test]
fn unreadable_and_missing_recordings_of_a_manifest_become_error_rows() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let cwd = tmp.path();
    std::fs::create_dir_all(cwd.join("data/good")).expect("mkdir");
    std::fs::create_dir_all(cwd.join("lists")).expect("mkdir");
    sim::simulate(&SimConfig::default(), &cwd.join("data/good/a.mcap")).expect("simulate");
    std::fs::write(cwd.join("data/garbage.mcap"), b"this is not a recording").expect("write");
    std::fs::write(cwd.join("data/empty.bag"), b"").expect("write");
    // Relative lines are taken from the manifest's folder; comments and blank lines skipped.
    std::fs::write(
        cwd.join("lists/fleet.txt"),
        "# exported from the catalogue\n../data/good/a.mcap\n\n../data/garbage.mcap  # robot 7\n../data/empty.bag\n../data/gone.mcap\n",
    )
    .expect("manifest");
    let stdout = ok(cwd, &["batch", "--manifest", "lists/fleet.txt", "--out", "res"], &[]);
    assert!(
        stdout.contains("4 of 4 recordings with built-in husky (4 analysed, 0 up to date, 3 errors)"),
        "{stdout}"
    );

    let file = shard::recordings_path(&cwd.join("res"), shard::Shard::ONE);
    let rows = table::read_recordings(&file).expect("rows");
    let by_name = |name: &str| rows.iter().find(|r| r.path.ends_with(name)).expect(name);
    let good = by_name("a.mcap");
    assert_eq!(good.path, Path::new("lists/../data/good/a.mcap"));
    assert_eq!(good.id, shard::recording_id(Path::new("../data/good/a.mcap")), "the id is the line's hash");
    assert!(good.outcome.as_ref().is_ok_and(|r| r.reached));
    let reason = |name: &str| by_name(name).outcome.clone().expect_err(name).0;
    assert!(reason("garbage.mcap").contains("MCAP"), "{}", reason("garbage.mcap"));
    assert!(reason("empty.bag").contains("empty"), "{}", reason("empty.bag"));
    assert!(!reason("gone.mcap").is_empty());
    assert_eq!(by_name("gone.mcap").fingerprint, batch::Fingerprint::default());
    assert_eq!(ticks_ids(&cwd.join("res")), BTreeSet::from([good.id.clone()]), "no ticks for error rows");

    // Read by the parquet crate itself: status and message, and nulls where an error row has
    // no value.
    let batches = read_parquet(&file);
    let b = &batches[0];
    let col = |name: &str| b.column_by_name(name).unwrap_or_else(|| panic!("column {name}"));
    let status = col("status").as_any().downcast_ref::<StringArray>().expect("utf8");
    let error = col("error").as_any().downcast_ref::<StringArray>().expect("utf8");
    let health = col("average_health").as_any().downcast_ref::<Float64Array>().expect("f64");
    for k in 0..b.num_rows() {
        let is_ok = status.value(k) == "ok";
        assert_eq!(error.is_null(k), is_ok);
        assert_eq!(health.is_null(k), !is_ok);
    }
    assert_eq!((0..b.num_rows()).filter(|&k| status.value(k) == "error").count(), 3);

    let reduced = ok(cwd, &["batch", "reduce", "res"], &[]);
    assert!(reduced.contains("analysed 1 of 4 recordings with built-in husky (3 skipped)"), "{reduced}");
    assert!(reduced.contains("skipped lists/../data/gone.mcap"), "{reduced}");

    // A manifest that is not there stops the shard (exit 1), naming it; so does an output that
    // cannot be written.
    let (code, _, stderr) = run_in(cwd, &["batch", "--manifest", "lists/nope.txt", "--out", "res"], &[]);
    assert_eq!(code, Some(1));
    assert!(stderr.contains("nope.txt"), "{stderr}");
    std::fs::write(cwd.join("blocked"), b"a file where the directory should be").expect("write");
    let (code, _, stderr) = run_in(cwd, &["batch", "--manifest", "lists/fleet.txt", "--out", "blocked"], &[]);
    assert_eq!(code, Some(1), "{stderr}");
}

/// A Parquet cell as `analyze --out x.csv` writes it: shortest round-trip number, or empty.
fn csv_cell(column: &dyn Array, k: usize) -> String {
    if column.is_null(k) {
        return String::new();
    }
    match column.data_type() {
        DataType::Float64 => {
            format!("{}", column.as_any().downcast_ref::<Float64Array>().expect("f64").value(k))
        }
        DataType::Utf8 => column.as_any().downcast_ref::<StringArray>().expect("utf8").value(k).to_owned(),
        other => panic!("a ticks column of type {other}"),
    }
}

/// A Python interpreter that can import `modules`: the tests' virtual environment
/// (`$ROBOT_VITALS_VENV`, else `~/.cache/robot-vitals/venv`, as `.ci/run` makes it), else
/// `python3` on PATH.
fn python_with(modules: &str) -> Option<PathBuf> {
    let venv = common::venv();
    let candidates = venv.map(|v| v.join("bin/python")).into_iter().chain([PathBuf::from("python3")]);
    candidates.into_iter().find(|py| {
        Command::new(py)
            .args(["-c", &format!("import {modules}")])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success())
    })
}

#[test]
fn the_ticks_parquet_equals_analyze_csv() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let cwd = tmp.path();
    let samples = Path::new(env!("CARGO_MANIFEST_DIR")).join("sample_data");
    std::fs::create_dir_all(cwd.join("exp")).expect("mkdir");
    for name in ["nominal.mcap", "stuck.mcap", "laser_noise.mcap"] {
        std::fs::copy(samples.join(name), cwd.join("exp").join(name)).expect("copy");
    }
    ok(cwd, &["batch", "exp", "--out", "res"], &[]);
    let pyarrow = python_with("pyarrow.parquet");
    let (mut nulls, mut alarms) = (0, 0);
    for name in ["nominal.mcap", "stuck.mcap", "laser_noise.mcap"] {
        let rec = format!("exp/{name}");
        let csv_path = cwd.join(format!("{name}.csv"));
        ok(cwd, &["analyze", &rec, "--out", csv_path.to_str().expect("utf-8")], &[]);
        let parquet = shard::ticks_path(&cwd.join("res"), &shard::recording_id(Path::new(&rec)));
        let batches = read_parquet(&parquet);
        let mut reader = csv::Reader::from_path(&csv_path).expect("csv");
        let header: Vec<String> = reader.headers().expect("header").iter().map(str::to_owned).collect();
        let schema = batches[0].schema();
        let names: Vec<&str> = schema.fields().iter().map(|f| f.name().as_str()).collect();
        assert_eq!(names, header, "{name}: the columns of analyze --out x.csv, in order");
        // Typed: numbers are Float64 (time never null), the alarm a string.
        for f in schema.fields() {
            let want = if f.name() == "alarm" { DataType::Utf8 } else { DataType::Float64 };
            assert_eq!(f.data_type(), &want, "{name}: {}", f.name());
        }
        assert!(!schema.field(0).is_nullable());
        let records: Vec<csv::StringRecord> = reader.records().collect::<Result<_, _>>().expect("records");
        let mut k_all = 0;
        for b in &batches {
            for k in 0..b.num_rows() {
                let cells: Vec<String> = b.columns().iter().map(|c| csv_cell(c.as_ref(), k)).collect();
                let want: Vec<&str> = records[k_all].iter().collect();
                assert_eq!(cells, want, "{name}: tick {k_all}");
                nulls += b.columns().iter().filter(|c| c.is_null(k)).count();
                alarms += usize::from(!cells[cells.len() - 1].is_empty());
                k_all += 1;
            }
        }
        assert_eq!(k_all, records.len(), "{name}: every tick");

        // And by pyarrow, where it is installed: every number equal as a float, nulls where the
        // CSV is empty.
        let Some(py) = &pyarrow else { continue };
        let script = r#"
import csv, sys
import pyarrow.parquet as pq
t = pq.read_table(sys.argv[1])
rows = list(csv.reader(open(sys.argv[2], newline="")))
assert t.column_names == rows[0], (t.column_names, rows[0])
cols = [t.column(n).to_pylist() for n in t.column_names]
assert len(rows) - 1 == t.num_rows, (len(rows), t.num_rows)
for k, row in enumerate(rows[1:]):
    for name, col, cell in zip(t.column_names, cols, row):
        v = col[k]
        if cell == "":
            assert v is None, (k, name, v)
        elif name == "alarm":
            assert v == cell, (k, name, v, cell)
        else:
            assert v == float(cell), (k, name, v, cell)
print("pyarrow", t.num_rows)
"#;
        let out =
            Command::new(py).args(["-c", script]).arg(&parquet).arg(&csv_path).output().expect("run python");
        assert!(out.status.success(), "pyarrow: {}", String::from_utf8_lossy(&out.stderr));
    }
    if pyarrow.is_none() {
        robot_vitals::testkit::missing_tool(
            "the pyarrow read-back: no Python with pyarrow (pip install pyarrow)",
        );
    }
    assert!(nulls > 0 && alarms > 0, "the samples exercise nulls ({nulls}) and alarms ({alarms})");
}

/// Replaces the `/data` the Kubernetes manifests mount with `root`.
fn on_volume(arg: &str, root: &Path) -> String {
    match arg.strip_prefix("/data") {
        Some(rest) => format!("{}{rest}", root.display()),
        None => arg.to_owned(),
    }
}

/// The container command of a Job manifest, its `robot-vitals` the binary under test and its
/// volume `root`.
fn job_command(job: &serde_yaml::Value, root: &Path) -> Vec<String> {
    let command = job["spec"]["template"]["spec"]["containers"][0]["command"].as_sequence().expect("command");
    let mut args: Vec<String> =
        command.iter().map(|a| on_volume(a.as_str().expect("string"), root)).collect();
    assert_eq!(args.remove(0), "robot-vitals");
    args
}

#[test]
fn deploy_manifests_parse_and_run_as_their_engines_would() {
    let deploy = Path::new(env!("CARGO_MANIFEST_DIR")).join("deploy");
    let load = |name: &str| -> serde_yaml::Value {
        let text = std::fs::read_to_string(deploy.join("kubernetes").join(name)).expect(name);
        serde_yaml::from_str(&text).unwrap_or_else(|e| panic!("{name}: {e}"))
    };
    let score = load("score-job.yaml");
    let reduce_job = load("reduce-job.yaml");
    for job in [&score, &reduce_job] {
        assert_eq!(job["apiVersion"].as_str(), Some("batch/v1"));
        assert_eq!(job["kind"].as_str(), Some("Job"));
        assert_eq!(job["spec"]["template"]["spec"]["restartPolicy"].as_str(), Some("Never"));
    }
    let spec = &score["spec"];
    assert_eq!(spec["completionMode"].as_str(), Some("Indexed"));
    assert!(spec["backoffLimitPerIndex"].as_u64().is_some_and(|n| n >= 1));
    assert_eq!(spec["podReplacementPolicy"].as_str(), Some("Failed"), "one writer per shard");
    let completions = spec["completions"].as_u64().expect("completions") as usize;

    let tmp = experiment(1);
    let root = tmp.path();
    let manifest: String = found(root).iter().map(|p| format!("{}\n", root.join(p).display())).collect();
    std::fs::write(root.join("manifest.txt"), &manifest).expect("manifest");
    let absolute: Vec<String> = manifest.lines().map(str::to_owned).collect();
    let mut args = vec!["batch".to_owned()];
    args.extend(absolute.iter().cloned());
    args.extend(["--out".into(), "unsharded.csv".into()]);
    let unsharded = ok(root, &args.iter().map(String::as_str).collect::<Vec<_>>(), &[]);
    let unsharded_csv = std::fs::read(root.join("unsharded.csv")).expect("csv");

    // The Indexed Job: its command in every pod, JOB_COMPLETION_INDEX set as Kubernetes sets
    // it; then the reduce Job's command.
    let command = job_command(&score, root);
    let shards_flag = command.iter().position(|a| a == "--shards").expect("--shards");
    assert_eq!(command[shards_flag + 1], completions.to_string(), "--shards is the Job's completions");
    for index in 0..completions {
        let args: Vec<&str> = command.iter().map(String::as_str).collect();
        ok(root, &args, &[("JOB_COMPLETION_INDEX", &index.to_string())]);
    }
    let reduce_cmd = job_command(&reduce_job, root);
    let reduced = ok(root, &reduce_cmd.iter().map(String::as_str).collect::<Vec<_>>(), &[]);
    assert_eq!(figures(&reduced), figures(&unsharded));
    assert_eq!(std::fs::read(root.join("results/summary.csv")).expect("csv"), unsharded_csv);
    assert!(root.join("results/summary.png").is_file());

    // The Slurm script: valid bash, and run as two array tasks numbered from 1.
    let script = deploy.join("slurm/score_fleet.sbatch");
    let syntax = Command::new("bash").arg("-n").arg(&script).status().expect("bash");
    assert!(syntax.success(), "bash -n {}", script.display());
    for id in 1..=2 {
        let out = Command::new("bash")
            .arg(&script)
            .current_dir(root)
            .env("MANIFEST", root.join("manifest.txt"))
            .env("OUT", root.join("slurm"))
            .env("ROBOT_VITALS", BIN)
            .env("SLURM_ARRAY_TASK_ID", id.to_string())
            .env("SLURM_ARRAY_TASK_MIN", "1")
            .env("SLURM_ARRAY_TASK_COUNT", "2")
            .env("SLURM_CPUS_PER_TASK", "1")
            .output()
            .expect("run the Slurm script");
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
        assert!(stdout.contains(&format!("shard {} of 2", id - 1)), "{stdout}");
    }
    let reduced = ok(root, &["batch", "reduce", "slurm", "--out", "slurm.csv"], &[]);
    assert_eq!(figures(&reduced), figures(&unsharded));
    assert_eq!(std::fs::read(root.join("slurm.csv")).expect("csv"), unsharded_csv);

    // The Python files compile (into a scratch directory, not beside the sources).
    let Some(py) = python_with("py_compile") else {
        robot_vitals::testkit::missing_tool("py_compile of deploy/ray: no python3");
        return;
    };
    for name in ["score_fleet.py", "query_ticks.py"] {
        let out = Command::new(&py)
            .args([
                "-c",
                "import py_compile, sys; py_compile.compile(sys.argv[1], cfile=sys.argv[2], doraise=True)",
            ])
            .arg(deploy.join("ray").join(name))
            .arg(root.join(format!("{name}c")))
            .output()
            .expect("python");
        assert!(out.status.success(), "{name}: {}", String::from_utf8_lossy(&out.stderr));
    }
}

/// Runs `cmd`, killing it after `limit`: its status (None on the time limit), stdout, stderr.
fn run_with_limit(cmd: &mut Command, limit: Duration) -> (Option<std::process::ExitStatus>, String, String) {
    let mut child = cmd.stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().expect("spawn");
    // Read both pipes on threads so that a chatty child cannot block on a full pipe.
    let mut out = child.stdout.take().expect("stdout");
    let mut err = child.stderr.take().expect("stderr");
    let out_t = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = std::io::Read::read_to_string(&mut out, &mut s);
        s
    });
    let err_t = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = std::io::Read::read_to_string(&mut err, &mut s);
        s
    });
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait") {
            break Some(s);
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    (status, out_t.join().unwrap_or_default(), err_t.join().unwrap_or_default())
}

#[test]
fn the_ray_driver_scores_a_simulated_experiment_as_unsharded_batch_does() {
    let Some(py) = python_with("ray") else {
        robot_vitals::testkit::missing_tool(
            "the Ray driver test: no Python with ray (pip install ray; .ci/run does)",
        );
        return;
    };
    let tmp = experiment(2);
    let cwd = tmp.path();
    let unsharded = ok(cwd, &["batch", "exp", "--out", "unsharded.csv"], &[]);
    let driver = Path::new(env!("CARGO_MANIFEST_DIR")).join("deploy/ray/score_fleet.py");
    let mut cmd = Command::new(&py);
    cmd.arg(&driver)
        .args([
            "--num-cpus",
            "2",
            "--shards",
            "3",
            "exp",
            "--out",
            "res",
            "--summary",
            "ray.csv",
            "--binary",
            BIN,
        ])
        .current_dir(cwd)
        // A local instance on loopback, no usage statistics sent anywhere.
        .env_remove("RAY_ADDRESS")
        .env("RAY_USAGE_STATS_ENABLED", "0");
    let (status, stdout, stderr) = run_with_limit(&mut cmd, Duration::from_secs(300));
    let status = status.unwrap_or_else(|| panic!("the Ray driver took over 300 s\n{stdout}\n{stderr}"));
    assert!(status.success(), "{stdout}\n{stderr}");
    assert!(stderr.contains("shard 2 of 3"), "each shard ran as a Ray task: {stderr}");
    assert_eq!(figures(&stdout), figures(&unsharded));
    assert_eq!(
        std::fs::read(cwd.join("ray.csv")).expect("ray csv"),
        std::fs::read(cwd.join("unsharded.csv")).expect("csv")
    );
}

#[test]
fn the_duckdb_example_counts_the_spells_below_the_alarm_level_the_ticks_hold() {
    let Some(py) = python_with("duckdb") else {
        robot_vitals::testkit::missing_tool(
            "the DuckDB example: no Python with duckdb (pip install duckdb; .ci/run does)",
        );
        return;
    };
    let tmp = tempfile::tempdir().expect("tempdir");
    let cwd = tmp.path();
    let samples = Path::new(env!("CARGO_MANIFEST_DIR")).join("sample_data");
    ok(cwd, &["batch", samples.to_str().expect("utf-8"), "--out", "res"], &[]);
    let level = -1.0;
    let out = Command::new(&py)
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("deploy/ray/query_ticks.py"))
        .args(["res", "--below", &level.to_string(), "--top", "100"])
        .current_dir(cwd)
        .output()
        .expect("python");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));

    // The same figures from the ticks through the parquet crate.
    let mut want: Vec<(String, usize, String)> = Vec::new();
    for id in ticks_ids(&cwd.join("res")) {
        let batches = read_parquet(&shard::ticks_path(&cwd.join("res"), &id));
        let (mut spells, mut ticks_below, mut was_low) = (0, 0, false);
        let mut dt = 0.0;
        for b in &batches {
            let t = b
                .column_by_name("time_s")
                .expect("time")
                .as_any()
                .downcast_ref::<Float64Array>()
                .expect("f64");
            let h = b
                .column_by_name("health")
                .expect("health")
                .as_any()
                .downcast_ref::<Float64Array>()
                .expect("f64");
            dt = if t.len() > 1 { t.value(1) - t.value(0) } else { 0.0 };
            for k in 0..b.num_rows() {
                let low = !h.is_null(k) && h.value(k) < level;
                spells += usize::from(low && !was_low);
                ticks_below += usize::from(low);
                was_low = low;
            }
        }
        if spells > 0 {
            want.push((id, spells, format!("{:.1}", ticks_below as f64 * dt)));
        }
    }
    assert!(!want.is_empty(), "some sample run falls below {level}");
    let mut got: Vec<(String, usize, String)> = stdout
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split('\t').collect();
            (f[0].to_owned(), f[2].parse().expect("spells"), f[3].to_owned())
        })
        .collect();
    got.sort();
    want.sort();
    assert_eq!(got, want, "{stdout}");
}

#[test]
fn shard_flags_are_checked_before_any_work() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let cwd = tmp.path();
    let samples = Path::new(env!("CARGO_MANIFEST_DIR")).join("sample_data");
    let s = samples.to_str().expect("utf-8");
    /// Arguments, environment, what the error says.
    type Case<'a> = (&'a [&'a str], &'a [(&'a str, &'a str)], &'a str);
    let cases: [Case<'_>; 5] = [
        (&["batch", s, "--shard", "2/2", "--out", "r"], &[], "I/N"),
        (&["batch", s, "--shard", "0/2", "--out", "r.csv"], &[], "--out DIR"),
        (&["batch", s, "--shard", "0/2", "--out", "r", "--plot", "p.png"], &[], "batch reduce"),
        (&["batch", s, "--shards", "4", "--out", "r"], &[], "JOB_COMPLETION_INDEX"),
        (&["batch", s, "--out", "r"], &[("JOB_COMPLETION_INDEX", "1")], "--shards"),
    ];
    for (args, env, says) in cases {
        let (code, stdout, stderr) = run_in(cwd, args, env);
        assert!(matches!(code, Some(1 | 2)), "{args:?}: {code:?} {stdout}");
        assert!(stderr.contains(says), "{args:?}: {stderr}");
        assert!(!cwd.join("r").exists(), "{args:?} wrote output");
    }
}
