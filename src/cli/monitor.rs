//! `monitor`: a running robot over Zenoh, the vitals and health published back.

use super::*;

/// Runs `monitor` until Ctrl-C (or `--duration`), printing warnings as they come.
#[cfg(feature = "live")]
pub(super) fn monitor(args: MonitorArgs, topics: &[TopicOverride]) -> Result<()> {
    use std::sync::Arc;
    use std::sync::atomic::{AtomicBool, Ordering};

    let (profile, source) = load_profile(&args.profile, topics, &[])?;
    if let Some(path) = &args.out
        && !path.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv"))
    {
        anyhow::bail!("{}: monitor --out writes .csv only", path.display());
    }
    #[cfg(feature = "viz")]
    let save = args.save.as_deref();
    #[cfg(not(feature = "viz"))]
    let save: Option<&std::path::Path> = None;
    let outputs: Vec<&std::path::Path> =
        [args.out.as_deref(), args.link.record.as_deref(), save].into_iter().flatten().collect();
    args.link.check_outputs(&args.profile, &outputs)?;
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = Arc::clone(&stop);
        // A second handler (a program that set one) is not an error worth stopping for.
        let _ = ctrlc::set_handler(move || stop.store(true, Ordering::Relaxed));
    }
    let duration =
        args.duration.filter(|d| d.is_finite() && *d >= 0.0).map(std::time::Duration::from_secs_f64);
    let options = args.link.options(profile, args.out.clone(), duration);
    eprintln!(
        "monitoring {} topic(s) of profile {source} over {}; Ctrl-C stops",
        crate::sampling::LiveSampler::new(&options.profile).topics().count(),
        args.link.describe(),
    );
    #[cfg(feature = "viz")]
    let mut rerun_sink =
        crate::live::viz::RerunSink::open(args.spawn, args.connect_rerun.as_deref(), args.save.as_deref())?;
    let mut sinks: Vec<&mut dyn crate::live::LiveSink> = Vec::new();
    #[cfg(feature = "viz")]
    if let Some(sink) = rerun_sink.as_mut() {
        sinks.push(sink);
    }
    let report = crate::live::run(&options, &stop, &mut sinks, &mut |w| eprintln!("{w}"))?;
    let s = report.stats;
    println!(
        "monitored {} ticks: {} message(s) received, {} sampled, {} undecodable, {} of a wrong type, {} dropped; {} published{}",
        report.analysis.len(),
        s.received,
        s.used,
        s.undecodable,
        s.wrong_type,
        report.dropped,
        report.published,
        report.recorded.map(|n| format!(", {n} recorded")).unwrap_or_default()
    );
    Ok(())
}
