//! robot-vitals: the "robot vitals" and "robot health" of Ramesh, Stolkin and Chiou, *Robot
//! Vitals and Robot Health: Towards Systematically Quantifying Runtime Performance Degradation
//! in Robots Under Adverse Conditions*, computed from ROS recordings.
//!
//! How the parts fit, in the order data flows, with the types that pass between them:
//!
//! ```text
//! recording ──RawMessage──▶ sampling ──Ticks──▶ vitals ──VitalSeries──▶ health ──▶ analysis
//!  (bytes)    (Decoded)     (profile)  (inputs)  (signal, event, P)   (P, H, events)  │
//!                                                                                    ▼
//!                  report (CSV, JSON) · export (ROS 2 MCAP) · batch · fit · viz (Rerun chunks) · app
//! ```
//!
//! - [`recording`] opens a recording (ROS 2 MCAP file, rosbag2 `.db3` SQLite file, rosbag2
//!   directory of either, ROS 1 bag, MCAP with ROS 1 payloads) and streams its
//!   [`recording::RawMessage`]s; its `messages` module decodes
//!   the few types the vitals read into a [`recording::Decoded`].
//! - [`settings`] holds the profile's settings as plain data; [`profile`] reads, checks and
//!   writes them (YAML), with one table of the non-vital settings ([`profile::SETTINGS`]);
//!   [`mapping`] fits a profile's topics to a recording's (the `--topic` overrides, and the
//!   topics `inspect` suggests).
//! - [`sampling`] turns the message stream into the sampled inputs on the tick grid, zero-order
//!   held: an [`inputs::Ticks`]. [`inputs`] holds that type with [`inputs::Input`] (a role a
//!   topic fills) and [`inputs::InputStatus`], so that neither the vitals nor the profile depend
//!   on how a recording is read.
//! - [`vitals`] holds one file per vital behind the [`vitals::Vital`] trait (signal → event →
//!   P(suffering | event), the P by the vital's [`vitals::Curve`]), read from [`inputs::Ticks`]
//!   through a [`vitals::Context`] made of the vital's own settings and the robot's. Every part
//!   below iterates [`vitals::registry`], so a new vital is one file and one line.
//! - [`health`] is pure maths: the vitals' P combined into P(suffering), the entropy health,
//!   and the adverse events (the runs of ticks on which the alarm is raised); [`alarm`] is
//!   the alarm a robot acts on: the rule that raises it (`health.alarm`: the paper's level,
//!   the suffering rule, a vital's persistence, a CUSUM) and the latch that holds it.
//! - [`analysis`] ties these together for one recording and one profile, caching each stage so
//!   that a changed constant recomputes only what depends on it (one typed key per stage, one
//!   pipeline for the whole series and for the ticks a live analysis adds, T_comp's search and
//!   the summary beside it); its series are named by [`analysis::SeriesKey`] (vital and stage,
//!   P(suffering), health).
//! - [`report`] prints the summary and writes the per-tick CSV and JSON; [`export`] writes the
//!   analysis as ROS messages (a tick as a `DiagnosticArray`, each series as `Float64`) into an
//!   MCAP file, on the MCAP writer the simulator uses too; [`inspect`] lists a recording's topics
//!   and what a profile can compute from them; [`ceiling`] says which vitals' P cannot reach
//!   the alarm with the recording's sensors under the profile's constants (a 360-beam laser
//!   under the Husky's laser constants), for `inspect`, `analyze` and the tuning panel. Every
//!   file written goes through [`output`]: under a temporary name, renamed when whole, and
//!   refused before the read when it is, or lies inside, an input.
//! - [`batch`] scores a whole experiment (one row per recording, Spearman's ρ of health and
//!   T_comp, a plot), or one shard of it as Parquet for a cluster engine (`batch::shard`,
//!   `batch::parquet`) and the shards reduced back to the same figures (`batch::reduce`);
//!   [`evaluate`] tests the health and each vital against the fault windows
//!   beside the recordings ([`faults`] reads and writes those files, for `simulate` too), and ρ and the trend across levels under variants of the profile;
//!   [`fit`] fits a profile to a new robot from its own recordings; [`stats`] holds the
//!   statistics they share. [`experiment`] holds a whole experiment's runs for the tuning
//!   window and re-analyses them together, with the figures computed by `batch`'s and
//!   `evaluate`'s own functions.
//! - [`sim`] is a small kinematic simulator (a Husky or a TurtleBot3) that writes real ROS 2
//!   MCAP recordings.
//! - `testkit` (feature `testkit`, and in this crate's unit tests) writes the small recordings
//!   the tests and fuzz seeds read: messages in either encoding (the ROS 1 serializer is compiled
//!   only for it), MCAP, ROS 1 bags, rosbag2 `.db3` files and directories.
//! - `viz` (feature `viz`) turns an analysis into Rerun chunks and a layout (`viz::blueprint`,
//!   each plot framed on its data by `viz::frames`); `app` (feature `gui`) is the tuning window:
//!   the Rerun viewer with a side panel (`app::panel`) that retunes the profile live, over a
//!   session (`app::tuner::Tuner`, one run or an [`experiment`]) that knows nothing of egui; what
//!   the user asks is an `app::actions::Action`, carried out by the session, and every edit is a
//!   step of `app::history` for undo and redo.
//! - `live` (feature `live`) is `robot-vitals monitor`: the profile's topics subscribed over
//!   Zenoh (`rmw_zenoh` or `zenoh-bridge-ros2dds` keys), sampled and analysed tick by tick as
//!   they arrive ([`analysis::Analysis::extend`]) over a bounded history, the health published
//!   back as `/diagnostics`, `/robot_vitals/health` and `/robot_vitals/alarm`, the messages
//!   recorded as MCAP. With both
//!   features, `tune --live` runs the monitor on a thread (`app::live`) and the tuner retunes
//!   its snapshots ([`live::Snapshots`]): an `Analysis` crosses, nothing else.
//! - [`cli`] is the command line, one file per command over a thin parser: it loads what a
//!   command needs (with its progress bar) and hands it to the part that does the work;
//!   `main.rs` only calls it.
//!
//! No module imports one that imports it back: the arrows above are the only direction.

