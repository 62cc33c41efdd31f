//! Small ROS 2 MCAP recordings written by the tests themselves (through the crate's test kit),
//! with trajectories whose vitals can be worked out by hand; and the binary run as a user runs it.

#![allow(dead_code)]

use std::path::Path;
use std::process::Command;

use robot_vitals::analysis::Analysis;
use robot_vitals::recording::{Encoding, RosType};
use robot_vitals::testkit::messages::{self as build, Cdr, Wire};
use robot_vitals::testkit::{self, Message, Schema};
use robot_vitals::vitals::REGISTRY;

pub mod alloc;
pub mod cdr;
#[cfg(feature = "gui")]
pub mod viewer;
#[cfg(feature = "live")]
pub mod zenoh;

/// One message to write: the kit's, its log time 10⁹ s after the epoch plus the drive's time.
pub type Msg = Message;

/// The built-in Husky profile, the one most tests analyse with.
pub fn husky() -> robot_vitals::profile::Profile {
    robot_vitals::profile::Profile::built_in("husky").expect("built-in husky")
}

/// The tools' virtual environment: `$ROBOT_VITALS_VENV`, else `~/.cache/robot-vitals/venv`, as
/// `.ci/run` makes it.
pub fn venv() -> Option<std::path::PathBuf> {
    std::env::var_os("ROBOT_VITALS_VENV").map(std::path::PathBuf::from).or_else(|| {
        std::env::var_os("HOME").map(|h| std::path::PathBuf::from(h).join(".cache/robot-vitals/venv"))
    })
}

/// The virtual environment's Python interpreter, when it can import `modules` (`"a, b"`).
pub fn venv_python_with(modules: &str) -> Option<std::path::PathBuf> {
    let python = venv()?.join("bin/python");
    let ok = Command::new(&python).args(["-c", &format!("import {modules}")]).output().ok()?.status.success();
    ok.then_some(python)
}

/// The variable that names the one test a process of this binary was started to run.
const ALONE_VAR: &str = "ROBOT_VITALS_TEST_ALONE";

/// Whether the calling test is to run its body in this process: true in a process of this binary
/// started to run that test alone; elsewhere it starts that process, waits for it, fails if the
/// test failed there (or was not found), and gives false.
///
/// For a test that measures the whole process (its heap, its resident size, what its children
/// inherit) and so must not share it with the binary's other tests, which run beside it on
/// other threads. `module_path` is the caller's `module_path!()`; [`run_alone!`] passes both.
pub fn alone(module_path: &str, test: &str) -> bool {
    let module = module_path.split_once("::").map_or(module_path, |(_, m)| m);
    let name = format!("{module}::{test}");
    if std::env::var(ALONE_VAR).is_ok_and(|v| v == name) {
        return true;
    }
    let exe = std::env::current_exe().expect("this test binary");
    let out = Command::new(exe)
        .args([name.as_str(), "--exact", "--include-ignored", "--test-threads=1", "--nocapture"])
        .env(ALONE_VAR, &name)
        .output()
        .expect("run the test alone");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{name}, run alone, failed:\n{stdout}\n{stderr}");
    // A filter that matched nothing passes too: make sure the test ran.
    assert!(stdout.contains("1 passed"), "{name} did not run alone:\n{stdout}");
    eprint!("{stderr}");
    false
}

/// Runs the rest of the calling test [`alone`] in a process of its own: `run_alone!(test_name)`
/// at its top, with the test's own function name.
macro_rules! run_alone {
    ($test:ident) => {
        if !$crate::common::alone(module_path!(), stringify!($test)) {
            return;
        }
    };
}
pub(crate) use run_alone;

/// Log time of `t_s` seconds into a drive: the drives start 10⁹ s after the epoch.
fn log_time_ns(t_s: f64) -> u64 {
    ((1_000_000_000.0 + t_s) * 1e9).round() as u64
}

/// The header of a message at `t_s`, stamped from the epoch (as the first drives were).
fn header(t_s: f64) -> <Cdr as Wire>::Header {
    Cdr::header(t_s.floor() as u64 * 1_000_000_000 + (t_s.fract() * 1e9) as u64, 0)
}

pub fn odom(topic: &'static str, t_s: f64, x: f64, y: f64) -> Msg {
    let m = build::odometry(header(t_s), x, y, 0.0);
    Cdr::message(topic, RosType::Odometry, log_time_ns(t_s), &m)
}

pub fn imu(topic: &'static str, t_s: f64, accel_z: f64) -> Msg {
    Cdr::message(topic, RosType::Imu, log_time_ns(t_s), &build::imu(header(t_s), accel_z))
}

pub fn goal(topic: &'static str, t_s: f64, x: f64, y: f64) -> Msg {
    Cdr::message(topic, RosType::PoseStamped, log_time_ns(t_s), &build::pose_stamped(header(t_s), x, y, 0.0))
}

