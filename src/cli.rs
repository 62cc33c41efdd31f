//! The command line: one subcommand per job, each a thin layer over the library.
//!
//! Exit codes: 0 success, 1 bad input (a recording or profile that cannot be used), 2 usage.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context as _, Result};
use clap::{Parser, Subcommand};

use crate::analysis::analyse_file;
use crate::mapping::TopicOverride;
use crate::profile::Profile;
use crate::recording;
use crate::report;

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
        experiment: Experiment,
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

/// `batch`'s arguments.
///
/// With `--out x.csv` (or no `--out`) it scores the whole experiment here, as it always has.
/// With `--out DIR` (any name not ending in `.csv`), `--manifest`, `--shard` or `--shards`, it
/// runs one shard and writes Parquet under DIR (`src/batch/shard.rs` has the model); `batch
/// reduce DIR` then prints and writes what the unsharded run would.
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct BatchArgs {
    /// `reduce DIR`: the shards' results read back.
    #[command(subcommand)]
    pub reduce: Option<BatchCommand>,
    /// Recordings, or directories searched recursively for rosbag2 directories, .mcap and .bag.
    #[arg(required_unless_present = "manifest", conflicts_with = "manifest")]
    pub recordings: Vec<PathBuf>,
    /// A text file of recordings, one path a line (`#` comments; a relative path is taken from
    /// the manifest's folder). Writes Parquet (see --out).
    #[arg(long, value_name = "LIST")]
    pub manifest: Option<PathBuf>,
    /// A profile file, or a built-in profile: husky, turtlebot.
    #[arg(long, short, default_value = "husky")]
    pub profile: String,
    /// Score only shard I of N (0 ≤ I < N): the recordings whose id, a stable hash of the path
    /// as given (FNV-1a 64, MurmurHash3-finalised), is I modulo N. Without it, I comes from JOB_COMPLETION_INDEX with
    /// --shards N, or from SLURM_ARRAY_TASK_ID/SLURM_ARRAY_TASK_COUNT; else one shard.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<crate::batch::shard::Shard>,
    /// The number of shards of a Kubernetes Indexed Job (its completions); the index is
    /// JOB_COMPLETION_INDEX.
    #[arg(long, value_name = "N", conflicts_with = "shard")]
    pub shards: Option<usize>,
    /// `x.csv`: write one row per recording to this CSV file. Any other name: a directory for
    /// the shard's Parquet (DIR/recordings/shard=I-of-N/, DIR/ticks/recording=<id>/).
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// Draw the scatter of average health vs T_comp and box plots per label to this PNG.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// How many folders above a recording make its label (0: none).
    #[arg(long, default_value_t = 1)]
    pub label_depth: usize,
}

/// `batch`'s subcommand.
#[derive(Debug, Subcommand)]
pub enum BatchCommand {
    /// Read the shards' Parquet under DIR and print what an unsharded `batch` prints (ρ,
    /// per-label figures); write the same CSV and plot.
    Reduce {
        /// The shards' --out directory.
        dir: PathBuf,
        /// Write one row per recording to this CSV file.
        #[arg(long, short)]
        out: Option<PathBuf>,
        /// Draw the scatter of average health vs T_comp and box plots per label to this PNG.
        #[arg(long)]
        plot: Option<PathBuf>,
    },
}

/// What `batch` and `evaluate` both read: many recordings under one profile.
#[derive(Debug, clap::Args)]
pub struct Experiment {
    /// Recordings, or directories searched recursively for rosbag2 directories, .mcap and .bag.
    #[arg(required = true)]
    pub recordings: Vec<PathBuf>,
    /// A profile file, or a built-in profile: husky, turtlebot.
    #[arg(long, short, default_value = "husky")]
    pub profile: String,
}

