//! Testing the paper's claims on ground truth (`robot-vitals evaluate`): given recordings with
//! fault windows beside them (`<recording>.faults.yaml`, seconds since t_s, as `simulate`
//! writes them), how well does the health, and each vital alone, find the faults; does the
//! average health order the runs by their T_comp (Spearman's ρ), which vitals carry that, and
//! how do the combination modes and alarm rules compare; and where the runs carry a level,
//! does the health fall with it.
//!
//! Every variant of the profile is an [`Analysis::update`] of the one analysis of each
//! recording (cached stages), never a second read; so are the other profiles compared with it
//! (`--compare`: the same figures under each, on the same runs). Runs that did not reach their goal are
//! counted and listed; a run with no fault file counts for ρ and the trend only.
//!
//! Over 600 lines: detection, false alarms, delay and the Jonckheere–Terpstra test are one
//! scoring of runs against their fault windows, each step a function of its own.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::analysis::Analysis;
use crate::batch::{self, Failure, Row};
use crate::health::Combine;
use crate::profile::Profile;
use crate::settings::AlarmKind;
use crate::stats::{self, Jonckheere, Spearman};
use crate::vitals::registry;

/// A vital's P above this is its own alarm, when the vital is scored alone.
pub const VITAL_ALARM_P: f64 = 0.5;
/// Default `--grace`, seconds: an event may start this long after its window ends (the
/// health's window lags the fault) and still count as catching it.
pub const DEFAULT_GRACE_S: f64 = 5.0;

