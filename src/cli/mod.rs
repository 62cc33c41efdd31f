//! The command line: one subcommand per job, each a thin layer over the library.
//!
//! Exit codes: 0 success, 1 bad input (a recording or profile that cannot be used), 2 usage.
//!
//! One file per command over a thin parser, as ripgrep and the `mcap` CLI lay theirs out: this
//! file holds the parser ([`Cli`], [`Command`]), [`main`] and the exit codes; `args.rs` the
//! argument structs more than one command takes; `common.rs` what the commands share (loading a
//! profile with its `--topic` overrides, progress bars, the output-over-input check); and one
//! file per command (`analyze.rs`, `batch.rs`, `evaluate.rs`, `fit.rs`, `inspect.rs`,
//! `monitor.rs`, `replay.rs`, `simulate.rs`, `tune.rs`).

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context as _, Result};
use clap::{Parser, Subcommand};

use crate::analysis::analyze_file;
use crate::mapping::TopicOverride;
use crate::profile::Profile;
use crate::recording;
use crate::report;

mod analyze;
mod args;
mod batch;
mod common;
mod evaluate;
mod fit;
mod inspect;
#[cfg(feature = "live")]
mod monitor;
#[cfg(feature = "viz")]
mod replay;
mod simulate;
#[cfg(feature = "gui")]
mod tune;

use analyze::analyze;
use args::*;
use batch::batch;
use common::*;
use evaluate::evaluate;
use fit::fit;
use inspect::inspect;
#[cfg(feature = "live")]
use monitor::monitor;
#[cfg(feature = "viz")]
use replay::replay;
use simulate::simulate;
#[cfg(feature = "gui")]
use tune::tune;

