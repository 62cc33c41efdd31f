//! Velocity ẋ (§III-D): is the robot stalled, or running away faster than it can drive?

use super::{
    Context, Curve, Global, ParamKind, ParamSpec, SignalView, Source, Stage, Threshold, ThresholdKey,
    TickFilter, Vital, finite, run_length_from,
};
use crate::inputs::{Input, Ticks};

/// Velocity: the planar speed of the fused position between ticks.
pub struct Velocity;

const PARAMS: &[ParamSpec] = &[
    ParamSpec {
        key: "stall_speed_m_per_s",
        stage: Stage::Event,
        kind: ParamKind::Real,
        default: 0.01,
        source: Source::Paper { section: "§III-D", equation: None },
        unit: "m/s",
        help: "the event counts the seconds the speed stays at or below this, or at or above robot.max_speed (§III-D)",
        min: 0.0,
        max: 10.0,
    },
    ParamSpec {
        key: "a",
        stage: Stage::Probability,
        kind: ParamKind::Real,
        default: 1.5,
        source: Source::Paper { section: "§III-D", equation: Some("(4)") },
        unit: "1/s",
        help: "sigmoid steepness (§III-D)",
        min: -100.0,
        max: 100.0,
    },
    ParamSpec {
        key: "b",
        stage: Stage::Probability,
        kind: ParamKind::Real,
        default: 2.5,
        source: Source::Paper { section: "§III-D", equation: Some("(4)") },
        unit: "s",
        help: "seconds stalled at which P = 0.5 (§III-D)",
        min: -1000.0,
        max: 1000.0,
    },
];

/// `fit` sets both speed limits of the event from the nominal speeds. The runaway limit sits a
/// quarter above the 99th percentile (not the largest, so that one odometry jump does not
/// move it), since a robot cruising at its top speed otherwise counts every tick as a runaway.
/// The stall speed is a tenth of the median moving speed (moving: above the base's stall
/// speed): well below normal driving, and never below the base's value, which is the
/// odometry's noise floor at standstill (the paper's 0.01 m/s).
const THRESHOLDS: &[Threshold] = &[
    Threshold {
        key: ThresholdKey::Robot(Global::MaxSpeed),
        view: SignalView::Value,
        ticks: TickFilter::All,
        distribution: "nominal speed",
        quantile: 0.99,
        factor: 1.25,
        floor: 0.0,
        floor_at_base: false,
    },
    Threshold {
        key: ThresholdKey::Param("stall_speed_m_per_s"),
        view: SignalView::Value,
        ticks: TickFilter::AboveBase,
        distribution: "nominal moving speed",
        quantile: 0.5,
        factor: 0.1,
        floor: 0.0,
        floor_at_base: true,
    },
];

impl Vital for Velocity {
    fn id(&self) -> &'static str {
        "velocity"
    }
    fn name(&self) -> &'static str {
        "velocity ẋ"
    }
    fn inputs(&self) -> &'static [Input] {
        &[Input::EkfOdometry]
    }
    fn params(&self) -> &'static [ParamSpec] {
        PARAMS
    }
    fn curve(&self) -> Curve {
        Curve::Logistic { a: "a", b: "b" }
    }
    fn fit_min_gap(&self) -> f64 {
        2.5
    }
    fn fit_thresholds(&self) -> &'static [Threshold] {
        THRESHOLDS
    }
    fn globals(&self) -> &'static [(Stage, Global)] {
        &[(Stage::Event, Global::MaxSpeed)]
    }

    fn signal_from(&self, ctx: &Context<'_>, ticks: &Ticks, from: usize) -> Vec<Option<f64>> {
        (from..ticks.len())
            .map(|k| {
                let now = ticks.ekf[k]?;
                let before = ticks.ekf[k.checked_sub(1)?]?;
                finite(now.distance_to(before.x, before.y) / ctx.dt_s)
            })
            .collect()
    }

    fn event_from(
        &self,
        ctx: &Context<'_>,
        signal: &[Option<f64>],
        earlier: &[Option<f64>],
    ) -> Vec<Option<f64>> {
        let stall = ctx.param("stall_speed_m_per_s");
        let max = ctx.robot.max_speed;
        run_length_from(signal, earlier, ctx.dt_s, |v| v <= stall || v >= max)
    }
}
