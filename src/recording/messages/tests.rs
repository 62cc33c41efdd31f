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
fn a_nan_goal_is_refused() {
    let mut goal = PoseStamped { header: header(), ..Default::default() };
    goal.pose.position.x = f64::NAN;
    assert_eq!(
        decode(RosType::PoseStamped, Encoding::Cdr, &encode_cdr(&goal)),
        Err(DecodeError::NonFinite("pose"))
    );
}

/// The ranges as the reader read them before the bulk copy: the whole `LaserScan` through
/// serde, one `f32` at a time.
fn per_element<W: Wire>(body: &[u8]) -> Result<Vec<f32>, DecodeError> {
    read::<W, LaserScan<W::Header>>(body).map(|s| s.ranges)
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
        let old: [fn(&[u8]) -> Result<Vec<f32>, DecodeError>; 3] = [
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
            assert_eq!(check(RosType::LaserScan, encoding, bytes), Ok(()));
            // Cut anywhere, both refuse it (the payload ends with the intensities).
            let cut = rng.random_range(4..bytes.len());
            assert!(old(&bytes[..cut]).is_err(), "case {case} {encoding:?} cut {cut}");
            assert!(decode(RosType::LaserScan, encoding, &bytes[..cut]).is_err(), "case {case} cut {cut}");
            assert!(check(RosType::LaserScan, encoding, &bytes[..cut]).is_err(), "case {case} cut {cut}");
        }
    }
}

#[test]
fn type_names_are_recognised_in_both_spellings() {
    assert_eq!(RosType::from_name("nav_msgs/Odometry"), Some(RosType::Odometry));
    assert_eq!(RosType::from_name("nav_msgs/msg/Odometry"), Some(RosType::Odometry));
    assert_eq!(RosType::from_name("std_msgs/msg/String"), None);
}
