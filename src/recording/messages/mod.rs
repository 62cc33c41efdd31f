//! The ROS message types the vitals read, and their decoding from CDR (ROS 2) and ROS 1 payloads.
//!
//! This module holds what both encodings share: the decoded types ([`Decoded`], [`Pose2`],
//! [`Scan`]), the wire structs (one set for both encodings; only the header differs), the
//! `Wire` trait that each encoding implements, and [`decode`], which picks the encoding.
//! `cdr` (OMG CDR, aligned, either byte order) and `ros1` (little endian, unaligned) each
//! implement `Wire` and import only from here, never from each other.
//!
//! Each type is reduced as it is decoded to what the engine keeps: a planar pose, the IMU's
//! z acceleration, a scan's geometry and ranges. Decoding is bounds-checked (every length is
//! checked against the bytes that remain before anything is allocated), so a corrupt length can
//! fail a message but never size an allocation. A scan's ranges, the one large field, are not
//! read through serde one `f32` at a time: their `float32[]` is located in the payload and copied
//! in one go ([`byteorder::ByteOrder::read_f32_into`]), and [`locate_scan`] checks a scan without
//! copying them at all. The other types are a header and then fixed blocks of `float64`: the
//! header is read through serde, the block is checked whole and only the values kept are read.
//!
//! Over 600 lines: the message types and the one decoder that reads each field of them, with
//! every length checked, for both wire formats.

mod cdr;
mod ros1;
#[cfg(any(test, feature = "testkit"))]
mod ros1_encode;

use byteorder::ByteOrder as _;
use serde::{Deserialize, Serialize};

/// The message types a profile role can be filled with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RosType {
    /// `nav_msgs/Odometry`: the fused (EKF) or the raw wheel odometry.
    Odometry,
    /// `sensor_msgs/Imu`: the jerk vital reads `linear_acceleration.z`.
    Imu,
    /// `sensor_msgs/LaserScan`: the laser noise vital.
    LaserScan,
    /// `geometry_msgs/PoseStamped`: the goal (as nav2 and move_base publish it).
    PoseStamped,
    /// `geometry_msgs/PoseWithCovarianceStamped`: a pose from AMCL or robot_localization.
    PoseWithCovarianceStamped,
}

impl RosType {
    /// Recognises a type name in either spelling (`nav_msgs/Odometry`, `nav_msgs/msg/Odometry`).
    pub fn from_name(name: &str) -> Option<Self> {
        let normalised = name.trim().replace("/msg/", "/");
        Some(match normalised.as_str() {
            "nav_msgs/Odometry" => Self::Odometry,
            "sensor_msgs/Imu" => Self::Imu,
            "sensor_msgs/LaserScan" => Self::LaserScan,
            "geometry_msgs/PoseStamped" => Self::PoseStamped,
            "geometry_msgs/PoseWithCovarianceStamped" => Self::PoseWithCovarianceStamped,
            _ => return None,
        })
    }

    /// The ROS 2 spelling of the type name.
    pub fn ros2_name(self) -> &'static str {
        match self {
            Self::Odometry => "nav_msgs/msg/Odometry",
            Self::Imu => "sensor_msgs/msg/Imu",
            Self::LaserScan => "sensor_msgs/msg/LaserScan",
            Self::PoseStamped => "geometry_msgs/msg/PoseStamped",
            Self::PoseWithCovarianceStamped => "geometry_msgs/msg/PoseWithCovarianceStamped",
        }
    }
}

/// How a channel's payloads are serialised.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Encoding {
    /// OMG CDR with its 4-byte encapsulation header, as ROS 2 writes it.
    Cdr,
    /// The ROS 1 wire format (little endian, unaligned), as in `.bag` files and converted MCAP.
    Ros1,
}

impl Encoding {
    /// Recognises an MCAP `message_encoding` string.
    pub fn from_mcap(name: &str) -> Option<Self> {
        match name {
            "cdr" => Some(Self::Cdr),
            "ros1" => Some(Self::Ros1),
            _ => None,
        }
    }
}

/// A pose in the plane: position in metres, heading (yaw about z) in radians.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose2 {
    /// x in the odometry frame, metres.
    pub x: f64,
    /// y in the odometry frame, metres.
    pub y: f64,
    /// Heading about z, radians.
    pub yaw: f64,
}

