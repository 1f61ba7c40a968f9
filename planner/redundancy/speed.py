"""The ``speed`` method: the ``qp`` result refined by one whole-stroke NLP (CasADi + IPOPT) that
chooses the redundancy for the time law.

The QP chooses r(s) for the indicators and the joint speed at the commanded TCP speed; the
acceleration and jerk that the time law must then live with are not in it.  This stage takes
the QP's r(s) and branch and solves, in sequential convex steps around it, one NLP over the whole
stroke:

- unknowns: a cubic B-spline increment dr(s) of the redundancy (coefficients every
  ``knot_spacing``), and the squared path speed b = sd^2 (m^2/s^2) on a grid every
  :data:`GRID_SPACING` along the stroke;
- the joint path linearised in dr: q(s) = q0(s) + dq/dr(s) dr(s) (dq/dr exact, from the
  kinematic Jacobian by the implicit function theorem, ``planner.redundancy.speed_derivatives``;
  central differences of the closed form only for an arm angle without the SRS closed form), its
  path derivatives q', q'', q''' by differences on the samples (linear maps of the
  coefficients; the path itself is given as samples);
- constraints at every grid point and joint: velocity q' sqrt(b), acceleration q'' b + q' b'/2,
  jerk (q''' b + 3/2 q'' b' + 1/2 q' b'') sqrt(b) within the limits (b', b'' differences on the
  grid), b at most the commanded speed squared, joint positions within their limits (less the
  QP's margin), the rail within its travel, |dr| within the trust region;
- objective: first the shortfall sum (1 - sqrt(b) / v)^2 below the commanded speed v, then a
  small proximal term keeping r near the QP's (its indicators) and the smoothness of dr.

Up to :data:`STEPS` steps per window, a further one only when the last reached its trust region
(else it is the linearised problem's interior optimum).  A step is accepted only if the stroke
it gives is feasible on the held branch, its speed cap (the pointwise TCP speed the joint
velocity, acceleration and jerk limits allow, see :func:`speed_cap`) is higher where it was
lowest, and its largest indicator is at most the QP's plus :data:`INDICATOR_SLACK`; otherwise
(or when IPOPT fails) the QP's result stands and ``stats["speed_stage"]`` says why.  An
accepted result carries the QP's as its ``fallback``.
In the pipeline (``planner.pipeline``) the ``speed`` method plans the path with ``qp`` first,
corners sized; then :func:`refine_speed` runs once on each stroke whose time law falls short of
the commanded speed (not at all where it holds it, nor where every slow section lies at a corner
with no room to grow), on the windows that meet its slow sections; the refined joint paths are
timed once and kept only if the plan's time law is better, so the method is never worse than
``qp`` on the same path.  With a collision scene the QP's clearance rows are repeated here on
the window's samples, d + (dd/dr) dr (+ (dd/dphi) dphi) >= margin for every pair closer than
the influence distance (a pair already inside the margin may not come closer; a row the
unknowns do not move is left out), and a step is kept only if the true
clearance along the whole stroke stays at least min(margin, the QP's); the pipeline then
validates the timed plan against the scene as for every method.  The spin about the spray axis
is resolved before, by the pin of ``planner.redundancy.spin`` (it moves the last joint only,
so it does not enter this NLP), where the TCP lies on the last joint's axis.  With a free spin
and a tool off that axis (the QP kept the reference spin) the spin phi(s) is a second unknown
(:func:`spin_unknown`, every robot ``speed_derivatives.dq_dspin`` covers: a 6-joint arm alone
or on a rail, an SRS arm at its arm angle): a cubic B-spline increment on the same knots, its
columns dq/dphi exact (J_arm dq = [0; z_tool] with the rail held; [J; dpsi/dq] dq = [0; z_tool;
0] with the arm angle held), its own trust region :data:`SPIN_TRUST` and smoothness term; its
columns are only those whose support lies inside the window (the NLP has no rows beyond it), and
the step's poses are T Rz(phi) on the held branch.  With a collision scene the clearance rows
have spin columns too, (dd/dq) dq/dphi (the gun body is fixed to the flange: the joints carry
it), under the same margin rule and the same true-clearance check of the step.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from planner.redundancy.common import finish
from planner.redundancy.options import RedundancyOptions, RedundancyResult
from planner.redundancy.qp import resolve_qp
from planner.redundancy.speed_derivatives import (
    dq_dr,
    dq_dr_differences,
    dq_dspin,
    has_dq_dspin,
    has_exact_dq_dr,
)
from planner.redundancy.speed_nlp import END_SAMPLES, LIMIT_SHARE, NLPStep
from planner.redundancy.spin import rotate_about_z
from robots.model import Robot

#: Spacing of the time-law grid, m. assumption: 5 mm resolves a 10 mm corner blend.
GRID_SPACING = 0.005
#: Largest indicator the stage may add to the QP's (the issue's target). assumption: 0.02.
INDICATOR_SLACK = 0.02
#: Sequential steps (re-linearisations). assumption: the QP's r is close already.
STEPS = 2
#: A step "reached its trust region" when some coefficient is at least this share of its bound;
#: only then is a further step taken (below it the step is the linearised problem's interior
#: optimum, and a re-linearisation moves it by the linearisation error only: on the shell raster
#: 5e-4 of speed cap, or a step refused). assumption: 0.95.
TRUST_REACHED = 0.95
#: Samples beyond a window on which its path derivatives are taken: more than the 3 that a
#: third difference reaches, so the window's own values are those of the whole stroke.
#: assumption: 8 (any number above 3 gives the same values).
_DERIVATIVE_PAD = 8
#: Trust region of the spin's B-spline increment per step, rad (the spin an unknown: a free spin
#: with a tool off the last joint's axis). assumption: 0.15 rad, the linearisation's reach (0.5
#: rad let the linearised step lose speed on spray6 with an off-axis tool).
SPIN_TRUST = 0.15
#: How far a slow stretch's window reaches either side, m. assumption: 60 mm (three QP knots).
WINDOW_WIDENING = 0.06


def speed_cap(s: np.ndarray, q: np.ndarray, robot: Robot, v: np.ndarray) -> np.ndarray:
    """Pointwise TCP speed ratio (N,) the joint limits allow along a joint path, at most 1.

    min(1, vlim / |q'| / v, sqrt(alim / |q''|) / v, cbrt(jlim / |q'''|) / v) over the joints: the
    speed of a time law that is constant near s (transitions ignored), a figure to compare two
    redundancy choices by, not the time law itself.  The
    :data:`~planner.redundancy.speed_nlp.END_SAMPLES` samples at either end, where the
    differences are one-sided, take the value of the first sample inside.
    """
    d1 = np.gradient(q, s, axis=0)
    d2 = np.gradient(d1, s, axis=0)
    d3 = np.gradient(d2, s, axis=0)
    with np.errstate(divide="ignore"):
        cap = np.minimum.reduce(
            [
                (LIMIT_SHARE * robot.velocity_limit / np.abs(d1)).min(axis=1),
                np.sqrt(LIMIT_SHARE * robot.acceleration_limit / np.abs(d2)).min(axis=1),
                np.cbrt(LIMIT_SHARE * robot.jerk_limit / np.abs(d3)).min(axis=1),
            ]
        )
    cap = np.minimum(1.0, cap / v)
    # np.gradient is one-sided at the ends and its error compounds over three differences: the
    # first and last END_SAMPLES samples take the cap of the first sample inside (else a smooth
    # path reads slow at its ends, where no choice of the redundancy changes the figure)
    if cap.size > 2 * END_SAMPLES:
        cap[:END_SAMPLES] = cap[END_SAMPLES]
        cap[-END_SAMPLES:] = cap[-END_SAMPLES - 1]
    return cap


def _basis(s: np.ndarray, spacing: float):
    """Cubic B-spline design matrix (N, K) over s with knots about ``spacing`` apart."""
    from scipy.interpolate import BSpline

    n_int = max(1, int(np.ceil((s[-1] - s[0]) / spacing)))
    inner = np.linspace(s[0], s[-1], n_int + 1)
    t = np.concatenate([[s[0]] * 3, inner, [s[-1]] * 3])
    x = np.clip(s, s[0], s[-1] - 1e-12 * max(1.0, abs(s[-1])))
    return BSpline.design_matrix(x, t, 3).toarray()


def _dq_dr(robot: Robot, T: np.ndarray, r: np.ndarray, branch: int, q: np.ndarray) -> np.ndarray:
    """dq/dr (N, dof) on the held branch: exact from the kinematic Jacobian
    (:func:`planner.redundancy.speed_derivatives.dq_dr`) for a rail or a closed-form SRS arm
    angle, else central differences of the closed form; NaN where undefined."""
    if has_exact_dq_dr(robot):
        return dq_dr(robot, q, T)
    return dq_dr_differences(robot, T, r, branch)


def _slow_windows(s: np.ndarray, cap: np.ndarray) -> list[np.ndarray]:
    """Sample indices of each stretch where the speed cap is below 1, widened by
    :data:`WINDOW_WIDENING` either side (the redundancy must change ahead of a corner), and to
    the stroke's end where they come within that of it (no strip left where the redundancy
    would have to return to the QP's value just before the end)."""
    slow = np.nonzero(cap < 1.0 - 1e-6)[0]
    if not slow.size:
        return []
    # every sample within WINDOW_WIDENING of a slow one, by a difference array (s ascending)
    lo = np.searchsorted(s, s[slow] - WINDOW_WIDENING, side="left")
    hi = np.searchsorted(s, s[slow] + WINDOW_WIDENING, side="right")
    count = np.zeros(s.size + 1, int)
    np.add.at(count, lo, 1)
    np.add.at(count, hi, -1)
    near = np.cumsum(count[:-1]) > 0
    head = np.searchsorted(s, s[0] + WINDOW_WIDENING, side="right")
    tail = np.searchsorted(s, s[-1] - WINDOW_WIDENING, side="left")
    if near[:head].any():
        near[:head] = True
    if near[tail:].any():
        near[tail:] = True
    edges = np.diff(np.concatenate([[0], near.astype(int), [0]]))
    starts, ends = np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0]
    return [np.arange(a, b) for a, b in zip(starts, ends) if b - a >= 8]


