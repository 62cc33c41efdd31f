//! `replay --save`: the `.rrd` reads back through the Rerun SDK's own decoder, every column
//! passes the checks of `rerun rrd verify`, every chunk loads into a viewer store, and every
//! series holds exactly the values `analyze --out` writes; on a hand-made recording and on each
//! sample recording.

#![cfg(feature = "viz")]

use crate::common;

use std::collections::BTreeMap;
use std::process::Command;
use std::sync::Arc;

use common::Drive;
use rerun::external::arrow::array::Array as _;
use rerun::external::re_entity_db::EntityDb;
use rerun::external::re_log_encoding::DecoderApp;
use rerun::external::re_log_types::{LogMsg, StoreId, StoreKind};
use rerun::log::Chunk;

/// Entity path → (log time ns, value) rows.
type SeriesRows = BTreeMap<String, Vec<(i64, f64)>>;

/// The rows of every scalar series in the file, and every chunk.
fn read_rrd(path: &std::path::Path) -> (SeriesRows, Vec<Chunk>) {
    let file = std::io::BufReader::new(std::fs::File::open(path).expect("open rrd"));
    let scalars = rerun::Scalars::descriptor_scalars().component;
    let timeline = rerun::TimelineName::from(robot_vitals::viz::TIMELINE);
    let mut series = SeriesRows::new();
    let mut chunks = Vec::new();
    for msg in DecoderApp::decode_eager(file).expect("an rrd file") {
        let msg = msg.expect("every message decodes");
        let LogMsg::ArrowMsg(store, arrow) = msg else { continue };
        if store.kind() != StoreKind::Recording {
            continue;
        }
        let chunk = Chunk::from_arrow_msg(&arrow).expect("every arrow message is a chunk");
        let path = chunk.entity_path().to_string().trim_start_matches('/').to_owned();
        let rows = series.entry(path).or_default();
        let times: Vec<i64> =
            chunk.iter_component_indices(timeline, scalars).map(|(t, _)| t.as_i64()).collect();
        let values: Vec<f64> = chunk.iter_slices::<f64>(scalars).map(|s| s[0]).collect();
        rows.extend(times.into_iter().zip(values));
        chunks.push(chunk);
    }
    (series, chunks)
}

/// The column checks of `rerun rrd verify` (rerun 0.36.3, `commands/rrd/verify.rs`), which the
/// library does not export: every Rerun component is known to this version's reflection and not
/// deprecated, every cell deserialises as its type, and every archetype field exists with that
/// component type.
fn verify_like_rerun_rrd_verify(chunks: &[Chunk]) {
    use rerun::external::re_sdk_types::reflection::{ComponentDescriptorExt as _, generate_reflection};
    let reflection = generate_reflection().expect("reflection");
    let mut checked = 0;
    for chunk in chunks {
        for column in chunk.components().0.values() {
            let d = &column.descriptor;
            let Some(component_type) = d.component_type else { continue };
            assert!(
                component_type.full_name().starts_with("rerun."),
                "{}: non-Rerun component {d}",
                chunk.entity_path()
            );
            let known =
                reflection.components.get(&component_type).unwrap_or_else(|| panic!("unknown component {d}"));
            assert!(known.deprecation_summary.is_none(), "deprecated component {d}");
            for i in 0..column.list_array.len() {
                (known.verify_arrow_array)(column.list_array.value(i).as_ref())
                    .unwrap_or_else(|e| panic!("{}: {d} row {i}: {e}", chunk.entity_path()));
            }
            if let Some(archetype) = d.archetype {
                let a =
                    reflection.archetypes.get(&archetype).unwrap_or_else(|| panic!("unknown archetype {d}"));
                assert!(a.deprecation_summary.is_none(), "deprecated archetype {d}");
                let field =
                    a.field_by_name(d.archetype_field_name()).unwrap_or_else(|| panic!("no field {d}"));
                assert_eq!(field.component_type, component_type, "{d}");
            }
            checked += 1;
        }
    }
    assert!(checked > 20, "verified only {checked} columns");
}

#[test]
fn replay_save_writes_an_rrd_whose_series_equal_analyze_out() {
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("stop_with_scan.mcap");
    Drive { stop: Some((6.0, 8.0)), scan: true, goal_x: 14.0, duration_s: 45.0, ..Default::default() }
        .write(&rec);
    check_replay(&rec, dir.path());
}

