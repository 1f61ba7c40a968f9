"""The spray strokes in 3-D at equal scale, optionally with the arm."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.ticker import MaxNLocator

from planner.io.plots.common import (
    _M_TO_MM,
    InputError,
    PathLike,
    _figure,
    _out_path,
    _points,
    _shared_doc,
    plt,
)

# assumption: a stroke of the 3-D plot gets its own legend entry only up to this many strokes;
# more entries would cover the plot.
_MAX_STROKE_LEGEND = 12
# assumption: about 40 spray-axis arrows over all strokes show the gun's tilt without clutter.
_ARROWS = 40
# assumption: 3000 triangles per solid show its shape; more make the drawing slow.
_MAX_FACES = 3000
# assumption: 25 % opaque solids: a part reads as a surface, the strokes behind it still show.
_SOLID_ALPHA = 0.25
# assumption: obstacles within 25 % of the path's and arm's extent of them are drawn (the part,
# a nearby wall); farther ones would shrink the path to a dot.
_SOLID_MARGIN = 0.25
# assumption: and at least those within 400 mm: spray standoffs are 150-300 mm, so the part
# a short stroke sprays is always drawn.
_SOLID_MIN_MM = 400.0


@_shared_doc
def plot_path_3d(
    path: PathLike,
    strokes: Sequence[np.ndarray],
    arms: Sequence[np.ndarray] | None = None,
    title: str = "",
    *,
    axes: Sequence[np.ndarray] | None = None,
    solids: Sequence[tuple[str, np.ndarray]] | None = None,
    failures: Sequence[tuple[np.ndarray, str]] | None = None,
    base: np.ndarray | None = None,
) -> Path:
    """Spray strokes in 3-D (mm, equal scale on the three axes), with their spray axes, the
    workpiece and obstacles, the arm and where the plan failed.

    Parameters
    ----------
    {path}
    strokes
        Non-empty list of (N_i, 3) TCP points [m, world frame]; one colour per stroke, the start
        marked with a circle and the end with a cross; NaN rows = gaps.
    arms
        Optional list of (K, 3) polylines [m] through the joint origins (the arm at a few
        samples), drawn in grey.
    title
        Figure title (default "Spray path").
    axes
        Optional list of (N_i, 3) spray directions (gun -> part, unit), one per stroke: drawn as
        arrows at a few samples of each stroke.
    solids
        Optional list of (name, (T, 3, 3) triangles [m]): the workpiece and obstacles, drawn
        translucent and shaded (a larger mesh simplified to about :data:`_MAX_FACES`
        triangles).
    failures
        Optional list of ((3,) point [m], label): where the plan failed, a large red cross each.
    base
        Optional (K, 3) points [m]: the robot's mount (one point) or the line its mount travels
        along a rail (two points), a black square and line, so the path's place relative to the
        robot shows also without the arm.

    {returns}
    """
    out = _out_path(path)
    pts, arm = _checked_polylines(strokes, arms)
    foot = [] if base is None else [_points("base", base)]
    dirs = _checked_axes(axes, pts)
    tri = [(str(nm), _triangles(f"solids[{i}]", t)) for i, (nm, t) in enumerate(solids or ())]
    fails = [
        (_points(f"failures[{i}]", np.reshape(p, (1, 3))), str(lb))
        for i, (p, lb) in enumerate(failures or ())
    ]
    # The box is the path's and the arm's with a margin (_SOLID_MARGIN of its size): a booth
    # wall metres away would shrink them to a dot, so the solids are cut to it.
    lo, hi = _equal_scale_box(pts + [p for p, _ in fails] + foot, arm)
    pad = max(_SOLID_MARGIN * float((hi - lo).max()), _SOLID_MIN_MM)
    tri = [(nm, _clip(t, (lo - pad) / _M_TO_MM, (hi + pad) / _M_TO_MM)) for nm, t in tri]
    tri = [(nm, t) for nm, t in tri if t.size]
    lo, hi = _equal_scale_box(
        pts + [p for p, _ in fails] + foot + [t.reshape(-1, 3) for _, t in tri], arm
    )
    rng = hi - lo

    with _figure(out, title or "Spray path", height=8.0, projection="3d") as (fig, ax):
        _draw_solids(ax, tri)
        _draw_strokes(ax, pts)
        _draw_axes(ax, pts, dirs, 0.06 * float(rng.max()))
        _draw_arms(ax, arm)
        _draw_mount(ax, foot)
        _draw_failures(ax, fails)
        ax.scatter([], [], [], color="0.5", marker="o", edgecolors="k", label="stroke start")
        ax.scatter([], [], [], color="0.5", marker="x", label="stroke end")
        _box(ax, lo, hi)
        # Beside the box (left of it), where it hides no stroke.
        ax.legend(loc="upper left", fontsize=8, bbox_to_anchor=(-0.08, 1.0), frameon=False)
        fig.subplots_adjust(left=0.0, right=1.0, bottom=0.02, top=0.95)
    return out


def _checked_polylines(strokes: Any, arms: Any) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """The strokes' (N_i, 3) points and the arms' (K, 3) polylines [m], validated."""
    if isinstance(strokes, np.ndarray) or not isinstance(strokes, Sequence) or len(strokes) == 0:
        raise InputError(
            f"expected a non-empty list of (N_i, 3) arrays, found {type(strokes).__name__}",
            where="strokes",
        )
    pts = [_points(f"strokes[{i}]", s) for i, s in enumerate(strokes)]
    if arms is None:
        arm = []
    elif isinstance(arms, np.ndarray) or not isinstance(arms, Sequence):
        raise InputError(
            f"expected a list of (K, 3) arrays, found {type(arms).__name__}", where="arms"
        )
    else:
        arm = [_points(f"arms[{i}]", a) for i, a in enumerate(arms)]
    return pts, arm


def _equal_scale_box(pts: list[np.ndarray], arm: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Axis limits lo, hi (3,) [mm] around every finite point, at equal scale."""
    allp = np.concatenate(pts + arm) * _M_TO_MM
    allp = allp[np.isfinite(allp).all(axis=1)]
    if allp.size:
        lo, hi = allp.min(axis=0), allp.max(axis=0)
    else:
        lo, hi = np.zeros(3), np.ones(3)
    # Equal scale: the axis limits are the data ranges and the box edges are proportional to them.
    # A flat path (zero range on one axis) would give a degenerate box, so every range is widened
    # to at least 5 % of the largest one, and all by a 2 % margin so the markers are not clipped.
    # assumption: 5 % keeps a planar raster readable as a thin slab; 2 % margin; 1 mm minimum
    # range for a single point.
    big = max(float((hi - lo).max()), 1.0)
    half = np.maximum(hi - lo, 0.05 * big) / 2.0 + 0.02 * big
    mid = (hi + lo) / 2.0
    return mid - half, mid + half


