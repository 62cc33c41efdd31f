//! A small kinematic simulator that writes ROS 2 MCAP recordings of a robot (a Husky, or a
//! TurtleBot3 Burger: [`SimConfig::robot`]) driving to a goal, with the adverse conditions of
//! the paper's experiments switched on at known times, so that the vitals can be checked
//! against what happened, a profile fitted to a robot (§III-F), and the tool tried without one.
//!
//! The robot (a unicycle, the Husky by default at the husky profile's 0.5 m/s) follows a fixed,
//! collision-free lane through a walled hall with boxes and pillars ([`world::Arena::hall`])
//! from start to goal. The Husky publishes exactly the husky profile's topics at the rates of
//! the real robot: goal (once, and at each turn of a patrol), raw and fused odometry at 20 Hz,
//! IMU at 50 Hz, a 541-beam LMS-111 scan at 10 Hz, each message's log time equal to its header
//! stamp, the first at [`START_TIME_S`]. The TurtleBot publishes the turtlebot profile's topics
//! with its 360-beam LDS-01 at 5 Hz, in the same hall at 0.4 × the size
//! ([`platform::TURTLEBOT`] says what each of its constants is and where it comes from). On
//! either, the cruising speed, the laser's own noise and the jolts of the flat floor can be set
//! ([`SimConfig::speed_m_per_s`], [`SimConfig::range_noise_m`],
//! [`SimConfig::floor_jolt_m_per_s2`]). Every random draw comes from a ChaCha8 stream of the
//! seed, one stream per purpose, so a seed gives the same file byte for byte, and switching a
//! condition on does not change the noise of the sensors it does not touch.
//!
//! - [`scenario`]: the conditions and their windows; [`platform`]: the robots; [`world`]: the
//!   hall, ray casting and the rough floor; [`robot`]: kinematics, controller, wheel odometry;
//!   [`sensors`]: the messages; [`writer`]: the MCAP file; [`mod@experiment`]: levels × trials and
//!   the sample data; [`args`]: the `simulate` command's flags.
//!
//! Over 600 lines: `simulate` is one pass over the clock that each part (robot, sensors, world,
//! scenario, writer: the submodules) is stepped by, and its constants are documented here,
//! where the loop reads them.

pub mod args;
pub mod experiment;
pub mod platform;
pub mod robot;
pub mod scenario;
pub mod sensors;
pub mod world;
pub mod writer;

use std::fmt;
use std::path::{Path, PathBuf};

use rand::{Rng as _, SeedableRng as _};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

pub use args::SimulateArgs;
pub use experiment::{TrialReport, experiment, sample_data};
pub use platform::RobotModel;
pub use scenario::{Condition, Scenario, Window};

use robot::{Controller, Effects, Robot};
use sensors::ImuReading;
use world::Terrain;
use writer::{SimWriter, Topic};

/// Log time of the first message, seconds since the epoch (June 2025).
pub const START_TIME_S: u64 = 1_750_000_000;
/// The simulation step, nanoseconds (100 Hz): every sensor rate divides it.
const STEP_NS: u64 = 10_000_000;
const STEP_S: f64 = STEP_NS as f64 * 1e-9;
/// Steps between IMU messages (50 Hz) and odometry messages (20 Hz); the laser's own rate is
/// its [`platform::Laser::scan_every_steps`].
const IMU_EVERY: u64 = 2;
const ODOM_EVERY: u64 = 5;
/// How long a point-to-point run goes on after the robot stops at its goal, seconds: a bag is
/// stopped by hand a moment after the robot arrives.
const AFTER_ARRIVAL_S: f64 = 2.0;
/// A point-to-point run that has not arrived by then is ended, seconds.
const DEFAULT_LIMIT_S: f64 = 600.0;
/// The planner takes this long (uniform, seconds) from a goal to its first velocity command,
/// so that the trials of one level differ a little even on a clean floor.
const PLANNING_DELAY_S: std::ops::Range<f64> = 0.1..0.5;
/// The default `laser-noise` scale: σ = 0.15·r, 19 cm at the lane's 1.25 m from the boxes,
/// 75 cm at 5 m.
pub const DEFAULT_NOISE_SCALE: f64 = 0.15;
/// Each run's cruising speed is the configured one times a factor drawn uniformly from
/// 1 ± this (a driver, a battery, a tyre pressure of its own).
pub const SPEED_VARIATION: f64 = 0.04;
/// Each run starts with its heading off the lane by a draw of this σ, radians (the robot is
/// set down by hand).
pub const HEADING_VARIATION_RAD: f64 = 0.05;
/// Longest recording the simulator writes, seconds (a day).
pub const MAX_DURATION_S: f64 = 86_400.0;
/// The husky profile's goal tolerance, metres: [`SimReport::goal_reached_s`] uses it (for the
/// Husky; each robot's is its [`platform::Platform::goal_tolerance_m`]) so that it matches the
/// T_comp the analysis finds (to within a tick).
pub const GOAL_TOLERANCE_M: f64 = 0.5;
/// On a rough patch the planner slows the robot to this fraction of its speed.
pub const ROUGH_SPEED_FACTOR: f64 = 0.5;

