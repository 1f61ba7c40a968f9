"""Check: the TCP visits every waypoint, in order, and stays on the waypoint path between them.

Path rule
---------
The path is the polyline through the waypoints of each stroke (the checker does not re-create the
planner's spline).  A waypoint is *visited* at the first time, after the previous waypoint's
visit, at which the TCP polyline (the TCP positions joined by straight segments) comes within
``path_tol`` of it; every waypoint must be visited, in order, except corners where a blend arc of
radius ``blend_radius`` may pass farther than ``path_tol`` from the waypoint (turn angle theta with
``blend_radius (1 / cos(theta / 2) - 1) > path_tol``).  The samples between a stroke's first and
last visit are *on the path*: each must lie within ``path_tol`` of the stroke's polyline, except
within a blend's tangent length of an exempt corner; with a gun column only the samples with the
gun on (a split stroke's overrun and turn-around run gun-off, off the path by design).  The waypoints must therefore resolve the
curvature: a chord c on a radius R is off the curve by the sagitta c^2 / (8 R).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from planner.checks.episodes import episodes
from planner.checks.finding import Finding
from planner.checks.options import CheckOptions
from planner.checks.path_geometry import exempt_corners, polyline_distance, seg_dist
from planner.checks.tolerances import MAX_SEARCH_SEGMENT
from planner.checks.trajectory import Trajectory
from planner.checks.violation import Violation

__all__ = ["WaypointPath", "check_path"]


class WaypointPath:
    """Waypoints not visited in order, and on-path samples off the path (the path rule)."""

    def run(self, traj: Trajectory) -> Finding:
        """The ``path`` line and the path figures (``not given`` without a path)."""
        if traj.strokes is None:
            return Finding(statuses={"path": "not given"})
        q, t = traj.q, traj.t
        ok_rows = np.isfinite(q).all(axis=1) & traj.finite_t
        notes: tuple[str, ...] = ()
        if not ok_rows.all():
            notes = ("samples with non-finite values are left out of the path check",)
        if ok_rows.sum() < 2:
            return Finding(statuses={"path": "skipped: fewer than 2 finite samples"}, notes=notes)
        p = traj.robot.fk(q[ok_rows])[:, :3, 3]
        gun = None if traj.gun is None else traj.gun[ok_rows]
        found, path_dev, path_visit = check_path(t[ok_rows], p, traj.strokes, traj.options, gun)
        return Finding(
            found,
            counts={"path": len(found)},
            notes=notes,
            path_max_deviation=path_dev,
            path_worst_visit=path_visit,
        )


def check_path(
    t: np.ndarray,
    p: np.ndarray,
    strokes: list[np.ndarray],
    opts: CheckOptions,
    gun: np.ndarray | None = None,
) -> tuple[list[Violation], float, float]:
    """Waypoint visits in order and on-path deviation (see the module docstring's path rule).

    Parameters
    ----------
    t : np.ndarray
        (K,) times of the finite samples, s.
    p : np.ndarray
        (K, 3) TCP positions at those times, m.
    strokes : list[np.ndarray]
        Waypoints (N, 3) per stroke, m.
    opts : CheckOptions
        ``path_tol`` and ``blend_radius``, m.
    gun : np.ndarray | None
        (K,) bool, the gun on: only those samples are on the path (None: every sample).

    Returns
    -------
    tuple[list[Violation], float, float]
        The violations, the largest on-path deviation (m) and the worst waypoint visit (m).
    """
    from scipy.spatial import cKDTree

    tol = opts.path_tol
    seg_a, seg_b = p[:-1], p[1:]
    seg_len = np.linalg.norm(seg_b - seg_a, axis=1)
    radius = tol + 0.5 * min(float(seg_len.max()), MAX_SEARCH_SEGMENT) + 1e-12
    tree = cKDTree(p)
    out: list[Violation] = []
    cursor = (0, 0.0)  # (segment, parameter) of the previous visit
    worst_visit, worst_dev = 0.0, 0.0
    for si, w in enumerate(strokes):
        exempt, zone = exempt_corners(w, opts)
        cand_lists = tree.query_ball_point(w, radius)
        visit_t, missed, cursor, worst_visit = _visit_waypoints(
            w, exempt, cand_lists, seg_a, seg_b, t, tol, cursor, worst_visit
        )
        if missed:
            out.extend(_missed_waypoints(si, w, np.asarray(missed), tree, t, tol))
            d_near, _ = tree.query(w[missed])
            worst_visit = max(worst_visit, float(np.max(d_near)))
        # on-path samples: between the stroke's first and last visit
        vt = visit_t[np.isfinite(visit_t)]
        if vt.size < 2:
            continue
        on = (t >= vt[0]) & (t <= vt[-1])
        if gun is not None:
            on &= gun
        if not on.any():
            continue
        dist = _on_path_distance(p[on], w, exempt, zone)
        worst_dev = max(worst_dev, float(dist.max()))
        bad = dist > tol
        if bad.any():
            out.extend(_deviation_episodes(si, t[on], dist, bad, tol))
    for k, v in enumerate(out):  # path records carry no joint
        if v.method == "deviation":
            out[k] = Violation(
                v.time, None, v.quantity, v.value, v.limit, v.message, v.method, None, v.t_end
            )
    return out, worst_dev, worst_visit


def _visit_waypoints(
    w: np.ndarray,
    exempt: np.ndarray,
    cand_lists: Any,
    seg_a: np.ndarray,
    seg_b: np.ndarray,
    t: np.ndarray,
    tol: float,
    cursor: tuple[int, float],
    worst_visit: float,
) -> tuple[np.ndarray, list[int], tuple[int, float], float]:
    """Visit times of the waypoints of one stroke (NaN if exempt or missed), in order.

    Returns the visit times (s), the missed waypoints, the last visit's (segment, parameter)
    and the worst visit distance so far (m).
    """
    k_prev, u_prev = cursor
    visit_t = np.full(w.shape[0], np.nan)
    missed: list[int] = []
    for i, pt in enumerate(w):
        if exempt[i]:
            continue
        hit = _first_close_pass(pt, cand_lists[i], seg_a, seg_b, tol, k_prev, u_prev)
        if hit is None:
            missed.append(i)
            continue
        k_prev, u_prev, d = hit
        worst_visit = max(worst_visit, d)
        visit_t[i] = t[k_prev] + u_prev * (t[k_prev + 1] - t[k_prev])
    return visit_t, missed, (k_prev, u_prev), worst_visit


def _first_close_pass(
    pt: np.ndarray,
    cands: Any,
    seg_a: np.ndarray,
    seg_b: np.ndarray,
    tol: float,
    k_prev: int,
    u_prev: float,
) -> tuple[int, float, float] | None:
    """(segment, parameter, distance m) of the visit of waypoint ``pt`` after the previous one.

    ``cands`` are the TCP samples near ``pt``; None when no segment after the previous visit
    comes within ``tol`` (m).
    """
    c = np.asarray(cands, dtype=int)
    segs = np.unique(np.r_[c - 1, c])
    segs = segs[(segs >= k_prev) & (segs < seg_a.shape[0])]
    if not segs.size:
        return None
    d, u = seg_dist(pt, seg_a[segs], seg_b[segs])
    later = (segs > k_prev) | (u >= u_prev - 1e-12)
    ok = np.flatnonzero((d <= tol) & later)
    if not ok.size:
        return None
    m = ok[0]
    # the best point of the first close pass: follow it while it gets closer
    run = ok[(ok - m) == np.arange(ok.size)] if ok.size > 1 else ok
    m = run[int(np.argmin(d[run]))]
    return int(segs[m]), float(u[m]), float(d[m])


def _on_path_distance(
    p_on: np.ndarray, w: np.ndarray, exempt: np.ndarray, zone: np.ndarray
) -> np.ndarray:
    """(K,) distance (m) of the on-path TCP samples from the stroke, 0 near exempt corners."""
    from scipy.spatial import cKDTree

    dist = polyline_distance(p_on, w)
    if exempt.any():
        dc = (
            np.linalg.norm(p_on[:, None, :] - w[exempt][None, :, :], axis=2)
            if exempt.sum() * p_on.shape[0] <= 5_000_000
            else None
        )
        if dc is not None:
            near = (dc <= zone[exempt][None, :]).any(axis=1)
        else:
            ctree = cKDTree(w[exempt])
            near = np.zeros(p_on.shape[0], dtype=bool)
            for j, lst in enumerate(ctree.query_ball_point(p_on, float(zone.max()))):
                near[j] = any(
                    np.linalg.norm(p_on[j] - w[exempt][c]) <= zone[exempt][c] for c in lst
                )
        dist = np.where(near, 0.0, dist)
    return dist


def _deviation_episodes(
    si: int, tt: np.ndarray, dist: np.ndarray, bad: np.ndarray, tol: float
) -> list[Violation]:
    """Records of the runs of on-path samples of stroke ``si`` farther than ``tol`` (m)."""
    return episodes(
        bad[:, None],
        tt,
        dist[:, None],
        np.array([tol]),
        "path",
        "deviation",
        [f"stroke {si + 1}"],
        ["m"],
        "TCP distance from the waypoint polyline",
    )


def _missed_waypoints(
    si: int, w: np.ndarray, missed: np.ndarray, tree: Any, t: np.ndarray, tol: float
) -> list[Violation]:
    """One record per run of consecutive waypoints of stroke ``si`` that were not visited."""
    d, k = tree.query(w[missed])
    cut = np.flatnonzero(np.diff(missed) > 1) + 1
    out = []
    for run in np.split(np.arange(missed.size), cut):
        worst = run[int(np.argmax(d[run]))]
        a, b = int(missed[run[0]]), int(missed[run[-1]])
        which = f"waypoint {a + 1}" if a == b else f"waypoints {a + 1}..{b + 1}"
        out.append(
            Violation(
                float(t[k[run[0]]]),
                None,
                "path",
                float(d[worst]),
                tol,
                f"stroke {si + 1} {which} (of {w.shape[0]}) not visited in order within "
                f"{tol * 1e3:.4g} mm; waypoint {int(missed[worst]) + 1} at "
                f"{np.array2string(w[missed[worst]] * 1e3, precision=3)} mm is {d[worst] * 1e3:.4g} mm "
                f"from the nearest TCP sample (t={t[k[worst]]:.6f} s)",
                "waypoint",
                None,
                float(t[k[run[-1]]]),
            )
        )
    return out
