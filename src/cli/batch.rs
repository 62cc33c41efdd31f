//! `batch`: many recordings scored under one profile, here or as shards on a cluster, and
//! `batch reduce`.

use super::*;

pub(super) fn batch(args: BatchArgs, topics: &[TopicOverride]) -> Result<()> {
    if let Some(BatchCommand::Reduce { dir, out, plot }) = args.reduce {
        return reduce(&dir, out, plot);
    }
    let sharded = args.manifest.is_some()
        || args.shard.is_some()
        || args.shards.is_some()
        || args.out.as_deref().is_some_and(|o| !is_csv(o));
    if !sharded {
        return batch_here(&args.recordings, &args.profile, args.out, args.plot, args.label_depth, topics);
    }
    let Some(out) = args.out.filter(|o| !is_csv(o)) else {
        anyhow::bail!("a shard writes Parquet into a directory: give --out DIR (a name not ending in .csv)");
    };
    if args.plot.is_some() {
        anyhow::bail!("a shard draws no plot: give --plot to `batch reduce {}`", out.display());
    }
    let shard = crate::batch::shard::Shard::resolve(args.shard, args.shards, &|v| std::env::var(v).ok())?;
    let list = match &args.manifest {
        Some(m) => crate::batch::shard::read_manifest(m)?,
        None => crate::batch::shard::list_paths(&args.recordings)?,
    };
    let mut inputs: Vec<&std::path::Path> = list.iter().map(|l| l.path.as_path()).collect();
    inputs.extend(args.manifest.as_deref());
    crate::output::check(&[&out], &inputs)?;
    let mine_files: Vec<PathBuf> =
        crate::batch::shard::select(&list, shard).iter().map(|r| r.path.clone()).collect();
    let (profile, source) = load_profile(&args.profile, topics, &mine_files)?;
    let job = crate::batch::shard::ShardJob {
        recordings: &list,
        shard,
        out: &out,
        profile: &profile,
        profile_source: &source,
        options: crate::batch::BatchOptions { label_depth: args.label_depth },
    };
    let mine = crate::batch::shard::select(&list, shard).len();
    let bar = count_bar("analysing", mine);
    let kill_after = kill_after();
    let finished = std::sync::atomic::AtomicUsize::new(0);
    let report = crate::batch::shard::run_shard(&job, &|| {
        bar.inc(1);
        let n = finished.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1;
        if kill_after.is_some_and(|k| n >= k) {
            // Fault injection for the tests (see `kill_after`): die as a killed pod dies, with
            // the other recordings' files half written.
            std::process::abort();
        }
    })?;
    bar.finish_and_clear();
    let errors: Vec<(&std::path::Path, &str)> = report.errors().collect();
    println!(
        "shard {} of {}: {} of {} recordings with {source} ({} analysed, {} up to date, {} error{})",
        shard.index,
        shard.count,
        report.rows.len(),
        list.len(),
        report.analysed,
        report.reused,
        errors.len(),
        if errors.len() == 1 { "" } else { "s" }
    );
    for (path, reason) in errors {
        println!("  error {}: {reason}", path.display());
    }
    println!("wrote {}", report.file.display());
    Ok(())
}

/// `ROBOT_VITALS_TEST_KILL_AFTER=K`: a shard aborts the process once K recordings have been
/// analysed and written, as a pod killed mid-way would. For the tests of resumption only
/// (tests/it/fleet.rs), so only in the test build (`testkit`): the product does not read it.
#[cfg(feature = "testkit")]
pub(super) fn kill_after() -> Option<usize> {
    std::env::var("ROBOT_VITALS_TEST_KILL_AFTER").ok()?.parse().ok()
}

/// The product has no fault injection.
#[cfg(not(feature = "testkit"))]
pub(super) fn kill_after() -> Option<usize> {
    None
}

/// Prints what an unsharded `batch` prints for `result`, writes its CSV and plot.
pub(super) fn batch_output(
    result: &crate::batch::BatchResult,
    source: &str,
    out: Option<PathBuf>,
    plot: Option<PathBuf>,
) -> Result<()> {
    let stats = crate::batch::experiment_stats(&result.rows);
    print!("{}", crate::batch::summary_text(result, &stats, source));
    if let Some(out) = out {
        crate::batch::save_csv(&result.rows, &out)?;
        println!("wrote {}", out.display());
    }
    if let Some(plot) = plot {
        crate::batch::plot(&result.rows, &stats, &plot)?;
        println!("wrote {}", plot.display());
    }
    if result.rows.is_empty() {
        anyhow::bail!("no recording could be analysed");
    }
    Ok(())
}

pub(super) fn batch_here(
    inputs: &[PathBuf],
    profile: &str,
    out: Option<PathBuf>,
    plot: Option<PathBuf>,
    label_depth: usize,
    topics: &[TopicOverride],
) -> Result<()> {
    let files = crate::batch::collect_recordings(inputs)?;
    check_outputs(&[out.as_deref(), plot.as_deref()], &files)?;
    let (profile, source) = load_profile(profile, topics, &files)?;
    let bar = count_bar("analysing", files.len());
    let result =
        crate::batch::run(&files, &profile, &crate::batch::BatchOptions { label_depth }, &|| bar.inc(1));
    bar.finish_and_clear();
    batch_output(&result, &source, out, plot)
}

pub(super) fn reduce(dir: &std::path::Path, out: Option<PathBuf>, plot: Option<PathBuf>) -> Result<()> {
    // The files read are the shards' recordings tables; a directory that has none is reduce's
    // to refuse.
    if let Ok((_, files)) = crate::batch::reduce::shard_files(dir) {
        check_outputs(&[out.as_deref(), plot.as_deref()], &files)?;
    }
    let reduced = crate::batch::reduce::reduce(dir)?;
    batch_output(&reduced.result, &reduced.profile_source, out, plot)
}
