# from a bag named drive\nrobot:\n  name: injected.mcap
robot:
  name: "escapes \\ \" \x7f \x85 \u2028 \ufeff"
  nominal_speed: 0.5  # m/s; speed of an unhindered approach: the goal progress vital's ideal
  max_speed: 1  # m/s; never reached on its own: faster is a runaway (the velocity vital)
topics:
  ekf_odometry: "/odometry/filtered"
  raw_odometry: "/husky_velocity_controller/odom"
  imu: "/imu\x7f"
  scan: "/front/scan"
  goal: ["/move_base/current_goal", "/move_base_simple/goal"]  # tried in order
goal: null
sampling:
  rate_hz: 1  # Hz; paper: 1; ticks per second; the vitals are defined on a slow grid (§III)
task:
  goal_tolerance: 0.5  # m; planar distance to the last goal at which the task counts as done (T_comp)
vitals:
  goal_progress:  # goal progress ḋ_g
    enabled: true
    weight: 1
    lag_ticks: 3  # ticks; paper: 3; L: the signal is (d(k) − d(k−L)) / (L·Δ) (§III-A)
    normalise: true  # paper: true; divide the filter response by that of an ideal approach at robot.nominal_speed and clamp to [−1, 1]
    a: -6  # paper: -6; sigmoid steepness (§III-A); negative: good progress means low P
    b: -0.15  # paper: -0.15; event at which P = 0.5 (§III-A)
  jerk:  # jerk ȧ_z
    enabled: true
    weight: 1
    imu_window_s: 1  # s; paper: 1; ā(k) is the mean of linear_acceleration.z over (t_k − window, t_k] (§III-B: one sample per second)
    sigma1: 0.4  # paper: 0.4; σ₁: P = 1 − exp(−e²/(2σ₂²)) / (√(2π)·σ₁), clamped to [0, 1] (§III-B)
    sigma2: -0.9  # m/s³; paper: -0.9; σ₂: the width of the Gaussian (only σ₂² matters) (§III-B)
  localisation:  # localisation δ̇_loc
    enabled: true
    weight: 1
    drift_rate_threshold_m_per_s: 0.01  # m/s; paper: 0.01; the event counts the seconds |signal| stays above this (§III-C)
    gain_per_s: 0.2  # 1/s; paper: 0.2; P = min(gain · e, 1): five seconds of drift is certain suffering (§III-C)
  velocity:  # velocity ẋ
    enabled: true
    weight: 1
    stall_speed_m_per_s: 0.01  # m/s; paper: 0.01; the event counts the seconds the speed stays at or below this, or at or above robot.max_speed (§III-D)
    a: 1.5  # 1/s; paper: 1.5; sigmoid steepness (§III-D)
    b: 2.5  # s; paper: 2.5; seconds stalled at which P = 0.5 (§III-D)
  laser_noise:  # laser noise σ_noise
    enabled: true
    weight: 1
    image_size_px: 600  # px; paper: 600; the scan is drawn into a square image of this side, the robot at its centre (§III-E)
    px_per_m: 40  # px/m; paper: 40; image scale (§III-E); returns beyond the image edge are not drawn
    a: 5  # paper: 5; sigmoid steepness (§III-E)
    b: 1  # paper: 1; σ at which P = 0.5 (§III-E)
health:
  combine: mean  # mean (paper), max, noisy_or
  window: 10  # ticks; paper: 10; W, ticks in the entropy window (§IV; 10 in the authors' notebooks)
  log_base: 10  # paper: 10; base of the entropy's logarithm (10 in the authors' notebooks); not 1
  alarm_below: -1.4  # paper: -1.4; an adverse event is a run of ticks with health below this (§VI: −1.4)
  alarm_p_above: 0.5  # also an adverse event where a window's mean P(suffering) is above this (null: off)
