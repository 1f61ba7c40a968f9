"""Identification of seed 001's linearised dynamic feedforward ``tau = M q'' + V q' + G q``.

Per joint ``i`` the feedforward of seed 001 eq. 13 is fitted to a recorded torque (current)
``tau*`` by minimising the mean absolute error of eq. 14,

``J_i(M, V, G) = (1/k) sum_n |M q''(n) + V q'(n) + G q(n) - tau*(n)|``.

Two solvers:

* :func:`pso_fit` -- particle swarm optimisation, seed 001 eqs. 15-16 (the seed's method);
* :func:`lad_fit` -- the exact least-absolute-deviation fit: eq. 14 is linear in ``(M, V, G)``,
  so its global minimum is an LP optimum, found by vertex descent (:mod:`solvers.lad`) on the
  regressor columns the data identify.

:func:`pick_better` keeps, per joint, the lower objective; :func:`lowpass` is the zero-phase filter
of the recorded torque.  This is pure optimisation: the pipeline of seed 001 Sec. 4 (pre-run,
record, filter, fit) is :func:`planner.sim.identify.identify_feedforward`, and nothing here
imports the planner, reads or writes files.

Units: q rad, q' rad/s, q'' rad/s^2, tau in the plant's input unit (N m for a torque plant);
then M is in N m s^2/rad, V in N m s/rad, G in N m/rad.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Final

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robots.errors import InputError
from solvers.lad import identified_columns, lad_solve

FloatArray = NDArray[np.float64]

PSO_ITERATIONS: Final[int] = 200  # seed 001 Sec. 4.3: 200 iterations
# assumption: inertia weight and acceleration coefficients of Clerc & Kennedy's constriction
# (w = 0.7298, c1 = c2 = 1.49618); seed 001 eq. 15 names w, c1, c2 but gives no values.
PSO_W: Final[float] = 0.7298
PSO_C1: Final[float] = 1.49618
PSO_C2: Final[float] = 1.49618
PSO_PARTICLES: Final[int] = 40  # assumption: swarm size (seed 001 does not give it)
# assumption: default search box half-width per coefficient = 3 max|tau| / max|regressor|
# (a coefficient alone explaining three times the largest torque).
PSO_BOX_FACTOR: Final[float] = 3.0
FILTER_CUTOFF_HZ: Final[float] = 20.0  # assumption: Butterworth cut-off for the recorded torque
FILTER_ORDER: Final[int] = 4  # assumption: Butterworth order (zero-phase: effective order 8)
# assumption: a column of eq. 14's regressor (each kind scaled by its largest magnitude over all
# joints) whose part independent of the columns before it (q, q', q'') stays below 1e-3 is not
# identified (its coefficient would be fitted to 1000x amplified noise).  Measured on the bench and
# seed 001 fits: identified parts >= 0.06; the q'' of the bench's single sines is independent of q
# only through the reference's q'' interpolated linearly between 250 Hz knots (planner.sim.reference,
# relative error (w h)^2 / 8), 1e-7 to 5e-6; a joint standing still has q', q'' of 3e-10 or less.
LAD_RCOND: Final[float] = 1e-3


@dataclass(frozen=True)
class FitResult:
    """Fitted feedforward coefficients per joint.

    Attributes
    ----------
    coef
        ``(n_joints, 3)``: columns ``M`` [torque s^2/rad], ``V`` [torque s/rad], ``G`` [torque/rad].
    objective
        Eq. 14 value per joint (mean absolute residual, torque units), shape ``(n_joints,)``.
    method
        Name of the solver per joint ("lad" or "pso").
    """

    coef: FloatArray
    objective: FloatArray
    method: tuple[str, ...]

    @property
    def m(self) -> FloatArray:
        """Acceleration coefficients ``M_i``."""
        return self.coef[:, 0].copy()

    @property
    def v(self) -> FloatArray:
        """Velocity coefficients ``V_i``."""
        return self.coef[:, 1].copy()

    @property
    def g(self) -> FloatArray:
        """Position coefficients ``G_i``."""
        return self.coef[:, 2].copy()


def _regressors(
    q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, tau: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """Stack ``[q'', q', q]`` per joint: returns ``phi (J, k, 3)`` and ``tau (J, k)``."""
    arrs = []
    for name, a in (("q", q), ("qd", qd), ("qdd", qdd), ("tau", tau)):
        arr = np.asarray(a, dtype=float)
        if arr.ndim == 1:
            arr = arr[:, None]
        if arr.ndim != 2:
            raise InputError(f"expected shape (k,) or (k, n_joints), found {arr.shape}", where=name)
        if not np.all(np.isfinite(arr)):
            raise InputError("expected finite values, found non-finite entries", where=name)
        arrs.append(arr)
    shape = arrs[0].shape
    for name, arr in zip(("qd", "qdd", "tau"), arrs[1:]):
        if arr.shape != shape:
            raise InputError(f"expected shape {shape} like q, found {arr.shape}", where=name)
    if shape[0] < 3:
        raise InputError(f"expected at least 3 samples, found {shape[0]}", where="q")
    qq, qqd, qqdd, tt = arrs
    phi = np.stack([qqdd.T, qqd.T, qq.T], axis=-1)
    return phi, tt.T.copy()


def objective(
    coef: ArrayLike, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, tau: ArrayLike
) -> FloatArray:
    """Eq. 14 per joint for coefficients ``coef`` of shape ``(n_joints, 3)`` (``M, V, G``)."""
    phi, tt = _regressors(q, qd, qdd, tau)
    c = np.asarray(coef, dtype=float).reshape(phi.shape[0], 3)
    return np.mean(np.abs(np.einsum("jkc,jc->jk", phi, c) - tt), axis=1)


def _column_scale(phi: FloatArray) -> FloatArray:
    """Largest ``|q''|, |q'|, |q|`` over all joints and samples ``(3,)`` (1 where all are zero)."""
    arm = np.max(np.abs(phi), axis=(0, 1))
    arm[arm == 0.0] = 1.0
    return arm


def identified(phi: FloatArray) -> NDArray[np.bool_]:
    """Which coefficients ``(J, 3)`` of eq. 14 the regressor ``phi (J, k, 3)`` identifies.

    Each kind of column is scaled by its largest magnitude over all joints; per joint the
    columns are taken in the order ``q, q', q''`` and one is kept when its part independent of
    those kept before it exceeds :data:`LAD_RCOND` (:func:`solvers.lad.identified_columns`).
    """
    arm = _column_scale(phi)
    keep = np.zeros(phi.shape[::2], dtype=bool)
    for j in range(phi.shape[0]):
        keep[j, identified_columns(phi[j] / arm, (2, 1, 0), LAD_RCOND)] = True
    return keep


def lad_fit(q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, tau: ArrayLike) -> FitResult:
    """Exact minimiser of eq. 14 per joint over its identified regressors (exact LAD).

    The LP per joint (``k`` samples, regressor ``Phi = [q'', q', q]``),
    ``min (1/k) sum (e+ + e-)`` s.t. ``Phi p + e+ - e- = tau*``, ``e+, e- >= 0``, ``p`` free, is
    solved exactly by vertex descent (:func:`solvers.lad.lad_solve`) on the columns the data
    identify: each kind of column is scaled by its largest magnitude over all joints, and a
    column is left out (coefficient 0) when its part independent of the columns before it, in
    the order ``q, q', q''``, stays below :data:`LAD_RCOND` (:func:`solvers.lad.identified_columns`).
    So a joint standing still (``q', q''`` numerical noise) is fitted by ``G`` alone, and a
    single sine (``q'' = -w^2 q``: inertia and stiffness act alike) without ``M``, instead of
    by huge cancelling coefficients fitted to rounding or resampling noise.  Where every column is
    identified this is the LP's unique optimum (HiGHS finds the same vertex: tests/test_lad.py).

    Parameters
    ----------
    q, qd, qdd
        Regressor trajectories, shape ``(k,)`` or ``(k, n_joints)`` (rad, rad/s, rad/s^2).
    tau
        Recorded torque, same shape (torque units).

    Returns
    -------
    FitResult
        ``method`` is "lad" for every joint; ``objective`` is eq. 14 recomputed from ``coef``.

    Raises
    ------
    SolverError
        If the descent does not converge (:func:`solvers.lad.lad_solve`; never measured).
    """
    phi, tt = _regressors(q, qd, qdd, tau)
    nj = phi.shape[0]
    arm = _column_scale(phi)
    keep = identified(phi)
    coef = np.zeros((nj, 3))
    for j in range(nj):
        cols = np.flatnonzero(keep[j])
        if cols.size:
            c, _ = lad_solve(phi[j][:, cols] / arm[cols], tt[j])
            coef[j, cols] = c / arm[cols]
    obj = np.mean(np.abs(np.einsum("jkc,jc->jk", phi, coef) - tt), axis=1)
    return FitResult(coef=coef, objective=obj, method=("lad",) * nj)


def pso_fit(
    q: ArrayLike,
    qd: ArrayLike,
    qdd: ArrayLike,
    tau: ArrayLike,
    rng: np.random.Generator,
    *,
    iterations: int = PSO_ITERATIONS,
    n_particles: int = PSO_PARTICLES,
    w: float = PSO_W,
    c1: float = PSO_C1,
    c2: float = PSO_C2,
    bounds: ArrayLike | None = None,
) -> FitResult:
    """Particle swarm minimisation of eq. 14 per joint (seed 001 eqs. 15-16), all joints at once.

    ``v <- w v + c1 r1 (p_i - x) + c2 r2 (p_g - x)`` (eq. 15), ``x <- x + v`` (eq. 16), with
    ``r1, r2 ~ U[0, 1]`` drawn per particle and coordinate from ``rng``.  Positions are kept
    in the search box (clamped, the velocity component zeroed at a wall) and velocities are
    limited to half the box width (assumption).  The best position ever seen is returned.

    Parameters
    ----------
    q, qd, qdd, tau
        As in :func:`lad_fit`.
    rng
        Source of randomness (never global seeding).
    iterations
        Number of swarm updates (seed 001: 200).
    n_particles
        Swarm size (assumption: 40).
    w, c1, c2
        Weights of eq. 15 (assumption: 0.7298, 1.49618, 1.49618).
    bounds
        Search box, ``(3, 2)`` or ``(n_joints, 3, 2)`` of ``[low, high]`` per coefficient; ``None``
        takes ``+-3 max|tau| / max|regressor|`` per coefficient (assumption).  A coefficient
        the data do not identify (:func:`identified`) is pinned at 0, as in :func:`lad_fit`.

    Returns
    -------
    FitResult
        ``method`` "pso" for every joint.
    """
    _check_swarm_arguments(rng, iterations, n_particles, w, c1, c2)
    phi, tt = _regressors(q, qd, qdd, tau)
    nj = phi.shape[0]
    box = _search_box(phi, tt, bounds)
    box = np.where(identified(phi)[..., None], box, 0.0)  # unidentified: pinned at 0, as in LAD
    lo, hi = box[..., 0][:, None, :], box[..., 1][:, None, :]  # (J, 1, 3)
    gbest, gval = _swarm_minimum(
        _swarm_cost(phi, tt), lo, hi, rng, int(iterations), int(n_particles), w, c1, c2
    )
    return FitResult(coef=gbest[:, 0, :].copy(), objective=gval.copy(), method=("pso",) * nj)


def _check_swarm_arguments(
    rng: np.random.Generator, iterations: int, n_particles: int, w: float, c1: float, c2: float
) -> None:
    """Refuse a non-Generator ``rng``, non-positive counts and negative or non-finite weights."""
    if not isinstance(rng, np.random.Generator):
        raise InputError(
            f"expected a numpy.random.Generator, found {type(rng).__name__}", where="rng"
        )
    if int(iterations) != iterations or iterations < 1:
        raise InputError(f"expected a positive integer, found {iterations!r}", where="iterations")
    if int(n_particles) != n_particles or n_particles < 2:
        raise InputError(f"expected an integer >= 2, found {n_particles!r}", where="n_particles")
    for name, val in (("w", w), ("c1", c1), ("c2", c2)):
        if not np.isfinite(float(val)) or float(val) < 0:
            raise InputError(f"expected a finite non-negative weight, found {val!r}", where=name)


def _search_box(phi: FloatArray, tt: FloatArray, bounds: ArrayLike | None) -> FloatArray:
    """The PSO search box ``(J, 3, 2)`` of ``[low, high]`` per joint and coefficient.

    ``None`` takes ``+-PSO_BOX_FACTOR max|tau| / max|regressor|`` per coefficient (assumption);
    a given ``(3, 2)`` box is used for every joint.
    """
    nj = phi.shape[0]
    if bounds is None:
        col = np.max(np.abs(phi), axis=1)  # (J, 3)
        col[col == 0.0] = 1.0
        half = PSO_BOX_FACTOR * np.max(np.abs(tt), axis=1, keepdims=True) / col
        half[half == 0.0] = 1.0
        return np.stack([-half, half], axis=-1)
    box = np.asarray(bounds, dtype=float)
    if box.shape == (3, 2):
        box = np.broadcast_to(box, (nj, 3, 2))
    if (
        box.shape != (nj, 3, 2)
        or not np.all(np.isfinite(box))
        or np.any(box[..., 1] <= box[..., 0])
    ):
        raise InputError(
            f"expected finite [low, high] boxes of shape (3, 2) or ({nj}, 3, 2), found {box.shape}",
            where="bounds",
        )
    return box


def _swarm_cost(phi: FloatArray, tt: FloatArray) -> Callable[[FloatArray], FloatArray]:
    """Eq. 14 for a whole swarm: positions ``x (J, P, 3)`` -> objectives ``(J, P)``."""
    phi_t = np.ascontiguousarray(
        np.swapaxes(phi, 1, 2)
    )  # (J, 3, K): batched matmul, not einsum (speed)
    target = tt[:, None, :]

    def cost(x: FloatArray) -> FloatArray:  # x (J, P, 3) -> (J, P)
        r = np.matmul(x, phi_t)  # the same operations in place: one (J, P, K) buffer, not three
        r -= target
        np.abs(r, out=r)
        return np.mean(r, axis=2)

    return cost


def _global_best(pbest: FloatArray, fbest: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Best position ``(J, 1, 3)`` and its objective ``(J,)`` over the swarm, per joint."""
    nj = pbest.shape[0]
    g_idx = np.argmin(fbest, axis=1)
    return pbest[np.arange(nj), g_idx][:, None, :], fbest[np.arange(nj), g_idx]


def _swarm_minimum(
    cost: Callable[[FloatArray], FloatArray],
    lo: FloatArray,
    hi: FloatArray,
    rng: np.random.Generator,
    iterations: int,
    p: int,
    w: float,
    c1: float,
    c2: float,
) -> tuple[FloatArray, FloatArray]:
    """Fly ``p`` particles per joint in the box ``[lo, hi]`` (eqs. 15-16); the best ever seen.

    ``lo``, ``hi`` are ``(J, 1, 3)``; ``r1, r2 ~ U[0, 1]`` are drawn from ``rng`` per iteration,
    particle and coordinate.  Returns the global best position ``(J, 1, 3)`` and its objective
    ``(J,)``.
    """
    nj = lo.shape[0]
    vmax = 0.5 * (hi - lo)  # assumption: velocity clamp at half the box width
    x = lo + (hi - lo) * rng.random((nj, p, 3))
    v = vmax * (2.0 * rng.random((nj, p, 3)) - 1.0)
    f = cost(x)
    pbest, fbest = x.copy(), f.copy()
    gbest, gval = _global_best(pbest, fbest)
    for _ in range(iterations):
        r1, r2 = rng.random((2, nj, p, 3))
        v = w * v + c1 * r1 * (pbest - x) + c2 * r2 * (gbest - x)  # eq. 15
        v = np.clip(v, -vmax, vmax)
        x = x + v  # eq. 16
        out = (x < lo) | (x > hi)
        x = np.clip(x, lo, hi)
        v = np.where(out, 0.0, v)
        f = cost(x)
        better = f < fbest
        pbest = np.where(better[..., None], x, pbest)
        fbest = np.where(better, f, fbest)
        gbest, gval = _global_best(pbest, fbest)
    return gbest, gval


def pick_better(*fits: FitResult) -> FitResult:
    """Per joint, the fit with the lowest eq. 14 objective among ``fits``."""
    if not fits:
        raise InputError("expected at least one FitResult, found none", where="fits")
    nj = fits[0].coef.shape[0]
    if any(f.coef.shape != (nj, 3) for f in fits):
        raise InputError("expected fits of the same number of joints", where="fits")
    objs = np.stack([f.objective for f in fits])  # (F, J)
    best = np.argmin(objs, axis=0)
    coef = np.stack([fits[b].coef[j] for j, b in enumerate(best)])
    return FitResult(
        coef=coef,
        objective=objs[best, np.arange(nj)],
        method=tuple(fits[b].method[j] for j, b in enumerate(best)),
    )


def lowpass(
    signal: ArrayLike, h: float, cutoff_hz: float = FILTER_CUTOFF_HZ, order: int = FILTER_ORDER
) -> FloatArray:
    """Zero-phase Butterworth low-pass of ``signal`` along axis 0 (``scipy.signal.filtfilt``).

    Parameters
    ----------
    signal
        Samples, shape ``(N,)`` or ``(N, n)``.
    h
        Sample period, s.
    cutoff_hz
        Cut-off frequency, Hz (must be below the Nyquist frequency ``1/(2h)``).
    order
        Butterworth order of the one-way filter.
    """
    x = np.asarray(signal, dtype=float)
    hh = float(h)
    if not np.isfinite(hh) or hh <= 0:
        raise InputError(f"expected a positive sample period in s, found {h!r}", where="h")
    nyq = 0.5 / hh
    if not (0.0 < float(cutoff_hz) < nyq):
        raise InputError(
            f"expected 0 < cutoff < Nyquist {nyq:g} Hz, found {cutoff_hz!r}", where="cutoff_hz"
        )
    from scipy.signal import butter, filtfilt  # here: scipy.signal costs 0.5-0.7 s to import

    b, a = butter(int(order), float(cutoff_hz), btype="low", fs=1.0 / hh)
    padlen = 3 * max(len(a), len(b))
    if x.shape[0] <= padlen:
        raise InputError(
            f"expected more than {padlen} samples to filter, found {x.shape[0]}", where="signal"
        )
    return filtfilt(b, a, x, axis=0)
