"""What a verification run simulates: controller, plant, rate, disturbance, encoder, PSO seed.

In: the user's choices (names of :data:`~planner.sim.controller_setup.CONTROLLERS` and
:data:`~planner.sim.plant_setup.PLANTS`, a rate in Hz or ``None`` ..., the pass criteria in mm and
percent).  Out: checked :class:`VerifyOptions` whose properties resolve the defaults (plant,
control rate, disturbance).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Final, Literal

import numpy as np

from planner.sim.names import CONTROLLER_NAMES, PLANT_NAMES
from planner.sim.rates import DUAL_LOOP_RATE_HZ, MDC_RATE_HZ
from robots.errors import InputError

# seed 000 Table 8: MDC's simulated largest absolute error per axis on Table 7's paths is at most
# 0.20 mm.  assumption: the same tolerance for every controller (pid, dff too): it is what the
# coat asks of the path, not what one controller achieves, so a controller that tracks worse fails.
TOLERANCE_MM: Final[float] = 0.20
# assumption: at most 5 % of the control samples with a joint at its torque limit; beyond that the
# reference asks more than the actuators give for a tracking result to mean anything.
MAX_SATURATION_PERCENT: Final[float] = 5.0


@dataclass(frozen=True)
class VerifyOptions:
    """What to simulate.

    Attributes
    ----------
    controller
        ``"mdc"``, ``"mdc-ff"``, ``"pid"`` or ``"dff"``
        (:data:`~planner.sim.controller_setup.CONTROLLERS`).
    plant
        ``"axis"`` (seed 000 eq. 41 per axis) or ``"rigid"`` (coupled rigid body); ``None``:
        ``"axis"`` for mdc/pid, ``"rigid"`` for dff.
    rate_hz
        Control rate, Hz; ``None``: 250 Hz for mdc and mdc-ff (seed 000 Table 7) and for pid on the axis
        plant, :data:`~planner.sim.rates.DUAL_LOOP_RATE_HZ` for dff and for pid on the rigid plant (same gains).
    disturbance
        Apply seed 000 Table 7's ``4 sin(4 pi t)`` (rad/s^2) to every axis; ``None``: on for the
        axis plant, off for the rigid plant.
    rng_seed
        Seed of the PSO generator (dff).
    counts_per_rev
        Encoder counts per revolution (``None``: ideal measurement).
    tolerance_mm
        The verification fails when the largest absolute TCP error along a world axis exceeds it,
        mm (default :data:`TOLERANCE_MM`, seed 000 Table 8, for every controller: an assumption).
    max_saturation_percent
        The verification fails when more than this share of the control samples has a joint at
        its torque limit, percent (default :data:`MAX_SATURATION_PERCENT`, an assumption).
    engine
        The closed loop's engine (:func:`planner.sim.controllers.simulate`): ``"auto"`` (the
        compiled loop where it covers the plant and controller, the Python loop elsewhere),
        ``"python"`` (the reference loop everywhere) or ``"compiled"``.
    """

    controller: str = "mdc"
    plant: str | None = None
    rate_hz: float | None = None
    disturbance: bool | None = None
    rng_seed: int = 0
    counts_per_rev: int | None = None
    tolerance_mm: float = TOLERANCE_MM
    max_saturation_percent: float = MAX_SATURATION_PERCENT
    engine: Literal["auto", "python", "compiled"] = "auto"

    def __post_init__(self) -> None:
        if self.controller not in CONTROLLER_NAMES:
            raise InputError(
                f"expected one of {CONTROLLER_NAMES}, found {self.controller!r}",
                where="controller",
            )
        if self.plant is not None and self.plant not in PLANT_NAMES:
            raise InputError(
                f"expected one of {PLANT_NAMES} or None, found {self.plant!r}", where="plant"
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
        if self.engine not in ("auto", "python", "compiled"):
            raise InputError(
                f"expected 'auto', 'python' or 'compiled', found {self.engine!r}", where="engine"
            )
        _check_number(self.tolerance_mm, "tolerance_mm", "a finite tolerance > 0 mm", 0.0, False)
        _check_number(
            self.max_saturation_percent,
            "max_saturation_percent",
            "a share in [0, 100] %",
            0.0,
            True,
            100.0,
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
        if self.controller in ("mdc", "mdc-ff") or (
            self.controller == "pid" and self.plant_kind == "axis"
        ):
            return MDC_RATE_HZ
        return DUAL_LOOP_RATE_HZ

    @property
    def with_disturbance(self) -> bool:
        """Whether the Table 7 disturbance is applied (after defaults)."""
        if self.disturbance is not None:
            return bool(self.disturbance)
        return self.plant_kind == "axis"


def _check_number(
    value: object, where: str, expected: str, low: float, low_ok: bool, high: float = math.inf
) -> None:
    """Refuse ``value`` unless it is a real number above ``low`` (or at it, ``low_ok``), <= ``high``."""
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    x = float(value) if ok else math.nan  # type: ignore[arg-type]
    if not (math.isfinite(x) and (x > low or (low_ok and x == low)) and x <= high):
        raise InputError(f"expected {expected}, found {value!r}", where=where)
