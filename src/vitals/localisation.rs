//! Localisation drift δ̇_loc (§III-C): are the raw and the fused odometry drifting apart, as when
//! the wheels slip?

use super::{
    Context, Curve, ParamKind, ParamSpec, SignalView, Source, Stage, Threshold, ThresholdKey, TickFilter,
    Vital, finite, run_length_from,
};
use crate::inputs::{Input, Ticks};

/// Localisation: the rate of change of the distance between raw and fused positions.
pub struct Localisation;

const PARAMS: &[ParamSpec] = &[
    ParamSpec {
        key: "drift_rate_threshold_m_per_s",
        stage: Stage::Event,
        kind: ParamKind::Real,
        default: 0.01,
        source: Source::Tool {
            reason: "§III-C counts ticks where |δ̇_loc| is non-zero; 0.01 m/s is a noise floor below which an EKF's jitter is not drift",
        },
        unit: "m/s",
        help: "the event counts the seconds |signal| stays above this (§III-C)",
        min: 0.0,
        max: 10.0,
    },
    ParamSpec {
        key: "gain_per_s",
        stage: Stage::Probability,
        kind: ParamKind::Real,
        default: 0.2,
        source: Source::Paper { section: "§III-C", equation: Some("(3)") },
        unit: "1/s",
        help: "P = min(gain · e, 1): five seconds of drift is certain suffering (§III-C)",
        min: 0.0,
        max: 100.0,
    },
];

/// `fit` puts the drift-rate threshold half again above the 99th percentile of the nominal
/// |drift rate|: the odometry of normal driving disagrees by that much without slipping. Never
/// below the base's value, the paper's noise floor of the two odometries.
const THRESHOLDS: &[Threshold] = &[Threshold {
    key: ThresholdKey::Param("drift_rate_threshold_m_per_s"),
    view: SignalView::Magnitude,
    ticks: TickFilter::All,
    distribution: "nominal |drift rate|",
    quantile: 0.99,
    factor: 1.5,
    floor: 0.0,
    floor_at_base: true,
}];

impl Vital for Localisation {
    fn id(&self) -> &'static str {
        "localisation"
    }
    fn name(&self) -> &'static str {
        "localisation δ̇_loc"
    }
    fn inputs(&self) -> &'static [Input] {
        &[Input::EkfOdometry, Input::RawOdometry]
    }
    fn params(&self) -> &'static [ParamSpec] {
        PARAMS
    }
    fn curve(&self) -> Curve {
        Curve::Ramp { gain: "gain_per_s" }
    }
    fn fit_min_gap(&self) -> f64 {
        2.5
    }
    fn fit_thresholds(&self) -> &'static [Threshold] {
        THRESHOLDS
    }

    fn signal_from(&self, ctx: &Context<'_>, ticks: &Ticks, from: usize) -> Vec<Option<f64>> {
        let delta = |k: usize| {
            let raw = ticks.raw[k]?;
            Some(ticks.ekf[k]?.distance_to(raw.x, raw.y))
        };
        (from..ticks.len()).map(|k| finite((delta(k)? - delta(k.checked_sub(1)?)?) / ctx.dt_s)).collect()
    }

    fn event_from(
        &self,
        ctx: &Context<'_>,
        signal: &[Option<f64>],
        earlier: &[Option<f64>],
    ) -> Vec<Option<f64>> {
        let threshold = ctx.param("drift_rate_threshold_m_per_s");
        run_length_from(signal, earlier, ctx.dt_s, |s| s.abs() > threshold)
    }
}
