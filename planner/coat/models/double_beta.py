"""Elliptical double beta footprint (Balkan & Arikan's beta profile on an elliptical fan).

With s = u / a and t = v / (b sqrt(1 - s^2)) on the ellipse (u/a)^2 + (v/b)^2 <= 1:

    f(u, v) = C (1 - s^2)^(beta1 - 1) (1 - t^2)^(beta2 - 1),
    C = 1 / (a b B(1/2, beta2) B(1/2, beta1 + 1/2)),

so that f integrates to 1 (B: Euler's beta function) and a stripe's cross-section (the integral
along the minor axis) is the closed form (1 - s^2)^(beta1 - 1/2) / (a B(1/2, beta1 + 1/2)).
The half-widths a, b follow from the spray angles at the reference standoff h0:
a = h0 tan(angle_major / 2), b = h0 tan(angle_minor / 2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.special import beta as beta_fn

from robots.errors import InputError

__all__ = ["DoubleBeta"]

#: Exponent range. assumption: beta < 1 makes the density infinite at the fan's edge (not a
#: spray); beta > 50 is a needle.
BETA_RANGE = (1.0, 50.0)


@dataclass(frozen=True)
class DoubleBeta:
    """Elliptical double beta footprint at the reference standoff.

    Attributes
    ----------
    half_major, half_minor : float
        Half-widths of the elliptical footprint, m.
    beta1, beta2 : float
        Exponents across the major and the minor axis (1 = flat top), dimensionless.
    """

    half_major: float
    half_minor: float
    beta1: float
    beta2: float
    name: str = "double_beta"
    stripe_fields: tuple[str, ...] = ("half_major", "beta1")

    def __post_init__(self) -> None:
        for key in ("half_major", "half_minor"):
            v = getattr(self, key)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and 0.0 < v < 10.0):
                raise InputError(f"expected {key} in (0, 10) m, found {v!r}", where=key)
        for key in ("beta1", "beta2"):
            v = getattr(self, key)
            ok = isinstance(v, (int, float)) and BETA_RANGE[0] <= v <= BETA_RANGE[1]
            if not ok:
                raise InputError(
                    f"expected {key} in [{BETA_RANGE[0]:g}, {BETA_RANGE[1]:g}], found {v!r}",
                    where=key,
                )

    @classmethod
    def from_angles(
        cls, angle_major: float, angle_minor: float, beta1: float, beta2: float, standoff: float
    ) -> DoubleBeta:
        """From the full spray angles (rad) at the reference ``standoff`` (m)."""
        for key, v in (("angle_major", angle_major), ("angle_minor", angle_minor)):
            if not (math.isfinite(v) and 0.0 < v < math.pi):
                raise InputError(f"expected {key} in (0, 180) deg, found {v!r} rad", where=key)
        return cls(
            standoff * math.tan(0.5 * angle_major),
            standoff * math.tan(0.5 * angle_minor),
            beta1,
            beta2,
        )

    def density(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Density, 1/m^2, at ``u``, ``v`` (m); zero outside the ellipse."""
        a, b = self.half_major, self.half_minor
        c = 1.0 / (a * b * beta_fn(0.5, self.beta2) * beta_fn(0.5, self.beta1 + 0.5))
        u, v = np.broadcast_arrays(np.asarray(u, float), np.asarray(v, float))
        one_s2 = np.clip(1.0 - (u / a) ** 2, 0.0, None)
        t2 = np.divide((v / b) ** 2, one_s2, out=np.full_like(one_s2, 2.0), where=one_s2 > 0.0)
        one_t2 = np.clip(1.0 - t2, 0.0, None)
        return c * one_s2 ** (self.beta1 - 1.0) * one_t2 ** (self.beta2 - 1.0) * (one_t2 > 0.0)

    def line_integral(self, u: np.ndarray) -> np.ndarray:
        """Cross-section of a stripe, 1/m: (1 - s^2)^(beta1 - 1/2) / (a B(1/2, beta1 + 1/2))."""
        a = self.half_major
        one_s2 = np.clip(1.0 - (np.asarray(u) / a) ** 2, 0.0, None)
        return one_s2 ** (self.beta1 - 0.5) / (a * beta_fn(0.5, self.beta1 + 0.5))

    def reach(self) -> tuple[float, float]:
        """(major, minor) half-widths, m."""
        return self.half_major, self.half_minor

    def resolution(self) -> float:
        """The smaller half-width over sqrt(2 max(beta)), m (about a standard deviation)."""
        return min(self.half_major, self.half_minor) / math.sqrt(2.0 * max(self.beta1, self.beta2))

    def to_edge(self, standoff: float) -> dict[str, float]:
        """Gun-file keys: full spray angles (deg) at ``standoff`` and the exponents."""
        return {
            "angle_major_deg": math.degrees(2.0 * math.atan(self.half_major / standoff)),
            "angle_minor_deg": math.degrees(2.0 * math.atan(self.half_minor / standoff)),
            "beta1": self.beta1,
            "beta2": self.beta2,
        }