/// Why an evaluation could not be made.
#[derive(Debug, thiserror::Error)]
pub enum EvaluateError {
    /// The recordings could not be collected.
    #[error(transparent)]
    Batch(#[from] batch::BatchError),
    /// A fault-window file could not be read.
    #[error(transparent)]
    Faults(#[from] crate::faults::FaultsError),
    /// The grace is not a number of seconds ≥ 0.
    #[error("--grace {0}: expected a number of seconds ≥ 0")]
    Grace(f64),
    /// No recording could be analysed.
    #[error("no recording could be analysed")]
    NothingAnalysed,
    /// A profile to compare reads the recordings otherwise than the one evaluated: its runs
    /// would have to be read again, and would not be the same runs.
    #[error("--compare {profile}: its sampling, topics and goal must be those of the profile evaluated")]
    CompareResamples {
        /// The profile to compare.
        profile: String,
    },
    /// The report could not be written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

/// How one run's events met its fault windows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunDetection {
    /// Per fault window (in the order given, windows that start after the analysis ends left
    /// out): seconds from its start to the first event that starts inside it or within the
    /// grace after it; `None` when no event does.
    pub delays_s: Vec<Option<f64>>,
    /// Events that start outside every window and its grace.
    pub false_alarms: usize,
    /// Seconds analysed.
    pub duration_s: f64,
}

/// Scores events against fault windows: the pure core of `evaluate`. `event_starts_s` are the
/// events' start times and `windows` the [start_s, end_s] fault windows, both seconds since
/// t_s; `duration_s` the seconds analysed. A window is detected by an event that starts in
/// [start_s, end_s + grace_s]; its delay is from its start to the first such event. An event
/// that starts in no window's [start_s, end_s + grace_s] is a false alarm. Windows that start
/// after `duration_s` are left out: the analysis, which ends at T_comp, cannot see them.
pub fn detect(event_starts_s: &[f64], windows: &[(f64, f64)], duration_s: f64, grace_s: f64) -> RunDetection {
    let windows: Vec<(f64, f64)> = windows.iter().copied().filter(|(s, _)| *s <= duration_s).collect();
    let inside = |t: f64, (s, e): (f64, f64)| t >= s && t <= e + grace_s;
    let delays_s = windows
        .iter()
        .map(|w| event_starts_s.iter().copied().filter(|t| inside(*t, *w)).reduce(f64::min).map(|t| t - w.0))
        .collect();
    let false_alarms = event_starts_s.iter().filter(|t| !windows.iter().any(|w| inside(**t, *w))).count();
    RunDetection { delays_s, false_alarms, duration_s }
}

/// Detection figures over many runs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Detection {
    /// Fault windows.
    pub windows: usize,
    /// Of which detected.
    pub detected: usize,
    /// detected / windows; `None` without windows.
    pub rate: Option<f64>,
    /// Events that started outside every window and its grace.
    pub false_alarms: usize,
    /// Hours analysed over the runs scored.
    pub hours: f64,
    /// false_alarms / hours; `None` when nothing was analysed.
    pub false_alarms_per_hour: Option<f64>,
    /// Median delay from window start to event start over the detected windows, seconds.
    pub delay_median_s: Option<f64>,
    /// 90th percentile of the delay (linear interpolation), seconds.
    pub delay_p90_s: Option<f64>,
}

impl Detection {
    /// The figures of `runs` together.
    pub fn total(runs: &[RunDetection]) -> Self {
        let delays: Vec<f64> = runs.iter().flat_map(|r| r.delays_s.iter().flatten().copied()).collect();
        let windows = runs.iter().map(|r| r.delays_s.len()).sum();
        let false_alarms = runs.iter().map(|r| r.false_alarms).sum();
        let hours = runs.iter().map(|r| r.duration_s).sum::<f64>() / 3600.0;
        Self {
            windows,
            detected: delays.len(),
            rate: (windows > 0).then(|| delays.len() as f64 / windows as f64),
            false_alarms,
            hours,
            false_alarms_per_hour: (hours > 0.0).then(|| false_alarms as f64 / hours),
            delay_median_s: stats::quantile(&delays, 0.5),
            delay_p90_s: stats::quantile(&delays, 0.9),
        }
    }
}

/// The start times of a vital's own "events": the maximal runs of ticks with P above
/// [`VITAL_ALARM_P`] (an unobserved tick ends a run), seconds since t_s.
pub fn vital_event_starts(p: &[Option<f64>], dt_s: f64) -> Vec<f64> {
    let above = |k: usize| p[k].is_some_and(|p| p > VITAL_ALARM_P);
    (0..p.len()).filter(|&k| above(k) && (k == 0 || !above(k - 1))).map(|k| k as f64 * dt_s).collect()
}

/// A run's level: the number the label ends in, a unit of letters after it allowed
/// (`terrain_0.30` → 0.30, `stuck_10s` → 10, `noise_0.10m` → 0.10); `None` when it has none.
pub fn level_of(label: &str) -> Option<f64> {
    let body = label.trim_end_matches(|c: char| c.is_ascii_alphabetic());
    let start = body.rfind(|c: char| !(c.is_ascii_digit() || c == '.')).map_or(0, |i| i + 1);
    let number = body[start..].trim_start_matches('.');
    if number.is_empty() || !number.starts_with(|c: char| c.is_ascii_digit()) {
        return None;
    }
    number.parse().ok()
}

/// One recording as `evaluate` sees it.
#[derive(Debug, Clone)]
pub struct Run {
    /// The recording.
    pub file: PathBuf,
    /// Its label (the folder it sits in).
    pub label: String,
    /// Its fault windows; `None` without a fault file.
    pub windows: Option<Vec<(f64, f64)>>,
    /// Its analysis under the profile evaluated.
    pub analysis: Analysis,
}

/// The figures of one profile variant over every run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Variant {
    /// ρ(average health, T_comp) over the reached runs; `None` when undefined.
    pub spearman: Option<Spearman>,
    /// The health's adverse events against the fault windows (runs with a fault file).
    pub detection: Detection,
}

/// One vital's figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VitalFigures {
    /// The vital.
    pub vital: String,
    /// Its P above [`VITAL_ALARM_P`] as its own alarm, against the fault windows.
    pub detection: Detection,
    /// ρ(average health, T_comp) with this vital disabled; `None` when undefined.
    pub spearman_without: Option<Spearman>,
}

/// One combination mode under one alarm rule.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModeFigures {
    /// How the vitals' P combine.
    pub combine: Combine,
    /// `health` (the paper's rule alone) or `health+suffering`.
    pub rule: String,
    /// The suffering rule's level, when on.
    pub alarm_p_above: Option<f64>,
    /// Its figures.
    pub figures: Variant,
}

/// One alarm rule (`health.alarm.rule`) with the profile's other constants.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RuleFigures {
    /// The rule.
    pub rule: AlarmKind,
    /// Its adverse events against the fault windows (ρ does not depend on the rule).
    pub detection: Detection,
}

/// Another profile's figures on the same runs (`evaluate --compare`): what [`Report::health`]
/// and [`Report::vitals`] are for the profile evaluated.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Compared {
    /// Where the profile came from.
    pub profile: String,
    /// Its ρ(average health, T_comp) and its health's detection.
    pub health: Variant,
    /// Each vital alone under it, and it without the vital.
    pub vitals: Vec<VitalFigures>,
}

