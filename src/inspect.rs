//! What `inspect` prints: a recording's topics, and what a profile can compute from them.

use std::fmt::Write as _;

use crate::inputs::{Input, InputStatus};
use crate::mapping::Choice;
use crate::profile::Profile;
use crate::recording::{RecordingInfo, same_topic};
use crate::sampling;
use crate::vitals::registry;

/// Whether `input` can be filled from `info` under `profile`; if not, why not. The sampler's own
/// resolution ([`sampling::input_statuses`]), so that `inspect` says what `analyze` will do.
pub fn role_status(info: &RecordingInfo, profile: &Profile, input: Input) -> InputStatus {
    sampling::input_statuses(info, profile)
        .into_iter()
        .find(|(i, _)| *i == input)
        .map_or(InputStatus::NotMapped, |(_, status)| status)
}

/// The whole `inspect` report. `choices` are [`crate::mapping::suggest`]'s for this recording: an
/// empty role says which topic the rules would give it.
pub fn report(info: &RecordingInfo, profile: &Profile, profile_source: &str, choices: &[Choice]) -> String {
    let mut out = String::new();
    let _ =
        writeln!(out, "{} ({}, {:.1} MB)", info.path.display(), info.format, info.size_bytes as f64 / 1e6);
    match (info.start_ns, info.end_ns) {
        (Some(a), Some(b)) => {
            let _ = writeln!(
                out,
                "time        {:.3} s – {:.3} s log time ({:.1} s)",
                a as f64 * 1e-9,
                b as f64 * 1e-9,
                (b.saturating_sub(a)) as f64 * 1e-9
            );
        }
        _ => {
            let _ = writeln!(out, "time        unknown (no index)");
        }
    }
    let duration = info.duration_s().filter(|d| *d > 0.0);
    let _ = writeln!(
        out,
        "\n{:<40} {:<42} {:<8} {:>9} {:>9}",
        "topic", "type", "encoding", "messages", "rate Hz"
    );
    for t in &info.topics {
        let count = t.message_count.map(|c| c.to_string()).unwrap_or_else(|| "?".into());
        let rate = match (t.message_count, duration) {
            (Some(c), Some(d)) => format!("{:.1}", c as f64 / d),
            _ => "?".into(),
        };
        let _ = writeln!(out, "{:<40} {:<42} {:<8} {count:>9} {rate:>9}", t.name, t.type_name, t.encoding);
    }
    let _ = writeln!(out, "\nprofile {} ({profile_source})", profile.robot.name);
    let mut filled = Vec::new();
    for (input, status) in sampling::input_statuses(info, profile) {
        let line = match &status {
            InputStatus::Topic(from) => format!("ok     {from}"),
            InputStatus::FixedGoal(_) => format!("ok     {status}"),
            why => match choices.iter().find(|c| c.input == input) {
                Some(Choice { topic: Some(t), rule, .. })
                    if profile.topic(input).is_none_or(|m| !same_topic(m, t)) =>
                {
                    format!("EMPTY  {why}; try topics.{}: {t} ({rule})", input.role())
                }
                Some(Choice { topic: None, rule, alternatives, .. }) if !alternatives.is_empty() => {
                    format!("EMPTY  {why}; {} stays unmapped: {rule}", input.role())
                }
                _ => format!("EMPTY  {why}"),
            },
        };
        let _ = writeln!(out, "  {:<13} {line}", input.role());
        if status.available() {
            filled.push(input);
        }
    }
    let _ = writeln!(out, "\nvitals");
    for v in registry() {
        let missing: Vec<&str> =
            v.inputs().iter().filter(|i| !filled.contains(i)).map(|i| i.role()).collect();
        let state = if missing.is_empty() {
            if profile.enabled(v.id()) {
                "computable".to_owned()
            } else {
                "computable, disabled in the profile".to_owned()
            }
        } else {
            format!("not computable: needs {}", missing.join(", "))
        };
        let _ = writeln!(out, "  {:<14} {state}", v.id());
    }
    write_constants(&mut out, profile);
    out
}

/// Every constant the profile sets, with its default and where that default comes from (the
/// paper's section and equation, the authors' code, or this tool), so that a number in a
/// profile can be traced before it is trusted.
fn write_constants(out: &mut String, profile: &Profile) {
    let _ = writeln!(out, "\nconstants (value, default, source of the default)");
    for spec in crate::profile::SETTINGS {
        let default = spec.default.map_or("robot's".to_owned(), |d| d.to_string());
        let _ = writeln!(
            out,
            "  {:<42} {:>8} {:>8}  {}",
            spec.key,
            (spec.get)(profile),
            default,
            spec.source.label()
        );
    }
    for v in registry() {
        for spec in v.params() {
            let value = profile.param_value(*v, spec.key);
            let _ = writeln!(
                out,
                "  {:<42} {:>8} {:>8}  {}",
                format!("vitals.{}.{}", v.id(), spec.key),
                value,
                spec.default,
                spec.source.label()
            );
        }
    }
}
