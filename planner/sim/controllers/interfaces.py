"""The interfaces a controller and a plant follow, and the reference handed over at each sample.

In: nothing (protocols).  Out: :class:`Reference` (q rad, q' rad/s, q'' rad/s^2 at one sample),
:class:`Controller` (``reset``, ``command``) and :class:`Plant` (``reset``, ``measure``,
``step`` ...), the contract of :func:`planner.sim.controllers.simulate`.
"""

from __future__ import annotations

from typing import NamedTuple, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from planner.sim.plants import Disturbance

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


class Plant(Protocol):
    """Interface every plant of :mod:`planner.sim.plants` follows."""

    @property
    def n_axes(self) -> int: ...

    def reset(self, q0: ArrayLike, qd0: ArrayLike) -> None: ...

    def measure(self) -> tuple[FloatArray, FloatArray]: ...

    @property
    def position(self) -> FloatArray: ...

    def applied_input(self, u: ArrayLike) -> FloatArray: ...

    def step(
        self,
        u: ArrayLike,
        t0: float,
        h: float,
        disturbance: Disturbance | None = None,
        *,
        checked: bool = False,
    ) -> None: ...

    @property
    def state(self) -> tuple[FloatArray, FloatArray]: ...