/// The trend across levels.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Trend {
    /// Runs with a level and an average health (reached or not: a run that never arrived is
    /// often the most degraded).
    pub runs: usize,
    /// The levels, ascending, with the number of runs at each.
    pub levels: Vec<(f64, usize)>,
    /// Spearman's ρ(average health, level).
    pub spearman: Option<Spearman>,
    /// The Jonckheere–Terpstra test, one-sided for a health that falls as the level rises.
    pub jonckheere: Option<Jonckheere>,
}

/// What `evaluate` reports.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// Where the profile came from.
    pub profile: String,
    /// The grace, seconds.
    pub grace_s: f64,
    /// Recordings analysed.
    pub runs: usize,
    /// Of which reached their goal.
    pub reached: usize,
    /// The runs that did not reach their goal: in the detection figures, not in ρ.
    pub not_reached: Vec<PathBuf>,
    /// The runs with no fault file: in ρ and the trend, not in the detection figures.
    pub without_faults: Vec<PathBuf>,
    /// The recordings that could not be analysed.
    pub failures: Vec<Failure>,
    /// The profile as given.
    pub health: Variant,
    /// The profile's alarm rule (what `health` was scored under).
    pub alarm_rule: AlarmKind,
    /// Each vital alone, and the profile without it.
    pub vitals: Vec<VitalFigures>,
    /// Each combination mode × each alarm rule.
    pub modes: Vec<ModeFigures>,
    /// Each alarm rule of `health.alarm.rule` under the profile's combination and constants.
    pub rules: Vec<RuleFigures>,
    /// Where every run's label ends in a number.
    pub trend: Option<Trend>,
    /// The other profiles compared with it, in the order given.
    pub compared: Vec<Compared>,
}

/// Each run's summary row, as `batch` makes it.
pub fn rows(runs: &[Run]) -> Vec<Row> {
    runs.iter().map(|r| Row::new(&r.file, r.label.clone(), &r.analysis)).collect()
}

/// The health's detection figures over the runs that have fault windows, as they stand.
pub fn health_detection(runs: &[Run], grace_s: f64) -> Detection {
    let detections: Vec<RunDetection> = runs
        .iter()
        .filter_map(|run| {
            let windows = run.windows.as_ref()?;
            let starts: Vec<f64> = run.analysis.adverse_events().iter().map(|e| e.start_s).collect();
            Some(detect(&starts, windows, run.analysis.summary().duration_s, grace_s))
        })
        .collect();
    Detection::total(&detections)
}

/// The figures of `runs` under `profile` (each analysis brought up to date with it).
fn variant(runs: &mut [Run], profile: &Profile, grace_s: f64) -> Variant {
    for run in runs.iter_mut() {
        run.analysis.update(profile);
    }
    Variant {
        spearman: batch::experiment_stats(&rows(runs)).spearman,
        detection: health_detection(runs, grace_s),
    }
}

fn without(profile: &Profile, id: &str) -> Profile {
    let mut p = profile.clone();
    p.vitals.entry(id.to_owned()).or_default().enabled = false;
    p
}

fn trend(runs: &[Run]) -> Option<Trend> {
    let points: Vec<(f64, f64)> = runs
        .iter()
        .filter_map(|r| Some((level_of(&r.label)?, r.analysis.summary().average_health?)))
        .collect();
    let mut levels: Vec<f64> = points.iter().map(|p| p.0).collect();
    levels.sort_by(f64::total_cmp);
    levels.dedup();
    if levels.len() < 2 {
        return None;
    }
    let groups: Vec<Vec<f64>> =
        levels.iter().map(|l| points.iter().filter(|p| p.0 == *l).map(|p| p.1).collect()).collect();
    let (level, health): (Vec<f64>, Vec<f64>) = points.iter().copied().unzip();
    Some(Trend {
        runs: points.len(),
        levels: levels.iter().zip(&groups).map(|(l, g)| (*l, g.len())).collect(),
        spearman: stats::spearman(&health, &level),
        jonckheere: stats::jonckheere_decreasing(&groups),
    })
}