/// Robot vitals and robot health from ROS recordings.
#[derive(Debug, Parser)]
#[command(name = "robot-vitals", version, about, long_about = None)]
pub struct Cli {
    /// The job.
    #[command(subcommand)]
    pub command: Command,
    /// Map a role to a topic for this run, over the profile's mapping, as ROS remapping does
    /// (repeatable; NAME `none` unmaps it). Roles: ekf_odometry, raw_odometry, imu, scan, goal.
    /// For every command that takes a profile.
    #[arg(long = "topic", value_name = "ROLE=NAME", global = true)]
    pub topics: Vec<crate::mapping::TopicOverride>,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Analyse a recording: print the summary; `--out x.csv|x.json|x.mcap` writes every tick
    /// (any other extension is refused, exit code 2).
    Analyze {
        /// A `.mcap` file, a rosbag2 directory or a ROS 1 `.bag`.
        recording: PathBuf,
        /// A profile file, or a built-in profile: husky, turtlebot.
        #[arg(long, short, default_value = "husky")]
        profile: String,
        /// Write one row per tick (`.csv`), the ticks with the summary (`.json`), or the analysis
        /// as ROS 2 topics (`.mcap`: /diagnostics and /robot_vitals/..., for Foxglove,
        /// PlotJuggler and `ros2 bag play`).
        #[arg(long, short)]
        out: Option<PathBuf>,
        /// With `--out x.mcap`: copy the recording's own messages in too.
        #[arg(long, requires = "out")]
        with_input: bool,
    },
    /// Open the tuning window: the Rerun viewer with a side panel that retunes the profile live.
    /// With several recordings (or directories), the whole experiment: every run re-analysed on
    /// each change, ρ, per-label figures and detection in the panel. With `--live`, a running
    /// robot over Zenoh (the connection flags of `monitor`): the history so far re-analysed on
    /// each change.
    #[cfg(feature = "gui")]
    Tune(TuneArgs),
    /// Replay a recording's analysis to Rerun: every signal, event, P(suffering) and the health.
    #[cfg(feature = "viz")]
    Replay {
        /// A `.mcap` file, a rosbag2 directory or a ROS 1 `.bag`.
        recording: PathBuf,
        /// A profile file, or a built-in profile: husky, turtlebot.
        #[arg(long, short, default_value = "husky")]
        profile: String,
        /// Also import the recording's own messages (MCAP only) through Rerun's MCAP importer.
        #[arg(long)]
        with_raw: bool,
        /// Where the data goes: `--save out.rrd`, `--connect [URL]`, `--spawn` (the default).
        #[command(flatten)]
        rerun: rerun::clap::RerunArgs,
    },
    /// Monitor a running robot over Zenoh: the profile's topics subscribed (`rmw_zenoh` or
    /// `zenoh-bridge-ros2dds` keys), the vitals and health computed tick by tick, the health
    /// published back on /diagnostics (1 Hz) and /robot_vitals/health (each tick). Ctrl-C stops
    /// it, with the recording and the Rerun file complete.
    #[cfg(feature = "live")]
    Monitor(MonitorArgs),
    /// List a recording's topics and what a profile can compute from them; with
    /// `--write-profile`, write the profile with every role mapped to the topic suggested.
    Inspect {
        /// A `.mcap` file, a rosbag2 directory or a ROS 1 `.bag`.
        recording: PathBuf,
        /// A profile file, or a built-in profile: husky, turtlebot.
        #[arg(long, short, default_value = "husky")]
        profile: String,
        /// Write the profile with every role mapped to the topic suggested for this recording
        /// (the choice and the alternatives as comments); robot name and speeds stay the profile's.
        #[arg(long, value_name = "OUT.yaml")]
        write_profile: Option<PathBuf>,
        /// Overwrite the file of `--write-profile`.
        #[arg(long, requires = "write_profile")]
        force: bool,
    },
    /// Write a simulated Husky or TurtleBot recording (ROS 2 MCAP), an experiment, or the sample data.
    Simulate(crate::sim::SimulateArgs),
    /// Score a whole experiment: one row per recording, Spearman's ρ(average health, T_comp)
    /// over the reached runs, and per label (the folder a recording sits in) the median and IQR.
    /// At fleet scale, one shard of it as Parquet (`--shard I/N --out DIR`), and `batch reduce
    /// DIR` for the figures.
    Batch(BatchArgs),
    /// Test the health and each vital on ground truth: detection of the fault windows in
    /// `<recording>.faults.yaml`, false alarms, delay; ρ(average health, T_comp) with each vital
    /// left out and per combine mode × alarm rule; the trend across levels (Jonckheere–Terpstra).
    Evaluate {
        /// The recordings and the profile.
        #[command(flatten)]
        experiment: ExperimentArgs,
        /// Write the report as JSON to this file.
        #[arg(long, short)]
        out: Option<PathBuf>,
        /// An event that starts this many seconds after a fault window still catches it.
        #[arg(long, default_value_t = crate::evaluate::DEFAULT_GRACE_S)]
        grace: f64,
        /// Another profile (a file or a built-in) to score on the same runs, side by side with
        /// `--profile`: its ρ with each vital left out and each vital's detection. Repeatable;
        /// its sampling, topics and goal must be those of `--profile`.
        #[arg(long, value_name = "PROFILE")]
        compare: Vec<String>,
    },
    /// Fit a profile to a new robot from its own recordings: nominal runs set where each vital's
    /// P curve sits; degraded runs (or `<recording>.faults.yaml` windows) sharpen it.
    Fit {
        /// Nominal recordings, or directories of them.
        #[arg(required = true)]
        nominal: Vec<PathBuf>,
        /// Degraded recordings, or directories of them; a `<recording>.faults.yaml` beside one
        /// ([[start_s, end_s], ...], seconds since the first goal) limits it to those windows.
        #[arg(long, num_args = 1.., value_name = "RECORDING")]
        degraded: Vec<PathBuf>,
        /// The profile to start from (its topics, sampling and signal constants are kept).
        #[arg(long)]
        base: String,
        /// Where to write the fitted profile.
        #[arg(long, short)]
        out: PathBuf,
        /// Print each vital's separation before and after.
        #[arg(long)]
        report: bool,
        /// The fitted robot's name [default: the base's name, "(fitted)"].
        #[arg(long)]
        name: Option<String>,
        /// The share of nominal events that must sit low on the curve.
        #[arg(long, default_value_t = 0.95)]
        quantile: f64,
        /// The highest P allowed at that quantile.
        #[arg(long, default_value_t = 0.05)]
        target_p: f64,
        /// The high quantile of the nominal events that P = 0.5 is placed from (not their
        /// largest: one outlier tick must not move the curve).
        #[arg(long, default_value_t = 0.99)]
        half_quantile: f64,
        /// P = 0.5 this fraction of that quantile's distance from the median beyond it.
        #[arg(long, default_value_t = 0.5)]
        margin: f64,
        /// Keep the base's event thresholds (max speed, stall speed, drift rate, nominal
        /// speed) instead of setting them from the nominal signals first.
        #[arg(long)]
        keep_thresholds: bool,
        /// Then, taking every run given (nominal and degraded) as a trial of one task, search the
        /// constants for the most negative ρ(average health, T_comp), runs that did not reach
        /// their goal ranked as the slowest; cross-validated over runs, and the starting
        /// constants kept where the held-out ρ is not better.
        #[arg(long)]
        maximise_rho: bool,
        /// Then choose the alarm's rule and constants (`health.alarm`) on the nominal runs and
        /// the degraded runs' fault windows, cross-validated over runs (5 folds), and report
        /// the held-out detection, false alarms per hour and delay.
        #[arg(long)]
        alarm: bool,
        /// With `--alarm`: keep the base's vital constants and thresholds as they are, and
        /// choose the alarm alone (for a profile whose curves are already right, as the paper's
        /// Husky).
        #[arg(long, requires = "alarm")]
        alarm_only: bool,
        /// With `--alarm`: an alarm that starts this many seconds after a fault window still
        /// catches it (as `evaluate --grace`).
        #[arg(long, default_value_t = crate::evaluate::DEFAULT_GRACE_S)]
        grace: f64,
    },
}

