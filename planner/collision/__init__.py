"""Collision: the robot's capsules against booth boxes and workpiece meshes.

In: a ``Robot`` (capsules, gun body) and obstacles.  Out: signed distances and their gradients
(QP clearance rows), and the validation of a sampled trajectory with a motion bound between
samples (certified clearance or the first collision).
"""
