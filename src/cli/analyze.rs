//! `analyze`: one recording's summary, and its ticks written as CSV, JSON or MCAP.

use super::*;

pub(super) fn analyze(
    recording: PathBuf,
    profile: String,
    out: Option<PathBuf>,
    with_input: bool,
    topics: &[TopicOverride],
) -> Result<()> {
    // A name the tool cannot write is refused before the recording is read.
    if let Some(out) = &out {
        report::OutFormat::check(out, &recording, with_input)?;
    }
    let (profile, source) = load_profile(&profile, topics, std::slice::from_ref(&recording))?;
    let bar = progress_bar("reading");
    let (info, analysis) = analyze_file(&recording, &profile, &mut fraction_on(&bar))?;
    bar.finish_and_clear();
    print!("{}", report::summary_text(&analysis, &info, &source));
    print!("{}", crate::ceiling::text(&crate::ceiling::for_analysis(&analysis)));
    if let Some(out) = out {
        let wrote = report::write_out(&analysis, &info, &out, with_input)
            .with_context(|| format!("writing {}", out.display()))?;
        println!("{wrote}");
    }
    Ok(())
}
