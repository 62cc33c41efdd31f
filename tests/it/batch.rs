//! `batch` on simulated experiments: the health must fall as T_comp grows across degradation
//! levels (the paper's Fig. Exp I), a corrupt file must be reported and skipped, and the CSV,
//! the plot and the command line must hold what they say.

use crate::common::husky;
use std::path::{Path, PathBuf};
use std::process::Command;

use robot_vitals::batch::{self, BatchOptions};
use robot_vitals::sim::{self, SimConfig};

fn run_batch(dir: &Path) -> batch::BatchResult {
    let files = batch::collect_recordings(&[dir.to_owned()]).expect("recordings");
    batch::run(&files, &husky(), &BatchOptions::default(), &|| {})
}

#[test]
fn across_terrain_levels_average_health_falls_as_t_comp_grows() {
    // The simulator's default experiment varies the share of rough floor (the paper's Exp II):
    // rough patches halve the speed (longer T_comp) and jolt the IMU (the jerk vital).
    let dir = tempfile::tempdir().expect("tempdir");
    let trials = sim::experiment(&SimConfig::default(), dir.path(), 3).expect("experiment");
    assert_eq!(trials.len(), 12);
    let result = run_batch(dir.path());
    assert!(result.failures.is_empty(), "{:?}", result.failures);
    assert_eq!(result.rows.len(), 12);
    let stats = batch::experiment_stats(&result.rows);
    for row in &result.rows {
        println!(
            "{:<14} {:>6} T_comp {:>6.1} avg H {:>7.4} events {}",
            row.label,
            row.reached,
            row.t_comp_s.unwrap_or(f64::NAN),
            row.average_health.unwrap_or(f64::NAN),
            row.adverse_events
        );
    }
    let rho = stats.spearman.expect("ρ defined");
    println!("ρ = {:.3}, p = {:.2e}, n = {}", rho.rho, rho.p_value, rho.n);
    assert_eq!(stats.reached_runs, rho.n);
    assert!(rho.n >= 9, "only {} runs reached their goal", rho.n);
    assert!(rho.rho < -0.7, "ρ(average health, T_comp) = {:.3} over {} runs", rho.rho, rho.n);
    assert!(rho.p_value < 0.05, "p = {}", rho.p_value);
    // The labels are the level folders, in order of intensity, each with its three trials.
    let labels: Vec<&str> = stats.labels.iter().map(|l| l.label.as_str()).collect();
    assert_eq!(labels, ["terrain_0.00", "terrain_0.15", "terrain_0.30", "terrain_0.45"]);
    assert!(stats.labels.iter().all(|l| l.runs == 3));
    let first = stats.labels[0].t_comp.expect("T_comp at level 0");
    let last = stats.labels[3].t_comp.expect("T_comp at level 3");
    assert!(last.median > first.median, "{first:?} {last:?}");
    let text = batch::summary_text(&result, &stats, "built-in husky");
    assert!(text.contains("Spearman ρ") && text.contains("terrain_0.45"), "{text}");
}

fn copy_recording(from: &Path, to: PathBuf) -> PathBuf {
    std::fs::create_dir_all(to.parent().expect("parent")).expect("mkdir");
    std::fs::copy(from, &to).expect("copy");
    to
}

/// A directory with two good runs in `good/` and three bad files in `bad/`.
fn mixed_dir() -> (tempfile::TempDir, Vec<PathBuf>) {
    let dir = tempfile::tempdir().expect("tempdir");
    let scratch = dir.path().join("scratch.mcap");
    sim::simulate(&SimConfig::default(), &scratch).expect("simulate");
    let good = vec![
        copy_recording(&scratch, dir.path().join("good/a.mcap")),
        copy_recording(&scratch, dir.path().join("good/b.mcap")),
    ];
    std::fs::remove_file(&scratch).expect("rm");
    let bad = dir.path().join("bad");
    std::fs::create_dir_all(&bad).expect("mkdir");
    std::fs::write(bad.join("garbage.mcap"), b"this is not a recording at all").expect("write");
    std::fs::write(bad.join("empty.bag"), b"").expect("write");
    let bytes = std::fs::read(&good[0]).expect("read");
    std::fs::write(bad.join("header_only.mcap"), &bytes[..20]).expect("write");
    (dir, good)
}

