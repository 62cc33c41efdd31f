# Where scripts/fit_turtlebot.sh starts its fit: the turtlebot profile as it shipped before it
# was fitted (the Burger's topics, speeds and image scale; the paper's Husky constants except
# where marked). Kept so that the fit can be rerun from the same start after other changes.
# ROBOTIS TurtleBot3 Burger on ROS 2 nav2, with robot_localization fusing wheel odometry and IMU.
robot:
  name: "TurtleBot3 Burger"
  nominal_speed: 0.22  # m/s: the Burger's top speed and nav2's max_vel_x for it (ROBOTIS e-Manual)
  max_speed: 0.3       # m/s: above the 0.22 m/s the motors can give, so only a runaway reaches it
topics:
  ekf_odometry: /odometry/filtered  # robot_localization (ekf_node) output
  raw_odometry: /odom               # turtlebot3_node's wheel odometry
  imu: /imu                         # the OpenCR board's IMU
  scan: /scan                       # LDS-01/02: 360 beams, 0.12–3.5 m, 5 Hz
  goal: /goal_pose                  # nav2's goal topic (RViz "Nav2 Goal")
goal: null
sampling:
  rate_hz: 1.0         # paper's rate (§III); the LDS scans at 5 Hz, so every tick has a fresh scan
task:
  goal_tolerance: 0.25 # m: nav2's default xy_goal_tolerance for the TurtleBot3
vitals:
  goal_progress:       # ḋ_g (§III-A)
    enabled: true
    weight: 1.0
    lag_ticks: 3       # paper (§III-A)
    normalise: true    # the event is relative to nominal_speed, so the paper's a, b carry over
    a: -6.0            # paper (§III-A)
    b: -0.15           # paper (§III-A)
  jerk:                # ȧ_z (§III-B)
    enabled: true
    weight: 1.0
    imu_window_s: 1.0  # paper (§III-B)
    sigma1: 0.4        # paper (§III-B)
    sigma2: -0.6       # narrower than the Husky's −0.9: 1 kg and a tall, narrow base topple sooner
  localisation:        # δ̇_loc (§III-C)
    enabled: true
    weight: 1.0
    drift_rate_threshold_m_per_s: 0.005  # half the Husky's 0.01: drift at half the speed scale
    gain_per_s: 0.2                      # paper (§III-C)
  velocity:            # ẋ (§III-D)
    enabled: true
    weight: 1.0
    stall_speed_m_per_s: 0.005  # half the Husky's 0.01, in proportion to its speed
    a: 1.5             # paper (§III-D)
    b: 2.5             # paper (§III-D)
  laser_noise:         # σ_noise (§III-E)
    enabled: true
    weight: 1.0
    range_image: false # the Cartesian image (the authors' code), whose ceiling this profile's b = 1 is above on 360 beams
    image_size_px: 600 # paper (§III-E)
    px_per_m: 80.0     # the LDS reaches 3.5 m: 80 px/m fills the 600 px image as 40 px/m does for 7.5 m
    a: 5.0             # paper (§III-E)
    b: 1.0             # paper (§III-E)
health:
  combine: mean        # §IV
  window: 10           # §IV
  log_base: 10.0       # §IV
  alarm_below: -1.4    # §VI
  alarm_p_above: 0.5   # also an alarm where a window's mean P(suffering) is above this (null: off)
