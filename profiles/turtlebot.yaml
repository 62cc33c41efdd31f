# ROBOTIS TurtleBot3 Burger on ROS 2 nav2 (robot_localization fusing wheel odometry and IMU),
# fitted to the simulated Burger (`robot-vitals simulate --robot turtlebot`) by
# scripts/fit_turtlebot.sh, which reruns every step, as §III-F of the paper moves the framework
# to another robot: the event thresholds first, then the P(suffering) constants:
#   robot-vitals fit fit/patrol <level-0 dirs> --degraded <the other levels' dirs>
#     --base scripts/fit_turtlebot.base.yaml --name "TurtleBot3 Burger"
#   Fitted on seeds 1000–1319 (four experiments: laser noise, uneven terrain, high friction,
#   stuck; four levels × 5 trials, the first level nominal) and 3 nominal patrols of 600 s (seeds
#   1501–1503); held out: the same on seeds 2000–2319 and 2501–2503, and a mixed experiment (laser
#   noise on 0–45 % rough floor, seeds 2400–2419).
# By hand after the fit: goal_progress a and b back to the paper's (their comments say why), and
# health.alarm chosen by `fit --alarm-only` (scripts/alarm_table.sh ... turtlebot; benches/README.md).
# Held-out figures of the fit itself, before those two changes (docs/vitals.md, "TurtleBot3 Burger", has them beside
# the base profile's):
#   health detects 27/84 fault windows; ρ(average health, T_comp) -0.87 (p 4e-26);
#   laser noise: health 0/15, laser_noise 15/15, ρ -0.56 (p 0.01);
#   uneven terrain: health 2/39, jerk 39/39, ρ -0.95 (p 9e-11);
#   high friction: health 15/15, localisation 15/15, ρ -0.69 (p 0.0009);
#   stuck: health 10/15, velocity 15/15, ρ -0.92 (p 9e-09);
#   laser_noise per noise level (σ = scale·r): 0.075: 5/5, 0.150: 5/5, 0.225: 5/5;
#   false alarms per hour on 0.71 h of nominal runs: health 0.0;
#     P > 0.5 of goal_progress 47.6, jerk 0.0, localisation 0.0, velocity 0.0, laser_noise 0.0.
#
# Fitted by robot-vitals 0.1.0 `fit` at 2026-12-19T20:13:26Z from scripts/fit_turtlebot.base.yaml.
# Nominal runs (23): fit/patrol/patrol_1.mcap, fit/patrol/patrol_2.mcap, fit/patrol/patrol_3.mcap, fit/noise/noise_0.000/trial_1.mcap, fit/noise/noise_0.000/trial_2.mcap, fit/noise/noise_0.000/trial_3.mcap, fit/noise/noise_0.000/trial_4.mcap, fit/noise/noise_0.000/trial_5.mcap, … and 15 more
# Degraded runs (60, 60 with fault windows): fit/noise/noise_0.075/trial_1.mcap, fit/noise/noise_0.075/trial_2.mcap, fit/noise/noise_0.075/trial_3.mcap, fit/noise/noise_0.075/trial_4.mcap, fit/noise/noise_0.075/trial_5.mcap, fit/noise/noise_0.150/trial_1.mcap, fit/noise/noise_0.150/trial_2.mcap, fit/noise/noise_0.150/trial_3.mcap, … and 52 more
# Thresholds first, each from its vital's nominal signal: factor × a quantile of its distribution.
# Rule: P ≤ 0.05 at the 95th percentile of each vital's nominal events (larger = worse), P = 0.5 at the 99th percentile x_h + max(0.5 × (x_h − median), min gap); moved where that separates degraded ticks better (balanced accuracy).
# Thresholds moved (old -> new):
#   robot.nominal_speed: 0.22 -> 0.2034  (goal_progress: 1 × the 50th percentile of 2438 nominal approach speed values, 0.2034)
#   vitals.localisation.drift_rate_threshold_m_per_s: 0.005 -> 0.005557  (localisation: 1.5 × the 99th percentile of 2565 nominal |drift rate| values, 0.0037)
#   robot.max_speed: 0.3 -> 0.2602  (velocity: 1.25 × the 99th percentile of 2565 nominal speed values, 0.2082)
#   vitals.velocity.stall_speed_m_per_s: 0.005 -> 0.02029  (velocity: 0.1 × the 50th percentile of 2565 nominal moving speed values, 0.2029)
# Moved (old -> new):
#   vitals.goal_progress.a: -6 -> -37.9  (separation)
#   vitals.goal_progress.b: -0.15 -> 0.285  (separation)
#   vitals.jerk.sigma1: 0.4 -> 0.329  (nominal rule)
#   vitals.jerk.sigma2: -0.6 -> -0.7798  (nominal rule)
#   vitals.laser_noise.a: 5 -> 73.59  (separation)
#   vitals.laser_noise.b: 1 -> 0.7093  (separation)
# Adverse events on the nominal runs: 0 (0 s) with the base, 0 (0 s) fitted.
# Degraded runs with an adverse event during or just after their fault: 27 of 60 with the base, 27 fitted.
robot:
  name: "TurtleBot3 Burger"
  nominal_speed: 0.2034  # m/s; this tool; speed of an unhindered approach: the goal progress vital's ideal
  max_speed: 0.2602  # m/s; this tool; never reached on its own: faster is a runaway (the velocity vital)
