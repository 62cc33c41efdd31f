//! The live engine for months (issue 23): a simulated robot patrolling for a week at 1 Hz and
//! for a day at 10 Hz, fed to a [`LiveSession`] as fast as it goes. The bytes the session holds
//! (counted by this binary's allocator, on this thread) must stay flat after the first hour,
//! and ticks and `/diagnostics` must still come at the end. And the history the session lets go
//! must change no number of the ticks still to come: a session that keeps two minutes gives, on
//! every tick, what one that keeps everything gives.
//!
//! The robot drives between two goals 30 m apart at 0.5 m/s, a new goal every 80 s, and is held
//! still for 20 s once an hour (an alarm of the velocity vital); its laser has 36 beams (the
//! engine's cost per beam is `benches/laser.rs`'s, not this test's concern).

#![cfg(feature = "live")]

use crate::common::alloc::held_bytes;

use robot_vitals::live::engine::MIN_HISTORY_S;
use robot_vitals::live::{LiveSession, Stamps};
use robot_vitals::profile::Profile;
use robot_vitals::recording::messages::encode_cdr;
use robot_vitals::testkit::messages::{self as build, Cdr, Wire};

// ---- the robot ----

const T0_NS: u64 = 1_750_000_000_000_000_000;
const SPEED_M_PER_S: f64 = 0.5;
const LEG_S: u64 = 80;
const HOUR_S: u64 = 3600;

/// Where the robot is at `t_s` of the patrol and the goal it drives to: legs of [`LEG_S`]
/// between x = 0 and x = 30 m (60 s of driving, then waiting at the goal), held still from
/// 600 s to 620 s of every hour.
fn robot_at(t_s: f64) -> (f64, [f64; 2]) {
    let leg = (t_s / LEG_S as f64).floor();
    let into = t_s - leg * LEG_S as f64;
    // The hold: the clock runs, the robot does not move.
    let hour_into = t_s % HOUR_S as f64;
    let held_s = (hour_into - 600.0).clamp(0.0, 20.0);
    let driven = ((into - if hour_into >= 600.0 && hour_into < 600.0 + LEG_S as f64 { held_s } else { 0.0 })
        * SPEED_M_PER_S)
        .clamp(0.0, 30.0);
    let (from, to) = if (leg as u64).is_multiple_of(2) { (0.0, 30.0) } else { (30.0, 0.0) };
    let x = if to > from { from + driven } else { from - driven };
    (x, [to, 0.0])
}

/// The messages of one period of `dt_s` ending at `t_ns`: both odometries, two IMU samples, a
/// scan, and the goal at the start of each leg (and at the very start).
fn messages(t_ns: u64, dt_s: f64, out: &mut Vec<(&'static str, &'static str, u64, Vec<u8>)>) {
    out.clear();
    let t_s = (t_ns - T0_NS) as f64 / 1e9;
    let (x, goal) = robot_at(t_s);
    let period_ns = (dt_s * 1e9) as u64;
    if t_ns == T0_NS || ((t_ns - T0_NS) / period_ns).is_multiple_of((LEG_S as f64 / dt_s) as u64) {
        let g = build::pose_stamped(Cdr::header(t_ns, 0), goal[0], goal[1], 0.0);
        out.push(("/move_base_simple/goal", "geometry_msgs/msg/PoseStamped", t_ns, encode_cdr(&g)));
    }
    for half in [period_ns / 2, period_ns] {
        let t = t_ns - period_ns + half;
        let bump = if (t / 1_000_000).is_multiple_of(7) { 0.3 } else { 0.0 };
        let imu = build::imu(Cdr::header(t, 0), 9.81 + bump);
        out.push(("/imu/data", "sensor_msgs/msg/Imu", t, encode_cdr(&imu)));
    }
    let ekf = build::odometry(Cdr::header(t_ns, 0), x, 0.0, 0.0);
    out.push(("/odometry/filtered", "nav_msgs/msg/Odometry", t_ns, encode_cdr(&ekf)));
    let raw = build::odometry(Cdr::header(t_ns, 0), x * 1.001, 0.0, 0.0);
    out.push(("/husky_velocity_controller/odom", "nav_msgs/msg/Odometry", t_ns, encode_cdr(&raw)));
    let ranges: Vec<f32> = (0..36).map(|i| 4.0 + 0.5 * ((i as f32 * 0.7 + x as f32).sin())).collect();
    let scan = build::scan(Cdr::header(t_ns, 0), 2.35, ranges);
    out.push(("/front/scan", "sensor_msgs/msg/LaserScan", t_ns, encode_cdr(&scan)));
}