/// `away-from-goal`: how far behind the robot (seen from the goal) the point it drives to
/// lies, metres; further than it can reach in the window, so that it drives away throughout.
const DETOUR_M: f64 = 20.0;
/// The Husky's jolts on a rough patch: the z acceleration is offset by a draw of this σ, m/s²,
/// held for a random 0.3–1.0 s (wheels climbing and dropping off bumps, the body pitching),
/// with vibration of [`ROUGH_VIBRATION_M_PER_S2`] on top (another robot's: its
/// [`platform::Body`]).
pub const ROUGH_JOLT_M_PER_S2: f64 = 2.5;
/// The Husky's vibration on a rough patch (1σ), m/s².
pub const ROUGH_VIBRATION_M_PER_S2: f64 = 0.3;
/// The local planner's reaction to the laser ([`platform::Planner`]): the shortest range within
/// ±90° of ahead slows it linearly from full speed at the robot's slow margin + span to
/// `MIN_CLEARANCE_FACTOR` of it at the margin, so that the phantom close returns of a noisy
/// laser slow the robot as they would through a costmap. The lane keeps 1.25 m (the Husky's)
/// or 0.5 m (the TurtleBot's) from everything, above the full-speed range.
const CLEARANCE_CONE_RAD: f64 = std::f64::consts::FRAC_PI_2;
const MIN_CLEARANCE_FACTOR: f64 = 0.2;
/// Time constant of the planner's speed limit, seconds.
const CLEARANCE_TAU_S: f64 = 0.5;

/// What to simulate.
#[derive(Debug, Clone, PartialEq)]
pub struct SimConfig {
    /// The robot: its drive, sensors, topics and hall ([`RobotModel::platform`]).
    pub robot: RobotModel,
    /// The conditions.
    pub scenario: Scenario,
    /// Seed of every random draw.
    pub seed: u64,
    /// Length of the recording, seconds: required in spirit for a patrol (default 600 s); for a
    /// point-to-point run a limit (default: 2 s after arrival, at most 600 s).
    pub duration_s: Option<f64>,
    /// `laser-noise`: the added Gaussian noise per metre of range, σ = `noise_scale_m`·r (so
    /// the σ at a range of 1 m, metres), as the paper's Gazebo noise plugin adds it.
    pub noise_scale_m: f64,
    /// `laser-noise`: when the noise is on.
    pub noise_window: Window,
    /// `uneven-terrain`: fraction (0–1) of the floor covered by rough patches.
    pub terrain_share: f64,
    /// `high-friction`: fraction (0–1) of the wheel speed lost to slip.
    pub slip: f64,
    /// `high-friction`: when the wheels slip.
    pub slip_window: Window,
    /// `stuck`: when the robot is held still.
    pub stuck_window: Window,
    /// `away-from-goal`: when the robot drives away from its goal.
    pub away_window: Window,
    /// The robot's cruising speed on an open floor, m/s (the robot's
    /// [`platform::Platform::cruise_speed_m_per_s`]: the Husky's
    /// [`robot::NOMINAL_SPEED_M_PER_S`], the TurtleBot's 0.2 m/s).
    pub speed_m_per_s: f64,
    /// The laser's own range noise at all times (1σ), metres (the LMS-111's
    /// [`sensors::RANGE_NOISE_M`], the LDS-01's 0.01 m): a cheaper laser is noisier without any
    /// fault.
    pub range_noise_m: f64,
    /// σ of the z-acceleration jolts the robot takes on the *flat* floor while it moves, m/s²
    /// (0 for the Husky, whose weight rides out the joints and grit of the floor; 0.3 for the
    /// TurtleBot): a lighter robot bounces on them. Held for a random 0.3–1.0 s like the
    /// rough-patch jolts.
    pub floor_jolt_m_per_s2: f64,
}

