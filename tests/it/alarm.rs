//! The alarm a robot acts on (`health.alarm`): a recording driven through it, each transition
//! checked against the rule recomputed here from the CSV's own P columns, and one row of
//! `evaluate`'s rule table recomputed the same way, independently of `src/alarm.rs` and
//! `evaluate::detect`.

use std::path::{Path, PathBuf};

use robot_vitals::analysis::{Analysis, analyze_file};
use robot_vitals::profile::Profile;
use robot_vitals::settings::{AlarmKind, AlarmSettings};
use robot_vitals::sim::{self, Condition, Scenario, SimConfig};

fn persistence_profile() -> Profile {
    let mut p = Profile::built_in("husky").unwrap();
    p.health.alarm = AlarmSettings {
        rule: AlarmKind::Persistence,
        p_on: 0.5,
        ticks: 2,
        p_off: 0.3,
        clear_ticks: 2,
        min_duration_s: 4.0,
        ..AlarmSettings::default()
    };
    p
}

/// The CSV of `a`: its header and rows of cells.
fn csv(a: &Analysis) -> (Vec<String>, Vec<Vec<String>>) {
    let mut out = Vec::new();
    robot_vitals::report::write_csv(a, &mut out).unwrap();
    let text = String::from_utf8(out).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(str::to_owned).collect();
    (header, lines.map(|l| l.split(',').map(str::to_owned).collect()).collect())
}

/// The persistence rule with its latch, written from its definition in docs/vitals.md: raised
/// when one vital's P has been above p_on for `ticks` ticks in a row; once raised, cleared on
/// the tick by which every vital's P has been at or below p_off for `clear_ticks` ticks in a
/// row, if it has been raised for at least `min_duration_s`.
fn expected_alarm(header: &[String], rows: &[Vec<String>], a: &AlarmSettings, dt_s: f64) -> Vec<bool> {
    let p_cols: Vec<usize> =
        header.iter().enumerate().filter(|(_, h)| h.ends_with(".p")).map(|(i, _)| i).collect();
    let p = |row: &Vec<String>, c: usize| row[c].parse::<f64>().ok();
    let mut runs = vec![0usize; p_cols.len()];
    let (mut on, mut since, mut clear_run) = (false, 0usize, 0usize);
    let mut out = Vec::new();
    for (k, row) in rows.iter().enumerate() {
        let mut holds = false;
        for (run, c) in runs.iter_mut().zip(&p_cols) {
            *run = if p(row, *c).is_some_and(|v| v > a.p_on) { *run + 1 } else { 0 };
            holds |= *run >= a.ticks;
        }
        let clear = p_cols.iter().all(|c| p(row, *c).is_none_or(|v| v <= a.p_off));
        if !on {
            if holds {
                (on, since, clear_run) = (true, k, 0);
            }
        } else {
            clear_run = if clear { clear_run + 1 } else { 0 };
            if clear_run >= a.clear_ticks && (k - since) as f64 * dt_s >= a.min_duration_s - 1e-9 {
                on = false;
            }
        }
        out.push(on);
    }
    out
}

#[test]
fn a_stuck_robot_raises_the_latched_alarm_and_each_transition_follows_the_rule() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("stuck.mcap");
    sim::simulate(&SimConfig::for_scenario(Scenario::of(&[Condition::Stuck])), &path).unwrap();
    let profile = persistence_profile();
    let (_, a) = analyze_file(&path, &profile, &mut |_| {}).unwrap();
    let (header, rows) = csv(&a);
    let alarm_col = header.iter().position(|h| h == "alarm").unwrap();
    let got: Vec<bool> = rows.iter().map(|r| r[alarm_col] == "persistence").collect();
    let want = expected_alarm(&header, &rows, &profile.health.alarm, a.ticks().dt_s);
    assert_eq!(got, want);
    // The stuck window (10–25 s) raises it, once, within 5 s, and it clears after the robot goes on.
    let raised: Vec<usize> = (0..got.len()).filter(|&k| got[k] && (k == 0 || !got[k - 1])).collect();
    assert_eq!(raised.len(), 1, "raised at {raised:?}");
    let at_s = a.ticks().time_s(raised[0]);
    assert!((10.0..=15.0).contains(&at_s), "raised at {at_s} s");
    assert!(!got[got.len() - 1], "still raised at the end");
    // The adverse events are the raised runs.
    let events = a.adverse_events();
    assert_eq!(events.len(), 1);
    assert_eq!(events[0].start_tick, raised[0]);
}

