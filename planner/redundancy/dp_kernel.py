"""The dynamic programme's forward sweep compiled: every stage's transitions and minimum at once.

In: the node joint values ``qz`` (m, dof, B, R), the node costs (m, B, R), the grid differences
``dr`` (R_from, R_to) and the per-stage scalars.  Out: the accumulated cost of the last stage
(B, R) and the back pointers (m, B, R), exactly as the numpy reference
(:func:`planner.redundancy.dynamic_programme._shortest_path` with
:func:`~planner.redundancy.dynamic_programme._transition_cost`) computes them: the same
floating-point operations in the same order, so the two agree bit for bit
(``tests/test_dp_kernel.py``).

The reference builds a (B, R_from, R_to) cost tensor per stage with a dozen numpy passes over it;
this loop visits each (branch, r_from, r_to) once and keeps no tensor (measured: the transitions
were 0.49 s of the 2,000-sample rectangle's 1.2 s of redundancy time, issue 17).  numba is
imported on the first call only (its import costs ~0.4 s CPU), with ``cache=True``: the first
compile of a checkout takes ~7 s CPU (measured on a loaded machine), later processes load it from
``__pycache__`` (~0.03 s once numba's LLVM is initialised, which any compiled kernel pays once).
"""

from __future__ import annotations

from typing import Any

import numpy as np

_KERNEL: Any = None


def _compile() -> Any:
    """The compiled sweep (numba, cached on disk)."""
    import numba

    @numba.njit(cache=True, nogil=True)
    def sweep(  # pragma: no cover - compiled; the reference path is tested against it
        qz: np.ndarray,
        stage: np.ndarray,
        dr: np.ndarray,
        vthr: np.ndarray,
        v_max: np.ndarray,
        w_rate: float,
        ds: np.ndarray,
        scale: np.ndarray,
        jump_lim: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        m, B, R, dof = qz.shape
        qt = qz  # (m, B, R, dof): joints contiguous (transposed by forward_sweep)
        acc = stage[0].copy()
        new = np.empty((B, R))
        back = np.zeros((m, B, R), dtype=np.int64)
        trans = np.empty((R, R))
        for k in range(1, m):
            ds_k = ds[k - 1]
            for a in range(R):
                for c in range(R):
                    x = dr[a, c]
                    trans[a, c] = w_rate * (x * x) / ds_k if abs(x) <= v_max[k] else np.inf
            lim = jump_lim[k]
            for b in range(B):
                for c in range(R):
                    to = qt[k, b, c]
                    best = 0.0
                    arg = 0
                    for a in range(R):
                        if acc[b, a] == np.inf or trans[a, c] == np.inf:
                            tot = np.inf  # what the sums below give (no term is -inf or NaN)
                        else:
                            fr = qt[k - 1, b, a]
                            big = 0.0
                            pen = 0.0
                            for j in range(dof):
                                d = abs(to[j] - fr[j])
                                if d > big:
                                    big = d
                                    if not big <= lim:
                                        break  # a jump: the cost is inf whatever follows
                                e = d - vthr[k, j]
                                if e < 0.0:
                                    e = 0.0
                                pen += e * e
                            if not big <= lim:
                                tot = np.inf
                            else:
                                tot = acc[b, a] + (pen * scale[k] + trans[a, c])
                        # np.argmin's rule: the first NaN, else the first minimum
                        if a == 0 or (not np.isnan(best) and (np.isnan(tot) or tot < best)):
                            best = tot
                            arg = a
                    back[k, b, c] = arg
                    new[b, c] = best + stage[k, b, c]
            acc[:, :] = new
        return acc, back

    return sweep


def forward_sweep(
    qz: np.ndarray,
    stage: np.ndarray,
    dr: np.ndarray,
    vthr: np.ndarray,
    v_max: np.ndarray,
    w_rate: float,
    ds: np.ndarray,
    scale: np.ndarray,
    jump_lim: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """The compiled forward sweep (see the module docstring).

    Parameters
    ----------
    qz : (m, dof, B, R) joint values at the nodes (rad or m; NaN replaced by 0).
    stage : (m, B, R) node costs (inf where infeasible).
    dr : (R, R) redundancy differences r_to - r_from (rad or m).
    vthr : (m, dof) each joint's speed limit over the stage's rate (rad or m per stage).
    v_max : (m,) largest |dr| per stage (inf: unbounded).
    w_rate : float, the rate term's weight.
    ds : (m - 1,) stage lengths (m).
    scale : (m,) the elastic penalty's factor per stage.
    jump_lim : (m,) the largest joint change between stages (rad or m).

    Returns
    -------
    acc : (B, R) accumulated cost at the last stage; back : (m, B, R) back pointers.
    """
    global _KERNEL
    if _KERNEL is None:
        _KERNEL = _compile()
    # joints contiguous per node; transposed here, not in the kernel (its compile time: 11 -> 7 s
    # CPU on a loaded machine, measured)
    qt = np.ascontiguousarray(qz.transpose(0, 2, 3, 1))
    return _KERNEL(qt, stage, dr, vthr, v_max, float(w_rate), ds, scale, jump_lim)
