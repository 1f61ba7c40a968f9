"""The bundled shell workpiece: a superellipsoid cap on a tilted fixture, and its top raster.

In: the shell's placement, size and resolution (m, deg).  Out: a watertight ``trimesh.Trimesh``
(:func:`shell_mesh`) and the bundled example path over its top (:func:`shell_raster`).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from planner.path.patterns.arguments import finite, vec3
from planner.path.patterns.mesh_raster import MESH_STEP, raster_mesh
from planner.path.patterns.reach import check_reach
from planner.path.stroke import SprayPath
from robots.errors import InputError

if TYPE_CHECKING:  # imported where the mesh is built: trimesh costs ~0.4 s of start-up
    import trimesh

__all__ = ["shell_mesh", "shell_raster"]

# (max 800 x 600 x 800 mm, min 440 x 300 x 120 mm).
_SHELL_SIZE = (0.60, 0.40, 0.15)
# assumption: exponents 0.7 (profile) and 0.8 (footprint): a rounded, boxy, doubly curved shell.
_SHELL_EXP = (0.7, 0.8)
# assumption: the shell lies on a fixture tilted 30 deg about world y so that its top faces the
# robot (top normal (sin 30, 0, cos 30)), base centre at (-0.85, 0, -1.64) m, so that the wrist
# stays 0.60-1.21 m from the shoulder and (nearly) on the -x side of the joint-1 axis, where the
# suspended arm's joint 1 has its range (robots/suspended7.toml).
# The seed's own shell coordinates (Table 7) are out of reach (SEED-NOTES).
_SHELL_BASE = (-0.85, 0.0, -1.64)
_SHELL_TILT_DEG = 30.0
_SHELL_STANDOFF = 0.20  # assumption: 200 mm gun-to-part distance, typical for air spray guns
_SHELL_PITCH = 0.05  # assumption: 50 mm pass pitch (about half a 100 mm fan width)
# assumption: spray only where the surface is within 45 deg of facing the gun; the steep flanks
# need a second raster from the side (and put the wrist out of comfortable reach from the top).
_SHELL_MAX_INCIDENCE = 45.0


def _tilt_matrix(tilt_deg: float) -> np.ndarray:
    """Rotation about world y by ``tilt_deg`` (positive turns +z towards +x)."""
    t = math.radians(tilt_deg)
    return np.array(
        [[math.cos(t), 0.0, math.sin(t)], [0.0, 1.0, 0.0], [-math.sin(t), 0.0, math.cos(t)]]
    )


def _spow(x: np.ndarray, e: float) -> np.ndarray:
    """Signed power sign(x) |x|^e."""
    return np.sign(x) * np.abs(x) ** e


def _superellipsoid_rings(
    a: float, b: float, c: float, e1: float, e2: float, nu: int, na: int
) -> np.ndarray:
    """Local vertices (nu * na, 3), m, of ``nu`` rings of ``na`` points from the base (eta = 0)
    upwards; semi-axes a, b and height c, exponents e1 (profile) and e2 (footprint)."""
    eta = np.linspace(0.0, 0.5 * math.pi, nu + 1)[:-1]  # rings; the top pole is separate
    w = np.linspace(0.0, 2.0 * math.pi, na + 1)[:-1]
    E, W = np.meshgrid(eta, w, indexing="ij")  # (nu, na)
    return np.stack(
        [
            a * _spow(np.cos(E), e1) * _spow(np.cos(W), e2),
            b * _spow(np.cos(E), e1) * _spow(np.sin(W), e2),
            c * _spow(np.sin(E), e1),
        ],
        axis=-1,
    ).reshape(-1, 3)


def _shell_faces(nu: int, na: int) -> np.ndarray:
    """Triangles (F, 3) of the rings (vertices 0 .. nu*na-1), the top pole (vertex nu*na) and
    the base centre (vertex nu*na + 1): side quads split in two, the top cap and the floor."""
    top = nu * na
    bottom = top + 1
    i = np.arange(nu - 1)[:, None] * na
    j = np.arange(na)[None, :]
    jn = (j + 1) % na
    q00, q01, q10, q11 = i + j, i + jn, i + na + j, i + na + jn
    side = np.concatenate(
        [np.stack([q00, q01, q11], -1).reshape(-1, 3), np.stack([q00, q11, q10], -1).reshape(-1, 3)]
    )
    last = (nu - 1) * na
    cap = np.stack([last + j[0], last + jn[0], np.full(na, top)], -1)
    floor = np.stack([j[0], np.full(na, bottom), jn[0]], -1)
    return np.concatenate([side, cap, floor])


def shell_mesh(
    *,
    base: object = _SHELL_BASE,
    tilt_deg: float = _SHELL_TILT_DEG,
    size: object = _SHELL_SIZE,
    exponents: object = _SHELL_EXP,
    n_around: int = 160,
    n_up: int = 48,
) -> trimesh.Trimesh:
    """A motorcycle-shell-like workpiece: the upper half of a superellipsoid on a flat base.

    Local surface: x = a C(eta)^e1 C(w)^e2, y = b C(eta)^e1 S(w)^e2, z = c S(eta)^e1 (signed
    powers), eta in [0, pi/2], w in [0, 2 pi), closed by the flat base z = 0; then rotated by
    ``tilt_deg`` about world y (about the base centre) and moved to ``base``.

    Parameters
    ----------
    base
        Centre of the base, m (world frame).
    tilt_deg
        Fixture tilt about world y, deg (positive turns the top towards +x, i.e. the robot).
    size
        Length (x), width (y) and height (z) of the shell, m.
    exponents
        (e1, e2): profile and footprint exponents (1 = ellipsoid, < 1 = boxier).
    n_around, n_up
        Mesh resolution: vertices around the footprint and rings from base to top.

    Returns
    -------
    trimesh.Trimesh
        Watertight, outward-oriented.
    """
    b0 = vec3(base, "base")
    sz = vec3(size, "size")
    if (sz <= 0.0).any():
        raise InputError(f"expected positive size, found {sz.tolist()}", where="size")
    try:
        e1, e2 = (float(x) for x in exponents)  # type: ignore[union-attr]
    except (TypeError, ValueError):
        raise InputError(
            f"expected two exponents, found {exponents!r}", where="exponents"
        ) from None
    if not (0.2 <= e1 <= 2.0 and 0.2 <= e2 <= 2.0):
        raise InputError(f"expected exponents in [0.2, 2], found {(e1, e2)}", where="exponents")
    if int(n_around) < 8 or int(n_up) < 2:
        raise InputError(
            f"expected n_around >= 8 and n_up >= 2, found {n_around}, {n_up}", where="n_around"
        )
    na, nu = int(n_around), int(n_up)
    a, b, c = sz[0] / 2.0, sz[1] / 2.0, sz[2]
    ring = _superellipsoid_rings(a, b, c, e1, e2, nu, na)
    tilt = finite(tilt_deg, "tilt_deg")
    verts = np.vstack([ring, [[0.0, 0.0, c]], [[0.0, 0.0, 0.0]]]) @ _tilt_matrix(tilt).T + b0
    faces = _shell_faces(nu, na)
    import trimesh

    mesh = trimesh.Trimesh(vertices=verts, faces=faces, process=True)
    if mesh.volume < 0.0:  # why: keep normals outward whatever the winding above
        mesh.invert()
    return mesh


def shell_raster(
    *,
    mesh: trimesh.Trimesh | None = None,
    spacing: float = _SHELL_PITCH,
    standoff: float = _SHELL_STANDOFF,
    step: float = MESH_STEP,
    max_incidence_deg: float = _SHELL_MAX_INCIDENCE,
    speed: float | None = None,
    check: bool = True,
) -> SprayPath:
    """The bundled example: a zig-zag raster over the top of :func:`shell_mesh`.

    Rays run along the shell's (tilted) downward axis -(sin 30, 0, cos 30); passes are horizontal
    (world y) and step up the inclined shell.

    Parameters
    ----------
    mesh
        Workpiece; default :func:`shell_mesh` () (the ray direction follows the default tilt).
    spacing, standoff, step, max_incidence_deg, speed
        See :func:`raster_mesh`; the defaults are the assumptions of this module.
    check
        Check the comfortable reach.

    Returns
    -------
    SprayPath
        Named ``"shell_raster"``.
    """
    m = shell_mesh() if mesh is None else mesh
    direction = _tilt_matrix(_SHELL_TILT_DEG) @ np.array([0.0, 0.0, -1.0])
    path = raster_mesh(
        m,
        direction,
        spacing,
        standoff,
        step=step,
        pass_dir=(0.0, 1.0, 0.0),
        max_incidence_deg=max_incidence_deg,
        speed=speed,
        name="shell_raster",
    )
    if check:
        check_reach(path)
    return path