/// The windows of a fault file (`[[start, end], …]` after its comment lines).
fn windows(path: &Path) -> Vec<(f64, f64)> {
    let text = std::fs::read_to_string(robot_vitals::faults::written_path(path)).unwrap();
    let body: String = text.lines().filter(|l| !l.trim_start().starts_with('#')).collect();
    let nums: Vec<f64> = body
        .split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-' || c == 'e'))
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().unwrap())
        .collect();
    nums.chunks(2).map(|c| (c[0], c[1])).collect()
}

#[test]
fn evaluate_s_persistence_row_is_what_the_csvs_say() {
    let dir = tempfile::tempdir().unwrap();
    sim::experiment(&SimConfig::for_scenario(Scenario::of(&[Condition::Stuck])), dir.path(), 2).unwrap();
    let profile = persistence_profile();
    let files: Vec<PathBuf> = robot_vitals::batch::collect_recordings(&[dir.path().to_owned()]).unwrap();
    let (runs, failures) = robot_vitals::evaluate::load(&files, &profile, &|| {}).unwrap();
    assert!(failures.is_empty());
    let report = robot_vitals::evaluate::evaluate(runs, Vec::new(), &profile, "test", 5.0, &[]);
    let row = report.rules.iter().find(|r| r.rule == AlarmKind::Persistence).unwrap();

    // The same figures from each run's CSV: an alarm starts where the column turns to
    // `persistence`; a window [s, e] is caught by a start in [s, e + 5]; a start in no such
    // span is a false alarm; windows after the analysed span do not count.
    let (mut windows_n, mut caught, mut false_alarms, mut delays) = (0, 0, 0, Vec::new());
    for file in &files {
        let (_, a) = analyze_file(file, &profile, &mut |_| {}).unwrap();
        let (header, rows) = csv(&a);
        let col = header.iter().position(|h| h == "alarm").unwrap();
        let t: Vec<f64> = rows.iter().map(|r| r[0].parse().unwrap()).collect();
        let on: Vec<bool> = rows.iter().map(|r| !r[col].is_empty()).collect();
        let starts: Vec<f64> =
            (0..on.len()).filter(|&k| on[k] && (k == 0 || !on[k - 1])).map(|k| t[k]).collect();
        let end_s = t.last().copied().unwrap_or(0.0);
        let ws: Vec<(f64, f64)> = windows(file).into_iter().filter(|(s, _)| *s <= end_s).collect();
        for (s, e) in &ws {
            windows_n += 1;
            if let Some(first) = starts.iter().copied().filter(|x| *x >= *s && *x <= e + 5.0).reduce(f64::min)
            {
                caught += 1;
                delays.push(first - s);
            }
        }
        false_alarms +=
            starts.iter().filter(|x| !ws.iter().any(|(s, e)| **x >= *s && **x <= e + 5.0)).count();
    }
    assert_eq!(row.detection.windows, windows_n);
    assert_eq!(row.detection.detected, caught);
    assert_eq!(row.detection.false_alarms, false_alarms);
    delays.sort_by(f64::total_cmp);
    let median = if delays.len() % 2 == 1 {
        delays[delays.len() / 2]
    } else {
        (delays[delays.len() / 2 - 1] + delays[delays.len() / 2]) / 2.0
    };
    assert!((row.detection.delay_median_s.unwrap() - median).abs() < 1e-9);
    // Every stuck window is caught (six of the eight runs have one), without a false alarm.
    assert_eq!((windows_n, caught, false_alarms), (6, 6, 0));
}
