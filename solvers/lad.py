"""Exact least-absolute-deviation regression for a few regressors and many samples.

``min_c sum_i |y_i - a_i^T c|`` for a regressor ``A`` of shape ``(k, r)`` with full column rank
(``r`` small, e.g. the three columns ``q'', q', q`` of seed 001 eq. 14) by vertex descent: an
optimum of this linear program interpolates ``r`` samples exactly (a vertex, ``A_B c = y_B``), and
from a vertex each edge drops one of them, ``c + s A_B^-1 e_l``, along which the objective is a
convex piecewise-linear function of ``s`` whose minimum is the weighted median of the breakpoints
``s_i = (y_i - a_i^T c) / a_i^T d`` with weights ``|a_i^T d|`` (Wesolowsky 1981, the direct
descent; the dual simplex of Barrodale & Roberts 1973 in other words).  The edge of largest
decrease is taken until none decreases: the vertex is then optimal (the objective is convex, and
no edge out of the vertex descends).  Each step lowers the objective strictly, so no vertex is
visited twice.  The same LP solved by HiGHS (scipy ``linprog``) is the reference of the tests.

:func:`identified_columns` picks the columns of a regressor that carry information of their
own (a column numerically in the span of the ones before it is left out: its coefficient is
not identified by the data, e.g. ``q''`` of a single sine ``q'' = -w^2 q``).

Pure numpy; no planner, no files.  Units: those of ``A`` and ``y`` (the objective in ``y``'s).
"""

from __future__ import annotations

from typing import Final

import numpy as np
from numpy.typing import NDArray

from robots.errors import InputError, SolverError

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

# assumption: a step that lowers the objective by less than 1e-13 of it (plus 64 roundings of
# sum |y|) is no descent: the vertex is optimal to rounding (exact data stops at once).
_REL_DECREASE: Final[float] = 1e-13
_ROUNDINGS: Final[float] = 64.0
# assumption: at most 50 descent steps per regressor column and 1000 samples (measured: 1-15
# steps per joint on the bench and seed 001 fits, k = 1300-2000, r <= 3).
_STEPS_PER_COLUMN_AND_1000_SAMPLES: Final[int] = 50


def identified_columns(x: FloatArray, order: tuple[int, ...], rcond: float) -> list[int]:
    """Columns of ``x (k, n)``, taken in ``order``, that are not in the span of those kept before.

    A column is kept when its part orthogonal to the columns kept so far has a largest
    absolute entry above ``rcond`` (``x`` scaled so that its entries are O(1): the caller's
    scale decides what "numerically zero" means).  Returns the kept indices in ``order``.
    """
    kept: list[int] = []
    basis = np.zeros((x.shape[0], 0))
    for j in order:
        col = x[:, j] - basis @ (basis.T @ x[:, j])
        col = col - basis @ (basis.T @ col)  # twice: Gram-Schmidt stays orthogonal
        if np.max(np.abs(col), initial=0.0) > rcond:
            kept.append(j)
            basis = np.column_stack([basis, col / np.linalg.norm(col)])
    return kept


def lad_solve(a: FloatArray, y: FloatArray) -> tuple[FloatArray, IntArray]:
    """The exact minimiser of ``sum |y - a c|`` (module docstring) and the samples it interpolates.

    Parameters
    ----------
    a
        Regressor ``(k, r)``, full column rank, ``k >= r >= 1``.
    y
        Target ``(k,)``.

    Returns
    -------
    c, active
        Coefficients ``(r,)`` and the ``r`` sample indices with ``a[active] c = y[active]``
        (``c`` is that square system's solution).

    Raises
    ------
    InputError
        Wrong shapes, non-finite values, or fewer samples than columns.
    SolverError
        A rank-deficient ``a`` (no vertex to start from), or no convergence within the step
        budget (never measured).
    """
    a, y = _checked(a, y)
    k, r = a.shape
    active = _start_vertex(a)
    c = np.linalg.solve(a[active], y[active])
    floor = _ROUNDINGS * np.finfo(float).eps * float(np.sum(np.abs(y)))
    budget = max(1, _STEPS_PER_COLUMN_AND_1000_SAMPLES * r * max(1, k // 1000))
    for _ in range(budget):
        res = y - a @ c
        res[active] = 0.0
        f0 = float(np.sum(np.abs(res)))
        edges = np.linalg.inv(a[active])  # column l: the edge that frees active[l]
        best_drop, best = _REL_DECREASE * f0 + floor, None
        for lev in range(r):
            d = a @ edges[:, lev]
            d[active] = 0.0
            d[active[lev]] = 1.0
            s, j = _weighted_median(res, d)
            if j == active[lev] or s == 0.0:
                continue
            drop = f0 - float(np.sum(np.abs(res - s * d)))
            if drop > best_drop:
                best_drop, best = drop, (lev, j)
        if best is None:
            return c, active
        active[best[0]] = best[1]
        c = np.linalg.solve(a[active], y[active])
    raise SolverError(f"LAD vertex descent did not converge in {budget} steps (k={k}, r={r})")


def _checked(a: FloatArray, y: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``a`` as ``(k, r)`` and ``y`` as ``(k,)`` float arrays, finite, ``k >= r >= 1``."""
    aa = np.asarray(a, dtype=float)
    yy = np.asarray(y, dtype=float)
    if aa.ndim != 2 or aa.shape[1] < 1 or yy.shape != (aa.shape[0],):
        raise InputError(
            f"expected a (k, r) regressor and a (k,) target, found {aa.shape} and {yy.shape}",
            where="a",
        )
    if aa.shape[0] < aa.shape[1]:
        raise InputError(
            f"expected at least as many samples as columns, found {aa.shape}", where="a"
        )
    if not (np.all(np.isfinite(aa)) and np.all(np.isfinite(yy))):
        raise InputError("expected finite values, found non-finite entries", where="a")
    return aa, yy


def _start_vertex(a: FloatArray) -> IntArray:
    """``r`` samples whose rows of ``a`` are well conditioned (pivoted QR of ``a^T``)."""
    from scipy.linalg import qr  # here: only the LAD start needs scipy.linalg

    r = a.shape[1]
    _, rr, piv = qr(a.T, mode="economic", pivoting=True)
    diag = np.abs(np.diag(rr))
    if diag[-1] <= np.finfo(float).eps * a.shape[0] * max(diag[0], np.finfo(float).tiny):
        raise SolverError(f"LAD regressor of shape {a.shape} is rank deficient")
    return np.array(piv[:r], dtype=np.intp)


def _weighted_median(res: FloatArray, d: FloatArray) -> tuple[float, int]:
    """``argmin_s sum |res_i - s d_i|``: the step ``s`` and the sample it makes exact."""
    nz = np.flatnonzero(d)
    s = res[nz] / d[nz]
    order = np.argsort(s, kind="stable")
    cum = np.cumsum(np.abs(d[nz])[order])
    m = int(np.searchsorted(cum, 0.5 * cum[-1]))
    return float(s[order[m]]), int(nz[order[m]])


__all__ = ["identified_columns", "lad_solve"]
