//! A rosbag2 directory on arbitrary bytes: a `metadata.yaml` (its u16 length first) and one
//! storage file, written as both `bag_0.mcap` and `bag_0.db3`, read and analysed; no file
//! outside the directory may be read (`robot_vitals::testkit::fuzz::rosbag2`).

#![no_main]

use libfuzzer_sys::fuzz_target;

mod common;

fuzz_target!(|data: &[u8]| robot_vitals::testkit::fuzz::rosbag2(common::dir(), data));
