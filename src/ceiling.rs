//! Whether each vital's P(suffering) can reach its alarm at all, with a recording's sensors and
//! a profile's constants.
//!
//! A vital's P is a fixed curve of its event (§III), and some events are bounded: the laser
//! vital's σ by the scan's beam count (each beam lights at most one pixel of the Cartesian
//! image, and one isolated lit pixel adds a fixed amount to Immerkær's σ, so σ ≤ beams × that),
//! goal progress's normalised event by [−1, 1], the run-length events (velocity, localisation)
//! by 0 below. Where the curve's constants put P = 0.5 outside the event's range, the vital can
//! never alarm (a TurtleBot's 360-beam LDS under the Husky's `laser_noise.b`: σ ≤ 0.858, P ≤
//! 0.33), or alarms on every tick (jerk with σ₁ above 0.798 has P(0) > 0.5). §III-F says the
//! constants are to be moved for another robot; this says which one, and to what.
//!
//! [`for_analysis`] is what `analyze` prints and what the tuning panel should show for its
//! analysis; `inspect`, which analyses nothing, reads the scans' beam count with
//! [`Sensors::of_recording`] and calls [`warnings`].

use std::fmt;

use crate::analysis::Analysis;
use crate::inputs::{Input, InputStatus, Ticks};
use crate::profile::Profile;
use crate::recording::messages::locate_scan;
use crate::recording::{Recording, RecordingError, Scan};
use crate::sampling;
use crate::vitals::{self, Curve, Vital, registry};

/// The P a vital alarms at: its P crossing this is what `evaluate` scores as the vital's own
/// alarm and `fit` separates on ([`crate::evaluate::VITAL_ALARM_P`]).
pub const ALARM_P: f64 = crate::evaluate::VITAL_ALARM_P;

/// Stands for "no bound" on an event: P is evaluated there as at infinity, without the NaN
/// that an infinite event gives a curve (0 · ∞).
const UNBOUNDED: f64 = 1e9;

/// What a recording's sensors allow the events to reach.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Sensors {
    /// The most beams of any scan on the profile's scan topic; `None` without scans.
    pub scan_beams: Option<usize>,
}

impl Sensors {
    /// Of the scans the analysis sampled.
    pub fn of_ticks(ticks: &Ticks) -> Self {
        Self { scan_beams: ticks.scans.iter().map(|s| s.ranges.len()).max() }
    }

    /// Of a recording not analysed: its scan topic under `profile` read whole, each message's
    /// beams counted where it decodes (a message that does not is left out, as the sampler
    /// leaves it out).
    pub fn of_recording(recording: &mut dyn Recording, profile: &Profile) -> Result<Self, RecordingError> {
        let topic = sampling::input_statuses(recording.info(), profile).into_iter().find_map(
            |(input, status)| match (input, status) {
                (Input::Scan, InputStatus::Topic(t)) => Some(t),
                _ => None,
            },
        );
        let Some(topic) = topic else { return Ok(Self::default()) };
        let mut beams: Option<usize> = None;
        recording.read(&[topic.as_str()], &mut |m| {
            if let Some(encoding) = m.topic.wire()
                && let Ok(scan) = locate_scan(encoding, m.data)
            {
                // Four bytes per float32 range.
                let n = scan.ranges.len() / 4;
                beams = Some(beams.map_or(n, |b| b.max(n)));
            }
        })?;
        Ok(Self { scan_beams: beams })
    }
}

/// Which way a vital's alarm is out of reach.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reach {
    /// The largest P the event's range allows is below [`ALARM_P`]: the vital never alarms.
    NeverAlarms,
    /// The smallest P the event's range allows is above [`ALARM_P`]: it alarms on every tick.
    NeverClears,
}

/// One vital whose alarm the profile's constants put out of reach, with the constant to move.
#[derive(Debug, Clone, PartialEq)]
pub struct Unreachable {
    /// The vital's id.
    pub vital: &'static str,
    /// Which way.
    pub reach: Reach,
    /// The largest P possible ([`Reach::NeverAlarms`]) or the smallest ([`Reach::NeverClears`]).
    pub p_bound: f64,
    /// What bounds the event, for a person.
    pub why: String,
    /// The profile key to change, `vitals.<id>.<key>`.
    pub key: String,
    /// Its value now.
    pub value: f64,
    /// The value at which P = [`ALARM_P`] sits on the event's bound (where the bound is a
    /// number): any value beyond it, on the side `fix` says, brings the alarm within reach.
    pub limit: Option<f64>,
    /// What to do, for a person: "≤ 0.858", "> 0".
    pub fix: String,
}

