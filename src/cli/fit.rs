//! `fit`: a profile fitted to nominal (and degraded) runs, its alarm chosen with `--alarm`.

use super::*;

pub(super) fn fit(
    nominal: &[PathBuf],
    degraded: &[PathBuf],
    (base, topics): (&str, &[TopicOverride]),
    out: &std::path::Path,
    name: Option<String>,
    options: &crate::fit::FitOptions,
    (report, alarm_grace, alarm_only): (bool, Option<f64>, bool),
) -> Result<()> {
    options.validate()?;
    if let Some(g) = alarm_grace {
        crate::evaluate::check_grace(g)?;
    }
    let nominal_files = crate::batch::collect_recordings(nominal)?;
    let degraded_files =
        if degraded.is_empty() { Vec::new() } else { crate::batch::collect_recordings(degraded)? };
    let all: Vec<PathBuf> = nominal_files.iter().chain(&degraded_files).cloned().collect();
    check_outputs(&[Some(out)], &all)?;
    let (base_profile, source) = load_profile(base, topics, &all)?;
    let windows: Vec<Option<Vec<(f64, f64)>>> =
        degraded_files.iter().map(|f| crate::faults::read_fault_windows(f)).collect::<Result<_, _>>()?;
    let bar = count_bar("analysing", nominal_files.len() + degraded_files.len());
    let analyse = |files: &[PathBuf]| {
        crate::batch::analyze_all(files, &base_profile, &|| bar.inc(1), &|file, _info, analysis| {
            (file.to_owned(), analysis)
        })
    };
    let nominal_runs = analyse(&nominal_files);
    let degraded_runs = analyse(&degraded_files);
    bar.finish_and_clear();
    let mut sources = crate::fit::FitSources { base: source, ..Default::default() };
    let mut nominal_analyses = Vec::new();
    for r in nominal_runs {
        match r {
            Ok((file, analysis)) => {
                sources.nominal.push(file);
                nominal_analyses.push(analysis);
            }
            Err(f) => eprintln!("skipped {}: {}", f.file.display(), f.reason),
        }
    }
    let mut degraded_analyses = Vec::new();
    for (r, w) in degraded_runs.into_iter().zip(windows) {
        match r {
            Ok((file, analysis)) => {
                sources.degraded.push((file, w.is_some()));
                degraded_analyses.push((analysis, w));
            }
            Err(f) => eprintln!("skipped {}: {}", f.file.display(), f.reason),
        }
    }
    if nominal_analyses.is_empty() {
        anyhow::bail!("no nominal recording could be analysed");
    }
    let nominal_refs: Vec<&crate::analysis::Analysis> = nominal_analyses.iter().collect();
    let degraded_refs: Vec<crate::fit::Degraded<'_>> = degraded_analyses
        .iter()
        .map(|(a, w)| crate::fit::Degraded { analysis: a, windows: w.as_deref() })
        .collect();
    // Every step (thresholds, curves, the ρ search) is done before the header is written, so
    // that the header describes the profile in the file.
    let (mut profile, mut header, result) = if alarm_only {
        let header = vec![
            format!(
                "Alarm chosen by robot-vitals {} `fit --alarm-only` at {} from {}; its vital constants are the base's.",
                env!("CARGO_PKG_VERSION"),
                crate::fit::utc_timestamp(std::time::SystemTime::now()),
                sources.base
            ),
            format!("Nominal runs: {}; degraded runs: {}.", sources.nominal.len(), sources.degraded.len()),
        ];
        (base_profile.clone(), header, None)
    } else {
        let mut result = crate::fit::fit(&nominal_refs, &degraded_refs, &base_profile, options);
        result.profile.robot.name =
            name.clone().unwrap_or_else(|| format!("{} (fitted)", base_profile.robot.name));
        let header = result.header(&sources, options);
        (result.profile.clone(), header, Some(result))
    };
    if let Some(name) = name.filter(|_| alarm_only) {
        profile.robot.name = name;
    }
    if let Some(grace_s) = alarm_grace {
        // A degraded run without a fault file has no windows to score against: left out.
        let runs: Vec<crate::fit::AlarmRun<'_>> = nominal_analyses
            .iter()
            .map(|a| crate::fit::AlarmRun { analysis: a, windows: &[] })
            .chain(
                degraded_analyses
                    .iter()
                    .filter_map(|(a, w)| Some(crate::fit::AlarmRun { analysis: a, windows: w.as_deref()? })),
            )
            .collect();
        let fitted = crate::fit::fit_alarm(&runs, &profile, grace_s, 5);
        profile.health.alarm = fitted.alarm.clone();
        let line = alarm_fit_line(&fitted);
        println!("{line}");
        header.push(line);
    }
    profile.save(out, &header)?;
    if let Some(result) = &result {
        for t in &result.thresholds {
            println!("{}: {} → {}", t.key, t.old, t.new);
        }
        for c in &result.changes {
            println!("vitals.{}.{}: {} → {}", c.vital, c.key, c.old, c.new);
        }
        if result.changes.is_empty() && result.thresholds.is_empty() {
            println!("no constant moved");
        }
        let mut paths = sources.nominal.clone();
        paths.extend(sources.degraded.iter().map(|(p, _)| p.clone()));
        if report {
            print!("{}", result.report_text(&paths));
        } else if let Some(line) = header.iter().find(|l| l.starts_with("ρ(")) {
            println!("{line}");
        }
    }
    println!("wrote {}", out.display());
    Ok(())
}

/// What `fit --alarm` prints and writes into the profile's header: the rule chosen and its
/// figures held out.
pub(super) fn alarm_fit_line(f: &crate::fit::AlarmFit) -> String {
    let d = &f.held_out;
    let pct = d.rate.map_or("–".to_owned(), |r| format!("{:.0} %", 100.0 * r));
    let fa = d.false_alarms_per_hour.map_or("–".to_owned(), |x| format!("{x:.2}"));
    let delay = |v: Option<f64>| v.map_or("–".to_owned(), |x| format!("{x:.1}"));
    let a = &f.alarm;
    let rule = match a.rule {
        crate::settings::AlarmKind::Persistence => {
            format!(
                "persistence (P > {} for {} ticks, clear ≤ {} for {})",
                a.p_on, a.ticks, a.p_off, a.clear_ticks
            )
        }
        crate::settings::AlarmKind::Cusum => format!("cusum (κ {}, h {})", a.cusum_slack, a.cusum_threshold),
        other => other.key().to_owned(),
    };
    format!(
        "Alarm: {rule}, chosen of {} candidates; held out over {} folds: {}/{} fault windows ({pct}), {fa} false alarms/h over {:.2} h, delay median {} s, p90 {} s.",
        f.candidates,
        f.folds,
        d.detected,
        d.windows,
        d.hours,
        delay(d.delay_median_s),
        delay(d.delay_p90_s)
    )
}