impl Pose2 {
    /// Planar distance to another position, metres.
    pub fn distance_to(&self, x: f64, y: f64) -> f64 {
        (self.x - x).hypot(self.y - y)
    }
}

/// A laser scan reduced to what the laser noise vital draws: its angles, valid range and ranges.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Scan {
    /// Angle of the first beam, radians.
    pub angle_min: f32,
    /// Angle between beams, radians.
    pub angle_increment: f32,
    /// Shortest valid range, metres.
    pub range_min: f32,
    /// Longest valid range, metres.
    pub range_max: f32,
    /// One range per beam, metres; inf and NaN mark no return.
    pub ranges: Vec<f32>,
}

/// A decoded message, reduced to what the engine keeps.
#[derive(Debug, Clone, PartialEq)]
pub enum Decoded {
    /// An odometry pose.
    Odometry(Pose2),
    /// The IMU's `linear_acceleration.z`, m/s².
    Imu {
        /// `linear_acceleration.z`, m/s².
        accel_z_m_per_s2: f64,
    },
    /// A laser scan.
    Scan(Scan),
    /// A pose (a goal, or a pose estimate).
    Pose(Pose2),
}

/// Why a payload could not be decoded.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum DecodeError {
    /// The payload ended before the type did, or a length in it points past its end.
    #[error("message is shorter than its type ({0})")]
    Truncated(String),
    /// The CDR encapsulation header names a representation other than plain CDR.
    #[error("unsupported CDR representation {0:#06x}")]
    Representation(u16),
    /// A field that must be finite is NaN or infinite.
    #[error("non-finite value in {0}")]
    NonFinite(&'static str),
}

// ---- wire types, shared by both encodings (only the header differs) ----

/// `builtin_interfaces/Time` (ROS 2).
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
pub struct Time2 {
    /// Seconds.
    pub sec: i32,
    /// Nanoseconds.
    pub nanosec: u32,
}

/// `std_msgs/Header` as ROS 2 serialises it.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Header2 {
    /// Stamp.
    pub stamp: Time2,
    /// Frame id.
    pub frame_id: String,
}

/// `std_msgs/Header` as ROS 1 serialises it (with `seq`).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Header1 {
    /// Sequence number.
    pub seq: u32,
    /// Seconds.
    pub secs: u32,
    /// Nanoseconds.
    pub nsecs: u32,
    /// Frame id.
    pub frame_id: String,
}

/// `geometry_msgs/Vector3` and `Point` (same layout).
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

/// `geometry_msgs/Quaternion`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

impl Default for Quaternion {
    fn default() -> Self {
        Self::from_yaw(0.0)
    }
}

impl Quaternion {
    /// The rotation about z by `yaw` radians.
    pub fn from_yaw(yaw: f64) -> Self {
        let half = 0.5 * yaw;
        Self { x: 0.0, y: 0.0, z: half.sin(), w: half.cos() }
    }

    /// Yaw (rotation about z) of this orientation, radians.
    pub fn yaw(&self) -> f64 {
        let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            self.w, self.x, self.y, self.z,
        ));
        q.euler_angles().2
    }
}

/// `geometry_msgs/Pose`.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
pub struct Pose {
    /// Position, metres.
    pub position: Vector3,
    /// Orientation.
    pub orientation: Quaternion,
}

/// A 6×6 covariance as ROS lays it out (36 doubles, no length prefix).
pub type Covariance6 = [[f64; 6]; 6];

/// `geometry_msgs/PoseWithCovariance`.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
pub struct PoseWithCovariance {
    /// Pose.
    pub pose: Pose,
    /// Row-major 6×6 covariance.
    pub covariance: Covariance6,
}

/// `geometry_msgs/Twist`.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
pub struct Twist {
    /// Linear velocity, m/s.
    pub linear: Vector3,
    /// Angular velocity, rad/s.
    pub angular: Vector3,
}

/// `geometry_msgs/TwistWithCovariance`.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
pub struct TwistWithCovariance {
    /// Twist.
    pub twist: Twist,
    /// Row-major 6×6 covariance.
    pub covariance: Covariance6,
}

/// `nav_msgs/Odometry`, generic over the header of the encoding.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Odometry<H> {
    /// Header.
    pub header: H,
    /// Child frame id.
    pub child_frame_id: String,
    /// Pose.
    pub pose: PoseWithCovariance,
    /// Twist.
    pub twist: TwistWithCovariance,
}

