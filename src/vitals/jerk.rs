//! Jerk along z, ȧ_z (§III-B): is the robot being shaken (rough terrain, bumps, near-topples)?

use super::{Context, Curve, ParamKind, ParamSpec, Source, Stage, Vital, finite};
use crate::inputs::{Input, Ticks};

/// Jerk: the rate of change of the IMU's mean z acceleration between ticks.
pub struct Jerk;

const PARAMS: &[ParamSpec] = &[
    ParamSpec {
        key: "imu_window_s",
        stage: Stage::Signal,
        kind: ParamKind::Real,
        default: 1.0,
        source: Source::Tool {
            reason: "§III-B smooths with a rolling mean and downsamples to one reading per second but gives no window; one second matches that reading",
        },
        unit: "s",
        help: "ā(k) is the mean of linear_acceleration.z over (t_k − window, t_k] (§III-B: one sample per second)",
        min: 0.001,
        max: 60.0,
    },
    ParamSpec {
        key: "sigma1",
        stage: Stage::Probability,
        kind: ParamKind::Real,
        default: 0.4,
        source: Source::Paper { section: "§III-B", equation: Some("(2)") },
        unit: "",
        help: "σ₁: P = 1 − exp(−e²/(2σ₂²)) / (√(2π)·σ₁), clamped to [0, 1] (§III-B)",
        min: 0.001,
        max: 100.0,
    },
    ParamSpec {
        key: "sigma2",
        stage: Stage::Probability,
        kind: ParamKind::Real,
        default: -0.9,
        source: Source::Paper { section: "§III-B", equation: Some("(2)") },
        unit: "m/s³",
        help: "σ₂: the width of the Gaussian (only σ₂² matters) (§III-B)",
        min: -100.0,
        max: 100.0,
    },
];

impl Vital for Jerk {
    fn id(&self) -> &'static str {
        "jerk"
    }
    fn name(&self) -> &'static str {
        "jerk ȧ_z"
    }
    fn inputs(&self) -> &'static [Input] {
        &[Input::Imu]
    }
    fn params(&self) -> &'static [ParamSpec] {
        PARAMS
    }
    fn curve(&self) -> Curve {
        Curve::Gaussian { sigma1: "sigma1", sigma2: "sigma2" }
    }
    fn fit_min_gap(&self) -> f64 {
        0.2
    }

    fn signal_from(&self, ctx: &Context<'_>, ticks: &Ticks, from: usize) -> Vec<Option<f64>> {
        let window_ns = (ctx.param("imu_window_s").max(1e-9) * 1e9) as u64;
        let imu = &ticks.imu_accel_z;
        // The signal at `from` reads the mean at `from − 1`; the running sum is taken afresh at
        // every RESUM-th tick, so the means from the last such tick on are the whole series'.
        let first = from.saturating_sub(1);
        let base = first - first % RESUM;
        // Two pointers over the IMU samples, which are in log-time order: `hi` is one past the
        // last sample at or before t_k, `lo` the first after t_k − window. At `base` they are
        // found by bisection, which lands where walking from tick 0 would.
        let (mut lo, mut hi, mut sum) = (0usize, 0usize, 0.0f64);
        if base > 0 {
            let t = ticks.time_ns(base);
            hi = imu.partition_point(|s| s.0 <= t);
            let from_ns = t.saturating_sub(window_ns);
            lo = imu.partition_point(|s| s.0 <= from_ns).min(hi);
        }
        let mean: Vec<Option<f64>> = (base..ticks.len())
            .map(|k| {
                let t = ticks.time_ns(k);
                while hi < imu.len() && imu[hi].0 <= t {
                    sum += imu[hi].1;
                    hi += 1;
                }
                let from_ns = t.saturating_sub(window_ns);
                while lo < hi && imu[lo].0 <= from_ns {
                    sum -= imu[lo].1;
                    lo += 1;
                }
                // Rounding in a running sum builds up over an hour of samples: sum afresh now
                // and then (and so a computation from any tick on agrees with one from 0).
                if k % RESUM == 0 {
                    sum = imu[lo..hi].iter().map(|s| s.1).sum();
                }
                if hi == 0 {
                    None
                } else if hi > lo {
                    Some(sum / (hi - lo) as f64)
                } else {
                    Some(imu[hi - 1].1)
                }
            })
            .collect();
        let at = |k: usize| mean[k - base];
        (from..ticks.len()).map(|k| finite((at(k)? - at(k.checked_sub(1)?)?) / ctx.dt_s)).collect()
    }

    fn event_from(
        &self,
        _ctx: &Context<'_>,
        signal: &[Option<f64>],
        earlier: &[Option<f64>],
    ) -> Vec<Option<f64>> {
        super::event_is_signal(signal, earlier)
    }
}

/// The IMU window's running sum is taken afresh every this many ticks (see
/// [`Jerk::signal_from`](super::Vital::signal_from)).
const RESUM: usize = 32;

#[cfg(test)]
mod tests {
    use crate::vitals::gaussian;

    #[test]
    fn at_the_papers_constants_p_of_half_is_about_0_15_not_close_to_one() {
        let p = gaussian(0.5, 0.4, -0.9);
        assert!((p - 0.1447).abs() < 1e-3, "{p}");
        // At rest the curve nearly touches zero: 1 − 1/(√(2π)·0.4) ≈ 0.0026.
        assert!((gaussian(0.0, 0.4, -0.9) - 0.002_644).abs() < 1e-5);
        assert!(gaussian(3.0, 0.4, -0.9) > 0.99);
    }
}
