//! Jerk along z, ȧ_z (§III-B): is the robot being shaken (rough terrain, bumps, near-topples)?

use super::{Context, Curve, ParamKind, ParamSpec, Stage, Vital, finite};
use crate::inputs::{Input, Ticks};

/// Jerk: the rate of change of the IMU's mean z acceleration between ticks.
pub struct Jerk;

const PARAMS: &[ParamSpec] = &[
    ParamSpec {
        key: "imu_window_s",
        stage: Stage::Signal,
        kind: ParamKind::Real,
        paper: 1.0,
        unit: "s",
        help: "ā(k) is the mean of linear_acceleration.z over (t_k − window, t_k] (§III-B: one sample per second)",
        min: 0.001,
        max: 60.0,
    },
    ParamSpec {
        key: "sigma1",
        stage: Stage::Probability,
        kind: ParamKind::Real,
        paper: 0.4,
        unit: "",
        help: "σ₁: P = 1 − exp(−e²/(2σ₂²)) / (√(2π)·σ₁), clamped to [0, 1] (§III-B)",
        min: 0.001,
        max: 100.0,
    },
    ParamSpec {
        key: "sigma2",
        stage: Stage::Probability,
        kind: ParamKind::Real,
        paper: -0.9,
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

    fn signal(&self, ctx: &Context<'_>, ticks: &Ticks) -> Vec<Option<f64>> {
        let window_ns = (ctx.param("imu_window_s").max(1e-9) * 1e9) as u64;
        let imu = &ticks.imu_accel_z;
        // Two pointers over the IMU samples, which are in log-time order: `hi` is one past the
        // last sample at or before t_k, `lo` the first after t_k − window.
        let (mut lo, mut hi, mut sum) = (0usize, 0usize, 0.0f64);
        let mean: Vec<Option<f64>> = (0..ticks.len())
            .map(|k| {
                let t = ticks.time_ns(k);
                while hi < imu.len() && imu[hi].0 <= t {
                    sum += imu[hi].1;
                    hi += 1;
                }
                let from = t.saturating_sub(window_ns);
                while lo < hi && imu[lo].0 <= from {
                    sum -= imu[lo].1;
                    lo += 1;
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
        (0..mean.len()).map(|k| finite((mean[k]? - mean[k.checked_sub(1)?]?) / ctx.dt_s)).collect()
    }

    fn event(&self, _ctx: &Context<'_>, signal: &[Option<f64>]) -> Vec<Option<f64>> {
        signal.to_vec()
    }
}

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