/// The health's figures under `profile` and each vital's (alone, and the profile without it),
/// leaving every analysis up to date with `profile`.
fn figures(runs: &mut [Run], profile: &Profile, grace_s: f64) -> (Variant, Vec<VitalFigures>) {
    let spearman_without: Vec<Option<Spearman>> =
        registry().iter().map(|v| variant(runs, &without(profile, v.id()), grace_s).spearman).collect();
    let health = variant(runs, profile, grace_s);
    let vitals = registry()
        .iter()
        .enumerate()
        .zip(spearman_without)
        .map(|((i, v), spearman_without)| {
            let runs: Vec<RunDetection> = runs
                .iter()
                .filter_map(|r| {
                    let starts = vital_event_starts(r.analysis.vital(i).p, r.analysis.ticks().dt_s);
                    Some(detect(&starts, r.windows.as_ref()?, r.analysis.summary().duration_s, grace_s))
                })
                .collect();
            VitalFigures { vital: v.id().to_owned(), detection: Detection::total(&runs), spearman_without }
        })
        .collect();
    (health, vitals)
}

/// Refuses a profile to compare with `profile` that would need the recordings read again
/// ([`crate::analysis::needs_resample`]); `source` names it.
pub fn check_compared(profile: &Profile, other: &Profile, source: &str) -> Result<(), EvaluateError> {
    if crate::analysis::needs_resample(profile, other) {
        return Err(EvaluateError::CompareResamples { profile: source.to_owned() });
    }
    Ok(())
}

/// Evaluates `runs` under `profile` (`source` names it) with `grace_s`, and each profile of
/// `compare` (checked by [`check_compared`]) on the same runs.
pub fn evaluate(
    mut runs: Vec<Run>,
    failures: Vec<Failure>,
    profile: &Profile,
    source: &str,
    grace_s: f64,
    compare: &[(Profile, String)],
) -> Report {
    let modes = Combine::ALL
        .iter()
        .flat_map(|mode| {
            let suffering = profile.health.alarm_p_above.unwrap_or(0.5);
            [None, Some(suffering)].map(|limit| (*mode, limit))
        })
        .collect::<Vec<_>>()
        .into_iter()
        .map(|(combine, alarm_p_above)| {
            let mut p = profile.clone();
            p.health.combine = combine;
            p.health.alarm_p_above = alarm_p_above;
            // This table is of the health's own rules under each combination; the alarm rules
            // of `health.alarm` have theirs.
            p.health.alarm.rule = AlarmKind::Suffering;
            let rule = if alarm_p_above.is_some() { "health+suffering" } else { "health" }.to_owned();
            ModeFigures { combine, rule, alarm_p_above, figures: variant(&mut runs, &p, grace_s) }
        })
        .collect();
    let rules = AlarmKind::ALL
        .iter()
        .map(|rule| {
            let mut p = profile.clone();
            p.health.alarm.rule = *rule;
            RuleFigures { rule: *rule, detection: variant(&mut runs, &p, grace_s).detection }
        })
        .collect();
    let compared = compare
        .iter()
        .map(|(other, name)| {
            let (health, vitals) = figures(&mut runs, other, grace_s);
            Compared { profile: name.clone(), health, vitals }
        })
        .collect();
    // The profile as given last, so that every analysis ends up to date with it.
    let (health, vitals) = figures(&mut runs, profile, grace_s);
    let summaries: Vec<(PathBuf, bool, bool)> =
        runs.iter().map(|r| (r.file.clone(), r.analysis.end().reached, r.windows.is_some())).collect();
    Report {
        profile: source.to_owned(),
        grace_s,
        runs: runs.len(),
        reached: summaries.iter().filter(|s| s.1).count(),
        not_reached: summaries.iter().filter(|s| !s.1).map(|s| s.0.clone()).collect(),
        without_faults: summaries.iter().filter(|s| !s.2).map(|s| s.0.clone()).collect(),
        failures,
        health,
        alarm_rule: profile.health.alarm.rule,
        vitals,
        modes,
        rules,
        trend: trend(&runs),
        compared,
    }
}

/// Analyses the recordings of `files` under `profile` in parallel (as `batch` does), with their
/// fault windows and labels (the folder each sits in); `done` is called as each finishes.
pub fn load(
    files: &[PathBuf],
    profile: &Profile,
    done: &(dyn Fn() + Sync),
) -> Result<(Vec<Run>, Vec<Failure>), EvaluateError> {
    let windows: Vec<Option<Vec<(f64, f64)>>> =
        files.iter().map(|f| crate::faults::read_fault_windows(f)).collect::<Result<_, _>>()?;
    let depth = batch::BatchOptions::default().label_depth;
    let results = batch::analyze_all(files, profile, done, &|file: &Path, _info, analysis| {
        (file.to_owned(), batch::label(file, depth), analysis)
    });
    let (mut runs, mut failures) = (Vec::new(), Vec::new());
    for (result, windows) in results.into_iter().zip(windows) {
        match result {
            Ok((file, label, analysis)) => runs.push(Run { file, label, windows, analysis }),
            Err(failure) => failures.push(failure),
        }
    }
    if runs.is_empty() {
        return Err(EvaluateError::NothingAnalysed);
    }
    Ok((runs, failures))
}

