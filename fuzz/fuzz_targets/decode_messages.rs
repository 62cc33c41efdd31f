//! Every message decoder, on arbitrary bytes: the first byte picks the type (of the five the
//! vitals read) and the encoding (CDR or ROS 1), the rest is the payload
//! (`robot_vitals::testkit::fuzz::decode`).
//!
//! A payload may fail to decode; it must never panic, and what decodes must be what the decoders
//! promise (a finite pose, no more ranges than the payload has room for).

#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| robot_vitals::testkit::fuzz::decode(data));