/// `tune`'s arguments.
#[cfg(feature = "gui")]
#[derive(Debug, clap::Args)]
pub struct TuneArgs {
    /// Recordings, or directories searched recursively for rosbag2 directories, .mcap and .bag.
    #[cfg_attr(feature = "live", arg(required_unless_present = "live"))]
    #[cfg_attr(not(feature = "live"), arg(required = true))]
    pub recordings: Vec<PathBuf>,
    /// A profile file, or a built-in profile: husky, turtlebot.
    #[arg(long, short, default_value = "husky")]
    pub profile: String,
    /// Tune on a running robot over Zenoh instead of recordings (the monitor runs meanwhile,
    /// publishing the health under the profile as loaded).
    #[cfg(feature = "live")]
    #[arg(long, conflicts_with = "recordings")]
    pub live: bool,
    /// With --live: where the robot is, and what to record.
    #[cfg(feature = "live")]
    #[command(flatten)]
    pub link: LiveArgs,
}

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
    let (mut profile, path) = Profile::load(spec)?;
    let source = path.map(|p| p.display().to_string()).unwrap_or_else(|| format!("built-in {spec}"));
    if let Some(w) = crate::ceiling::unset_laser_estimator(&profile) {
        eprintln!("warning: {source}: {w}");
    }
    let with = apply_topics(&mut profile, topics, files)?;
    Ok((profile, source + &with))
}

/// Applies the `--topic` overrides to `profile` after checking them against the recordings of
/// `files`; what to add to the profile's name ("" without overrides).
fn apply_topics(profile: &mut Profile, topics: &[TopicOverride], files: &[PathBuf]) -> Result<String> {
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
/// How to reach the robot over Zenoh, for `monitor` and `tune --live`.
#[cfg(feature = "live")]
#[derive(Debug, Clone, Default, clap::Args)]
pub struct LiveArgs {
    /// The robot's Zenoh router (or bridge) to connect to, `tcp/HOST:7447`; repeat for several
    /// [default: tcp/localhost:7447].
    #[arg(long, value_name = "ENDPOINT")]
    pub connect: Vec<String>,
    /// `client` of the router (from a laptop: works whatever the router forwards between peers)
    /// or `peer` beside the robot's nodes, listening on loopback as rmw_zenoh's nodes do (on the
    /// robot) [default: client].
    #[arg(long, value_enum, conflicts_with = "zenoh_config")]
    pub mode: Option<crate::live::Mode>,
    /// A Zenoh configuration file (JSON5) instead of a session that connects to --connect.
    #[arg(long, value_name = "FILE", conflicts_with = "connect")]
    pub zenoh_config: Option<PathBuf>,
    /// The monitor's node name in the ROS graph (`ros2 node list`) [default: robot_vitals].
    #[arg(long, value_name = "NAME", value_parser = crate::live::graph::node_name)]
    pub node_name: Option<String>,
    /// The node's namespace [default: /].
    #[arg(long, value_name = "NAMESPACE", value_parser = crate::live::graph::namespace)]
    pub namespace: Option<String>,
    /// How topics are named on Zenoh: `rmw_zenoh` (<domain>/<topic>/<type>/<hash>) or
    /// `ros2dds` (zenoh-bridge-ros2dds: the topic name alone) [default: rmw_zenoh].
    #[arg(long, value_enum)]
    pub key_format: Option<crate::live::KeyFormat>,
    /// The ROS domain id (`rmw_zenoh` keys start with it) [default: $ROS_DOMAIN_ID, else 0].
    #[arg(long)]
    pub domain: Option<u32>,
    /// Sample messages at their receive time, or at their header stamp (the robot's clock:
    /// reproducible, and what `analyze` of a recording made with `--record` sees too)
    /// [default: receive].
    #[arg(long, value_enum)]
    pub stamps: Option<crate::live::Stamps>,
    /// Record the messages received to this ROS 2 MCAP file, for `analyze`, `replay`, `tune`.
    #[arg(long, value_name = "OUT.mcap")]
    pub record: Option<PathBuf>,
    /// Seconds of ticks kept: what `tune --live` shows and `--out` writes; older ticks are let
    /// go, so memory stays bounded however long it runs (at least 120 s, which is more than any
    /// vital looks back) [default: 3600].
    #[arg(long, value_name = "SECONDS", value_parser = history_seconds)]
    pub history: Option<f64>,
}

/// `--history`: a number of seconds, finite and > 0.
#[cfg(feature = "live")]
fn history_seconds(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(s) if s.is_finite() && s > 0.0 => Ok(s),
        _ => Err(format!("{text}: expected a number of seconds > 0")),
    }
}

/// The Zenoh endpoint when none is given: a router (or bridge) on this machine.
#[cfg(feature = "live")]
pub const DEFAULT_CONNECT: &str = "tcp/localhost:7447";

#[cfg(feature = "live")]
impl LiveArgs {
    /// Whether any of these flags was given (`tune` takes them only with `--live`).
    pub fn any(&self) -> bool {
        !self.connect.is_empty()
            || self.mode.is_some()
            || self.zenoh_config.is_some()
            || self.node_name.is_some()
            || self.namespace.is_some()
            || self.key_format.is_some()
            || self.domain.is_some()
            || self.stamps.is_some()
            || self.record.is_some()
            || self.history.is_some()
    }

