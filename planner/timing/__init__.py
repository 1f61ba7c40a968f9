"""Time laws: TOPP-RA along strokes, jerk-limited smoothing, Ruckig moves, joining.

In: joint paths q(s) of strokes and the robot's limits.  Out: stroke timings (s(t), slow
sections naming the binding limit), jerk-limited moves between strokes, and one sampled
trajectory on a uniform control grid.
"""
