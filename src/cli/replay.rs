//! `replay`: a recording's analysis drawn in the Rerun viewer.

use super::*;

#[cfg(feature = "viz")]
pub(super) fn replay(
    path: PathBuf,
    profile: String,
    with_raw: bool,
    args: &rerun::clap::RerunArgs,
    topics: &[TopicOverride],
) -> Result<()> {
    let started = std::time::Instant::now();
    let (profile, _) = load_profile(&profile, topics, std::slice::from_ref(&path))?;
    let bar = progress_bar("reading");
    let (info, analysis) = analyse_file(&path, &profile, &mut fraction_on(&bar))?;
    bar.finish_and_clear();
    let read_s = started.elapsed().as_secs_f64();
    let (rec, _serve) = args.init(crate::viz::blueprint::APP_ID)?;
    crate::viz::blueprint::Layout::of(&analysis).send(&rec)?;
    crate::viz::send_all(&rec, &analysis, &info)?;
    if with_raw {
        for file in crate::viz::raw_files(&info) {
            rec.log_file_from_path(&file, None, false)
                .with_context(|| format!("importing {}", file.display()))?;
        }
    }
    rec.flush_blocking().map_err(|e| anyhow::anyhow!("flushing to Rerun: {e}"))?;
    println!(
        "replayed {} ticks of {} in {:.2} s ({:.2} s reading and analysing)",
        analysis.len(),
        info.path.display(),
        started.elapsed().as_secs_f64(),
        read_s
    );
    Ok(())
}
