"""EAIK as a peer of the closed forms: the same arms, single calls and batches, one core.

EAIK (``pip install EAIK``, the ``bench`` extra; C++ through Python) solves 6R arms by
subproblem decomposition, and 7R arms with one joint held fixed.  Here, on two arms both sides
support:

``kuka-r800-q3``
    the SRS arm with KUKA LBR iiwa 7 R800 lengths; ours at a given arm angle (``Robot.ik`` /
    ``Robot.ik_all``, 8 branches), EAIK with joint 3 fixed at 0 (its 7R support);
``ur5``
    the UR5 (standard DH), ours ``Robot.ik`` / ``Robot.ik_all`` (8 branches), EAIK from the same
    DH table.

Our robots are the bundled ``suspended7`` / ``spray6`` with the arm's lengths replaced and no
mount or tool (their joint limits apply).  Poses come from each side's own forward kinematics of
seeded random joint vectors.  Out: per arm the single-call median latency (us) and the batched
rate (poses/s) of both, their ratios, and the issue 17 targets (single ``Robot.ik`` <= 5x
EAIK's single call; batched ``ik_all`` >= 2x EAIK's batched rate).  Without EAIK installed
:func:`run_peers` returns None and the rest of the IK benchmark runs as before.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import math
from collections.abc import Callable
from typing import Any

import numpy as np

import robots
from robots.families import SRSArm, URArm
from robots.model import Robot
from robots.srs_geometry import SRSGeometry
from robots.ur import URGeometry

#: KUKA LBR iiwa 7 R800 link lengths, m (KUKA datasheet: 340 mm base to shoulder, 400 mm shoulder
#: to elbow, 400 mm elbow to wrist, 126 mm wrist to flange).
KUKA_R800 = SRSGeometry(0.340, 0.400, 0.400, 0.126)
#: UR5 standard DH, m (Universal Robots' published DH parameters).
UR5 = URGeometry(d1=0.089159, a2=-0.425, a3=-0.39225, d4=0.10915, d5=0.09465, d6=0.0823)
#: Issue 17 targets.
TARGET_SINGLE_RATIO = 5.0  # Robot.ik single call / EAIK single call, at most
TARGET_BATCH_RATIO = 2.0  # ik_all batched rate / EAIK batched rate, at least
#: Seed of the random joint vectors. assumption: any fixed value.
SEED = 20_261_217


def eaik_available() -> bool:
    """Whether EAIK is installed."""
    return importlib.util.find_spec("eaik") is not None


def _our_robot(arm: str) -> Robot:
    """The bundled robot of the arm's family with the arm's lengths, no mount, no tool."""
    base, kin = (
        ("suspended7", SRSArm(KUKA_R800)) if arm == "kuka-r800-q3" else ("spray6", URArm(UR5))
    )
    eye = np.eye(4)
    return dataclasses.replace(robots.load(base), name=arm, arm=kin, mount=eye, tool=eye)


def _eaik_robot(arm: str) -> tuple[Any, int]:
    """The EAIK model of the arm and its number of joints in ``fwdKin``."""
    if arm == "kuka-r800-q3":
        from eaik.IK_HP import HPRobot

        g = KUKA_R800
        ez, ey, o = np.array([0.0, 0.0, 1.0]), np.array([0.0, 1.0, 0.0]), np.zeros(3)
        H = np.array([ez, ey, ez, -ey, ez, ey, ez])  # iiwa axes at q = 0 (arm stretched up)
        P = np.array([g.l_bs * ez, o, o, g.l_se * ez, g.l_ew * ez, o, o, g.l_wt * ez])
        return HPRobot(H, P, fixed_axes=[(2, 0.0)]), 7
    from eaik.IK_DH import DhRobot

    g = UR5
    alpha = np.array([math.pi / 2, 0.0, 0.0, math.pi / 2, -math.pi / 2, 0.0])
    a = np.array([0.0, g.a2, g.a3, 0.0, 0.0, 0.0])
    d = np.array([g.d1, 0.0, 0.0, g.d4, g.d5, g.d6])
    return DhRobot(alpha, a, d), 6


#: The IK benchmark's timers: ``best_rate(fn, n) -> (poses/s, result)`` and
#: ``latency_us(call, n) -> {"median_us", ...}`` (passed in: that module imports this one).
Timers = tuple[Callable[..., tuple[float, Any]], Callable[..., dict[str, float]]]


def _ours(arm: str, n_batch: int, n_single: int, timers: Timers) -> dict[str, float]:
    """Our single-call median latency (us) and batched rate (poses/s) on the arm."""
    _best_rate, _latency_us = timers
    robot = _our_robot(arm)
    rng = np.random.default_rng([SEED, 1])
    q = robot.lower + rng.random((n_batch, robot.dof)) * (robot.upper - robot.lower)
    T = robot.fk(q)
    r = robot.redundancy_of(q)
    if r is None:
        single = _latency_us(lambda i: robot.ik(T[i]), n_single)
    else:
        single = _latency_us(lambda i: robot.ik(T[i], float(r[i])), n_single)
    rate, _ = _best_rate(lambda: robot.ik_all(T, r), n_batch)
    return {"single_us": single["median_us"], "batched_poses_per_s": rate}


def _peer(arm: str, n_batch: int, n_single: int, timers: Timers) -> dict[str, float]:
    """EAIK's single-call median latency (us) and batched rate (poses/s, one thread)."""
    _best_rate, _latency_us = timers
    model, dof = _eaik_robot(arm)
    rng = np.random.default_rng([SEED, 2])
    q = rng.uniform(-math.pi, math.pi, (n_batch, dof))
    if dof == 7:
        q[:, 2] = 0.0  # the fixed joint
    poses = [model.fwdKin(x) for x in q]
    single = _latency_us(lambda i: model.IK(poses[i]), n_single)
    rate, _ = _best_rate(lambda: model.IK_batched(poses, 1), n_batch)
    return {"single_us": single["median_us"], "batched_poses_per_s": rate}


