"""Strokes and spray paths: what the user wrote, checked, and what resampling returns.

A spray path is a sequence of strokes.  Each stroke is a list of TCP positions (m, world frame:
origin at the ceiling mount of the suspended robot, z up) plus the spray axis at every point (unit
vector from the gun towards the part = z axis of the robot's TCP frame).  SI units inside; the
waypoint files are in mm and mm/s (:mod:`planner.path.waypoints`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robots.errors import InputError

__all__ = [
    "DUPLICATE_TOL",
    "Stroke",
    "SprayPath",
    "SampledStroke",
    "Corner",
    "make_stroke",
]

# assumption: points closer than 1 nm are the same point (duplicates are merged before resampling).
DUPLICATE_TOL = 1e-9
# assumption: a vector is "unit" if its norm is within 1e-9 of one.
_UNIT_TOL = 1e-9
# assumption: the gun x axis must be perpendicular to the spray axis to 1e-6 (cosine).
_PERP_TOL = 1e-6


def _frozen(a: np.ndarray) -> np.ndarray:
    """Return a read-only float copy (the dataclasses are frozen; their arrays must be too)."""
    out = np.array(a, dtype=float, copy=True)
    out.setflags(write=False)
    return out


def _to_float(value: object, name: str, source: str) -> np.ndarray:
    """Convert ``value`` to a float array or raise InputError naming ``name``."""
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(
            f"expected a numeric array for {name}, found {type(value).__name__} ({exc})",
            source=source or None,
            where=None if source else name,
        ) from None


def _as_array(value: object, name: str, shape: tuple[int | None, ...], source: str) -> np.ndarray:
    """Convert ``value`` to a finite float array of ``shape`` (None = any length) or raise."""
    arr = _to_float(value, name, source)
    ok = arr.ndim == len(shape) and all(s is None or s == d for s, d in zip(shape, arr.shape))
    if not ok:
        want = "(" + ", ".join("N" if s is None else str(s) for s in shape) + ")"
        raise InputError(
            f"expected {name} of shape {want}, found shape {arr.shape}",
            source=source or None,
            where=None if source else name,
        )
    bad = ~np.isfinite(arr)
    if bad.any():
        idx = int(np.argwhere(bad)[0][0])
        raise InputError(
            f"expected finite values in {name}, found {arr.reshape(arr.shape[0], -1)[idx]} "
            f"at index {idx}",
            source=source or None,
            where=None if source else name,
        )
    return arr


def _checked_points(value: object, src: str) -> np.ndarray:
    """Stroke points (N, 3), m: finite, N >= 2, not all equal; else InputError."""
    pts = _as_array(value, "points", (None, 3), src)
    n = pts.shape[0]
    if n < 2:
        raise InputError(
            f"expected a stroke of at least 2 points, found {n}",
            source=src or None,
            where=None if src else "points",
        )
    if np.max(np.linalg.norm(pts - pts[0], axis=1)) <= DUPLICATE_TOL:
        raise InputError(
            f"expected a stroke of non-zero length, found all points equal to {pts[0].tolist()} m",
            source=src or None,
            where=None if src else "points",
        )
    return pts


def _checked_axes(value: object, n: int, src: str) -> np.ndarray:
    """Spray axes (n, 3): finite unit vectors; else InputError."""
    ax = _as_array(value, "axes", (n, 3), src)
    dev = np.abs(np.linalg.norm(ax, axis=1) - 1.0)
    if dev.max() > _UNIT_TOL:
        i = int(np.argmax(dev))
        raise InputError(
            f"expected unit spray axes, found |axes[{i}]| = {np.linalg.norm(ax[i]):.12g} "
            "(use make_stroke to normalise)",
            source=src or None,
            where=None if src else "axes",
        )
    return ax


def _checked_speed(value: object, n: int, src: str) -> np.ndarray:
    """TCP speeds (n,), m/s: finite and > 0; else InputError."""
    sp = _as_array(value, "speed", (n,), src)
    if (sp <= 0.0).any():
        i = int(np.argmax(sp <= 0.0))
        raise InputError(
            f"expected speed > 0 m/s, found speed[{i}] = {sp[i]:.12g}",
            source=src or None,
            where=None if src else "speed",
        )
    return sp


def _checked_x_axis(value: object, ax: np.ndarray, src: str) -> np.ndarray:
    """Gun x axes (n, 3): finite unit vectors perpendicular to the spray axes ``ax``."""
    xa = _as_array(value, "x_axis", (ax.shape[0], 3), src)
    dev = np.abs(np.linalg.norm(xa, axis=1) - 1.0)
    if dev.max() > _UNIT_TOL:
        i = int(np.argmax(dev))
        raise InputError(
            f"expected unit x axes, found |x_axis[{i}]| = {np.linalg.norm(xa[i]):.12g}",
            source=src or None,
            where=None if src else "x_axis",
        )
    cos = np.abs(np.einsum("ij,ij->i", xa, ax))
    if cos.max() > _PERP_TOL:
        i = int(np.argmax(cos))
        raise InputError(
            f"expected x_axis perpendicular to the spray axis, found "
            f"|cos| = {cos[i]:.3g} at point {i}",
            source=src or None,
            where=None if src else "x_axis",
        )
    return xa


@dataclass(frozen=True)
class Stroke:
    """One spray stroke: the gun moves along it without leaving the part.

    Parameters
    ----------
    points
        (N, 3) TCP positions in the world frame, m.  N >= 2, not all equal.
    axes
        (N, 3) unit spray axes (gun towards part = TCP z axis), dimensionless.
    speed
        (N,) TCP speed per point, m/s, > 0; None = the job's default speed.
    x_axis
        (N, 3) unit gun x axis per point, perpendicular to ``axes``: fixes the rotation about the
        spray axis (e.g. for a flat fan).  None = free (the planner may use it as redundancy).
    source
        Where the stroke came from (``file:line`` or a pattern name), for messages.

    Raises
    ------
    InputError
        Wrong shapes, non-finite values, non-unit axes, speed <= 0, x axis not perpendicular,
        fewer than two points or all points equal.  Use :func:`make_stroke` to normalise axes.
    """

    points: np.ndarray
    axes: np.ndarray
    speed: np.ndarray | None = None
    x_axis: np.ndarray | None = None
    source: str = ""

    def __post_init__(self) -> None:
        src = self.source
        pts = _checked_points(self.points, src)
        n = pts.shape[0]
        ax = _checked_axes(self.axes, n, src)
        object.__setattr__(self, "points", _frozen(pts))
        object.__setattr__(self, "axes", _frozen(ax))
        if self.speed is not None:
            object.__setattr__(self, "speed", _frozen(_checked_speed(self.speed, n, src)))
        if self.x_axis is not None:
            object.__setattr__(self, "x_axis", _frozen(_checked_x_axis(self.x_axis, ax, src)))

    @property
    def n_points(self) -> int:
        """Number of input points."""
        return int(self.points.shape[0])


def _normalised_axes(axes: object, n: int, source: str) -> np.ndarray:
    """Unit spray axes (n, 3) from (n, 3) or (3,) non-zero directions, or InputError."""
    ax = _per_point(axes, "axes", n, source)
    return _normalised_rows(
        ax, 1e-12, "expected a non-zero spray axis, found axes[{i}] = {row}", "axes", source
    )


def _normalised_x_axis(x_axis: object, ax: np.ndarray, source: str) -> np.ndarray:
    """Unit gun x axes (n, 3) perpendicular to the unit spray axes ``ax`` (Gram-Schmidt) from
    (n, 3) or (3,) directions, or InputError if one is parallel to its spray axis."""
    xa = _per_point(x_axis, "x_axis", ax.shape[0], source)
    xa = xa - np.einsum("ij,ij->i", xa, ax)[:, None] * ax  # why: keep only the part about the axis
    return _normalised_rows(
        xa,
        1e-9,
        "expected x_axis not parallel to the spray axis, found parallel at point {i}",
        "x_axis",
        source,
    )


def _per_point(value: object, name: str, n: int, source: str) -> np.ndarray:
    """(n, 3) directions from (n, 3) ones or one (3,) used at every point, or InputError."""
    v = _to_float(value, name, source)
    if v.shape == (3,):
        v = np.broadcast_to(v, (n, 3))
    return _as_array(v, name, (n, 3), source)


def _normalised_rows(v: np.ndarray, tol: float, message: str, name: str, source: str) -> np.ndarray:
    """Rows of ``v`` scaled to unit length, or InputError ``message`` (fields ``i``, ``row``)
    naming the first row of length <= ``tol``."""
    norm = np.linalg.norm(v, axis=1)
    if (norm <= tol).any():
        i = int(np.argmax(norm <= tol))
        raise InputError(
            message.format(i=i, row=v[i].tolist()),
            source=source or None,
            where=None if source else name,
        )
    return v / norm[:, None]


def make_stroke(
    points: object,
    axes: object,
    *,
    speed: object | None = None,
    x_axis: object | None = None,
    source: str = "",
) -> Stroke:
    """Build a :class:`Stroke`, normalising the spray axes and the x axes.

    Parameters
    ----------
    points
        (N, 3) TCP positions, m.
    axes
        (N, 3) or (3,) spray directions (any non-zero length; a (3,) vector is used at every point).
    speed
        (N,) or scalar TCP speed, m/s, or None (job default).
    x_axis
        (N, 3) or (3,) gun x axis; its component along the spray axis is removed before
        normalising.  None = free.
    source
        Name for messages.

    Returns
    -------
    Stroke

    Raises
    ------
    InputError
        Bad shapes, non-finite values, a zero spray axis, an x axis parallel to the spray axis,
        or any check of :class:`Stroke`.
    """
    pts = _as_array(points, "points", (None, 3), source)
    n = pts.shape[0]
    ax = _normalised_axes(axes, n, source)
    sp = None
    if speed is not None:
        sp = _to_float(speed, "speed", source)
        if sp.ndim == 0:
            sp = np.full(n, float(sp))
    xa = None if x_axis is None else _normalised_x_axis(x_axis, ax, source)
    return Stroke(points=pts, axes=ax, speed=sp, x_axis=xa, source=source)


@dataclass(frozen=True)
class SprayPath:
    """A spray job: strokes in execution order.

    Parameters
    ----------
    strokes
        The strokes, in the order the gun sprays them.
    name
        Name for messages and reports (file name or pattern name).
    """

    strokes: tuple[Stroke, ...]
    name: str = ""

    def __post_init__(self) -> None:
        strokes = tuple(self.strokes)
        if not strokes:
            raise InputError(
                "expected at least one stroke, found none", where=self.name or "strokes"
            )
        for i, s in enumerate(strokes):
            if not isinstance(s, Stroke):
                raise InputError(
                    f"expected Stroke objects, found {type(s).__name__} at index {i}",
                    where=self.name or "strokes",
                )
        object.__setattr__(self, "strokes", strokes)


@dataclass(frozen=True)
class Corner:
    """A join of the user's polyline where the resampled path leaves it (SI units).

    Attributes
    ----------
    s
        Arc length of the vertex along the polyline, m.
    radius
        Smallest radius of curvature of the blend actually used, m (0 at a stop corner).
    turn
        Turn angle at the vertex, rad.
    tangent
        Distance from the vertex to where the blend begins and ends, m (0 at a stop).
    kind
        ``"blend"`` or ``"stop"``.
    """

    s: float
    radius: float
    turn: float
    tangent: float
    kind: str

    @property
    def bound(self) -> float:
        """Largest distance (m) of the blend from the polyline: the clothoid pair's midpoint
        distance from either line (:func:`planner.path.blends.blend_deviation`); 0 at a stop."""
        from planner.path.blends import blend_deviation  # why: blends imports the pieces

        return blend_deviation(self.radius, self.turn)


@dataclass(frozen=True)
class SampledStroke:
    """A stroke resampled uniformly in arc length.

    Attributes
    ----------
    s
        (M,) arc length from the stroke start, m; non-decreasing.  At a stop corner the corner
        sample is duplicated (same s, same point): the last sample of one segment and the first of
        the next, each with its own one-sided tangent.
    points
        (M, 3) TCP positions, m.
    axes
        (M, 3) unit spray axes.
    tangent
        (M, 3) unit tangent dp/ds.
    curvature_vec
        (M, 3) d2p/ds2, 1/m (points to the centre of curvature; norm = curvature).
    speed
        (M,) TCP speed, m/s.
    segments
        Half-open index ranges ``(start, stop)`` covering ``0..M`` without overlap; the gun is at
        rest at both ends of every segment (``points[start:stop]`` is one segment).  One segment
        unless the corner rule is ``"stop"`` (or a corner is a reversal).
    source
        The stroke's source, for messages.
    x_axis
        (M, 3) unit gun x axes perpendicular to ``axes``, or None if the stroke leaves it free.
    polyline
        (N, 3) the user's input points (duplicates merged), m: the path the TCP is measured
        against (:mod:`planner.path.deviation`); None if not kept.
    corners
        The :class:`Corner` joins of that polyline (blends and stops), in order.
    """

    s: np.ndarray
    points: np.ndarray
    axes: np.ndarray
    tangent: np.ndarray
    curvature_vec: np.ndarray
    speed: np.ndarray
    segments: tuple[tuple[int, int], ...]
    source: str = ""
    x_axis: np.ndarray | None = None
    polyline: np.ndarray | None = None
    corners: tuple[Corner, ...] = ()

    def __post_init__(self) -> None:
        for name in ("s", "points", "axes", "tangent", "curvature_vec", "speed"):
            object.__setattr__(self, name, _frozen(getattr(self, name)))
        for name in ("x_axis", "polyline"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, _frozen(getattr(self, name)))

    @property
    def length(self) -> float:
        """Total arc length, m."""
        return float(self.s[-1])
