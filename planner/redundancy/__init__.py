"""Redundancy resolution: the IK branch and the redundant coordinate along each stroke.

In: TCP frames of one stroke and a ``Robot``.  Out: ``RedundancyResult`` (joint path q(s), the
redundancy r(s), the held branch, indicators), by one of the registered methods: fixed, relay
(seed 002 Fig. 5), or the dynamic programme followed by sequential QPs.
"""
