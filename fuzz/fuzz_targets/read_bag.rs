//! The ROS 1 bag reader on arbitrary bytes: open (index, or a walk of the chunks), read every
//! topic in log-time order, decode every message of a known type, then analyse with the husky
//! profile (`robot_vitals::testkit::fuzz::container`).

#![no_main]

use libfuzzer_sys::fuzz_target;

mod common;

fuzz_target!(|data: &[u8]| robot_vitals::testkit::fuzz::container(common::dir(), data, "bag", true));