impl Default for SimConfig {
    /// The Husky's defaults.
    fn default() -> Self {
        Self {
            robot: RobotModel::Husky,
            scenario: Scenario::nominal(),
            seed: 1,
            duration_s: None,
            noise_scale_m: DEFAULT_NOISE_SCALE,
            noise_window: Window::new(7.0, 14.0),
            terrain_share: 0.3,
            slip: 0.5,
            slip_window: Window::new(10.0, 25.0),
            stuck_window: Window::new(10.0, 25.0),
            away_window: Window::new(10.0, 20.0),
            speed_m_per_s: robot::NOMINAL_SPEED_M_PER_S,
            range_noise_m: sensors::RANGE_NOISE_M,
            floor_jolt_m_per_s2: 0.0,
        }
    }
}

impl SimConfig {
    /// The default configuration for `scenario`, on the Husky.
    pub fn for_scenario(scenario: Scenario) -> Self {
        Self { scenario, ..Self::default() }
    }

    /// The default configuration of a nominal run of `robot`: its cruising speed, its laser's
    /// own noise and its floor jolts; the windows, levels and seed the Husky's (the TurtleBot's
    /// runs take the Husky's times, [`platform`]).
    pub fn for_robot(robot: RobotModel) -> Self {
        let p = robot.platform();
        Self {
            robot,
            speed_m_per_s: p.cruise_speed_m_per_s,
            range_noise_m: p.laser.own_noise_m,
            floor_jolt_m_per_s2: p.body.floor_jolt_m_per_s2,
            ..Self::default()
        }
    }

    /// Refuses values the simulation cannot honour.
    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |what: String| Err(SimError::Config(what));
        if let Some(d) = self.duration_s
            && !(d.is_finite() && d > 0.0 && d <= MAX_DURATION_S)
        {
            return bad(format!("duration {d} s: expected 0 < duration ≤ {MAX_DURATION_S} s"));
        }
        if !(self.noise_scale_m.is_finite() && (0.0..=2.0).contains(&self.noise_scale_m)) {
            return bad(format!("noise scale {}: expected 0–2 (σ per metre of range)", self.noise_scale_m));
        }
        if !(0.0..=1.0).contains(&self.terrain_share) {
            return bad(format!("terrain share {}: expected 0–1", self.terrain_share));
        }
        if !(0.0..1.0).contains(&self.slip) {
            return bad(format!("slip {}: expected 0 ≤ slip < 1", self.slip));
        }
        let top = self.robot.platform().top_speed_m_per_s.unwrap_or(2.0);
        if !(self.speed_m_per_s.is_finite() && self.speed_m_per_s >= 0.05 && self.speed_m_per_s <= top) {
            return bad(format!(
                "speed {} m/s: expected 0.05–{top} m/s for the {}",
                self.speed_m_per_s,
                self.robot.name()
            ));
        }
        if !(self.range_noise_m.is_finite() && (0.0..=1.0).contains(&self.range_noise_m)) {
            return bad(format!("range noise {} m: expected 0–1 m", self.range_noise_m));
        }
        if !(self.floor_jolt_m_per_s2.is_finite() && (0.0..=20.0).contains(&self.floor_jolt_m_per_s2)) {
            return bad(format!("floor jolt {} m/s²: expected 0–20 m/s²", self.floor_jolt_m_per_s2));
        }
        for (name, w) in [
            ("noise", self.noise_window),
            ("slip", self.slip_window),
            ("stuck", self.stuck_window),
            ("away", self.away_window),
        ] {
            if !(w.start_s.is_finite() && w.end_s.is_finite() && 0.0 <= w.start_s && w.start_s <= w.end_s) {
                return bad(format!("{name} window {w}: expected 0 ≤ start ≤ end"));
            }
        }
        Ok(())
    }
}

/// Why a simulation could not be written.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// A configuration value out of range.
    #[error("simulation: {0}")]
    Config(String),
    /// The file could not be created or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The MCAP writer refused the recording.
    #[error(transparent)]
    Write(crate::export::writer::WriteError),
}

impl From<crate::export::writer::WriteError> for SimError {
    /// A file that cannot be written is the simulation's own I/O error, whichever part wrote it.
    fn from(e: crate::export::writer::WriteError) -> Self {
        match e {
            crate::export::writer::WriteError::Io { path, source } => Self::Io { path, source },
            other => Self::Write(other),
        }
    }
}

