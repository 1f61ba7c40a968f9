"""Raster pitch for a uniform film: the pass spacing that minimises the film's coefficient of
variation (CV) for a gun model at a standoff.

Parallel passes at pitch p superpose the stripe cross-section c(y) (the model's line integral,
scaled to the standoff h: c(y) = (h0/h) g(y h0/h)).  The film across an infinite raster is
periodic, F(y) = sum_j c(y - j p); its CV over one period is the objective.  The CV of a
Gaussian raster falls monotonically as the pitch shrinks (more passes, more time), so the
answer is the largest pitch whose CV is within ``CV_TOLERANCE`` of the smallest CV in the
search range: the fewest passes for a film as uniform as the model allows.
"""

from __future__ import annotations

import numpy as np

from planner.coat.gun import GunParameters
from planner.coat.models import DepositionModel
from robots.errors import InputError

__all__ = ["raster_cv", "optimal_pitch", "CV_TOLERANCE", "PITCH_RANGE"]

#: Accepted CV above the minimum. assumption: 0.5 percentage points is below what a film gauge
#: resolves (seed 000 Table 10 reports 0.1 um on a 37 um film, i.e. 0.3 %).
CV_TOLERANCE = 0.005
#: Search range of the pitch as a share of the footprint's full width across the stroke.
#: assumption: 5-100 % (a pitch wider than the footprint leaves bare stripes).
PITCH_RANGE = (0.05, 1.0)


def raster_cv(model: DepositionModel, pitch: float, scale: float = 1.0, n: int = 256) -> float:
    """CV of the film across an infinite raster of pitch ``pitch`` (m), the footprint scaled by
    ``scale`` = h / h0 (standoff over the reference standoff), from ``n`` points per period."""
    if not pitch > 0.0:
        raise InputError(f"expected a pitch > 0, found {pitch}", where="pitch")
    reach = model.reach()[0] * scale
    y = (np.arange(n) + 0.5) / n * pitch
    j = np.arange(-int(np.ceil(reach / pitch)) - 1, int(np.ceil(reach / pitch)) + 2)
    film = model.line_integral((y[:, None] - j[None, :] * pitch) / scale).sum(axis=1) / scale
    mean = float(film.mean())
    return float(film.std() / mean) if mean > 0.0 else float("inf")


def optimal_pitch(gun: GunParameters, standoff: float | None = None, samples: int = 400) -> float:
    """The raster pitch, m, for a uniform film with ``gun`` at ``standoff`` (m; default the
    gun's reference standoff), searched on ``samples`` pitches over ``PITCH_RANGE`` (0.24 % of
    the footprint width apart).  See the module docstring for the rule."""
    h = gun.standoff if standoff is None else float(standoff)
    if not h > 0.0:
        raise InputError(f"expected a standoff > 0, found {standoff}", where="standoff")
    scale = h / gun.standoff
    width = 2.0 * gun.model.reach()[0] * scale
    grid = np.linspace(PITCH_RANGE[0] * width, PITCH_RANGE[1] * width, samples)
    cv = np.array([raster_cv(gun.model, p, scale) for p in grid])
    ok = cv <= cv.min() + CV_TOLERANCE
    return float(grid[np.flatnonzero(ok)[-1]])
