"""Whether a verification run passed: stable loop, little torque saturation, error in tolerance.

In: the metrics of :func:`planner.sim.simulate_references` (mm, fractions, the spectral radius)
and the :class:`~planner.sim.options.VerifyOptions` with the pass criteria.  Out: a
:class:`Verdict` -- passed or not, the names of the failed criteria, one sentence per failure
with its numbers and units.  A failed verification is a result (the files are written), not bad
input; the command line exits 1 on it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Final

from planner.sim.options import VerifyOptions

#: The criteria, by the name a verdict lists when they fail.
UNSTABLE_LOOP: Final[str] = "unstable loop"
TORQUE_SATURATION: Final[str] = "torque saturation"
ERROR_ABOVE_TOLERANCE: Final[str] = "error above tolerance"


@dataclass(frozen=True)
class Verdict:
    """The outcome of a verification run.

    Attributes
    ----------
    passed
        ``True`` when no criterion failed.
    failed
        Names of the failed criteria (:data:`UNSTABLE_LOOP`, :data:`TORQUE_SATURATION`,
        :data:`ERROR_ABOVE_TOLERANCE`), in that order.
    reasons
        One sentence per failed criterion, with the measured figure and the bound (units said).
    tolerance_mm
        The tolerance on the largest absolute TCP error per world axis, mm.
    max_saturation_percent
        The largest share of control samples with a joint at its torque limit, percent.
    """

    passed: bool
    failed: tuple[str, ...]
    reasons: tuple[str, ...]
    tolerance_mm: float
    max_saturation_percent: float

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready: ``passed``, ``failed``, ``reasons``, ``tolerance_mm``, ``max_saturation_percent``."""
        return {
            "passed": self.passed,
            "failed": list(self.failed),
            "reasons": list(self.reasons),
            "tolerance_mm": self.tolerance_mm,
            "max_saturation_percent": self.max_saturation_percent,
        }


def judge(metrics: dict[str, Any], options: VerifyOptions) -> Verdict:
    """The verdict on ``metrics`` (of :func:`planner.sim.simulate_references`) under ``options``.

    * unstable loop: the linearised sampled dual loop's spectral radius is >= 1 (pid on the rigid
      plant, dff; the other runs have none);
    * torque saturation: more than ``options.max_saturation_percent`` % of the samples have a
      joint at its torque limit (rigid plant; the axis plant has none);
    * error above tolerance: the largest absolute TCP error along a world axis on the spraying
      strokes (``max_abs_error_strokes_mm``: the path, where seed 000 Table 8 measures it; the
      whole run without spans) exceeds ``options.tolerance_mm``.  The moves between strokes
      (gun off, at the joints' acceleration limits) are reported in ``max_abs_error_mm`` and
      not judged against the coat's tolerance.
    """
    failed: list[str] = []
    reasons: list[str] = []
    radius = metrics.get("dual_loop_spectral_radius")
    if radius is not None and radius >= 1.0:
        failed.append(UNSTABLE_LOOP)
        reasons.append(
            f"{UNSTABLE_LOOP}: the linearised sampled dual loop has spectral radius {radius:.3f} "
            f"(stable below 1) at {metrics['rate_hz']:g} Hz; raise the control rate"
        )
    saturated = metrics.get("torque_saturation_fraction")
    limit = float(options.max_saturation_percent)
    if saturated is not None and 100.0 * saturated > limit:
        failed.append(TORQUE_SATURATION)
        reasons.append(
            f"{TORQUE_SATURATION}: a joint is at its torque limit in {100.0 * saturated:.1f} % "
            f"of the samples (at most {limit:g} % allowed)"
        )
    per_axis = metrics.get("max_abs_error_strokes_mm", metrics["max_abs_error_mm"])
    axis = max(per_axis, key=per_axis.get)
    tolerance = float(options.tolerance_mm)
    if per_axis[axis] > tolerance:
        failed.append(ERROR_ABOVE_TOLERANCE)
        reasons.append(
            f"{ERROR_ABOVE_TOLERANCE}: largest TCP error on the strokes {per_axis[axis]:.3f} mm "
            f"along {axis} (at most {tolerance:g} mm allowed)"
        )
    return Verdict(
        passed=not failed,
        failed=tuple(failed),
        reasons=tuple(reasons),
        tolerance_mm=tolerance,
        max_saturation_percent=limit,
    )