impl fmt::Display for Unreachable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (what, p) = match self.reach {
            Reach::NeverAlarms => ("cannot alarm", "P ≤"),
            Reach::NeverClears => ("alarms on every tick", "P ≥"),
        };
        write!(
            f,
            "{} {what}: {}, so {p} {:.3} (its alarm is P = {ALARM_P}); set {} (now {}) {}",
            self.vital,
            self.why,
            self.p_bound,
            self.key,
            fmt_num(self.value),
            self.fix
        )
    }
}

/// The warnings as `inspect` and `analyze` print them: a heading and one line each, nothing
/// when there are none.
pub fn text(warnings: &[Unreachable]) -> String {
    if warnings.is_empty() {
        return String::new();
    }
    let mut out = String::from("\nwarnings\n");
    for w in warnings {
        out.push_str(&format!("  {w}\n"));
    }
    out
}

/// The warnings for `analysis`: its profile against the scans it sampled. What the tuning panel
/// shows beside the vitals (call it again after each `Analysis::update`: the constants moved).
pub fn for_analysis(analysis: &Analysis) -> Vec<Unreachable> {
    warnings(analysis.profile(), &Sensors::of_ticks(analysis.ticks()))
}

/// σ that one lit pixel with no lit neighbour gives Immerkær's estimator on an image of side
/// `size_px`: the most one beam can add to the laser vital's σ.
pub fn isolated_pixel_sigma(size_px: usize) -> f64 {
    // One beam of range 0 lands on the image's centre pixel, whatever the scale.
    let scan =
        Scan { angle_min: 0.0, angle_increment: 0.0, range_min: 0.0, range_max: 1.0, ranges: vec![0.0] };
    vitals::noise_sigma(&scan, size_px, 1.0)
}

/// The largest σ the laser vital's Cartesian estimator can give a scan of `beams` beams on an
/// image of side `size_px`: every beam an isolated lit pixel.
pub fn laser_sigma_ceiling(beams: usize, size_px: usize) -> f64 {
    beams as f64 * isolated_pixel_sigma(size_px)
}

/// The largest σ² the laser vital's range image estimator can give any scan: every window's
/// response at its largest, 8 grey steps of the full scale.
pub fn range_image_variance_ceiling() -> f64 {
    let sigma = (std::f64::consts::PI / 2.0).sqrt() / 6.0 * 8.0 * vitals::RANGE_IMAGE_GREY_MAX;
    sigma * sigma
}

/// The range an enabled vital's event can take with these sensors under `profile`, and what
/// bounds it; `None` for a vital this module knows nothing of (one added to the registry).
fn event_range(vital: &dyn Vital, profile: &Profile, sensors: &Sensors) -> Option<(f64, f64, String)> {
    let ctx = profile.context(vital, 1.0);
    let range = match vital.id() {
        "goal_progress" if ctx.flag("normalise") => {
            (-1.0, 1.0, "its normalised event lies in [−1, 1]".to_owned())
        }
        "goal_progress" | "jerk" => (-UNBOUNDED, UNBOUNDED, "its event has no bound".to_owned()),
        "velocity" | "localisation" => (0.0, UNBOUNDED, "its event is a run length, ≥ 0 s".to_owned()),
        // The range image's σ² is bounded by the grey scale alone: no window's |I ∗ N| exceeds
        // 8 · 255 (the mask's positive weights sum to 8), whatever the beam count.
        "laser_noise" if ctx.flag("range_image") => {
            let bound = range_image_variance_ceiling();
            (0.0, bound, format!("its σ² of a grey image is at most {}", fmt_num(bound)))
        }
        "laser_noise" => match sensors.scan_beams {
            Some(beams) => {
                let size = ctx.param("image_size_px").clamp(3.0, 10_000.0) as usize;
                let ceiling = laser_sigma_ceiling(beams, size);
                let why = format!(
                    "{beams} beams light at most {beams} pixels of the {size} px image, each adding at most {:.5} to σ: σ ≤ {}",
                    isolated_pixel_sigma(size),
                    fmt_num(ceiling)
                );
                (0.0, ceiling, why)
            }
            None => (0.0, UNBOUNDED, "its σ is ≥ 0".to_owned()),
        },
        _ => return None,
    };
    Some(range)
}

/// The largest laser `b` taken for one on the Cartesian σ's scale (the authors' 1, fitted ones
/// 0.7–1): a clean scan's range-image σ² is 0–6 grey levels², so such a b under the range image
/// alarms on clean scans.
pub const CARTESIAN_B_AT_MOST: f64 = 2.0;

