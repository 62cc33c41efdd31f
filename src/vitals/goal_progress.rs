//! Goal progress ḋ_g (§III-A): is the robot closing on its goal at the speed it should?

use super::{
    Context, Curve, Global, ParamKind, ParamSpec, SignalView, Source, Stage, Threshold, ThresholdKey,
    TickFilter, Vital, finite,
};
use crate::inputs::{Input, Ticks};

/// The matched-filter template over the last ten signals, newest first (§III-A): the response of
/// an ideal approach, ramping up and back down so that one odd tick does not dominate.
pub const TEMPLATE: [f64; 10] = [0.0, -0.625, -1.25, -1.875, -2.5, -2.0, -1.5, -1.0, -0.5, 0.0];

/// Goal progress: the rate of change of the planar distance to the goal, matched-filtered.
pub struct GoalProgress;

const PARAMS: &[ParamSpec] = &[
    ParamSpec {
        key: "lag_ticks",
        stage: Stage::Signal,
        kind: ParamKind::Integer,
        default: 3.0,
        source: Source::AuthorsCode { file: "DataAnalysis/RV_SimExp.ipynb (`diff(periods=3)`)" },
        unit: "ticks",
        help: "L: the signal is (d(k) − d(k−L)) / (L·Δ) (§III-A)",
        min: 1.0,
        max: 100.0,
    },
    ParamSpec {
        key: "normalise",
        stage: Stage::Event,
        kind: ParamKind::Flag,
        default: 1.0,
        source: Source::Tool {
            reason: "§III-A puts d_event in [−1, 1] and its ±0.3 thresholds on that scale; neither of the authors' code paths normalises",
        },
        unit: "",
        help: "divide the filter response by that of an ideal approach at robot.nominal_speed and clamp to [−1, 1]",
        min: 0.0,
        max: 1.0,
    },
    ParamSpec {
        key: "a",
        stage: Stage::Probability,
        kind: ParamKind::Real,
        default: -6.0,
        source: Source::Paper { section: "§III-A", equation: Some("(1)") },
        unit: "",
        help: "sigmoid steepness (§III-A); negative: good progress means low P",
        min: -100.0,
        max: 100.0,
    },
    ParamSpec {
        key: "b",
        stage: Stage::Probability,
        kind: ParamKind::Real,
        default: -0.15,
        source: Source::Paper { section: "§III-A", equation: Some("(1)") },
        unit: "",
        help: "event at which P = 0.5 (§III-A)",
        min: -100.0,
        max: 100.0,
    },
];

/// `fit` sets the normalising speed to the median approach speed of the nominal runs (−signal
/// over the ticks where the distance to the goal shrinks), so that a normal approach reads
/// near −1 on any robot, whatever its speed.
const THRESHOLDS: &[Threshold] = &[Threshold {
    key: ThresholdKey::Robot(Global::NominalSpeed),
    view: SignalView::Negated,
    ticks: TickFilter::Above(0.0),
    distribution: "nominal approach speed",
    quantile: 0.5,
    factor: 1.0,
    floor: 0.0,
    floor_at_base: false,
}];

impl Vital for GoalProgress {
    fn id(&self) -> &'static str {
        "goal_progress"
    }
    fn name(&self) -> &'static str {
        "goal progress ḋ_g"
    }
    fn inputs(&self) -> &'static [Input] {
        &[Input::EkfOdometry, Input::Goal]
    }
    fn params(&self) -> &'static [ParamSpec] {
        PARAMS
    }
    fn curve(&self) -> Curve {
        Curve::Logistic { a: "a", b: "b" }
    }
    fn globals(&self) -> &'static [(Stage, Global)] {
        &[(Stage::Event, Global::NominalSpeed)]
    }
    fn fit_thresholds(&self) -> &'static [Threshold] {
        THRESHOLDS
    }

    fn signal_from(&self, ctx: &Context<'_>, ticks: &Ticks, from: usize) -> Vec<Option<f64>> {
        let lag = ctx.param("lag_ticks").max(1.0) as usize;
        let distance = |k: usize| {
            let pose = ticks.ekf[k]?;
            let [gx, gy] = ticks.goal[k]?;
            Some(pose.distance_to(gx, gy))
        };
        (from..ticks.len())
            .map(|k| {
                let now = distance(k)?;
                // The lag starts no earlier than the current goal: across a new goal the
                // distance jumps, and a difference over the change would measure the jump (or
                // read the last metres towards the old goal as receding from the new one). So
                // the span shrinks to the ticks since the change, and on the change's own tick
                // there is nothing to difference yet.
                let span = (1..=lag).take_while(|&j| k >= j && ticks.goal[k - j] == ticks.goal[k]).last()?;
                let before = distance(k - span)?;
                finite((now - before) / (span as f64 * ctx.dt_s))
            })
            .collect()
    }

    fn event_from(
        &self,
        ctx: &Context<'_>,
        signal: &[Option<f64>],
        earlier: &[Option<f64>],
    ) -> Vec<Option<f64>> {
        let normalise = ctx.flag("normalise");
        let full: f64 = TEMPLATE.iter().sum();
        (earlier.len().min(signal.len())..signal.len())
            .map(|k| {
                // The filter weighs only the taps it has: a signal from before a goal change
                // measured progress towards the goal driven to then and is honest; the tick of
                // the change itself, and the ticks before the recording, have none. Scaling by
                // the weight present keeps an ideal approach at the same response however many
                // taps there are, so the vital is defined from the second tick of every goal.
                let (mut response, mut weight) = (0.0, 0.0);
                for (j, h) in TEMPLATE.iter().enumerate() {
                    if let Some(Some(s)) = k.checked_sub(j).map(|i| signal[i]) {
                        response += h * s;
                        weight += h;
                    }
                }
                if weight == 0.0 {
                    return None;
                }
                if normalise {
                    let ideal = -ctx.robot.nominal_speed * weight;
                    finite((response / ideal).clamp(-1.0, 1.0))
                } else {
                    finite(response * full / weight)
                }
            })
            .collect()
    }
}