/// A flag that only goes with another (`tune --record` without `--live`): a usage error (exit
/// code 2).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct LiveUsage(String);

/// A `--topic` that names a topic no recording has, or maps one to both odometry roles: a usage
/// error (exit code 2).
#[derive(Debug, thiserror::Error)]
#[error(transparent)]
pub struct TopicUsage(crate::mapping::MappingError);
/// `--write-profile` onto a file that exists, without `--force`: a usage error (exit code 2).
#[derive(Debug, thiserror::Error)]
#[error("{}: exists; add --force to overwrite it", .0.display())]
pub struct WriteUsage(PathBuf);

/// Runs the command line and returns the process exit code.
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() { ExitCode::from(2) } else { ExitCode::SUCCESS };
        }
    };
    let topics = cli.topics;
    let result = match cli.command {
        Command::Analyze { recording, profile, out, with_input } => {
            analyze(recording, profile, out, with_input, &topics)
        }
        Command::Inspect { recording, profile, write_profile, force } => {
            inspect(recording, profile, &topics, write_profile, force)
        }
        #[cfg(feature = "live")]
        Command::Monitor(args) => monitor(args, &topics),
        #[cfg(feature = "gui")]
        Command::Tune(args) => tune(args, &topics),
        #[cfg(feature = "viz")]
        Command::Replay { recording, profile, with_raw, rerun } => {
            replay(recording, profile, with_raw, &rerun, &topics)
        }
        Command::Simulate(_) if !topics.is_empty() => {
            eprintln!("error: --topic maps a profile's roles; simulate takes no profile");
            return ExitCode::from(2);
        }
        Command::Simulate(args) => simulate(args),
        Command::Batch(args) => batch(args, &topics),
        Command::Evaluate { experiment: ExperimentArgs { recordings, profile }, out, grace, compare } => {
            evaluate(&recordings, (&profile, &compare), out, grace, &topics)
        }
        Command::Fit {
            nominal,
            degraded,
            base,
            out,
            report,
            name,
            quantile,
            target_p,
            half_quantile,
            margin,
            keep_thresholds,
            maximise_rho,
            alarm,
            alarm_only,
            grace,
        } => {
            let options = crate::fit::FitOptions {
                quantile,
                target_p,
                half_quantile,
                margin,
                thresholds: !keep_thresholds,
                maximise_rho,
                ..Default::default()
            };
            fit(
                &nominal,
                &degraded,
                (&base, &topics),
                &out,
                name,
                &options,
                (report, alarm.then_some(grace), alarm_only),
            )
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(exit_code(&e))
        }
    }
}

/// 2 for a usage error the parser could not catch (an `--out` the tool does not write, or one
/// over or inside an input), 1 for everything else: input that cannot be used.
fn exit_code(e: &anyhow::Error) -> u8 {
    if e.chain().any(|c| {
        c.is::<report::OutUsage>()
            || c.is::<TopicUsage>()
            || c.is::<WriteUsage>()
            || c.is::<LiveUsage>()
            || c.is::<crate::output::Overlap>()
    }) {
        2
    } else {
        1
    }
}
