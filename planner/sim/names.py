"""The names of the simulation's controllers and plants, without their numerics.

The command line's choices (``plan --verify``, ``simulate --controller / --plant``) and the
options' checks need only the names; the registries :data:`~planner.sim.controller_setup.CONTROLLERS`
and :data:`~planner.sim.plant_setup.PLANTS` import scipy.signal, pinocchio and the plants, which a
plan without ``--verify`` never runs.  ``tests/test_sim_names.py`` checks that these tuples are
the registries' keys, in order.
"""

from __future__ import annotations

from typing import Final

#: The keys of :data:`~planner.sim.controller_setup.CONTROLLERS`, in its order.
CONTROLLER_NAMES: Final[tuple[str, ...]] = ("mdc", "mdc-ff", "pid", "dff")

#: The keys of :data:`~planner.sim.plant_setup.PLANTS`, in its order.
PLANT_NAMES: Final[tuple[str, ...]] = ("axis", "rigid")