/// Checks `--grace`.
pub fn check_grace(grace_s: f64) -> Result<(), EvaluateError> {
    if grace_s.is_finite() && grace_s >= 0.0 { Ok(()) } else { Err(EvaluateError::Grace(grace_s)) }
}

/// Writes the report as pretty JSON to `path`, atomically ([`crate::output::write_atomic`]).
pub fn save_json(report: &Report, path: &Path) -> Result<(), EvaluateError> {
    let io = |source| EvaluateError::Io { path: path.to_owned(), source };
    let text = serde_json::to_string_pretty(report).map_err(|e| io(std::io::Error::other(e)))?;
    crate::output::write_atomic(path, |f| std::io::Write::write_all(f, (text + "\n").as_bytes())).map_err(io)
}

fn num(v: Option<f64>, digits: usize) -> String {
    v.map_or("–".to_owned(), |v| format!("{v:.digits$}"))
}

fn rho(s: &Option<Spearman>) -> String {
    match s {
        Some(s) => format!("{:+.3} (p = {:.2e}, n = {})", s.rho, s.p_value, s.n),
        None => "undefined".to_owned(),
    }
}

fn detection_cells(d: &Detection) -> String {
    format!(
        "{:>9}  {:>8}  {:>9}  {:>9}  {:>8}",
        format!("{}/{}", d.detected, d.windows),
        num(d.rate.map(|r| 100.0 * r), 0) + if d.rate.is_some() { " %" } else { "" },
        format!("{} ({})", num(d.false_alarms_per_hour, 1), d.false_alarms),
        num(d.delay_median_s, 1),
        num(d.delay_p90_s, 1),
    )
}

const DETECTION_HEAD: &str = "detected      rate  false/h (n)  delay med  p90 (s)";

