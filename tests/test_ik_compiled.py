"""The compiled IK (``robots.ik_compiled``, numba) against its numpy reference.

Oracle: ``Robot._solve_reference``, the numpy path every other IK test checks against Drake,
EAIK, IK-Geo and RTB fixtures.  On seeded random configurations, on their singular sets (the
splits of SRS, OPW and UR wrists, stretched arms), on random poses out of reach and on every
accepted argument form, the compiled ``ik_all`` / ``ik_branch`` / ``ik`` must return the same
NaN pattern and the same values to 1e-12 rad (m) (they are bit-identical where measured; the
tolerance is the stated bound, not a measured one).  Bad input must still raise the reference's
error naming the argument.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import robots
from benchmarks.ik_peers import KUKA_R800, UR5
from robots import ik_cache, ik_compiled
from robots.errors import InputError, PoseError
from robots.families import SRSArm, URArm
from robots.model import Robot

TOL = 1e-12
N = 3000


def _kernel_robots() -> list[Robot]:
    """Every bundled robot with a kernel, and the two EAIK peer arms (other lengths)."""
    out = [r for r in map(robots.load, robots.bundled_names()) if r._compiled is not None]
    eye = np.eye(4)
    out.append(dataclasses.replace(robots.load("suspended7"), name="r800", arm=SRSArm(KUKA_R800)))
    out.append(dataclasses.replace(robots.load("spray6"), name="ur5", arm=URArm(UR5), tool=eye))
    return out


ROBOTS = _kernel_robots()
IDS = [r.name for r in ROBOTS]


def test_every_family_with_a_kernel_is_covered() -> None:
    kinds = {r.kind for r in ROBOTS}
    assert {"srs", "ur", "opw"} <= kinds
    assert any(r.rail is not None for r in ROBOTS)  # kr6r700 rides a rail
    assert robots.load("puma-rail")._compiled is None  # no kernel: the reference runs


def _same(a: np.ndarray, b: np.ndarray) -> None:
    assert a.shape == b.shape
    np.testing.assert_array_equal(np.isnan(a), np.isnan(b))
    if np.isfinite(b).any():
        assert np.nanmax(np.abs(a - b)) <= TOL


def _configs(robot: Robot, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng([seed, len(robot.name)])
    return rng.uniform(robot.lower, robot.upper, size=(n, robot.dof))


def _singular(robot: Robot, q: np.ndarray) -> np.ndarray:
    """The configurations moved onto their family's singular sets (a third each)."""
    q = q.copy()
    k = len(q) // 3
    if robot.kind == "srs":
        q[:k, 1] = 0.0  # sin q2 = 0: q1 + q3 split
        q[k : 2 * k, 5] = 0.0  # sin q6 = 0: q5 + q7 split
        q[2 * k :, 3] = 0.0  # q4 = 0: the arm stretched
    elif robot.kind == "ur":
        q[:k, 4] = 0.0  # sin theta5 = 0: the wrist fallback
        q[k : 2 * k, 2] = 0.0  # theta3 = 0: the arm stretched
    else:
        q[:k, 4] = 0.0  # sin th5 = 0: th4 + th6 split
        q[k : 2 * k, 2] = -robot.arm.geom.psi3  # sin(th3 + psi3) = 0: stretched
    return np.clip(q, robot.lower, robot.upper)


@pytest.mark.parametrize("robot", ROBOTS, ids=IDS)
@pytest.mark.parametrize("where", ["regular", "singular"])
def test_ik_all_and_every_branch_match_the_reference(robot: Robot, where: str) -> None:
    q = _configs(robot, N, 1)
    if where == "singular":
        q = _singular(robot, q)
    T, r = robot.fk(q), robot.redundancy_of(q)
    P = robot._compiled
    for limits in (True, False):
        ref = robot._solve_reference(T, r, None, limits)
        assert np.isfinite(ref).any()
        got = ik_compiled.solve(P, T, r, None, limits)
        assert got is not None  # the kernel ran: no silent fall-back to the reference
        _same(got, ref)
        _same(robot.ik_all(T, r, limits=limits), ref)
        for b in range(robot.n_branches):
            assert ik_compiled.solve(P, T, r, b, limits) is not None
            _same(robot.ik_branch(T, r, b, limits=limits), ref[:, b])