/// A warning for a profile that leaves `vitals.laser_noise.range_image` unset with a `b` on the
/// Cartesian σ's scale: written before the range image became the default (docs/vitals.md §5),
/// it now gets the range image, for which that b sits among a clean scan's σ². `None` when the
/// key is set, the vital is off, or b is on the range image's scale.
pub fn unset_laser_estimator(profile: &Profile) -> Option<String> {
    let settings = profile.vitals.get("laser_noise")?;
    if !settings.enabled || settings.params.contains_key("range_image") {
        return None;
    }
    let vital = vitals::by_id("laser_noise")?;
    let b = profile.param_value(vital, "b");
    (b <= CARTESIAN_B_AT_MOST).then(|| {
        format!(
            "vitals.laser_noise.range_image is not set, so the laser vital is the range image's σ² (the default), \
             but its b = {} is on the scale of the Cartesian image's σ (the authors' 1): a clean scan's σ² is about \
             0–6, so it would alarm on clean scans; set range_image: false to keep the Cartesian σ, or refit b \
             (docs/vitals.md §5)",
            fmt_num(b)
        )
    })
}

/// Every enabled vital of `profile` whose alarm is out of reach with `sensors`.
pub fn warnings(profile: &Profile, sensors: &Sensors) -> Vec<Unreachable> {
    registry()
        .iter()
        .filter(|v| profile.enabled(v.id()))
        .filter_map(|v| check(*v, profile, sensors))
        .collect()
}

fn check(vital: &dyn Vital, profile: &Profile, sensors: &Sensors) -> Option<Unreachable> {
    let (lo, hi, why) = event_range(vital, profile, sensors)?;
    let ctx = profile.context(vital, 1.0);
    let curve = vital.curve();
    // Every curve is monotonic in the event (the Gaussian in |e|), so its extremes over the
    // range lie at the ends, or at 0 for the Gaussian.
    let mut at: Vec<f64> = vec![lo, hi];
    if lo < 0.0 && hi > 0.0 {
        at.push(0.0);
    }
    let ps: Vec<f64> = at.iter().map(|e| curve.p(&ctx, *e)).filter(|p| p.is_finite()).collect();
    let p_max = ps.iter().copied().reduce(f64::max)?;
    let p_min = ps.iter().copied().reduce(f64::min)?;
    let reach = if p_max < ALARM_P {
        Reach::NeverAlarms
    } else if p_min > ALARM_P {
        Reach::NeverClears
    } else {
        return None;
    };
    let p_bound = if reach == Reach::NeverAlarms { p_max } else { p_min };
    let bounded = |e: f64| (e.abs() < UNBOUNDED).then_some(e);
    let (key, limit, fix) = match curve {
        Curve::Logistic { a, b } => {
            let steep = ctx.param(a);
            if steep == 0.0 {
                (a, None, "to a non-zero steepness (P is 0.5 everywhere)".to_owned())
            } else {
                // P rises with the event where a > 0: the worst event is the top of the range.
                let (worst, best) = if steep > 0.0 { (hi, lo) } else { (lo, hi) };
                let (edge, below) = match reach {
                    Reach::NeverAlarms => (worst, steep > 0.0),
                    Reach::NeverClears => (best, steep < 0.0),
                };
                let limit = bounded(edge);
                let side = if below { "≤" } else { "≥" };
                let fix = match limit {
                    Some(l) => format!("{side} {} to bring P = {ALARM_P} within reach", fmt_num(l)),
                    None => format!("{side} the events the robot shows"),
                };
                (b, limit, fix)
            }
        }
        Curve::Ramp { gain } => match (reach, bounded(hi)) {
            (Reach::NeverAlarms, Some(h)) => {
                let limit = ALARM_P / h;
                (gain, Some(limit), format!("≥ {} to bring P = {ALARM_P} within reach", fmt_num(limit)))
            }
            (Reach::NeverAlarms, None) => {
                (gain, None, format!("> 0: P = {ALARM_P} then after {ALARM_P}/gain seconds"))
            }
            (Reach::NeverClears, _) => (gain, None, "to a smaller gain".to_owned()),
        },
        Curve::Gaussian { sigma1, sigma2 } => match reach {
            Reach::NeverClears => {
                // P(0) = 1 − 1/(√(2π)·σ₁) is below 0.5 only while σ₁ < 2/√(2π).
                let limit = 1.0 / ((1.0 - ALARM_P) * (2.0 * std::f64::consts::PI).sqrt());
                (sigma1, Some(limit), format!("< {} so that P(0) < {ALARM_P}", fmt_num(limit)))
            }
            Reach::NeverAlarms => (sigma2, None, "to a narrower width".to_owned()),
        },
    };
    Some(Unreachable {
        vital: vital.id(),
        reach,
        p_bound,
        why,
        key: format!("vitals.{}.{key}", vital.id()),
        value: ctx.param(key),
        limit,
        fix,
    })
}

