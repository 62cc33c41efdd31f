//! What the commands share: progress bars, loading a profile with the `--topic` overrides, and
//! the check that no output lands on an input.

use super::*;

/// A progress bar on stderr that draws only on a terminal.
pub fn progress_bar(label: &str) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::with_draw_target(Some(1000), indicatif::ProgressDrawTarget::stderr());
    bar.set_style(
        indicatif::ProgressStyle::with_template("{msg} [{bar:40}] {percent}% {elapsed}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_message(label.to_owned());
    bar
}

/// The progress callback of a read, drawing the fraction read on `bar` (of [`progress_bar`]).
pub fn fraction_on(bar: &indicatif::ProgressBar) -> impl FnMut(f64) + '_ {
    |f| bar.set_position((f * 1000.0) as u64)
}

/// Loads a profile, naming where it came from, with the `--topic` overrides applied (each
/// topic checked against the recordings of `files`: it must be in one of them).
pub fn load_profile(spec: &str, topics: &[TopicOverride], files: &[PathBuf]) -> Result<(Profile, String)> {
    let (mut profile, path) = load_file_profile(spec)?;
    let source = path.map(|p| p.display().to_string()).unwrap_or_else(|| format!("built-in {spec}"));
    let with = apply_topics(&mut profile, topics, files)?;
    Ok((profile, source + &with))
}

/// Loads a profile as its file (or the built-in) holds it, with its file's path, warning of a
/// laser estimator left unset in a profile written before the range image was the default:
/// what every command loads, `tune` too (which keeps the file's profile for Revert).
pub(super) fn load_file_profile(spec: &str) -> Result<(Profile, Option<PathBuf>)> {
    let (profile, path) = Profile::load(spec)?;
    if let Some(w) = crate::ceiling::unset_laser_estimator(&profile) {
        let source = path.as_ref().map_or_else(|| format!("built-in {spec}"), |p| p.display().to_string());
        eprintln!("warning: {source}: {w}");
    }
    Ok((profile, path))
}

/// Applies the `--topic` overrides to `profile` after checking them against the recordings of
/// `files`; what to add to the profile's name ("" without overrides).
pub(super) fn apply_topics(
    profile: &mut Profile,
    topics: &[TopicOverride],
    files: &[PathBuf],
) -> Result<String> {
    if topics.is_empty() {
        return Ok(String::new());
    }
    // A recording that cannot be opened is the analysis's to report (an error row in a shard).
    let opened: Vec<Box<dyn recording::Recording>> =
        files.iter().filter_map(|f| recording::open(f).ok()).collect();
    let infos: Vec<&recording::RecordingInfo> = opened.iter().map(|r| r.info()).collect();
    crate::mapping::apply_overrides(profile, topics, &infos).map_err(TopicUsage)?;
    let list: Vec<String> = topics
        .iter()
        .map(|t| format!("{}={}", t.input.role(), t.topic.as_deref().unwrap_or("none")))
        .collect();
    Ok(format!(" with --topic {}", list.join(" ")))
}

/// A bar counting recordings, drawn only on a terminal.
pub(super) fn count_bar(label: &str, n: usize) -> indicatif::ProgressBar {
    let bar = progress_bar(label);
    bar.set_length(n as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} {elapsed}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar
}

/// Whether `--out` names the CSV of an unsharded run rather than a shard's directory.
pub(super) fn is_csv(path: &std::path::Path) -> bool {
    path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("csv"))
}

/// Refuses, before anything is read, an output (of those given) that is or lies inside one of
/// `inputs` ([`crate::output::check`]).
pub(super) fn check_outputs(
    outputs: &[Option<&std::path::Path>],
    inputs: &[PathBuf],
) -> Result<(), crate::output::Overlap> {
    let outputs: Vec<&std::path::Path> = outputs.iter().flatten().copied().collect();
    let inputs: Vec<&std::path::Path> = inputs.iter().map(PathBuf::as_path).collect();
    crate::output::check(&outputs, &inputs)
}
