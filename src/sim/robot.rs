//! The robot: a unicycle with acceleration limits (the Husky's, or another robot's
//! [`Kinematics`]), a pure-pursuit controller along the straight leg from its last goal to the
//! next, and its wheel odometry.

pub use super::platform::Kinematics;
use crate::recording::Pose2;

/// The Husky's nominal speed, m/s (the husky profile's `robot.nominal_speed`).
pub const NOMINAL_SPEED_M_PER_S: f64 = 0.5;
/// The Husky's linear acceleration limit, m/s².
pub const MAX_ACCEL_M_PER_S2: f64 = 1.0;
/// The Husky's yaw rate limit, rad/s.
pub const MAX_YAW_RATE_RAD_PER_S: f64 = 1.0;
/// The Husky's yaw acceleration limit, rad/s².
pub const MAX_YAW_ACCEL_RAD_PER_S2: f64 = 2.0;
/// The Husky stops within this distance of its goal, metres (move_base's xy_goal_tolerance).
pub const STOP_TOLERANCE_M: f64 = 0.2;
/// The Husky's drive and path follower: the limits above, a 1 m lookahead and a 0.5 m/s²
/// approach.
pub const HUSKY_KINEMATICS: Kinematics = Kinematics {
    max_accel_m_per_s2: MAX_ACCEL_M_PER_S2,
    max_yaw_rate_rad_per_s: MAX_YAW_RATE_RAD_PER_S,
    max_yaw_accel_rad_per_s2: MAX_YAW_ACCEL_RAD_PER_S2,
    stop_tolerance_m: STOP_TOLERANCE_M,
    lookahead_m: 1.0,
    approach_decel_m_per_s2: 0.5,
};
/// Heading gain of the pure pursuit, (rad/s) per rad.
const HEADING_GAIN_PER_S: f64 = 1.5;
/// While turning towards a goal behind it the robot creeps forward at this fraction of its
/// nominal speed instead of spinning on the spot, as a diff-drive local planner does.
const MIN_TURN_SPEED_FRACTION: f64 = 0.2;
/// Wheel odometry scale errors (wheel radius and track): small, so the raw odometry drifts from
/// the truth by millimetres per metre when the wheels do not slip.
const WHEEL_SCALE_ERROR: f64 = 0.002;
const TRACK_SCALE_ERROR: f64 = 0.001;

fn wrap_angle(a: f64) -> f64 {
    let two_pi = 2.0 * std::f64::consts::PI;
    let a = (a + std::f64::consts::PI).rem_euclid(two_pi) - std::f64::consts::PI;
    if a.is_finite() { a } else { 0.0 }
}

/// What the world does to the robot during one step.
#[derive(Debug, Clone, Copy, Default)]
pub struct Effects {
    /// The robot is held still: the wheels cannot turn.
    pub held: bool,
    /// Fraction (0–1) of the wheels' speed lost to slip: the true motion is slower than the
    /// wheels turn.
    pub slip: f64,
}

/// The robot's state: truth, wheel odometry and the speeds the wheels turn at.
#[derive(Debug, Clone)]
pub struct Robot {
    /// Its drive's limits.
    pub kinematics: Kinematics,
    /// The true pose.
    pub truth: Pose2,
    /// The pose the raw wheel odometry integrates.
    pub raw: Pose2,
    /// Linear speed the wheels turn at, m/s.
    pub wheel_v_m_per_s: f64,
    /// Yaw rate the wheels turn at, rad/s.
    pub wheel_omega_rad_per_s: f64,
    /// True linear speed, m/s.
    pub true_v_m_per_s: f64,
    /// True yaw rate, rad/s.
    pub true_omega_rad_per_s: f64,
    /// True forward acceleration over the last step, m/s².
    pub true_accel_m_per_s2: f64,
}

impl Robot {
    /// A robot with the Husky's drive at rest at `position_m`, heading `yaw_rad`, its odometry
    /// at the truth; set [`Robot::kinematics`] for another drive.
    pub fn at(position_m: [f64; 2], yaw_rad: f64) -> Self {
        let pose = Pose2 { x: position_m[0], y: position_m[1], yaw: yaw_rad };
        Self {
            kinematics: HUSKY_KINEMATICS,
            truth: pose,
            raw: pose,
            wheel_v_m_per_s: 0.0,
            wheel_omega_rad_per_s: 0.0,
            true_v_m_per_s: 0.0,
            true_omega_rad_per_s: 0.0,
            true_accel_m_per_s2: 0.0,
        }
    }

    /// Planar distance to `point_m`, metres.
    pub fn distance_to(&self, point_m: [f64; 2]) -> f64 {
        self.truth.distance_to(point_m[0], point_m[1])
    }