/// Something the scenario made happen, and when.
#[derive(Debug, Clone, PartialEq)]
pub struct Episode {
    /// Start, seconds since the first message.
    pub start_s: f64,
    /// End, seconds since the first message.
    pub end_s: f64,
    /// The condition that caused it.
    pub condition: Condition,
    /// What happened, for a person.
    pub detail: String,
}

/// What a simulation wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct SimReport {
    /// The file.
    pub path: PathBuf,
    /// The robot.
    pub robot: RobotModel,
    /// The scenario, as named on the command line.
    pub scenario: String,
    /// The seed.
    pub seed: u64,
    /// From the first to the last message, seconds.
    pub duration_s: f64,
    /// Messages written.
    pub messages: u64,
    /// Size of the file, bytes.
    pub size_bytes: u64,
    /// Goal messages written.
    pub goals: usize,
    /// When the robot first came within its profile's goal tolerance
    /// ([`platform::Platform::goal_tolerance_m`], the Husky's [`GOAL_TOLERANCE_M`]) of the last
    /// goal after it was sent, seconds; `None` if it did not.
    pub goal_reached_s: Option<f64>,
    /// What happened when, in order of start.
    pub episodes: Vec<Episode>,
}

impl fmt::Display for SimReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let reached = match self.goal_reached_s {
            Some(t) => format!("goal within {} m at {t:.1} s", self.robot.platform().goal_tolerance_m),
            None => "goal not reached".into(),
        };
        writeln!(
            f,
            "wrote {} ({}{}, seed {}): {:.1} s, {} messages, {} goal(s), {:.2} MB; {reached}",
            self.path.display(),
            robot_prefix(self.robot),
            self.scenario,
            self.seed,
            self.duration_s,
            self.messages,
            self.goals,
            self.size_bytes as f64 / 1e6
        )?;
        for e in &self.episodes {
            writeln!(f, "  {:>7.1} s – {:>7.1} s  {}: {}", e.start_s, e.end_s, e.condition.name(), e.detail)?;
        }
        Ok(())
    }
}

/// `turtlebot, ` before the scenario where a report or a fault file names it; nothing for the
/// Husky, whose lines read as they always have.
fn robot_prefix(robot: RobotModel) -> String {
    match robot {
        RobotModel::Husky => String::new(),
        other => format!("{}, ", other.name()),
    }
}

/// One independent random stream per purpose.
struct Streams {
    terrain: ChaCha8Rng,
    laser: ChaCha8Rng,
    imu: ChaCha8Rng,
    fused: ChaCha8Rng,
    jolts: ChaCha8Rng,
    planner: ChaCha8Rng,
    floor: ChaCha8Rng,
    trial: ChaCha8Rng,
}

impl Streams {
    fn new(seed: u64) -> Self {
        let stream = |n: u64| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            rng.set_stream(n);
            rng
        };
        Self {
            terrain: stream(1),
            laser: stream(2),
            imu: stream(3),
            fused: stream(4),
            jolts: stream(5),
            planner: stream(6),
            floor: stream(7),
            trial: stream(8),
        }
    }
}

/// How one run's robot differs from the nominal one, drawn once from its own stream so that
/// no other draw moves.
struct TrialVariation {
    speed_factor: f64,
    heading_offset_rad: f64,
}

impl TrialVariation {
    fn draw(rng: &mut ChaCha8Rng) -> Self {
        let speed_factor = 1.0 + rng.random_range(-SPEED_VARIATION..=SPEED_VARIATION);
        // Clipped at 3σ so that a rare draw cannot point the robot at a wall.
        let heading_offset_rad =
            (HEADING_VARIATION_RAD * rng.sample::<f64, _>(StandardNormal)).clamp(-0.15, 0.15);
        Self { speed_factor, heading_offset_rad }
    }
}

/// The z-acceleration jolts of uneven ground: an offset of σ `jolt_m_per_s2` held for a random
/// time, then redrawn, with white vibration of σ `vibration_m_per_s2` on top.
struct Jolts {
    jolt_m_per_s2: f64,
    vibration_m_per_s2: f64,
    offset_m_per_s2: f64,
    remaining_s: f64,
}

