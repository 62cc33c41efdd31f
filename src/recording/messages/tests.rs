//! Decoding both encodings: round trips, truncations, absurd lengths, non-finite values, and the
//! bulk copy of the ranges against serde one `f32` at a time.

use super::*;

fn header() -> Header2 {
    Header2 { stamp: Time2 { sec: 3, nanosec: 5 }, frame_id: "odom".into() }
}

#[test]
fn odometry_round_trips_through_cdr_to_a_planar_pose() {
    let mut odom = Odometry { header: header(), child_frame_id: "base_link".into(), ..Default::default() };
    odom.pose.pose.position = Vector3 { x: 1.5, y: -2.0, z: 0.3 };
    odom.pose.pose.orientation = Quaternion::from_yaw(0.7);
    let bytes = encode_cdr(&odom);
    let Decoded::Odometry(p) = decode(RosType::Odometry, Encoding::Cdr, &bytes).unwrap() else {
        panic!("wrong variant")
    };
    assert_eq!((p.x, p.y), (1.5, -2.0));
    assert!((p.yaw - 0.7).abs() < 1e-12);
}

#[test]
fn scan_keeps_its_ranges_and_geometry() {
    let scan = LaserScan {
        header: header(),
        angle_min: -1.0,
        angle_max: 1.0,
        angle_increment: 0.5,
        range_min: 0.1,
        range_max: 20.0,
        ranges: vec![1.0, f32::INFINITY, 3.0, 4.0, 5.0],
        ..Default::default()
    };
    let Decoded::Scan(s) = decode(RosType::LaserScan, Encoding::Cdr, &encode_cdr(&scan)).unwrap() else {
        panic!("wrong variant")
    };
    assert_eq!(s.ranges.len(), 5);
    assert!(s.ranges[1].is_infinite());
    assert_eq!(s.angle_increment, 0.5);
}

#[test]
fn every_truncation_of_a_message_is_an_error_not_a_panic() {
    let imu = Imu { header: header(), ..Default::default() };
    let bytes = encode_cdr(&imu);
    for cut in 0..bytes.len() {
        assert!(decode(RosType::Imu, Encoding::Cdr, &bytes[..cut]).is_err(), "cut at {cut}");
    }
}

#[test]
fn an_absurd_sequence_length_fails_without_allocating_it() {
    let scan = LaserScan { header: header(), ..Default::default() };
    let mut bytes = encode_cdr(&scan);
    // The ranges length sits after header (4+4, string len 4 + "odom\0" padded) and 7 floats.
    let pos = bytes.len() - 8;
    bytes[pos..pos + 4].copy_from_slice(&u32::MAX.to_le_bytes());
    assert!(decode(RosType::LaserScan, Encoding::Cdr, &bytes).is_err());
}

#[test]
fn an_orientation_with_a_nan_or_an_infinity_is_refused_not_read_as_heading_zero() {
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        for component in 0..4 {
            let mut odom = Odometry { header: header(), ..Default::default() };
            let o = &mut odom.pose.pose.orientation;
            *[&mut o.x, &mut o.y, &mut o.z, &mut o.w][component] = bad;
            let bytes = encode_cdr(&odom);
            assert_eq!(decode(RosType::Odometry, Encoding::Cdr, &bytes), Err(DecodeError::NonFinite("pose")));
            assert!(decode_odometry(Encoding::Cdr, &bytes).is_err());
            let mut goal = PoseStamped { header: header(), ..Default::default() };
            let o = &mut goal.pose.orientation;
            *[&mut o.x, &mut o.y, &mut o.z, &mut o.w][component] = bad;
            assert_eq!(
                decode(RosType::PoseStamped, Encoding::Cdr, &encode_cdr(&goal)),
                Err(DecodeError::NonFinite("pose"))
            );
        }
    }
}