/// A number as a profile would hold it: four significant digits, no trailing zeros.
fn fmt_num(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let digits = (3 - x.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{x:.digits$}");
    if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_owned() } else { s }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn profile(name: &str) -> Profile {
        Profile::built_in(name).expect("built-in profile")
    }

    fn set(p: &mut Profile, id: &str, key: &str, value: f64) {
        p.set_param(vitals::by_id(id).expect("vital"), key, value);
    }

    fn beams(n: usize) -> Sensors {
        Sensors { scan_beams: Some(n) }
    }

    #[test]
    fn one_isolated_pixel_is_the_masks_weight_over_the_image() {
        // Σ|N| = 16, times the lit grey level 255, times Immerkær's √(π/2)/(6·(W−2)(H−2)).
        let expected = (std::f64::consts::PI / 2.0).sqrt() / (6.0 * 598.0 * 598.0) * 16.0 * 255.0;
        assert!((isolated_pixel_sigma(600) - expected).abs() < 1e-15);
        assert!((laser_sigma_ceiling(360, 600) - 360.0 * expected).abs() < 1e-12);
        assert!((laser_sigma_ceiling(360, 600) - 0.858).abs() < 5e-4);
    }

    #[test]
    fn the_laser_ceiling_bounds_the_estimator_on_any_scan() {
        // Scattered returns (noise at its worst) come close to the bound and never pass it.
        let ranges: Vec<f32> = (0..360).map(|i| 0.3 + ((i * 7919) % 331) as f32 / 100.0).collect();
        let n = ranges.len();
        let scan =
            Scan { angle_min: 0.0, angle_increment: 0.017_453_3, range_min: 0.12, range_max: 3.5, ranges };
        let sigma = vitals::noise_sigma(&scan, 600, 80.0);
        let ceiling = laser_sigma_ceiling(n, 600);
        assert!(sigma <= ceiling + 1e-12 && sigma > 0.8 * ceiling, "{sigma} vs {ceiling}");
    }

    #[test]
    fn the_husky_laser_constants_cannot_alarm_on_360_beams_and_can_on_541() {
        // The Cartesian image with the authors' b = 1.
        let mut p = profile("husky");
        set(&mut p, "laser_noise", "range_image", 0.0);
        set(&mut p, "laser_noise", "b", 1.0);
        let w = warnings(&p, &beams(360));
        assert_eq!(w.len(), 1, "{w:?}");
        let w = &w[0];
        assert_eq!(
            (w.vital, w.reach, w.key.as_str()),
            ("laser_noise", Reach::NeverAlarms, "vitals.laser_noise.b")
        );
        let ceiling = laser_sigma_ceiling(360, 600);
        assert_eq!(w.limit, Some(ceiling));
        // P at the ceiling by the paper's sigmoid with a = 5, b = 1 (§III-E).
        let p_ceiling = 1.0 / (1.0 + (-5.0 * (ceiling - 1.0)).exp());
        assert!((w.p_bound - p_ceiling).abs() < 1e-12 && (w.p_bound - 0.33).abs() < 0.01, "{}", w.p_bound);
        assert!(w.to_string().contains("vitals.laser_noise.b (now 1) ≤ 0.858"), "{w}");
        assert!(warnings(&p, &beams(541)).is_empty());
        // Without scans nothing bounds σ.
        assert!(warnings(&p, &Sensors::default()).is_empty());
        // b at the ceiling is just within reach; a disabled vital is not checked.
        set(&mut p, "laser_noise", "b", ceiling);
        assert!(warnings(&p, &beams(360)).is_empty());
        set(&mut p, "laser_noise", "b", 1.0);
        p.vitals.get_mut("laser_noise").expect("laser settings").enabled = false;
        assert!(warnings(&p, &beams(360)).is_empty());
    }

    #[test]
    fn flattened_curves_of_the_other_vitals_are_named_with_their_constant() {
        let mut p = profile("husky");
        set(&mut p, "localisation", "gain_per_s", 0.0);
        set(&mut p, "jerk", "sigma1", 1.0);
        set(&mut p, "goal_progress", "b", -1.2);
        set(&mut p, "velocity", "a", -1.5);
        set(&mut p, "velocity", "b", -1.0);
        let w = warnings(&p, &beams(541));
        let by = |id: &str| w.iter().find(|u| u.vital == id).unwrap_or_else(|| panic!("{id}: {w:?}"));
        let loc = by("localisation");
        assert_eq!(
            (loc.reach, loc.key.as_str(), loc.p_bound),
            (Reach::NeverAlarms, "vitals.localisation.gain_per_s", 0.0)
        );
        let jerk = by("jerk");
        assert_eq!((jerk.reach, jerk.key.as_str()), (Reach::NeverClears, "vitals.jerk.sigma1"));
        // P(0) = 1 − 1/(√(2π)·1) and the limit 2/√(2π).
        assert!((jerk.p_bound - (1.0 - 1.0 / (2.0 * std::f64::consts::PI).sqrt())).abs() < 1e-12);
        assert!((jerk.limit.expect("σ₁ limit") - 2.0 / (2.0 * std::f64::consts::PI).sqrt()).abs() < 1e-12);
        // Goal progress falls with its event (a < 0): the worst is −1, P(−1) < 0.5 with b < −1.
        let goal = by("goal_progress");
        assert_eq!(
            (goal.reach, goal.key.as_str(), goal.limit),
            (Reach::NeverAlarms, "vitals.goal_progress.b", Some(-1.0))
        );
        assert!(goal.fix.starts_with("≥ -1"), "{}", goal.fix);
        // Velocity with a < 0 and b = −1: P is largest at a zero run, 1/(1 + e^(a·b)) = 1/(1 + e^1.5).
        let vel = by("velocity");
        assert_eq!(
            (vel.reach, vel.key.as_str(), vel.limit),
            (Reach::NeverAlarms, "vitals.velocity.b", Some(0.0))
        );
        assert!((vel.p_bound - 1.0 / (1.0 + 1.5f64.exp())).abs() < 1e-12);
        // The shipped constants on the Husky's laser, and the range image on any beam count:
        // nothing to say; b beyond the grey scale's bound can never alarm.
        assert!(warnings(&profile("husky"), &beams(541)).is_empty());
        let mut image = profile("husky");
        assert!(warnings(&image, &beams(360)).is_empty());
        set(&mut image, "laser_noise", "b", 2.0e5);
        let w = warnings(&image, &beams(360));
        assert_eq!(w.len(), 1, "{w:?}");
        assert_eq!(w[0].limit, Some(range_image_variance_ceiling()));
        // Without normalising, goal progress has no bound.
        set(&mut p, "goal_progress", "normalise", 0.0);
        assert!(!warnings(&p, &beams(541)).iter().any(|u| u.vital == "goal_progress"));
    }

    #[test]
    fn a_profile_without_the_laser_estimator_and_with_a_sigma_b_is_warned_of() {
        let mut p = profile("husky");
        // The shipped profile sets it.
        assert_eq!(unset_laser_estimator(&p), None);
        let laser = p.vitals.get_mut("laser_noise").expect("laser settings");
        laser.params.shift_remove("range_image");
        set(&mut p, "laser_noise", "b", 1.0);
        let w = unset_laser_estimator(&p).expect("a warning");
        assert!(w.contains("range_image: false") && w.contains("b = 1"), "{w}");
        // A b on the range image's scale, or the key set, or the vital off: nothing to say.
        set(&mut p, "laser_noise", "b", 6.914);
        assert_eq!(unset_laser_estimator(&p), None);
        set(&mut p, "laser_noise", "b", 1.0);
        set(&mut p, "laser_noise", "range_image", 0.0);
        assert_eq!(unset_laser_estimator(&p), None);
        p.vitals.get_mut("laser_noise").expect("laser settings").params.shift_remove("range_image");
        p.vitals.get_mut("laser_noise").expect("laser settings").enabled = false;
        assert_eq!(unset_laser_estimator(&p), None);
        // As read from a file written before the key existed.
        let old = crate::profile::BUILT_IN[0]
            .1
            .lines()
            .filter(|l| !l.trim_start().starts_with("range_image:"))
            .map(|l| if l.trim_start().starts_with("b: 6.914") { "    b: 1.0" } else { l })
            .collect::<Vec<_>>()
            .join("\n");
        let old = Profile::from_yaml(&old, std::path::Path::new("old.yaml")).expect("loads");
        assert!(unset_laser_estimator(&old).is_some());
    }

    #[test]
    fn numbers_print_as_a_profile_holds_them() {
        assert_eq!(fmt_num(0.857_9), "0.8579");
        assert_eq!(fmt_num(1.0), "1");
        assert_eq!(fmt_num(-1.0), "-1");
        assert_eq!(fmt_num(0.002_383_2), "0.002383");
        assert_eq!(fmt_num(123.456), "123.5");
    }
}
