"""The interfaces a controller and a plant follow, and the reference handed over at each sample.

In: nothing (protocols).  Out: :class:`Reference` (q rad, q' rad/s, q'' rad/s^2 at one sample),
:class:`Controller` (``reset``, ``command``) and :class:`Plant` (``reset``, ``measure``,
``step`` ...; defined with the plants, :mod:`planner.sim.plants.interface`), the contract of
:func:`planner.sim.controllers.simulate`.
"""

from __future__ import annotations

from typing import NamedTuple, Protocol

import numpy as np
from numpy.typing import NDArray

from planner.sim.plants.interface import Plant

__all__ = ["Controller", "Plant", "Reference"]

FloatArray = NDArray[np.float64]


class Reference(NamedTuple):
    """Reference at one sample: position [rad], rate [rad/s], acceleration [rad/s^2]."""

    q: FloatArray
    qd: FloatArray
    qdd: FloatArray


class Controller(Protocol):
    """Interface every controller follows."""

    def reset(self, h: float, n_axes: int) -> None: ...

    def command(
        self, k: int, y_meas: FloatArray, yd_meas: FloatArray | None, ref: Reference
    ) -> FloatArray: ...