def _clearance_rows(scene, opts: RedundancyOptions, q: np.ndarray, blocks):
    """The QP's clearance rows on the NLP's unknowns: d + sum_b (dd/dq Q_b) (B_b z_b) >= margin
    for every link / gun-body pair closer than the influence distance at the samples of q
    (N, dof), with ``blocks`` the unknowns' (dq/du Q_b (N, dof), B-spline rows B_b (N, K_b)) one
    after the other (the redundancy's dq/dr, the spin's dq/dphi: the gun body is fixed to the
    flange, so the joints carry it); a pair already inside the margin may not come closer
    (low = min(margin - d, 0)).  (C (rows, sum K_b), low), or None without close pairs."""
    rows = scene.distance_rows(q, opts.clearance_influence, opts.clearance_margin)
    if not rows.sample.size:
        return None
    parts = [
        np.einsum("kj,kj->k", rows.jac, Q[rows.sample])[:, None] * B[rows.sample] for Q, B in blocks
    ]
    C = np.concatenate(parts, axis=1)
    ok = np.isfinite(C).all(axis=1) & np.isfinite(rows.d)
    return C[ok], np.minimum(opts.clearance_margin - rows.d[ok], 0.0)


def _window_bounds(s: np.ndarray, window: np.ndarray) -> tuple[int, int]:
    """The window's samples and :data:`_DERIVATIVE_PAD` either side, as a slice's bounds."""
    return (
        max(int(window[0]) - _DERIVATIVE_PAD, 0),
        min(int(window[-1]) + _DERIVATIVE_PAD + 1, s.size),
    )


