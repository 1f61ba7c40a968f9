"""The spray path: from what the user wrote to TCP frames along a resampled curve.

In: a waypoint CSV (mm, world frame, spray axis gun -> part), a pattern over a plane or a
workpiece mesh.  Out: ``SprayPath`` (strokes of points and spray axes), ``SampledStroke`` (arc
length, positions, axes, derivatives; corners blended or stopped) and TCP frames (``poses``).
"""