fn husky_at(rate_hz: f64) -> Profile {
    let mut p = Profile::built_in("husky").expect("built-in husky");
    p.sampling.rate_hz = rate_hz;
    p
}

/// What a run of the soak saw: the bytes held, peak per hour; ticks and diagnostics in its
/// last minute; alarms raised.
struct Soak {
    peak_by_hour: Vec<i64>,
    last_minute_ticks: usize,
    last_minute_diagnostics: usize,
    alarm_ticks: u64,
    dropped: u64,
}

/// Feeds `hours` of the patrol at `rate_hz` to a session that keeps the default history.
fn soak(rate_hz: f64, hours: u64) -> Soak {
    let dt_s = 1.0 / rate_hz;
    let period_ns = (dt_s * 1e9).round() as u64;
    let periods = (hours * HOUR_S) as f64 * rate_hz;
    let start = held_bytes();
    let mut live = LiveSession::new(&husky_at(rate_hz), Stamps::Receive);
    let mut batch = Vec::new();
    let mut out = Soak {
        peak_by_hour: vec![0; hours as usize],
        last_minute_ticks: 0,
        last_minute_diagnostics: 0,
        alarm_ticks: 0,
        dropped: 0,
    };
    let last_minute = periods as u64 - (60.0 * rate_hz) as u64;
    for n in 0..periods as u64 {
        let t_ns = T0_NS + n * period_ns;
        messages(t_ns, dt_s, &mut batch);
        for (topic, ty, t, data) in batch.drain(..) {
            let step = live.offer(topic, Some(ty), t, &data);
            let a = live.analysis();
            out.alarm_ticks +=
                step.ticks.clone().filter(|k| a.alarms().get(*k).is_some_and(Option::is_some)).count() as u64;
            if n >= last_minute {
                out.last_minute_ticks += step.ticks.len();
                out.last_minute_diagnostics += step.diagnostics.len();
            }
        }
        let hour = ((n as f64 * dt_s) as u64 / HOUR_S) as usize;
        let held = held_bytes() - start;
        out.peak_by_hour[hour] = out.peak_by_hour[hour].max(held);
    }
    out.dropped = live.dropped_ticks();
    assert_eq!(live.stats().received, live.stats().used, "{:?}", live.stats());
    out
}

fn check_flat(name: &str, s: &Soak, hours: u64) {
    let mib = |b: i64| b as f64 / (1024.0 * 1024.0);
    let second_hour = s.peak_by_hour[1];
    let last = *s.peak_by_hour.last().expect("hours");
    let worst = s.peak_by_hour[1..].iter().copied().max().expect("hours");
    println!(
        "{name}: held at most {:.1} MiB in hour 1, {:.1} MiB in hour 2, {:.1} MiB in hour 24, {:.1} MiB in the last hour ({hours}); {} ticks let go; {} alarm ticks",
        mib(s.peak_by_hour[0]),
        mib(second_hour),
        mib(s.peak_by_hour.get(23).copied().unwrap_or(last)),
        mib(last),
        s.dropped,
        s.alarm_ticks
    );
    // Flat after the first hour: no later hour holds more than the second did, give or take a
    // few per cent (the held IMU samples and scans vary with the rebases' phase).
    assert!(worst as f64 <= 1.05 * second_hour as f64 + 65_536.0, "{name}: {:?}", s.peak_by_hour);
    assert!(s.dropped > 0, "{name}: the history was never bounded");
}

