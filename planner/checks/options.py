"""The checker's tolerances as one frozen option record, and their validation."""

from __future__ import annotations

import math
from dataclasses import dataclass

from planner.checks.tolerances import BLEND_RADIUS, LIMIT_RTOL, PATH_TOL
from robots.errors import InputError

__all__ = ["CheckOptions", "validated_options"]


@dataclass(frozen=True)
class CheckOptions:
    """Tolerances of :func:`planner.check.check_trajectory` (SI).

    Attributes
    ----------
    path_tol : float
        TCP distance allowed from the waypoint path, m.
    blend_radius : float
        Largest blend radius at corners of the path, m (corners it may cut are not visited).
    limit_rtol : float
        Relative slack on the limits.
    clearance_margin : float | None
        Clearance asked for against a scene, m (``check --clearance-margin``); None: the scene
        job's ``[scene] clearance_margin``, else its default (20 mm, an assumption).
    """

    path_tol: float = PATH_TOL
    blend_radius: float = BLEND_RADIUS
    limit_rtol: float = LIMIT_RTOL
    clearance_margin: float | None = None


def validated_options(options: CheckOptions | None) -> CheckOptions:
    """``options`` (default :class:`CheckOptions`) after checking each is a finite number >= 0.

    Raises
    ------
    InputError
        An option that is not a finite number >= 0 (naming it).
    """
    opts = options or CheckOptions()
    names = ("path_tol", "blend_radius", "limit_rtol")
    for name in names + (("clearance_margin",) if opts.clearance_margin is not None else ()):
        v = getattr(opts, name)
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
            raise InputError(f"expected a finite number >= 0, found {v!r}", where=name)
    return opts