    /// The endpoints to connect to: those given, else [`DEFAULT_CONNECT`]; none with a
    /// configuration file, which says its own.
    pub fn endpoints(&self) -> Vec<String> {
        match (&self.zenoh_config, self.connect.is_empty()) {
            (Some(_), _) => Vec::new(),
            (None, true) => vec![DEFAULT_CONNECT.to_owned()],
            (None, false) => self.connect.clone(),
        }
    }

    /// Where it connects, in words.
    pub fn describe(&self) -> String {
        match &self.zenoh_config {
            Some(path) => format!("Zenoh configuration {}", path.display()),
            None => {
                let mode = match self.mode.unwrap_or_default() {
                    crate::live::Mode::Client => "a client of",
                    crate::live::Mode::Peer => "a peer connected to",
                };
                format!("Zenoh, {mode} {}", self.endpoints().join(", "))
            }
        }
    }

    /// The monitor's options for `profile`, running until stopped unless `duration` is given.
    pub fn options(
        &self,
        profile: Profile,
        csv: Option<PathBuf>,
        duration: Option<std::time::Duration>,
    ) -> crate::live::MonitorOptions {
        crate::live::MonitorOptions {
            profile,
            connection: crate::live::Connection {
                mode: self.mode.unwrap_or_default(),
                connect: self.endpoints(),
                listen: Vec::new(),
                config: self.zenoh_config.clone(),
            },
            node: crate::live::Node {
                name: self
                    .node_name
                    .clone()
                    .unwrap_or_else(|| crate::live::graph::DEFAULT_NODE_NAME.to_owned()),
                namespace: self.namespace.clone().unwrap_or_else(|| "/".to_owned()),
                ..crate::live::Node::default()
            },
            key_format: self.key_format.unwrap_or_default(),
            domain: self
                .domain
                .or_else(|| std::env::var("ROS_DOMAIN_ID").ok().and_then(|d| d.trim().parse().ok()))
                .unwrap_or(0),
            stamps: self.stamps.unwrap_or_default(),
            record: self.record.clone(),
            csv,
            duration,
            history_s: self.history.unwrap_or(crate::live::engine::DEFAULT_HISTORY_S),
        }
    }
}

/// `monitor`'s arguments.
#[cfg(feature = "live")]
#[derive(Debug, clap::Args)]
pub struct MonitorArgs {
    /// A profile file, or a built-in profile: husky, turtlebot.
    #[arg(long, short, default_value = "husky")]
    pub profile: String,
    /// Where the robot is, and what to record.
    #[command(flatten)]
    pub link: LiveArgs,
    /// At the end, write every tick to this CSV file, as `analyze --out x.csv` does.
    #[arg(long, short, value_name = "OUT.csv")]
    pub out: Option<PathBuf>,
    /// Stop by itself after this many seconds.
    #[arg(long, value_name = "SECONDS")]
    pub duration: Option<f64>,
    /// Draw to a Rerun viewer started for it.
    #[cfg(feature = "viz")]
    #[arg(long, conflicts_with_all = ["connect_rerun", "save"])]
    pub spawn: bool,
    /// Draw to the Rerun viewer at this URL (`rerun+http://127.0.0.1:9876/proxy`).
    #[cfg(feature = "viz")]
    #[arg(long, value_name = "URL", conflicts_with = "save")]
    pub connect_rerun: Option<String>,
    /// Write what would be drawn to this `.rrd` file.
    #[cfg(feature = "viz")]
    #[arg(long, value_name = "OUT.rrd")]
    pub save: Option<PathBuf>,
}

