//! The rosbag2 SQLite reader on arbitrary bytes: a `.db3` opened (header, schema, the open pass
//! over the messages table), read in timestamp order, then analysed with the husky profile
//! (`robot_vitals::testkit::fuzz::container`).

#![no_main]

use libfuzzer_sys::fuzz_target;

mod common;

fuzz_target!(|data: &[u8]| robot_vitals::testkit::fuzz::container(common::dir(), data, "db3", true));
