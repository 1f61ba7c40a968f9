"""Calibrate a gun from a measured stripe: the film across one straight stroke.

A stroke at speed V, spray normal to a flat plate at standoff h, lays the cross-section

    T(y) = (Q phi eta / V) (h0 / h) g((y - y0) h0 / h),

with g the model's line integral (the integral of the footprint along the stroke) and y0 the
stroke line's offset.  A stripe identifies the solids rate Q phi eta (the flow, with the solids
fraction and efficiency held at the base gun's) and the footprint's shape across the stroke
(``model.stripe_fields``: the Gaussian's sigma_major; the double beta's half_major and beta1);
the shape along the stroke does not show in a stripe and stays at the base gun's.  The fit is a
scipy ``least_squares`` on the thickness residuals (log parameters keep them positive).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import least_squares

from planner.coat.gun import GunParameters
from planner.coat.models.double_beta import BETA_RANGE
from robots.errors import InputError

__all__ = [
    "Stripe",
    "CalibrationResult",
    "fit_stripe",
    "stripe_profile",
    "synthetic_stripe",
    "MIN_STRIPE_POINTS",
]

#: Fewest stripe points accepted. assumption: the fit has up to 4 parameters; 5 points leave a
#: residual to judge it by.
MIN_STRIPE_POINTS = 5


@dataclass(frozen=True)
class Stripe:
    """A measured stripe (SI).

    Attributes
    ----------
    offset : np.ndarray
        (K,) positions across the stroke, m.
    thickness : np.ndarray
        (K,) dry film, m (> 0).
    speed : float
        Stroke speed, m/s.
    standoff : float
        Gun-to-plate distance, m (spray normal to the plate).
    source : str
        The file it came from (for messages).
    """

    offset: np.ndarray
    thickness: np.ndarray
    speed: float
    standoff: float
    source: str = "stripe"

    def __post_init__(self) -> None:
        y, t = np.asarray(self.offset, float), np.asarray(self.thickness, float)
        if y.ndim != 1 or y.shape != t.shape:
            raise InputError("expected offsets and thicknesses of one length", self.source)
        if y.size < MIN_STRIPE_POINTS:
            raise InputError(
                f"expected at least {MIN_STRIPE_POINTS} stripe points, found {y.size}",
                self.source,
                "thickness_um",
            )
        if not (np.isfinite(y).all() and np.isfinite(t).all()):
            raise InputError("expected finite values, found NaN or Inf", self.source)
        bad = np.flatnonzero(t <= 0.0)
        if bad.size:
            raise InputError(
                f"expected thickness > 0, found {t[bad[0]] * 1e6:g} um at point {bad[0] + 1}",
                self.source,
                "thickness_um",
            )
        for key in ("speed", "standoff"):
            v = getattr(self, key)
            if not (math.isfinite(v) and v > 0.0):
                raise InputError(f"expected {key} > 0, found {v!r}", self.source, key)


@dataclass(frozen=True)
class CalibrationResult:
    """The fitted gun, the stroke line's offset (m) and the residual (m; relative to the peak)."""

    gun: GunParameters
    offset: float
    rms_residual: float
    max_residual: float
    relative_rms: float
    nfev: int


def stripe_profile(
    gun: GunParameters, offset: np.ndarray, speed: float, standoff: float, y0: float = 0.0
) -> np.ndarray:
    """Film (m) across a straight stroke at ``speed`` (m/s), ``standoff`` (m), line at ``y0``."""
    s = gun.standoff / standoff
    g = gun.model.line_integral((np.asarray(offset, float) - y0) * s)
    return gun.solids_rate / speed * s * g


def _gun_of(base: GunParameters, x: np.ndarray) -> GunParameters:
    """The base gun with log-parameters ``x`` = [log flow, log shape fields..., y0]."""
    fields = {k: float(np.exp(v)) for k, v in zip(base.model.stripe_fields, x[1:-1])}
    if "beta1" in fields:
        fields["beta1"] = float(np.clip(fields["beta1"], *BETA_RANGE))
    return replace(base, flow_rate=float(np.exp(x[0])), model=replace(base.model, **fields))