impl Jolts {
    fn new(jolt_m_per_s2: f64, vibration_m_per_s2: f64) -> Self {
        Self { jolt_m_per_s2, vibration_m_per_s2, offset_m_per_s2: 0.0, remaining_s: 0.0 }
    }

    /// The z acceleration on top of gravity for the next `dt_s`.
    fn next(&mut self, on: bool, dt_s: f64, rng: &mut ChaCha8Rng) -> f64 {
        if !on {
            self.offset_m_per_s2 = 0.0;
            self.remaining_s = 0.0;
            return 0.0;
        }
        self.remaining_s -= dt_s;
        if self.remaining_s <= 0.0 {
            self.offset_m_per_s2 = self.jolt_m_per_s2 * rng.sample::<f64, _>(StandardNormal);
            self.remaining_s = rng.random_range(0.3..1.0);
        }
        self.offset_m_per_s2 + self.vibration_m_per_s2 * rng.sample::<f64, _>(StandardNormal)
    }
}

/// The windowed conditions as episodes, clipped to the recording.
fn window_episodes(config: &SimConfig, duration_s: f64) -> Vec<Episode> {
    let s = &config.scenario;
    let mut out = Vec::new();
    let mut push = |on: bool, w: Window, condition: Condition, detail: String| {
        if on && w.start_s < duration_s && w.length_s() > 0.0 {
            out.push(Episode { start_s: w.start_s, end_s: w.end_s.min(duration_s), condition, detail });
        }
    };
    push(
        s.has(Condition::LaserNoise) && config.noise_scale_m > 0.0,
        config.noise_window,
        Condition::LaserNoise,
        format!("Gaussian range noise σ = {}·r on every beam", config.noise_scale_m),
    );
    push(
        s.has(Condition::HighFriction) && config.slip > 0.0,
        config.slip_window,
        Condition::HighFriction,
        format!("wheels slip {:.0} %: raw odometry runs ahead of the fused estimate", config.slip * 100.0),
    );
    push(
        s.has(Condition::Stuck),
        config.stuck_window,
        Condition::Stuck,
        "held still: wheels blocked, no motion".into(),
    );
    push(
        s.has(Condition::AwayFromGoal),
        config.away_window,
        Condition::AwayFromGoal,
        "drives away from its goal, then turns back".into(),
    );
    out
}