def _step_for(robot, T, s, best, basis, window, v, spin: bool):
    """The NLP step of one window around ``best`` (its poses T turned by ``best.spin`` when the
    spin is an unknown): (step, slice bounds, columns of the basis, dq/dr) or why there is none.

    dq/dr (and dq/dphi) and the path derivatives are needed on the window only: they are
    computed on it and :data:`_DERIVATIVE_PAD` samples either side (the third difference reaches
    3 samples), so a step costs the window's size, not the stroke's."""
    lo, hi = _window_bounds(s, window)
    Tw = rotate_about_z(T[lo:hi], best.spin[lo:hi]) if spin else T[lo:hi]
    step_grid = max(1, int(round(GRID_SPACING / max(float(np.median(np.diff(s))), 1e-6))))
    grid = np.unique(np.append(window[::step_grid], window[-1]))
    cols = np.nonzero(np.abs(basis[window]).sum(axis=0) > 0)[0]
    blocks, Q = [], None
    if best.r is not None:
        Q = _dq_dr(robot, Tw, best.r[lo:hi], best.branch, best.q[lo:hi])
        if not np.isfinite(Q[window - lo]).all():
            return "dq/dr undefined on the stroke"
        Q = np.where(np.isfinite(Q), Q, 0.0)  # the pad only: it reaches no window difference
        blocks.append((Q, basis[lo:hi, cols]))
    spin_cols = cols[:0]
    if spin:
        P = dq_dspin(robot, best.q[lo:hi], Tw)
        if not np.isfinite(P[window - lo]).all():
            return "dq/dphi undefined on the stroke"
        spin_cols = _inside(basis, window)
        blocks.append((np.where(np.isfinite(P), P, 0.0), basis[lo:hi, spin_cols]))
    step = NLPStep(robot, s[lo:hi], best.q[lo:hi], blocks, grid - lo, v)
    return step, (lo, hi), (cols, spin_cols), blocks


