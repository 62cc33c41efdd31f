//! Robot profiles: which topic fills which role, and every threshold and constant of the vitals
//! and the health, read from YAML and checked.
//!
//! A profile is refused, with its file, the key path and the reason, when it has a key this tool
//! does not know or a value that cannot be right (non-finite, a zero rate, a negative window, a
//! parameter outside its range). Parameters a profile leaves out take their defaults (each with its source: the paper, the authors' code or this tool).
//! Two profiles are built in: `husky` (the paper's Clearpath Husky) and `turtlebot` (a
//! TurtleBot3 Burger on nav2).
//!
//! Over 600 lines with its unit tests, which check the loader's errors on the private parse.

mod table;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use indexmap::IndexMap;
use serde::{Deserialize, Serialize};

pub use crate::health::Combine;
use crate::inputs::Input;
pub use crate::settings::{
    FixedGoal, HealthSettings, ParamValue, RobotSettings, Sampling, Task, TopicChoice, Topics, VitalSettings,
};
use crate::vitals::{self, Context, ParamKind, Vital};
pub use table::{SETTINGS, SettingSpec, setting};

/// `s` as a YAML double-quoted scalar on one line, which reads back as `s` whatever it holds.
///
/// Not `{:?}`: Rust's escapes are not YAML's (`\u{7f}` is no YAML escape, and a profile with it
/// did not load). Not `serde_yaml::to_string` either: it writes a string holding a line break as
/// a literal block over several lines, which cannot sit on a `key: value  # comment` line. So
/// every character YAML's reader would refuse raw or take as a line break (C0 and C1 controls,
/// DEL, U+2028, U+2029, U+FEFF, U+FFFE, U+FFFF) is written as a YAML escape, with `"` and `\`.
pub fn yaml_string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            ' '..='~' => out.push(c),
            c if yaml_printable(c) => out.push(c),
            c if (c as u32) <= 0xff => {
                let _ = write!(out, "\\x{:02x}", c as u32);
            }
            c if (c as u32) <= 0xffff => {
                let _ = write!(out, "\\u{:04x}", c as u32);
            }
            c => {
                let _ = write!(out, "\\U{:08x}", c as u32);
            }
        }
    }
    out.push('"');
    out
}

/// Whether YAML's reader takes `c` raw, as itself, outside ASCII (see [`yaml_string`]).
fn yaml_printable(c: char) -> bool {
    let c = c as u32;
    ((0xa0..=0xd7ff).contains(&c) || (0xe000..=0xfffd).contains(&c) || c >= 0x1_0000)
        && !matches!(c, 0x2028 | 0x2029 | 0xfeff)
}

/// `text` made safe for a YAML comment: on one line, with nothing YAML's reader refuses. A
/// comment ends at a line break, so a file name holding one would have put the rest of it on a
/// line of its own, as YAML; such characters are written as Rust escapes (`\n`, `\u{7f}`).
fn comment(text: &str) -> String {
    text.chars()
        .map(|c| match c {
            ' '..='~' => c.to_string(),
            c if yaml_printable(c) => c.to_string(),
            c => c.escape_default().to_string(),
        })
        .collect()
}

/// The settings of [`SETTINGS`] under `prefix` (e.g. `health.`), one commented line each.
fn write_settings(out: &mut String, profile: &Profile, prefix: &str) {
    for spec in SETTINGS.iter().filter(|s| s.key.starts_with(prefix)) {
        let name = &spec.key[prefix.len()..];
        let unit = if spec.unit.is_empty() { String::new() } else { format!("{}; ", spec.unit) };
        let default = spec.default.map(|d| format!("default {d}, ")).unwrap_or_default();
        let source = spec.source.short();
        let _ = writeln!(out, "  {name}: {}  # {unit}{default}{source}; {}", (spec.get)(profile), spec.help);
    }
}

/// The profiles built into the binary, by name.
pub const BUILT_IN: &[(&str, &str)] = &[
    ("husky", include_str!("../../profiles/husky.yaml")),
    ("turtlebot", include_str!("../../profiles/turtlebot.yaml")),
];

