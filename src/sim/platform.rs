//! The robots the simulator drives: the paper's Clearpath Husky and a ROBOTIS TurtleBot3
//! Burger, each as the constants its kinematics, laser, IMU, planner and world take, so that
//! the rest of the simulator is one code path for both.
//!
//! The TurtleBot's world is the Husky's hall scaled by [`TURTLEBOT_SCALE`] (0.4), and it
//! cruises at 0.4 × the Husky's speed: every time of a run (T_comp ≈ 40 s, the fault windows,
//! the time to cross a rough cell) is then the Husky's, so the scenarios and their levels carry
//! over unchanged, while every distance, and so what the laser sees, is at the TurtleBot's
//! scale. Its own sensors and limits come from the ROBOTIS e-Manual and nav2's
//! `turtlebot3_navigation2` parameters; what is chosen rather than read off a sheet says so.

use std::f64::consts::PI;

use super::robot;
use super::sensors;
use super::world::Arena;

pub use super::world::TURTLEBOT_SCALE;

/// Which robot a simulation drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash, clap::ValueEnum)]
pub enum RobotModel {
    /// Clearpath Husky A200 with a SICK LMS-111, as in the paper's Exp I (profile `husky`).
    #[default]
    Husky,
    /// ROBOTIS TurtleBot3 Burger with its LDS-01, on nav2 (profile `turtlebot`).
    #[value(name = "turtlebot")]
    TurtleBot,
}

impl RobotModel {
    /// The name on the command line and of its built-in profile.
    pub fn name(self) -> &'static str {
        match self {
            Self::Husky => "husky",
            Self::TurtleBot => "turtlebot",
        }
    }

    /// Its constants.
    pub fn platform(self) -> &'static Platform {
        match self {
            Self::Husky => &HUSKY,
            Self::TurtleBot => &TURTLEBOT,
        }
    }
}

/// Limits and gains of the drive and its path follower.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kinematics {
    /// Linear acceleration limit, m/s².
    pub max_accel_m_per_s2: f64,
    /// Yaw rate limit, rad/s.
    pub max_yaw_rate_rad_per_s: f64,
    /// Yaw acceleration limit, rad/s².
    pub max_yaw_accel_rad_per_s2: f64,
    /// The robot stops within this distance of its goal, metres.
    pub stop_tolerance_m: f64,
    /// Pure-pursuit lookahead along the leg, metres.
    pub lookahead_m: f64,
    /// Deceleration assumed when approaching the goal, m/s².
    pub approach_decel_m_per_s2: f64,
}

/// The laser scanner: its geometry, range, rate and own noise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Laser {
    /// Beams per scan.
    pub beams: usize,
    /// Angle of the first beam from straight ahead, radians.
    pub angle_min_rad: f64,
    /// Angle between beams, radians.
    pub angle_increment_rad: f64,
    /// Shortest range reported, metres.
    pub range_min_m: f64,
    /// Longest range reported, metres; nothing within it is `inf` (REP 117).
    pub range_max_m: f64,
    /// Simulation steps (10 ms) between scans: 10 is 10 Hz.
    pub scan_every_steps: u64,
    /// Beams the head would measure over a whole turn at its increment (the message's
    /// `time_increment` is the scan period over this).
    pub beams_per_turn: f64,
    /// Its own range noise at all times (1σ), metres: [`super::SimConfig::range_noise_m`]'s
    /// default.
    pub own_noise_m: f64,
    /// The scan's `header.frame_id`.
    pub frame_id: &'static str,
}

/// How the body takes the floor, as the IMU's z acceleration shows it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Body {
    /// σ of the jolts on a rough patch, m/s², each held for a random 0.3–1.0 s.
    pub rough_jolt_m_per_s2: f64,
    /// Vibration on a rough patch (1σ), m/s².
    pub rough_vibration_m_per_s2: f64,
    /// σ of the jolts on the flat floor while it moves, m/s²: [`super::SimConfig::floor_jolt_m_per_s2`]'s
    /// default.
    pub floor_jolt_m_per_s2: f64,
}

/// The local planner's reaction to the laser: the shortest range within ±90° of ahead slows it
/// linearly from full speed at `slow_margin_m + slow_span_m` to the floor factor at
/// `slow_margin_m`, so that the phantom close returns of a noisy laser slow the robot as they
/// would through a costmap.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Planner {
    /// Range at and below which the planner crawls at its floor speed, metres.
    pub slow_margin_m: f64,
    /// Ranges this far above the margin slow it linearly, metres.
    pub slow_span_m: f64,
}

/// The ROS topic names a robot publishes, in [`super::writer::Topic::ALL`] order: goal, raw
/// odometry, fused odometry, IMU, scan (its built-in profile's).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Topics {
    /// The goal, `geometry_msgs/msg/PoseStamped`.
    pub goal: &'static str,
    /// Raw wheel odometry.
    pub raw_odometry: &'static str,
    /// The fused (EKF) odometry.
    pub fused_odometry: &'static str,
    /// `sensor_msgs/msg/Imu`.
    pub imu: &'static str,
    /// `sensor_msgs/msg/LaserScan`.
    pub scan: &'static str,
}

