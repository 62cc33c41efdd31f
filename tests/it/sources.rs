//! Every constant says where its default comes from (the paper, the authors' code or this
//! tool), and every place that shows it says the same: the code's tables (`ParamSpec::source`,
//! `SettingSpec::source`), the comments of the shipped profiles, docs/vitals.md's tables, a
//! profile the tool writes, and `inspect`.

use std::path::Path;

use robot_vitals::profile::{Profile, SETTINGS};
use robot_vitals::vitals::{self, ParamKind, ParamSpec};

const PROFILES: &[(&str, &str)] = &[
    ("husky", include_str!("../../profiles/husky.yaml")),
    ("turtlebot", include_str!("../../profiles/turtlebot.yaml")),
];

const DOCS: &str = include_str!("../../docs/vitals.md");

/// A default as the docs and the comments write it: `true`/`false` for a flag, else Rust's
/// shortest form (`-6`, `0.4`).
fn shown(spec: &ParamSpec) -> String {
    match spec.kind {
        ParamKind::Flag => (spec.default != 0.0).to_string(),
        _ => format!("{}", spec.default),
    }
}

/// The `key: value  # comment` lines of a YAML text under the block `section:` (at `indent`),
/// as (key, value, comment).
fn lines_under<'a>(text: &'a str, section: &str, indent: usize) -> Vec<(&'a str, &'a str, &'a str)> {
    let head = format!("{}{section}:", " ".repeat(indent - 2));
    let mut out = Vec::new();
    let mut inside = false;
    for line in text.lines() {
        let depth = line.len() - line.trim_start().len();
        if line.starts_with(&head) && depth == indent - 2 {
            inside = true;
            continue;
        }
        if inside && !line.trim().is_empty() && depth < indent {
            inside = false;
        }
        if inside && depth == indent {
            let (body, comment) = line.split_once('#').unwrap_or((line, ""));
            if let Some((key, value)) = body.trim().split_once(':') {
                out.push((key.trim(), value.trim(), comment.trim()));
            }
        }
    }
    out
}

#[test]
fn the_shipped_profiles_comment_every_constant_with_its_source_or_its_departure() {
    for (name, text) in PROFILES {
        for v in vitals::registry() {
            let lines = lines_under(text, v.id(), 4);
            assert!(!lines.is_empty(), "{name}: no block for {}", v.id());
            for spec in v.params() {
                let (_, value, comment) = lines
                    .iter()
                    .find(|(k, _, _)| *k == spec.key)
                    .unwrap_or_else(|| panic!("{name}: vitals.{}.{} is not written", v.id(), spec.key));
                let value: f64 = match *value {
                    "true" => 1.0,
                    "false" => 0.0,
                    x => x.parse().unwrap_or_else(|_| panic!("{name}: {}.{} = {x}", v.id(), spec.key)),
                };
                if value == spec.default {
                    assert!(
                        comment.contains(&spec.source.short()),
                        "{name}: vitals.{}.{} is the default; its comment `{comment}` should name `{}`",
                        v.id(),
                        spec.key,
                        spec.source.short()
                    );
                } else {
                    assert!(
                        comment.contains("default"),
                        "{name}: vitals.{}.{} departs from the default {}; its comment `{comment}` should say so",
                        v.id(),
                        spec.key,
                        shown(spec)
                    );
                }
            }
        }
        for spec in SETTINGS.iter().filter(|s| s.default.is_some()) {
            let (section, key) = spec.key.split_once('.').unwrap();
            let lines = lines_under(text, section, 2);
            let (_, value, comment) = lines
                .iter()
                .find(|(k, _, _)| *k == key)
                .unwrap_or_else(|| panic!("{name}: {} is not written", spec.key));
            let value: f64 = value.parse().unwrap();
            let default = spec.default.unwrap();
            let ok = if value == default {
                comment.contains(&spec.source.short())
            } else {
                comment.contains("default")
            };
            assert!(
                ok,
                "{name}: {} = {value}: comment `{comment}`, source `{}`",
                spec.key,
                spec.source.short()
            );
        }
    }
}

#[test]
fn docs_tables_give_every_default_with_its_source() {
    for v in vitals::registry() {
        let heading = format!("(`{}`, §", v.id());
        let start = DOCS
            .lines()
            .position(|l| l.starts_with("### ") && l.contains(&heading))
            .unwrap_or_else(|| panic!("docs/vitals.md has no section for {}", v.id()));
        let section: Vec<&str> = DOCS
            .lines()
            .skip(start + 1)
            .take_while(|l| !l.starts_with("### ") && !l.starts_with("## "))
            .collect();
        for spec in v.params() {
            let row = section
                .iter()
                .find(|l| l.starts_with(&format!("| `{}`", spec.key)))
                .unwrap_or_else(|| panic!("docs/vitals.md: no row for {}.{}", v.id(), spec.key));
            let cells: Vec<&str> = row.split('|').map(str::trim).collect();
            assert_eq!(cells.get(2), Some(&shown(spec).as_str()), "{}.{}: {row}", v.id(), spec.key);
            assert_eq!(cells.get(3), Some(&spec.source.short().as_str()), "{}.{}: {row}", v.id(), spec.key);
        }
    }
    for spec in SETTINGS.iter().filter(|s| s.key.starts_with("health.")) {
        let name = spec.key.rsplit('.').next().unwrap();
        let row = DOCS
            .lines()
            .find(|l| l.starts_with(&format!("| `{name}`")))
            .unwrap_or_else(|| panic!("docs/vitals.md: no row for {}", spec.key));
        let cells: Vec<&str> = row.split('|').map(str::trim).collect();
        assert_eq!(cells.get(2), Some(&format!("{}", spec.default.unwrap()).as_str()), "{row}");
        assert_eq!(cells.get(3), Some(&spec.source.short().as_str()), "{row}");
    }
}

#[test]
fn a_written_profile_and_inspect_name_each_default_s_source() {
    let profile = Profile::built_in("husky").unwrap();
    let yaml = profile.to_yaml(&[]);
    let back = Profile::from_yaml(&yaml, Path::new("written.yaml")).expect("a written profile loads back");
    assert_eq!(back, profile.complete());
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("sample_data/nominal.mcap");
    let recording = robot_vitals::recording::open(&path).unwrap();
    let report = robot_vitals::inspect::report(recording.info(), &profile, "built-in", &[]);
    for v in vitals::registry() {
        for spec in v.params() {
            let written = format!("default {}, {}", shown(spec), spec.source.short());
            let line = yaml
                .lines()
                .find(|l| l.trim_start().starts_with(&format!("{}:", spec.key)) && l.contains(&written));
            assert!(line.is_some(), "the written profile has no `{}` line with `{written}`", spec.key);
            let key = format!("vitals.{}.{}", v.id(), spec.key);
            let line = report
                .lines()
                .find(|l| l.trim_start().starts_with(&key))
                .unwrap_or_else(|| panic!("inspect: {key}"));
            assert!(line.contains(&spec.source.label()), "inspect: {line}");
        }
    }
}
