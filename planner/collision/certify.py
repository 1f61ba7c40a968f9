"""Certification of a sampled trajectory: every sample, and a motion bound between samples.

In: a robot, sample times, joint references (rates, accelerations optional) and a
:class:`~planner.collision.scene.Scene`.  Out: a :class:`Validation`, i.e. certified clearance
(a lower bound over the whole trajectory) or the first collision.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from planner.collision.clearance import motion_levers
from planner.collision.scene import Collision, Scene, _check_times, contact_run
from robots.errors import InputError
from robots.model import Robot

__all__ = [
    "CLEARANCE_RULES",
    "DEFAULT_CLEARANCE_MARGIN",
    "DEFAULT_CLEARANCE_RULE",
    "Validation",
    "validate",
]

#: Clearance (m) the links and gun body are asked to keep from every obstacle: the QP's row
#: target and the figure a plan and ``check --scene`` are held to. assumption: 20 mm (the same
#: as :attr:`planner.redundancy.RedundancyOptions.clearance_margin`; a test holds them equal).
DEFAULT_CLEARANCE_MARGIN = 0.02
#: What a clearance below the margin does: ``"refuse"`` (the plan is infeasible, the check
#: UNSAFE) or ``"warn"`` (a warning in the report and the summary, exit 0).
CLEARANCE_RULES = ("refuse", "warn")
#: assumption: a margin is a requirement unless the user says otherwise (refused below it).
DEFAULT_CLEARANCE_RULE = "refuse"

#: validate(): exact clearances below this (m) are also checked with fcl's boolean test.
#: assumption: 1 mm, far above both engines' rounding.
FCL_CHECK_BAND = 1e-3
#: validate(): largest number of interval halvings where the motion bound cannot certify a sample
#: interval. assumption: 10 halvings of a 4 ms interval give 4 us, far below any real motion.
MAX_SUBDIVISION = 10


@dataclass
class Validation:
    """Outcome of :func:`validate`.

    Attributes
    ----------
    collision_free : bool
        Certified: no contact at any sample nor between samples (motion bound, refined by interval
        halving where needed).
    min_clearance : float
        Smallest signed distance over all evaluated instants (samples and halving points), m.
    lower_bound : float
        Certified lower bound of the clearance over the whole trajectory, m.
    clearance : np.ndarray
        (N,) minimum signed distance at every output sample, m (for plots).
    pair : np.ndarray
        (N,) index of the closest pair per sample (``pair_names``).
    pair_names : tuple
    closest_pair : tuple[str, str] | None
        Pair at ``min_clearance``.
    closest_time : float
        Time of ``min_clearance``, s.
    collision : Collision | None
        First contact (pair, time, depth).
    uncertified : list[tuple[float, float]]
        Time spans where neither a contact nor freedom could be shown after
        :data:`MAX_SUBDIVISION` halvings (treated as not collision-free).
    fcl_disagreements : int
        Samples where fcl's boolean test found a contact the exact distance did not (counted as
        contacts).
    margin : float
        Clearance asked for, m; ``below_margin`` tells whether ``min_clearance`` < margin.
    queries : int
        Capsule-obstacle distance queries made.
    interval_bound : np.ndarray
        (N - 1,) the motion bound ``(d_i + d_i+1 - V h) / 2`` of every output interval before
        any halving, m.
    """

    collision_free: bool
    min_clearance: float
    lower_bound: float
    clearance: np.ndarray
    pair: np.ndarray
    pair_names: tuple
    closest_pair: tuple[str, str] | None
    closest_time: float
    collision: Collision | None
    uncertified: list = field(default_factory=list)
    fcl_disagreements: int = 0
    margin: float = 0.0
    queries: int = 0
    interval_bound: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def min_clearance_mm(self) -> float:
        return self.min_clearance * 1000.0

    @property
    def below_margin(self) -> bool:
        return self.min_clearance < self.margin

    def report(self) -> dict:
        """The figures for ``report.json``."""
        return {
            "min_clearance_mm": self.min_clearance * 1000.0,
            "clearance_lower_bound_mm": self.lower_bound * 1000.0,
            "closest_pair": list(self.closest_pair) if self.closest_pair else None,
            "closest_time_s": self.closest_time,
            "collision_free": self.collision_free,
            "collision": None if self.collision is None else self.collision.as_dict(),
            "uncertified_spans_s": [list(s) for s in self.uncertified],
            "margin_mm": self.margin * 1000.0,
        }


def _interpolate(
    q0: np.ndarray,
    q1: np.ndarray,
    v0: np.ndarray | None,
    v1: np.ndarray | None,
    h: np.ndarray,
    s: np.ndarray,
) -> np.ndarray:
    """Cubic Hermite (with rates) or linear interpolation at fractions s in [0, 1]."""
    if v0 is None:
        return q0 + s[:, None] * (q1 - q0)
    s2, s3 = s * s, s * s * s
    h00, h10, h01, h11 = 2 * s3 - 3 * s2 + 1, s3 - 2 * s2 + s, -2 * s3 + 3 * s2, s3 - s2
    hh = h[:, None]
    return h00[:, None] * q0 + h10[:, None] * hh * v0 + h01[:, None] * q1 + h11[:, None] * hh * v1


def validate(
    robot: Robot,
    t: np.ndarray,
    q: np.ndarray,
    scene: Scene,
    *,
    margin: float = 0.0,
    qd: np.ndarray | None = None,
    qdd: np.ndarray | None = None,
    fcl_check: bool = True,
) -> Validation:
    """Check a trajectory at every output sample and bound what happens between samples.

    Motion bound (why a sample interval [t_i, t_i+1] of length h with no contact at its ends can
    still be certified free):

    1. Joint rates.  If |qdd_j| <= a_j on the interval, then
       ``|qd_j(t)| <= min(|qd_j(t_i)| + a_j (t - t_i), |qd_j(t_i+1)| + a_j (t_i+1 - t))
       <= (|qd_j(t_i)| + |qd_j(t_i+1)| + a_j h) / 2 =: w_j``.  Without ``qd`` the mean value
       theorem gives ``w_j = |q_j(t_i+1) - q_j(t_i)| / h + a_j h``.  a_j is the robot's
       acceleration limit (the planner's references respect it), or the largest |qdd_j| at the
       two samples if larger.
    2. Point speeds.  A point p of capsule c moves at
       ``|v| <= sum_j |qd_j| |p - o_j| <= V_c := sum_j w_j lambda[c, j]`` with the
       configuration-independent levers of :func:`motion_levers`.
    3. Distances.  The signed distance of a capsule to a static obstacle is 1-Lipschitz in the
       largest displacement of its core points (``d = sd(core) - radius``, and the signed
       distance of convex pieces is 1-Lipschitz under Hausdorff perturbations), so
       ``|dd/dt| <= V_c`` (``V_a + V_b`` for two capsules).  Hence on the interval
       ``d(t) >= max(d_i - V (t - t_i), d_i+1 - V (t_i+1 - t)) >= (d_i + d_i+1 - V h) / 2``,
       with V the largest rate over the pairs and d the per-sample minimum over the pairs.
       If that bound is > 0 the interval is free.
    4. Otherwise the interval is halved (the joint path between samples is the cubic Hermite
       interpolant of q and qd, or linear without qd), the midpoint is checked, and step 3 is
       repeated on both halves with the same V, up to :data:`MAX_SUBDIVISION` times.

    Parameters
    ----------
    robot : Robot
    t : np.ndarray
        (N,) sample times, s.
    q : np.ndarray
        (N, dof) joint references.
    scene : Scene
        Built for ``robot``.
    margin : float
        Clearance asked for, m (reported as ``below_margin``; contacts are d < 0).
    qd, qdd : np.ndarray | None
        (N, dof) joint rates and accelerations (tighter bound, Hermite interpolation).
    fcl_check : bool
        Also run fcl's boolean test where the exact clearance is below :data:`FCL_CHECK_BAND`.

    Returns
    -------
    Validation
    """
    t, q, qd, qdd = _check_inputs(robot, t, q, scene, margin, qd, qdd)
    N = q.shape[0]
    d, pair, _ = scene.distances(q)
    queries = N * scene._pairs.shape[0]
    fcl_hit = _fcl_contacts(scene, q, d, fcl_check)
    instants = ([t], [d], [pair], [fcl_hit])  # times, distances, pairs, fcl flags
    uncertified: list[tuple[float, float]] = []
    lower_bound = float(np.min(d)) if N else np.inf
    interval_bound = np.zeros(0)
    if N > 1:
        V = _rate_bound(robot, scene, t, q, qd, qdd)
        lower_bound, uncertified, interval_bound, more = _halve_intervals(
            scene, t, q, qd, d, V, lower_bound, instants
        )
        queries += more
    T_all, D_all, P_all, H_all = (np.concatenate(x) for x in instants)
    order = np.argsort(T_all, kind="stable")
    T_all, D_all, P_all, H_all = T_all[order], D_all[order], P_all[order], H_all[order]
    k = int(np.argmin(D_all))
    min_clear = float(D_all[k])
    names = scene.pair_names
    closest = names[P_all[k]] if P_all[k] >= 0 else None
    collision = _first_contact(t, T_all, D_all, P_all, H_all, names)
    if collision is not None:
        lower_bound = min(lower_bound, min_clear, 0.0)
    return Validation(
        collision_free=collision is None and not uncertified,
        min_clearance=min_clear,
        lower_bound=float(lower_bound),
        clearance=d,
        pair=pair,
        pair_names=names,
        closest_pair=closest,
        closest_time=float(T_all[k]),
        collision=collision,
        uncertified=uncertified,
        fcl_disagreements=int(fcl_hit.sum()),
        margin=float(margin),
        queries=int(queries),
        interval_bound=interval_bound,
    )


def _check_inputs(
    robot: Robot,
    t: np.ndarray,
    q: np.ndarray,
    scene: Scene,
    margin: float,
    qd: np.ndarray | None,
    qdd: np.ndarray | None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, np.ndarray | None]:
    """The checked (t, q, qd, qdd) of :func:`validate`; InputError naming the bad argument."""
    if scene.robot is not robot and (
        scene.robot.name != robot.name or scene.robot.dof != robot.dof
    ):
        raise InputError(
            f"scene built for robot {scene.robot.name!r}, not {robot.name!r}", where="scene"
        )
    q = robot.check_q(q, "q")
    if q.ndim != 2 or q.shape[0] < 1:
        raise InputError(f"expected q of shape (N, {robot.dof}), found {q.shape}", where="q")
    N = q.shape[0]
    t = _check_times(t, N)
    if not (isinstance(margin, (int, float)) and math.isfinite(margin) and margin >= 0):
        raise InputError(f"expected a margin >= 0 m, found {margin!r}", where="margin")
    qd = None if qd is None else robot.check_q(qd, "qd")
    qdd = None if qdd is None else robot.check_q(qdd, "qdd")
    for name, arr in (("qd", qd), ("qdd", qdd)):
        if arr is not None and arr.shape != q.shape:
            raise InputError(f"expected shape {q.shape}, found {arr.shape}", where=name)
    return t, q, qd, qdd


def _fcl_contacts(scene: Scene, q: np.ndarray, d: np.ndarray, fcl_check: bool) -> np.ndarray:
    """(N,) fcl's boolean contact at the samples whose exact clearance d (N,) m lies in
    [0, :data:`FCL_CHECK_BAND`)."""
    fcl_hit = np.zeros(q.shape[0], dtype=bool)  # fcl contact where the exact distance is >= 0
    if fcl_check and scene._pairs.shape[0]:
        near = np.nonzero((d < FCL_CHECK_BAND) & (d >= 0.0))[0]
        if near.size:
            fcl_hit[near] = scene.collides_fcl(q[near]).any(axis=1)
    return fcl_hit


def _rate_bound(
    robot: Robot,
    scene: Scene,
    t: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray | None,
    qdd: np.ndarray | None,
) -> np.ndarray:
    """(N - 1,) V: the largest rate of change of any pair's distance on each sample interval,
    m/s (steps 1 to 3 of :func:`validate`)."""
    N = q.shape[0]
    h = np.diff(t)
    acc = np.broadcast_to(robot.acceleration_limit, (N - 1, robot.dof)).copy()
    if qdd is not None:
        acc = np.maximum(acc, np.maximum(np.abs(qdd[:-1]), np.abs(qdd[1:])))
    if qd is not None:
        w = 0.5 * (np.abs(qd[:-1]) + np.abs(qd[1:]) + acc * h[:, None])
    else:
        w = np.abs(np.diff(q, axis=0)) / h[:, None] + acc * h[:, None]
    lev = motion_levers(scene)  # (C, dof)
    Vc = w @ lev.T  # (N-1, C)
    kinds = scene._pairs[:, 1]
    if np.any(kinds == 2):
        sp = scene._pairs[kinds == 2]
        Vmax = np.maximum(Vc.max(axis=1), (Vc[:, sp[:, 0]] + Vc[:, sp[:, 2]]).max(axis=1))
    else:
        Vmax = Vc.max(axis=1)
    return Vmax


def _halve_intervals(
    scene: Scene,
    t: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray | None,
    d: np.ndarray,
    Vmax: np.ndarray,
    lower_bound: float,
    instants: tuple[list, list, list, list],
) -> tuple[float, list[tuple[float, float]], np.ndarray, int]:
    """Steps 3 and 4 of :func:`validate`: certify each interval by the motion bound, halving the
    ones it cannot certify.  The midpoints are appended to ``instants`` (times, distances, pairs,
    fcl flags).  Returns (lower bound m, uncertified spans s, bound of every output interval
    before halving m, distance queries made)."""
    N = q.shape[0]
    times, dists, pairs_, flags = instants
    queries = 0
    uncertified: list[tuple[float, float]] = []
    # intervals: (left time, right time, left d, right d, V, index of the output interval)
    ta, tb, da, db, V, iv = t[:-1], t[1:], d[:-1], d[1:], Vmax, np.arange(N - 1)
    interval_bound = 0.5 * (da + db - V * (tb - ta))
    for depth in range(MAX_SUBDIVISION + 1):
        lbv = 0.5 * (da + db - V * (tb - ta))
        bad = (lbv <= 0.0) & (da >= 0.0) & (db >= 0.0)
        ok_lb = lbv[~bad & (da >= 0.0) & (db >= 0.0)]
        if ok_lb.size:
            lower_bound = min(lower_bound, float(ok_lb.min()))
        if not bad.any():
            break
        ta, tb, da, db, V, iv = ta[bad], tb[bad], da[bad], db[bad], V[bad], iv[bad]
        if depth == MAX_SUBDIVISION:
            uncertified = [(float(x), float(y)) for x, y in zip(ta, tb)]
            lower_bound = min(lower_bound, float(lbv[bad].min()))
            break
        tm = 0.5 * (ta + tb)
        qm = _midpoint_joints(t, q, qd, iv, tm)
        dm, pm, _ = scene.distances(qm)
        queries += qm.shape[0] * scene._pairs.shape[0]
        times.append(tm)
        dists.append(dm)
        pairs_.append(pm)
        flags.append(np.zeros(tm.size, dtype=bool))
        ta, tb = np.concatenate([ta, tm]), np.concatenate([tm, tb])
        da, db = np.concatenate([da, dm]), np.concatenate([dm, db])
        V, iv = np.concatenate([V, V]), np.concatenate([iv, iv])
    return lower_bound, uncertified, interval_bound, queries


def _midpoint_joints(
    t: np.ndarray, q: np.ndarray, qd: np.ndarray | None, iv: np.ndarray, tm: np.ndarray
) -> np.ndarray:
    """Joint values at times tm (s) inside the output intervals iv (Hermite, or linear)."""
    hseg = t[iv + 1] - t[iv]
    s = (tm - t[iv]) / hseg
    return _interpolate(
        q[iv],
        q[iv + 1],
        None if qd is None else qd[iv],
        None if qd is None else qd[iv + 1],
        hseg,
        s,
    )


def _first_contact(
    t: np.ndarray,
    T_all: np.ndarray,
    D_all: np.ndarray,
    P_all: np.ndarray,
    H_all: np.ndarray,
    names: tuple,
) -> Collision | None:
    """The first contact among the time-sorted instants (d < 0 or an fcl contact), named by the
    pair of the deepest penetration over the run of touching instants that starts there."""
    N = t.size
    run = contact_run((D_all < 0.0) | H_all, D_all)
    if run is None:
        return None
    i, k = run
    sample = int(np.searchsorted(t, T_all[i]))
    # the pair and depth of the deepest instant of the run (an fcl-only contact has depth 0)
    return Collision(
        names[P_all[k]] if P_all[k] >= 0 else ("?", "?"),
        float(T_all[i]),
        min(sample, N - 1),
        float(max(0.0, -D_all[k])),
        float(T_all[k]),
    )