/// Everything that makes one simulated robot differ from another.
#[derive(Debug, Clone, Copy)]
pub struct Platform {
    /// Which robot.
    pub model: RobotModel,
    /// Its cruising speed on an open floor, m/s: [`super::SimConfig::speed_m_per_s`]'s default.
    pub cruise_speed_m_per_s: f64,
    /// The most its motors give, m/s, where the simulation holds it to that: no run drives
    /// faster, and a configured speed above it is refused. `None`: only the simulator's own
    /// limit of 2 m/s (the Husky, which `fit`'s examples drive as a faster robot).
    pub top_speed_m_per_s: Option<f64>,
    /// Its built-in profile's `task.goal_tolerance`, metres: [`super::SimReport::goal_reached_s`]
    /// uses it so that it matches the T_comp the analysis finds (to within a tick).
    pub goal_tolerance_m: f64,
    /// The drive.
    pub kinematics: Kinematics,
    /// The laser.
    pub laser: Laser,
    /// The body on the floor.
    pub body: Body,
    /// The local planner's slow-down for close returns.
    pub planner: Planner,
    /// The topics.
    pub topics: Topics,
    /// The world it drives in.
    pub arena: fn() -> Arena,
}

/// The Husky: the simulator's constants as they have always been.
pub static HUSKY: Platform = Platform {
    model: RobotModel::Husky,
    cruise_speed_m_per_s: robot::NOMINAL_SPEED_M_PER_S,
    top_speed_m_per_s: None,
    goal_tolerance_m: super::GOAL_TOLERANCE_M,
    kinematics: robot::HUSKY_KINEMATICS,
    laser: sensors::LMS_111,
    body: Body {
        rough_jolt_m_per_s2: super::ROUGH_JOLT_M_PER_S2,
        rough_vibration_m_per_s2: super::ROUGH_VIBRATION_M_PER_S2,
        floor_jolt_m_per_s2: 0.0,
    },
    planner: Planner { slow_margin_m: 0.5, slow_span_m: 0.6 },
    topics: Topics {
        goal: "/move_base_simple/goal",
        raw_odometry: "/husky_velocity_controller/odom",
        fused_odometry: "/odometry/filtered",
        imu: "/imu/data",
        scan: "/front/scan",
    },
    arena: Arena::hall,
};

/// The TurtleBot3 Burger.
///
/// - Speed: it cruises at 0.2 m/s (0.4 × the Husky's 0.5, so that the runs keep the Husky's
///   times): 0.22 m/s is the Burger's top speed (e-Manual) and nav2's `max_vel_x` for it, and
///   each run's ±[`super::SPEED_VARIATION`] then stays below it (at most 0.208 m/s).
/// - Drive limits are nav2's for the Burger (`acc_lim_x` 2.5 m/s², `max_vel_theta` 1.0 rad/s,
///   `acc_lim_theta` 3.2 rad/s²); the path follower's distances (stop, lookahead, approach) are
///   the Husky's × [`TURTLEBOT_SCALE`].
/// - Laser: the LDS-01, 360 beams at 1° over the whole turn from straight ahead, 0.12–3.5 m,
///   5 Hz (e-Manual). Its own noise is chosen as 1 cm (1σ): the sheet gives ±10 mm precision
///   up to 0.5 m and ±3.5 % beyond, and a 1 cm σ is what it shows at the lane's half-metre
///   clearances.
/// - Body: 1 kg on 66 mm wheels (the Husky: 50 kg on 330 mm). Chosen: twice the Husky's jolts
///   on a rough patch (σ 5 m/s², vibration 0.6 m/s²), since a bump of the same height tips a
///   wheel five times smaller further and nothing heavy damps it, and σ 0.3 m/s² on the flat
///   floor while it moves (tile joints and grit, which the Husky rides out).
/// - Planner: the Husky's slow-down distances × [`TURTLEBOT_SCALE`] (full speed beyond 0.44 m,
///   the floor speed at 0.2 m), so that noise of one σ per metre does to the TurtleBot in its
///   hall what it does to the Husky in its own.
/// - Topics are the turtlebot profile's (`/goal_pose`, `/odom`, `/odometry/filtered`, `/imu`,
///   `/scan`); odometry and IMU keep the Husky's 20 Hz and 50 Hz.
pub static TURTLEBOT: Platform = Platform {
    model: RobotModel::TurtleBot,
    cruise_speed_m_per_s: 0.2,
    top_speed_m_per_s: Some(0.22),
    goal_tolerance_m: 0.25,
    kinematics: Kinematics {
        max_accel_m_per_s2: 2.5,
        max_yaw_rate_rad_per_s: 1.0,
        max_yaw_accel_rad_per_s2: 3.2,
        stop_tolerance_m: robot::HUSKY_KINEMATICS.stop_tolerance_m * TURTLEBOT_SCALE,
        lookahead_m: robot::HUSKY_KINEMATICS.lookahead_m * TURTLEBOT_SCALE,
        approach_decel_m_per_s2: robot::HUSKY_KINEMATICS.approach_decel_m_per_s2 * TURTLEBOT_SCALE,
    },
    laser: Laser {
        beams: 360,
        angle_min_rad: 0.0,
        angle_increment_rad: 2.0 * PI / 360.0,
        range_min_m: 0.12,
        range_max_m: 3.5,
        scan_every_steps: 20,
        beams_per_turn: 360.0,
        own_noise_m: 0.01,
        frame_id: "base_scan",
    },
    body: Body { rough_jolt_m_per_s2: 5.0, rough_vibration_m_per_s2: 0.6, floor_jolt_m_per_s2: 0.3 },
    planner: Planner { slow_margin_m: 0.5 * TURTLEBOT_SCALE, slow_span_m: 0.6 * TURTLEBOT_SCALE },
    topics: Topics {
        goal: "/goal_pose",
        raw_odometry: "/odom",
        fused_odometry: "/odometry/filtered",
        imu: "/imu",
        scan: "/scan",
    },
    arena: Arena::small_hall,
};
