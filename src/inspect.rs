//! What `inspect` prints: a recording's topics, and what a profile can compute from them.

use std::fmt::Write as _;

use crate::inputs::Input;
use crate::profile::Profile;
use crate::recording::{RecordingInfo, same_topic};
use crate::vitals::REGISTRY;

/// Whether `input` can be filled from `info` under `profile`; if not, why not.
pub fn role_status(info: &RecordingInfo, profile: &Profile, input: Input) -> Result<String, String> {
    match profile.topic(input) {
        None if input == Input::Goal && profile.goal.is_some() => Ok("fixed goal from the profile".into()),
        None => Err("no topic mapped in the profile".into()),
        Some(name) => match info.topic(name) {
            None => Err(format!("no {name} topic in the recording")),
            Some(t) => match t.ros_type() {
                Some(ty) if input.accepts(ty) && t.wire().is_some() => Ok(t.name.clone()),
                Some(ty) if input.accepts(ty) => {
                    Err(format!("{} is in encoding `{}`, which is not decoded", t.name, t.encoding))
                }
                _ => Err(format!("{} is a {}", t.name, t.type_name)),
            },
        },
    }
}

/// Topics of a type that could fill `input`, other than the one mapped.
pub fn suggestions(info: &RecordingInfo, profile: &Profile, input: Input) -> Vec<String> {
    info.topics
        .iter()
        .filter(|t| t.ros_type().is_some_and(|ty| input.accepts(ty)))
        .filter(|t| profile.topic(input).is_none_or(|m| !same_topic(m, &t.name)))
        .map(|t| t.name.clone())
        .collect()
}

/// The whole `inspect` report.
pub fn report(info: &RecordingInfo, profile: &Profile, profile_source: &str) -> String {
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
    for input in Input::ALL {
        let status = role_status(info, profile, input);
        let line = match &status {
            Ok(from) => format!("ok     {from}"),
            Err(why) => {
                let hint = suggestions(info, profile, input);
                if hint.is_empty() {
                    format!("EMPTY  {why}")
                } else {
                    format!("EMPTY  {why}; try topics.{}: {}", input.role(), hint.join(" or "))
                }
            }
        };
        let _ = writeln!(out, "  {:<13} {line}", input.role());
        if status.is_ok() {
            filled.push(input);
        }
    }
    let _ = writeln!(out, "\nvitals");
    for v in REGISTRY {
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
    out
}
