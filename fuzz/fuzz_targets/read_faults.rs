//! Fault-window files on arbitrary bytes: what parses must be finite windows with
//! 0 ≤ start ≤ end (`robot_vitals::testkit::fuzz::faults`).

#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| robot_vitals::testkit::fuzz::faults(data));
