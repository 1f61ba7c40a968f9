"""TOPP-RA's stage LPs compiled: toppra's Seidel solver wrapper, its passes in one numba call each.

In: the stage LP coefficients of a grid as toppra's ``seidelWrapper`` builds them (from the same
constraint parameters, :func:`stage_arrays`), the bounds of a pass.  Out: the controllable sets
of the backward pass and the squared path speeds of the forward pass, exactly as
:func:`planner.timing.grid_solve._backward_pass` / ``_forward_pass`` compute them through
toppra's ``solve_stagewise_optim``: the same 2-D Seidel LP (toppra 0.6,
``cy_seidel_solverwrapper.pyx``: ``cy_solve_lp2d``, ``cy_solve_lp1d``) with the same constants,
the same floating-point operations in the same order and the same warm start (the last
solution's active constraints, one pair for each sign of the objective's x weight, carried from
call to call), and toppra 0.6.10's 1-D LP in u where x is fixed (``TOPPRA`` builds its wrapper
with ``solve_lp1d=True``; that branch, and that its active row becomes the first of the warm
start, are not in the published 0.6 source: they were matched against the installed wrapper
call by call, mixed 1-D and 2-D sequences included), so the two agree bit for bit
(``tests/test_seidel_kernel.py``).

Why: toppra's wrapper is compiled, but each stage is one Python-level call (~5 us) and a pass
over a 5,700-point grid that is refined eight times made the serpentine's timing 0.4 s (issue 17;
measured).  numba is imported only where it is already loaded (the compiled IK and the dynamic
programme import it); ``cache=True``, so a checkout compiles once (~10 s).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from numba import njit

# toppra's constants (cy_seidel_solverwrapper.pyx)
_TINY = 1e-10
_SMALL = 1e-8
_VAR_MIN = -100000000.0
_VAR_MAX = 100000000.0
_INF = 10000000000.0

_jit = njit(cache=True, nogil=True)


def stage_arrays(params: list, grid: np.ndarray) -> tuple[np.ndarray, ...]:
    """(a, b, c) (N + 1, nC) and (low, high) (N + 1, 2) of the stage LPs, and the deltas (N,),
    as ``seidelWrapper.__init__`` fills them from its ``params`` (each constraint's
    ``compute_constraint_params(path, grid)``; identical constraints only; columns 0 and 1 are
    the next-stage rows each call writes)."""
    n1 = grid.shape[0]
    cols = [F.shape[0] for (a, _, _, F, *_rest) in params if a is not None]
    nc = 2 + sum(cols)
    A, B, C = np.zeros((n1, nc)), np.zeros((n1, nc)), np.zeros((n1, nc))
    low, high = np.ones((n1, 2)) * _VAR_MIN, np.ones((n1, 2)) * _VAR_MAX
    cur = 2
    for a, b, c, F, h, ubound, xbound in params:
        if a is not None:
            k = F.shape[0]
            A[:, cur : cur + k] = a.dot(F.T)
            B[:, cur : cur + k] = b.dot(F.T)
            C[:, cur : cur + k] = c.dot(F.T) - h
            cur += k
        for col, bound in ((0, ubound), (1, xbound)):
            if bound is not None:  # dbl_max(a, b) = a if a > b else b, dbl_min alike
                low[:, col] = np.where(low[:, col] > bound[:, 0], low[:, col], bound[:, 0])
                high[:, col] = np.where(high[:, col] < bound[:, 1], high[:, col], bound[:, 1])
    deltas = np.diff(grid)
    return A, B, C, low, high, deltas


#: The toppra release whose wrapper the kernels reproduce (another one runs toppra's own).
TOPPRA_VERSION = "0.6.10"


def compiled_passes_apply(constraints: list) -> bool:
    """Whether the kernels reproduce the wrapper: toppra :data:`TOPPRA_VERSION` installed, and
    the constraints of the kind :func:`stage_arrays` rebuilds (every one canonical linear with
    identical constraint matrices, as ``planner.timing.constraints`` builds them)."""
    return (
        _toppra_version() == TOPPRA_VERSION
        and bool(constraints)
        and all(getattr(c, "identical", False) is True for c in constraints)
    )


@lru_cache(maxsize=1)
def _toppra_version() -> str | None:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("toppra")
    except PackageNotFoundError:
        return None


@_jit
def lp1d(  # pragma: no cover - compiled
    v0: float, nrows: int, a1: np.ndarray, b1: np.ndarray, low: float, high: float
) -> tuple[int, float, int]:
    """cy_solve_lp1d: max v0 x s.t. a1 x + b1 <= 0 (rows < nrows), low <= x <= high; (found,
    x, active row: -1 / -2 the low / high bound)."""
    cur_min, cur_max = low, high
    act_min, act_max = -1, -2
    for i in range(nrows):
        if a1[i] > _TINY:
            x = -b1[i] / a1[i]
            if x < cur_max:
                cur_max = x
                act_max = i
        elif a1[i] < -_TINY:
            x = -b1[i] / a1[i]
            if x > cur_min:
                cur_min = x
                act_min = i
    if cur_min > cur_max:
        return 0, 0.0, 0
    if abs(v0) < _TINY or v0 < 0:
        return 1, cur_min, act_min
    return 1, cur_max, act_max


@_jit
def _project(  # pragma: no cover - compiled
    k: int,
    d0: float,
    d1: float,
    zp0: float,
    zp1: float,
    a: np.ndarray,
    b: np.ndarray,
    c: np.ndarray,
    low: np.ndarray,
    high: np.ndarray,
    imap: np.ndarray,
    a1: np.ndarray,
    b1: np.ndarray,
) -> bool:
    """The rows before the k-th and the four bounds projected onto the k-th row's line (the
    point zp, direction d) as the 1-D rows a1 t + b1 <= 0; False where a parallel row is
    violated (the LP infeasible)."""
    for j in range(4 + k):
        if j == k:
            aj, bj, cj = -1.0, 0.0, low[0]
        elif j == k + 1:
            aj, bj, cj = 1.0, 0.0, -high[0]
        elif j == k + 2:
            aj, bj, cj = 0.0, -1.0, low[1]
        elif j == k + 3:
            aj, bj, cj = 0.0, 1.0, -high[1]
        else:
            aj, bj, cj = a[imap[j]], b[imap[j]], c[imap[j]]
        denom = d0 * aj + d1 * bj
        if denom > _TINY:
            t = -(cj + zp1 * bj + zp0 * aj) / denom
            a1[j] = 1.0
            b1[j] = -t
        elif denom < -_TINY:
            t = -(cj + zp1 * bj + zp0 * aj) / denom
            a1[j] = -1.0
            b1[j] = t
        else:
            if cj + zp1 * bj + zp0 * aj > _SMALL:
                return False
            a1[j] = 0.0
            b1[j] = -1.0
    return True


@_jit
def lp2d(  # pragma: no cover - compiled
    v: np.ndarray,
    a: np.ndarray,
    b: np.ndarray,
    c: np.ndarray,
    low: np.ndarray,
    high: np.ndarray,
    active: np.ndarray,
    imap: np.ndarray,
    a1: np.ndarray,
    b1: np.ndarray,
    out: np.ndarray,
) -> tuple[int, int, int]:
    """cy_solve_lp2d: max v . (u, x) s.t. a u + b x + c <= 0, low <= (u, x) <= high, warm
    started from the rows ``active``; the optimum into ``out``; (found, active rows)."""
    nrows = a.shape[0]
    x = np.empty(2)
    act0, act1 = 0, 0
    for i in range(2):
        if low[i] > high[i]:
            return 0, act0, act1
        if v[i] > _TINY:
            x[i] = high[i]
            if i == 0:
                act0 = -2
            else:
                act1 = -4
        else:
            x[i] = low[i]
            if i == 0:
                act0 = -1
            else:
                act1 = -3
    if (
        active[0] >= 0
        and active[0] < nrows
        and active[1] >= 0
        and active[1] < nrows
        and active[0] != active[1]
    ):
        imap[0] = active[1]
        imap[1] = active[0]
        row = 2
        for i in range(nrows):
            if i != active[0] and i != active[1]:
                imap[row] = i
                row += 1
    else:
        for i in range(nrows):
            imap[i] = i
    for k in range(nrows):
        i = imap[k]
        if a[i] * x[0] + b[i] * x[1] + c[i] < _TINY:
            continue
        act0 = i
        den = a[i] * a[i] + b[i] * b[i]
        zp0 = -a[i] * c[i] / den
        zp1 = -b[i] * c[i] / den
        d0, d1 = -b[i], a[i]
        w0 = d0 * v[0] + d1 * v[1]
        n1d = 4 + k
        if not _project(k, d0, d1, zp0, zp1, a, b, c, low, high, imap, a1, b1):
            return 0, act0, act1
        ok, t1, a1d = lp1d(w0, n1d, a1, b1, -_INF, _INF)
        if ok == 0:
            return 0, act0, act1
        x[0] = zp0 + t1 * d0
        x[1] = zp1 + t1 * d1
        # toppra compares the int index with the unsigned k: a negative one matches nothing
        if a1d >= 0 and a1d < k:
            act1 = imap[a1d]
        elif a1d == k:
            act1 = -1
        elif a1d == k + 1:
            act1 = -2
        elif a1d == k + 2:
            act1 = -3
        elif a1d == k + 3:
            act1 = -4
        else:
            return 0, act0, act1
    out[0] = x[0]
    out[1] = x[1]
    return 1, act0, act1


@_jit
def stage(  # pragma: no cover - compiled
    st: tuple,
    i: int,
    g0: float,
    g1: float,
    x_min: float,
    x_max: float,
    xn_min: float,
    xn_max: float,
    out: np.ndarray,
) -> None:
    """solve_stagewise_optim(i, None, (g0, g1), ...) into out (u, x), NaN when infeasible."""
    A, B, C, LOW, HIGH, deltas, up, down, imap, a1, b1, v, lo, hi = st
    n = deltas.shape[0]
    lo[0], lo[1] = LOW[i, 0], LOW[i, 1]
    hi[0], hi[1] = HIGH[i, 0], HIGH[i, 1]
    if not np.isnan(x_min):
        lo[1] = lo[1] if lo[1] > x_min else x_min
    if not np.isnan(x_max):
        hi[1] = hi[1] if hi[1] < x_max else x_max
    if i < n:
        if np.isnan(xn_min):
            A[i, 0], B[i, 0], C[i, 0] = 0.0, 0.0, -1.0
        else:
            A[i, 0], B[i, 0], C[i, 0] = -2 * deltas[i], -1.0, xn_min
        if np.isnan(xn_max):
            A[i, 1], B[i, 1], C[i, 1] = 0.0, 0.0, -1.0
        else:
            A[i, 1], B[i, 1], C[i, 1] = 2 * deltas[i], 1.0, -xn_max
    else:
        for col in range(2):
            A[i, col], B[i, col], C[i, col] = 0.0, 0.0, -1.0
    v[0], v[1] = -g0, -g1
    if not np.isnan(x_min) and x_min == x_max:
        # toppra 0.6.10's solve_lp1d (TOPPRA sets it): x fixed, a 1-D LP in u over every
        # row, u within its own bounds; its active row becomes the first of the warm start
        for k in range(A.shape[1]):
            a1[k] = A[i, k]
            b1[k] = B[i, k] * x_min + C[i, k]
        ok, u, act = lp1d(v[0], A.shape[1], a1, b1, lo[0], hi[0])
        if ok == 0:
            out[0], out[1] = np.nan, np.nan
        else:
            out[0], out[1] = u, x_min
            (up if g1 > 0 else down)[0] = act
        return
    active = up if g1 > 0 else down
    ok, c0, c1 = lp2d(v, A[i], B[i], C[i], lo, hi, active, imap, a1, b1, out)
    if ok == 0:
        out[0], out[1] = np.nan, np.nan
    else:
        active[0], active[1] = c0, c1


@_jit
def backward(st: tuple, k_sets: np.ndarray) -> None:  # pragma: no cover - compiled
    """_backward_pass from k_sets[n] (set by the caller); stops at the first empty set."""
    n = k_sets.shape[0] - 1
    out = np.empty(2)
    for i in range(n - 1, -1, -1):
        lo, hi = k_sets[i + 1, 0], k_sets[i + 1, 1]
        stage(st, i, 1e-9, -1.0, np.nan, np.nan, lo, hi, out)  # toppra's order: upper first
        x_hi = out[1]
        stage(st, i, -1e-9, 1.0, np.nan, np.nan, lo, hi, out)
        x_lo = out[1]
        k_sets[i, 0] = x_lo if not x_lo < 0 else 0.0
        k_sets[i, 1] = x_hi
        if np.isnan(x_lo) or np.isnan(x_hi):
            return


@_jit
def forward(  # pragma: no cover - compiled
    st: tuple, k_sets: np.ndarray, x0: float, shrink: np.ndarray, xs: np.ndarray
) -> int:
    """_forward_pass into xs; -1, or the stage whose LP failed after every retry."""
    n = k_sets.shape[0] - 1
    deltas = st[5]
    xs[0] = x0
    out = np.empty(2)
    for i in range(n):
        g0 = -2.0 * deltas[i]
        lo, hi = k_sets[i + 1, 0], k_sets[i + 1, 1]
        stage(st, i, g0, -1.0, xs[i], xs[i], lo, hi, out)
        if np.isnan(out[0]):
            x_i = xs[i]
            good = False
            for f in shrink:
                xs[i] = x_i * (1.0 - f)
                stage(st, i, g0, -1.0, xs[i], xs[i], lo, hi, out)
                if not np.isnan(out[0]):
                    good = True
                    break
            if not good:
                xs[i] = x_i
                return i
        x = xs[i] + 2.0 * deltas[i] * out[0]
        x = x if x > lo else lo  # Python's max(lo, x), then min(hi, .)
        xs[i + 1] = x if x < hi else hi
    return -1


class CompiledStages:
    """toppra's Seidel wrapper for one grid, compiled: the same calls, the same warm start.

    :meth:`solve_stagewise_optim` is toppra's (the same arguments and warm start);
    :meth:`backward` and :meth:`forward` are the grid solver's passes in one call each.
    """

    def __init__(self, params: list, grid: np.ndarray) -> None:
        A, B, C, low, high, deltas = stage_arrays(params, grid)
        nc = A.shape[1]
        self.state = (
            A,
            B,
            C,
            low,
            high,
            deltas,
            np.zeros(2, dtype=np.int64),  # toppra's active_c_up
            np.zeros(2, dtype=np.int64),  # active_c_down
            np.zeros(nc, dtype=np.int64),
            np.zeros(nc + 4),
            np.zeros(nc + 4),
            np.zeros(3),
            np.empty(2),
            np.empty(2),
        )

    def solve_stagewise_optim(
        self,
        i: int,
        H: None,
        g: np.ndarray,
        x_min: float,
        x_max: float,
        xn_min: float,
        xn_max: float,
    ) -> np.ndarray:
        """(u, x) of stage i's LP (NaN when infeasible), as toppra's method of this name (``H``
        unused there too)."""
        del H
        out = np.empty(2)
        stage(self.state, int(i), float(g[0]), float(g[1]), x_min, x_max, xn_min, xn_max, out)
        return out

    def backward(self, n: int, sd_min: float, sd_max: float) -> np.ndarray:
        """The controllable sets (n + 1, 2), NaN from the first empty one down."""
        k_sets = np.zeros((n + 1, 2))
        k_sets[n] = [sd_min**2, sd_max**2]
        backward(self.state, k_sets)
        return k_sets

    def forward(self, k_sets: np.ndarray, x0: float, shrink: tuple) -> tuple[np.ndarray, int]:
        """x at the grid (n + 1,) and -1, or the failed stage (x filled up to it)."""
        xs = np.empty(k_sets.shape[0])
        bad = forward(self.state, k_sets, float(x0), np.asarray(shrink, float), xs)
        return xs, int(bad)


__all__ = [
    "TOPPRA_VERSION",
    "CompiledStages",
    "compiled_passes_apply",
    "stage_arrays",
]
