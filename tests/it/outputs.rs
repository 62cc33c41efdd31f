//! Outputs never touch inputs: for each kind of file the tool writes, an output that is one of
//! the command's inputs (by another spelling, through a hard link) or lies inside one (a rosbag2
//! directory) is refused with exit code 2 before anything is read, and the input is left as it
//! was; and an output written elsewhere leaves no temporary file beside it.

use crate::common;

use std::ffi::OsStr;
use std::path::{Path, PathBuf};

use common::{Drive, run, write_mcap};

/// A recording, and a rosbag2 directory of one MCAP file, in `dir`.
fn inputs(dir: &Path) -> (PathBuf, PathBuf) {
    let file = dir.join("run.mcap");
    write_mcap(&file, Drive { duration_s: 12.0, ..Drive::default() }.messages());
    let bag = dir.join("bag");
    std::fs::create_dir(&bag).unwrap();
    write_mcap(&bag.join("bag_0.mcap"), Drive { duration_s: 12.0, ..Drive::default() }.messages());
    std::fs::write(
        bag.join("metadata.yaml"),
        "rosbag2_bagfile_information:\n  storage_identifier: mcap\n  relative_file_paths:\n    - bag_0.mcap\n",
    )
    .unwrap();
    (file, bag)
}

/// Every file under `dir`, with its bytes.
fn snapshot(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut todo = vec![dir.to_owned()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if e.file_type().unwrap().is_dir() {
                todo.push(p);
            } else {
                out.push((p.clone(), std::fs::read(&p).unwrap()));
            }
        }
    }
    out.sort();
    out
}

/// Runs `args` and asserts the refusal: exit 2, a message naming `output` and the overlap, and
/// every file of `dir` unchanged.
fn refused(dir: &Path, args: &[&OsStr], output: &Path) {
    let before = snapshot(dir);
    let (code, stdout, stderr) = run(args);
    let name = output.file_name().unwrap().to_string_lossy();
    assert_eq!(code, 2, "{args:?}: {stdout}{stderr}");
    assert!(
        stderr.contains(name.as_ref())
            && (stderr.contains("is the input") || stderr.contains("inside the input")),
        "{args:?}: {stderr}"
    );
    assert!(
        !stdout.contains("analysing") && !stdout.contains("recording "),
        "refused before the read: {stdout}"
    );
    assert_eq!(snapshot(dir), before, "{args:?}: an input changed");
}

fn os<P: AsRef<OsStr> + ?Sized>(p: &P) -> &OsStr {
    p.as_ref()
}

#[test]
fn analyze_refuses_a_csv_json_or_mcap_over_or_inside_its_recording() {
    let dir = tempfile::tempdir().unwrap();
    let (file, bag) = inputs(dir.path());
    let d = dir.path();
    // The file under another name: another spelling, a hard link with each extension.
    let spelled = d.join("bag/../run.mcap");
    refused(d, &[os("analyze"), file.as_os_str(), os("--out"), spelled.as_os_str()], &spelled);
    for ext in ["csv", "json", "mcap"] {
        let linked = d.join(format!("linked.{ext}"));
        std::fs::hard_link(&file, &linked).unwrap();
        refused(d, &[os("analyze"), file.as_os_str(), os("--out"), linked.as_os_str()], &linked);
        std::fs::remove_file(&linked).unwrap();
        let inside = bag.join(format!("vitals.{ext}"));
        refused(d, &[os("analyze"), bag.as_os_str(), os("--out"), inside.as_os_str()], &inside);
    }
    let own = bag.join("bag_0.mcap");
    refused(d, &[os("analyze"), bag.as_os_str(), os("--out"), own.as_os_str(), os("--with-input")], &own);
}

#[test]
fn batch_evaluate_fit_and_inspect_refuse_an_output_over_or_inside_a_recording() {
    let dir = tempfile::tempdir().unwrap();
    let (file, bag) = inputs(dir.path());
    let d = dir.path();
    let (csv, png, json, yaml) =
        (bag.join("summary.csv"), bag.join("summary.png"), bag.join("report.json"), bag.join("robot.yaml"));
    refused(d, &[os("batch"), d.as_os_str(), os("--out"), csv.as_os_str()], &csv);
    refused(d, &[os("batch"), d.as_os_str(), os("--plot"), png.as_os_str()], &png);
    let shards = bag.join("results");
    refused(
        d,
        &[os("batch"), d.as_os_str(), os("--shard"), os("0/1"), os("--out"), shards.as_os_str()],
        &shards,
    );
    refused(d, &[os("evaluate"), d.as_os_str(), os("--out"), json.as_os_str()], &json);
    refused(
        d,
        &[os("fit"), bag.as_os_str(), os("--base"), os("husky"), os("--out"), yaml.as_os_str()],
        &yaml,
    );
    refused(
        d,
        &[os("fit"), file.as_os_str(), os("--base"), os("husky"), os("--out"), file.as_os_str()],
        &file,
    );
    refused(
        d,
        &[os("inspect"), file.as_os_str(), os("--write-profile"), file.as_os_str(), os("--force")],
        &file,
    );
    let inside = bag.join("derived.yaml");
    refused(d, &[os("inspect"), bag.as_os_str(), os("--write-profile"), inside.as_os_str()], &inside);
}

