//! `evaluate`: the paper's claims tested on recordings with fault windows.

use super::*;

pub(super) fn evaluate(
    inputs: &[PathBuf],
    (profile, compare): (&str, &[String]),
    out: Option<PathBuf>,
    grace_s: f64,
    topics: &[TopicOverride],
) -> Result<()> {
    crate::evaluate::check_grace(grace_s)?;
    let files = crate::batch::collect_recordings(inputs)?;
    check_outputs(&[out.as_deref()], &files)?;
    let (profile, source) = load_profile(profile, topics, &files)?;
    let compared = compare
        .iter()
        .map(|spec| {
            let (other, name) = load_profile(spec, topics, &files)?;
            crate::evaluate::check_compared(&profile, &other, &name)?;
            Ok((other, name))
        })
        .collect::<Result<Vec<_>>>()?;
    let bar = count_bar("analysing", files.len());
    let (runs, failures) = crate::evaluate::load(&files, &profile, &|| bar.inc(1))?;
    bar.finish_and_clear();
    let report = crate::evaluate::evaluate(runs, failures, &profile, &source, grace_s, &compared);
    print!("{}", crate::evaluate::report_text(&report));
    if let Some(out) = out {
        crate::evaluate::save_json(&report, &out)?;
        println!("wrote {}", out.display());
    }
    Ok(())
}