def _draw_strokes(ax: Any, pts: list[np.ndarray]) -> None:
    """One colour per stroke, its start marked with a circle and its end with a cross."""
    cmap = plt.get_cmap("viridis" if len(pts) > 10 else "tab10")
    for i, p in enumerate(pts):
        c = cmap(i / max(len(pts) - 1, 1)) if len(pts) > 10 else cmap(i % 10)
        mm = p * _M_TO_MM
        label = f"stroke {i + 1}" if len(pts) <= _MAX_STROKE_LEGEND else None
        ax.plot(mm[:, 0], mm[:, 1], mm[:, 2], color=c, lw=1.5, label=label)
        ok = np.flatnonzero(np.isfinite(mm).all(axis=1))
        if ok.size:
            s, e = mm[ok[0]], mm[ok[-1]]
            ax.scatter(*s, color=c, marker="o", s=30, edgecolors="k", depthshade=False)
            ax.scatter(*e, color=c, marker="x", s=30, depthshade=False)


def _draw_arms(ax: Any, arm: list[np.ndarray]) -> None:
    """The arm's joint-origin polylines in grey (one legend entry)."""
    for i, a in enumerate(arm):
        mm = a * _M_TO_MM
        ax.plot(
            mm[:, 0],
            mm[:, 1],
            mm[:, 2],
            color="0.45",
            lw=2.0,
            marker="o",
            ms=3,
            alpha=0.8,
            label="arm (joint origins)" if i == 0 else None,
        )