/// A robot profile.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Profile {
    /// The robot.
    pub robot: RobotSettings,
    /// Topic per role; `null` where the robot has none.
    pub topics: Topics,
    /// A fixed goal, for recordings without a goal topic.
    #[serde(default)]
    pub goal: Option<FixedGoal>,
    /// The tick grid.
    #[serde(default)]
    pub sampling: Sampling,
    /// When the task counts as done.
    #[serde(default)]
    pub task: Task,
    /// Per vital id: enabled, weight and its parameters.
    #[serde(default)]
    pub vitals: IndexMap<String, VitalSettings>,
    /// How the vitals combine into the health.
    #[serde(default)]
    pub health: HealthSettings,
}

/// A setting with a value that cannot be right: its key path and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{key}: {reason}")]
pub struct InvalidSetting {
    /// The key path, e.g. `vitals.velocity.a`.
    pub key: String,
    /// What is wrong.
    pub reason: String,
}

/// Why a profile was refused.
#[derive(Debug, thiserror::Error)]
pub enum ProfileError {
    /// The file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A key or value is wrong.
    #[error("{}: {key}: {reason}", path.display())]
    Invalid {
        /// The file (or `<built-in NAME>`).
        path: PathBuf,
        /// The key path, e.g. `vitals.velocity.a`.
        key: String,
        /// What is wrong.
        reason: String,
    },
    /// Neither a file nor a built-in profile.
    #[error("no profile `{0}`: not a file, and not one of the built-in profiles (husky, turtlebot)")]
    NotFound(String),
}

impl Profile {
    /// Loads a profile: a path, or the name of a built-in profile.
    pub fn load(spec: &str) -> Result<(Self, Option<PathBuf>), ProfileError> {
        let path = Path::new(spec);
        if path.is_file() {
            return Ok((Self::from_file(path)?, Some(path.to_owned())));
        }
        if let Some((name, text)) = BUILT_IN.iter().find(|(name, _)| *name == spec) {
            return Ok((Self::from_yaml(text, Path::new(&format!("<built-in {name}>")))?, None));
        }
        if path.exists() {
            return Err(ProfileError::Io {
                path: path.to_owned(),
                source: std::io::Error::other("not a regular file"),
            });
        }
        Err(ProfileError::NotFound(spec.to_owned()))
    }