def run_peers(n_batch: int, n_single: int, timers: Timers) -> list[dict] | None:
    """Both arms against EAIK (``timers`` of the IK benchmark), or None without EAIK."""
    if not eaik_available():
        return None
    import eaik

    out = []
    for arm in ("kuka-r800-q3", "ur5"):
        ours = _ours(arm, n_batch, n_single, timers)
        peer = _peer(arm, n_batch, n_single, timers)
        out.append(
            {
                "arm": arm,
                "eaik_version": getattr(eaik, "__version__", "unknown"),
                "ours": ours,
                "eaik": peer,
                "single_ratio": ours["single_us"] / peer["single_us"],
                "batched_ratio": ours["batched_poses_per_s"] / peer["batched_poses_per_s"],
            }
        )
    return out


def peer_targets(peers: list[dict] | None) -> list[dict]:
    """The issue 17 targets per arm, in the IK benchmark's target format."""
    out = []
    for p in peers or []:
        out.append(
            {
                "robot": p["arm"],
                "name": "single Robot.ik / EAIK single call",
                "target": TARGET_SINGLE_RATIO,
                "unit": "x",
                "op": "<=",
                "measured": p["single_ratio"],
                "met": bool(p["single_ratio"] <= TARGET_SINGLE_RATIO),
            }
        )
        out.append(
            {
                "robot": p["arm"],
                "name": "batched ik_all rate / EAIK batched rate",
                "target": TARGET_BATCH_RATIO,
                "unit": "x",
                "op": ">=",
                "measured": p["batched_ratio"],
                "met": bool(p["batched_ratio"] >= TARGET_BATCH_RATIO),
            }
        )
    return out


def peer_markdown(peers: list[dict] | None) -> list[str]:
    """Markdown lines of the comparison (a note when EAIK is not installed)."""
    if peers is None:
        return ["", "EAIK not installed (`pip install -e .[bench]`): no peer comparison."]
    lines = [
        "",
        "| arm | Robot.ik single [us] | EAIK single [us] | ratio | Robot.ik_all [poses/s] "
        "| EAIK batched [poses/s] | ratio |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for p in peers:
        o, e = p["ours"], p["eaik"]
        lines.append(
            f"| {p['arm']} | {o['single_us']:.1f} | {e['single_us']:.1f} | {p['single_ratio']:.2f} "
            f"| {o['batched_poses_per_s']:,.0f} | {e['batched_poses_per_s']:,.0f} "
            f"| {p['batched_ratio']:.2f} |"
        )
    return lines


__all__ = ["KUKA_R800", "UR5", "eaik_available", "peer_markdown", "peer_targets", "run_peers"]
