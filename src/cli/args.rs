//! The arguments that more than one command takes, or that are large enough to be a struct of
//! their own: the batch and experiment inputs, `tune`'s, and the live connection's.

use super::*;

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
pub struct ExperimentArgs {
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

    /// Refuses `outputs` (the recording, a CSV, an `.rrd`) over the files a live session reads:
    /// the profile `profile` names (when it is a file) and the Zenoh configuration; or two of
    /// them in one file.
    pub fn check_outputs(
        &self,
        profile: &str,
        outputs: &[&std::path::Path],
    ) -> Result<(), crate::output::Overlap> {
        let profile_file = PathBuf::from(profile);
        let mut inputs = vec![profile_file.as_path()];
        inputs.extend(self.zenoh_config.as_deref());
        crate::output::check(outputs, &inputs)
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

/// Why `--history` was refused: the text given.
#[cfg(feature = "live")]
#[derive(Debug, thiserror::Error)]
#[error("{0}: expected a number of seconds > 0")]
pub(super) struct NotSeconds(String);

/// `--history`: a number of seconds, finite and > 0.
#[cfg(feature = "live")]
pub(super) fn history_seconds(text: &str) -> Result<f64, NotSeconds> {
    match text.trim().parse::<f64>() {
        Ok(s) if s.is_finite() && s > 0.0 => Ok(s),
        _ => Err(NotSeconds(text.to_owned())),
    }
}

/// The Zenoh endpoint when none is given: a router (or bridge) on this machine.
#[cfg(feature = "live")]
pub const DEFAULT_CONNECT: &str = "tcp/localhost:7447";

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
