"""Control rates of the verification run and the rigid plant's integrator at a rate.

In: a control period ``h`` [s].  Out: the default rates (Hz) of the seeds' controllers and the
integrator and sub-step count of :class:`~planner.sim.plants.RigidBodyPlant` for ``h``.
"""

from __future__ import annotations

import math
from typing import Final, Literal

from planner.conventions import DEFAULT_RATE_HZ

MDC_RATE_HZ: Final[float] = DEFAULT_RATE_HZ  # seed 000 Table 7: control sampling rate 250 Hz
# assumption: 4 kHz for seed 001's dual loop (the seed gives no rate; Table 1's Kp = 2000 needs
# h Kp < 1.46 in the outer loop and h * INNER_LOOP_RATIO * Kp < 2 in the inner loop).
DUAL_LOOP_RATE_HZ: Final[float] = 4000.0
RK4_MAX_SUBSTEP_S: Final[float] = (
    1e-3  # assumption: the plant's default accuracy at 250 Hz (4 x 1 ms)
)
# assumption: explicit-midpoint sub-steps of at most 0.25 ms; at 4 kHz (one sub-step, two aba calls
# instead of RK4's four) a closed loop differs from RK4 with four sub-steps by 7e-8 rad against a
# 2e-3 rad tracking error (tests/test_control.py::test_rigid_plant_midpoint_closed_loop_matches_rk4).
MIDPOINT_MAX_SUBSTEP_S: Final[float] = 0.25e-3


def rigid_integrator(h: float) -> tuple[Literal["rk4", "midpoint"], int]:
    """Integrator and sub-steps for the rigid plant at control period ``h`` [s].

    RK4 with sub-steps of at most :data:`RK4_MAX_SUBSTEP_S` or the midpoint rule with sub-steps
    of at most :data:`MIDPOINT_MAX_SUBSTEP_S`, whichever calls ``pinocchio.aba`` fewer times
    (midpoint at 4 kHz, RK4 at 250 Hz); both are far more accurate than the tracking errors.
    """
    rk4 = max(1, int(math.ceil(h / RK4_MAX_SUBSTEP_S - 1e-9)))
    mid = max(1, int(math.ceil(h / MIDPOINT_MAX_SUBSTEP_S - 1e-9)))
    return ("midpoint", mid) if 2 * mid < 4 * rk4 else ("rk4", rk4)