def _inside(basis: np.ndarray, window: np.ndarray) -> np.ndarray:
    """The columns of ``basis`` that are zero outside the window (the spin's: its change must
    vanish where the NLP has no rows, else it moves the joints unchecked beyond the window)."""
    outside = np.ones(basis.shape[0], bool)
    outside[window] = False
    return np.nonzero(
        (np.abs(basis[window]).sum(axis=0) > 0) & ~np.abs(basis[outside]).any(axis=0)
    )[0]


def _refined(
    robot, T, s, best, basis, window, v, trust, opts, scene, spin: bool = False
) -> tuple[RedundancyResult, bool] | str:
    """One NLP step over one window: the candidate result and whether the step reached its
    trust region (:data:`TRUST_REACHED`), or why there is none.  With ``spin``
    (:func:`spin_unknown`) the spin is an unknown too, ``best.spin`` its start."""
    made = _step_for(robot, T, s, best, basis, window, v, spin)
    if isinstance(made, str):
        return made
    step, (lo, hi), (cols, spin_cols), blocks = made
    if not step.raisable:
        return "its slow samples are bound by joints the redundancy does not move"
    has_r = best.r is not None
    clear = None
    if scene is not None:  # the clearance rows on every unknown (the spin's too)
        clear = _clearance_rows(scene, opts, best.q[lo:hi], blocks)
    bounds = ((trust,) if has_r else ()) + ((SPIN_TRUST,) if spin else ())
    found = step.solve(bounds, opts.limit_margin, robot.lower, robot.upper, clear)
    if found is None:
        return "IPOPT did not converge"
    k = cols.size if has_r else 0
    reached = bool(np.any(np.abs(found[0]) >= TRUST_REACHED * step._bounds(bounds)))
    r_new = None
    if best.r is not None:
        r_new = best.r + basis[:, cols] @ found[0][:k]
        if robot.redundancy == "rail":
            r_new = np.clip(r_new, *robot.redundancy_range)
    if not spin:
        return finish(robot, T, s, r_new, best.branch, {}), reached
    phi = best.spin + basis[:, spin_cols] @ found[0][k:]
    turned = rotate_about_z(T, phi)
    return replace(
        finish(robot, turned, s, r_new, best.branch, {}), spin=phi, poses=turned
    ), reached


def _clearance(scene, q: np.ndarray, known: np.ndarray | None = None, q_known=None) -> np.ndarray:
    """The smallest link / gun-body clearance (N,) m at each sample of a joint path q (N, dof);
    with ``known`` (N,) the clearances of the path ``q_known``, only the samples where q differs
    from it are evaluated again (a step changes the path on its window only; the same joint
    values give the same distances, so the profile is the same as evaluated in full)."""
    if known is None:
        return scene.distances(q)[0]
    changed = np.any(q != q_known, axis=1)
    out = np.array(known, copy=True)
    if changed.any():
        out[changed] = scene.distances(q[changed])[0]
    return out


def _largest(res: RedundancyResult) -> float:
    ind = res.indicators
    return float(np.nanmax(ind)) if ind.size and not np.isnan(ind).all() else float("inf")


def resolve_speed(
    robot: Robot,
    T: np.ndarray,
    s: np.ndarray,
    speed: np.ndarray,
    opts: RedundancyOptions,
    scene=None,
) -> RedundancyResult:
    """``speed``: the ``qp`` result, then the whole-stroke NLP described in the module notes."""
    base = resolve_qp(robot, T, s, speed, opts, scene)
    return refine_speed(robot, T, s, speed, opts, base, scene)


