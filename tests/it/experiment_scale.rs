//! The experiment window at scale: 20 one-hour runs at 1 Hz (the paper's rate) in memory, a
//! change of a constant re-analyses all 20 and reaches a viewer store, experiment plots
//! included, in under 50 ms; the session stays under 1 GB resident. It runs alone in a process of
//! its own (`common::run_alone!`), so that the resident size is this session's alone.

#![cfg(feature = "gui")]

use crate::common;

use std::time::Instant;

use robot_vitals::app::tuner::{Tuner, ViewerSink};
use robot_vitals::profile::Profile;
use robot_vitals::vitals;

/// This process's peak resident size, bytes (Linux; `None` elsewhere).
fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

#[test]
fn a_change_reaches_the_store_for_20_one_hour_runs_in_under_50_ms_within_1_gb() {
    common::run_alone!(a_change_reaches_the_store_for_20_one_hour_runs_in_under_50_ms_within_1_gb);
    let profile = Profile::built_in("husky").expect("husky");
    assert_eq!(profile.sampling.rate_hz, 1.0);
    let experiment = robot_vitals::testkit::ticks::patrol_experiment(20, 3600.0, 1.0, &profile);
    assert!(experiment.runs.iter().all(|r| r.analysis.len() == 3601));
    let mut tuner = Tuner::with_experiment(experiment, profile, None, "husky".into());
    let mut store = common::viewer::Store::new();
    store.replace(tuner.full_update().expect("full update"));

    let velocity = vitals::by_id("velocity").expect("velocity");
    let mut worst = 0.0f64;
    for (round, a) in [3.0, 1.0, 4.0, 1.5, 2.5].into_iter().enumerate() {
        let started = Instant::now();
        tuner.profile.set_param(velocity, "a", a);
        tuner.apply(&mut store).expect("apply");
        let ms = started.elapsed().as_secs_f64() * 1e3;
        eprintln!("round {round}: 20 runs re-analysed and in the store in {ms:.1} ms");
        worst = worst.max(ms);
    }
    // Every run was re-analysed: each analysis is under the new profile.
    assert!(tuner.runs().iter().all(|r| r.analysis.profile() == &tuner.profile));
    // The store holds every run's new health, one row per defined tick, no old rows beside them.
    for (k, run) in tuner.runs().iter().enumerate() {
        let rows = store.0.storage_engine().store().num_physical_temporal_events_for_component_on_timeline(
            &robot_vitals::viz::TASK_TIMELINE.into(),
            &robot_vitals::viz::experiment::health_path(k).as_str().into(),
            rerun::Scalars::descriptor_scalars().component,
        );
        assert_eq!(rows, run.analysis.health().iter().flatten().count() as u64, "run {k}");
    }
    // And the figures are of the profile now: the per-label average health is the runs'.
    let figures = &tuner.experiment.as_ref().expect("experiment").figures;
    for (row, run) in figures.rows.iter().zip(tuner.runs()) {
        assert_eq!(row.average_health, run.analysis.summary().average_health);
    }
    let peak = peak_rss_bytes();
    if let Some(bytes) = peak {
        eprintln!("peak resident {:.0} MB", bytes as f64 / 1e6);
        assert!(bytes < 1_000_000_000, "peak resident {bytes} B");
    } else {
        eprintln!("no /proc/self/status here: resident size not checked");
    }
    assert!(worst < 50.0, "slowest change took {worst:.1} ms");
}
