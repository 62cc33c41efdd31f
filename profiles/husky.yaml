# Clearpath Husky A200, as in Ramesh, Stolkin and Chiou, "Robot Vitals and Robot Health" (the
# paper's simulated and real Husky, ROS Melodic, move_base + robot_localization).
# Each constant's comment names where its value comes from: "paper §… (n)" (the paper's section
# and equation), "authors' code" (the paper gives none; their published code does) or "this
# tool" (neither does; docs/vitals.md says why). Speeds and topics are the Husky's own.
robot:
  name: "Clearpath Husky A200"
  nominal_speed: 0.5   # m/s: move_base's max_vel_x in husky_navigation, the speed of an unhindered approach
  max_speed: 1.0       # m/s: the Husky's top speed (§III-D, and Clearpath's datasheet); faster odometry is a runaway
topics:
  ekf_odometry: /odometry/filtered                 # robot_localization's EKF (husky_control)
  raw_odometry: /husky_velocity_controller/odom    # wheel odometry of the diff-drive controller
  imu: /imu/data                                   # UM6/UM7 IMU
  scan: /front/scan                                # SICK LMS-111, 541 beams over 270°
  goal: [/move_base/current_goal, /move_base_simple/goal]  # tried in order: move_base republishes every goal on current_goal (the authors' nodes read it); RViz's alone come on move_base_simple
goal: null             # no fixed goal: it comes from the goal topic
sampling:
  rate_hz: 1.0         # paper §III-B: one reading per second
task:
  goal_tolerance: 0.5  # m: move_base's xy_goal_tolerance is 0.2–0.5 m; also: a goal re-sent within it is the same goal
  abort_after_s: null  # paper §V ends a trial stuck for 30 s; off here
vitals:
  goal_progress:       # ḋ_g (§III-A)
    enabled: true
    weight: 1.0        # P(v) = 1 for every vital (§IV)
    lag_ticks: 3       # authors' code (RV_SimExp.ipynb: diff(periods=3))
    normalise: true    # this tool: puts the event on §III-A's [-1, 1]
    a: -6.0            # paper §III-A (1)
    b: -0.15           # paper §III-A (1)
  jerk:                # ȧ_z (§III-B)
    enabled: true
    weight: 1.0
    imu_window_s: 1.0  # this tool: §III-B's rolling mean over one reading per second
    sigma1: 0.4        # paper §III-B (2)
    sigma2: -0.9       # paper §III-B (2)
  localisation:        # δ̇_loc (§III-C)
    enabled: true
    weight: 1.0
    drift_rate_threshold_m_per_s: 0.01  # this tool: the noise floor of §III-C's "non-zero"
    gain_per_s: 0.2                     # paper §III-C (3)
  velocity:            # ẋ (§III-D)
    enabled: true
    weight: 1.0
    stall_speed_m_per_s: 0.01  # paper §III-D
    a: 1.5             # paper §III-D (4)
    b: 2.5             # paper §III-D (4)
  laser_noise:         # σ²_noise (§III-E)
    enabled: true
    weight: 1.0
    range_image: true  # paper §III-E: σ² of the ranges laid row by row into a grey image; false: the authors' code's σ of the returns drawn around the robot (then b: 1.0)
    image_size_px: 600 # authors' code (snr_estimator.py); the Cartesian image only
    px_per_m: 40.0     # authors' code (snr_estimator.py): 7.5 m of the LMS-111's 20 m fit the image; the Cartesian image only
    a: 5.0             # paper §III-E
    b: 6.914           # this tool: fitted for σ² of the range image on nominal simulated runs (docs/vitals.md §5); the paper's 1 is for its own image's grey scale
health:
  combine: mean        # paper §IV (5): the mean of the vitals' P
  window: 10           # authors' code (RV_SimExp.ipynb: rolling(10)); the paper gives no window
  log_base: 10.0       # authors' code (log10); the paper gives no base
  alarm_below: -1.4    # paper §VI: the level seen during failures in Exp II
  alarm_p_above: 0.5   # this tool: also an alarm where a window's mean P(suffering) is above this (null: off)
  alarm:               # the alarm a robot acts on and monitor publishes (docs/vitals.md, "The alarm")
    # Chosen by `fit --alarm-only` (scripts/alarm_table.sh: six scenarios × 4 levels × 5 trials,
    # seeds 1000–1519), 72 candidates, cross-validated over 5 folds: 131/132 fault windows held
    # out, 0 false alarms an hour, delay median 1.6 s; per scenario on other seeds (5000–5519):
    # benches/README.md, "The alarm on ground truth".
    rule: persistence  # this tool, after NEWS2: one vital's P above p_on for `ticks` ticks
    p_on: 0.5          # the vitals' own alarm level (their P = 0.5 points)
    ticks: 1
    p_off: 0.3         # clears once every vital's P is at or below this (hysteresis)
    cusum_slack: 0.2   # cusum, if chosen: κ
    cusum_threshold: 0.25  # cusum: h
    reference:         # cusum: each vital's mean P on the nominal ticks of the fit's runs
      goal_progress: 0.0078
      jerk: 0.0027
      localisation: 0
      velocity: 0.023
      laser_noise: 0.0001
    clear_ticks: 1     # latch: clear ticks in a row before it clears
    min_duration_s: 0  # latch: once raised, held at least this long
