"""Tests of the exact LAD fit (solvers.lad) and of eq. 14's fit over the identified regressors.

Oracles: HiGHS (scipy linprog) on the primal LP of the same problem, an independent
formulation and solver: the same objective to rounding and, where the optimum is unique, the
same vertex; exact data recovered; every edge out of the returned vertex ascends (convexity
certifies the optimum); the regressor-identification rule on signals whose rank is known.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.optimize import linprog

from planner.sim.reference import resample_to_grid
from robots.errors import InputError, SolverError
from solvers.identification import LAD_RCOND, identified, lad_fit, pso_fit
from solvers.lad import identified_columns, lad_solve


def _highs_lad(a: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``min sum |y - a c|`` as the primal LP ``a c + e+ - e- = y``, solved by HiGHS."""
    k, r = a.shape
    eye = sp.identity(k, format="csr")
    res = linprog(
        np.concatenate([np.zeros(r), np.ones(2 * k)]),
        A_eq=sp.hstack([sp.csr_matrix(a), eye, -eye], format="csr"),
        b_eq=y,
        bounds=[(None, None)] * r + [(0.0, None)] * (2 * k),
        method="highs",
    )
    assert res.status == 0
    return res.x[:r]


def _lad(a: np.ndarray, y: np.ndarray, c: np.ndarray) -> float:
    return float(np.sum(np.abs(y - a @ c)))


