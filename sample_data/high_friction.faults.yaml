# high_friction.mcap (high-friction, seed 1): when the run was degraded, [start_s, end_s] in seconds since the
# first goal message, from the simulation's own schedule.
[[10, 25]]
