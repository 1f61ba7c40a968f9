"""What a verification run simulates: controller, plant, rate, disturbance, encoder, PSO seed.

In: the user's choices (names of :data:`~planner.sim.controller_setup.CONTROLLERS` and
:data:`~planner.sim.plant_setup.PLANTS`, a rate in Hz or ``None`` ...).  Out: checked
:class:`VerifyOptions` whose properties resolve the defaults (plant, control rate, disturbance).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planner.sim.controller_setup import CONTROLLERS
from planner.sim.plant_setup import PLANTS
from planner.sim.rates import DUAL_LOOP_RATE_HZ, MDC_RATE_HZ
from robots.errors import InputError


@dataclass(frozen=True)
class VerifyOptions:
    """What to simulate.

    Attributes
    ----------
    controller
        ``"mdc"``, ``"pid"`` or ``"dff"`` (:data:`~planner.sim.controller_setup.CONTROLLERS`).
    plant
        ``"axis"`` (seed 000 eq. 41 per axis) or ``"rigid"`` (coupled rigid body); ``None``:
        ``"axis"`` for mdc/pid, ``"rigid"`` for dff.
    rate_hz
        Control rate, Hz; ``None``: 250 Hz for mdc (seed 000 Table 7) and for pid on the axis
        plant, :data:`~planner.sim.rates.DUAL_LOOP_RATE_HZ` for dff and for pid on the rigid plant (same gains).
    disturbance
        Apply seed 000 Table 7's ``4 sin(4 pi t)`` (rad/s^2) to every axis; ``None``: on for the
        axis plant, off for the rigid plant.
    rng_seed
        Seed of the PSO generator (dff).
    counts_per_rev
        Encoder counts per revolution (``None``: ideal measurement).
    """

    controller: str = "mdc"
    plant: str | None = None
    rate_hz: float | None = None
    disturbance: bool | None = None
    rng_seed: int = 0
    counts_per_rev: int | None = None

    def __post_init__(self) -> None:
        if self.controller not in CONTROLLERS:
            raise InputError(
                f"expected one of {tuple(CONTROLLERS)}, found {self.controller!r}",
                where="controller",
            )
        if self.plant is not None and self.plant not in PLANTS:
            raise InputError(
                f"expected one of {tuple(PLANTS)} or None, found {self.plant!r}", where="plant"
            )
        if self.rate_hz is not None:
            try:
                rate = float(self.rate_hz)
            except (TypeError, ValueError):
                raise InputError(
                    f"expected a positive number of Hz, found {self.rate_hz!r}", where="rate_hz"
                ) from None
            if not math.isfinite(rate) or rate <= 0.0:
                raise InputError(
                    f"expected a finite positive rate in Hz, found {self.rate_hz!r}",
                    where="rate_hz",
                )
        if self.disturbance is not None and not isinstance(self.disturbance, (bool, np.bool_)):
            raise InputError(
                f"expected True, False or None, found {self.disturbance!r}", where="disturbance"
            )
        if (
            isinstance(self.rng_seed, bool)
            or not isinstance(self.rng_seed, (int, np.integer))
            or self.rng_seed < 0
        ):
            raise InputError(
                f"expected a non-negative integer, found {self.rng_seed!r}", where="rng_seed"
            )
        if self.counts_per_rev is not None and (
            isinstance(self.counts_per_rev, bool)
            or not isinstance(self.counts_per_rev, (int, np.integer))
            or self.counts_per_rev <= 0
        ):
            raise InputError(
                f"expected a positive integer or None, found {self.counts_per_rev!r}",
                where="counts_per_rev",
            )

    @property
    def plant_kind(self) -> str:
        """The plant after defaults: ``"axis"`` or ``"rigid"``."""
        if self.plant is not None:
            return self.plant
        return "rigid" if self.controller == "dff" else "axis"

    @property
    def control_rate_hz(self) -> float:
        """The control rate after defaults, Hz."""
        if self.rate_hz is not None:
            return float(self.rate_hz)
        if self.controller == "mdc" or (self.controller == "pid" and self.plant_kind == "axis"):
            return MDC_RATE_HZ
        return DUAL_LOOP_RATE_HZ

    @property
    def with_disturbance(self) -> bool:
        """Whether the Table 7 disturbance is applied (after defaults)."""
        if self.disturbance is not None:
            return bool(self.disturbance)
        return self.plant_kind == "axis"