/// Runs `monitor` until Ctrl-C (or `--duration`), printing warnings as they come.
#[cfg(feature = "live")]
fn monitor(args: MonitorArgs, topics: &[TopicOverride]) -> Result<()> {
    use std::sync::Arc;
    use std::sync::atomic::{AtomicBool, Ordering};

    let (profile, source) = load_profile(&args.profile, topics, &[])?;
    if let Some(path) = &args.out
        && !path.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv"))
    {
        anyhow::bail!("{}: monitor --out writes .csv only", path.display());
    }
    // The files it reads (the profile, a Zenoh configuration) are never written over, and no
    // two of its outputs are one file.
    let profile_file = PathBuf::from(&args.profile);
    let mut inputs: Vec<&std::path::Path> = vec![profile_file.as_path()];
    inputs.extend(args.link.zenoh_config.as_deref());
    #[cfg(feature = "viz")]
    let save = args.save.as_deref();
    #[cfg(not(feature = "viz"))]
    let save: Option<&std::path::Path> = None;
    let outputs: Vec<&std::path::Path> =
        [args.out.as_deref(), args.link.record.as_deref(), save].into_iter().flatten().collect();
    crate::output::check(&outputs, &inputs)?;
    for (i, a) in outputs.iter().enumerate() {
        let same = |b: &&&std::path::Path| std::path::absolute(a).ok() == std::path::absolute(b).ok();
        if let Some(b) = outputs[i + 1..].iter().find(same) {
            return Err(LiveUsage(format!(
                "{} and {}: two outputs of monitor in one file",
                a.display(),
                b.display()
            ))
            .into());
        }
    }
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = Arc::clone(&stop);
        // A second handler (a program that set one) is not an error worth stopping for.
        let _ = ctrlc::set_handler(move || stop.store(true, Ordering::Relaxed));
    }
    let duration =
        args.duration.filter(|d| d.is_finite() && *d >= 0.0).map(std::time::Duration::from_secs_f64);
    let options = args.link.options(profile, args.out.clone(), duration);
    eprintln!(
        "monitoring {} topic(s) of profile {source} over {}; Ctrl-C stops",
        crate::sampling::LiveSampler::new(&options.profile).topics().count(),
        args.link.describe(),
    );
    #[cfg(feature = "viz")]
    let mut rerun_sink =
        crate::live::viz::RerunSink::open(args.spawn, args.connect_rerun.as_deref(), args.save.as_deref())?;
    let mut sinks: Vec<&mut dyn crate::live::LiveSink> = Vec::new();
    #[cfg(feature = "viz")]
    if let Some(sink) = rerun_sink.as_mut() {
        sinks.push(sink);
    }
    let report = crate::live::run(&options, &stop, &mut sinks, &mut |w| eprintln!("{w}"))?;
    let s = report.stats;
    println!(
        "monitored {} ticks: {} message(s) received, {} sampled, {} undecodable, {} of a wrong type, {} dropped; {} published{}",
        report.analysis.len(),
        s.received,
        s.used,
        s.undecodable,
        s.wrong_type,
        report.dropped,
        report.published,
        report.recorded.map(|n| format!(", {n} recorded")).unwrap_or_default()
    );
    Ok(())
}

/// Reads the recordings (with a progress bar), or starts the monitor with `--live`, and opens
/// the tuning window.
#[cfg(feature = "gui")]
fn tune(args: TuneArgs, topics: &[TopicOverride]) -> Result<()> {
    #[cfg(feature = "live")]
    if args.live {
        return tune_live(&args, topics);
    } else if args.link.any() {
        return Err(LiveUsage("the connection flags (--connect, --record, ...) need --live".into()).into());
    }
    let (inputs, spec) = (&args.recordings, args.profile.as_str());
    let files = crate::batch::collect_recordings(inputs)?;
    let (file_profile, path) = Profile::load(spec)?;
    let mut profile = file_profile.clone();
    apply_topics(&mut profile, topics, &files)?;
    let mut tuner = if let ([input], [one]) = (inputs.as_slice(), files.as_slice())
        && input == one
    {
        let bar = progress_bar("reading");
        let tuner = crate::app::tuner::Tuner::load_with(one, profile, path, spec, &mut fraction_on(&bar))?;
        bar.finish_and_clear();
        tuner
    } else {
        let bar = count_bar("reading", files.len());
        let tuner = crate::app::tuner::Tuner::load_inputs_with(&files, profile, path, spec, &|| bar.inc(1))?;
        bar.finish_and_clear();
        for f in tuner.failures() {
            eprintln!("left out {}: {}", f.file.display(), f.reason);
        }
        tuner
    };
    // The overrides are an edit of the profile: marked dirty, and saved with it.
    tuner.file_profile = file_profile;
    crate::app::run(tuner)
}