/// `sensor_msgs/Imu`.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Imu<H> {
    /// Header.
    pub header: H,
    /// Orientation.
    pub orientation: Quaternion,
    /// Orientation covariance (row-major 3×3).
    pub orientation_covariance: [f64; 9],
    /// Angular velocity, rad/s.
    pub angular_velocity: Vector3,
    /// Angular velocity covariance.
    pub angular_velocity_covariance: [f64; 9],
    /// Linear acceleration, m/s².
    pub linear_acceleration: Vector3,
    /// Linear acceleration covariance.
    pub linear_acceleration_covariance: [f64; 9],
}

/// `sensor_msgs/LaserScan`.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct LaserScan<H> {
    /// Header.
    pub header: H,
    /// Angle of the first beam, radians.
    pub angle_min: f32,
    /// Angle of the last beam, radians.
    pub angle_max: f32,
    /// Angle between beams, radians.
    pub angle_increment: f32,
    /// Time between beams, seconds.
    pub time_increment: f32,
    /// Time between scans, seconds.
    pub scan_time: f32,
    /// Shortest valid range, metres.
    pub range_min: f32,
    /// Longest valid range, metres.
    pub range_max: f32,
    /// Ranges, metres.
    pub ranges: Vec<f32>,
    /// Intensities (device-specific units).
    pub intensities: Vec<f32>,
}

/// `geometry_msgs/PoseStamped`.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct PoseStamped<H> {
    /// Header.
    pub header: H,
    /// Pose.
    pub pose: Pose,
}

/// `geometry_msgs/PoseWithCovarianceStamped`.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct PoseWithCovarianceStamped<H> {
    /// Header.
    pub header: H,
    /// Pose with covariance.
    pub pose: PoseWithCovariance,
}

/// A planar pose whose heading is not yet taken from its orientation: what the sampler holds of
/// each odometry message until a tick takes it (at the paper's 1 Hz with odometry at 20 Hz,
/// nineteen in twenty are replaced first, and the heading is the costly part of a pose).
#[derive(Debug, Clone, Copy)]
pub struct PlanarPose {
    /// x, metres.
    pub x: f64,
    /// y, metres.
    pub y: f64,
    /// The orientation, every component finite.
    pub orientation: Quaternion,
}

impl PlanarPose {
    /// The pose in the plane: the heading is [`Quaternion::yaw`], finite for every finite
    /// orientation (the zero quaternion, which a ROS 1 message that never set its orientation
    /// holds, reads as heading 0, as nalgebra normalises it).
    pub fn pose2(&self) -> Pose2 {
        Pose2 { x: self.x, y: self.y, yaw: self.orientation.yaw() }
    }
}

/// The planar part of a pose, checked: its x and y and every component of its orientation
/// finite. (An orientation with a NaN in it was once read as heading 0, which nalgebra's Euler
/// angles give it; a heading made up is not one the message holds.)
fn planar_pose(pose: &Pose, what: &'static str) -> Result<PlanarPose, DecodeError> {
    let o = pose.orientation;
    if [pose.position.x, pose.position.y, o.x, o.y, o.z, o.w].iter().all(|v| v.is_finite()) {
        Ok(PlanarPose { x: pose.position.x, y: pose.position.y, orientation: o })
    } else {
        Err(DecodeError::NonFinite(what))
    }
}

/// The `float64`s of a `geometry_msgs/Pose` (position 3, orientation 4), and of a 6×6
/// covariance: the fixed blocks the decoders check whole.
const POSE: usize = 7;
const COV: usize = 36;

/// Decodes one payload of type `ty` in `encoding`, reduced to what the engine keeps.
pub fn decode(ty: RosType, encoding: Encoding, data: &[u8]) -> Result<Decoded, DecodeError> {
    dispatch!(encoding, data, |W| reduce::<W>(ty, data))
}

/// A `nav_msgs/Odometry` payload's planar pose, checked as [`decode`] checks it but with its
/// heading not yet computed: [`decode`] of the payload fails exactly where this does and gives
/// [`PlanarPose::pose2`] of it otherwise.
pub fn decode_odometry(encoding: Encoding, data: &[u8]) -> Result<PlanarPose, DecodeError> {
    dispatch!(encoding, data, |W| odometry_pose::<W>(data))
}

