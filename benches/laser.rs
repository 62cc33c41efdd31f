//! The laser noise vital's signal stage (§III-E), for both estimators (the Cartesian image's σ
//! and the range image's σ²): one scan of the simulated LMS-111 (541 beams) clean and under
//! the laser-noise fault, the whole signal of an hour of scans at the paper's 1 Hz, and a
//! hostile scan (10 million beams; the Cartesian one drawn into the largest image the profile
//! allows, 10 000 px), which must finish in seconds (issue 25).

use criterion::{Criterion, criterion_group, criterion_main};
use rand::SeedableRng as _;
use rand_chacha::ChaCha8Rng;
use robot_vitals::inputs::Ticks;
use robot_vitals::profile::Profile;
use robot_vitals::recording::{Pose2, Scan};
use robot_vitals::sim::sensors::{self, RangeNoise};
use robot_vitals::sim::world::Arena;
use robot_vitals::vitals::{self, noise_sigma, range_image_variance};

/// A scan of the simulated hall from `x_m` along the lane, with range noise σ = `scale`·r.
fn hall_scan(x_m: f64, scale: f64, rng: &mut ChaCha8Rng) -> Scan {
    let arena = Arena::hall();
    let pose = Pose2 { x: x_m, y: arena.start_m[1], yaw: 0.0 };
    let noise = RangeNoise { own_m: sensors::RANGE_NOISE_M, scale };
    let laser = &sensors::LMS_111;
    let msg = sensors::laser_scan(0, laser, sensors::scan_ranges(&arena, &pose, laser, noise, rng), 0.1);
    Scan {
        angle_min: msg.angle_min,
        angle_increment: msg.angle_increment,
        range_min: msg.range_min,
        range_max: msg.range_max,
        ranges: msg.ranges,
    }
}

/// An hour of ticks at 1 Hz, one scan each, driving up and down the lane; every tenth minute
/// under the laser-noise fault's default σ = 0.15·r.
fn hour_of_scans() -> Ticks {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut t = Ticks { dt_s: 1.0, ..Default::default() };
    for k in 0..3600usize {
        let x = 1.5 + (k % 40) as f64 * 0.5;
        let scale = if (k / 60) % 10 == 9 { 0.15 } else { 0.0 };
        t.scans.push(hall_scan(x, scale, &mut rng));
        t.scan.push(Some(k as u32));
        t.ekf.push(None);
    }
    t
}

/// `beams` returns spread over a disc of radius 120 m around the robot (every one a different
/// pixel of a 10 000 px image at 40 px/m, as often as not).
fn hostile_scan(beams: usize) -> Scan {
    let ranges = (0..beams).map(|i| 0.5 + ((i as u64 * 2_654_435_761) % 119_000) as f32 / 1000.0).collect();
    Scan {
        angle_min: -std::f32::consts::PI,
        angle_increment: 2.0 * std::f32::consts::PI / beams as f32,
        range_min: 0.05,
        range_max: 200.0,
        ranges,
    }
}

fn bench(c: &mut Criterion) {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let clean = hall_scan(8.0, 0.0, &mut rng);
    let noisy = hall_scan(8.0, 0.15, &mut rng);
    let mut group = c.benchmark_group("laser_noise");
    group.bench_function("cartesian_541_clean", |b| b.iter(|| noise_sigma(&clean, 600, 40.0)));
    group.bench_function("cartesian_541_noisy", |b| b.iter(|| noise_sigma(&noisy, 600, 40.0)));
    group.bench_function("range_image_541_clean", |b| b.iter(|| range_image_variance(&clean)));
    group.bench_function("range_image_541_noisy", |b| b.iter(|| range_image_variance(&noisy)));

    let vital = vitals::by_id("laser_noise").expect("laser_noise");
    let ticks = hour_of_scans();
    let mut profile = Profile::built_in("husky").expect("husky");
    for (name, range_image) in [("signal_1h_1hz_cartesian", 0.0), ("signal_1h_1hz_range_image", 1.0)] {
        profile.set_param(vital, "range_image", range_image);
        let ctx = profile.context(vital, 1.0);
        group.bench_function(name, |b| b.iter(|| vital.signal(&ctx, &ticks)));
    }
    group.finish();

    let mut group = c.benchmark_group("laser_noise_hostile");
    group.sample_size(10);
    let hostile = hostile_scan(10_000_000);
    group.bench_function("cartesian_10M_beams_10000px", |b| b.iter(|| noise_sigma(&hostile, 10_000, 40.0)));
    group.bench_function("range_image_10M_beams", |b| b.iter(|| range_image_variance(&hostile)));
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
