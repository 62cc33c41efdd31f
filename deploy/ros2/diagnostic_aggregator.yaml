# diagnostic_aggregator analyzers for `robot-vitals monitor`'s /diagnostics: every status whose
# name starts with "robot_vitals: " (the health's, then one per vital) under "Robot Vitals" in
# /diagnostics_agg, which rqt_robot_monitor reads, shown without the prefix (health,
# goal_progress, jerk, localisation, velocity, laser_noise).
#
#   ros2 run diagnostic_aggregator aggregator_node --ros-args --params-file deploy/ros2/diagnostic_aggregator.yaml
#   ros2 run rqt_robot_monitor rqt_robot_monitor
#
# The health status must be there (`expected`); the monitor publishes once a second, so an item
# not heard from for 5 s goes stale. The monitor never sends STALE while the health warms up
# (that would turn this whole group to ERROR at every start): only for a silent input.
analyzers:
  ros__parameters:
    path: Aggregation
    robot_vitals:
      type: diagnostic_aggregator/GenericAnalyzer
      path: Robot Vitals
      find_and_remove_prefix: ["robot_vitals: "]
      expected: ["robot_vitals: health"]
      timeout: 5.0
