"""Collision scene: robot capsules, spray-gun body, workpiece meshes and booth boxes.

What is modelled
----------------
* The robot's links are the capsules of its robot file (``robot.capsules``); a capsule moves with
  one chain frame (frame 0 = the DH base, k = arm joint k after its motion, ``arm_dof + 1`` = the
  flange).  The spray-gun body is the robot file's capsule named ``"gun"`` or ``"tool"``; a robot
  without one gets :data:`DEFAULT_GUN` built from its tool offset.  The spray cone itself is not an
  object: it is allowed to approach the part (the standoff); the gun body and links keep clearance.
* Obstacles are :class:`BoxObstacle` (booth walls, ceiling, conveyor) and :class:`MeshObstacle`
  (the workpiece, any triangle soup: watertight or not).  A job file lists them as
  ``[[scene.box]]`` and ``[[scene.mesh]]`` tables (mm, degrees;
  :func:`planner.io.scene.scene_from_job`).

Pairs
-----
Every robot capsule is paired with every obstacle.  Robot-robot pairs are checked only with
``self_collision=True``; then each capsule's pairs with the capsules of *adjacent frames* are left
out once, when the scene is built: frames are ranked by the sorted distinct capsule frames, and two
capsules whose ranks differ by at most one (or share a frame) always touch at their common joint
(suspended7: column-upper_arm, upper_arm-forearm, forearm-wrist, wrist-gun).  Pairs in contact at
every one of :data:`ALWAYS_SAMPLES` random configurations are left out as well (they share a
joint in the robot's geometry; puma-rail's column and forearm).  ``exclude`` removes further named
pairs; :attr:`Scene.excluded` lists the robot-robot pairs left out and why.

The signed distances are exact (:mod:`planner.collision.geometry`); meshes are searched through
a bounding-sphere hierarchy (:mod:`planner.collision.mesh_tree`).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from planner.collision.fcl_check import FclModels, fcl_collide, fcl_models
from planner.collision.geometry import _point_box_sd, _seg_box, _seg_seg, _unit
from planner.collision.mesh_tree import _CompiledBox, _CompiledMesh
from planner.collision.obstacles import (
    BoxObstacle,
    MeshObstacle,
    Obstacle,
    _check_mesh,
    check_base,
)
from robots.errors import InputError
from robots.model import Capsule, Robot

__all__ = ["Scene", "Collision", "DistanceRows", "DEFAULT_GUN"]

#: Samples evaluated per batch (bounds the temporary arrays to some tens of MB). assumption.
CHUNK = 2048
#: Default gun body for robots whose file has no "gun"/"tool" capsule: from the flange along the
#: TCP direction to this share of the flange-TCP distance, with this radius. assumption: a
#: typical air-spray gun body (the last 30 % is the nozzle and the cone, allowed near the part).
DEFAULT_GUN = (0.7, 0.04)
#: Random configurations (and their seed) used once per scene to find robot-robot pairs that are
#: in contact everywhere (left out). assumption: 256 samples; a pair touching in all of them
#: shares a joint.
ALWAYS_SAMPLES = 256
ALWAYS_SEED = 20_251_212


@dataclass(frozen=True)
class Collision:
    """A contact found along a trajectory.

    Attributes
    ----------
    pair : tuple[str, str]
        Robot capsule and obstacle (or second capsule) of the deepest penetration over the
        contact (the pair that ``depth`` belongs to).
    time : float
        First time of contact, s.
    sample : int
        Index of the first output sample in contact (or just after the contact for a contact
        found between samples).
    depth : float
        Largest penetration depth over the contact, m (>= 0).
    deepest_time : float
        Time of that deepest penetration, s (NaN: not recorded).
    """

    pair: tuple[str, str]
    time: float
    sample: int
    depth: float
    deepest_time: float = float("nan")

    def as_dict(self) -> dict:
        return {
            "pair": list(self.pair),
            "time_s": self.time,
            "sample": self.sample,
            "depth_mm": self.depth * 1000.0,
            "deepest_time_s": self.deepest_time,
        }


def contact_run(touching: np.ndarray, d: np.ndarray) -> tuple[int, int] | None:
    """The first run of touching instants (time-sorted): (its first index, the index of its
    deepest penetration, i.e. least d), or None without contact."""
    contact = np.nonzero(touching)[0]
    if not contact.size:
        return None
    i = j = int(contact[0])
    while j + 1 < d.size and touching[j + 1]:
        j += 1
    return i, i + int(np.argmin(d[i : j + 1]))


@dataclass(frozen=True)
class DistanceRows:
    """Linearised clearance rows for the redundancy QP: ``jac @ dq >= lower`` keeps ``d >= margin``.

    K rows, one per (sample, pair) closer than the influence distance.

    Attributes
    ----------
    sample : np.ndarray
        (K,) sample index into the q batch.
    pair : np.ndarray
        (K,) index into :attr:`Scene.pair_names`.
    d : np.ndarray
        (K,) signed distance, m.
    normal : np.ndarray
        (K, 3) unit normal: moving the robot witness point along it increases d.
    p_robot, p_other : np.ndarray
        (K, 3) witness points, m (world).
    jac : np.ndarray
        (K, dof) dd/dq = n^T (J_p(p_robot) - J_p(p_other)) (second term for robot-robot pairs).
    lower : np.ndarray
        (K,) margin - d.
    dr : np.ndarray | None
        (K,) dd/dr = jac @ dq/dr when ``dq_dr`` was given.
    """

    sample: np.ndarray
    pair: np.ndarray
    d: np.ndarray
    normal: np.ndarray
    p_robot: np.ndarray
    p_other: np.ndarray
    jac: np.ndarray
    lower: np.ndarray
    dr: np.ndarray | None = None


@dataclass
class _Pairs:
    """Dense per-(sample, pair) results of one evaluation."""

    d: np.ndarray  # (N, P)
    exact: np.ndarray  # (N, P)
    n: np.ndarray  # (N, P, 3)
    p_robot: np.ndarray  # (N, P, 3)
    p_other: np.ndarray  # (N, P, 3)


def _check_times(t: Any, n: int) -> np.ndarray:
    try:
        t = np.asarray(t, dtype=float)
    except (TypeError, ValueError):
        raise InputError("expected a numeric array of times", where="t") from None
    if t.shape != (n,):
        raise InputError(f"expected {n} sample times, found shape {t.shape}", where="t")
    if not np.all(np.isfinite(t)):
        raise InputError("expected finite times, found NaN or Inf", where="t")
    if n > 1 and np.any(np.diff(t) <= 0):
        raise InputError("expected strictly increasing times", where="t")
    return t


def _check_obstacles(obstacles: tuple[Obstacle, ...]) -> None:
    """InputError for anything but a BoxObstacle or a MeshObstacle with a valid mesh."""
    for ob in obstacles:
        if isinstance(ob, MeshObstacle):
            _check_mesh(ob.mesh, ob.source or ob.name, ob.where)
        elif not isinstance(ob, BoxObstacle):
            raise InputError(
                f"expected BoxObstacle or MeshObstacle, found {type(ob).__name__}",
                where="obstacles",
            )


def _scene_capsules(robot: Robot, gun: Capsule | None) -> list[Capsule]:
    """The robot's capsules with the gun body: ``gun`` replacing the file's "gun"/"tool" capsule,
    else the file's own, else :data:`DEFAULT_GUN` along the tool's TCP offset."""
    caps = list(robot.capsules)
    has_gun = any(c.name in ("gun", "tool") for c in caps)
    if gun is not None:
        if gun.frame != robot.arm_dof + 1:
            raise InputError(
                f"expected the gun capsule in the flange frame {robot.arm_dof + 1}, "
                f"found frame {gun.frame}",
                where="gun",
            )
        caps = [c for c in caps if c.name not in ("gun", "tool")] + [gun]
    elif not has_gun:
        share, radius = DEFAULT_GUN
        tip = robot.tool[:3, 3] * share
        caps.append(Capsule(robot.arm_dof + 1, np.zeros(3), tip, radius, "gun"))
    return caps


class Scene:
    """Robot capsules (links and gun body) against booth boxes and workpiece meshes.

    Parameters
    ----------
    robot : Robot
    obstacles : iterable of BoxObstacle | MeshObstacle
        World frame, m.
    gun : Capsule | None
        Gun body in the flange frame; default: the robot's capsule named "gun" or "tool", else
        :data:`DEFAULT_GUN` along the tool's TCP offset.
    self_collision : bool
        Also check robot-robot pairs (adjacent frames excluded, see the module notes).
    exclude : iterable of (str, str)
        Further pairs (capsule or obstacle names, either order) never checked.
    check_base_inside : bool
        Raise InputError when an obstacle contains the robot base.

    Raises
    ------
    InputError
        A capsule frame outside 0..arm_dof+1, duplicate names, an obstacle containing the base.
    """

    def __init__(
        self,
        robot: Robot,
        obstacles: Iterable[Obstacle] = (),
        *,
        gun: Capsule | None = None,
        self_collision: bool = False,
        exclude: Iterable[tuple[str, str]] = (),
        check_base_inside: bool = True,
    ):
        self.robot = robot
        self.obstacles: tuple[Obstacle, ...] = tuple(obstacles)
        _check_obstacles(self.obstacles)
        if check_base_inside:
            check_base(robot, self.obstacles)
        caps = _scene_capsules(robot, gun)
        self.self_collision = bool(self_collision)
        self._setup_capsules(caps)
        self._check_unique_names()
        # the robot file's never-touching pairs (collision_exclude), then the caller's
        excl = {
            frozenset(p) for p in tuple(getattr(robot, "collision_exclude", ())) + tuple(exclude)
        }
        # pairs: (capsule index, kind, other index); kind 0 = box, 1 = mesh, 2 = capsule
        self._boxes = [
            (i, _CompiledBox(o)) for i, o in enumerate(self.obstacles) if isinstance(o, BoxObstacle)
        ]
        self._meshes = [
            (i, _CompiledMesh(o.mesh))
            for i, o in enumerate(self.obstacles)
            if isinstance(o, MeshObstacle)
        ]
        pairs = self._obstacle_pairs(excl)
        #: robot-robot pairs left out, with the reason
        self.excluded: dict[tuple[str, str], str] = {}
        if self.self_collision:
            pairs += self._self_pairs(excl)
        self._pairs = np.array(pairs, dtype=int).reshape(-1, 3)
        if self.self_collision:
            self._drop_always_touching()
        self.pair_names: tuple[tuple[str, str], ...] = tuple(
            (
                self.capsules[ci].name,
                self.obstacles[self._boxes[o][0]].name
                if k == 0
                else self.obstacles[self._meshes[o][0]].name
                if k == 1
                else self.capsules[o].name,
            )
            for ci, k, o in self._pairs
        )
        self._fcl: FclModels | None = None

    def _check_unique_names(self) -> None:
        """InputError when two capsules or obstacles share a name (pairs are named by them)."""
        names = [c.name for c in self.capsules] + [o.name for o in self.obstacles]
        if len(set(names)) != len(names):
            dup = sorted({x for x in names if names.count(x) > 1})
            raise InputError(
                f"expected unique capsule and obstacle names, found duplicates {dup}",
                where="obstacles",
            )

    def _obstacle_pairs(self, excl: set[frozenset]) -> list[tuple[int, int, int]]:
        """Every capsule with every box (kind 0) and mesh (kind 1), less the excluded names."""
        pairs: list[tuple[int, int, int]] = []
        for ci, cap in enumerate(self.capsules):
            for bi, (oi, _) in enumerate(self._boxes):
                if frozenset((cap.name, self.obstacles[oi].name)) not in excl:
                    pairs.append((ci, 0, bi))
            for mi, (oi, _) in enumerate(self._meshes):
                if frozenset((cap.name, self.obstacles[oi].name)) not in excl:
                    pairs.append((ci, 1, mi))
        return pairs

    def _self_pairs(self, excl: set[frozenset]) -> list[tuple[int, int, int]]:
        """Robot-robot pairs (kind 2) of capsules on non-adjacent frames, less the excluded names;
        the adjacent ones are recorded in :attr:`excluded`."""
        pairs: list[tuple[int, int, int]] = []
        frames = sorted({c.frame for c in self.capsules})
        rank = {f: k for k, f in enumerate(frames)}
        for i in range(len(self.capsules)):
            for j in range(i + 1, len(self.capsules)):
                a, b = self.capsules[i], self.capsules[j]
                if abs(rank[a.frame] - rank[b.frame]) <= 1:
                    # adjacent frames always touch at their joint
                    self.excluded[(a.name, b.name)] = "adjacent frames"
                elif frozenset((a.name, b.name)) not in excl:
                    pairs.append((i, 2, j))
        return pairs

    def _drop_always_touching(self) -> None:
        """Leave out robot-robot pairs in contact at every one of ALWAYS_SAMPLES random
        configurations (seeded, within the limits): they share a joint in the robot's geometry
        (e.g. a capsule starting at the previous link's joint), so their distance carries no
        information and their rows would only push against the kinematics."""
        self_rows = np.nonzero(self._pairs[:, 1] == 2)[0]
        if self_rows.size == 0:
            return
        rng = np.random.default_rng(ALWAYS_SEED)
        q = rng.uniform(self.robot.lower, self.robot.upper, (ALWAYS_SAMPLES, self.robot.dof))
        A, B, _ = self.segments(q)
        drop = []
        for p in self_rows:
            ci, _, cj = self._pairs[p]
            dist, _, _ = _seg_seg(A[:, ci], B[:, ci], A[:, cj], B[:, cj])
            if np.all(dist - self.radii[ci] - self.radii[cj] < 0.0):
                drop.append(p)
                self.excluded[(self.capsules[ci].name, self.capsules[cj].name)] = (
                    "always in contact"
                )
        self._pairs = np.delete(self._pairs, drop, axis=0)

    # ------------------------------------------------------------------ capsules and kinematics
    def _setup_capsules(self, caps: list[Capsule]) -> None:
        robot = self.robot
        off = 1 if robot.rail is not None else 0
        chain = robot.chain
        idx, p0, p1, rad = [], [], [], []
        for c in caps:
            if not 0 <= c.frame <= robot.arm_dof + 1:
                raise InputError(
                    f"capsule {c.name!r}: expected a frame 0..{robot.arm_dof + 1}, found {c.frame}",
                    source=robot.source or robot.name,
                )
            if c.frame == 0:
                X = robot.mount
                k = 0 if robot.rail is not None else -1  # -1: static (no rail)
            elif c.frame <= robot.arm_dof:
                X, k = np.eye(4), c.frame - 1 + off
            else:
                X, k = np.eye(4), chain.dof  # joint_frames entry of the flange
            a = X[:3, :3] @ np.asarray(c.p0, float) + X[:3, 3]
            b = X[:3, :3] @ np.asarray(c.p1, float) + X[:3, 3]
            idx.append(k)
            p0.append(a)
            p1.append(b)
            rad.append(float(c.radius))
        self.capsules: tuple[Capsule, ...] = tuple(caps)
        self._cap_index = np.array(idx, dtype=int)
        self._cap_p0 = np.array(p0)
        self._cap_p1 = np.array(p1)
        self.radii = np.array(rad)
        # the chain joints moving each capsule (joints 0..m, m = the capsule's chain joint)
        m = np.where(self._cap_index == chain.dof, chain.dof - 1, self._cap_index)
        self._cap_last_joint = m
        self._axes = np.array([j.axis for j in chain.joints], dtype=float)
        self._revolute = np.array([j.kind == "revolute" for j in chain.joints])
        self._q_index = np.array([j.q_index for j in chain.joints], dtype=int)

    def segments(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """World core segments of every capsule.

        Parameters
        ----------
        q : np.ndarray
            (N, dof) joint values (rad, m).

        Returns
        -------
        A, B : np.ndarray
            (N, C, 3) end points, m.
        frames : np.ndarray
            (N, dof + 2, 4, 4) the chain's joint frames (for Jacobians).
        """
        F = self.robot.chain.joint_frames(q)
        N = q.shape[0]
        C = len(self.capsules)
        A = np.empty((N, C, 3))
        B = np.empty((N, C, 3))
        for ci in range(C):
            k = self._cap_index[ci]
            if k < 0:
                T = np.broadcast_to(np.eye(4), (N, 4, 4))
            else:
                T = F[:, k]
            A[:, ci] = T[:, :3, :3] @ self._cap_p0[ci] + T[:, :3, 3]
            B[:, ci] = T[:, :3, :3] @ self._cap_p1[ci] + T[:, :3, 3]
        return A, B, F

    def point_jacobian(self, frames: np.ndarray, capsule: np.ndarray, p: np.ndarray) -> np.ndarray:
        """Linear-velocity Jacobians of points rigidly attached to capsules.

        Geometric Jacobian from the same joint frames the FK uses: column j is
        ``z_j x (p - o_j)`` for a revolute joint and ``z_j`` for a prismatic one, for the joints
        that move the capsule (exact, no finite-difference step or pinocchio frame bookkeeping;
        the tests check it against finite differences of the FK).

        Parameters
        ----------
        frames : np.ndarray
            (K, dof + 2, 4, 4) joint frames of each row's configuration (:meth:`segments`).
        capsule : np.ndarray
            (K,) capsule index.
        p : np.ndarray
            (K, 3) world points, m.

        Returns
        -------
        np.ndarray
            (K, 3, dof) in robot joint order (m/rad or m/m).
        """
        return self._columns_point(frames, np.asarray(capsule, dtype=int), p).transpose(0, 2, 1)

    def _columns(self, cols: np.ndarray) -> np.ndarray:
        """(K, nj, 3) chain-order columns -> (K, dof, 3) robot joint order."""
        out = np.zeros((cols.shape[0], self.robot.dof, 3))
        out[:, self._q_index] = cols
        return out

    # ------------------------------------------------------------------ evaluation
    def _evaluate(self, q: np.ndarray, mode: str, cutoff: float) -> _Pairs:
        """Signed distances of every pair at every sample (exact where it matters).

        mode ``"min"``: exact for every pair that can be the sample's minimum; ``"cut"``: exact for
        every pair whose distance is <= cutoff.  Pruned entries hold a lower bound (> threshold).
        """
        out = []
        for lo in range(0, q.shape[0], CHUNK):
            out.append(self._evaluate_chunk(q[lo : lo + CHUNK], mode, cutoff))
        return _Pairs(
            *(
                np.concatenate([getattr(o, f) for o in out])
                for f in ("d", "exact", "n", "p_robot", "p_other")
            )
        )

    def _evaluate_chunk(self, q: np.ndarray, mode: str, cutoff: float) -> _Pairs:
        A, B, _ = self.segments(q)
        N, P = q.shape[0], self._pairs.shape[0]
        d = np.full((N, P), np.inf)
        exact = np.zeros((N, P), dtype=bool)
        nrm = np.zeros((N, P, 3))
        pr = np.zeros((N, P, 3))
        po = np.zeros((N, P, 3))
        res = _Pairs(d, exact, nrm, pr, po)
        if P == 0:
            return res
        lb, ub, local = self._bound_pairs(A, B, mode, res)
        if mode == "min":
            thr = np.minimum(np.min(ub, axis=1), cutoff)
        else:
            thr = np.full(N, cutoff)
        self._exact_pairs(A, B, thr, lb, local, res)
        return res

    def _bound_pairs(
        self, A: np.ndarray, B: np.ndarray, mode: str, res: _Pairs
    ) -> tuple[np.ndarray, np.ndarray, dict[int, tuple[np.ndarray, np.ndarray]]]:
        """Cheap bounds of every pair (capsule pairs exactly, into ``res``).

        Returns (lower bounds (N, P) m, upper bounds (N, P) m, box-frame core segments per box
        pair); mesh pairs get an upper bound only in mode ``"min"``."""
        N, P = A.shape[0], self._pairs.shape[0]
        r = self.radii
        d, exact, nrm, pr, po = res.d, res.exact, res.n, res.p_robot, res.p_other
        lb = np.full((N, P), -np.inf)
        ub = np.full((N, P), np.inf)
        local: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        for p, (ci, kind, oi) in enumerate(self._pairs):
            if kind == 0:
                bx = self._boxes[oi][1]
                a = (A[:, ci] - bx.p) @ bx.R
                b = (B[:, ci] - bx.p) @ bx.R
                local[p] = (a, b)
                half_len = 0.5 * np.linalg.norm(b - a, axis=-1)
                hb = np.broadcast_to(bx.h, a.shape)
                lb[:, p] = _point_box_sd(0.5 * (a + b), hb) - half_len - r[ci]
                ub[:, p] = np.minimum(_point_box_sd(a, hb), _point_box_sd(b, hb)) - r[ci]
            elif kind == 2:
                dist, c1, c2 = _seg_seg(A[:, ci], B[:, ci], A[:, oi], B[:, oi])
                # crossing cores: d = -(r1 + r2) exactly, separated along the common normal
                n_, ok = _unit(c1 - c2, 1e-12)
                alt, _ = _unit(np.cross(B[:, ci] - A[:, ci], B[:, oi] - A[:, oi]))
                n_ = np.where(ok[:, None], n_, alt)
                d[:, p] = dist - r[ci] - r[oi]
                exact[:, p] = True
                nrm[:, p] = n_
                pr[:, p] = c1 - r[ci] * n_
                po[:, p] = c2 + r[oi] * n_
                lb[:, p] = ub[:, p] = d[:, p]
            elif mode == "min":
                ub[:, p] = self._meshes[oi][1].upper_bound(A[:, ci], B[:, ci]) - r[ci]
        return lb, ub, local

    def _exact_pairs(
        self,
        A: np.ndarray,
        B: np.ndarray,
        thr: np.ndarray,
        lb: np.ndarray,
        local: dict[int, tuple[np.ndarray, np.ndarray]],
        res: _Pairs,
    ) -> None:
        """Exact distances (into ``res``) of the box and mesh pairs that can be within ``thr``
        (N,) m; pruned box entries hold their lower bound, pruned mesh entries the threshold."""
        r = self.radii
        d, exact, nrm, pr, po = res.d, res.exact, res.n, res.p_robot, res.p_other
        for p, (ci, kind, oi) in enumerate(self._pairs):
            if kind == 0:
                sel = np.nonzero(lb[:, p] <= thr)[0]
                d[:, p] = np.maximum(lb[:, p], thr)  # lower bound where pruned
                if sel.size == 0:
                    continue
                bx = self._boxes[oi][1]
                a, b = local[p]
                sd, n_, c, y = _seg_box(a[sel], b[sel], np.broadcast_to(bx.h, (sel.size, 3)))
                d[sel, p] = sd - r[ci]
                exact[sel, p] = True
                nw = n_ @ bx.R.T
                nrm[sel, p] = nw
                cw = c @ bx.R.T + bx.p
                pr[sel, p] = cw - r[ci] * nw
                po[sel, p] = y @ bx.R.T + bx.p
            elif kind == 1:
                mesh = self._meshes[oi][1]
                sd, n_, c, y, ex = mesh.query(A[:, ci], B[:, ci], np.maximum(thr, 0.0) + r[ci])
                d[:, p] = sd - r[ci]
                exact[:, p] = ex
                nrm[:, p] = n_
                pr[:, p] = c - r[ci] * n_
                po[:, p] = y

    def _check_q(self, q: np.ndarray, name: str = "q_samples") -> np.ndarray:
        q = self.robot.check_q(q, name)
        return q.reshape(-1, self.robot.dof) if q.ndim != 2 else q

    # ------------------------------------------------------------------ public queries
    def distances(self, q_samples: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Minimum signed distance per sample with its pair and witness points.

        Parameters
        ----------
        q_samples : np.ndarray
            (N, dof) joint values.

        Returns
        -------
        d : np.ndarray
            (N,) minimum signed distance, m (negative: penetration depth); +inf without pairs.
        pair : np.ndarray
            (N,) index into :attr:`pair_names` (-1 without pairs).
        witness : np.ndarray
            (N, 2, 3) robot point and obstacle (or second capsule) point, m.
        """
        q = self._check_q(q_samples)
        res = self._evaluate(q, "min", np.inf)
        return self._reduce(res)

    def _reduce(self, res: _Pairs) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        N = res.d.shape[0]
        if res.d.shape[1] == 0:
            return np.full(N, np.inf), np.full(N, -1), np.zeros((N, 2, 3))
        dd = np.where(res.exact, res.d, np.inf)
        k = np.argmin(dd, axis=1)
        idx = np.arange(N)
        w = np.stack([res.p_robot[idx, k], res.p_other[idx, k]], axis=1)
        return dd[idx, k], k, w

    def pair_distances(
        self, q_samples: np.ndarray, cutoff: float = np.inf
    ) -> tuple[np.ndarray, np.ndarray]:
        """Signed distance of every pair, exact up to ``cutoff`` (m).

        Returns
        -------
        d : np.ndarray
            (N, P), m; entries above ``cutoff`` may hold a lower bound (> cutoff).
        exact : np.ndarray
            (N, P) bool.
        """
        q = self._check_q(q_samples)
        res = self._evaluate(q, "cut", float(cutoff))
        return res.d, res.exact

    def first_collision(self, q_samples: np.ndarray, t: np.ndarray) -> Collision | None:
        """The first sample in contact (d < 0), or None.

        Parameters
        ----------
        q_samples : np.ndarray
            (N, dof).
        t : np.ndarray
            (N,) sample times, s.

        Returns
        -------
        Collision | None
            Time of the first sample in contact; depth, pair and deepest time of the deepest
            penetration over the run of consecutive samples in contact that starts there.
        """
        q = self._check_q(q_samples)
        t = _check_times(t, q.shape[0])
        res = self._evaluate(q, "cut", 0.0)
        d, pair, _ = self._reduce(res)
        run = contact_run(d < 0.0, d)
        if run is None:
            return None
        i, k = run
        return Collision(self.pair_names[pair[k]], float(t[i]), i, float(-d[k]), float(t[k]))

    def distance_rows(
        self, q: np.ndarray, influence: float, margin: float, *, dq_dr: np.ndarray | None = None
    ) -> DistanceRows:
        """Linearised minimum-distance rows of every pair closer than ``influence``.

        For a pair at signed distance d with unit normal n (gradient of d w.r.t. the robot
        witness point), ``dd/dq = n^T J_p(p_robot)`` (minus ``n^T J_p(p_other)`` for a second
        robot capsule).  J_p is the geometric point Jacobian of :meth:`point_jacobian` (exact,
        from the FK's own joint frames; equal to pinocchio's at the TCP, see the tests).  The row
        is the gradient of d where the closest points are unique (d > 0) or the deepest facet is
        unique (d < 0, envelope theorem on the support-function depth); where they are not (a
        link parallel to a face) d has a kink and the row is one of its one-sided gradients.

        Parameters
        ----------
        q : np.ndarray
            (dof,) or (N, dof).
        influence : float
            Rows for pairs with d < influence, m.
        margin : float
            Clearance to keep, m: row ``jac @ dq >= margin - d``.
        dq_dr : np.ndarray | None
            (N, dof) dq/dr per sample (:func:`clearance_slope`); adds ``dr = jac @ dq/dr``.

        Returns
        -------
        DistanceRows
        """
        if not (isinstance(influence, (int, float)) and math.isfinite(influence) and influence > 0):
            raise InputError(
                f"expected a finite influence distance > 0 m, found {influence!r}",
                where="influence",
            )
        if not (
            isinstance(margin, (int, float)) and math.isfinite(margin) and 0 <= margin < influence
        ):
            raise InputError(
                f"expected a margin in [0, influence) m, found {margin!r}", where="margin"
            )
        q = self._check_q(q, "q")
        res = self._evaluate(q, "cut", float(influence))
        close = res.exact & (res.d < influence)
        si, pi = np.nonzero(close)
        d = res.d[si, pi]
        n = res.n[si, pi]
        prob, poth = res.p_robot[si, pi], res.p_other[si, pi]
        _, _, F = self.segments(q)
        Fk = F[si]
        ci = self._pairs[pi, 0]
        Jr = self._columns_point(Fk, ci, prob)
        jac = np.einsum("kjc,kc->kj", Jr, n)
        second = self._pairs[pi, 1] == 2
        if second.any():
            Jo = self._columns_point(Fk[second], self._pairs[pi[second], 2], poth[second])
            jac[second] -= np.einsum("kjc,kc->kj", Jo, n[second])
        dr = None
        if dq_dr is not None:
            dq_dr = np.asarray(dq_dr, dtype=float).reshape(-1, self.robot.dof)
            if dq_dr.shape[0] != q.shape[0]:
                raise InputError(
                    f"expected dq_dr of shape ({q.shape[0]}, {self.robot.dof}), found "
                    f"{dq_dr.shape}",
                    where="dq_dr",
                )
            dr = np.einsum("kj,kj->k", jac, dq_dr[si])
        return DistanceRows(si, pi, d, n, prob, poth, jac, margin - d, dr)

    def _columns_point(self, frames: np.ndarray, capsule: np.ndarray, p: np.ndarray) -> np.ndarray:
        nj = self._axes.shape[0]
        R = frames[:, :nj, :3, :3]
        O = frames[:, :nj, :3, 3]
        Z = np.einsum("kjab,jb->kja", R, self._axes)
        cols = np.where(self._revolute[None, :, None], np.cross(Z, p[:, None, :] - O), Z)
        last = self._cap_last_joint[capsule]
        moving = (np.arange(nj)[None, :] <= last[:, None]) & (self._cap_index[capsule] >= 0)[
            :, None
        ]
        return self._columns(np.where(moving[..., None], cols, 0.0))

    # ------------------------------------------------------------------ fcl
    def _fcl_setup(self) -> None:
        self._fcl = fcl_models(
            self.capsules,
            self._cap_p0,
            self._cap_p1,
            self.obstacles,
            [i for i, _ in self._boxes],
            [i for i, _ in self._meshes],
        )

    @property
    def fcl_objects(self) -> tuple[list, list]:
        """fcl CollisionObjects: (capsules, obstacles in the order of :attr:`obstacles`)."""
        if self._fcl is None:
            self._fcl_setup()
        _, caps, box_obj, mesh_obj, _ = self._fcl
        obs: list = [None] * len(self.obstacles)
        for (i, _), o in zip(self._boxes, box_obj):
            obs[i] = o
        for (i, _), o in zip(self._meshes, mesh_obj):
            obs[i] = o
        return caps, obs

    def collides_fcl(self, q_samples: np.ndarray) -> np.ndarray:
        """fcl's boolean collision test of every pair, (N, P) bool (independent of the numpy
        distances; one Python call per pair, ~1 us each)."""
        q = self._check_q(q_samples)
        if self._fcl is None:
            self._fcl_setup()
        A, B, _ = self.segments(q)
        return fcl_collide(self._fcl, A, B, self._pairs)