@pytest.mark.parametrize("seed", range(6))
def test_lad_solve_matches_highs_and_is_a_vertex(seed: int) -> None:
    rng = np.random.default_rng(seed)
    k, r = int(rng.integers(40, 900)), int(rng.integers(1, 5))
    a = rng.normal(size=(k, r)) * rng.uniform(0.01, 100.0, r)  # columns of mixed scales
    y = a @ rng.normal(size=r) + rng.laplace(0.0, 0.3, k)
    y[rng.choice(k, k // 10, replace=False)] += rng.normal(0.0, 20.0, k // 10)  # outliers
    c, active = lad_solve(a, y)
    ref = _highs_lad(a, y)
    f, f_ref = _lad(a, y, c), _lad(a, y, ref)
    print(
        f"\nk={k} r={r}: LAD {f:.12g}, HiGHS {f_ref:.12g}, |c - c_HiGHS| {np.abs(c - ref).max():.1e}"
    )
    assert f <= f_ref * (1 + 1e-12)  # at least as good as HiGHS
    assert f_ref <= f * (1 + 1e-9)  # and HiGHS agrees it is optimal
    np.testing.assert_allclose(c, ref, rtol=1e-7, atol=1e-9 * np.abs(ref).max())  # unique vertex
    # a vertex: r samples fitted exactly, and no edge out of it descends
    assert active.size == r and np.unique(active).size == r
    np.testing.assert_allclose(a[active] @ c, y[active], rtol=0, atol=1e-9 * np.abs(y).max())
    edges = np.linalg.inv(a[active])
    for lev in range(r):
        for step in (1e-6, -1e-6):
            assert _lad(a, y, c + step * edges[:, lev]) >= f * (1 - 1e-14)


def test_lad_solve_recovers_exact_data_and_refuses_bad_input() -> None:
    rng = np.random.default_rng(3)
    a = rng.normal(size=(200, 3))
    coef = np.array([1.5, -2.0, 0.25])
    c, _ = lad_solve(a, a @ coef)
    np.testing.assert_allclose(c, coef, rtol=1e-12)
    with pytest.raises(InputError):
        lad_solve(a, np.zeros(199))
    with pytest.raises(InputError):
        lad_solve(a[:2], np.zeros(2))  # fewer samples than columns
    bad = a.copy()
    bad[5, 1] = np.nan
    with pytest.raises(InputError):
        lad_solve(bad, np.zeros(200))
    with pytest.raises(SolverError, match="rank"):
        lad_solve(np.column_stack([a[:, 0], 2 * a[:, 0]]), a[:, 1])


def test_identified_columns_follow_the_rank_of_the_data() -> None:
    t = np.linspace(0.0, 4.0, 1001)
    w = 2 * np.pi * 0.5
    one_tone = np.column_stack([-(w**2) * np.sin(w * t), w * np.cos(w * t), np.sin(w * t)])
    assert identified_columns(one_tone / w**2, (2, 1, 0), LAD_RCOND) == [2, 1]  # q'' = -w^2 q
    two_tones = one_tone + np.column_stack(
        [-4 * w**2 * np.sin(2 * w * t), 2 * w * np.cos(2 * w * t), np.sin(2 * w * t)]
    )
    assert identified_columns(two_tones / (5 * w**2), (2, 1, 0), LAD_RCOND) == [2, 1, 0]
    standing = np.column_stack([1e-11 * np.sin(9 * t), 1e-12 * np.cos(7 * t), np.full(t.size, 0.8)])
    assert identified_columns(standing, (2, 1, 0), LAD_RCOND) == [2]
    assert identified_columns(np.zeros((10, 3)), (2, 1, 0), LAD_RCOND) == []


def test_lad_fit_over_the_identified_regressors() -> None:
    """Joint 0 moves with two tones, joint 1 with one sine, joint 2 stands still (noise)."""
    rng = np.random.default_rng(11)
    t = np.linspace(0.0, 4.0, 1600)
    w = 2 * np.pi * 0.4
    s1, s2 = np.sin(w * t), np.sin(2.3 * w * t + 0.4)
    q = np.column_stack([0.3 * s1 + 0.2 * s2, 0.5 * s1, 1.2 + 1e-15 * rng.normal(size=t.size)])
    qd = np.column_stack(
        [0.3 * w * np.cos(w * t) + 0.46 * w * np.cos(2.3 * w * t + 0.4), 0.5 * w * np.cos(w * t),
         1e-12 * rng.normal(size=t.size)]
    )  # fmt: skip
    qdd = np.column_stack(
        [-0.3 * w**2 * s1 - 0.2 * (2.3 * w) ** 2 * s2, -0.5 * w**2 * s1,
         1e-9 * rng.normal(size=t.size)]
    )  # fmt: skip
    truth = np.array([[2.0, 0.5, -3.0], [4.0, 1.0, 9.0], [0.0, 0.0, -0.7]])
    tau = (truth[:, 0] * qdd + truth[:, 1] * qd + truth[:, 2] * q) + rng.laplace(0, 0.02, q.shape)
    keep = identified(np.stack([qdd.T, qd.T, q.T], axis=-1))
    np.testing.assert_array_equal(keep, [[True] * 3, [False, True, True], [False, False, True]])
    fit = lad_fit(q, qd, qdd, tau)
    assert np.all(fit.coef[~keep] == 0.0)  # not identified: left out, no cancelling giants
    for j in range(3):  # on the kept columns the fit is the LP's optimum (HiGHS)
        cols = np.flatnonzero(keep[j])
        a = np.stack([qdd[:, j], qd[:, j], q[:, j]], axis=1)[:, cols]
        ref = _highs_lad(a, tau[:, j])
        assert _lad(a, tau[:, j], fit.coef[j, cols]) <= _lad(a, tau[:, j], ref) * (1 + 1e-12)
    np.testing.assert_allclose(fit.coef[0], truth[0], rtol=0.05)
    # joint 1: inertia and stiffness act alike on one sine, G - M w^2 is what the data fix
    assert fit.coef[1, 2] == pytest.approx(truth[1, 2] - truth[1, 0] * w**2, rel=0.02)
    assert fit.coef[2, 2] == pytest.approx(-0.7, rel=0.01)
    pso = pso_fit(q, qd, qdd, tau, np.random.default_rng(0))
    assert np.all(pso.coef[~keep] == 0.0)  # PSO searches the same coefficients
    assert np.all(fit.objective <= pso.objective * (1 + 1e-12))


def test_a_resampled_single_sine_does_not_identify_inertia() -> None:
    """The bench's case: single sines at 250 Hz put on the 4 kHz grid (q'' linear between knots)."""
    t = np.arange(0.0, 20.0 + 1e-9, 1.0 / 250.0)
    w = 2 * np.pi * np.array([0.3, 1.0, 0.4])
    amp = np.array([0.3, 0.2, 0.25])
    q, qd, qdd = (
        amp * np.sin(w * t[:, None]),
        amp * w * np.cos(w * t[:, None]),
        -amp * w**2 * np.sin(w * t[:, None]),
    )
    q[:, 2] += 0.1 * np.sin(2.7 * w[2] * t)  # joint 3: two tones
    qd[:, 2] += 0.27 * w[2] * np.cos(2.7 * w[2] * t)
    qdd[:, 2] -= 0.1 * (2.7 * w[2]) ** 2 * np.sin(2.7 * w[2] * t)
    _, qg, qdg, qddg = resample_to_grid(t, q, qd, qdd, 1.0 / 4000.0)
    keep = identified(np.stack([qddg.T, qdg.T, qg.T], axis=-1)[:, ::40])  # the fit's decimation
    np.testing.assert_array_equal(keep, [[False, True, True], [False, True, True], [True] * 3])