#[test]
fn replay_save_on_each_sample_recording_equals_analyze_out() {
    let samples = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("sample_data");
    let mut files: Vec<_> = std::fs::read_dir(&samples)
        .expect("sample_data")
        .filter_map(|e| Some(e.ok()?.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "mcap"))
        .collect();
    files.sort();
    assert!(files.len() >= 5, "{files:?}");
    for rec in files {
        let dir = tempfile::tempdir().unwrap();
        check_replay(&rec, dir.path());
    }
}

/// `rerun rrd verify` on `rrd`, with the `rerun` command of this SDK's version (the PyPI
/// `rerun-sdk==0.36.3` wheel ships it; `.ci/run` installs it). Where there is none, says so and
/// leaves the check to [`verify_like_rerun_rrd_verify`].
fn rerun_rrd_verify(rrd: &std::path::Path) {
    let bin = std::env::var_os("RERUN_BIN").unwrap_or_else(|| "rerun".into());
    let version = Command::new(&bin).arg("--version").output();
    let Ok(version) = version else {
        robot_vitals::testkit::missing_tool(
            "`rerun rrd verify`: no `rerun` command (pip install rerun-sdk==0.36.3)",
        );
        return;
    };
    let version = String::from_utf8_lossy(&version.stdout).into_owned();
    assert!(version.contains("0.36.3"), "`rerun` is not 0.36.3, the SDK's version: {version}");
    let out = Command::new(&bin).args(["rrd", "verify"]).arg(rrd).output().expect("run rerun rrd verify");
    assert!(
        out.status.success(),
        "rerun rrd verify {}: {}{}",
        rrd.display(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Replays `rec` to an `.rrd` and analyses it to JSON, and compares them.
fn check_replay(rec: &std::path::Path, dir: &std::path::Path) {
    let rrd = dir.join("out.rrd");
    let json = dir.join("out.json");
    let bin = env!("CARGO_BIN_EXE_robot-vitals");
    let out = Command::new(bin)
        .args(["replay", rec.to_str().unwrap(), "--save", rrd.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("replayed"));
    let out = Command::new(bin)
        .args(["analyze", rec.to_str().unwrap(), "--out", json.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success());
    let expected: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();

    let (series, chunks) = read_rrd(&rrd);
    let t0_ns = (expected["t_s_log_time_s"].as_f64().unwrap() * 1e9).round() as i64;
    let times_s: Vec<f64> =
        expected["time_s"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    let mut compared = 0;
    let mut check = |path: &str, values: &serde_json::Value| {
        let want: Vec<(f64, f64)> = values
            .as_array()
            .unwrap()
            .iter()
            .zip(&times_s)
            .filter_map(|(v, t)| Some((*t, v.as_f64()?)))
            .collect();
        let got = series.get(path).cloned().unwrap_or_default();
        assert_eq!(got.len(), want.len(), "{path}: row count");
        for ((t_ns, v), (t_s, w)) in got.iter().zip(&want) {
            // The JSON holds the shortest decimal that round-trips; serde_json's default parser
            // may land one ulp off it, so "equal" is within two ulps.
            assert!(
                (v - w).abs() <= 2.0 * f64::EPSILON * v.abs().max(w.abs()),
                "{path} at {t_s} s: {v} vs {w}"
            );
            assert!(((t_ns - t0_ns) as f64 * 1e-9 - t_s).abs() < 1e-6, "{path}: time {t_ns} vs {t_s}");
        }
        compared += want.len();
    };
    for vital in robot_vitals::vitals::REGISTRY {
        for (entity, key) in [("signal", "signal"), ("event", "event"), ("p_suffering", "p")] {
            check(&format!("vitals/{}/{entity}", vital.id()), &expected["vitals"][vital.id()][key]);
        }
    }
    check("health/health", &expected["health"]);
    check("health/p_suffering", &expected["p_suffering"]);
    assert!(compared > 300, "{}: compared only {compared} values", rec.display());
    verify_like_rerun_rrd_verify(&chunks);
    rerun_rrd_verify(&rrd);

    // Everything loads into a viewer store, as `rerun rrd verify` would load it.
    let mut db = EntityDb::new(StoreId::random(StoreKind::Recording, "robot_vitals"));
    for chunk in chunks {
        db.add_chunk(&Arc::new(chunk)).expect("chunk loads into a store");
    }
    for path in
        ["world/ekf/path", "world/scan", "world/robot", "world/goal", "health/adverse_events", "profile"]
    {
        assert!(db.is_logged_entity(&path.into()), "{}: {path} missing from the store", rec.display());
    }
}
