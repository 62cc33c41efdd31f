//! The shapes of P(suffering | event): what the P stage computes, what the tuning panel draws,
//! and what `fit` solves for.
//!
//! A vital names its [`Curve`] and the keys of the curve's constants among its own
//! [`ParamSpec`](super::ParamSpec)s; the curve knows the rest: P of an event, which side of the
//! event is worse ([`Curve::orient`]), and where P crosses 0.5 ([`Curve::half_point`]). The
//! inverse (the constants that put P = 0.5 at a given event) is the fit's business and lives in
//! `crate::fit::curve`, beside the rounding rules it needs. A vital with a new shape adds a
//! variant here and its arms there; a vital with an existing shape touches neither.

use super::Context;

/// The shape of a vital's P(suffering | event), with the keys of its constants.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Curve {
    /// P = 1 / (1 + exp(−a·e + a·b)), the paper's sigmoid: `b` is the event where P = 0.5, `a`
    /// the steepness (negative: P falls as the event grows, as for goal progress).
    Logistic {
        /// Key of the steepness a.
        a: &'static str,
        /// Key of the half point b.
        b: &'static str,
    },
    /// Jerk's P = 1 − exp(−e²/(2σ₂²)) / (√(2π)·σ₁), clamped to [0, 1]: symmetric in e, its
    /// floor P(0) set by σ₁, its width by σ₂ (only σ₂² matters).
    Gaussian {
        /// Key of σ₁.
        sigma1: &'static str,
        /// Key of σ₂.
        sigma2: &'static str,
    },
    /// P = min(gain·e, 1), clamped at 0: localisation's ramp.
    Ramp {
        /// Key of the gain, 1/(event unit).
        gain: &'static str,
    },
}

/// The paper's logistic P(suffering | e) = 1 / (1 + exp(−a·e + a·b)): `b` is the event value
/// where P = 0.5, `a` the steepness (negative: P falls as the event grows).
pub fn logistic(e: f64, a: f64, b: f64) -> f64 {
    1.0 / (1.0 + (-a * e + a * b).exp())
}

/// Jerk's P(suffering | e) = 1 − exp(−e²/(2σ₂²)) / (√(2π)·σ₁), clamped to [0, 1]; a NaN (σ₂ =
/// 0 at e = 0) reads as certain suffering.
pub fn gaussian(e: f64, sigma1: f64, sigma2: f64) -> f64 {
    let g = (-e * e / (2.0 * sigma2 * sigma2)).exp() / ((2.0 * std::f64::consts::PI).sqrt() * sigma1);
    let p = 1.0 - g;
    if p.is_nan() { 1.0 } else { p.clamp(0.0, 1.0) }
}

/// A [`Curve`] with its constants read from a [`Context`]: P of a series of events without a
/// lookup of the constants by key for each event.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Resolved {
    /// [`logistic`] with steepness a and half point b.
    Logistic(f64, f64),
    /// [`gaussian`] with σ₁ and σ₂.
    Gaussian(f64, f64),
    /// The ramp with its gain.
    Ramp(f64),
}

impl Resolved {
    /// P(suffering | `e`).
    pub fn p(self, e: f64) -> f64 {
        match self {
            Self::Logistic(a, b) => logistic(e, a, b),
            Self::Gaussian(sigma1, sigma2) => gaussian(e, sigma1, sigma2),
            Self::Ramp(gain) => (gain * e).clamp(0.0, 1.0),
        }
    }
}

impl Curve {
    /// P(suffering | `e`) under the constants in `ctx`.
    pub fn p(self, ctx: &Context<'_>, e: f64) -> f64 {
        self.resolve(ctx).p(e)
    }

    /// The curve with its constants read from `ctx`, for many events.
    pub fn resolve(self, ctx: &Context<'_>) -> Resolved {
        match self {
            Self::Logistic { a, b } => Resolved::Logistic(ctx.param(a), ctx.param(b)),
            Self::Gaussian { sigma1, sigma2 } => Resolved::Gaussian(ctx.param(sigma1), ctx.param(sigma2)),
            Self::Ramp { gain } => Resolved::Ramp(ctx.param(gain)),
        }
    }

    /// Whether P falls as the event grows under these constants (a logistic with a < 0): then
    /// a *lower* event is worse.
    pub fn falling(self, ctx: &Context<'_>) -> bool {
        matches!(self, Self::Logistic { a, .. } if ctx.param(a) < 0.0)
    }

    /// The event turned so that larger is worse: −e for a falling logistic, |e| for the
    /// symmetric Gaussian, e otherwise. `fit` works on oriented events.
    pub fn orient(self, ctx: &Context<'_>, e: f64) -> f64 {
        match self {
            _ if self.falling(ctx) => -e,
            Self::Gaussian { .. } => e.abs(),
            _ => e,
        }
    }

    /// The event at oriented value `x`, on the worse side (the inverse of [`Curve::orient`]
    /// where it has one; the positive side for the Gaussian).
    pub fn event_at(self, ctx: &Context<'_>, x: f64) -> f64 {
        if self.falling(ctx) { -x } else { x }
    }

    /// The oriented event at which P = 0.5 (the smallest such, for the ramp); `None` where P
    /// never reaches 0.5 on the worse side.
    pub fn half_point(self, ctx: &Context<'_>) -> Option<f64> {
        let x = match self {
            Self::Logistic { b, .. } => self.orient(ctx, ctx.param(b)),
            Self::Ramp { gain } => 0.5 / ctx.param(gain),
            Self::Gaussian { sigma1, sigma2 } => {
                let c = (2.0 * std::f64::consts::PI).sqrt() * ctx.param(sigma1);
                if c >= 2.0 { 0.0 } else { (2.0 * ctx.param(sigma2).powi(2) * (2.0 / c).ln()).sqrt() }
            }
        };
        x.is_finite().then_some(x)
    }

    /// The keys of the curve's constants, in the order the fit reports them.
    pub fn keys(self) -> Vec<&'static str> {
        match self {
            Self::Logistic { a, b } => vec![a, b],
            Self::Gaussian { sigma1, sigma2 } => vec![sigma1, sigma2],
            Self::Ramp { gain } => vec![gain],
        }
    }
}