fn odometry_pose<W: Wire>(body: &[u8]) -> Result<PlanarPose, DecodeError> {
    let (_, used): (OdometryHead<W::Header>, usize) = W::read_prefix(body)?;
    let get = float64_block::<W>(body, used, POSE + COV + 6 + COV)?;
    planar_pose(&pose_block(get), "pose")
}

/// The pose variance of a `nav_msgs/Odometry` payload: var(x) + var(y) + var(yaw), the
/// diagonal of its pose covariance in the plane (m² and rad², summed as robot_localization's
/// users compare them). What tells a fused odometry from a raw one when their names do not: the
/// filter's covariance is the smaller.
pub fn odometry_pose_variance(encoding: Encoding, data: &[u8]) -> Result<f64, DecodeError> {
    dispatch!(encoding, data, |W| pose_variance::<W>(data))
}

fn pose_variance<W: Wire>(body: &[u8]) -> Result<f64, DecodeError> {
    let (_, used): (OdometryHead<W::Header>, usize) = W::read_prefix(body)?;
    let get = float64_block::<W>(body, used, POSE + COV)?;
    let v = get(POSE) + get(POSE + 7) + get(POSE + 35);
    if v.is_finite() { Ok(v) } else { Err(DecodeError::NonFinite("pose.covariance")) }
}

/// The byte order of a payload's numbers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Endian {
    /// Most significant byte first (CDR_BE).
    Big,
    /// Least significant byte first (CDR_LE, ROS 1).
    Little,
}

/// A LaserScan checked whole (every length, the geometry finite) with its ranges located in
/// the payload but not copied out: what the sampler holds until a tick takes the scan.
#[derive(Debug, Clone)]
pub struct LocatedScan<'a> {
    /// The geometry, with no ranges.
    pub scan: Scan,
    /// The ranges' `float32` bytes, in `endian`.
    pub ranges: &'a [u8],
    /// Their byte order.
    pub endian: Endian,
}

/// Checks a LaserScan payload as [`decode`] does and locates its ranges, without copying them:
/// it fails exactly where [`decode`] would.
pub fn locate_scan(encoding: Encoding, data: &[u8]) -> Result<LocatedScan<'_>, DecodeError> {
    dispatch!(encoding, data, |W| locate::<W>(data))
}

/// A scan's ranges from their bytes ([`LocatedScan::ranges`]), in one bulk copy.
pub fn ranges_from(bytes: &[u8], endian: Endian) -> Vec<f32> {
    let mut out = vec![0f32; bytes.len() / 4];
    let bytes = &bytes[..out.len() * 4];
    match endian {
        Endian::Big => byteorder::BigEndian::read_f32_into(bytes, &mut out),
        Endian::Little => byteorder::LittleEndian::read_f32_into(bytes, &mut out),
    }
    out
}

/// Runs `$f` on the body of `$data` with `W` the payload's wire format: the encoding's, and for
/// CDR the byte order its encapsulation header names. (A macro: a closure cannot be generic.)
macro_rules! dispatch {
    ($encoding:expr, $data:ident, |$w:ident| $f:expr) => {
        match $encoding {
            Encoding::Cdr => match cdr::split($data)? {
                (cdr::Order::Big, $data) => {
                    type $w = cdr::Cdr<byteorder::BigEndian>;
                    $f
                }
                (cdr::Order::Little, $data) => {
                    type $w = cdr::Cdr<byteorder::LittleEndian>;
                    $f
                }
            },
            Encoding::Ros1 => {
                type $w = ros1::Ros1;
                $f
            }
        }
    };
}
use dispatch;

