//! The integration tests, one binary: a module per area, the helpers in [`common`].
//!
//! One binary rather than one per file because each would link the whole crate, the viewer and
//! Zenoh included, and linking was most of a warm `cargo test --release` (benches/README.md has
//! the times before and after). The cost is that the tests of every area share a process: a test
//! that measures the whole process (its heap's peak, its resident size) runs alone in a process
//! of its own through [`common::run_alone!`], and the one global allocator that counts is in
//! [`common::alloc`]. Areas that need a feature say so at the top of their module
//! (`#![cfg(feature = "live")]`).

// A test's panic is the failure it reports: its helpers may unwrap as its bodies may. And a test
// tells one story, from the recording it writes to the last check: the length lint is the
// product's.
#![allow(clippy::unwrap_used, clippy::too_many_lines)]

mod common;
#[cfg(unix)]
mod hostile_files;

mod alarm;
mod analyze;
mod batch;
mod db3;
mod evaluate;
mod experiment;
mod experiment_scale;
mod export_mcap;
mod fit;
mod fleet;
mod formats;
mod fuzz_seeds;
mod hostile;
mod hostile_scale;
mod monitor;
mod monitor_cli;
mod outputs;
mod real_recordings;
mod replay;
mod ros2_graph;
mod save_atomic;
mod simulate;
mod sixth_vital;
mod soak;
mod sources;
mod topics;
mod trust;
mod tune;
mod tune_live;
mod turtlebot;
