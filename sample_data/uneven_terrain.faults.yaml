# uneven_terrain.mcap (uneven-terrain, seed 1): when the run was degraded, [start_s, end_s] in seconds since the
# first goal message, from the simulation's own schedule.
[[1.59, 18.05], [22.26, 30.43]]