topics:
  ekf_odometry: "/odometry/filtered"
  raw_odometry: "/odom"
  imu: "/imu"
  scan: "/scan"
  goal: "/goal_pose"
goal: null
sampling:
  rate_hz: 1  # Hz; default 1, paper §III-B; ticks per second; the vitals are defined on a slow grid (§III)
task:
  goal_tolerance: 0.25  # m; this tool; planar distance to the last goal at which the task counts as done (T_comp)
  abort_after_s: null  # s; default null, paper §V (30 s); the trial ends, not reached, once the robot has stayed within goal_tolerance this long (null: off)
vitals:
  goal_progress:  # goal progress ḋ_g
    enabled: true
    weight: 1
    lag_ticks: 3  # ticks; default 3, authors' code; L: the signal is (d(k) − d(k−L)) / (L·Δ) (§III-A)
    normalise: true  # default true, this tool; divide the filter response by that of an ideal approach at robot.nominal_speed and clamp to [−1, 1]
    a: -6.0  # paper §III-A (1), kept by hand: the fit's separation (a -37.9, b 0.285) raised P above 0.5 at every turn of a patrol (60 alarms an hour on held-out patrols)
    b: -0.15  # paper §III-A (1), kept by hand with a (above)
  jerk:  # jerk ȧ_z
    enabled: true
    weight: 1
    imu_window_s: 1  # s; default 1, this tool; ā(k) is the mean of linear_acceleration.z over (t_k − window, t_k] (§III-B: one sample per second)
    sigma1: 0.329  # default 0.4, paper §III-B (2); σ₁: P = 1 − exp(−e²/(2σ₂²)) / (√(2π)·σ₁), clamped to [0, 1] (§III-B)
    sigma2: -0.7798  # m/s³; default -0.9, paper §III-B (2); σ₂: the width of the Gaussian (only σ₂² matters) (§III-B)
  localisation:  # localisation δ̇_loc
    enabled: true
    weight: 1
    drift_rate_threshold_m_per_s: 0.005557  # m/s; default 0.01, this tool; the event counts the seconds |signal| stays above this (§III-C)
    gain_per_s: 0.2  # 1/s; default 0.2, paper §III-C (3); P = min(gain · e, 1): five seconds of drift is certain suffering (§III-C)
  velocity:  # velocity ẋ
    enabled: true
    weight: 1
    stall_speed_m_per_s: 0.02029  # m/s; default 0.01, paper §III-D; the event counts the seconds the speed stays at or below this, or at or above robot.max_speed (§III-D)
    a: 1.5  # 1/s; default 1.5, paper §III-D (4); sigmoid steepness (§III-D)
    b: 2.5  # s; default 2.5, paper §III-D (4); seconds stalled at which P = 0.5 (§III-D)
  laser_noise:  # laser noise σ_noise (the Cartesian image)
    enabled: true
    weight: 1
    range_image: false  # default true, paper §III-E; here the authors' code's σ of the returns drawn around the robot, which held out better on the Burger than the range image (docs/vitals.md §5); a and b below were fitted for it (scripts/fit_turtlebot.sh)
    image_size_px: 600  # px; default 600, authors' code; the scan is drawn into a square image of this side, the robot at its centre (§III-E)
    px_per_m: 80  # px/m; default 40, authors' code; image scale (§III-E); returns beyond the image edge are not drawn
    a: 73.59  # default 5, paper §III-E; sigmoid steepness (§III-E)
    b: 0.7093  # default 6.914, this tool (for the range image's σ²); σ at which P = 0.5 (§III-E)
health:
  combine: mean  # mean (paper), max, noisy_or
  window: 10  # ticks; default 10, authors' code; W, ticks in the entropy window (§IV; 10 in the authors' notebooks)
  log_base: 10  # default 10, authors' code; base of the entropy's logarithm (10 in the authors' notebooks); not 1
  alarm_below: -1.4  # default -1.4, paper §VI; an adverse event is a run of ticks with health below this (§VI: −1.4)
  alarm_p_above: 0.5  # this tool: the suffering rule's level, a window's mean P(suffering) above it (null: off)
  alarm:  # chosen by `fit --alarm-only` (scripts/alarm_table.sh ... turtlebot): held out in benches/README.md
    rule: persistence  # paper (health below alarm_below), suffering (or alarm_p_above), persistence, cusum
    p_on: 0.6  # persistence: one vital's P above this ...
    ticks: 1  # persistence: ... for this many consecutive ticks
    p_off: 0.36  # persistence: clears once every vital's P is at or below this
    cusum_slack: 0.2  # cusum: κ, taken off each tick's excess of P over its reference
    cusum_threshold: 0.25  # cusum: h, the sum that raises the alarm
    reference:  # cusum: each vital's nominal P (fit --alarm measures it)
      goal_progress: 0.0058
      jerk: 0.0088
      localisation: 0.0001
      velocity: 0.023
      laser_noise: 0.0061
    clear_ticks: 1  # latch: consecutive clear ticks before it clears
    min_duration_s: 0  # latch: once raised, held at least this long
