//! How `fit` sets a vital's event-stage thresholds from the vital's own nominal signal: the
//! declarations a vital returns from [`super::Vital::fit_thresholds`], read by `fit` with no
//! knowledge of which vital it is.

use super::Global;

/// Which setting a threshold is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ThresholdKey {
    /// One of the vital's own [`super::Stage::Event`] parameters.
    Param(&'static str),
    /// A robot setting the vital's event stage reads (see [`super::Vital::globals`]).
    Robot(Global),
}

/// What the signal is turned into before its quantile is taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SignalView {
    /// The signal as it is.
    Value,
    /// |signal| (a drift rate, whichever its sign).
    Magnitude,
    /// −signal (a distance to the goal that shrinks: the approach speed).
    Negated,
}

/// Which ticks of the viewed signal take part.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TickFilter {
    /// Every tick with a signal.
    All,
    /// Ticks whose viewed signal is above this (e.g. 0: approaching ticks only).
    Above(f64),
    /// Ticks whose viewed signal is above the threshold's own value in the base profile (e.g.
    /// moving ticks: faster than the base's stall speed).
    AboveBase,
}

/// One threshold and how it follows from the nominal signal: value = `factor` × the
/// `quantile` of the viewed, filtered signal over every nominal tick, rounded to 4 digits and
/// clamped to the parameter's range; never below `floor` (nor below the base's value where
/// `floor_at_base`, when the base is the sensor's noise floor).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Threshold {
    /// The setting it moves.
    pub key: ThresholdKey,
    /// The signal's view.
    pub view: SignalView,
    /// The ticks taken.
    pub ticks: TickFilter,
    /// What the distribution is, for the header and the report (`nominal speed`).
    pub distribution: &'static str,
    /// Its quantile, 0–1.
    pub quantile: f64,
    /// The multiplier of that quantile: above 1 for a limit normal operation must stay below
    /// (a margin), below 1 for one it must stay above, 1 for a typical value.
    pub factor: f64,
    /// The least value, in the threshold's unit.
    pub floor: f64,
    /// Never below the base profile's value.
    pub floor_at_base: bool,
}