#[test]
fn every_finite_orientation_has_a_finite_heading() {
    // What lets the sampler check odometry without its heading and take the heading later:
    // nalgebra's Euler angles give a finite yaw for every finite quaternion, the zero one
    // (heading 0), tiny ones whose norm underflows, and huge ones whose norm overflows.
    use rand::{Rng as _, SeedableRng as _};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(25);
    let specials = [0.0, -0.0, 1.0, -1.0, 1e-300, 5e-324, 1e300, f64::MAX, -f64::MAX, f64::MIN_POSITIVE];
    let pick = |rng: &mut rand_chacha::ChaCha8Rng| {
        if rng.random_range(0..3) == 0 {
            specials[rng.random_range(0..specials.len())]
        } else {
            rng.random_range(-1.0..1.0) * 10f64.powi(rng.random_range(-320..308))
        }
    };
    for _ in 0..100_000 {
        let q = Quaternion { x: pick(&mut rng), y: pick(&mut rng), z: pick(&mut rng), w: pick(&mut rng) };
        assert!(q.yaw().is_finite(), "{q:?}");
    }
    // The zero quaternion, and pitch ±90° (gimbal lock), where the Euler angles take their other branches.
    let h = std::f64::consts::FRAC_1_SQRT_2;
    for (x, y, z, w) in [(0.0, 0.0, 0.0, 0.0), (0.0, h, 0.0, h), (0.0, -h, 0.0, h)] {
        assert!(Quaternion { x, y, z, w }.yaw().is_finite());
    }
}

#[test]
fn odometry_checked_on_arrival_is_decode_with_its_heading_taken_later() {
    let mut odom = Odometry { header: header(), child_frame_id: "base_link".into(), ..Default::default() };
    for (i, yaw) in [-3.0, -0.5, 0.0, 0.7, 3.1].into_iter().enumerate() {
        odom.pose.pose.position = Vector3 { x: i as f64, y: -yaw, z: 0.1 };
        odom.pose.pose.orientation = Quaternion::from_yaw(yaw);
        for bytes in [encode_cdr(&odom), cdr::encode(&odom, cdr::Order::Big)] {
            let Ok(Decoded::Odometry(whole)) = decode(RosType::Odometry, Encoding::Cdr, &bytes) else {
                panic!("odometry {yaw}")
            };
            assert_eq!(decode_odometry(Encoding::Cdr, &bytes).map(|p| p.pose2()), Ok(whole));
            for cut in 0..bytes.len() {
                assert!(decode_odometry(Encoding::Cdr, &bytes[..cut]).is_err(), "cut {cut}");
            }
        }
    }
}

#[test]
fn a_nan_goal_is_refused() {
    let mut goal = PoseStamped { header: header(), ..Default::default() };
    goal.pose.position.x = f64::NAN;
    assert_eq!(
        decode(RosType::PoseStamped, Encoding::Cdr, &encode_cdr(&goal)),
        Err(DecodeError::NonFinite("pose"))
    );
}

/// How a payload's ranges were read before, for each wire.
type RangesOf = fn(&[u8]) -> Result<Vec<f32>, DecodeError>;

/// How a payload was reduced before, for each wire.
type ReduceOf = fn(RosType, &[u8]) -> Result<Decoded, DecodeError>;

/// The ranges as the reader read them before the bulk copy: the whole `LaserScan` through
/// serde, one `f32` at a time.
fn per_element<W: Wire>(body: &[u8]) -> Result<Vec<f32>, DecodeError> {
    read::<W, LaserScan<W::Header>>(body).map(|s| s.ranges)
}

/// A whole message through serde, as the reader read every type before.
fn read<'a, W: Wire, T: Deserialize<'a>>(body: &'a [u8]) -> Result<T, DecodeError> {
    W::read_prefix(body).map(|(value, _)| value)
}

