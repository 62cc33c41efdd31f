//! Re-analysis after one constant changes, on one hour sampled at 10 Hz with the inputs
//! already read (issue: under 5 ms). Only the stages downstream of the change may run.

use std::sync::Arc;

use criterion::{Criterion, criterion_group, criterion_main};
use robot_vitals::analysis::Analysis;
use robot_vitals::inputs::{Input, InputStatus, Ticks};
use robot_vitals::profile::Profile;
use robot_vitals::recording::{Pose2, Scan};
use robot_vitals::vitals::{self, Stage};

/// One hour of a patrol between (0, 0) and (20, 0) at 0.5 m/s, ticks at 10 Hz, a 541-beam scan
/// per tick and the IMU at 50 Hz: the inputs as the sampler leaves them.
fn patrol_hour() -> Ticks {
    let rate_hz = 10.0;
    let n = (3600.0 * rate_hz) as usize;
    let dt = 1.0 / rate_hz;
    let start_ns = 1_750_000_000_000_000_000u64;
    let mut t = Ticks { start_ns, dt_s: dt, ..Default::default() };
    for k in 0..n {
        let s = k as f64 * dt * 0.5;
        let leg = (s / 20.0) as u64;
        let along = s % 20.0;
        let x = if leg.is_multiple_of(2) { along } else { 20.0 - along };
        let wobble = (k as f64 * 0.01).sin() * 0.02;
        t.ekf.push(Some(Pose2 { x, y: wobble, yaw: 0.0 }));
        t.raw.push(Some(Pose2 { x: x + wobble, y: 0.0, yaw: 0.0 }));
        t.goal.push(Some(if leg.is_multiple_of(2) { [20.0, 0.0] } else { [0.0, 0.0] }));
        let ranges = (0..541).map(|i| 3.0 + ((i * 31 + k * 7) % 17) as f32 * 0.01).collect();
        t.scans.push(Scan {
            angle_min: -2.356,
            angle_increment: 0.008_72,
            range_min: 0.05,
            range_max: 20.0,
            ranges,
        });
        t.scan.push(Some(k as u32));
    }
    for i in 0..(3600 * 50) {
        t.imu_accel_z.push((start_ns + i * 20_000_000, 9.81 + ((i % 13) as f64 - 6.0) * 0.01));
    }
    t.end_ns = t.time_ns(n - 1);
    t.last_goal_ns = Some(t.end_ns);
    t.inputs = Input::ALL.iter().map(|i| (*i, InputStatus::Topic(i.role().into()))).collect();
    t
}

fn bench(c: &mut Criterion) {
    let mut base = Profile::built_in("husky").expect("husky");
    base.sampling.rate_hz = 10.0;
    let ticks = Arc::new(patrol_hour());
    let mut analysis = Analysis::new(ticks, &base);
    let velocity = vitals::by_id("velocity").expect("velocity");
    let mut changed = base.clone();
    changed.set_param(velocity, "a", 2.0);

    // The cache must recompute only velocity's P, the combination and the health.
    let changes = analysis.update(&changed);
    let first: Vec<_> = changes.vitals.clone();
    assert_eq!(first[3], Some(Stage::Probability));
    assert!(first.iter().enumerate().all(|(i, s)| i == 3 || s.is_none()), "{first:?}");

    let mut flip = false;
    c.bench_function("reanalysis_1h_10hz_velocity_a", |b| {
        b.iter(|| {
            flip = !flip;
            analysis.update(if flip { &base } else { &changed })
        })
    });

    let jerk = vitals::by_id("jerk").expect("jerk");
    let mut sigma = base.clone();
    sigma.set_param(jerk, "imu_window_s", 0.5);
    c.bench_function("reanalysis_1h_10hz_jerk_window_signal_stage", |b| {
        b.iter(|| {
            flip = !flip;
            analysis.update(if flip { &base } else { &sigma })
        })
    });

    let mut window = base.clone();
    window.health.window = 20;
    c.bench_function("reanalysis_1h_10hz_health_window", |b| {
        b.iter(|| {
            flip = !flip;
            analysis.update(if flip { &base } else { &window })
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
