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
    // `--save out.rrd` must not land on the recording or inside it, as every output.
    if let Some(save) = rerun_save_path(std::env::args_os()) {
        crate::output::check(&[save.as_path()], &[path.as_path()])?;
    }
    let (profile, _) = load_profile(&profile, topics, std::slice::from_ref(&path))?;
    let bar = progress_bar("reading");
    let (info, analysis) = analyze_file(&path, &profile, &mut fraction_on(&bar))?;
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

/// The `--save` path among `args` (the command line): Rerun's `RerunArgs` parses the flag but
/// keeps the path to itself, so the check that no output lands on an input reads it here, in
/// either spelling clap accepts (`--save PATH`, `--save=PATH`).
#[cfg(feature = "viz")]
fn rerun_save_path(args: impl IntoIterator<Item = std::ffi::OsString>) -> Option<PathBuf> {
    let mut args = args.into_iter();
    while let Some(a) = args.next() {
        if a == "--save" {
            return args.next().map(PathBuf::from);
        }
        if let Some(p) = a.to_str().and_then(|a| a.strip_prefix("--save=")) {
            return Some(PathBuf::from(p));
        }
    }
    None
}

#[cfg(all(test, feature = "viz"))]
mod tests {
    use super::*;

    #[test]
    fn the_save_path_is_read_in_both_spellings() {
        let os = |v: &[&str]| v.iter().map(std::ffi::OsString::from).collect::<Vec<_>>();
        assert_eq!(rerun_save_path(os(&["rv", "replay", "a.mcap", "--save", "b.rrd"])), Some("b.rrd".into()));
        assert_eq!(rerun_save_path(os(&["rv", "replay", "--save=c.rrd", "a.mcap"])), Some("c.rrd".into()));
        assert_eq!(rerun_save_path(os(&["rv", "replay", "a.mcap"])), None);
    }
}
