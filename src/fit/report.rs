//! What a fit says about itself: the header of the saved profile and the `--report` table.

use std::fmt::Write as _;
use std::path::PathBuf;

use super::{FitOptions, FitResult, Outcome};

/// What a fit was made from, for the header of the saved profile.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FitSources {
    /// Where the base profile came from (a file, or `built-in husky`).
    pub base: String,
    /// The nominal recordings used.
    pub nominal: Vec<PathBuf>,
    /// The degraded recordings used, and whether each had fault windows.
    pub degraded: Vec<(PathBuf, bool)>,
}

/// `2025-06-15T12:34:56Z` for a time since the epoch (UTC, to the second).
pub fn utc_timestamp(time: std::time::SystemTime) -> String {
    // Before the epoch (a clock set wrong) reads as the epoch, as a header needs no more.
    let time = time.max(std::time::UNIX_EPOCH);
    humantime::format_rfc3339_seconds(time).to_string()
}

fn names(paths: &[PathBuf]) -> String {
    const SHOWN: usize = 8;
    let mut s: Vec<String> = paths.iter().take(SHOWN).map(|p| p.display().to_string()).collect();
    if paths.len() > SHOWN {
        s.push(format!("… and {} more", paths.len() - SHOWN));
    }
    s.join(", ")
}

/// `0.123`, or `undefined`.
fn rho_text(r: Option<f64>) -> String {
    r.map_or("undefined".to_owned(), |r| format!("{r:.3}"))
}

impl FitResult {
    /// The lines about the ρ search (header and report alike), naming the runs by `paths`
    /// (the nominal runs, then the degraded ones, as given to the fit).
    fn rho_lines(&self, paths: &[PathBuf]) -> Vec<String> {
        let Some(r) = &self.rho else { return Vec::new() };
        let name =
            |i: &usize| paths.get(*i).map_or_else(|| format!("run {}", i + 1), |p| p.display().to_string());
        let mut h = vec![format!(
            "ρ(average health, T_comp) search: start {}, in-sample {}{}.",
            rho_text(r.before),
            rho_text(r.after),
            match &r.cross_validated {
                Some(cv) => format!(", cross-validated ({} folds over runs) {}", cv.folds, rho_text(cv.rho)),
                None => ", not cross-validated (fewer than 4 runs)".to_owned(),
            }
        )];
        if let Some(cv) = &r.cross_validated {
            h.push(if cv.better_than_start {
                "The cross-validated ρ is better than the start's: the searched constants are written."
                    .to_owned()
            } else {
                "The cross-validated ρ is not better than the start's: the starting constants are written."
                    .to_owned()
            });
        }
        if !r.unreached.is_empty() {
            let list: Vec<String> = r.unreached.iter().map(name).collect();
            h.push(format!(
                "Runs that did not reach their goal, ranked as the slowest (tied) ({}): {}",
                list.len(),
                list.join(", ")
            ));
        }
        if !r.no_health.is_empty() {
            let list: Vec<String> = r.no_health.iter().map(name).collect();
            h.push(format!("Runs left out of ρ, with no health ({}): {}", list.len(), list.join(", ")));
        }
        h
    }

    /// The header comment lines of the saved profile: what it was fitted on, when, with which
    /// options, and how each threshold and constant moved, of the profile as written.
    pub fn header(&self, sources: &FitSources, options: &FitOptions) -> Vec<String> {
        let mut h = vec![
            format!(
                "Fitted by robot-vitals {} `fit` at {} from {}.",
                env!("CARGO_PKG_VERSION"),
                utc_timestamp(std::time::SystemTime::now()),
                sources.base
            ),
            format!("Nominal runs ({}): {}", sources.nominal.len(), names(&sources.nominal)),
        ];
        if !sources.degraded.is_empty() {
            let paths: Vec<PathBuf> = sources.degraded.iter().map(|(p, _)| p.clone()).collect();
            let windowed = sources.degraded.iter().filter(|(_, w)| *w).count();
            h.push(format!(
                "Degraded runs ({}, {windowed} with fault windows): {}",
                paths.len(),
                names(&paths)
            ));
        }
        if options.thresholds {
            h.push(
                "Thresholds first, each from its vital's nominal signal: factor × a quantile of its distribution."
                    .into(),
            );
        }
        h.push(format!(
            "Rule: P ≤ {} at the {}th percentile of each vital's nominal events (larger = worse), P = 0.5 at \
             the {}th percentile x_h + max({} × (x_h − median), min gap){}.",
            options.target_p,
            options.quantile * 100.0,
            options.half_quantile * 100.0,
            options.margin,
            if sources.degraded.is_empty() {
                ""
            } else {
                "; moved where that separates degraded ticks better (balanced accuracy)"
            }
        ));
        if !self.thresholds.is_empty() {
            h.push("Thresholds moved (old -> new):".into());
            h.extend(self.thresholds.iter().map(|t| format!("  {}", t.line())));
        }
        if self.changes.is_empty() {
            h.push("No P constant moved.".into());
        } else {
            h.push("Moved (old -> new):".into());
            for c in &self.changes {
                h.push(format!("  vitals.{}.{}: {} -> {}  ({})", c.vital, c.key, c.old, c.new, c.by.name()));
            }
        }
        for v in &self.vitals {
            if let Outcome::Skipped(why) = &v.outcome {
                h.push(format!("  {} kept: {why}", v.id));
            }
        }
        let mut paths = sources.nominal.clone();
        paths.extend(sources.degraded.iter().map(|(p, _)| p.clone()));
        h.extend(self.rho_lines(&paths));
        let (b, a) = self.nominal_health;
        h.push(format!(
            "Adverse events on the nominal runs: {} ({:.0} s) with the base, {} ({:.0} s) fitted.",
            b.adverse_events, b.adverse_seconds, a.adverse_events, a.adverse_seconds
        ));
        let (b, a) = self.degraded_health;
        if b.runs > 0 {
            h.push(format!(
                "Degraded runs with an adverse event during or just after their fault: {} of {} with the base, {} fitted.",
                b.runs_caught, b.runs, a.runs_caught
            ));
        }
        h
    }