/// Simulates `config` and writes the recording to `path` (an `.mcap` file).
#[allow(
    clippy::too_many_lines,
    reason = "the simulation's one loop over the clock, which steps each part (the submodules) in turn"
)]
pub fn simulate(config: &SimConfig, path: &Path) -> Result<SimReport, SimError> {
    config.validate()?;
    let scenario = &config.scenario;
    let patrol = scenario.has(Condition::Patrol);
    let limit_s = config.duration_s.unwrap_or(DEFAULT_LIMIT_S);
    let platform = config.robot.platform();
    let (laser, body, planner) = (&platform.laser, &platform.body, &platform.planner);
    let arena = (platform.arena)();
    let mut rng = Streams::new(config.seed);
    let share = if scenario.has(Condition::UnevenTerrain) { config.terrain_share } else { 0.0 };
    let terrain = Terrain::new(&arena, share, &mut rng.terrain);

    let mut recorder = SimWriter::create(path, &platform.topics)?;
    let heading = (arena.goal_m[1] - arena.start_m[1]).atan2(arena.goal_m[0] - arena.start_m[0]);
    // This trial's own driver: a cruising speed and a starting heading a little off the
    // nominal ones, so that clean runs of different seeds differ by more than the planner's
    // start delay (and their T_comp are not all tied).
    let variation = TrialVariation::draw(&mut rng.trial);
    let mut robot = Robot::at(arena.start_m, heading + variation.heading_offset_rad);
    robot.kinematics = platform.kinematics;
    let mut speed = config.speed_m_per_s * variation.speed_factor;
    if let Some(top) = platform.top_speed_m_per_s {
        // A driver's faster day cannot make the motors turn faster than they can.
        speed = speed.min(top);
    }
    let kinematics = platform.kinematics;
    let mut control =
        Controller { from_m: arena.start_m, goal_m: arena.goal_m, speed_m_per_s: speed, kinematics };
    let mut clearance_factor = 1.0;
    let mut jolts = Jolts::new(body.rough_jolt_m_per_s2, body.rough_vibration_m_per_s2);
    // A light robot's bouncing on the flat floor, from its own stream so that it leaves every
    // other draw as it was (and the Husky's recordings byte for byte the same).
    let floor_jolt = config.floor_jolt_m_per_s2;
    let mut floor_jolts =
        Jolts::new(floor_jolt, floor_jolt * body.rough_vibration_m_per_s2 / body.rough_jolt_m_per_s2);
    let mut goals = 0usize;
    let mut goal_sent_s = 0.0;
    let mut planned_s = 0.0;
    let mut goal_reached_s = None;
    let mut arrived_s: Option<f64> = None;
    let mut rough_since: Option<f64> = None;
    let mut detour_m: Option<[f64; 2]> = None;
    let mut episodes = Vec::new();
    let start_ns = START_TIME_S * 1_000_000_000;
    let mut last_s = 0.0;

    for step in 0u64.. {
        let t_s = step as f64 * STEP_S;
        let t_ns = start_ns + step * STEP_NS;
        if t_s > limit_s + 1e-9 || arrived_s.is_some_and(|a| t_s >= a + AFTER_ARRIVAL_S - 1e-9) {
            break;
        }
        last_s = t_s;
        let at_goal = robot.distance_to(control.goal_m) < kinematics.stop_tolerance_m;
        if step == 0 || (patrol && at_goal) {
            if step > 0 {
                control = Controller { from_m: control.goal_m, goal_m: control.from_m, ..control };
            }
            let yaw = (control.goal_m[1] - control.from_m[1]).atan2(control.goal_m[0] - control.from_m[0]);
            recorder.write(Topic::Goal, t_ns, &sensors::goal(t_ns, control.goal_m, yaw))?;
            goals += 1;
            goal_sent_s = t_s;
            planned_s = t_s + rng.planner.random_range(PLANNING_DELAY_S);
            goal_reached_s = None;
        } else if at_goal && arrived_s.is_none() {
            arrived_s = Some(t_s);
        }
        if goal_reached_s.is_none()
            && t_s >= goal_sent_s
            && robot.distance_to(control.goal_m) <= platform.goal_tolerance_m
        {
            goal_reached_s = Some(t_s);
        }

        let rough = terrain.is_rough(robot.truth.x, robot.truth.y);
        match (rough, rough_since) {
            (true, None) => rough_since = Some(t_s),
            (false, Some(since)) => {
                episodes.push(rough_episode(since, t_s));
                rough_since = None;
            }
            _ => {}
        }

        if step.is_multiple_of(IMU_EVERY) {
            let moving = robot.true_v_m_per_s.abs() > 0.05;
            let dt_imu = IMU_EVERY as f64 * STEP_S;
            let jolt = jolts.next(rough && moving, dt_imu, &mut rng.jolts)
                + floor_jolts.next(moving && floor_jolt > 0.0, dt_imu, &mut rng.floor);
            let reading = ImuReading {
                yaw_rad: robot.truth.yaw,
                omega_rad_per_s: robot.true_omega_rad_per_s,
                accel_m_per_s2: [
                    robot.true_accel_m_per_s2,
                    robot.true_v_m_per_s * robot.true_omega_rad_per_s,
                    sensors::GRAVITY_M_PER_S2 + jolt,
                ],
            };
            recorder.write(Topic::Imu, t_ns, &sensors::imu(t_ns, &reading, &mut rng.imu))?;
        }
        if step.is_multiple_of(ODOM_EVERY) {
            let raw = sensors::odometry(
                t_ns,
                &robot.raw,
                robot.wheel_v_m_per_s,
                robot.wheel_omega_rad_per_s,
                0.001,
            );
            recorder.write(Topic::RawOdometry, t_ns, &raw)?;
            let estimate = sensors::fused_estimate(&robot.truth, &mut rng.fused);
            let fused = sensors::odometry(
                t_ns,
                &estimate,
                robot.true_v_m_per_s,
                robot.true_omega_rad_per_s,
                sensors::FUSED_NOISE_M.powi(2),
            );
            recorder.write(Topic::FusedOdometry, t_ns, &fused)?;
        }
        if step.is_multiple_of(laser.scan_every_steps) {
            let scale = if scenario.has(Condition::LaserNoise) && config.noise_window.contains(t_s) {
                config.noise_scale_m
            } else {
                0.0
            };
            let noise = sensors::RangeNoise { own_m: config.range_noise_m, scale };
            let ranges = sensors::scan_ranges(&arena, &robot.truth, laser, noise, &mut rng.laser);
            let ahead = sensors::clearance_ahead_m(&ranges, laser, CLEARANCE_CONE_RAD);
            let target =
                ((ahead - planner.slow_margin_m) / planner.slow_span_m).clamp(MIN_CLEARANCE_FACTOR, 1.0);
            let period_s = laser.scan_every_steps as f64 * STEP_S;
            clearance_factor += (target - clearance_factor) * (1.0 - (-period_s / CLEARANCE_TAU_S).exp());
            let scan = sensors::laser_scan(t_ns, laser, ranges, period_s);
            recorder.write(Topic::Scan, t_ns, &scan)?;
        }

        let terrain_factor = if rough { ROUGH_SPEED_FACTOR } else { 1.0 };
        let away = scenario.has(Condition::AwayFromGoal) && config.away_window.contains(t_s);
        let command = if t_s < planned_s {
            robot::Command::default()
        } else if away {
            // A point far behind the robot as seen from the goal, fixed when the window opens.
            let here = [robot.truth.x, robot.truth.y];
            let detour = *detour_m.get_or_insert_with(|| {
                let (dx, dy) = (here[0] - control.goal_m[0], here[1] - control.goal_m[1]);
                let n = dx.hypot(dy).max(1e-9);
                [here[0] + DETOUR_M * dx / n, here[1] + DETOUR_M * dy / n]
            });
            Controller { from_m: here, goal_m: detour, ..control }
                .command(&robot.truth, clearance_factor * terrain_factor)
        } else {
            control.command(&robot.truth, clearance_factor * terrain_factor)
        };
        let effects = Effects {
            held: scenario.has(Condition::Stuck) && config.stuck_window.contains(t_s),
            slip: if scenario.has(Condition::HighFriction) && config.slip_window.contains(t_s) {
                config.slip
            } else {
                0.0
            },
        };
        robot.step(STEP_S, command, effects);
    }
    if let Some(since) = rough_since {
        episodes.push(rough_episode(since, last_s));
    }
    let (messages, last_ns) = recorder.finish()?;
    let duration_s = last_ns.saturating_sub(start_ns) as f64 * 1e-9;
    episodes.extend(window_episodes(config, duration_s));
    episodes.sort_by(|a, b| a.start_s.total_cmp(&b.start_s));
    let size_bytes =
        std::fs::metadata(path).map_err(|source| SimError::Io { path: path.to_owned(), source })?.len();
    Ok(SimReport {
        path: path.to_owned(),
        robot: config.robot,
        scenario: scenario.to_string(),
        seed: config.seed,
        duration_s,
        messages,
        size_bytes,
        goals,
        goal_reached_s,
        episodes,
    })
}

