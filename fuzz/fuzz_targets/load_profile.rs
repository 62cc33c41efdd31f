//! Profile YAML on arbitrary bytes: a profile that loads must write back to YAML that loads to
//! the same profile (`robot_vitals::testkit::fuzz::profile`).

#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| robot_vitals::testkit::fuzz::profile(data));