/// A wire format: how a header looks, how a type is read from bytes, and how primitives are
/// laid out (for the fixed blocks of numbers and the ranges, which are read without serde).
///
/// The message structs above are shared by both encodings; only the header differs (ROS 1 has
/// `seq`), so one [`reduce`] serves both.
pub(crate) trait Wire {
    /// `std_msgs/Header` in this encoding, as the decoders read it: its frame id passed over
    /// ([`Skipped`]).
    type Header: for<'de> Deserialize<'de>;
    /// The byte order of numbers.
    type Order: byteorder::ByteOrder;
    /// The same, as a value.
    const ENDIAN: Endian;
    /// Whether a primitive is aligned to its size from the start of the body (CDR) or packed
    /// (ROS 1).
    const ALIGNED: bool;
    /// Reads a `T` from the start of `body`; gives it with the bytes it took (padding included).
    fn read_prefix<'a, T: Deserialize<'a>>(body: &'a [u8]) -> Result<(T, usize), DecodeError>;
}

/// `sensor_msgs/LaserScan` up to its two sequences: what serde reads of a scan. Every field is
/// read, so that the ones after it are found, though not all are kept.
#[derive(Deserialize)]
#[allow(dead_code)]
struct ScanHead<H> {
    header: H,
    angle_min: f32,
    angle_max: f32,
    angle_increment: f32,
    time_increment: f32,
    scan_time: f32,
    range_min: f32,
    range_max: f32,
}

/// `nav_msgs/Odometry` up to its numbers: header and child frame id.
#[derive(Deserialize)]
#[allow(dead_code)]
struct OdometryHead<H> {
    header: H,
    child_frame_id: Skipped,
}

/// A string the decoders pass over and do not keep (a frame id): read as serde reads a
/// `String`, with the same checks and the same errors (a CDR string that is not UTF-8 is one),
/// but not copied out: a `String` here was an allocation and a copy per message, on the thread
/// that delivers them (issue 25).
pub(crate) struct Skipped;

impl<'de> Deserialize<'de> for Skipped {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Pass;
        impl serde::de::Visitor<'_> for Pass {
            type Value = Skipped;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a string")
            }
            fn visit_str<E: serde::de::Error>(self, _: &str) -> Result<Skipped, E> {
                Ok(Skipped)
            }
            fn visit_string<E: serde::de::Error>(self, _: String) -> Result<Skipped, E> {
                Ok(Skipped)
            }
        }
        deserializer.deserialize_str(Pass)
    }
}

/// `std_msgs/Header` as ROS 2 serialises it, read by the decoders ([`Header2`] with its frame
/// id [`Skipped`]).
#[derive(Deserialize)]
#[allow(dead_code)]
pub(crate) struct ReadHeader2 {
    stamp: Time2,
    frame_id: Skipped,
}

/// `std_msgs/Header` as ROS 1 serialises it, read by the decoders ([`Header1`] with its frame
/// id [`Skipped`]).
#[derive(Deserialize)]
#[allow(dead_code)]
pub(crate) struct ReadHeader1 {
    seq: u32,
    secs: u32,
    nsecs: u32,
    frame_id: Skipped,
}

/// The bytes of the `float32[]` whose length prefix is at (or, aligned, after) byte `at` of
/// `body`, and the offset after it. The length is checked against the bytes left before
/// anything is sized by it.
fn float32_seq<W: Wire>(body: &[u8], at: usize) -> Result<(&[u8], usize), DecodeError> {
    let at = if W::ALIGNED { at.next_multiple_of(4) } else { at };
    let Some(prefix) = body.get(at..).and_then(|b| b.first_chunk::<4>()) else {
        return Err(DecodeError::Truncated(format!(
            "a float32[] length cut short at byte {at} of {}",
            body.len()
        )));
    };
    let n = <W::Order as byteorder::ByteOrder>::read_u32(prefix) as usize;
    // After a 4-aligned u32, the f32s need no padding.
    let start = at + 4;
    let left = body.len() - start;
    if n > left / 4 {
        return Err(DecodeError::Truncated(format!("float32[{n}] at byte {start} with {left} byte(s) left")));
    }
    Ok((&body[start..start + 4 * n], start + 4 * n))
}

/// The `n` consecutive `float64` (fixed arrays and structs of them: a pose, a covariance) at
/// (or, aligned, after) byte `at` of `body`, checked to be there whole; `get(i)` reads the i-th.
fn float64_block<W: Wire>(
    body: &[u8],
    at: usize,
    n: usize,
) -> Result<impl Fn(usize) -> f64 + '_, DecodeError> {
    let at = if W::ALIGNED { at.next_multiple_of(8) } else { at };
    let Some(block) = body.get(at..).and_then(|b| b.get(..8 * n)) else {
        return Err(DecodeError::Truncated(format!(
            "{n} float64 at byte {at} with {} byte(s) left",
            body.len().saturating_sub(at)
        )));
    };
    Ok(move |i: usize| <W::Order as byteorder::ByteOrder>::read_f64(&block[8 * i..]))
}

