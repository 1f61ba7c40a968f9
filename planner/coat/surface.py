"""The surface to coat: vertices, unit normals and the area each vertex stands for (SI)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robots.errors import InputError

__all__ = ["Surface", "MAX_VERTICES"]

#: Largest surface (vertices). assumption: 5 million vertices is 120 MB of float64 positions,
#: normals and the thickness; beyond that decimate the mesh.
MAX_VERTICES = 5_000_000


@dataclass(frozen=True)
class Surface:
    """A triangulated surface.

    Attributes
    ----------
    vertices : np.ndarray
        (N, 3) positions, m.
    normals : np.ndarray
        (N, 3) outward unit normals (area-weighted over the adjacent triangles).
    areas : np.ndarray
        (N,) area per vertex (a third of each adjacent triangle), m^2.
    faces : np.ndarray
        (F, 3) vertex indices of the triangles.
    """

    vertices: np.ndarray
    normals: np.ndarray
    areas: np.ndarray
    faces: np.ndarray

    @classmethod
    def from_arrays(cls, vertices: np.ndarray, faces: np.ndarray, source: str = "mesh") -> Surface:
        """From vertex positions (m) and triangles; InputError for an empty, non-finite or
        too large mesh (``source`` names the file)."""
        v = np.asarray(vertices, dtype=float)
        f = np.asarray(faces)
        if v.ndim != 2 or v.shape[1] != 3 or v.shape[0] == 0 or f.ndim != 2 or f.shape[0] == 0:
            raise InputError("expected a mesh with vertices and triangles, found none", source)
        if v.shape[0] > MAX_VERTICES:
            raise InputError(
                f"expected at most {MAX_VERTICES} vertices, found {v.shape[0]}", source=source
            )
        if not np.isfinite(v).all():
            raise InputError("expected finite vertex coordinates, found NaN or Inf", source)
        f = f.astype(np.int64)
        if f.shape[1] != 3 or f.min() < 0 or f.max() >= v.shape[0]:
            raise InputError("expected triangles indexing the vertices", source=source)
        tri = v[f]
        cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])  # 2 x area x normal
        area = 0.5 * np.linalg.norm(cross, axis=1)
        if not area.sum() > 0.0:
            raise InputError("expected a mesh of non-zero area, found all triangles flat", source)
        normals = np.zeros_like(v)
        areas = np.zeros(v.shape[0])
        for k in range(3):
            np.add.at(normals, f[:, k], cross)
            np.add.at(areas, f[:, k], area / 3.0)
        norm = np.linalg.norm(normals, axis=1, keepdims=True)
        normals = np.divide(normals, norm, out=np.zeros_like(normals), where=norm > 0.0)
        return cls(v, normals, areas, f)

    @classmethod
    def from_mesh(cls, mesh: object, source: str = "mesh") -> Surface:
        """From a ``trimesh.Trimesh`` (m)."""
        return cls.from_arrays(np.asarray(mesh.vertices), np.asarray(mesh.faces), source)

    @classmethod
    def panel(
        cls,
        center: np.ndarray,
        normal: np.ndarray,
        u_dir: np.ndarray,
        size: tuple[float, float],
        resolution: float,
    ) -> Surface:
        """A flat rectangle: ``size`` (along ``u_dir``, along normal x u_dir), m, centred at
        ``center`` (m), vertex spacing at most ``resolution`` (m)."""
        n = np.asarray(normal, float) / np.linalg.norm(normal)
        u = np.asarray(u_dir, float) - np.dot(u_dir, n) * n
        u /= np.linalg.norm(u)
        w = np.cross(n, u)
        if not (resolution > 0.0 and min(size) > 0.0):
            raise InputError(f"expected a positive size and resolution, found {size}, {resolution}")
        nu, nw = (int(np.ceil(s / resolution)) + 1 for s in size)
        if nu * nw > MAX_VERTICES:
            raise InputError(f"expected at most {MAX_VERTICES} vertices, found {nu * nw}")
        a = np.linspace(-0.5 * size[0], 0.5 * size[0], nu)
        b = np.linspace(-0.5 * size[1], 0.5 * size[1], nw)
        A, B = np.meshgrid(a, b, indexing="ij")
        verts = np.asarray(center, float) + A.reshape(-1, 1) * u + B.reshape(-1, 1) * w
        i = np.arange(nu - 1)[:, None] * nw + np.arange(nw - 1)[None, :]
        i = i.reshape(-1)
        faces = np.concatenate(
            [np.stack([i, i + nw, i + nw + 1], 1), np.stack([i, i + nw + 1, i + 1], 1)]
        )
        return cls.from_arrays(verts, faces, "panel")

    @property
    def total_area(self) -> float:
        """Area, m^2."""
        return float(self.areas.sum())
