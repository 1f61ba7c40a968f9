"""The compiled stage LPs (``planner.timing.seidel_kernel``) against toppra's Seidel wrapper.

Oracle: toppra's own ``seidelWrapper.solve_stagewise_optim`` (built by ``TOPPRA`` as the timing
builds it).  Call by call on the same grid, in the same order (the warm start is carried from
call to call), every answer must be identical bit for bit: the 2-D LPs of the backward pass
(both objective signs, open and given next-stage sets), the 1-D LP of the forward pass (x fixed,
also outside its bounds), infeasible stages (NaN).  Then the whole stroke timing with the
compiled passes and with toppra's: identical arrays on synthetic strokes (velocity,
acceleration and torque limits binding, grid refinement, rest starts) and on a planned
corner-rich stroke.
"""

from __future__ import annotations

import numpy as np
import pytest

import robots
from benchmarks.cases import build_case
from planner.pipeline import PlanOptions, plan
from planner.timing import grid_solve, time_stroke
from planner.timing.constraints import _Limits
from planner.timing.joint_path import _JointPath
from planner.timing.seidel_kernel import CompiledStages, compiled_passes_apply
from planner.timing.stroke import _checked_samples, _checked_torque, _positive_limits
from robots.errors import InfeasibleError
from tests.test_timing_passes import _strokes

STROKES = list(_strokes())
IDS = [name for name, _, _ in STROKES]


def _problem(args: tuple, kw: dict):
    """The timing's grid, coefficients and limits of one synthetic stroke."""
    s, q, v, vlim, alim = args
    s_arr, q_arr, qs, qss = _checked_samples(s, q, kw.get("q_s"), kw.get("q_ss"))
    dof = q_arr.shape[1]
    tlim, inv = _checked_torque(kw.get("torque"), dof)
    lim = _Limits(
        float(v), _positive_limits(vlim, "v", dof), _positive_limits(alim, "a", dof), tlim, inv
    )
    path = _JointPath(s_arr, q_arr, qs, qss)
    grid, _ = grid_solve._initial_grid(s_arr, None)
    return path, grid, grid_solve._coefficients(path, grid, lim), lim


@pytest.mark.parametrize("name,args,kw", STROKES, ids=IDS)
def test_every_stage_call_equals_toppras(name: str, args: tuple, kw: dict) -> None:
    path, grid, co, lim = _problem(args, kw)
    algo = grid_solve._toppra(path, grid, grid_solve._grid_constraints(grid, co, lim))
    assert compiled_passes_apply(list(algo.constraints))
    ref, ours = algo.solver_wrapper, CompiledStages(algo.solver_wrapper.params, grid)
    n = len(grid) - 1
    x_top = float(np.nanmax(grid_solve._x_bound(co, lim)))
    rng = np.random.default_rng([len(name), n])
    nan = np.nan
    infeasible = 0
    for _ in range(3000):
        i = int(rng.integers(0, n + 1))
        g = np.array([rng.choice([1e-9, -1e-9, -2.0 * rng.uniform(0, 0.01)]), rng.choice([-1, 1])])
        lo = rng.uniform(0.0, 1.2) * x_top
        hi = lo + rng.uniform(0.0, 0.5) * x_top
        x = rng.uniform(0.0, 1.3) * x_top
        kind = rng.integers(0, 4)
        bounds = [(nan, nan, lo, hi), (x, x, lo, hi), (nan, nan, nan, nan), (x, x, nan, nan)][kind]
        a = np.asarray(ref.solve_stagewise_optim(i, None, g, *bounds))
        b = ours.solve_stagewise_optim(i, None, g, *bounds)
        assert a.tobytes() == b.tobytes(), (i, g, bounds, a, b)
        infeasible += bool(np.isnan(a[0]))
    assert 0 < infeasible < 3000  # both kinds of answer were compared


@pytest.mark.parametrize("name,args,kw", STROKES, ids=IDS)
def test_the_timing_with_compiled_passes_equals_toppras(monkeypatch, name, args, kw) -> None:
    monkeypatch.setattr(grid_solve, "COMPILED", False)
    theirs = time_stroke(*args, **kw)
    monkeypatch.setattr(grid_solve, "COMPILED", True)
    ours = time_stroke(*args, **kw)
    for key in ("grid_s", "grid_t", "grid_sd"):
        assert getattr(ours, key).tobytes() == getattr(theirs, key).tobytes()
    assert ours.duration == theirs.duration
    assert ours.slow_sections == theirs.slow_sections
    if name != "loose":
        assert ours.min_speed_ratio < 1.0 - 1e-6  # a limit binds: the sets matter


def test_a_planned_corner_rich_stroke_is_the_same(monkeypatch) -> None:
    case = build_case("corners-rectangle")
    robot = robots.load(case.robot)
    opts = PlanOptions(speed=case.speed)
    monkeypatch.setattr(grid_solve, "COMPILED", False)
    theirs = plan(case.path, robot, opts)
    monkeypatch.setattr(grid_solve, "COMPILED", True)
    ours = plan(case.path, robot, opts)
    assert ours.feasible and theirs.feasible
    for key in ("t", "q", "qd", "qdd"):
        assert getattr(ours, key).tobytes() == getattr(theirs, key).tobytes()


def test_a_forward_failure_is_still_named(monkeypatch) -> None:
    """A stage whose LP fails after every retry raises the reference's error (same stage)."""
    name, args, kw = STROKES[1]
    path, grid, co, lim = _problem(args, kw)
    algo = grid_solve._toppra(path, grid, grid_solve._grid_constraints(grid, co, lim))
    ours = CompiledStages(algo.solver_wrapper.params, grid)
    n = len(grid) - 1
    k_sets = np.zeros((n + 1, 2))
    k_sets[:, 1] = 1e5  # a path speed far above every limit: no u keeps every joint's acceleration
    messages = []
    for sw in (ours, algo.solver_wrapper):
        with pytest.raises(InfeasibleError, match="forward pass failed") as err:
            grid_solve._forward_pass(sw, k_sets, 1e4, grid, co, lim)
        messages.append(str(err.value))
    assert messages[0] == messages[1]