/// A `geometry_msgs/Pose` from its block (position x, y, z; orientation x, y, z, w).
fn pose_block(get: impl Fn(usize) -> f64) -> Pose {
    Pose {
        position: Vector3 { x: get(0), y: get(1), z: get(2) },
        orientation: Quaternion { x: get(3), y: get(4), z: get(5), w: get(6) },
    }
}

/// A planar pose from a `geometry_msgs/Pose` block, its heading taken: finite, as the heading
/// of every finite orientation is (`every_finite_orientation_has_a_finite_heading`).
fn pose_from(get: impl Fn(usize) -> f64, what: &'static str) -> Result<Pose2, DecodeError> {
    Ok(planar_pose(&pose_block(get), what)?.pose2())
}

fn locate<W: Wire>(body: &[u8]) -> Result<LocatedScan<'_>, DecodeError> {
    let (s, used): (ScanHead<W::Header>, usize) = W::read_prefix(body)?;
    let (ranges, next) = float32_seq::<W>(body, used)?;
    // The intensities are not kept, but a scan cut inside them is as broken as any other.
    float32_seq::<W>(body, next)?;
    for (v, name) in [
        (s.angle_min, "angle_min"),
        (s.angle_increment, "angle_increment"),
        (s.range_min, "range_min"),
        (s.range_max, "range_max"),
    ] {
        if !v.is_finite() {
            return Err(DecodeError::NonFinite(name));
        }
    }
    let scan = Scan {
        angle_min: s.angle_min,
        angle_increment: s.angle_increment,
        range_min: s.range_min,
        range_max: s.range_max,
        ranges: Vec::new(),
    };
    Ok(LocatedScan { scan, ranges, endian: W::ENDIAN })
}

/// Reads a message of type `ty` in wire format `W` and reduces it to [`Decoded`]. After the
/// header (and the odometry's child frame id) every type but the scan is a fixed block of
/// `float64`, so that block is checked whole and only the values kept are read.
fn reduce<W: Wire>(ty: RosType, body: &[u8]) -> Result<Decoded, DecodeError> {
    match ty {
        RosType::Odometry => Ok(Decoded::Odometry(odometry_pose::<W>(body)?.pose2())),
        RosType::Imu => {
            let (_, used): (W::Header, usize) = W::read_prefix(body)?;
            // Orientation (4) and its covariance (9), angular velocity (3) and its covariance
            // (9), linear acceleration (3) and its covariance (9): z is the 28th.
            let z = float64_block::<W>(body, used, 4 + 9 + 3 + 9 + 3 + 9)?(4 + 9 + 3 + 9 + 2);
            if !z.is_finite() {
                return Err(DecodeError::NonFinite("linear_acceleration.z"));
            }
            Ok(Decoded::Imu { accel_z_m_per_s2: z })
        }
        RosType::PoseStamped => {
            let (_, used): (W::Header, usize) = W::read_prefix(body)?;
            Ok(Decoded::Pose(pose_from(float64_block::<W>(body, used, POSE)?, "pose")?))
        }
        RosType::PoseWithCovarianceStamped => {
            let (_, used): (W::Header, usize) = W::read_prefix(body)?;
            Ok(Decoded::Pose(pose_from(float64_block::<W>(body, used, POSE + COV)?, "pose")?))
        }
        RosType::LaserScan => {
            let located = locate::<W>(body)?;
            Ok(Decoded::Scan(Scan { ranges: ranges_from(located.ranges, located.endian), ..located.scan }))
        }
    }
}

/// Serialises a message as ROS 2 CDR (little endian, with the encapsulation header), as
/// `ros2 bag record` writes it. Used by the simulator and the tests.
pub fn encode_cdr<T: Serialize>(message: &T) -> Vec<u8> {
    cdr::encode(message, cdr::Order::Little)
}

/// Serialises a message in the ROS 1 wire format, as a bag's message data holds it (no length
/// prefix). Use the `Header1` variant of a type. For the tests and the test kit, which write ROS 1
/// recordings; the tool itself writes none.
///
/// # Panics
/// When the message cannot be written: a string or sequence longer than the format's u32 length.
/// The kit's messages are built by tests, so that is a test's mistake, said at once rather than
/// written as an empty message.
#[cfg(any(test, feature = "testkit"))]
pub fn encode_ros1<T: Serialize>(message: &T) -> Vec<u8> {
    ros1_encode::encode(message).unwrap_or_else(|e| panic!("a test message does not serialise as ROS 1: {e}"))
}

#[cfg(test)]
mod tests;
