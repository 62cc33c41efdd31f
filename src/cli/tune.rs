//! `tune`: the tuning window, on recordings, an experiment or (`--live`) a running robot.

use super::*;

/// Reads the recordings (with a progress bar), or starts the monitor with `--live`, and opens
/// the tuning window.
#[cfg(feature = "gui")]
pub(super) fn tune(args: TuneArgs, topics: &[TopicOverride]) -> Result<()> {
    #[cfg(feature = "live")]
    if args.live {
        return tune_live(&args, topics);
    } else if args.link.any() {
        return Err(LiveUsage("the connection flags (--connect, --record, ...) need --live".into()).into());
    }
    let (inputs, spec) = (&args.recordings, args.profile.as_str());
    let files = crate::batch::collect_recordings(inputs)?;
    let (file_profile, path) = load_file_profile(spec)?;
    let mut profile = file_profile.clone();
    apply_topics(&mut profile, topics, &files)?;
    let mut tuner = if let ([input], [one]) = (inputs.as_slice(), files.as_slice())
        && input == one
    {
        let bar = progress_bar("reading");
        let tuner = crate::app::tuner::Tuner::load_with(one, profile, path, spec, &mut fraction_on(&bar))?;
        bar.finish_and_clear();
        tuner
    } else {
        let bar = count_bar("reading", files.len());
        let tuner = crate::app::tuner::Tuner::load_inputs_with(&files, profile, path, spec, &|| bar.inc(1))?;
        bar.finish_and_clear();
        for f in tuner.failures() {
            eprintln!("left out {}: {}", f.file.display(), f.reason);
        }
        tuner
    };
    // The overrides are an edit of the profile: marked dirty, and saved with it.
    tuner.file_profile = file_profile;
    crate::app::run(tuner)
}

/// `tune --live`: the monitor on a thread, the window on its snapshots; Ctrl-C or closing the
/// window stops the monitor, and the recording is complete before this returns.
#[cfg(all(feature = "gui", feature = "live"))]
pub(super) fn tune_live(args: &TuneArgs, topics: &[TopicOverride]) -> Result<()> {
    // The recording it writes must not land on the files it reads.
    if let Some(record) = args.link.record.as_deref() {
        args.link.check_outputs(&args.profile, &[record])?;
    }
    let (file_profile, path) = load_file_profile(&args.profile)?;
    let mut profile = file_profile.clone();
    apply_topics(&mut profile, topics, &[])?;
    let options = args.link.options(profile, None, None);
    let description = args.link.describe();
    eprintln!(
        "tuning on {} topic(s) over {description}; Ctrl-C or closing the window stops",
        crate::sampling::LiveSampler::new(&options.profile).topics().count()
    );
    let mut tuner = crate::app::tuner::Tuner::live(options, description, path, args.profile.clone());
    tuner.file_profile = file_profile;
    let stopper = tuner.live_feed().map(|f| f.stopper());
    if let Some(stop) = &stopper {
        let flag = stop.flag();
        // A second handler (a program that set one) is not an error worth stopping for.
        let _ = ctrlc::set_handler(move || flag.store(true, std::sync::atomic::Ordering::Relaxed));
    }
    // The window opens on the first ticks: the viewer then starts from data, as with a recording.
    eprintln!("waiting for the first tick…");
    while tuner.analysis().is_empty() && !stopper.as_ref().is_some_and(|s| s.requested()) {
        tuner.poll(&mut crate::app::tuner::NoViewer)?;
        if let Some(end) = tuner.live_feed().and_then(|f| f.ended().map(str::to_owned)) {
            anyhow::bail!("{end}");
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let shown = if stopper.as_ref().is_some_and(|s| s.requested()) {
        drop(tuner);
        Ok(())
    } else {
        crate::app::run(tuner)
    };
    // The window may not drop the tuner (and with it the feed) before the process ends: stop
    // and wait here, so that the recording is complete; whoever joined left how it ended.
    let summary = stopper.and_then(|stop| {
        let _ = stop.stop();
        stop.summary()
    });
    if shown.is_err()
        && let Some(s) = &summary
    {
        eprintln!("{}", s.line);
    }
    shown?;
    match summary {
        Some(s) if s.failed => anyhow::bail!("{}", s.line),
        Some(s) => eprintln!("{}", s.line),
        None => {}
    }
    Ok(())
}
