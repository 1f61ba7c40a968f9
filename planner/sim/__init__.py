"""Simulation: plants, controllers and the verification run of planned references.

In: joint references (t, q, qd, qdd) and a ``Robot``.  Out: tracking results (joint and TCP
errors, torques, warnings) from the seeds' controllers (MDC, PID, dual loop with identified
feedforward) on the per-axis (seed 000) or rigid-body (pinocchio) plant.
"""
