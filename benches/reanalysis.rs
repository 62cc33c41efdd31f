//! Re-analysis after one constant changes, on one hour sampled at 10 Hz with the inputs
//! already read (issue: under 5 ms). Only the stages downstream of the change may run.

use std::sync::Arc;

use criterion::{Criterion, criterion_group, criterion_main};
use robot_vitals::analysis::Analysis;
use robot_vitals::inputs::Ticks;
use robot_vitals::profile::Profile;
use robot_vitals::vitals::{self, Stage};

/// One hour of a patrol between (0, 0) and (20, 0) at 0.5 m/s, ticks at 10 Hz, a 541-beam scan
/// per tick and the IMU at 50 Hz: the inputs as the sampler leaves them (the test kit's patrol).
fn patrol_hour() -> Ticks {
    robot_vitals::testkit::ticks::patrol(3600.0, 10.0, 0.5, None, 0)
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