#[test]
fn the_bulk_copy_of_the_ranges_matches_serde_one_f32_at_a_time() {
    use byteorder::{BigEndian, LittleEndian};
    use rand::{Rng as _, SeedableRng as _};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(13);
    for case in 0..400 {
        let beams = rng.random_range(0..700);
        let value = |rng: &mut rand_chacha::ChaCha8Rng| match rng.random_range(0..10) {
            0 => f32::INFINITY,
            1 => f32::NAN,
            _ => rng.random_range(0.0..30.0),
        };
        let ranges: Vec<f32> = (0..beams).map(|_| value(&mut rng)).collect();
        let intensities: Vec<f32> = (0..rng.random_range(0..5)).map(|_| value(&mut rng)).collect();
        // Frame ids of every length mod 4 put the sequences at every offset.
        let frame_id = "laser_frame".chars().take(rng.random_range(0..11)).collect::<String>();
        let scan = LaserScan {
            header: Header2 { stamp: Time2 { sec: case, nanosec: 7 }, frame_id: frame_id.clone() },
            angle_min: -1.5,
            angle_max: 1.5,
            angle_increment: 0.01,
            time_increment: 1e-5,
            scan_time: 0.1,
            range_min: 0.05,
            range_max: 25.0,
            ranges,
            intensities,
        };
        let ros1 = LaserScan {
            header: Header1 { seq: 1, secs: 2, nsecs: 3, frame_id },
            angle_min: scan.angle_min,
            angle_max: scan.angle_max,
            angle_increment: scan.angle_increment,
            time_increment: scan.time_increment,
            scan_time: scan.scan_time,
            range_min: scan.range_min,
            range_max: scan.range_max,
            ranges: scan.ranges.clone(),
            intensities: scan.intensities.clone(),
        };
        let le = cdr::encode(&scan, cdr::Order::Little);
        let be = cdr::encode(&scan, cdr::Order::Big);
        let r1 = encode_ros1(&ros1);
        let old: [RangesOf; 3] = [
            |b| per_element::<cdr::Cdr<LittleEndian>>(&b[4..]),
            |b| per_element::<cdr::Cdr<BigEndian>>(&b[4..]),
            per_element::<ros1::Ros1>,
        ];
        let wires = [(Encoding::Cdr, &le), (Encoding::Cdr, &be), (Encoding::Ros1, &r1)];
        for ((encoding, bytes), old) in wires.into_iter().zip(old) {
            let Ok(Decoded::Scan(new)) = decode(RosType::LaserScan, encoding, bytes) else {
                panic!("case {case} {encoding:?}: not a scan")
            };
            let old_ranges = old(bytes).expect("serde reads it");
            let bits = |v: &[f32]| v.iter().map(|r| r.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&new.ranges), bits(&old_ranges), "case {case} {encoding:?}");
            assert_eq!((new.angle_min, new.range_max), (-1.5, 25.0));
            assert!(locate_scan(encoding, bytes).is_ok());
            // Cut anywhere, both refuse it (the payload ends with the intensities).
            let cut = rng.random_range(4..bytes.len());
            assert!(old(&bytes[..cut]).is_err(), "case {case} {encoding:?} cut {cut}");
            assert!(decode(RosType::LaserScan, encoding, &bytes[..cut]).is_err(), "case {case} cut {cut}");
            assert!(locate_scan(encoding, &bytes[..cut]).is_err(), "case {case} cut {cut}");
        }
    }
}

#[test]
fn type_names_are_recognised_in_both_spellings() {
    assert_eq!(RosType::from_name("nav_msgs/Odometry"), Some(RosType::Odometry));
    assert_eq!(RosType::from_name("nav_msgs/msg/Odometry"), Some(RosType::Odometry));
    assert_eq!(RosType::from_name("std_msgs/msg/String"), None);
}

/// The reduction as it was, every type read whole through serde.
fn old_reduce<W: Wire>(ty: RosType, body: &[u8]) -> Result<Decoded, DecodeError> {
    Ok(match ty {
        RosType::Odometry => {
            Decoded::Odometry(planar_pose(&read::<W, Odometry<W::Header>>(body)?.pose.pose, "pose")?.pose2())
        }
        RosType::Imu => {
            let z = read::<W, Imu<W::Header>>(body)?.linear_acceleration.z;
            if !z.is_finite() {
                return Err(DecodeError::NonFinite("linear_acceleration.z"));
            }
            Decoded::Imu { accel_z_m_per_s2: z }
        }
        RosType::PoseStamped => {
            Decoded::Pose(planar_pose(&read::<W, PoseStamped<W::Header>>(body)?.pose, "pose")?.pose2())
        }
        RosType::PoseWithCovarianceStamped => Decoded::Pose(
            planar_pose(&read::<W, PoseWithCovarianceStamped<W::Header>>(body)?.pose.pose, "pose")?.pose2(),
        ),
        RosType::LaserScan => unreachable!("compared in the test above"),
    })
}