/// `tune --live`: the monitor on a thread, the window on its snapshots; Ctrl-C or closing the
/// window stops the monitor, and the recording is complete before this returns.
#[cfg(all(feature = "gui", feature = "live"))]
fn tune_live(args: &TuneArgs, topics: &[TopicOverride]) -> Result<()> {
    let (file_profile, path) = Profile::load(&args.profile)?;
    let mut profile = file_profile.clone();
    apply_topics(&mut profile, topics, &[])?;
    let options = args.link.options(profile, None, None);
    let description = args.link.describe();
    eprintln!(
        "tuning on {} topic(s) over {description}; Ctrl-C or closing the window stops",
        crate::sampling::LiveSampler::new(&options.profile).topics().count()
    );
    let mut tuner = crate::app::tuner::Tuner::live(options, description, path, args.profile.clone());
    tuner.file_profile = file_profile;
    let stopper = tuner.live_feed().map(|f| f.stopper());
    if let Some(stop) = &stopper {
        let flag = stop.flag();
        // A second handler (a program that set one) is not an error worth stopping for.
        let _ = ctrlc::set_handler(move || flag.store(true, std::sync::atomic::Ordering::Relaxed));
    }
    // The window opens on the first ticks: the viewer then starts from data, as with a recording.
    eprintln!("waiting for the first tick…");
    while tuner.analysis().is_empty() && !stopper.as_ref().is_some_and(|s| s.requested()) {
        tuner.poll(&mut crate::app::tuner::NoViewer)?;
        if let Some(end) = tuner.live_feed().and_then(|f| f.ended().map(str::to_owned)) {
            anyhow::bail!("{end}");
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let shown = if stopper.as_ref().is_some_and(|s| s.requested()) {
        drop(tuner);
        Ok(())
    } else {
        crate::app::run(tuner)
    };
    // The window may not drop the tuner (and with it the feed) before the process ends: stop
    // and wait here, so that the recording is complete; whoever joined left how it ended.
    let summary = stopper.and_then(|stop| {
        let _ = stop.stop();
        stop.summary()
    });
    if shown.is_err()
        && let Some(s) = &summary
    {
        eprintln!("{}", s.line);
    }
    shown?;
    match summary {
        Some(s) if s.failed => anyhow::bail!("{}", s.line),
        Some(s) => eprintln!("{}", s.line),
        None => {}
    }
    Ok(())
}

fn analyze(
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
    let (info, analysis) = analyse_file(&recording, &profile, &mut fraction_on(&bar))?;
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

fn simulate(args: crate::sim::SimulateArgs) -> Result<()> {
    let config = args.config();
    if let Some(dir) = &args.sample_data {
        for report in crate::sim::sample_data(dir)? {
            print!("{report}");
        }
    } else if let Some(dir) = &args.experiment {
        for trial in crate::sim::experiment(&config, dir, args.trials)? {
            print!("{}", trial.report);
        }
        println!("wrote {}", dir.join("experiment.csv").display());
    } else if let Some(out) = &args.out {
        let report = crate::sim::simulate(&config, out)?;
        print!("{report}");
        // The ground truth beside the recording, for `evaluate` and `fit`.
        println!("wrote {}", crate::sim::write_fault_windows(&report)?.display());
    }
    Ok(())
}

fn inspect(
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

/// `--write-profile` onto a file that exists, without `--force`: a usage error (exit code 2).
#[derive(Debug, thiserror::Error)]
#[error("{}: exists; add --force to overwrite it", .0.display())]
pub struct WriteUsage(PathBuf);

#[cfg(feature = "viz")]
fn replay(
    path: PathBuf,
    profile: String,
    with_raw: bool,
    args: &rerun::clap::RerunArgs,
    topics: &[TopicOverride],
) -> Result<()> {
    let started = std::time::Instant::now();
    let (profile, _) = load_profile(&profile, topics, std::slice::from_ref(&path))?;
    let bar = progress_bar("reading");
    let (info, analysis) = analyse_file(&path, &profile, &mut fraction_on(&bar))?;
    bar.finish_and_clear();
    let read_s = started.elapsed().as_secs_f64();
    let (rec, _serve) = args.init(crate::viz::blueprint::APP_ID)?;
    crate::viz::blueprint::Layout::of(&analysis).send(&rec)?;
    crate::viz::send_all(&rec, &analysis, &info)?;
    if with_raw {
        for file in crate::viz::raw_files(&info) {
            rec.log_file_from_path(&file, None, false)
                .with_context(|| format!("importing {}", file.display()))?;
        }
    }
    rec.flush_blocking().map_err(|e| anyhow::anyhow!("flushing to Rerun: {e}"))?;
    println!(
        "replayed {} ticks of {} in {:.2} s ({:.2} s reading and analysing)",
        analysis.len(),
        info.path.display(),
        started.elapsed().as_secs_f64(),
        read_s
    );
    Ok(())
}

/// A bar counting recordings, drawn only on a terminal.
fn count_bar(label: &str, n: usize) -> indicatif::ProgressBar {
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
fn is_csv(path: &std::path::Path) -> bool {
    path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("csv"))
}

fn batch(args: BatchArgs, topics: &[TopicOverride]) -> Result<()> {
    if let Some(BatchCommand::Reduce { dir, out, plot }) = args.reduce {
        return reduce(&dir, out, plot);
    }
    let sharded = args.manifest.is_some()
        || args.shard.is_some()
        || args.shards.is_some()
        || args.out.as_deref().is_some_and(|o| !is_csv(o));
    if !sharded {
        return batch_here(&args.recordings, &args.profile, args.out, args.plot, args.label_depth, topics);
    }
    let Some(out) = args.out.filter(|o| !is_csv(o)) else {
        anyhow::bail!("a shard writes Parquet into a directory: give --out DIR (a name not ending in .csv)");
    };
    if args.plot.is_some() {
        anyhow::bail!("a shard draws no plot: give --plot to `batch reduce {}`", out.display());
    }
    let shard = crate::batch::shard::Shard::resolve(args.shard, args.shards, &|v| std::env::var(v).ok())?;
    let list = match &args.manifest {
        Some(m) => crate::batch::shard::read_manifest(m)?,
        None => crate::batch::shard::list_paths(&args.recordings)?,
    };
    let mut inputs: Vec<&std::path::Path> = list.iter().map(|l| l.path.as_path()).collect();
    inputs.extend(args.manifest.as_deref());
    crate::output::check(&[&out], &inputs)?;
    let mine_files: Vec<PathBuf> =
        crate::batch::shard::select(&list, shard).iter().map(|r| r.path.clone()).collect();
    let (profile, source) = load_profile(&args.profile, topics, &mine_files)?;
    let job = crate::batch::shard::ShardJob {
        recordings: &list,
        shard,
        out: &out,
        profile: &profile,
        profile_source: &source,
        options: crate::batch::BatchOptions { label_depth: args.label_depth },
    };
    let mine = crate::batch::shard::select(&list, shard).len();
    let bar = count_bar("analysing", mine);
    let kill_after = kill_after();
    let finished = std::sync::atomic::AtomicUsize::new(0);
    let report = crate::batch::shard::run_shard(&job, &|| {
        bar.inc(1);
        let n = finished.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1;
        if kill_after.is_some_and(|k| n >= k) {
            // Fault injection for the tests (see `kill_after`): die as a killed pod dies, with
            // the other recordings' files half written.
            std::process::abort();
        }
    })?;
    bar.finish_and_clear();
    let errors: Vec<(&std::path::Path, &str)> = report.errors().collect();
    println!(
        "shard {} of {}: {} of {} recordings with {source} ({} analysed, {} up to date, {} error{})",
        shard.index,
        shard.count,
        report.rows.len(),
        list.len(),
        report.analysed,
        report.reused,
        errors.len(),
        if errors.len() == 1 { "" } else { "s" }
    );
    for (path, reason) in errors {
        println!("  error {}: {reason}", path.display());
    }
    println!("wrote {}", report.file.display());
    Ok(())
}

/// `ROBOT_VITALS_TEST_KILL_AFTER=K`: a shard aborts the process once K recordings have been
/// analysed and written, as a pod killed mid-way would. For the tests of resumption only
/// (tests/fleet.rs); nothing else reads it.
fn kill_after() -> Option<usize> {
    std::env::var("ROBOT_VITALS_TEST_KILL_AFTER").ok()?.parse().ok()
}

/// Refuses, before anything is read, an output (of those given) that is or lies inside one of
/// `inputs` ([`crate::output::check`]).
fn check_outputs(
    outputs: &[Option<&std::path::Path>],
    inputs: &[PathBuf],
) -> Result<(), crate::output::Overlap> {
    let outputs: Vec<&std::path::Path> = outputs.iter().flatten().copied().collect();
    let inputs: Vec<&std::path::Path> = inputs.iter().map(PathBuf::as_path).collect();
    crate::output::check(&outputs, &inputs)
}

/// Prints what an unsharded `batch` prints for `result`, writes its CSV and plot.
fn batch_output(
    result: &crate::batch::BatchResult,
    source: &str,
    out: Option<PathBuf>,
    plot: Option<PathBuf>,
) -> Result<()> {
    let stats = crate::batch::experiment_stats(&result.rows);
    print!("{}", crate::batch::summary_text(result, &stats, source));
    if let Some(out) = out {
        crate::batch::save_csv(&result.rows, &out)?;
        println!("wrote {}", out.display());
    }
    if let Some(plot) = plot {
        crate::batch::plot(&result.rows, &stats, &plot)?;
        println!("wrote {}", plot.display());
    }
    if result.rows.is_empty() {
        anyhow::bail!("no recording could be analysed");
    }
    Ok(())
}

fn batch_here(
    inputs: &[PathBuf],
    profile: &str,
    out: Option<PathBuf>,
    plot: Option<PathBuf>,
    label_depth: usize,
    topics: &[TopicOverride],
) -> Result<()> {
    let files = crate::batch::collect_recordings(inputs)?;
    check_outputs(&[out.as_deref(), plot.as_deref()], &files)?;
    let (profile, source) = load_profile(profile, topics, &files)?;
    let bar = count_bar("analysing", files.len());
    let result =
        crate::batch::run(&files, &profile, &crate::batch::BatchOptions { label_depth }, &|| bar.inc(1));
    bar.finish_and_clear();
    batch_output(&result, &source, out, plot)
}

fn reduce(dir: &std::path::Path, out: Option<PathBuf>, plot: Option<PathBuf>) -> Result<()> {
    // The files read are the shards' recordings tables; a directory that has none is reduce's
    // to refuse.
    if let Ok((_, files)) = crate::batch::reduce::shard_files(dir) {
        check_outputs(&[out.as_deref(), plot.as_deref()], &files)?;
    }
    let reduced = crate::batch::reduce::reduce(dir)?;
    batch_output(&reduced.result, &reduced.profile_source, out, plot)
}

fn evaluate(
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

fn fit(
    nominal: &[PathBuf],
    degraded: &[PathBuf],
    (base, topics): (&str, &[TopicOverride]),
    out: &std::path::Path,
    name: Option<String>,
    options: &crate::fit::FitOptions,
    (report, alarm_grace, alarm_only): (bool, Option<f64>, bool),
) -> Result<()> {
    options.validate()?;
    if let Some(g) = alarm_grace {
        crate::evaluate::check_grace(g)?;
    }
    let nominal_files = crate::batch::collect_recordings(nominal)?;
    let degraded_files =
        if degraded.is_empty() { Vec::new() } else { crate::batch::collect_recordings(degraded)? };
    let all: Vec<PathBuf> = nominal_files.iter().chain(&degraded_files).cloned().collect();
    check_outputs(&[Some(out)], &all)?;
    let (base_profile, source) = load_profile(base, topics, &all)?;
    let windows: Vec<Option<Vec<(f64, f64)>>> =
        degraded_files.iter().map(|f| crate::fit::read_fault_windows(f)).collect::<Result<_, _>>()?;
    let bar = count_bar("analysing", nominal_files.len() + degraded_files.len());
    let analyse = |files: &[PathBuf]| {
        crate::batch::analyse_all(files, &base_profile, &|| bar.inc(1), &|file, _info, analysis| {
            (file.to_owned(), analysis)
        })
    };
    let nominal_runs = analyse(&nominal_files);
    let degraded_runs = analyse(&degraded_files);
    bar.finish_and_clear();
    let mut sources = crate::fit::FitSources { base: source, ..Default::default() };
    let mut nominal_analyses = Vec::new();
    for r in nominal_runs {
        match r {
            Ok((file, analysis)) => {
                sources.nominal.push(file);
                nominal_analyses.push(analysis);
            }
            Err(f) => eprintln!("skipped {}: {}", f.file.display(), f.reason),
        }
    }
    let mut degraded_analyses = Vec::new();
    for (r, w) in degraded_runs.into_iter().zip(windows) {
        match r {
            Ok((file, analysis)) => {
                sources.degraded.push((file, w.is_some()));
                degraded_analyses.push((analysis, w));
            }
            Err(f) => eprintln!("skipped {}: {}", f.file.display(), f.reason),
        }
    }
    if nominal_analyses.is_empty() {
        anyhow::bail!("no nominal recording could be analysed");
    }
    let nominal_refs: Vec<&crate::analysis::Analysis> = nominal_analyses.iter().collect();
    let degraded_refs: Vec<crate::fit::Degraded<'_>> = degraded_analyses
        .iter()
        .map(|(a, w)| crate::fit::Degraded { analysis: a, windows: w.as_deref() })
        .collect();
    // Every step (thresholds, curves, the ρ search) is done before the header is written, so
    // that the header describes the profile in the file.
    let (mut profile, mut header, result) = if alarm_only {
        let header = vec![
            format!(
                "Alarm chosen by robot-vitals {} `fit --alarm-only` at {} from {}; its vital constants are the base's.",
                env!("CARGO_PKG_VERSION"),
                crate::fit::utc_timestamp(std::time::SystemTime::now()),
                sources.base
            ),
            format!("Nominal runs: {}; degraded runs: {}.", sources.nominal.len(), sources.degraded.len()),
        ];
        (base_profile.clone(), header, None)
    } else {
        let mut result = crate::fit::fit(&nominal_refs, &degraded_refs, &base_profile, options);
        result.profile.robot.name =
            name.clone().unwrap_or_else(|| format!("{} (fitted)", base_profile.robot.name));
        let header = result.header(&sources, options);
        (result.profile.clone(), header, Some(result))
    };
    if let Some(name) = name.filter(|_| alarm_only) {
        profile.robot.name = name;
    }
    if let Some(grace_s) = alarm_grace {
        // A degraded run without a fault file has no windows to score against: left out.
        let runs: Vec<crate::fit::AlarmRun<'_>> = nominal_analyses
            .iter()
            .map(|a| crate::fit::AlarmRun { analysis: a, windows: &[] })
            .chain(
                degraded_analyses
                    .iter()
                    .filter_map(|(a, w)| Some(crate::fit::AlarmRun { analysis: a, windows: w.as_deref()? })),
            )
            .collect();
        let fitted = crate::fit::fit_alarm(&runs, &profile, grace_s, 5);
        profile.health.alarm = fitted.alarm.clone();
        let line = alarm_fit_line(&fitted);
        println!("{line}");
        header.push(line);
    }
    profile.save(out, &header)?;
    if let Some(result) = &result {
        for t in &result.thresholds {
            println!("{}: {} → {}", t.key, t.old, t.new);
        }
        for c in &result.changes {
            println!("vitals.{}.{}: {} → {}", c.vital, c.key, c.old, c.new);
        }
        if result.changes.is_empty() && result.thresholds.is_empty() {
            println!("no constant moved");
        }
        let mut paths = sources.nominal.clone();
        paths.extend(sources.degraded.iter().map(|(p, _)| p.clone()));
        if report {
            print!("{}", result.report_text(&paths));
        } else if let Some(line) = header.iter().find(|l| l.starts_with("ρ(")) {
            println!("{line}");
        }
    }
    println!("wrote {}", out.display());
    Ok(())
}

/// What `fit --alarm` prints and writes into the profile's header: the rule chosen and its
/// figures held out.
fn alarm_fit_line(f: &crate::fit::AlarmFit) -> String {
    let d = &f.held_out;
    let pct = d.rate.map_or("–".to_owned(), |r| format!("{:.0} %", 100.0 * r));
    let fa = d.false_alarms_per_hour.map_or("–".to_owned(), |x| format!("{x:.2}"));
    let delay = |v: Option<f64>| v.map_or("–".to_owned(), |x| format!("{x:.1}"));
    let a = &f.alarm;
    let rule = match a.rule {
        crate::settings::AlarmKind::Persistence => {
            format!(
                "persistence (P > {} for {} ticks, clear ≤ {} for {})",
                a.p_on, a.ticks, a.p_off, a.clear_ticks
            )
        }
        crate::settings::AlarmKind::Cusum => format!("cusum (κ {}, h {})", a.cusum_slack, a.cusum_threshold),
        other => other.key().to_owned(),
    };
    format!(
        "Alarm: {rule}, chosen of {} candidates; held out over {} folds: {}/{} fault windows ({pct}), {fa} false alarms/h over {:.2} h, delay median {} s, p90 {} s.",
        f.candidates,
        f.folds,
        d.detected,
        d.windows,
        d.hours,
        delay(d.delay_median_s),
        delay(d.delay_p90_s)
    )
}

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
        Command::Evaluate { experiment: Experiment { recordings, profile }, out, grace, compare } => {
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
