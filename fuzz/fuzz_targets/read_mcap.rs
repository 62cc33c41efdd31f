//! The MCAP reader on arbitrary bytes: open (summary and chunk index, or a linear pass), read
//! every topic, decode every message of a known type, then analyse with the husky profile
//! (`robot_vitals::testkit::fuzz::container`).

#![no_main]

use libfuzzer_sys::fuzz_target;

mod common;

fuzz_target!(|data: &[u8]| robot_vitals::testkit::fuzz::container(common::dir(), data, "mcap", false));
