"""The interface every plant follows, and the one ``step`` the plants share.

In: nothing (a protocol).  Out: :class:`Plant` (``reset``, ``measure``, ``step`` ...), the
contract of :func:`planner.sim.controllers.simulate`.  A plant class that subclasses it inherits
:meth:`Plant.step`, which checks the held input and hands it to the class's ``_advance``.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from planner.sim.plants.disturbance import Disturbance
from robots.errors import InputError

FloatArray = NDArray[np.float64]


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
    ) -> None:
        """Advance from ``t0`` to ``t0 + h`` [s] with the input ``u`` held.

        Parameters
        ----------
        u
            Input per axis, shape ``(n_axes,)`` (the plant's input unit).
        t0
            Start time of the step, s (used by the disturbance).
        h
            Step length, s.
        disturbance
            ``None``, a :class:`~planner.sim.plants.SineDisturbance` or a callable ``d(t)``.
        checked
            Skip the shape and finiteness check of ``u`` (for a caller that checks its commands
            itself, such as :func:`planner.sim.controllers.simulate`).
        """
        uu = np.asarray(u, dtype=float)
        if not checked:
            n = self.n_axes
            if uu.shape != (n,) or not np.all(np.isfinite(uu)):
                raise InputError(
                    f"expected a finite array of shape ({n},), found {uu!r}", where="u"
                )
        self._advance(uu, t0, h, disturbance)

    def _advance(self, u: FloatArray, t0: float, h: float, disturbance: Disturbance | None) -> None:
        """The step of :meth:`step` with ``u`` checked (float array of shape ``(n_axes,)``)."""
        ...

    @property
    def state(self) -> tuple[FloatArray, FloatArray]: ...