/// A message in CDR little and big endian (from its ROS 2 form) and in ROS 1 (from its ROS 1 form).
fn three_wires<A: Serialize, B: Serialize>(ros2: &A, ros1: &B) -> [Vec<u8>; 3] {
    [cdr::encode(ros2, cdr::Order::Little), cdr::encode(ros2, cdr::Order::Big), encode_ros1(ros1)]
}

#[test]
fn the_fixed_blocks_read_as_serde_reads_the_whole_message() {
    use byteorder::{BigEndian, LittleEndian};
    use rand::{Rng as _, SeedableRng as _};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(14);
    for case in 0..300 {
        let mut v = || if rng.random_range(0..20) == 0 { f64::NAN } else { rng.random_range(-50.0..50.0) };
        let pose = Pose {
            position: Vector3 { x: v(), y: v(), z: v() },
            orientation: Quaternion { x: v() / 50.0, y: v() / 50.0, z: v() / 50.0, w: 1.0 },
        };
        let (z, cov) = (v(), v());
        let names = ["", "o", "od", "odo", "odom", "base_link", "map"];
        let frame_id = names[case % names.len()].to_owned();
        let child = names[(case / 7) % names.len()].to_owned();
        let h2 = Header2 { stamp: Time2 { sec: 1, nanosec: 2 }, frame_id: frame_id.clone() };
        let h1 = Header1 { seq: 3, secs: 1, nsecs: 2, frame_id };
        let mut odom2 = Odometry { header: h2.clone(), child_frame_id: child.clone(), ..Default::default() };
        odom2.pose.pose = pose;
        odom2.twist.covariance[5][5] = cov;
        let mut odom1 = Odometry { header: h1.clone(), child_frame_id: child, ..Default::default() };
        odom1.pose.pose = pose;
        let mut imu2 = Imu { header: h2.clone(), ..Default::default() };
        imu2.linear_acceleration.z = z;
        imu2.linear_acceleration_covariance[8] = cov;
        let mut imu1 = Imu { header: h1.clone(), ..Default::default() };
        imu1.linear_acceleration.z = z;
        let goal2 = PoseStamped { header: h2.clone(), pose };
        let goal1 = PoseStamped { header: h1.clone(), pose };
        let mut amcl2 = PoseWithCovarianceStamped { header: h2, ..Default::default() };
        amcl2.pose.pose = pose;
        let mut amcl1 = PoseWithCovarianceStamped { header: h1, ..Default::default() };
        amcl1.pose.pose = pose;
        let messages = [
            (RosType::Odometry, three_wires(&odom2, &odom1)),
            (RosType::Imu, three_wires(&imu2, &imu1)),
            (RosType::PoseStamped, three_wires(&goal2, &goal1)),
            (RosType::PoseWithCovarianceStamped, three_wires(&amcl2, &amcl1)),
        ];
        for (ty, [le, be, r1]) in messages {
            let wires: [(Encoding, &Vec<u8>, ReduceOf); 3] = [
                (Encoding::Cdr, &le, |ty, b| old_reduce::<cdr::Cdr<LittleEndian>>(ty, &b[4..])),
                (Encoding::Cdr, &be, |ty, b| old_reduce::<cdr::Cdr<BigEndian>>(ty, &b[4..])),
                (Encoding::Ros1, &r1, old_reduce::<ros1::Ros1>),
            ];
            for (encoding, bytes, old) in wires {
                let (new, was) = (decode(ty, encoding, bytes), old(ty, bytes));
                match (&new, &was) {
                    (Ok(a), Ok(b)) => assert_eq!(a, b, "case {case} {ty:?} {encoding:?}"),
                    (Err(DecodeError::NonFinite(a)), Err(DecodeError::NonFinite(b))) => assert_eq!(a, b),
                    _ => panic!("case {case} {ty:?} {encoding:?}: {new:?} against {was:?}"),
                }
                let cut = rng.random_range(4..bytes.len());
                assert!(decode(ty, encoding, &bytes[..cut]).is_err(), "case {case} {ty:?} cut {cut}");
                assert!(old(ty, &bytes[..cut]).is_err(), "case {case} {ty:?} cut {cut}");
            }
        }
    }
}