def _initial(stripe: Stripe, base: GunParameters) -> np.ndarray:
    """Start from the stripe's moments: area -> flow, centroid -> y0, spread -> width."""
    y, t = stripe.offset, stripe.thickness
    area = float(np.trapezoid(t, y)) if hasattr(np, "trapezoid") else float(np.trapz(t, y))
    flow = area * stripe.speed / (base.solids_fraction * base.transfer_efficiency)
    y0 = float(np.sum(y * t) / np.sum(t))
    sd = float(np.sqrt(np.sum((y - y0) ** 2 * t) / np.sum(t))) * base.standoff / stripe.standoff
    x = [math.log(max(flow, 1e-12))]
    for key in base.model.stripe_fields:
        if key == "sigma_major":
            x.append(math.log(sd))
        elif key == "half_major":
            x.append(math.log(max(getattr(base.model, key), 1.2 * sd * math.sqrt(3.0))))
        elif key == "beta1":
            x.append(math.log(float(np.clip(getattr(base.model, key), *BETA_RANGE))))
        else:
            x.append(math.log(getattr(base.model, key)))
    return np.array([*x, y0])


def fit_stripe(stripe: Stripe, base: GunParameters | None = None) -> CalibrationResult:
    """Fit the base gun's flow and cross-stroke shape to ``stripe`` (least squares).

    Raises
    ------
    InputError
        The fit does not converge (the stripe is not a stroke's cross-section).
    """
    gun0 = base or GunParameters()
    y, t = np.asarray(stripe.offset, float), np.asarray(stripe.thickness, float)
    scale = float(t.max())

    def residual(x: np.ndarray) -> np.ndarray:
        g = _gun_of(gun0, x)
        return (stripe_profile(g, y, stripe.speed, stripe.standoff, x[-1]) - t) / scale

    x0 = _initial(stripe, gun0)
    lo = np.full(x0.size, -np.inf)
    hi = np.full(x0.size, np.inf)
    for i, key in enumerate(gun0.model.stripe_fields, start=1):
        if key == "beta1":
            lo[i], hi[i] = math.log(BETA_RANGE[0]), math.log(BETA_RANGE[1])
    x0 = np.clip(x0, lo + 1e-9, hi - 1e-9)
    sol = least_squares(residual, x0, bounds=(lo, hi), x_scale="jac", xtol=1e-12, ftol=1e-12)
    if not sol.success:
        raise InputError(f"the stripe fit did not converge: {sol.message}", stripe.source)
    gun = _gun_of(gun0, sol.x)
    r = sol.fun * scale
    rms = float(np.sqrt(np.mean(r**2)))
    return CalibrationResult(
        gun, float(sol.x[-1]), rms, float(np.abs(r).max()), rms / scale, int(sol.nfev)
    )


def synthetic_stripe(
    gun: GunParameters,
    offsets: np.ndarray,
    speed: float,
    standoff: float,
    noise: float = 0.0,
    seed: int = 0,
) -> Stripe:
    """A stripe simulated with :func:`planner.coat.predict` (not the closed form): one straight
    stroke at ``speed`` (m/s), spray normal to a flat plate at ``standoff`` (m), the film read at
    ``offsets`` (m, uniformly spaced) across the stroke's middle, times (1 + ``noise`` N(0, 1));
    points without paint (beyond a double beta's edge) are left out.
    """
    from planner.coat.deposit import predict
    from planner.coat.surface import Surface
    from planner.coat.trajectory import straight_stroke

    y = np.asarray(offsets, float)
    step = float(np.min(np.diff(y)))
    length = 8.0 * max(gun.model.reach()) * standoff / gun.standoff  # ends far from the middle
    width = float(y.max() - y.min())
    plate = Surface.panel(
        [0.0, 0.5 * (y.max() + y.min()), 0.0], [0, 0, 1.0], [1.0, 0, 0], (length, width), step
    )
    run = straight_stroke(
        [-0.5 * length, 0.0, standoff], [1.0, 0, 0], [0, 0, -1.0], length, speed, rate=500.0
    )
    film = predict(run, plate, gun).thickness
    mid = np.abs(plate.vertices[:, 0]) < 0.5 * step
    order = np.argsort(plate.vertices[mid, 1])
    yy, tt = plate.vertices[mid, 1][order], film[mid][order]
    tt = np.interp(y, yy, tt) * (1.0 + noise * np.random.default_rng(seed).standard_normal(y.size))
    wet = tt > 0.0  # a gauge reads nothing beyond the footprint's edge: those points are dropped
    return Stripe(y[wet], tt[wet], speed, standoff, "synthetic")