pub fn scan(topic: &'static str, t_s: f64, ranges: Vec<f32>) -> Msg {
    Cdr::message(topic, RosType::LaserScan, log_time_ns(t_s), &build::scan(header(t_s), 2.356, ranges))
}

/// Writes `messages` (sorted by time here) as a chunked, zstd-compressed MCAP file.
pub fn write_mcap(path: &Path, mut messages: Vec<Msg>) {
    messages.sort_by_key(|m| m.t_ns);
    let options = mcap::WriteOptions::new().chunk_size(Some(16 * 1024));
    testkit::mcap::write_file(path, options, Encoding::Cdr, Schema::Placeholder(""), &messages)
        .expect("write test recording");
}

/// Runs the binary with `args`: its exit code, standard output and standard error.
pub fn run(args: &[&std::ffi::OsStr]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_robot-vitals")).args(args).output().expect("run the binary");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Asserts that two series have the same length and are defined at the same ticks, each value
/// of `b` within `tolerance(a)` of `a`'s.
pub fn assert_close(a: &[Option<f64>], b: &[Option<f64>], what: &str, tolerance: &dyn Fn(f64) -> f64) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    for (k, (x, y)) in a.iter().zip(b).enumerate() {
        match (x, y) {
            (Some(x), Some(y)) => assert!((x - y).abs() <= tolerance(*x), "{what}[{k}]: {x} vs {y}"),
            (None, None) => {}
            _ => panic!("{what}[{k}]: {x:?} vs {y:?}"),
        }
    }
}

/// Asserts that `other` (named `name`) observes the vitals `first` observes and has its signals,
/// events and P of every vital, its P(suffering) and its health, within `tolerance` (see
/// [`assert_close`]).
pub fn assert_same_series(first: &Analysis, other: &Analysis, name: &str, tolerance: &dyn Fn(f64) -> f64) {
    for (i, vital) in REGISTRY.iter().enumerate() {
        assert_eq!(other.observability(i), first.observability(i), "{name}: {}", vital.id());
        let (a, b) = (first.vital(i), other.vital(i));
        assert_close(a.signal, b.signal, &format!("{name} {}.signal", vital.id()), tolerance);
        assert_close(a.event, b.event, &format!("{name} {}.event", vital.id()), tolerance);
        assert_close(a.p, b.p, &format!("{name} {}.p", vital.id()), tolerance);
    }
    assert_close(first.p_suffering(), other.p_suffering(), &format!("{name} p_suffering"), tolerance);
    assert_close(first.health(), other.health(), &format!("{name} health"), tolerance);
}

/// A robot driving along x from 0 at `speed_m_per_s` towards a goal at (`goal_x`, 0), with a
/// stop of `stop` = (from_s, for_s); EKF and raw odometry at 10 Hz, IMU at 50 Hz; `scan` adds
/// a 10 Hz scan topic; `goal_topic` a goal message at t = 0.
pub struct Drive {
    pub speed_m_per_s: f64,
    pub goal_x: f64,
    pub duration_s: f64,
    pub stop: Option<(f64, f64)>,
    pub scan: bool,
    pub goal_topic: bool,
    pub raw_drift_m_per_s: f64,
}

impl Default for Drive {
    fn default() -> Self {
        Self {
            speed_m_per_s: 0.5,
            goal_x: 10.0,
            duration_s: 30.0,
            stop: None,
            scan: false,
            goal_topic: true,
            raw_drift_m_per_s: 0.0,
        }
    }
}

impl Drive {
    /// Position along x at time `t` seconds.
    pub fn x_at(&self, t: f64) -> f64 {
        let moving = match self.stop {
            Some((from, len)) if t > from => t - len.min(t - from),
            _ => t,
        };
        (moving * self.speed_m_per_s).min(self.goal_x + 5.0)
    }

    pub fn messages(&self) -> Vec<Msg> {
        let mut out = Vec::new();
        if self.goal_topic {
            out.push(goal("/move_base_simple/goal", 0.0, self.goal_x, 0.0));
        }
        let steps = (self.duration_s * 10.0) as usize;
        for i in 0..=steps {
            let t = i as f64 * 0.1;
            let x = self.x_at(t);
            out.push(odom("/odometry/filtered", t, x, 0.0));
            out.push(odom("/husky_velocity_controller/odom", t, x + self.raw_drift_m_per_s * t, 0.0));
            if self.scan {
                out.push(scan("/front/scan", t, vec![3.0; 541]));
            }
        }
        for i in 0..=(self.duration_s * 50.0) as usize {
            out.push(imu("/imu/data", i as f64 * 0.02, 9.81));
        }
        out
    }

    pub fn write(&self, path: &Path) {
        write_mcap(path, self.messages());
    }
}