def _checked_axes(axes: Any, pts: list[np.ndarray]) -> list[np.ndarray]:
    """The spray directions of every stroke (an empty list when not given), shapes as ``pts``."""
    if axes is None:
        return []
    if isinstance(axes, np.ndarray) or not isinstance(axes, Sequence) or len(axes) != len(pts):
        raise InputError(
            f"expected a list of {len(pts)} (N_i, 3) arrays, one per stroke, found "
            f"{type(axes).__name__}",
            where="axes",
        )
    out = [_points(f"axes[{i}]", a) for i, a in enumerate(axes)]
    for i, (a, p) in enumerate(zip(out, pts)):
        if a.shape != p.shape:
            raise InputError(f"expected shape {p.shape}, found {a.shape}", where=f"axes[{i}]")
    return out


def _triangles(name: str, value: Any) -> np.ndarray:
    """(T, 3, 3) finite triangles [m], at most :data:`_MAX_FACES` of them, evenly picked."""
    arr = np.asarray(value, dtype=float) if not isinstance(value, str) else np.zeros(0)
    if arr.ndim != 3 or arr.shape[1:] != (3, 3) or arr.shape[0] < 1:
        raise InputError(f"expected shape (T, 3, 3) with T >= 1, found {arr.shape}", where=name)
    if not np.isfinite(arr).all():
        raise InputError("expected finite vertices, found NaN or infinity", where=name)
    return _decimated(arr, _MAX_FACES)