@pytest.mark.parametrize("robot", ROBOTS, ids=IDS)
def test_single_call_matches_the_reference(robot: Robot) -> None:
    q = _singular(robot, _configs(robot, 300, 2))[:100]
    q = np.concatenate([q, _configs(robot, 200, 3)])
    T, r = robot.fk(q), robot.redundancy_of(q)
    for i in range(len(q)):
        ri = None if r is None else float(r[i])
        ref = robot._solve_reference(T[i], ri, None, True)
        got = ik_compiled.single(robot._compiled, T[i], ri)
        assert got is not None  # the kernel ran
        _same(got, ref[~np.isnan(ref).any(axis=-1)])
        _same(robot.ik(T[i], ri), got)


@pytest.mark.parametrize("robot", ROBOTS, ids=IDS)
def test_random_poses_mostly_out_of_reach_match(robot: Robot) -> None:
    rng = np.random.default_rng(4)
    T = np.tile(np.eye(4), (N, 1, 1))
    a = rng.normal(size=(N, 4))
    a /= np.linalg.norm(a, axis=-1, keepdims=True)
    w, x, y, z = a.T  # random unit quaternions
    T[:, :3, :3] = np.stack(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    ).transpose(2, 0, 1)
    T[:, :3, 3] = robot.mount[:3, 3] + rng.uniform(-2.0, 2.0, size=(N, 3))
    r = None if robot.redundancy is None else rng.uniform(*robot.redundancy_range, size=N)
    _same(robot.ik_all(T, r), robot._solve_reference(T, r, None, True))


def test_argument_forms_match_the_reference() -> None:
    robot = robots.load("suspended7")
    q = _configs(robot, 12, 5)
    T, r = robot.fk(q), robot.redundancy_of(q)
    ref = robot._solve_reference(T, r, None, True)
    assert (
        ik_compiled.solve(robot._compiled, T.reshape(3, 4, 4, 4), r.reshape(3, 4), None, True)
        is not None
    )
    _same(robot.ik_all(T.reshape(3, 4, 4, 4), r.reshape(3, 4)), ref.reshape(3, 4, 8, 7))
    Tt = np.ascontiguousarray(np.swapaxes(T, -1, -2)).swapaxes(-1, -2)  # not C-contiguous
    _same(robot.ik_all(Tt, r), ref)
    for psi in (0.3, 1, np.float64(0.3), np.array(0.3)):
        _same(robot.ik_all(T, psi), robot._solve_reference(T, psi, None, True))
        _same(robot.ik(T[0], psi), robot.ik(T[0].tolist(), 0.3 if psi != 1 else 1.0))
    _same(robot.ik_all(T[0], r[0]), ref[0])  # one pose through ik_all


@pytest.mark.parametrize(
    ("T", "r", "error", "where"),
    [
        (np.full((4, 4), np.nan), 0.0, PoseError, "T"),
        (np.diag([1.0, 1.0, 2.0, 1.0]), 0.0, PoseError, "T"),
        (np.diag([1.0, 1.0, -1.0, 1.0]), 0.0, PoseError, "T"),
        (np.eye(3), 0.0, PoseError, "T"),
        (np.eye(4), np.nan, InputError, "redundancy"),
        (np.eye(4), "0", InputError, "redundancy"),
        (np.eye(4), None, InputError, "redundancy"),
        (np.eye(4), complex(1, 1), InputError, "redundancy"),
        (np.eye(4, dtype=complex), 0.0, InputError, "T"),
    ],
)
def test_bad_input_is_still_an_input_error(T: np.ndarray, r: object, error, where: str) -> None:
    robot = robots.load("suspended7")
    for call in (
        lambda: robot.ik(T, r),
        lambda: robot.ik_all(T, r),
        lambda: robot.ik_all(T[None], r),
    ):
        with pytest.raises(error) as info:
            call()
        assert info.value.where == where


def test_a_bad_pose_deep_in_a_batch_is_refused() -> None:
    robot = robots.load("spray6")
    T = robot.fk(_configs(robot, 50, 6))
    T[37, 0, 0] = np.inf
    with pytest.raises(PoseError):
        robot.ik_all(T)
    with pytest.raises(InputError) as info:
        robot.ik_all(T[:5], 0.1)  # no redundancy on this arm
    assert info.value.where == "redundancy"