    /// The built-in profile `name`.
    pub fn built_in(name: &str) -> Result<Self, ProfileError> {
        let text = BUILT_IN
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, t)| *t)
            .ok_or_else(|| ProfileError::NotFound(name.into()))?;
        Self::from_yaml(text, Path::new(&format!("<built-in {name}>")))
    }

    /// Reads and checks a profile file.
    pub fn from_file(path: &Path) -> Result<Self, ProfileError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| ProfileError::Io { path: path.to_owned(), source })?;
        Self::from_yaml(&text, path)
    }

    /// Parses and checks profile YAML; `path` names it in errors.
    pub fn from_yaml(text: &str, path: &Path) -> Result<Self, ProfileError> {
        let de = serde_yaml::Deserializer::from_str(text);
        let profile: Profile = serde_path_to_error::deserialize(de).map_err(|e| {
            let key = e.path().to_string();
            let reason = e.into_inner().to_string();
            ProfileError::Invalid {
                path: path.to_owned(),
                key: if key == "." { "(top level)".into() } else { key },
                reason,
            }
        })?;
        profile.validate().map_err(|InvalidSetting { key, reason }| ProfileError::Invalid {
            path: path.to_owned(),
            key,
            reason,
        })?;
        Ok(profile)
    }

    /// Checks every value against [`SETTINGS`] and each vital's [`vitals::ParamSpec`]s.
    pub fn validate(&self) -> Result<(), InvalidSetting> {
        let invalid = |key: &str, reason: String| Err(InvalidSetting { key: key.to_owned(), reason });
        for spec in SETTINGS {
            if let Some(reason) = spec.check((spec.get)(self)) {
                return invalid(spec.key, reason);
            }
        }
        if let Some(p) = self.health.alarm_p_above
            && !(0.0..=1.0).contains(&p)
        {
            return invalid(
                "health.alarm_p_above",
                format!("must be a probability in [0, 1] or null, not {p}"),
            );
        }
        if let Some(s) = self.task.abort_after_s
            && !(s.is_finite() && s > 0.0 && s <= 86_400.0)
        {
            return invalid("task.abort_after_s", format!("must be in (0, 86400] s or null, not {s}"));
        }
        if let Err((key, reason)) = check_alarm(&self.health.alarm) {
            return invalid(&format!("health.alarm.{key}"), reason);
        }
        if self.health.log_base == 1.0 {
            return invalid("health.log_base", "a logarithm cannot have base 1".into());
        }
        if let Some(g) = &self.goal {
            for (key, v) in [("goal.x", g.x), ("goal.y", g.y)] {
                if !v.is_finite() {
                    return invalid(key, format!("must be finite, not {v}"));
                }
            }
        }
        for (id, settings) in &self.vitals {
            let Some(vital) = vitals::by_id(id) else {
                let known: Vec<_> = vitals::registry().iter().map(|v| v.id()).collect();
                return invalid(
                    &format!("vitals.{id}"),
                    format!("unknown vital; known: {}", known.join(", ")),
                );
            };
            if !settings.weight.is_finite() || settings.weight < 0.0 {
                return invalid(&format!("vitals.{id}.weight"), "must be a finite weight ≥ 0".into());
            }
            for (key, value) in &settings.params {
                let path = format!("vitals.{id}.{key}");
                let Some(spec) = vital.params().iter().find(|s| s.key == key) else {
                    let known: Vec<_> = vital.params().iter().map(|s| s.key).collect();
                    return invalid(
                        &path,
                        format!("unknown parameter; {id} has: enabled, weight, {}", known.join(", ")),
                    );
                };
                match (spec.kind, value) {
                    (ParamKind::Flag, ParamValue::Flag(_)) => {}
                    (ParamKind::Flag, ParamValue::Number(_)) => {
                        return invalid(&path, "must be true or false".into());
                    }
                    (_, ParamValue::Flag(_)) => return invalid(&path, "must be a number".into()),
                    (kind, ParamValue::Number(x)) => {
                        if !x.is_finite() {
                            return invalid(&path, format!("must be finite, not {x}"));
                        }
                        if *x < spec.min || *x > spec.max {
                            return invalid(&path, format!("{x} is outside [{}, {}]", spec.min, spec.max));
                        }
                        if kind == ParamKind::Integer && x.fract() != 0.0 {
                            return invalid(&path, format!("must be a whole number, not {x}"));
                        }
                    }
                }
            }
        }
        Ok(())
    }

    /// What a stage of `vital` reads under this profile, ticks `dt_s` apart.
    pub fn context(&self, vital: &dyn Vital, dt_s: f64) -> Context<'_> {
        Context::new(vital, self.vitals.get(vital.id()), &self.robot, dt_s)
    }

    /// The value of `key` of `vital`, or its default when the profile does not set it (NaN for
    /// a key the vital does not have).
    pub fn param_value(&self, vital: &dyn Vital, key: &str) -> f64 {
        self.context(vital, 1.0).param(key)
    }

    /// Sets `key` of `vital` (a flag for a flag parameter: any value but 0 is on).
    pub fn set_param(&mut self, vital: &dyn Vital, key: &str, value: f64) {
        let kind = vital.params().iter().find(|s| s.key == key).map(|s| s.kind);
        let value = match kind {
            Some(ParamKind::Flag) => ParamValue::Flag(value != 0.0),
            _ => ParamValue::Number(value),
        };
        self.vitals.entry(vital.id().to_owned()).or_default().params.insert(key.to_owned(), value);
    }

    /// The topic mapped to `input`.
    pub fn topic(&self, input: Input) -> Option<&str> {
        self.topic_candidates(input).first().copied()
    }

    /// Every topic mapped to `input`, in the order they are tried (several only for the goal).
    pub fn topic_candidates(&self, input: Input) -> Vec<&str> {
        let t = &self.topics;
        let one = match input {
            Input::EkfOdometry => &t.ekf_odometry,
            Input::RawOdometry => &t.raw_odometry,
            Input::Imu => &t.imu,
            Input::Scan => &t.scan,
            Input::Goal => return t.goal.as_ref().map(TopicChoice::names).unwrap_or_default(),
        };
        one.as_deref().filter(|s| !s.is_empty()).into_iter().collect()
    }

    /// Whether vital `id` takes part.
    pub fn enabled(&self, id: &str) -> bool {
        self.vitals.get(id).is_none_or(|s| s.enabled)
    }

    /// w_v of vital `id`.
    pub fn weight(&self, id: &str) -> f64 {
        self.vitals.get(id).map_or(1.0, |s| s.weight)
    }

    /// The same profile with every vital's parameter written out (defaults where it had
    /// none), in registry order: what is saved.
    pub fn complete(&self) -> Self {
        let mut out = self.clone();
        let mut ordered = IndexMap::new();
        for vital in vitals::registry() {
            let mut settings = self.vitals.get(vital.id()).cloned().unwrap_or_default();
            let mut params = IndexMap::new();
            for spec in vital.params() {
                let value = settings.params.get(spec.key).copied().unwrap_or(match spec.kind {
                    ParamKind::Flag => ParamValue::Flag(spec.default != 0.0),
                    _ => ParamValue::Number(spec.default),
                });
                params.insert(spec.key.to_owned(), value);
            }
            settings.params = params;
            ordered.insert(vital.id().to_owned(), settings);
        }
        out.vitals = ordered;
        out
    }

    /// The profile as commented YAML: each vital parameter with its unit, meaning and the
    /// default and its source, so that a saved profile documents itself. `header` lines go on top.
    pub fn to_yaml(&self, header: &[String]) -> String {
        self.to_yaml_with_notes(header, &[])
    }

    /// [`Profile::to_yaml`] with comment lines above topic roles: `notes` pairs a role with
    /// what to say of it (why that topic, the alternatives).
    pub fn to_yaml_with_notes(&self, header: &[String], notes: &[(Input, Vec<String>)]) -> String {
        let full = self.complete();
        let note = |out: &mut String, input: Input| {
            for (_, lines) in notes.iter().filter(|(i, _)| *i == input) {
                for line in lines {
                    let _ = writeln!(out, "  # {}", comment(line));
                }
            }
        };
        let mut out = String::new();
        for line in header {
            let _ = writeln!(out, "# {}", comment(line));
        }
        let q = |s: &Option<String>| match s {
            Some(s) => yaml_string(s),
            None => "null".into(),
        };
        let _ = writeln!(out, "robot:");
        let _ = writeln!(out, "  name: {}", yaml_string(&full.robot.name));
        write_settings(&mut out, &full, "robot.");
        let _ = writeln!(out, "topics:");
        let t = &full.topics;
        for (input, v) in [
            (Input::EkfOdometry, &t.ekf_odometry),
            (Input::RawOdometry, &t.raw_odometry),
            (Input::Imu, &t.imu),
            (Input::Scan, &t.scan),
        ] {
            note(&mut out, input);
            let _ = writeln!(out, "  {}: {}", input.role(), q(v));
        }
        note(&mut out, Input::Goal);
        let goal = match &t.goal {
            None => "null".to_owned(),
            Some(TopicChoice::One(name)) => yaml_string(name),
            Some(TopicChoice::InOrder(names)) => {
                format!(
                    "[{}]  # tried in order",
                    names.iter().map(|n| yaml_string(n)).collect::<Vec<_>>().join(", ")
                )
            }
        };
        let _ = writeln!(out, "  goal: {goal}");
        match full.goal {
            Some(g) => {
                let _ = writeln!(out, "goal: {{x: {}, y: {}}}  # m, fixed goal", g.x, g.y);
            }
            None => {
                let _ = writeln!(out, "goal: null");
            }
        }
        let _ = writeln!(out, "sampling:");
        write_settings(&mut out, &full, "sampling.");
        let _ = writeln!(out, "task:");
        write_settings(&mut out, &full, "task.");
        let abort = full.task.abort_after_s.map_or("null".to_owned(), |s| s.to_string());
        let _ = writeln!(
            out,
            "  abort_after_s: {abort}  # s; default null, paper §V (30 s); the trial ends, not reached, once the robot has stayed within goal_tolerance this long (null: off)"
        );
        let _ = writeln!(out, "vitals:");
        for (id, s) in &full.vitals {
            let Some(vital) = vitals::by_id(id) else { continue };
            let _ = writeln!(out, "  {id}:  # {}", vital.name());
            let _ = writeln!(out, "    enabled: {}", s.enabled);
            let _ = writeln!(out, "    weight: {}", s.weight);
            for spec in vital.params() {
                let value = match s.params.get(spec.key) {
                    Some(ParamValue::Flag(b)) => b.to_string(),
                    Some(ParamValue::Number(x)) => format!("{x}"),
                    None => continue,
                };
                let default = match spec.kind {
                    ParamKind::Flag => (spec.default != 0.0).to_string(),
                    _ => format!("{}", spec.default),
                };
                let unit = if spec.unit.is_empty() { String::new() } else { format!("{}; ", spec.unit) };
                let source = spec.source.short();
                let _ = writeln!(
                    out,
                    "    {}: {value}  # {unit}default {default}, {source}; {}",
                    spec.key, spec.help
                );
            }
        }
        let _ = writeln!(out, "health:");
        let _ = writeln!(out, "  combine: {}  # mean (paper), max, noisy_or", full.health.combine.key());
        write_settings(&mut out, &full, "health.");
        let p_above = full.health.alarm_p_above.map_or("null".to_owned(), |p| p.to_string());
        let _ = writeln!(
            out,
            "  alarm_p_above: {p_above}  # this tool: the suffering rule's level, a window's mean P(suffering) above it (null: off)"
        );
        write_alarm(&mut out, &full.health.alarm);
        out
    }

    /// Writes the profile to `path` atomically: into a temporary file beside it, synced, then
    /// renamed over it, the previous file kept as `<path>.bak`. A crash at any point leaves
    /// either the old or the new profile at `path`, never a truncated one.
    pub fn save(&self, path: &Path, header: &[String]) -> Result<(), ProfileError> {
        self.save_with_notes(path, header, &[])
    }

    /// [`Profile::save`] with comments above topic roles (see [`Profile::to_yaml_with_notes`]).
    pub fn save_with_notes(
        &self,
        path: &Path,
        header: &[String],
        notes: &[(Input, Vec<String>)],
    ) -> Result<(), ProfileError> {
        use std::io::Write;
        let err = |source| ProfileError::Io { path: path.to_owned(), source };
        let text = self.to_yaml_with_notes(header, notes);
        let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
        let file_name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "profile.yaml".into());
        let target = crate::output::AtomicWrite::new(path);
        let mut f = target.create().map_err(err)?;
        f.write_all(text.as_bytes()).map_err(err)?;
        if path.exists() {
            let bak = dir.join(format!("{file_name}.bak"));
            // A hard link keeps `path` in place while the backup is made, so there is no moment
            // without a profile at `path`.
            let _ = std::fs::remove_file(&bak);
            if std::fs::hard_link(path, &bak).is_err() {
                std::fs::copy(path, &bak).map_err(err)?;
            }
        }
        target.commit(f).map_err(err)
    }
}