#[test]
fn batch_reduce_refuses_to_write_over_a_shard_s_table() {
    let dir = tempfile::tempdir().unwrap();
    inputs(dir.path());
    let d = dir.path();
    let results = dir.path().join("results");
    let (code, _, stderr) = run(&[
        os("batch"),
        os("--shard"),
        os("0/1"),
        d.join("run.mcap").as_os_str(),
        os("--out"),
        results.as_os_str(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let table = robot_vitals::batch::shard::recordings_path(&results, robot_vitals::batch::shard::Shard::ONE);
    refused(d, &[os("batch"), os("reduce"), results.as_os_str(), os("--out"), table.as_os_str()], &table);
    // Beside the tables is no input: written, whole, with no temporary file left.
    let summary = results.join("summary.csv");
    let (code, _, stderr) =
        run(&[os("batch"), os("reduce"), results.as_os_str(), os("--out"), summary.as_os_str()]);
    assert_eq!(code, 0, "{stderr}");
    assert!(std::fs::read_to_string(&summary).unwrap().starts_with("file,"));
}

#[test]
fn outputs_written_elsewhere_leave_no_temporary_file() {
    let dir = tempfile::tempdir().unwrap();
    let (file, _) = inputs(dir.path());
    let out = dir.path().join("out");
    std::fs::create_dir(&out).unwrap();
    for name in ["v.csv", "v.json", "v.mcap"] {
        let path = out.join(name);
        let (code, _, stderr) = run(&[os("analyze"), file.as_os_str(), os("--out"), path.as_os_str()]);
        assert_eq!(code, 0, "{name}: {stderr}");
    }
    let (code, _, stderr) = run(&[
        os("batch"),
        file.as_os_str(),
        os("--out"),
        out.join("b.csv").as_os_str(),
        os("--plot"),
        out.join("b.png").as_os_str(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["b.csv", "b.png", "v.csv", "v.json", "v.mcap"]);
}

/// The arguments as `run` takes them.
#[cfg(feature = "live")]
fn refs(a: &[std::ffi::OsString]) -> Vec<&OsStr> {
    a.iter().map(|s| s.as_os_str()).collect()
}

#[cfg(feature = "live")]
#[test]
fn monitor_refuses_to_record_over_its_profile_and_two_outputs_in_one_file() {
    let dir = tempfile::tempdir().unwrap();
    let profile = dir.path().join("husky.yaml");
    std::fs::write(&profile, robot_vitals::profile::BUILT_IN[0].1).unwrap();
    // No router is asked for: the refusal comes before the session opens.
    let args = |record: &Path, out: &Path| -> Vec<std::ffi::OsString> {
        let mut a: Vec<std::ffi::OsString> = ["monitor", "--profile"].map(Into::into).to_vec();
        a.push(profile.clone().into());
        a.extend(["--connect", "tcp/127.0.0.1:9", "--duration", "1", "--record"].map(Into::into));
        a.push(record.into());
        a.push("--out".into());
        a.push(out.into());
        a
    };
    // The profile is the input: a recording over it, and a CSV over it, are refused.
    let csv = dir.path().join("session.csv");
    refused(dir.path(), &refs(&args(&profile, &csv)), &profile);
    let profile_csv = dir.path().join("husky.csv");
    std::fs::copy(&profile, &profile_csv).unwrap();
    std::fs::remove_file(&profile).unwrap();
    std::fs::hard_link(&profile_csv, &profile).unwrap();
    refused(dir.path(), &refs(&args(&dir.path().join("session.mcap"), &profile_csv)), &profile_csv);
    // Two outputs in one file: refused too, before anything is written.
    let same = dir.path().join("both.csv");
    let (code, _, stderr) = run(&refs(&args(&same, &same)));
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("two outputs") && !same.exists(), "{stderr}");
}

#[cfg(feature = "viz")]
#[test]
fn replay_refuses_to_save_its_rrd_over_its_recording() {
    let dir = tempfile::tempdir().unwrap();
    let (file, bag) = inputs(dir.path());
    refused(dir.path(), &[os("replay"), file.as_os_str(), os("--save"), file.as_os_str()], &file);
    let inside = bag.join("view.rrd");
    let save = format!("--save={}", inside.display());
    refused(dir.path(), &[os("replay"), bag.as_os_str(), os(&save)], &inside);
}

#[cfg(all(feature = "gui", feature = "live"))]
#[test]
fn tune_live_refuses_to_record_over_its_profile() {
    let dir = tempfile::tempdir().unwrap();
    let profile = dir.path().join("husky.yaml");
    std::fs::write(&profile, robot_vitals::profile::BUILT_IN[0].1).unwrap();
    // Refused before the monitor starts or a window opens.
    let args =
        [os("tune"), os("--live"), os("--profile"), profile.as_os_str(), os("--record"), profile.as_os_str()];
    refused(dir.path(), &args, &profile);
}
