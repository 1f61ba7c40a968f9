"""Film statistics over the coated area, and the film at named probe points.

Statistics are area-weighted over the *coated region*: the vertices whose film is at least
``COATED_FRACTION`` of the 95th-percentile film (or a mask the caller gives).  Units: m inside;
the returned dictionaries carry µm and mm with the unit in every key (they go to coat.json).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.spatial import cKDTree

from planner.coat.surface import Surface
from robots.errors import InputError

__all__ = ["coat_statistics", "probe_thickness", "coated_region", "COATED_FRACTION"]

#: A vertex belongs to the coated area when its film is at least this share of the 95th
#: percentile. assumption: below 20 % it is overspray beyond the pattern's edge, not coat.
COATED_FRACTION = 0.2


def coated_region(thickness: np.ndarray, fraction: float = COATED_FRACTION) -> np.ndarray:
    """Mask of the vertices whose film is at least ``fraction`` of the 95th percentile."""
    wet = thickness[thickness > 0.0]
    if wet.size == 0:
        return np.zeros(thickness.shape, bool)
    return thickness >= fraction * float(np.percentile(wet, 95.0))


def _spot(surface: Surface, thickness: np.ndarray, i: int) -> dict:
    """One vertex as a JSON record (mm, µm)."""
    x, y, z = (float(c) * 1e3 for c in surface.vertices[i])
    return {"vertex": int(i), "x_mm": x, "y_mm": y, "z_mm": z, "thickness_um": thickness[i] * 1e6}


def coat_statistics(
    surface: Surface,
    thickness: np.ndarray,
    target: tuple[float, float] | None = None,
    region: np.ndarray | None = None,
    worst: int = 5,
) -> dict:
    """Area-weighted statistics of the film (m) over the coated region.

    Parameters
    ----------
    surface, thickness
        The surface and the film per vertex, m.
    target
        (min, max) film band, m; the share of the coated area inside it is reported.
    region
        Mask of the vertices to count; default :func:`coated_region`.
    worst
        How many worst spots to list (the thinnest, and the thickest).

    Returns
    -------
    dict
        ``mean_um``, ``min_um``, ``max_um``, ``std_um``, ``cv`` (std / mean), ``coated_area_m2``,
        ``in_band_share`` (with a target), ``thinnest`` and ``thickest`` spots (positions in mm).
    """
    th = np.asarray(thickness, float)
    mask = coated_region(th) if region is None else np.asarray(region, bool)
    if not mask.any():
        raise InputError("no vertex in the coated region", where="region")
    w = surface.areas[mask]
    t = th[mask]
    mean = float(np.average(t, weights=w))
    std = float(np.sqrt(np.average((t - mean) ** 2, weights=w)))
    ids = np.flatnonzero(mask)
    order = ids[np.argsort(t)]
    out = {
        "coated_vertices": int(mask.sum()),
        "coated_area_m2": float(w.sum()),
        "mean_um": mean * 1e6,
        "min_um": float(t.min()) * 1e6,
        "max_um": float(t.max()) * 1e6,
        "std_um": std * 1e6,
        "cv": std / mean if mean > 0.0 else float("nan"),
        "thinnest": [_spot(surface, th, int(i)) for i in order[:worst]],
        "thickest": [_spot(surface, th, int(i)) for i in order[::-1][:worst]],
    }
    if target is not None:
        lo, hi = target
        inside = (t >= lo) & (t <= hi)
        out["target_um"] = [lo * 1e6, hi * 1e6]
        out["in_band_share"] = float(w[inside].sum() / w.sum())
        out["below_band_share"] = float(w[t < lo].sum() / w.sum())
        out["above_band_share"] = float(w[t > hi].sum() / w.sum())
    return out


def probe_thickness(
    surface: Surface, thickness: np.ndarray, points: np.ndarray, names: Sequence[str]
) -> list[dict]:
    """Film at probe ``points`` (P, 3), m: the nearest vertex's, with its distance (mm)."""
    pts = np.asarray(points, float).reshape(-1, 3)
    dist, idx = cKDTree(surface.vertices).query(pts)
    out = []
    for name, p, d, i in zip(names, pts, dist, idx):
        rec = {"name": str(name), "probe_mm": [float(c) * 1e3 for c in p]}
        rec.update(_spot(surface, thickness, int(i)))
        rec["distance_mm"] = float(d) * 1e3
        out.append(rec)
    return out