/// What `evaluate` prints: the runs counted, the detection table, ρ with each vital left out,
/// the modes × rules table and the trend.
pub fn report_text(r: &Report) -> String {
    let mut out = String::new();
    let with_faults = r.runs - r.without_faults.len();
    let _ = writeln!(
        out,
        "evaluated {} recordings with {} ({} reached their goal, {} with fault windows; grace {} s){}",
        r.runs,
        r.profile,
        r.reached,
        with_faults,
        r.grace_s,
        if r.failures.is_empty() { String::new() } else { format!("; {} skipped", r.failures.len()) }
    );
    for f in &r.failures {
        let _ = writeln!(out, "  skipped {}: {}", f.file.display(), f.reason);
    }
    if !r.not_reached.is_empty() {
        let _ = writeln!(
            out,
            "did not reach their goal (left out of ρ, kept in detection): {}",
            r.not_reached.len()
        );
        for f in &r.not_reached {
            let _ = writeln!(out, "  {}", f.display());
        }
    }
    if !r.without_faults.is_empty() {
        let _ = writeln!(out, "no fault file (counted for ρ and the trend only): {}", r.without_faults.len());
        for f in &r.without_faults {
            let _ = writeln!(out, "  {}", f.display());
        }
    }
    let _ = writeln!(out, "\ndetection (an event starting in a fault window or ≤ {} s after it):", r.grace_s);
    let _ = writeln!(out, "{:<22}  {DETECTION_HEAD}", "alarm");
    let _ = writeln!(out, "{:<22}  {}", "health (profile)", detection_cells(&r.health.detection));
    for v in &r.vitals {
        let name = format!("{} P > {VITAL_ALARM_P}", v.vital);
        let _ = writeln!(out, "{name:<22}  {}", detection_cells(&v.detection));
    }
    let _ = writeln!(out, "\nalarm rules (health.alarm.rule; the profile's is {}):", r.alarm_rule.key());
    let _ = writeln!(out, "{:<22}  {DETECTION_HEAD}", "rule");
    for f in &r.rules {
        let mark = if f.rule == r.alarm_rule { " *" } else { "" };
        let _ = writeln!(out, "{:<22}  {}", format!("{}{mark}", f.rule.key()), detection_cells(&f.detection));
    }
    let _ = writeln!(out, "\nSpearman ρ(average health, T_comp) over reached runs:");
    let _ = writeln!(out, "  {:<26}{}", "all vitals", rho(&r.health.spearman));
    for v in &r.vitals {
        let _ = writeln!(out, "  {:<26}{}", format!("without {}", v.vital), rho(&v.spearman_without));
    }
    let _ = writeln!(
        out,
        "\ncombine × the health's rules (the paper's H < alarm_below, or with the suffering rule):"
    );
    let _ = writeln!(out, "{:<30}  {:<34}  {DETECTION_HEAD}", "mode, rule", "ρ(health, T_comp)");
    for m in &r.modes {
        let name = match m.alarm_p_above {
            Some(p) => format!("{}, health+suffering>{p}", m.combine.key()),
            None => format!("{}, health", m.combine.key()),
        };
        let _ = writeln!(
            out,
            "{name:<30}  {:<34}  {}",
            rho(&m.figures.spearman),
            detection_cells(&m.figures.detection)
        );
    }
    if !r.compared.is_empty() {
        compared_text(&mut out, r);
    }
    match &r.trend {
        Some(t) => {
            let levels: Vec<String> = t.levels.iter().map(|(l, n)| format!("{l} ({n})")).collect();
            let _ = writeln!(out, "\ntrend over {} runs at levels {}:", t.runs, levels.join(", "));
            let _ = writeln!(out, "  Spearman ρ(average health, level): {}", rho(&t.spearman));
            match &t.jonckheere {
                Some(j) => {
                    let _ = writeln!(
                        out,
                        "  Jonckheere–Terpstra J = {} (E = {}, Var = {:.3}, z = {:.3}), one-sided p = {:.2e} for health falling as the level rises (normal approximation, tie-corrected)",
                        j.statistic, j.mean, j.variance, j.z, j.p_value
                    );
                }
                None => {
                    let _ = writeln!(out, "  Jonckheere–Terpstra: undefined (every value tied)");
                }
            }
        }
        None => {
            let _ =
                writeln!(out, "\ntrend: none (needs runs at two or more levels, labels ending in a number)");
        }
    }
    out
}

/// The profiles compared side by side: [1] the one evaluated, then those of `--compare`.
fn compared_text(out: &mut String, r: &Report) {
    let all: Vec<(&str, &Variant, &[VitalFigures])> =
        std::iter::once((r.profile.as_str(), &r.health, &r.vitals[..]))
            .chain(r.compared.iter().map(|c| (c.profile.as_str(), &c.health, &c.vitals[..])))
            .collect();
    let _ = writeln!(out, "\nprofiles compared on the same runs:");
    for (i, (name, _, _)) in all.iter().enumerate() {
        let _ = writeln!(out, "  [{}] {name}", i + 1);
    }
    let _ = writeln!(
        out,
        "{:<26}  {:<41}  {DETECTION_HEAD}",
        "profile, alarm", "ρ(health, T_comp) without the vital"
    );
    for (i, (_, health, vitals)) in all.iter().enumerate() {
        let _ = writeln!(
            out,
            "{:<26}  {:<41}  {}",
            format!("[{}] health", i + 1),
            format!("all vitals {}", rho(&health.spearman)),
            detection_cells(&health.detection)
        );
        for v in vitals.iter() {
            let _ = writeln!(
                out,
                "{:<26}  {:<41}  {}",
                format!("[{}] {} P > {VITAL_ALARM_P}", i + 1, v.vital),
                rho(&v.spearman_without),
                detection_cells(&v.detection)
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levels_are_the_number_a_label_ends_in() {
        assert_eq!(level_of("terrain_0.30"), Some(0.30));
        assert_eq!(level_of("stuck_10s"), Some(10.0));
        assert_eq!(level_of("noise_0.10m"), Some(0.10));
        assert_eq!(level_of("exp/slip_0.75"), Some(0.75));
        assert_eq!(level_of("nominal"), None);
        assert_eq!(level_of(""), None);
        assert_eq!(level_of("v."), None);
    }

    #[test]
    fn a_vitals_events_are_its_runs_above_one_half() {
        let p = [Some(0.1), Some(0.6), Some(0.7), None, Some(0.9), Some(0.5), Some(0.51)];
        assert_eq!(vital_event_starts(&p, 2.0), vec![2.0, 8.0, 12.0]);
    }
}