#[test]
fn a_corrupt_file_is_reported_with_its_reason_and_the_rest_analysed() {
    let (dir, good) = mixed_dir();
    let result = run_batch(dir.path());
    let analysed: Vec<&Path> = result.rows.iter().map(|r| r.file.as_path()).collect();
    assert_eq!(analysed, good.iter().map(PathBuf::as_path).collect::<Vec<_>>());
    assert!(result.rows.iter().all(|r| r.label == "good" && r.reached));
    let failed: Vec<String> = result
        .failures
        .iter()
        .map(|f| f.file.file_name().unwrap_or_default().to_string_lossy().into_owned())
        .collect();
    assert_eq!(failed, ["empty.bag", "garbage.mcap", "header_only.mcap"], "{:?}", result.failures);
    let reason = |name: &str| {
        result.failures.iter().find(|f| f.file.ends_with(name)).map(|f| f.reason.clone()).unwrap_or_default()
    };
    assert!(reason("empty.bag").contains("empty"), "{}", reason("empty.bag"));
    assert!(reason("garbage.mcap").contains("MCAP"), "{}", reason("garbage.mcap"));
    assert!(!reason("header_only.mcap").is_empty());
    // The same two runs give the same row, whatever thread analysed them.
    assert_eq!(result.rows[0].average_health, result.rows[1].average_health);
}

#[test]
fn the_command_writes_csv_and_png_and_names_the_skipped_file() {
    let (dir, _) = mixed_dir();
    let csv = dir.path().join("summary.csv");
    let png = dir.path().join("summary.png");
    let out = Command::new(env!("CARGO_BIN_EXE_robot-vitals"))
        .arg("batch")
        .arg(dir.path())
        .arg("--out")
        .arg(&csv)
        .arg("--plot")
        .arg(&png)
        .output()
        .expect("run robot-vitals");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("analysed 2 of 5 recordings") && stdout.contains("garbage.mcap"), "{stdout}");
    let text = std::fs::read_to_string(&csv).expect("csv");
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 3, "{text}");
    assert!(lines[0].starts_with("file,label,reached,t_comp_s,average_health"), "{}", lines[0]);
    assert!(lines[0].ends_with("laser_noise.mean_p"), "{}", lines[0]);
    assert!(lines[1].contains(",good,true,"), "{}", lines[1]);
    let png_bytes = std::fs::read(&png).expect("png");
    assert!(png_bytes.starts_with(b"\x89PNG\r\n\x1a\n") && png_bytes.len() > 10_000);

    // Nothing to analyse at all is an error, with the path named.
    let missing = dir.path().join("nope");
    let out =
        Command::new(env!("CARGO_BIN_EXE_robot-vitals")).arg("batch").arg(&missing).output().expect("run");
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("nope"));
}

#[test]
fn batch_runs_on_the_sample_data_and_on_the_shared_recordings_where_present() {
    let samples = Path::new(env!("CARGO_MANIFEST_DIR")).join("sample_data");
    let result = run_batch(&samples);
    assert!(result.failures.is_empty(), "{:?}", result.failures);
    assert_eq!(result.rows.len(), 5);
    let stuck = result.rows.iter().find(|r| r.file.ends_with("stuck.mcap")).expect("stuck row");
    let nominal = result.rows.iter().find(|r| r.file.ends_with("nominal.mcap")).expect("nominal row");
    // The sample README: the stuck run alarms, the nominal one does not, and takes longer.
    assert!(stuck.adverse_events >= 1 && nominal.adverse_events == 0, "{stuck:?} {nominal:?}");
    assert!(stuck.t_comp_s > nominal.t_comp_s);

    let shared = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data");
    if !shared.is_dir() {
        eprintln!("skipping the shared recordings: {} is absent", shared.display());
        return;
    }
    let result = run_batch(&shared);
    assert!(result.failures.is_empty(), "{:?}", result.failures);
    // The Jackal run as a bag, as ROS 1-in-MCAP and as a rosbag2 directory: the same health.
    assert_eq!(result.rows.len(), 3, "{:?}", result.rows.iter().map(|r| &r.file).collect::<Vec<_>>());
    let h: Vec<f64> = result.rows.iter().map(|r| r.average_health.expect("a health")).collect();
    assert!(h.iter().all(|x| (x - h[0]).abs() < 1e-9), "{h:?}");
}
