//! Experiments after the paper's (levels of one degradation × trials, so that T_comp and the
//! health can be compared across levels) and the shipped sample recordings, each recording
//! with its ground truth beside it (`<stem>.faults.yaml`, [`super::write_fault_windows`]).

use std::io::Write as _;
use std::path::Path;

use super::{Condition, Scenario, SimConfig, SimError, SimReport, Window, simulate, write_fault_windows};

/// The `laser-noise` levels: σ per metre of range ([`SimConfig::noise_scale_m`]).
pub const NOISE_LEVELS: [f64; 4] = [0.0, 0.075, 0.15, 0.225];

/// One level of an experiment: its directory name and what it simulates.
#[derive(Debug, Clone, PartialEq)]
pub struct Level {
    /// Directory name, e.g. `terrain_0.30`.
    pub name: String,
    /// The configuration of its trials (before the trial's seed is set).
    pub config: SimConfig,
}

/// The degradation an experiment varies: the first of uneven terrain, laser noise, high
/// friction, stuck and away-from-goal in the scenario; uneven terrain (the paper's Exp II)
/// when it has none.
pub fn varied_condition(scenario: &Scenario) -> Condition {
    [
        Condition::UnevenTerrain,
        Condition::LaserNoise,
        Condition::HighFriction,
        Condition::Stuck,
        Condition::AwayFromGoal,
    ]
    .into_iter()
    .find(|c| scenario.has(*c))
    .unwrap_or(Condition::UnevenTerrain)
}

/// The levels of an experiment on `base`: four intensities of [`varied_condition`], the first
/// of them none at all, the other settings as in `base`.
pub fn levels(base: &SimConfig) -> Vec<Level> {
    let condition = varied_condition(&base.scenario);
    let scenario = base.scenario.clone().with(condition);
    let with = |f: &dyn Fn(&mut SimConfig)| {
        let mut c = SimConfig { scenario: scenario.clone(), ..base.clone() };
        f(&mut c);
        c
    };
    match condition {
        Condition::LaserNoise => NOISE_LEVELS
            .map(|n| Level { name: format!("noise_{n:.3}"), config: with(&|c| c.noise_scale_m = n) })
            .to_vec(),
        Condition::HighFriction => [0.0, 0.25, 0.5, 0.75]
            .map(|s| Level { name: format!("slip_{s:.2}"), config: with(&|c| c.slip = s) })
            .to_vec(),
        Condition::Stuck => [0.0, 5.0, 10.0, 15.0]
            .map(|d| {
                let start = base.stuck_window.start_s;
                Level {
                    name: format!("stuck_{d:.0}s"),
                    config: with(&|c| c.stuck_window = Window::new(start, start + d)),
                }
            })
            .to_vec(),
        Condition::AwayFromGoal => [0.0, 5.0, 10.0, 15.0]
            .map(|d| {
                let start = base.away_window.start_s;
                Level {
                    name: format!("away_{d:.0}s"),
                    config: with(&|c| c.away_window = Window::new(start, start + d)),
                }
            })
            .to_vec(),
        _ => [0.0, 0.15, 0.3, 0.45]
            .map(|s| Level { name: format!("terrain_{s:.2}"), config: with(&|c| c.terrain_share = s) })
            .to_vec(),
    }
}

/// One trial of an experiment.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialReport {
    /// The level's name.
    pub level: String,
    /// Trial number, from 1.
    pub trial: usize,
    /// What the simulation wrote.
    pub report: SimReport,
}

/// Writes `trials` recordings per level of [`levels`]`(base)` as `dir/<level>/trial_<k>.mcap`,
/// each with its fault-window file, and `dir/experiment.csv` listing them. Every trial of
/// every level has a seed of its own (`base.seed` + level index × `trials` + k − 1), so that
/// the levels are independent samples: with one seed per trial across the levels, the trials
/// of one level would share their noise, speed and (for uneven terrain) nested patches with
/// those of the next, and a trend across levels would be partly built in.
pub fn experiment(base: &SimConfig, dir: &Path, trials: usize) -> Result<Vec<TrialReport>, SimError> {
    if trials == 0 {
        return Err(SimError::Config("an experiment needs at least one trial".into()));
    }
    let io = |path: &Path| {
        let path = path.to_owned();
        move |source| SimError::Io { path, source }
    };
    let mut out = Vec::new();
    for (index, level) in levels(base).into_iter().enumerate() {
        let level_dir = dir.join(&level.name);
        std::fs::create_dir_all(&level_dir).map_err(io(&level_dir))?;
        for trial in 1..=trials {
            let seed = base.seed.wrapping_add((index * trials + trial - 1) as u64);
            let config = SimConfig { seed, ..level.config.clone() };
            let report = simulate(&config, &level_dir.join(format!("trial_{trial}.mcap")))?;
            write_fault_windows(&report)?;
            out.push(TrialReport { level: level.name.clone(), trial, report });
        }
    }
    let csv_path = dir.join("experiment.csv");
    let mut csv = String::from("level,trial,seed,file,duration_s,goal_reached_s\n");
    for t in &out {
        let file = t.report.path.strip_prefix(dir).unwrap_or(&t.report.path);
        let reached = t.report.goal_reached_s.map(|s| format!("{s:.2}")).unwrap_or_default();
        csv.push_str(&format!(
            "{},{},{},{},{:.2},{reached}\n",
            t.level,
            t.trial,
            t.report.seed,
            file.display(),
            t.report.duration_s
        ));
    }
    std::fs::File::create(&csv_path).and_then(|mut f| f.write_all(csv.as_bytes())).map_err(io(&csv_path))?;
    Ok(out)
}

/// The shipped sample recordings: file stem and configuration.
pub fn sample_configs() -> Vec<(&'static str, SimConfig)> {
    let of = |c: Condition| SimConfig::for_scenario(Scenario::of(&[c]));
    vec![
        ("nominal", SimConfig::default()),
        ("laser_noise", of(Condition::LaserNoise)),
        ("uneven_terrain", SimConfig { terrain_share: 0.3, ..of(Condition::UnevenTerrain) }),
        ("high_friction", of(Condition::HighFriction)),
        ("stuck", of(Condition::Stuck)),
    ]
}

/// Writes the sample recordings of [`sample_configs`] into `dir` as `<stem>.mcap`, each with
/// its fault-window file.
pub fn sample_data(dir: &Path) -> Result<Vec<SimReport>, SimError> {
    std::fs::create_dir_all(dir).map_err(|source| SimError::Io { path: dir.to_owned(), source })?;
    sample_configs()
        .into_iter()
        .map(|(stem, config)| {
            let report = simulate(&config, &dir.join(format!("{stem}.mcap")))?;
            write_fault_windows(&report)?;
            Ok(report)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levels_vary_the_first_degradation_and_start_from_none() {
        let base = SimConfig::for_scenario("laser-noise,stuck".parse().unwrap_or_default());
        let l = levels(&base);
        assert_eq!(l.len(), 4);
        assert_eq!(l[0].config.noise_scale_m, 0.0);
        assert_eq!(l[3].name, format!("noise_{:.3}", NOISE_LEVELS[3]));
        let nominal = levels(&SimConfig::default());
        assert!(nominal[2].config.scenario.has(Condition::UnevenTerrain));
        assert_eq!(nominal[2].config.terrain_share, 0.3);
    }
}
