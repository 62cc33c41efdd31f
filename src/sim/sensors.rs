//! The simulated sensors and the ROS messages they publish: the laser (the Husky's SICK
//! LMS-111, or another robot's [`Laser`]), the IMU, the two odometries and the goal.

use rand::Rng as _;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

pub use super::platform::Laser;
use super::world::Arena;
use crate::recording::Pose2;
use crate::recording::messages::{
    Covariance6, Header2, Imu, LaserScan, Odometry, Pose, PoseStamped, PoseWithCovariance, Quaternion, Time2,
    Twist, TwistWithCovariance, Vector3,
};

/// Beams per scan: the LMS-111's 270° at 0.5°.
pub const BEAMS: usize = 541;
/// Angle of the first beam, radians (−135°, to the robot's right).
pub const ANGLE_MIN_RAD: f64 = -0.75 * std::f64::consts::PI;
/// Angle between beams, radians (0.5°).
pub const ANGLE_INCREMENT_RAD: f64 = 1.5 * std::f64::consts::PI / (BEAMS - 1) as f64;
/// Shortest range reported, metres.
pub const RANGE_MIN_M: f64 = 0.05;
/// Longest range reported, metres; nothing within it is `inf` (REP 117).
pub const RANGE_MAX_M: f64 = 20.0;
/// The laser's own range noise (1σ), metres: a few millimetres, as an LMS-111 indoors.
pub const RANGE_NOISE_M: f64 = 0.004;
/// The Husky's SICK LMS-111: the constants above, 10 Hz, a whole turn of 720 half-degree steps.
pub const LMS_111: Laser = Laser {
    beams: BEAMS,
    angle_min_rad: ANGLE_MIN_RAD,
    angle_increment_rad: ANGLE_INCREMENT_RAD,
    range_min_m: RANGE_MIN_M,
    range_max_m: RANGE_MAX_M,
    scan_every_steps: 10,
    beams_per_turn: 720.0,
    own_noise_m: RANGE_NOISE_M,
    frame_id: "front_laser",
};
/// Standard gravity, m/s²: what the IMU's z axis reads at rest.
pub const GRAVITY_M_PER_S2: f64 = 9.81;
/// The IMU's accelerometer noise (1σ), m/s².
pub const ACCEL_NOISE_M_PER_S2: f64 = 0.02;
/// The fused odometry's position noise (1σ per axis), metres: an EKF that tracks the true pose
/// closely and without drift (the raw odometry is what drifts).
pub const FUSED_NOISE_M: f64 = 0.001;

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    rng.sample::<f64, _>(StandardNormal)
}

/// The noise on a laser's ranges: its own, constant σ, and an added σ proportional to the range
/// (σ = `scale`·r, as the paper's Gazebo noise plugin draws it), the two independent.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RangeNoise {
    /// The laser's own σ, metres, whatever the range.
    pub own_m: f64,
    /// The added σ per metre of range (σ = `scale`·r; 0: none).
    pub scale: f64,
}

impl RangeNoise {
    /// σ of a return at range `r_m`, metres.
    pub fn sigma_m(&self, r_m: f64) -> f64 {
        self.own_m.hypot(self.scale * r_m)
    }
}

/// One scan of `laser` from `pose`: ray-cast ranges with Gaussian noise of σ
/// `noise.sigma_m(r)` at true range r, in whole millimetres, clipped to the sensor's range
/// [`Laser::range_min_m`, `Laser::range_max_m`] (a beam that hits something reports a range,
/// however noisy); beams with no return within the range are `inf`.
pub fn scan_ranges(
    arena: &Arena,
    pose: &Pose2,
    laser: &Laser,
    noise: RangeNoise,
    rng: &mut ChaCha8Rng,
) -> Vec<f32> {
    (0..laser.beams)
        .map(|i| {
            let angle = pose.yaw + laser.angle_min_rad + i as f64 * laser.angle_increment_rad;
            match arena.cast([pose.x, pose.y], angle, laser.range_max_m) {
                Some(r) => {
                    let noisy =
                        (r + noise.sigma_m(r) * normal(rng)).clamp(laser.range_min_m, laser.range_max_m);
                    // Whole millimetres, as the LMS-111 and the LDS-01 report them (which also
                    // lets zstd compress the scans by a third).
                    ((noisy * 1000.0).round() / 1000.0) as f32
                }
                None => f32::INFINITY,
            }
        })
        .collect()
}

