"""Film thickness integrated in time over a trajectory, at every vertex of a surface.

Physics (mass balance defines the film).  The gun sends solids at ``Q phi eta`` (m^3/s:
flow x solids fraction x transfer efficiency).  On the plane normal to the spray axis at the
reference standoff h0 the footprint density f(u, v) (1/m^2) integrates to 1.  The spray is a
cone from the gun: a surface point at distance h along the axis and (u, v) across it sees the
footprint at (u, v) h0 / h, and the flux through its area element is

    dT/dt = Q phi eta f(u h0/h, v h0/h) (h0/h)^2 cos(psi) / cos(gamma),

inverse square from the reference standoff, psi the incidence between the ray and the surface
normal, gamma the ray's angle to the spray axis.  With d = p - g (gun g), cos(psi) / cos(gamma)
= -n.d / h.  On a plate normal to the spray at h0 every factor is 1 and the deposited volume is
Q phi eta x spray-on time.  The film is the dry solids volume per area, m.

Numerics.  Time: the midpoint rule on sub-steps so short that the footprint moves at most
``step_fraction`` of its resolution (the smaller width) per step; poses are interpolated linearly
between samples and the gun-on span edges are exact step edges.  Space: a ``cKDTree`` over the
vertices; consecutive sub-steps are grouped into chunks and each chunk touches only the vertices
inside a ball that bounds the spray cone over the depth window.  Memory: each chunk is evaluated
in blocks of at most ``max_block`` (sub-step, vertex) pairs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from planner.coat.gun import GunParameters
from planner.coat.occlusion import Occluder
from planner.coat.surface import Surface
from planner.coat.trajectory import SprayTrajectory
from robots.errors import InfeasibleError, InputError

#: Most sub-steps in one chunk (one spatial query). assumption: 4096 keeps the query's ball
#: close to the footprint even for a standing gun.
_CHUNK_SAMPLES = 4096

__all__ = ["DepositOptions", "CoatResult", "FineSamples", "fine_samples", "predict"]


@dataclass(frozen=True)
class DepositOptions:
    """Numerical options of the time integration.

    Attributes
    ----------
    step_fraction : float
        Largest footprint motion per time step over the model's resolution. assumption: 0.1
        (the convergence test shows 0.1 and 0.05 agree to 0.1 %).
    depth_window : tuple[float, float]
        Paint counts on surfaces at h0 x [lo, hi] along the spray axis. assumption: 0.5-1.5 x
        the reference standoff (a surface nearer or farther is not what the path sprays; the
        report's ``landed_share`` shows what is lost).
    occlusion : bool
        Ray test from the gun to every vertex against the surface's own triangles.
    occlusion_step : float
        With occlusion, the gun positions of one chunk (one ray origin) span at most this, m.
        assumption: 20 mm.
    max_block : int
        Largest number of (sub-step, vertex) pairs evaluated at once (memory bound: about
        100 bytes each).
    """

    step_fraction: float = 0.1
    depth_window: tuple[float, float] = (0.5, 1.5)
    occlusion: bool = False
    occlusion_step: float = 0.02
    max_block: int = 1_000_000

    def __post_init__(self) -> None:
        lo, hi = self.depth_window
        if not (0.0 < self.step_fraction <= 1.0):
            raise InputError(f"expected step_fraction in (0, 1], found {self.step_fraction}")
        if not (0.0 < lo < 1.0 < hi):
            raise InputError(f"expected a depth window lo < 1 < hi, found {self.depth_window}")
        if not (self.occlusion_step > 0.0 and self.max_block >= 1000):
            raise InputError("expected occlusion_step > 0 and max_block >= 1000")


@dataclass(frozen=True)
class FineSamples:
    """Gun-on sub-steps: midpoint positions (S, 3) m, axes (S, 3), major axes (S, 3), dt (S,) s."""

    position: np.ndarray
    axis: np.ndarray
    major: np.ndarray
    dt: np.ndarray


@dataclass(frozen=True)
class CoatResult:
    """Predicted film.

    Attributes
    ----------
    thickness : np.ndarray
        (N,) dry film thickness per vertex, m.
    surface : Surface
    spray_time : float
        Gun-on time, s.
    sprayed_volume : float
        Solids the gun delivers for landing, Q phi eta x spray time, m^3.
    deposited_volume : float
        Sum of thickness x vertex area, m^3.
    sub_steps : int
        Number of time steps integrated.
    """

    thickness: np.ndarray
    surface: Surface
    spray_time: float
    sprayed_volume: float
    deposited_volume: float
    sub_steps: int


def _interp_rows(t_new: np.ndarray, t: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """Linear interpolation of (M, k) rows sampled at ``t`` to ``t_new``."""
    i = np.clip(np.searchsorted(t, t_new, side="right") - 1, 0, t.size - 2)
    w = ((t_new - t[i]) / (t[i + 1] - t[i]))[:, None]
    return (1.0 - w) * rows[i] + w * rows[i + 1]


def _gun_on(mid: np.ndarray, spans: tuple[tuple[float, float], ...]) -> np.ndarray:
    """True where the time ``mid`` lies inside a span."""
    if not spans:
        return np.zeros(mid.shape, bool)
    sp = np.array(sorted(spans), float)
    end = np.maximum.accumulate(sp[:, 1])  # merged coverage: a later span may end earlier
    k = np.searchsorted(sp[:, 0], mid, side="right") - 1
    return (k >= 0) & (mid < end[np.clip(k, 0, None)])


def _unit(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rows normalised, and their norms."""
    n = np.linalg.norm(a, axis=1)
    return a / np.where(n > 0.0, n, 1.0)[:, None], n


def _travel_dirs(dp: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """Per interval travel direction; standing intervals take the previous moving one's."""
    d, n = _unit(dp)
    moving = n > 1e-9  # assumption: below 1 nm per sample the gun stands
    idx = np.where(moving, np.arange(n.size), -1)
    idx = np.maximum.accumulate(idx)
    return np.where((idx >= 0)[:, None], d[np.clip(idx, 0, None)], fallback)


def _major_axes(z: np.ndarray, ref: np.ndarray, across: bool) -> np.ndarray:
    """Major axis per sub-step: across the travel ``ref`` (z x ref) or ``ref`` itself, made
    perpendicular to the spray axis ``z``."""
    m = np.cross(z, ref) if across else ref - np.sum(ref * z, axis=1, keepdims=True) * z
    m, n = _unit(m)
    bad = n < 1e-6
    if bad.any():  # travel along the spray axis: any perpendicular direction
        alt = np.cross(z[bad], np.where(np.abs(z[bad, :1]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]]))
        m[bad] = _unit(alt)[0]
    return m


def fine_samples(
    traj: SprayTrajectory, gun: GunParameters, options: DepositOptions | None = None
) -> FineSamples:
    """The gun-on midpoint sub-steps of ``traj`` fine enough for ``gun``'s footprint."""
    opts = options or DepositOptions()
    t0, t1 = float(traj.t[0]), float(traj.t[-1])
    edges = [x for sp in traj.spans for x in sp if t0 < x < t1]
    t = np.unique(np.concatenate([traj.t, np.asarray(edges, float)]))
    pos = _interp_rows(t, traj.t, traj.position)
    ax = _unit(_interp_rows(t, traj.t, traj.axis))[0]
    xa = _interp_rows(t, traj.t, traj.x_axis)
    dp = np.diff(pos, axis=0)
    travel = _travel_dirs(dp, xa[:-1])
    on = _gun_on(0.5 * (t[1:] + t[:-1]), traj.spans)
    angle = np.arccos(np.clip(np.sum(ax[1:] * ax[:-1], axis=1), -1.0, 1.0))
    move = np.maximum(np.linalg.norm(dp, axis=1), gun.standoff * angle)
    step = opts.step_fraction * gun.model.resolution()
    n = np.where(on, np.maximum(1, np.ceil(move / step)), 0).astype(np.int64)
    k = np.repeat(np.arange(n.size), n)
    first = np.concatenate([[0], np.cumsum(n)[:-1]])
    frac = ((np.arange(k.size) - first[k] + 0.5) / np.maximum(n[k], 1))[:, None]
    p = pos[k] + frac * dp[k]
    z = _unit(ax[k] + frac * (ax[k + 1] - ax[k]))[0]
    ref = travel[k] if gun.fan == "across" else xa[k] + frac * (xa[k + 1] - xa[k])
    dt = (np.diff(t) / np.maximum(n, 1))[k]
    return FineSamples(p, z, _major_axes(z, ref, gun.fan == "across"), dt)


def _cone_ball(gun: GunParameters, window: tuple[float, float]) -> tuple[float, float]:
    """(centre distance along the axis, radius) of a ball holding the spray cone's frustum
    between h0 window[0] and h0 window[1], m."""
    h0 = gun.standoff
    r0 = max(gun.model.reach())
    h1, h2 = window[0] * h0, window[1] * h0
    r1, r2 = r0 * h1 / h0, r0 * h2 / h0
    c = float(np.clip((h2**2 + r2**2 - h1**2 - r1**2) / (2.0 * (h2 - h1)), h1, h2))
    return c, float(max(np.hypot(c - h1, r1), np.hypot(h2 - c, r2)))


def _chunks(points: np.ndarray, length: float, most: int) -> list[slice]:
    """Consecutive runs of sub-steps whose ``points`` travel at most ``length``, <= ``most`` long."""
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    ids = np.floor(cum / length).astype(np.int64)
    starts = np.concatenate([[0], np.flatnonzero(np.diff(ids)) + 1, [points.shape[0]]])
    out = []
    for a, b in zip(starts[:-1], starts[1:]):
        out.extend(slice(s, min(s + most, b)) for s in range(a, b, most))
    return out


def _block_rate(
    fs: FineSamples, sl: slice, verts: np.ndarray, normals: np.ndarray, gun: GunParameters, win
) -> np.ndarray:
    """Film per vertex (m) from the sub-steps ``sl`` on ``verts`` / ``normals`` (K, 3).

    Dense only for the cheap part (the gun-frame coordinates by matrix products and the
    footprint box test); the density and the distance and incidence factors are evaluated on
    the (sub-step, vertex) pairs inside the footprint only, and summed per vertex.
    """
    g, z, x = fs.position[sl], fs.axis[sl], fs.major[sl]
    y = np.cross(z, x)
    h0 = gun.standoff
    ra, rb = gun.model.reach()
    # dense part in float32 about the block's mean gun position (|p - g| < 1 m: 1e-7 m rounding)
    o = g.mean(axis=0)
    pl = np.ascontiguousarray((verts - o).T, dtype=np.float32)  # (3, K)
    gl = g - o
    h = z.astype(np.float32) @ pl - np.sum(gl * z, axis=1, dtype=np.float32)[:, None]
    u = x.astype(np.float32) @ pl - np.sum(gl * x, axis=1, dtype=np.float32)[:, None]
    v = y.astype(np.float32) @ pl - np.sum(gl * y, axis=1, dtype=np.float32)[:, None]
    nl = normals.astype(np.float32)
    nd = np.sum(nl * pl.T, axis=1)[None, :] - (gl @ normals.T).astype(np.float32)
    inside = (h > win[0]) & (h < win[1]) & (nd < 0.0)
    inside &= (np.abs(u) <= np.float32(ra / h0) * h) & (np.abs(v) <= np.float32(rb / h0) * h)
    k = np.flatnonzero(inside)
    if k.size == 0:
        return np.zeros(verts.shape[0])
    i, j = np.divmod(k, verts.shape[0])
    hs = h.ravel()[k].astype(float)
    s = h0 / hs
    dens = gun.model.density(u.ravel()[k] * s, v.ravel()[k] * s)
    rate = dens * (s * s) * (-nd.ravel()[k].astype(float) / hs) * fs.dt[sl][i]
    return gun.solids_rate * np.bincount(j, weights=rate, minlength=verts.shape[0])


def _near_chunk(
    fs: FineSamples, sl: slice, verts: np.ndarray, gun: GunParameters, win
) -> np.ndarray:
    """Mask of ``verts`` that any footprint of the chunk ``sl`` can reach: inside the depth
    window and the spray cone (the larger reach, any rotation) about the chunk's mean pose,
    widened by how far the gun and its axis wander within the chunk."""
    g, z = fs.position[sl], fs.axis[sl]
    gm = g.mean(axis=0)
    zm = z.sum(axis=0)
    zm /= np.linalg.norm(zm)
    spread = float(np.linalg.norm(g - gm, axis=1).max())
    tilt = float(np.arccos(np.clip((z @ zm).min(), -1.0, 1.0)))
    margin = spread + win[1] * np.tan(min(tilt, 1.2))
    d = verts - gm
    h = d @ zm
    r = np.linalg.norm(d - h[:, None] * zm, axis=1)
    reach = max(gun.model.reach()) / gun.standoff
    return (h > win[0] - margin) & (h < win[1] + margin) & (r <= reach * h + margin)


def predict(
    traj: SprayTrajectory,
    surface: Surface,
    gun: GunParameters,
    options: DepositOptions | None = None,
) -> CoatResult:
    """Film thickness (m) at every vertex of ``surface`` after ``traj`` with ``gun``.

    Raises
    ------
    InfeasibleError
        No paint lands: the gun is never on, or the spray never meets the surface.
    """
    opts = options or DepositOptions()
    fs = fine_samples(traj, gun, opts)
    spray_time = float(fs.dt.sum())
    if fs.dt.size == 0 or spray_time <= 0.0:
        raise InfeasibleError("no paint lands: the gun is never on (no stroke time range)")
    win = (opts.depth_window[0] * gun.standoff, opts.depth_window[1] * gun.standoff)
    hc, rho = _cone_ball(gun, opts.depth_window)
    centres = fs.position + hc * fs.axis
    length = 0.5 * max(gun.model.reach())  # assumption: chunks of half the footprint
    if opts.occlusion:
        length = min(length, opts.occlusion_step)
    tree = cKDTree(surface.vertices)
    occluder = Occluder(surface) if opts.occlusion else None
    film = np.zeros(surface.vertices.shape[0])
    for sl in _chunks(centres, length, _CHUNK_SAMPLES):
        c = centres[sl].mean(axis=0)
        r = rho + float(np.linalg.norm(centres[sl] - c, axis=1).max())
        idx = np.asarray(tree.query_ball_point(c, r), dtype=np.int64)
        if idx.size == 0:
            continue
        idx = idx[_near_chunk(fs, sl, surface.vertices[idx], gun, win)]
        if idx.size == 0:
            continue
        verts, normals = surface.vertices[idx], surface.normals[idx]
        part = np.zeros(idx.size)
        per = max(1, opts.max_block // idx.size)
        for a in range(sl.start, sl.stop, per):
            part += _block_rate(fs, slice(a, min(a + per, sl.stop)), verts, normals, gun, win)
        if occluder is not None:
            hit = part > 0.0
            origin = fs.position[sl].mean(axis=0)
            part[hit] *= occluder.visible(origin, idx[hit])
        film[idx] += part
    deposited = float(film @ surface.areas)
    if not deposited > 0.0:
        raise InfeasibleError(
            "no paint lands: the spray never meets the surface (check the workpiece placement, "
            "the standoff and the gun's depth window)"
        )
    return CoatResult(
        film, surface, spray_time, gun.solids_rate * spray_time, deposited, fs.dt.size
    )
