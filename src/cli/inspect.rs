//! `inspect`: what a recording holds and how the profile maps it, without analysing it.

use super::*;

pub(super) fn inspect(
    path: PathBuf,
    spec: String,
    topics: &[TopicOverride],
    write_profile: Option<PathBuf>,
    force: bool,
) -> Result<()> {
    if let Some(out) = &write_profile {
        crate::output::check(&[out], &[&path])?;
        if out.exists() && !force {
            return Err(WriteUsage(out.clone()).into());
        }
    }
    let (profile, source) = load_profile(&spec, topics, std::slice::from_ref(&path))?;
    let mut recording = recording::open(&path)?;
    // A scan topic that cannot be read only leaves the laser's ceiling unchecked: inspect says
    // what it can.
    let sensors = crate::ceiling::Sensors::of_recording(recording.as_mut(), &profile).unwrap_or_default();
    let info = recording.info();
    let choices = crate::mapping::suggest(info, &profile, &mut crate::mapping::pose_variance_of(&path));
    print!("{}", crate::inspect::report(info, &profile, &source, &choices));
    print!("{}", crate::ceiling::text(&crate::ceiling::warnings(&profile, &sensors)));
    let Some(out) = write_profile else { return Ok(()) };
    let mut derived = profile.clone();
    crate::mapping::apply(&mut derived, &choices);
    let header = vec![
        format!(
            "{} profile, topics derived from {} by robot-vitals inspect --write-profile",
            profile.robot.name,
            path.display()
        ),
        format!("from {source}: the robot's name, speeds and every constant are that profile's"),
    ];
    let notes: Vec<(crate::inputs::Input, Vec<String>)> = choices
        .iter()
        .map(|c| {
            let mut lines = vec![c.rule.clone()];
            if !c.alternatives.is_empty() {
                lines.push(format!("alternatives: {}", c.alternatives.join(", ")));
            }
            (c.input, lines)
        })
        .collect();
    derived.save_with_notes(&out, &header, &notes)?;
    println!("\nwrote {}", out.display());
    for c in &choices {
        println!("  {:<13} {}  ({})", c.input.role(), c.topic.as_deref().unwrap_or("null"), c.rule);
    }
    Ok(())
}
