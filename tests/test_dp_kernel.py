"""The dynamic programme's compiled forward sweep against its numpy reference, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

import robots
from benchmarks.cases import build_case, seed002_puma_path
from planner.path import resample
from planner.path.poses import tcp_poses
from planner.redundancy import RedundancyOptions
from planner.redundancy.dp_kernel import forward_sweep
from planner.redundancy.dynamic_programme import (
    _shortest_path,
    _stage_scalars,
    _transition_cost,
    _Work,
    dynamic_programme,
)
from robots.transforms import wrap_angle


def _reference_sweep(robot, opts, rs, dr, qz, ds, speed, stage):
    """acc and back pointers of the numpy reference (the same loop as _shortest_path)."""
    m, B, R = stage.shape
    work = _Work(B, R)
    acc = stage[0].copy()
    back = np.zeros((m, B, R), dtype=int)
    for k in range(1, m):
        tot = acc[:, :, None] + _transition_cost(
            robot, opts, rs, dr, qz, ds[k - 1], speed[k], k, work
        )
        back[k] = np.argmin(tot, axis=1)
        acc = np.take_along_axis(tot, back[k][:, None, :], axis=1)[:, 0] + stage[k]
    return acc, back


def _compiled_sweep(robot, opts, rs, dr, qz, ds, speed, stage):
    m = stage.shape[0]
    v_max, jump_lim, scale = np.full(m, np.inf), np.zeros(m), np.zeros(m)
    vthr = np.zeros((m, qz.shape[1]))
    for k in range(1, m):
        v_max[k], jump_lim[k], rate, scale[k] = _stage_scalars(robot, opts, rs, ds[k - 1], speed[k])
        vthr[k] = robot.velocity_limit / rate
    return forward_sweep(qz, stage, dr, vthr, v_max, opts.w_rate, ds, scale, jump_lim)


@pytest.mark.parametrize("name", ["suspended7", "puma-rail"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_sweep_agrees_bit_for_bit_on_random_lattices(name, seed):
    """Random joint values (some jumps, some nodes infeasible, ties from repeated values): the
    accumulated costs and every back pointer are identical."""
    robot = robots.load(name)
    rng = np.random.default_rng(seed)
    opts = RedundancyOptions()
    m, B, R, dof = 25, 4, 12, robot.dof
    lo, hi = robot.redundancy_range
    rs = np.linspace(lo, hi, R) if robot.redundancy == "rail" else np.linspace(-np.pi, np.pi, R)
    dr = rs[None, :] - rs[:, None]
    if robot.redundancy == "arm_angle":
        dr = wrap_angle(dr)
    qz = rng.normal(0.0, 0.05, (m, dof, B, R)).cumsum(axis=0)
    qz[:, :, :, R // 2] = qz[:, :, :, 0]  # ties between grid columns
    qz[rng.random((m, dof, B, R)) < 0.003] += 3.0  # jumps
    stage = rng.random((m, B, R))
    stage[rng.random((m, B, R)) < 0.1] = np.inf
    ds = rng.uniform(0.005, 0.02, m - 1)
    speed = rng.uniform(0.1, 0.4, m)
    acc_r, back_r = _reference_sweep(robot, opts, rs, dr, qz, ds, speed, stage)
    acc_c, back_c = _compiled_sweep(robot, opts, rs, dr, qz, ds, speed, stage)
    assert np.isfinite(acc_r).any() and not np.isfinite(acc_r).all()
    np.testing.assert_array_equal(back_c, back_r)
    assert np.array_equal(acc_c, acc_r) and acc_c.tobytes() == acc_r.tobytes()


def test_sweep_of_an_all_infeasible_lattice_gives_none():
    robot = robots.load("suspended7")
    m, B, R = 5, 2, 6
    stage = np.full((m, B, R), np.inf)
    qz = np.zeros((m, robot.dof, B, R))
    rs = np.linspace(-np.pi, np.pi, R)
    dr = wrap_angle(rs[None, :] - rs[:, None])
    ds, speed = np.full(m - 1, 0.01), np.full(m, 0.2)
    args = (robot, RedundancyOptions(), rs, dr, qz, ds, speed, stage)
    acc_c, back_c = _compiled_sweep(*args)
    acc_r, back_r = _reference_sweep(*args)
    np.testing.assert_array_equal(back_c, back_r)
    assert np.all(np.isinf(acc_c)) and np.all(np.isinf(acc_r))
    assert _shortest_path(stage, lambda k, alive: np.zeros((alive.size, R, R))) is None


def _case_inputs(case: str):
    if case == "seed002":
        robot = robots.load("puma-rail")
        st = resample(seed002_puma_path().strokes[0], 0.001, default_speed=0.25)
    elif case == "square":  # half its branches die within the first stages
        from benchmarks.cases import SPEED_S7, scaling_path

        robot = robots.load("suspended7")
        stroke = scaling_path(1, "square").strokes[0]
        st = resample(stroke, 0.001, default_speed=SPEED_S7, blend_radius=0.01)
    else:
        c = build_case(case)
        robot = robots.load(c.robot)
        st = resample(c.path.strokes[0], 0.001, default_speed=c.speed)
    return robot, tcp_poses(st.points, st.axes), st.s, st.speed


@pytest.mark.parametrize("case", ["corners-rectangle", "s000-circle", "seed002", "square"])
def test_dynamic_programme_compiled_equals_reference(case):
    """Whole dynamic programme on real strokes (arm angle and rail): same branch, same r (the
    numpy sweep skips the branches that died; the compiled one sweeps them all)."""
    robot, T, s, speed = _case_inputs(case)
    opts = RedundancyOptions()
    ref = dynamic_programme(robot, T, s, speed, opts, compiled=False)
    fast = dynamic_programme(robot, T, s, speed, opts, compiled=True)
    assert ref is not None and fast is not None
    assert ref[0] == fast[0]
    assert ref[1].tobytes() == fast[1].tobytes()


LOAD_RULE_SCRIPT = """
import sys
from planner.redundancy import dynamic_programme as dp
small = dp._compiled_pays(1000)
large = dp._compiled_pays(10**9)
dp._numpy_spent_s = dp.COMPILE_AFTER_S  # numpy sweeps done so far reach the rent
after = dp._compiled_pays(1000)
print(small, large, after, "numba" in sys.modules)
"""


def test_the_compiled_sweep_is_used_once_it_pays():
    """A small sweep stays numpy (no numba import); a large one, or one after enough numpy
    work, switches; with numba imported (this test process) it is used at once."""
    import subprocess
    import sys
    from pathlib import Path

    from planner.redundancy.dynamic_programme import _compiled_pays

    root = Path(__file__).resolve().parent.parent
    out = subprocess.run(
        [sys.executable, "-c", LOAD_RULE_SCRIPT], cwd=root, capture_output=True, text=True
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["False", "True", "True", "False"]
    import numba  # noqa: F401  (imported: the kernels are there to take at no extra cost)

    assert _compiled_pays(1)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_the_sweep_skipping_dead_branches_finds_the_reference_path(seed):
    """Random lattices where branches die (every node of a stage inf) at random stages: the
    sweep over the live branches only gives the branch and grid path of the full reference
    sweep (its accumulated costs and back pointers backtracked)."""
    from planner.redundancy.dynamic_programme import _backtrack

    robot = robots.load("suspended7")
    rng = np.random.default_rng(seed)
    opts = RedundancyOptions()
    m, B, R = 30, 6, 10
    rs = np.linspace(-np.pi, np.pi, R)
    dr = wrap_angle(rs[None, :] - rs[:, None])
    qz = np.cumsum(rng.normal(0.0, 0.05, (m, robot.dof, B, R)), axis=0)
    ds, speed = np.full(m - 1, 0.01), np.full(m, 0.2)
    stage = rng.uniform(0.0, 1.0, (m, B, R))
    stage[rng.uniform(size=stage.shape) < 0.3] = np.inf
    for b, k in zip(rng.choice(B, 3, replace=False), rng.integers(1, m, 3)):
        stage[k, b] = np.inf  # branch b dies at stage k
    acc, back = _reference_sweep(robot, opts, rs, dr, qz, ds, speed, stage)
    work = _Work(B, R)

    def transition(k, alive):
        return _transition_cost(robot, opts, rs, dr, qz[:, :, alive], ds[k - 1], speed[k], k, work)

    got, ref = _shortest_path(stage, transition), _backtrack(acc, back)
    assert ref is not None and got is not None
    assert got[0] == ref[0] and np.array_equal(got[1], ref[1])
    assert (~np.isfinite(acc).any(axis=1)).any()  # a branch died: every node of it inf