    /// Advances by `dt_s` towards the commanded speeds, under `effects`.
    pub fn step(&mut self, dt_s: f64, command: Command, effects: Effects) {
        let max_dv = self.kinematics.max_accel_m_per_s2 * dt_s;
        self.wheel_v_m_per_s += (command.v_m_per_s - self.wheel_v_m_per_s).clamp(-max_dv, max_dv);
        let max_dw = self.kinematics.max_yaw_accel_rad_per_s2 * dt_s;
        self.wheel_omega_rad_per_s +=
            (command.omega_rad_per_s - self.wheel_omega_rad_per_s).clamp(-max_dw, max_dw);
        if effects.held {
            // Blocked wheels: nothing turns, so neither the truth nor the odometry moves, and
            // the robot starts again from rest when released.
            self.wheel_v_m_per_s = 0.0;
            self.wheel_omega_rad_per_s = 0.0;
        }
        let keep = 1.0 - effects.slip.clamp(0.0, 1.0);
        let (v, w) = (self.wheel_v_m_per_s * keep, self.wheel_omega_rad_per_s);
        self.true_accel_m_per_s2 = (v - self.true_v_m_per_s) / dt_s;
        self.true_v_m_per_s = v;
        self.true_omega_rad_per_s = w;
        integrate(&mut self.truth, v, w, dt_s);
        let raw_v = self.wheel_v_m_per_s * (1.0 + WHEEL_SCALE_ERROR);
        let raw_w = self.wheel_omega_rad_per_s * (1.0 + TRACK_SCALE_ERROR);
        integrate(&mut self.raw, raw_v, raw_w, dt_s);
    }
}

/// Midpoint integration of the unicycle.
fn integrate(pose: &mut Pose2, v: f64, w: f64, dt_s: f64) {
    let mid = pose.yaw + 0.5 * w * dt_s;
    pose.x += v * mid.cos() * dt_s;
    pose.y += v * mid.sin() * dt_s;
    pose.yaw = wrap_angle(pose.yaw + w * dt_s);
}

/// Commanded speeds.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Command {
    /// Linear, m/s.
    pub v_m_per_s: f64,
    /// Yaw rate, rad/s.
    pub omega_rad_per_s: f64,
}

/// Pure pursuit along the straight leg from `from_m` to `goal_m`.
#[derive(Debug, Clone, Copy)]
pub struct Controller {
    /// Where the leg starts (the previous goal, or the start), metres.
    pub from_m: [f64; 2],
    /// The goal, metres.
    pub goal_m: [f64; 2],
    /// The cruising speed on an open floor, m/s ([`NOMINAL_SPEED_M_PER_S`] for the Husky).
    pub speed_m_per_s: f64,
    /// The drive's limits and the follower's distances.
    pub kinematics: Kinematics,
}

impl Controller {
    /// The command at `pose`, its speed scaled by `speed_factor` (0–1: the terrain and the
    /// clearance the laser reports); zero once within the stop tolerance of the goal.
    pub fn command(&self, pose: &Pose2, speed_factor: f64) -> Command {
        let k = &self.kinematics;
        let to_goal = [self.goal_m[0] - pose.x, self.goal_m[1] - pose.y];
        let distance = to_goal[0].hypot(to_goal[1]);
        if distance < k.stop_tolerance_m {
            return Command::default();
        }
        let target = if distance <= k.lookahead_m {
            self.goal_m
        } else {
            let leg = [self.goal_m[0] - self.from_m[0], self.goal_m[1] - self.from_m[1]];
            let length = leg[0].hypot(leg[1]).max(1e-9);
            let dir = [leg[0] / length, leg[1] / length];
            let along =
                ((pose.x - self.from_m[0]) * dir[0] + (pose.y - self.from_m[1]) * dir[1]).clamp(0.0, length);
            let ahead = (along + k.lookahead_m).min(length);
            [self.from_m[0] + ahead * dir[0], self.from_m[1] + ahead * dir[1]]
        };
        let error = wrap_angle((target[1] - pose.y).atan2(target[0] - pose.x) - pose.yaw);
        let omega = (HEADING_GAIN_PER_S * error).clamp(-k.max_yaw_rate_rad_per_s, k.max_yaw_rate_rad_per_s);
        let approach = (2.0 * k.approach_decel_m_per_s2 * (distance - k.stop_tolerance_m)).max(0.0).sqrt();
        let turning = error.cos().max(MIN_TURN_SPEED_FRACTION);
        let v = self.speed_m_per_s * speed_factor.clamp(0.0, 1.0) * turning;
        Command { v_m_per_s: v.min(approach.max(0.05)), omega_rad_per_s: omega }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_controller_drives_a_straight_leg_to_the_goal_and_stops() {
        let (from, goal) = ([1.5, 1.25], [11.5, 1.25]);
        let control = Controller {
            from_m: from,
            goal_m: goal,
            speed_m_per_s: NOMINAL_SPEED_M_PER_S,
            kinematics: HUSKY_KINEMATICS,
        };
        let mut robot = Robot::at(from, 0.0);
        let mut t = 0.0;
        while robot.distance_to(goal) >= STOP_TOLERANCE_M && t < 60.0 {
            robot.step(0.01, control.command(&robot.truth, 1.0), Effects::default());
            t += 0.01;
        }
        // 10 m at 0.5 m/s after a half-second ramp.
        assert!((20.0..21.5).contains(&t), "{t}");
        assert!((robot.truth.y - 1.25).abs() < 1e-6);
        // Wheel odometry drifts by its scale error only.
        assert!((robot.raw.x - robot.truth.x).abs() < 0.03);
    }

    #[test]
    fn slip_leaves_the_raw_odometry_ahead_of_the_truth() {
        let mut robot = Robot::at([0.0, 0.0], 0.0);
        let command = Command { v_m_per_s: 0.5, omega_rad_per_s: 0.0 };
        for _ in 0..1000 {
            robot.step(0.01, command, Effects { held: false, slip: 0.5 });
        }
        assert!((robot.raw.x - 2.0 * robot.truth.x).abs() < 0.05, "{:?} {:?}", robot.raw, robot.truth);
    }
}