    /// The `--report`: the thresholds moved, per vital the separation before and after (and the
    /// leave-one-run-out false alarms), the ρ search, and the adverse events; `paths` name the
    /// runs (nominal, then degraded) where the ρ search lists some.
    pub fn report_text(&self, paths: &[PathBuf]) -> String {
        let pct = |x: Option<f64>| x.map(|v| format!("{:.1}%", v * 100.0)).unwrap_or_else(|| "–".into());
        let num = |x: Option<f64>| x.map(|v| format!("{v:.3}")).unwrap_or_else(|| "–".into());
        let mut out = String::new();
        for t in &self.thresholds {
            let _ = writeln!(out, "threshold {}", t.line());
        }
        let _ = writeln!(
            out,
            "{:<14} {:<10} {:>7} {:>7} {:>7} {:>7}   {:>17} {:>9} {:>17} {:>17} {:>15}",
            "vital",
            "fit",
            "x_q",
            "x_h",
            "x_max",
            "x_0.5",
            "false alarms",
            "LOO",
            "P at x_q",
            "detected",
            "bal. accuracy"
        );
        for v in &self.vitals {
            let how = match &v.outcome {
                Outcome::Nominal => "nominal",
                Outcome::Separation => "separation",
                Outcome::Skipped(_) => "kept",
            };
            let arrow = |a: String, b: String| format!("{a} → {b}");
            let _ = writeln!(
                out,
                "{:<14} {:<10} {:>7} {:>7} {:>7} {:>7}   {:>17} {:>9} {:>17} {:>17} {:>15}",
                v.id,
                how,
                num(v.nominal_quantile),
                num(v.nominal_high),
                num(v.nominal_max),
                num(v.half_point),
                arrow(pct(v.before.false_alarm_rate), pct(v.after.false_alarm_rate)),
                pct(v.loo_false_alarm_rate),
                arrow(num(v.before.p_at_quantile), num(v.after.p_at_quantile)),
                arrow(pct(v.before.detection_rate), pct(v.after.detection_rate)),
                arrow(num(v.before.balanced_accuracy), num(v.after.balanced_accuracy)),
            );
            if let Outcome::Skipped(why) = &v.outcome {
                let _ = writeln!(out, "{:<14}   kept: {why}", "");
            }
        }
        let _ = writeln!(
            out,
            "(x: the event oriented so that larger is worse, jerk |e|, goal progress −e; x_h the half point's \
             quantile; LOO: false alarms of the rule fitted without the run, each nominal run left out in turn)"
        );
        for c in self.changes.iter().filter(|c| c.by == super::Step::RhoSearch) {
            let _ = writeln!(out, "ρ search: vitals.{}.{}: {} → {}", c.vital, c.key, c.old, c.new);
        }
        for line in self.rho_lines(paths) {
            let _ = writeln!(out, "{line}");
        }
        let (b, a) = self.nominal_health;
        let _ = writeln!(
            out,
            "adverse events on {} nominal runs: {} ({:.0} s) with the base → {} ({:.0} s) fitted",
            b.runs, b.adverse_events, b.adverse_seconds, a.adverse_events, a.adverse_seconds
        );
        let (b, a) = self.degraded_health;
        if b.runs > 0 {
            let _ = writeln!(
                out,
                "degraded runs with an adverse event during or just after their fault: {} of {} with the base → {} fitted",
                b.runs_caught, b.runs, a.runs_caught
            );
        }
        for n in &self.notes {
            let _ = writeln!(out, "note: {n}");
        }
        out
    }
}
