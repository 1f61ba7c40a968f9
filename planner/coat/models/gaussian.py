"""Elliptical Gaussian footprint: f(u, v) = exp(-u^2 / 2 s_u^2 - v^2 / 2 s_v^2) / (2 pi s_u s_v)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from robots.errors import InputError

__all__ = ["Gaussian", "GAUSS_REACH"]

#: Footprint cut-off in standard deviations. assumption: beyond 4 sigma the elliptical Gaussian
#: holds exp(-8) = 0.03 % of the paint, well inside the 1 % mass balance.
GAUSS_REACH = 4.0


@dataclass(frozen=True)
class Gaussian:
    """Elliptical Gaussian footprint at the reference standoff.

    Attributes
    ----------
    sigma_major, sigma_minor : float
        Standard deviations along the major and minor axes, m.
    """

    sigma_major: float
    sigma_minor: float
    name: str = "gaussian"
    stripe_fields: tuple[str, ...] = ("sigma_major",)

    def __post_init__(self) -> None:
        for key in ("sigma_major", "sigma_minor"):
            v = getattr(self, key)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and 0.0 < v < 10.0):
                raise InputError(f"expected {key} in (0, 10) m, found {v!r}", where=key)

    def density(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Density, 1/m^2, at ``u``, ``v`` (m)."""
        a, b = self.sigma_major, self.sigma_minor
        return np.exp(-0.5 * ((u / a) ** 2 + (v / b) ** 2)) / (2.0 * math.pi * a * b)

    def line_integral(self, u: np.ndarray) -> np.ndarray:
        """Cross-section of a stripe, 1/m: exp(-u^2 / 2 s_u^2) / (sqrt(2 pi) s_u)."""
        a = self.sigma_major
        return np.exp(-0.5 * (np.asarray(u) / a) ** 2) / (math.sqrt(2.0 * math.pi) * a)

    def reach(self) -> tuple[float, float]:
        """(major, minor) cut-off, m: GAUSS_REACH standard deviations."""
        return GAUSS_REACH * self.sigma_major, GAUSS_REACH * self.sigma_minor

    def resolution(self) -> float:
        """The smaller standard deviation, m."""
        return min(self.sigma_major, self.sigma_minor)

    def to_edge(self, standoff: float) -> dict[str, float]:
        """Gun-file keys (mm)."""
        return {"sigma_major_mm": self.sigma_major * 1e3, "sigma_minor_mm": self.sigma_minor * 1e3}
