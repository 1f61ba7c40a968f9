"""fcl's boolean collision test of a scene: the independent second opinion near contact.

In: the scene's capsules (core end points in their chain frames, radii), its obstacles, and per
sample the world core segments.  Out: fcl ``CollisionObject``s (``fcl.Capsule``, ``fcl.Box``,
``fcl.BVHModel``) and the (N, P) contact flags of every pair, one Python call per pair (about
1 us each).  fcl's distances are not used (see :mod:`planner.collision.geometry`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np

from planner.collision.obstacles import BoxObstacle, Obstacle
from robots.model import Capsule

__all__ = ["FclModels", "fcl_models", "fcl_collide"]


class FclModels(NamedTuple):
    """The fcl module and the scene's fcl objects (capsules; boxes and meshes in pair order)."""

    fcl: Any
    caps: list
    box_obj: list
    mesh_obj: list
    request: Any


def _frame_to_z(u: np.ndarray) -> np.ndarray:
    """A rotation (3, 3) whose z axis is the unit vector u."""
    z = u / np.linalg.norm(u)
    a = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(a, z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def fcl_models(
    capsules: Sequence[Capsule],
    cap_p0: np.ndarray,
    cap_p1: np.ndarray,
    obstacles: Sequence[Obstacle],
    box_index: Sequence[int],
    mesh_index: Sequence[int],
) -> FclModels:
    """fcl objects of the capsules (core end points cap_p0, cap_p1 (C, 3), m) and obstacles;
    ``box_index`` / ``mesh_index`` give the obstacles' order in the scene's pairs."""
    import fcl

    caps = []
    for ci, c in enumerate(capsules):
        length = float(np.linalg.norm(cap_p1[ci] - cap_p0[ci]))
        geom = fcl.Capsule(float(c.radius), length) if length > 0 else fcl.Sphere(float(c.radius))
        caps.append(fcl.CollisionObject(geom, fcl.Transform()))
    obs = []
    for ob in obstacles:
        if isinstance(ob, BoxObstacle):
            geom = fcl.Box(*map(float, ob.size))
            obs.append(
                fcl.CollisionObject(
                    geom, fcl.Transform(ob.pose[:3, :3].copy(), ob.pose[:3, 3].copy())
                )
            )
        else:
            m = fcl.BVHModel()
            V = np.asarray(ob.mesh.vertices, dtype=float)
            Fc = np.asarray(ob.mesh.faces, dtype=int)
            m.beginModel(len(V), len(Fc))
            m.addSubModel(V, Fc)
            m.endModel()
            obs.append(fcl.CollisionObject(m, fcl.Transform()))
    box_obj = [obs[i] for i in box_index]
    mesh_obj = [obs[i] for i in mesh_index]
    # GJK solver "independent" (1): no crash seen with it on meshes (libccd segfaulted once).
    return FclModels(fcl, caps, box_obj, mesh_obj, fcl.CollisionRequest(gjk_solver_type=1))


def fcl_collide(models: FclModels, A: np.ndarray, B: np.ndarray, pairs: np.ndarray) -> np.ndarray:
    """fcl's contact flag (N, P) of every pair (capsule, kind, other) of ``pairs`` (P, 3) at the
    world core segments A, B (N, C, 3), m."""
    fcl, caps, box_obj, mesh_obj, req = models
    out = np.zeros((A.shape[0], pairs.shape[0]), dtype=bool)
    for i in range(A.shape[0]):
        for ci, obj in enumerate(caps):
            a, b = A[i, ci], B[i, ci]
            u = b - a
            R = _frame_to_z(u) if np.linalg.norm(u) > 0 else np.eye(3)
            obj.setTransform(fcl.Transform(R, 0.5 * (a + b)))
        for p, (ci, kind, oi) in enumerate(pairs):
            other = box_obj[oi] if kind == 0 else mesh_obj[oi] if kind == 1 else caps[oi]
            out[i, p] = fcl.collide(caps[ci], other, req, fcl.CollisionResult()) > 0
    return out
