# Clearpath Husky A200, as in Ramesh, Stolkin and Chiou, "Robot Vitals and Robot Health" (the
# paper's simulated and real Husky, ROS Melodic, move_base + robot_localization).
# Every vital constant below is the paper's (section in the comment); speeds are the Husky's.
robot:
  name: "Clearpath Husky A200"
  nominal_speed: 0.5   # m/s: move_base's max_vel_x in husky_navigation, the speed of an unhindered approach
  max_speed: 1.0       # m/s: the Husky's top speed (Clearpath datasheet); faster odometry is a runaway
topics:
  ekf_odometry: /odometry/filtered                 # robot_localization's EKF (husky_control)
  raw_odometry: /husky_velocity_controller/odom    # wheel odometry of the diff-drive controller
  imu: /imu/data                                   # UM6/UM7 IMU
  scan: /front/scan                                # SICK LMS-111, 541 beams over 270°
  goal: [/move_base/current_goal, /move_base_simple/goal]  # tried in order: move_base republishes every goal on current_goal (the authors' nodes read it); RViz's alone come on move_base_simple
goal: null             # no fixed goal: it comes from the goal topic
sampling:
  rate_hz: 1.0         # one tick per second (§III)
task:
  goal_tolerance: 0.5  # m: move_base's xy_goal_tolerance is 0.2–0.5 m; the paper's runs end at the goal
vitals:
  goal_progress:       # ḋ_g (§III-A)
    enabled: true
    weight: 1.0        # w_v = 1 for every vital (§IV)
    lag_ticks: 3       # L = 3 (§III-A)
    normalise: true    # event in [-1, 1] against an ideal approach at nominal_speed
    a: -6.0            # §III-A
    b: -0.15           # §III-A
  jerk:                # ȧ_z (§III-B)
    enabled: true
    weight: 1.0
    imu_window_s: 1.0  # one IMU mean per second (§III-B)
    sigma1: 0.4        # σ₁ (§III-B)
    sigma2: -0.9       # σ₂ (§III-B)
  localisation:        # δ̇_loc (§III-C)
    enabled: true
    weight: 1.0
    drift_rate_threshold_m_per_s: 0.01  # §III-C
    gain_per_s: 0.2                     # P = min(0.2·e, 1) (§III-C)
  velocity:            # ẋ (§III-D)
    enabled: true
    weight: 1.0
    stall_speed_m_per_s: 0.01  # §III-D
    a: 1.5             # §III-D
    b: 2.5             # §III-D
  laser_noise:         # σ_noise (§III-E)
    enabled: true
    weight: 1.0
    range_image: false # σ of the scan drawn around the robot; true: σ² of the ranges laid into a grey image (§III-E as worded; docs/vitals.md §5)
    image_size_px: 600 # 600×600 image (§III-E)
    px_per_m: 40.0     # 40 px/m: the LMS-111's 20 m range would overflow it; 7.5 m fits (§III-E)
    a: 5.0             # §III-E
    b: 1.0             # §III-E
health:
  combine: mean        # the paper's η with P(v) = w_v = 1 (§IV)
  window: 10           # ticks (§IV)
  log_base: 10.0       # §IV
  alarm_below: -1.4    # the level the paper saw before failures (§VI)
  alarm_p_above: 0.5   # also an alarm where a window's mean P(suffering) is above this (null: off)