/// Why `health.alarm` cannot be right, as (key under it, reason).
fn check_alarm(a: &crate::settings::AlarmSettings) -> Result<(), (String, String)> {
    let bad = |key: &str, reason: String| Err((key.to_owned(), reason));
    for (key, p) in [("p_on", a.p_on), ("p_off", a.p_off)] {
        if !(0.0..=1.0).contains(&p) {
            return bad(key, format!("must be a probability in [0, 1], not {p}"));
        }
    }
    if a.p_off > a.p_on {
        return bad(
            "p_off",
            format!("{} is above p_on {}: the alarm could never clear below where it rose", a.p_off, a.p_on),
        );
    }
    for (key, n) in [("ticks", a.ticks), ("clear_ticks", a.clear_ticks)] {
        if !(1..=100_000).contains(&n) {
            return bad(key, format!("must be a whole number of ticks in [1, 100000], not {n}"));
        }
    }
    if !(a.cusum_slack.is_finite() && (0.0..=1.0).contains(&a.cusum_slack)) {
        return bad("cusum_slack", format!("must be in [0, 1], not {}", a.cusum_slack));
    }
    if !(a.cusum_threshold.is_finite() && a.cusum_threshold > 0.0 && a.cusum_threshold <= 1e6) {
        return bad("cusum_threshold", format!("must be in (0, 1e6], not {}", a.cusum_threshold));
    }
    if !(a.min_duration_s.is_finite() && (0.0..=86_400.0).contains(&a.min_duration_s)) {
        return bad("min_duration_s", format!("must be in [0, 86400] s, not {}", a.min_duration_s));
    }
    for (id, r) in &a.reference {
        if vitals::by_id(id).is_none() {
            return bad(&format!("reference.{id}"), "is not a vital this tool knows".into());
        }
        if !(0.0..=1.0).contains(r) {
            return bad(&format!("reference.{id}"), format!("must be a probability in [0, 1], not {r}"));
        }
    }
    Ok(())
}