/// The shortest valid range of a scan of `laser` within ±`half_cone_rad` of straight ahead,
/// metres: what the local planner slows down for.
pub fn clearance_ahead_m(ranges: &[f32], laser: &Laser, half_cone_rad: f64) -> f64 {
    let pi = std::f64::consts::PI;
    ranges
        .iter()
        .enumerate()
        .filter(|(i, _)| {
            let angle = laser.angle_min_rad + *i as f64 * laser.angle_increment_rad;
            // A laser that scans the whole turn from straight ahead (the LDS-01) numbers the
            // beams on its right from 180° to 360°: those are −180° to 0°.
            let angle = if angle > pi { angle - 2.0 * pi } else { angle };
            angle.abs() <= half_cone_rad
        })
        .map(|(_, r)| *r as f64)
        .filter(|r| r.is_finite())
        .fold(f64::INFINITY, f64::min)
}

/// A header stamped `time_ns` (nanoseconds since the epoch) in `frame_id`.
pub fn header(time_ns: u64, frame_id: &str) -> Header2 {
    Header2 {
        stamp: Time2 { sec: (time_ns / 1_000_000_000) as i32, nanosec: (time_ns % 1_000_000_000) as u32 },
        frame_id: frame_id.to_owned(),
    }
}

fn diagonal6(values: [f64; 6]) -> Covariance6 {
    let mut c = [[0.0; 6]; 6];
    for (i, v) in values.into_iter().enumerate() {
        c[i][i] = v;
    }
    c
}

fn pose3(p: &Pose2) -> Pose {
    Pose { position: Vector3 { x: p.x, y: p.y, z: 0.0 }, orientation: Quaternion::from_yaw(p.yaw) }
}

/// An odometry message: `pose` in `odom`, body twist (`v_m_per_s`, `omega_rad_per_s`), and
/// a planar covariance of `position_var_m2` (z, roll and pitch are not estimated: 1e6).
pub fn odometry(
    time_ns: u64,
    pose: &Pose2,
    v_m_per_s: f64,
    omega_rad_per_s: f64,
    position_var_m2: f64,
) -> Odometry<Header2> {
    let unknown = 1e6;
    Odometry {
        header: header(time_ns, "odom"),
        child_frame_id: "base_link".into(),
        pose: PoseWithCovariance {
            pose: pose3(pose),
            covariance: diagonal6([position_var_m2, position_var_m2, unknown, unknown, unknown, 0.003]),
        },
        twist: TwistWithCovariance {
            twist: Twist {
                linear: Vector3 { x: v_m_per_s, y: 0.0, z: 0.0 },
                angular: Vector3 { x: 0.0, y: 0.0, z: omega_rad_per_s },
            },
            covariance: diagonal6([0.001, 0.001, unknown, unknown, unknown, 0.003]),
        },
    }
}

/// What the IMU measures at one instant.
#[derive(Debug, Clone, Copy)]
pub struct ImuReading {
    /// Heading, radians.
    pub yaw_rad: f64,
    /// Yaw rate, rad/s.
    pub omega_rad_per_s: f64,
    /// Body-frame linear acceleration (x forward, y left, z up, gravity included), m/s².
    pub accel_m_per_s2: [f64; 3],
}

/// An IMU message from a reading, with the accelerometer's noise added.
pub fn imu(time_ns: u64, reading: &ImuReading, rng: &mut ChaCha8Rng) -> Imu<Header2> {
    let [ax, ay, az] = reading.accel_m_per_s2;
    let noise = ACCEL_NOISE_M_PER_S2;
    let diag3 = |v: f64| [v, 0.0, 0.0, 0.0, v, 0.0, 0.0, 0.0, v];
    Imu {
        header: header(time_ns, "imu_link"),
        orientation: Quaternion::from_yaw(reading.yaw_rad),
        orientation_covariance: diag3(0.0025),
        angular_velocity: Vector3 { x: 0.0, y: 0.0, z: reading.omega_rad_per_s + 0.002 * normal(rng) },
        angular_velocity_covariance: diag3(0.0004),
        linear_acceleration: Vector3 {
            x: ax + noise * normal(rng),
            y: ay + noise * normal(rng),
            z: az + noise * normal(rng),
        },
        linear_acceleration_covariance: diag3(noise * noise),
    }
}

/// A laser scan message of `laser` with `ranges` (no intensities: the vitals do not read them,
/// and they would double the file).
pub fn laser_scan(time_ns: u64, laser: &Laser, ranges: Vec<f32>, scan_period_s: f64) -> LaserScan<Header2> {
    LaserScan {
        header: header(time_ns, laser.frame_id),
        angle_min: laser.angle_min_rad as f32,
        angle_max: (laser.angle_min_rad + (laser.beams - 1) as f64 * laser.angle_increment_rad) as f32,
        angle_increment: laser.angle_increment_rad as f32,
        // The head turns once per period; the LMS-111 measures 270° of it.
        time_increment: (scan_period_s / laser.beams_per_turn) as f32,
        scan_time: scan_period_s as f32,
        range_min: laser.range_min_m as f32,
        range_max: laser.range_max_m as f32,
        ranges,
        intensities: Vec::new(),
    }
}

