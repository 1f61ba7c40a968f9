"""The thickness map: a PNG of the part seen along the mean spray axis, coloured by film (µm).

Triangles facing the gun are drawn far to near (painter's order) with the colour of their mean
vertex film; the TCP path and the probe points are drawn over them.  Written atomically.
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import PolyCollection  # noqa: E402

from planner.coat import Surface  # noqa: E402
from planner.io.trajio import atomic_write  # noqa: E402

__all__ = ["plot_coat_map", "view_basis"]

# assumption: up to 30 stroke numbers fit on the map without covering it.
_MAX_STROKE_NUMBERS = 30


def view_basis(axis: np.ndarray) -> np.ndarray:
    """Rows (right, up, view) of a camera looking along ``axis`` (world z as up if possible)."""
    v = np.asarray(axis, float) / np.linalg.norm(axis)
    up = np.array([0.0, 0.0, 1.0]) if abs(v[2]) < 0.95 else np.array([1.0, 0.0, 0.0])
    right = np.cross(v, up)
    right /= np.linalg.norm(right)
    return np.stack([right, np.cross(right, v), v])


def plot_coat_map(
    path: Path,
    surface: Surface,
    thickness: np.ndarray,
    view: np.ndarray,
    tcp: Sequence[np.ndarray] = (),
    probes: Sequence[dict] = (),
    target: tuple[float, float] | None = None,
    title: str = "film thickness",
) -> Path:
    """Write the map of ``thickness`` (m) on ``surface`` seen along ``view`` to ``path`` (PNG).

    ``tcp``: TCP polylines (m) drawn over the part; ``probes``: records of
    :func:`planner.coat.probe_thickness` (marked and labelled); ``target``: band (m) for the
    colour range.
    """
    basis = view_basis(view)
    f = surface.faces
    w = surface.vertices[f]  # (F, 3, 3), world
    front = np.cross(w[:, 1] - w[:, 0], w[:, 2] - w[:, 0]) @ basis[2] < 0.0  # facing the camera
    tri = w @ basis.T  # right, up, depth along the view
    order = np.argsort(-tri[front][:, :, 2].mean(axis=1))  # far first
    polys = tri[front][order][:, :, :2] * 1e3
    film = thickness[f[front][order]].mean(axis=1) * 1e6
    hi = float(np.percentile(film, 99.5)) if film.size else 1.0
    lo, top = (0.0, max(hi, 1e-9)) if target is None else (0.0, max(target[1] * 1e6 * 1.25, hi))
    fig, ax = plt.subplots(figsize=(8, 6.5), dpi=110)
    try:
        coll = PolyCollection(polys, array=film, cmap="viridis", edgecolors="face", linewidths=0.3)
        coll.set_clim(lo, top)
        ax.add_collection(coll)
        for i, line in enumerate(tcp):
            p = np.asarray(line) @ basis.T * 1e3
            label = "TCP while spraying (S1, S2, ...: strokes, at their start)" if i == 0 else None
            ax.plot(p[:, 0], p[:, 1], color="tab:red", lw=0.6, alpha=0.7, label=label)
            if len(tcp) <= _MAX_STROKE_NUMBERS:
                ax.annotate(f"S{i + 1}", (p[0, 0], p[0, 1]), fontsize=7, color="tab:red")
        for i, pr in enumerate(probes):
            p = np.array([pr["x_mm"], pr["y_mm"], pr["z_mm"]]) @ basis.T
            label = "probe point: its film" if i == 0 else None
            ax.plot(p[0], p[1], "o", ms=7, mfc="white", mec="black", ls="none", label=label)
            ax.annotate(f" {pr['name']}: {pr['thickness_um']:.1f} µm", (p[0], p[1]), fontsize=8)
        ax.autoscale_view()
        ax.set_aspect("equal")
        ax.set_xlabel("right, mm (view along the mean spray axis)")
        ax.set_ylabel("up, mm")
        ax.set_title(title)
        bar = fig.colorbar(coll, ax=ax)
        bar.set_label("dry film thickness, µm")
        if target is not None:
            for t in target:
                bar.ax.axhline(t * 1e6, color="white", lw=1.5)
            bar.set_label(
                f"dry film thickness, µm (white lines: the target band "
                f"{target[0] * 1e6:g}-{target[1] * 1e6:g} µm)"
            )
        if ax.get_legend_handles_labels()[0]:  # below the map, where it hides none of the part
            fig.subplots_adjust(bottom=0.2)
            ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), fontsize=8, frameon=False)
        buf = io.BytesIO()
        fig.savefig(buf, format="png")
    finally:
        plt.close(fig)
    data = buf.getvalue()
    return atomic_write(Path(path), lambda fh: fh.write(data))
