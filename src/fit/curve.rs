//! The per-curve algebra of the fit: the constants of each [`Curve`] that put P = 0.5 at a
//! given oriented event with P at the nominal quantile at or below the target, and the
//! rounding that keeps that true in the saved profile. A vital with a new curve shape adds its
//! arm to [`constants`]; the rest of the fit only sees oriented events and constants.

use super::{Constants, with_constants};
use crate::profile::Profile;
use crate::vitals::{Curve, Vital};

pub(super) fn logit(t: f64) -> f64 {
    ((1.0 - t) / t).ln()
}

/// How [`round4`] rounds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Round {
    Nearest,
    /// Towards a larger magnitude.
    Up,
    /// Towards a smaller magnitude.
    Down,
}

/// Rounds to 4 significant digits: the fit is not more precise than that, and the saved
/// profile stays readable. The direction lets a constant round the way that keeps P(x_q) at or
/// below the target rather than a hair above it.
pub(super) fn round4(x: f64, how: Round) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let digits = 3 - x.abs().log10().floor() as i32;
    let scale = 10f64.powi(digits);
    let m = x.abs() * scale;
    // A value already on 4 digits (0.2 · 10⁴ = 2000.0000000000002) stays on them.
    let m = if (m - m.round()).abs() < 1e-6 {
        m.round()
    } else {
        match how {
            Round::Nearest => m.round(),
            Round::Up => m.ceil(),
            Round::Down => m.floor(),
        }
    };
    (m / scale).copysign(x)
}

pub(super) fn clamp_to_spec(vital: &dyn Vital, key: &str, v: f64) -> f64 {
    match vital.params().iter().find(|s| s.key == key) {
        Some(s) => v.clamp(s.min, s.max),
        None => v,
    }
}

/// The P-stage constants that put P = 0.5 at the oriented event `x_b` with P(x_q) ≤ `t`,
/// rounded to 4 digits (see the module doc for the rule of each form). Each constant rounds in
/// the direction that lowers P, so P(x_q) ≤ `t` holds after rounding and P(x_b) is 0.5 to
/// within the rounding. Where a condition cannot be met inside a constant's allowed range
/// (a 0.5 point at or below x_q), the constant is clamped to it.
pub(super) fn constants(vital: &dyn Vital, base: &Profile, x_b: f64, x_q: f64, t: f64) -> Constants {
    let ctx = base.context(vital, 1.0);
    let p = |k| ctx.param(k);
    let out: Constants = match vital.curve() {
        Curve::Logistic { a: key_a, b: key_b } => {
            let sign = if vital.curve().falling(&ctx) { -1.0 } else { 1.0 };
            // b first, so that a is computed for the 0.5 point actually saved.
            let b = round4(sign * x_b, Round::Nearest);
            let needed = logit(t) / (sign * b - x_q).max(1e-9);
            let a = round4(p(key_a).abs().max(needed), Round::Up);
            vec![(key_a, sign * a), (key_b, b)]
        }
        Curve::Ramp { gain: key } => {
            let mut gain = 0.5 / x_b.max(1e-9);
            if x_q > 0.0 {
                gain = gain.min(t / x_q);
            }
            vec![(key, round4(gain, Round::Down))]
        }
        Curve::Gaussian { sigma1: k1, sigma2: k2 } => {
            let sign = if p(k2) < 0.0 { -1.0 } else { 1.0 };
            let root_two_pi = (2.0 * std::f64::consts::PI).sqrt();
            let sigma1 = p(k1);
            let c = root_two_pi * sigma1;
            // Through the vital itself, so that the check follows its formula exactly.
            let jerk = |e: f64, s1: f64, s2: f64| {
                let p = with_constants(base, vital, &[(k1, s1), (k2, s2)]);
                vital.p_suffering(&p.context(vital, 1.0), e)
            };
            // P(e) = 1 − exp(−e²/(2σ₂²))/c with c = √(2π)·σ₁. Keep σ₁ (the floor) where σ₂ alone
            // meets the target at x_q: P(x_b) = 0.5 ⇔ σ₂² = x_b² / (2·ln(2/c)), for c < 2.
            // A larger |σ₂| and a smaller σ₁ both lower P, hence the rounding directions.
            let keep = (c < 2.0)
                .then(|| round4((x_b * x_b / (2.0 * (2.0 / c).ln())).sqrt(), Round::Up))
                .filter(|s| s.is_finite() && *s > 0.0);
            match keep {
                Some(s2) if jerk(x_q, sigma1, s2) <= t => vec![(k2, sign * s2)],
                _ => {
                    // Both conditions: P(x_q) = t and P(x_b) = 0.5, divided one by the other,
                    // give σ₂² = (x_b² − x_q²) / (2·ln(2(1 − t))); then c = 2·exp(−x_b²/(2σ₂²)).
                    let s2sq = (x_b * x_b - x_q * x_q).max(1e-12) / (2.0 * (2.0 * (1.0 - t)).ln());
                    let c = 2.0 * (-x_b * x_b / (2.0 * s2sq)).exp();
                    vec![
                        (k1, round4(c / root_two_pi, Round::Down)),
                        (k2, sign * round4(s2sq.sqrt(), Round::Up)),
                    ]
                }
            }
        }
    };
    out.into_iter().map(|(k, v)| (k, clamp_to_spec(vital, k, v))).collect()
}