def _decimated(tri: np.ndarray, max_faces: int) -> np.ndarray:
    """At most ``max_faces`` triangles (T, 3, 3) [m] of the same surface: the vertices merged
    on a grid (vertex clustering; each cluster at its vertices' mean), the triangles that
    collapse dropped, each remaining one once with its orientation; the grid cell grows until
    few enough are left.  Picking every k-th triangle instead would leave holes in the surface."""
    if tri.shape[0] <= max_faces:
        return tri
    v = tri.reshape(-1, 3)
    area = 0.5 * float(
        np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1).sum()
    )
    size = float(np.ptp(v, axis=0).max())
    # assumption: a square cell holds about two triangles; start there and grow by 30 %.
    cell = max(np.sqrt(2.0 * area / max_faces), 1e-9 * max(size, 1e-9))
    out = tri[:: -(-tri.shape[0] // max_faces)]  # the fall-back: every k-th triangle
    for _ in range(40):
        keys = np.floor((v - v.min(axis=0)) / cell).astype(np.int64)
        _, inv = np.unique(keys, axis=0, return_inverse=True)
        inv = inv.reshape(-1)
        count = np.bincount(inv).astype(float)
        centre = np.stack([np.bincount(inv, weights=v[:, k]) for k in range(3)], axis=1)
        centre /= count[:, None]
        f = inv.reshape(-1, 3)
        f = f[(f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])]
        _, first = np.unique(np.sort(f, axis=1), axis=0, return_index=True)
        f = f[np.sort(first)]
        if 0 < f.shape[0] <= max_faces:
            return centre[f]
        if f.shape[0] == 0:
            break
        cell *= 1.3
    return out


def _clip(tri: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Triangles (T, 3, 3) [m] cut to the box [lo, hi]: the ones wholly beyond one face of it
    dropped, the others' vertices moved into it (exact for the faces of an axis-aligned box, a
    close approximation for the small triangles of a mesh)."""
    out = np.any(np.all(tri < lo, axis=1) | np.all(tri > hi, axis=1), axis=1)
    return np.clip(tri[~out], lo, hi)


def _draw_solids(ax: Any, tri: list[tuple[str, np.ndarray]]) -> None:
    """The workpiece and obstacles, translucent, one colour and one legend entry each."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    colors = ("tab:brown", "tab:gray", "tab:olive", "tab:pink", "tab:cyan")
    for i, (nm, t) in enumerate(tri):
        c = colors[i % len(colors)]
        # shaded by the faces' normals, so a curved part reads as one; translucent, so nothing
        # behind it is hidden
        ax.add_collection3d(
            Poly3DCollection(
                t * _M_TO_MM, facecolors=_shaded(t, c), edgecolors="none", alpha=_SOLID_ALPHA
            )
        )
        ax.plot([], [], [], color=c, alpha=0.4, lw=6, label=nm)  # legend entry only


def _shaded(tri: np.ndarray, color: str) -> np.ndarray:
    """(T, 4) RGBA face colours: ``color`` darker the more a face turns from the light (from
    above and the viewer's side; either side of a face lit alike)."""
    from matplotlib.colors import to_rgba

    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
    light = np.array([-0.4, -0.5, 0.77])  # assumption: a light from above, left and in front
    # assumption: brightness 55-100 %: the darkest face still shows its colour
    k = 0.55 + 0.45 * np.abs(n @ (light / np.linalg.norm(light)))
    rgba = np.tile(np.asarray(to_rgba(color)), (tri.shape[0], 1))
    rgba[:, :3] *= k[:, None]
    return rgba


def _draw_axes(ax: Any, pts: list[np.ndarray], dirs: list[np.ndarray], length_mm: float) -> None:
    """Spray directions as short arrows at about :data:`_ARROWS` samples spread over the strokes."""
    if not dirs:
        return
    total = sum(p.shape[0] for p in pts)
    for i, (p, a) in enumerate(zip(pts, dirs)):
        k = max(2, round(_ARROWS * p.shape[0] / total))
        idx = np.unique(np.linspace(0, p.shape[0] - 1, k).round().astype(int))
        ok = idx[np.isfinite(p[idx]).all(axis=1) & np.isfinite(a[idx]).all(axis=1)]
        if ok.size == 0:
            continue
        o, d = p[ok] * _M_TO_MM, a[ok]
        ax.quiver(
            o[:, 0],
            o[:, 1],
            o[:, 2],
            d[:, 0],
            d[:, 1],
            d[:, 2],
            length=length_mm,
            normalize=True,
            color="k",
            lw=0.8,
            arrow_length_ratio=0.3,
            label="spray axis (gun -> part)" if i == 0 else None,
        )


def _box(ax: Any, lo: np.ndarray, hi: np.ndarray) -> None:
    """The axes' limits [mm] at equal scale, few ticks (a thin slab's would overlap), labels."""
    rng = hi - lo
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect(tuple(rng / rng.max()))
    for axis, name in ((ax.xaxis, "x"), (ax.yaxis, "y"), (ax.zaxis, "z")):
        axis.set_major_locator(MaxNLocator(nbins=5))
        axis.set_label_text(f"{name} [mm]")
    # the z tick marks would touch the labels' minus signs (-400 read as 400)
    ax.tick_params(axis="z", pad=7)
    ax.zaxis.labelpad = 14


def _draw_mount(ax: Any, foot: list[np.ndarray]) -> None:
    """The robot's mount (one point) or its travel along the rail (two), a black square and line."""
    for f in foot:
        mm = f * _M_TO_MM
        ax.plot(
            *mm.T,
            color="k",
            lw=3,
            marker="s",
            ms=7,
            label="robot base (rail travel)" if f.shape[0] > 1 else "robot base",
        )


def _draw_failures(ax: Any, fails: list[tuple[np.ndarray, str]]) -> None:
    """A large red cross at each failure, with its label beside it (one legend entry)."""
    for i, (p, lb) in enumerate(fails):
        mm = p[0] * _M_TO_MM
        ax.scatter(
            *mm,
            color="red",
            marker="X",
            s=160,
            edgecolors="k",
            depthshade=False,
            label="plan fails here" if i == 0 else None,
            zorder=10,
        )
        ax.text(*mm, f"  {lb}", color="red", fontsize=8)