/// The `health.alarm` block, each key with what it does.
fn write_alarm(out: &mut String, a: &crate::settings::AlarmSettings) {
    let _ = writeln!(out, "  alarm:  # the alarm a robot acts on (docs/vitals.md, \"The alarm\")");
    let _ = writeln!(
        out,
        "    rule: {}  # paper (health below alarm_below), suffering (or alarm_p_above), persistence, cusum",
        a.rule.key()
    );
    let _ = writeln!(out, "    p_on: {}  # persistence: one vital's P above this ...", a.p_on);
    let _ = writeln!(out, "    ticks: {}  # persistence: ... for this many consecutive ticks", a.ticks);
    let _ = writeln!(
        out,
        "    p_off: {}  # persistence: clears once every vital's P is at or below this",
        a.p_off
    );
    let _ = writeln!(
        out,
        "    cusum_slack: {}  # cusum: κ, taken off each tick's excess of P over its reference",
        a.cusum_slack
    );
    let _ = writeln!(
        out,
        "    cusum_threshold: {}  # cusum: h, the sum that raises the alarm",
        a.cusum_threshold
    );
    if a.reference.is_empty() {
        let _ = writeln!(
            out,
            "    reference: {{}}  # cusum: each vital's nominal P (fit --alarm measures it); none: 0"
        );
    } else {
        let _ = writeln!(out, "    reference:  # cusum: each vital's nominal P (fit --alarm measures it)");
        for (id, r) in &a.reference {
            let _ = writeln!(out, "      {id}: {r}");
        }
    }
    let _ = writeln!(
        out,
        "    clear_ticks: {}  # latch: consecutive clear ticks before it clears",
        a.clear_ticks
    );
    let _ = writeln!(
        out,
        "    min_duration_s: {}  # latch: once raised, held at least this long",
        a.min_duration_s
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    fn husky_text() -> &'static str {
        BUILT_IN[0].1
    }

    #[test]
    fn built_in_profiles_load_and_validate() {
        for (name, _) in BUILT_IN {
            let p = Profile::built_in(name).unwrap();
            assert!(p.robot.nominal_speed > 0.0, "{name}");
        }
    }

    #[test]
    fn an_unknown_key_is_refused_with_its_path() {
        let text = husky_text().replace("health:", "health:\n  colour: red");
        let err = Profile::from_yaml(&text, Path::new("x.yaml")).unwrap_err().to_string();
        assert!(err.contains("x.yaml") && err.contains("health") && err.contains("colour"), "{err}");
    }

    #[test]
    fn a_parameter_that_is_not_a_number_says_what_was_found_and_what_would_do() {
        // No space before the `#`: YAML reads the value and the comment as one string.
        let text = husky_text().replacen("image_size_px: 600 ", "image_size_px: 10000", 1);
        let err = Profile::from_yaml(&text, Path::new("x.yaml")).unwrap_err().to_string();
        assert!(err.contains("laser_noise") && err.contains("a number, or true/false"), "{err}");
        assert!(err.contains("10000#"), "{err}");
        // Integers, reals and flags all load.
        let text = husky_text().replacen("image_size_px: 600 ", "image_size_px: 601 ", 1);
        let p = Profile::from_yaml(&text, Path::new("x.yaml")).expect("loads");
        assert_eq!(p.param_value(crate::vitals::by_id("laser_noise").unwrap(), "image_size_px"), 601.0);
    }

    #[test]
    fn an_unknown_vital_parameter_is_refused_with_its_path() {
        let text = husky_text().replace("    stall_speed_m_per_s:", "    bogus: 1\n    stall_speed_m_per_s:");
        let err = Profile::from_yaml(&text, Path::new("x.yaml")).unwrap_err().to_string();
        assert!(err.contains("vitals.velocity.bogus"), "{err}");
    }

    #[test]
    fn zero_rate_and_negative_window_and_nan_are_refused() {
        for (from, to, key) in [
            ("rate_hz: 1.0", "rate_hz: 0", "sampling.rate_hz"),
            ("window: 10", "window: -3", "health.window"),
            ("alarm_below: -1.4", "alarm_below: .nan", "health.alarm_below"),
        ] {
            let text = husky_text().replacen(from, to, 1);
            assert_ne!(text, husky_text(), "{from} not in husky.yaml");
            let err = Profile::from_yaml(&text, Path::new("x.yaml")).unwrap_err().to_string();
            assert!(err.contains(key), "{err}");
        }
    }

    #[test]
    fn saved_yaml_reads_back_to_the_same_profile() {
        let mut p = Profile::built_in("husky").unwrap();
        p.set_param(vitals::by_id("velocity").unwrap(), "a", 2.25);
        let text = p.to_yaml(&["test".into()]);
        let back = Profile::from_yaml(&text, Path::new("saved.yaml")).unwrap();
        assert_eq!(back, p.complete());
    }

    #[test]
    fn a_rate_outside_a_hundredth_to_a_thousand_hertz_is_refused() {
        for (rate, ok) in
            [("1.0e-300", false), ("0.001", false), ("0.01", true), ("1000", true), ("1000.5", false)]
        {
            let text = husky_text().replacen("rate_hz: 1.0", &format!("rate_hz: {rate}"), 1);
            let result = Profile::from_yaml(&text, Path::new("x.yaml"));
            assert_eq!(result.is_ok(), ok, "{rate}: {result:?}");
            if let Err(e) = result {
                assert!(
                    e.to_string().contains("sampling.rate_hz") && e.to_string().contains("[0.01, 1000]"),
                    "{e}"
                );
                // Written as an exponent, not as 300 digits.
                assert!(e.to_string().len() < 120, "{e}");
            }
        }
    }

    #[test]
    fn names_with_yaml_escapes_and_comments_with_line_breaks_load_back() {
        let mut p = Profile::built_in("husky").unwrap();
        p.robot.name = "robot \"7\"\\ \x7f\u{85}\u{2028}\u{feff}\u{ffff}\u{10ffff}".into();
        p.topics.imu = Some("/imu\x7f".into());
        p.topics.goal = Some(TopicChoice::InOrder(vec!["/goal, [1]".into(), "#not a comment".into()]));
        let header = ["from bag\nrobot:\n  name: injected".to_owned(), "cr\rnel\u{85}ls\u{2028}".to_owned()];
        let notes = [(Input::Imu, vec!["alternatives: /a\n/b\u{0}".to_owned()])];
        let text = p.to_yaml_with_notes(&header, &notes);
        let back =
            Profile::from_yaml(&text, Path::new("escaped.yaml")).unwrap_or_else(|e| panic!("{e}\n{text}"));
        assert_eq!(back, p.complete());
        // The header stays one comment line each: nothing was injected.
        assert_eq!(text.lines().take_while(|l| l.starts_with('#')).count(), 2, "{text}");
    }

    proptest::proptest! {
        #![proptest_config(proptest::test_runner::Config::with_cases(256))]

        #[test]
        fn a_written_profile_loads_back_whatever_its_strings_hold(
            name in proptest::prelude::any::<String>(),
            topic in proptest::prelude::any::<String>(),
            goals in proptest::collection::vec(proptest::prelude::any::<String>(), 1..3),
            header in proptest::prelude::any::<String>(),
        ) {
            let mut p = Profile::built_in("husky").unwrap();
            p.robot.name = name;
            p.topics.scan = Some(topic);
            p.topics.goal = Some(TopicChoice::InOrder(goals));
            let notes = [(Input::Scan, vec![header.clone()])];
            let text = p.to_yaml_with_notes(std::slice::from_ref(&header), &notes);
            let back = Profile::from_yaml(&text, Path::new("written.yaml"));
            proptest::prop_assert!(back.is_ok(), "{:?}\n{}", back.err(), text);
            proptest::prop_assert_eq!(back.unwrap(), p.complete());
        }
    }

    #[test]
    fn save_keeps_a_backup_and_replaces_atomically() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("robot.yaml");
        let mut p = Profile::built_in("husky").unwrap();
        p.save(&path, &[]).unwrap();
        p.robot.nominal_speed = 0.42;
        p.save(&path, &[]).unwrap();
        assert_eq!(Profile::from_file(&path).unwrap().robot.nominal_speed, 0.42);
        let bak = dir.path().join("robot.yaml.bak");
        assert_ne!(Profile::from_file(&bak).unwrap().robot.nominal_speed, 0.42);
    }
}
