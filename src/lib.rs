//! robot-vitals: the "robot vitals" and "robot health" of Ramesh, Stolkin and Chiou, *Robot
//! Vitals and Robot Health: Towards Systematically Quantifying Runtime Performance Degradation
//! in Robots Under Adverse Conditions*, computed from ROS recordings.
//!
//! How the parts fit, in the order data flows:
//!
//! - [`recording`] opens a recording (ROS 2 MCAP file or rosbag2 directory, ROS 1 bag, MCAP with
//!   ROS 1 payloads) and streams its raw messages; [`recording::messages`] decodes the few types
//!   the vitals read.
//! - [`profile`] is the robot profile (YAML): which topic fills which role, and every constant.
//! - [`sampling`] turns the message stream into the sampled inputs on the tick grid
//!   ([`sampling::Ticks`]), zero-order held.
//! - [`vitals`] holds one file per vital behind the [`vitals::Vital`] trait
//!   (signal → event → P(suffering | event)).
//! - [`health`] combines the vitals into P(suffering) and the entropy health, and finds the
//!   adverse events.
//! - [`analysis`] ties these together for one recording and one profile, caching each stage so
//!   that a changed constant recomputes only what depends on it.
//! - [`report`] prints the summary and writes the per-tick CSV and JSON; [`inspect`] lists a
//!   recording's topics and what a profile can compute from them.
//! - [`batch`] scores a whole experiment (one row per recording, Spearman's ρ of health and
//!   T_comp, a plot); [`fit`] fits a profile to a new robot from its own recordings; [`stats`]
//!   holds the statistics they share.
//! - [`sim`] is a small kinematic simulator that writes real ROS 2 MCAP recordings.
//! - `testkit` (feature `testkit`, and in this crate's unit tests) writes the small recordings
//!   the tests and fuzz seeds read: messages in either encoding, MCAP, ROS 1 bags.
//! - `viz` (feature `viz`) sends an analysis to Rerun; `app` (feature `gui`) is the tuning
//!   window: the Rerun viewer with a side panel that retunes the profile live.
//! - [`cli`] is the command line; `main.rs` only calls it.

pub mod analysis;
#[cfg(feature = "gui")]
pub mod app;
pub mod batch;
pub mod cli;
pub mod fit;
pub mod health;
pub mod inputs;
pub mod inspect;
pub mod profile;
pub mod recording;
pub mod report;
pub mod sampling;
pub mod sim;
pub mod stats;
#[cfg(any(test, feature = "testkit"))]
pub mod testkit;
pub mod vitals;
#[cfg(feature = "viz")]
pub mod viz;