/// A goal message, as RViz's "2D Goal Pose" publishes it.
pub fn goal(time_ns: u64, position_m: [f64; 2], yaw_rad: f64) -> PoseStamped<Header2> {
    PoseStamped {
        header: header(time_ns, "odom"),
        pose: pose3(&Pose2 { x: position_m[0], y: position_m[1], yaw: yaw_rad }),
    }
}

/// The fused (EKF) estimate: the true pose with small white noise.
pub fn fused_estimate(truth: &Pose2, rng: &mut ChaCha8Rng) -> Pose2 {
    Pose2 {
        x: truth.x + FUSED_NOISE_M * normal(rng),
        y: truth.y + FUSED_NOISE_M * normal(rng),
        yaw: truth.yaw + 0.002 * normal(rng),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng as _;

    #[test]
    fn a_scan_has_541_beams_over_270_degrees_and_sees_the_south_wall() {
        let arena = Arena::hall();
        let pose = Pose2 { x: arena.start_m[0], y: arena.start_m[1], yaw: 0.0 };
        let ranges =
            scan_ranges(&arena, &pose, &LMS_111, RangeNoise::default(), &mut ChaCha8Rng::seed_from_u64(1));
        assert_eq!(ranges.len(), BEAMS);
        let msg = laser_scan(0, &LMS_111, ranges.clone(), 0.1);
        assert!((msg.angle_max - 2.356_194).abs() < 1e-5 && (msg.angle_min + 2.356_194).abs() < 1e-5);
        // Beam 90 points at −90°: straight at the south wall, 1.25 m away.
        assert!((ranges[90] - 1.25).abs() < 1e-5, "{}", ranges[90]);
        // Straight ahead the east wall is 22.5 m away: no return.
        assert!(ranges[270].is_infinite());
        assert!((clearance_ahead_m(&ranges, &LMS_111, 1.0) - 1.25 / 1.0f64.sin()).abs() < 0.02);
    }

    #[test]
    fn added_noise_grows_with_the_range_and_stays_within_the_sensor() {
        // From the start the south wall is 1.25 m away (beam 90); compare the spread of that beam
        // and of the farthest return within 8 m (far from the clip at 20 m) over many scans
        // with σ = hypot(own, scale·r), and a large scale with the sensor's ends.
        let arena = Arena::hall();
        let pose = Pose2 { x: arena.start_m[0], y: arena.start_m[1], yaw: 0.0 };
        let clean =
            scan_ranges(&arena, &pose, &LMS_111, RangeNoise::default(), &mut ChaCha8Rng::seed_from_u64(1));
        let noise = RangeNoise { own_m: 0.004, scale: 0.1 };
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let scans: Vec<Vec<f32>> =
            (0..400).map(|_| scan_ranges(&arena, &pose, &LMS_111, noise, &mut rng)).collect();
        let far = (0..BEAMS).filter(|i| clean[*i] < 8.0).max_by(|a, b| clean[*a].total_cmp(&clean[*b]));
        let far = far.expect("a finite beam");
        for beam in [90, far] {
            let r = clean[beam] as f64;
            let v: Vec<f64> = scans.iter().map(|s| s[beam] as f64).collect();
            assert!(v.iter().all(|x| (RANGE_MIN_M..=RANGE_MAX_M).contains(x)), "beam {beam}");
            let mean = v.iter().sum::<f64>() / v.len() as f64;
            let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt();
            let expected = noise.sigma_m(r);
            assert!(
                r > 1.0 && (sd - expected).abs() < 0.12 * expected,
                "beam {beam} at {r} m: sd {sd}, σ {expected}"
            );
        }
        assert!((noise.sigma_m(10.0) - 0.004f64.hypot(1.0)).abs() < 1e-12);
        let wild = scan_ranges(&arena, &pose, &LMS_111, RangeNoise { own_m: 0.0, scale: 2.0 }, &mut rng);
        assert!(wild.iter().filter(|r| r.is_finite()).all(|r| (0.05..=20.0).contains(r)));
        assert_eq!(
            wild.iter().filter(|r| r.is_finite()).count(),
            clean.iter().filter(|r| r.is_finite()).count()
        );
    }
}