def test_the_switch_off_runs_the_reference(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(ik_compiled, "ENABLED", False)
    assert ik_compiled.pack(robots.load("suspended7")) is None


def test_the_cache_stamp_follows_the_sources() -> None:
    assert not ik_cache.sync()  # the kernels are loaded: the stamp is current
    digest = ik_cache.source_hash()
    assert len(digest) == 64 and digest == ik_cache.source_hash()


def test_wrap_matches_numpy_on_the_edges() -> None:
    from robots.ik_kernels_base import wrap
    from robots.transforms import wrap_angle

    pi = math.pi
    xs = np.array(
        [pi, -pi, np.nextafter(pi, 4), np.nextafter(-pi, -4), 3 * pi, -3 * pi, 2 * pi, -2 * pi]
        + list(np.random.default_rng(7).uniform(-40, 40, 2000))
    )
    got = np.array([wrap(float(x)) for x in xs])
    np.testing.assert_array_equal(got, wrap_angle(xs))


def test_a_copy_with_another_arm_does_not_run_the_original_kernel() -> None:
    """The planner's pinned wrist copies the robot's cached properties onto a robot with another
    arm: the kernel packed for the original arm must not be used for it (its own pack, with the
    pin, is)."""
    from planner.redundancy.spin import WristPin, pinned_robot

    robot = robots.load("spray6")
    T = robot.fk(_configs(robot, 200, 8))
    assert robot._compiled is not None  # packed (and cached) before the copy
    pinned = pinned_robot(robot, WristPin(5, 0.25, 1.0))
    assert pinned._compiled is not None and pinned._compiled is not robot._compiled
    q = pinned.ik_all(T)
    _same(q, pinned._solve_reference(T, None, None, True))
    last = q[..., 5][~np.isnan(q[..., 5])]
    assert last.size and np.all(last == 0.25)
    _same(robot.ik_all(T), robot._solve_reference(T, None, None, True))  # the original unchanged


PINNED = ["suspended7", "spray6", "irb2400", "kr6r700"]


@pytest.mark.parametrize("name", PINNED)
@pytest.mark.parametrize("where", ["regular", "singular"])
def test_a_pinned_last_joint_matches_the_reference(name: str, where: str) -> None:
    """The free spin's pinned wrist (``planner.redundancy.spin``) on every family with a kernel
    (SRS, UR, OPW, an OPW arm on a rail): the kernel with the pin gives the reference's values
    and NaN pattern on every branch, with and without limits, batched and single."""
    from planner.redundancy.spin import WristPin, pinned_robot

    robot = robots.load(name)
    j = robot.arm_dof - 1
    pinned = pinned_robot(robot, WristPin(j, 0.5 * (robot.lower[j] + robot.upper[j]), 1.0))
    P = pinned._compiled
    assert P is not None and P[0, 5] == 1.0
    q = _configs(robot, N, 9)
    if where == "singular":
        q = _singular(robot, q)
    T, r = robot.fk(q), robot.redundancy_of(q)
    for limits in (True, False):
        ref = pinned._solve_reference(T, r, None, limits)
        assert np.isfinite(ref).any()
        got = ik_compiled.solve(P, T, r, None, limits)
        assert got is not None  # the kernel ran
        _same(got, ref)
        for b in range(robot.n_branches):
            _same(pinned.ik_branch(T, r, b, limits=limits), ref[:, b])
    for i in range(0, N, 97):
        ri = None if r is None else float(r[i])
        ref = pinned._solve_reference(T[i], ri, None, True)
        _same(pinned.ik(T[i], ri), ref[~np.isnan(ref).any(axis=-1)])


_POLICY = """
import sys, numpy as np, robots
from robots import model
r = robots.load("spray6")
T = r.fk(np.random.default_rng(0).uniform(r.lower, r.upper, (20_000, 6)))
r.ik(T[0]); r.ik_all(T[:100])
small = "numba" in sys.modules
calls = 0
while model._ik_compiled is None and calls < 20:
    r.ik_all(T); calls += 1
print(small, calls, "numba" in sys.modules)
"""


@pytest.mark.parametrize("switch", ["", "numpy"])
def test_numba_is_loaded_only_when_it_pays(switch: str) -> None:
    """A short run stays on numpy without importing numba; a long one switches after about
    ``COMPILE_AFTER_S`` of estimated reference work; ``SPRAYPLAN_IK=numpy`` never switches."""
    import os
    import subprocess
    import sys

    from robots.model import _REF_POSE_S, _REF_SINGLE_S, COMPILE_AFTER_S

    env = dict(os.environ, SPRAYPLAN_IK=switch)
    out = subprocess.run(
        [sys.executable, "-c", _POLICY], capture_output=True, text=True, env=env, check=True
    ).stdout.split()
    small, calls, loaded = out[0] == "True", int(out[1]), out[2] == "True"
    assert not small
    first = 2 * _REF_SINGLE_S + 99 * _REF_POSE_S  # ik(T[0]) and ik_all(T[:100])
    expected = math.ceil((COMPILE_AFTER_S - first) / (_REF_SINGLE_S + 19_999 * _REF_POSE_S))
    assert expected < 20
    if switch == "numpy":
        assert calls == 20 and not loaded
    else:
        assert calls == expected and loaded