#[test]
fn a_week_at_1_hz_and_a_day_at_10_hz_hold_flat_memory_and_keep_ticking() {
    let week = soak(1.0, 7 * 24);
    check_flat("a week at 1 Hz", &week, 7 * 24);
    // The last minute: one tick a second, one /diagnostics a second.
    assert!((59..=61).contains(&week.last_minute_ticks), "{}", week.last_minute_ticks);
    assert!((59..=61).contains(&week.last_minute_diagnostics), "{}", week.last_minute_diagnostics);
    // The hourly hold raised the alarm every hour, to the end.
    assert!(week.alarm_ticks >= 7 * 24 * 10, "{}", week.alarm_ticks);

    let day = soak(10.0, 24);
    check_flat("a day at 10 Hz", &day, 24);
    assert!((599..=601).contains(&day.last_minute_ticks), "{}", day.last_minute_ticks);
    assert!((59..=61).contains(&day.last_minute_diagnostics), "{}", day.last_minute_diagnostics);
}

#[test]
fn a_session_that_lets_its_history_go_gives_every_new_tick_what_one_that_keeps_it_gives() {
    // Three hours at 1 Hz: the bounded session keeps the least history and lets go of the rest
    // many times over; the other keeps all (10 800 ticks, under its bound).
    let profile = husky_at(1.0);
    let mut bounded = LiveSession::new(&profile, Stamps::Receive).with_history(MIN_HISTORY_S);
    let mut whole = LiveSession::new(&profile, Stamps::Receive).with_history(1e9);
    let mut batch = Vec::new();
    let mut compared = 0;
    for n in 0..3 * HOUR_S {
        let t_ns = T0_NS + n * 1_000_000_000;
        messages(t_ns, 1.0, &mut batch);
        for (topic, ty, t, data) in batch.drain(..) {
            let b = bounded.offer(topic, Some(ty), t, &data);
            let w = whole.offer(topic, Some(ty), t, &data);
            assert_eq!(b.ticks.len(), w.ticks.len(), "tick {n}");
            assert_eq!(b.diagnostics.len(), w.diagnostics.len(), "tick {n}");
            let (ba, wa) = (bounded.analysis(), whole.analysis());
            for (kb, kw) in b.ticks.clone().zip(w.ticks.clone()) {
                assert_eq!(ba.ticks().time_ns(kb), wa.ticks().time_ns(kw), "tick {kw}");
                for v in 0..robot_vitals::vitals::REGISTRY.len() {
                    let (pb, pw) = (ba.vital(v).p[kb], wa.vital(v).p[kw]);
                    assert_eq!(pb.is_some(), pw.is_some(), "tick {kw}, vital {v}");
                    if let (Some(pb), Some(pw)) = (pb, pw) {
                        assert!((pb - pw).abs() < 1e-9, "tick {kw}, vital {v}: {pb} vs {pw}");
                    }
                }
                // The health is a window sum, kept incrementally: equal to rounding.
                match (ba.health()[kb], wa.health()[kw]) {
                    (Some(hb), Some(hw)) => assert!((hb - hw).abs() < 1e-9, "tick {kw}: {hb} vs {hw}"),
                    (hb, hw) => assert!(kw < 3600 || hb == hw, "tick {kw}: {hb:?} vs {hw:?}"),
                }
                assert_eq!(ba.alarms()[kb], wa.alarms()[kw], "tick {kw}");
                compared += 1;
            }
            for (db, dw) in b.diagnostics.iter().zip(&w.diagnostics) {
                assert_eq!(db.0, dw.0, "diagnostics time");
                assert_eq!(
                    ba.ticks().time_ns(db.1),
                    wa.ticks().time_ns(dw.1),
                    "the diagnostics carry the same tick"
                );
            }
        }
    }
    assert!(bounded.dropped_ticks() > 9000, "{}", bounded.dropped_ticks());
    assert_eq!(whole.dropped_ticks(), 0);
    assert!(compared >= 3 * HOUR_S as usize - 2, "{compared}");
}