// No unsafe code in the product, and no way to allow it back (Cargo.toml's [lints] deny it and
// `unwrap` on every target; the unit tests may unwrap, clippy.toml).
#![cfg_attr(not(test), forbid(unsafe_code))]

pub mod alarm;
pub mod analysis;
#[cfg(feature = "gui")]
pub mod app;
pub mod batch;
pub mod ceiling;
pub mod cli;
pub mod evaluate;
pub mod experiment;
pub mod export;
pub mod faults;
pub mod fit;
pub mod health;
pub mod inputs;
pub mod inspect;
#[cfg(feature = "live")]
pub mod live;
pub mod mapping;
pub mod output;
pub mod profile;
pub mod recording;
pub mod report;
pub mod sampling;
pub mod settings;
pub mod sim;
pub mod stats;
#[cfg(any(test, feature = "testkit"))]
pub mod testkit;
pub mod vitals;
#[cfg(feature = "viz")]
pub mod viz;

#[cfg(test)]
mod tests {
    /// The crate doc's map stays true: every module declared here is named in it (as a link,
    /// or in backticks for the feature-gated ones), so a new module cannot be added unmapped.
    #[test]
    fn the_crate_doc_names_every_module() {
        let text = include_str!("lib.rs");
        let doc: String = text.lines().filter(|l| l.starts_with("//!")).collect::<Vec<_>>().join("\n");
        let modules: Vec<&str> = text
            .lines()
            .filter_map(|l| l.strip_prefix("pub mod "))
            .map(|m| m.trim_end_matches(';'))
            .collect();
        assert!(modules.len() >= 20, "{modules:?}");
        for m in modules {
            assert!(
                doc.contains(&format!("[`{m}`]")) || doc.contains(&format!("`{m}`")),
                "the crate doc does not name the module `{m}`"
            );
        }
    }
}