/// The ground truth of a run: the episodes' windows `[start_s, end_s]`, seconds since the
/// first message (which is the goal message, so t_s of the analysis), sorted, with those that
/// overlap or touch merged (the run was degraded throughout); empty for a nominal run.
pub fn fault_windows(report: &SimReport) -> Vec<(f64, f64)> {
    let mut windows: Vec<(f64, f64)> = report.episodes.iter().map(|e| (e.start_s, e.end_s)).collect();
    windows.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(windows.len());
    for (start, end) in windows {
        match out.last_mut() {
            Some(last) if start <= last.1 => last.1 = last.1.max(end),
            _ => out.push((start, end)),
        }
    }
    out
}

/// Writes [`fault_windows`] of `report` beside its recording ([`crate::faults::written_path`]),
/// `[]` for a nominal run, with a comment naming the run; returns the file written.
pub fn write_fault_windows(report: &SimReport) -> Result<PathBuf, SimError> {
    let name = report.path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let comment = format!(
        "{name} ({}{}, seed {}): when the run was degraded, [start_s, end_s] in seconds since the\n\
         first goal message, from the simulation's own schedule.",
        robot_prefix(report.robot),
        report.scenario,
        report.seed,
    );
    crate::faults::write_fault_windows(&report.path, &fault_windows(report), &comment).map_err(|e| match e {
        crate::faults::FaultsError::Io { path, source } => SimError::Io { path, source },
        crate::faults::FaultsError::Windows { path, reason } => {
            SimError::Io { path, source: std::io::Error::other(reason) }
        }
    })
}

fn rough_episode(start_s: f64, end_s: f64) -> Episode {
    Episode {
        start_s,
        end_s,
        condition: Condition::UnevenTerrain,
        detail: "on a rough patch: jolts, half speed".into(),
    }
}
