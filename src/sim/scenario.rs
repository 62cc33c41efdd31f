//! What goes wrong in a simulated run: the adverse conditions (after the paper's Exp I and II)
//! and the time windows they act in.

use std::fmt;
use std::str::FromStr;

/// One adverse condition, or the patrol mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Condition {
    /// Additive Gaussian noise on the laser ranges during a window (Exp I).
    LaserNoise,
    /// Rough floor patches: z-acceleration jolts and a slower drive across them (Exp II).
    UnevenTerrain,
    /// The wheels slip during a window: the raw odometry integrates the commanded wheel speeds
    /// and runs away from the fused estimate, which follows the true, slower motion.
    HighFriction,
    /// The robot is held still during a window, then goes on.
    Stuck,
    /// During a window the robot drives away from its goal (a planner's wrong turn, a detour
    /// round an obstacle that is not there), then turns back to it.
    AwayFromGoal,
    /// Back and forth between start and goal, a new goal message at each turn, for `duration`.
    Patrol,
}

impl Condition {
    /// Every condition, in the order they are named.
    pub const ALL: [Condition; 6] = [
        Self::LaserNoise,
        Self::UnevenTerrain,
        Self::HighFriction,
        Self::Stuck,
        Self::AwayFromGoal,
        Self::Patrol,
    ];

    /// The name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::LaserNoise => "laser-noise",
            Self::UnevenTerrain => "uneven-terrain",
            Self::HighFriction => "high-friction",
            Self::Stuck => "stuck",
            Self::AwayFromGoal => "away-from-goal",
            Self::Patrol => "patrol",
        }
    }
}

/// A scenario: nominal, or a combination of conditions (`laser-noise,uneven-terrain`).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Scenario {
    conditions: Vec<Condition>,
}

impl Scenario {
    /// The nominal run: no adverse condition.
    pub fn nominal() -> Self {
        Self::default()
    }

    /// A scenario of these conditions (duplicates are dropped).
    pub fn of(conditions: &[Condition]) -> Self {
        let mut s = Self::default();
        for c in conditions {
            s = s.with(*c);
        }
        s
    }

    /// This scenario with `condition` added.
    pub fn with(mut self, condition: Condition) -> Self {
        if !self.conditions.contains(&condition) {
            self.conditions.push(condition);
            self.conditions.sort_by_key(|c| Condition::ALL.iter().position(|a| a == c));
        }
        self
    }

    /// Whether `condition` is part of the scenario.
    pub fn has(&self, condition: Condition) -> bool {
        self.conditions.contains(&condition)
    }

    /// The conditions, in [`Condition::ALL`] order.
    pub fn conditions(&self) -> &[Condition] {
        &self.conditions
    }
}

impl fmt::Display for Scenario {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.conditions.is_empty() {
            return f.write_str("nominal");
        }
        let names: Vec<&str> = self.conditions.iter().map(|c| c.name()).collect();
        f.write_str(&names.join(","))
    }
}

/// Why a scenario name was not understood.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "unknown scenario `{0}` (nominal, laser-noise, uneven-terrain, high-friction, stuck, away-from-goal, patrol, or a comma-separated combination)"
)]
pub struct UnknownScenario(pub String);

impl FromStr for Scenario {
    type Err = UnknownScenario;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let mut scenario = Self::nominal();
        for part in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            let part_norm = part.to_ascii_lowercase().replace('_', "-");
            if part_norm == "nominal" {
                continue;
            }
            let c = Condition::ALL
                .into_iter()
                .find(|c| c.name() == part_norm)
                .ok_or_else(|| UnknownScenario(part.to_owned()))?;
            scenario = scenario.with(c);
        }
        Ok(scenario)
    }
}

/// A time window [start, end), seconds from the start of the recording.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Window {
    /// Start, seconds.
    pub start_s: f64,
    /// End (exclusive), seconds.
    pub end_s: f64,
}

impl Window {
    /// The window [`start_s`, `end_s`).
    pub const fn new(start_s: f64, end_s: f64) -> Self {
        Self { start_s, end_s }
    }

    /// Whether `t_s` lies in the window.
    pub fn contains(&self, t_s: f64) -> bool {
        t_s >= self.start_s && t_s < self.end_s
    }

    /// Its length, seconds.
    pub fn length_s(&self) -> f64 {
        self.end_s - self.start_s
    }
}

impl fmt::Display for Window {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.start_s, self.end_s)
    }
}

/// Why a window was not understood.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("bad window `{0}`: expected START:END in seconds with 0 ≤ START ≤ END, e.g. 7:14")]
pub struct BadWindow(pub String);

impl FromStr for Window {
    type Err = BadWindow;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || BadWindow(s.to_owned());
        let (a, b) = s.split_once(':').ok_or_else(bad)?;
        let (start_s, end_s): (f64, f64) =
            (a.trim().parse().map_err(|_| bad())?, b.trim().parse().map_err(|_| bad())?);
        if !(start_s.is_finite() && end_s.is_finite() && 0.0 <= start_s && start_s <= end_s) {
            return Err(bad());
        }
        Ok(Self { start_s, end_s })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scenarios_parse_in_any_order_and_print_canonically() {
        let s: Scenario = "uneven_terrain, laser-noise".parse().unwrap();
        assert!(s.has(Condition::LaserNoise) && s.has(Condition::UnevenTerrain) && !s.has(Condition::Stuck));
        assert_eq!(s.to_string(), "laser-noise,uneven-terrain");
        assert_eq!("nominal".parse::<Scenario>().unwrap(), Scenario::nominal());
        assert_eq!(Scenario::nominal().to_string(), "nominal");
        assert!("mud".parse::<Scenario>().is_err());
    }

    #[test]
    fn windows_parse_and_refuse_reversed_bounds() {
        assert_eq!("7:14".parse::<Window>().unwrap(), Window::new(7.0, 14.0));
        assert!("14:7".parse::<Window>().is_err());
        assert!("7".parse::<Window>().is_err());
        assert!("-1:3".parse::<Window>().is_err());
        assert!(Window::new(7.0, 14.0).contains(7.0) && !Window::new(7.0, 14.0).contains(14.0));
    }
}