def refine_speed(
    robot: Robot,
    T: np.ndarray,
    s: np.ndarray,
    speed: np.ndarray,
    opts: RedundancyOptions,
    base: RedundancyResult,
    scene=None,
    within: tuple[tuple[float, float], ...] | None = None,
) -> RedundancyResult:
    """The NLP stage on a ``qp`` result ``base`` (module notes), on the windows where the
    :func:`speed_cap` of ``base`` is below 1; with ``within`` (arc-length ranges, m: where the
    pipeline's timing found the stroke slow) only the windows that meet one of them."""
    t0 = time.perf_counter()
    stats = dict(base.stats)
    spin = spin_unknown(robot, opts, base)
    if (base.r is None and not spin) or not base.feasible:
        return replace(base, stats={**stats, "speed_stage": "skipped: no redundancy or QP failed"})
    if s.size < 8 or s[-1] - s[0] < 4 * GRID_SPACING:
        return replace(base, stats={**stats, "speed_stage": "skipped: stroke too short"})
    best, best_cap = base, speed_cap(s, base.q, robot, speed)
    windows = [
        w
        for w in _slow_windows(s, best_cap)
        if within is None or any(s[w[0]] <= b and s[w[-1]] >= a for a, b in within)
    ]
    if not windows:
        note = "not needed: the QP's joint path holds the commanded speed"
        return replace(base, stats={**stats, "speed_stage": note})
    v = float(np.min(speed))
    if spin:  # the reference spin is the start, phi = 0
        base = replace(base, spin=np.zeros(s.size), poses=np.array(T, float, copy=True))
        best = base
        stats["spin"] = "free (an unknown of the whole-stroke NLP)"
    basis = _basis(s, opts.knot_spacing)
    trust = opts.trust if robot.redundancy == "arm_angle" else min(opts.trust, 0.1)
    outcome = "kept the QP result: no step raised the speed cap"
    clear_base = clear_best = None  # per-sample clearances (m) of base and best, when needed
    for window in windows:
        for _ in range(STEPS):
            if not (best_cap < 1.0).any():
                break  # no step can be kept (it must lower sum(1 - cap), already 0): save it
            made = _refined(robot, T, s, best, basis, window, v, trust, opts, scene, spin)
            if isinstance(made, str):
                outcome = f"kept the QP result: {made}" if best is base else outcome
                break
            cand, reached = made
            if not cand.feasible or _largest(cand) > _largest(base) + INDICATOR_SLACK:
                break
            if scene is not None:
                if clear_base is None:
                    clear_base = clear_best = _clearance(scene, base.q)
                clear_cand = _clearance(scene, cand.q, clear_best, best.q)
                if clear_cand.min() < min(opts.clearance_margin, clear_base.min()):
                    break  # the linearised rows let a pair come closer than the margin
            cap = speed_cap(s, cand.q, robot, speed)
            if cap.min() < best_cap.min() - 1e-9 or np.sum(1 - cap) >= np.sum(1 - best_cap):
                break
            best, best_cap = cand, cap
            if scene is not None:
                clear_best = clear_cand
            outcome = "refined by the whole-stroke NLP"
            if not reached:
                break  # an interior optimum of the linearised problem: a further step gains ~0
    spent = time.perf_counter() - t0
    stats.update(
        {
            "speed_stage": outcome,
            "speed_cap_min": float(best_cap.min()),
            "speed_time_s": spent,
            "time_s": float(base.stats.get("time_s", 0.0)) + spent,
        }
    )
    if best is base and base.spin is not None:  # nothing kept: the QP's result as it was
        return replace(base, spin=None, poses=None, stats={**stats, "spin": "reference"})
    return replace(best, stats=stats, fallback=None if best is base else base)


def spin_unknown(robot: Robot, opts: RedundancyOptions, base: RedundancyResult) -> bool:
    """Whether the NLP takes the spin as a second unknown: a free spin the wrist pin could not
    resolve (the tool off the last joint's axis, so ``base`` kept the reference spin), on a
    robot :func:`planner.redundancy.speed_derivatives.dq_dspin` covers (a 6-joint arm alone or
    on a rail, a closed-form SRS arm at its arm angle), with or without a collision scene (the
    clearance rows then have spin columns, :func:`_clearance_rows`)."""
    return opts.spin == "free" and base.stats.get("spin") == "reference" and has_dq_dspin(robot)
