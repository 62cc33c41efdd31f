//! The flags of `robot-vitals simulate`: one recording, an experiment, or the sample data.

use std::path::PathBuf;

use super::{RobotModel, Scenario, SimConfig, Window};

/// `robot-vitals simulate`: write a simulated Husky or TurtleBot recording (ROS 2 MCAP).
#[derive(Debug, Clone, clap::Args)]
pub struct SimulateArgs {
    /// The `.mcap` file to write (one run).
    #[arg(required_unless_present_any = ["experiment", "sample_data"])]
    pub out: Option<PathBuf>,
    /// The robot: husky (the paper's Clearpath Husky, the husky profile's topics) or turtlebot
    /// (a TurtleBot3 Burger with its LDS-01 in a hall at 0.4 × the size, the turtlebot
    /// profile's topics). The shipped sample data is the Husky's whatever this says.
    #[arg(long, value_enum, default_value_t = RobotModel::Husky)]
    pub robot: RobotModel,
    /// nominal, laser-noise, uneven-terrain, high-friction, stuck, patrol, or a combination
    /// separated by commas (`laser-noise,uneven-terrain`).
    #[arg(long, short, default_value = "nominal")]
    pub scenario: Scenario,
    /// Seed of every random draw: the same seed writes the same file, byte for byte.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Length in seconds (patrol: default 600; otherwise a limit, the run ending 2 s after the
    /// robot arrives).
    #[arg(long)]
    pub duration: Option<f64>,
    /// laser-noise: the Gaussian noise added to each range grows with it, σ = SCALE·r (the σ at
    /// 1 m, metres) [default: 0.15].
    #[arg(long)]
    pub noise_scale: Option<f64>,
    /// laser-noise: when, START:END in seconds [default: 7:14].
    #[arg(long)]
    pub noise_window: Option<Window>,
    /// uneven-terrain: fraction of the floor that is rough, 0–1 [default: 0.3].
    #[arg(long)]
    pub terrain_share: Option<f64>,
    /// high-friction: fraction of the wheel speed lost to slip, 0–1 [default: 0.5].
    #[arg(long)]
    pub slip: Option<f64>,
    /// high-friction: when the wheels slip, START:END in seconds [default: 10:25].
    #[arg(long)]
    pub slip_window: Option<Window>,
    /// stuck: when the robot is held still, START:END in seconds [default: 10:25].
    #[arg(long)]
    pub stuck_window: Option<Window>,
    /// away-from-goal: when the robot drives away from its goal, START:END in seconds
    /// [default: 10:20].
    #[arg(long)]
    pub away_window: Option<Window>,
    /// The robot's cruising speed, m/s [default: the robot's: 0.5 Husky, 0.2 TurtleBot, which
    /// cannot go above 0.22].
    #[arg(long)]
    pub speed: Option<f64>,
    /// The laser's own range noise at all times (1σ), metres [default: the laser's: 0.004 an
    /// LMS-111's, 0.01 an LDS-01's].
    #[arg(long)]
    pub range_noise: Option<f64>,
    /// σ of the z-acceleration jolts on the flat floor while moving, m/s², as a lighter robot
    /// takes them [default: the robot's: 0 Husky, 0.3 TurtleBot].
    #[arg(long)]
    pub floor_jolt: Option<f64>,
    /// Write an experiment into this directory instead: four levels of the scenario's
    /// degradation × `--trials`, as `DIR/<level>/trial_<k>.mcap` (each trial its own seed, its
    /// fault windows beside it as `trial_<k>.faults.yaml`), and DIR/experiment.csv.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["out", "sample_data"])]
    pub experiment: Option<PathBuf>,
    /// Trials per level of an experiment.
    #[arg(long, default_value_t = 3)]
    pub trials: usize,
    /// Write the shipped sample recordings into this directory instead (fixed scenarios and
    /// seeds; the other flags are ignored).
    #[arg(long, value_name = "DIR", conflicts_with_all = ["out", "experiment"])]
    pub sample_data: Option<PathBuf>,
}

impl SimulateArgs {
    /// The configuration the flags describe, the robot's defaults ([`SimConfig::for_robot`])
    /// where a flag is absent; [`SimConfig::validate`] checks it when it is simulated.
    pub fn config(&self) -> SimConfig {
        let d = SimConfig::for_robot(self.robot);
        SimConfig {
            robot: self.robot,
            scenario: self.scenario.clone(),
            seed: self.seed,
            duration_s: self.duration,
            noise_scale_m: self.noise_scale.unwrap_or(d.noise_scale_m),
            noise_window: self.noise_window.unwrap_or(d.noise_window),
            terrain_share: self.terrain_share.unwrap_or(d.terrain_share),
            slip: self.slip.unwrap_or(d.slip),
            slip_window: self.slip_window.unwrap_or(d.slip_window),
            stuck_window: self.stuck_window.unwrap_or(d.stuck_window),
            away_window: self.away_window.unwrap_or(d.away_window),
            speed_m_per_s: self.speed.unwrap_or(d.speed_m_per_s),
            range_noise_m: self.range_noise.unwrap_or(d.range_noise_m),
            floor_jolt_m_per_s2: self.floor_jolt.unwrap_or(d.floor_jolt_m_per_s2),
        }
    }
}
