"""The closed loop compiled: seed 001's dual loop against the rigid-body plant, one numba call.

In: a :class:`~planner.sim.plants.RigidBodyPlant` (bare or in robot order,
:class:`~planner.sim.plants.RobotOrderPlant`), a :class:`~planner.sim.controllers.DualLoop`
(bare or in a :class:`~planner.sim.controllers.HoldStart`), reset for the run, the disturbance,
and the reference on the uniform grid (t s; q rad, q' rad/s, q'' rad/s^2; rail m).  Out: the
measured joints, rates and commands per sample, the same arrays as the Python loop of
:func:`planner.sim.controllers.simulate` fills, and the controller and plant left in the state
the Python loop leaves them in.

:func:`compiled_run` returns ``None`` for any plant, controller or disturbance it does not cover
(encoder quantisation, PID, MDC, a callable disturbance, a joint that is not revolute or
prismatic, a velocity-loop matrix other than :class:`~planner.sim.robot_model.JointInertia`);
``simulate`` then runs its Python loop, the reference path.  The tests hold both to the same
:class:`~planner.sim.controllers.Tracking` arrays (``tests/test_sim_compiled.py``).

Compilation: numba with ``cache=True``; the first call in a fresh checkout compiles (tens of
seconds, once), later processes load the cache (about a second).  numba's cache is keyed on the
defining file only: after editing :mod:`planner.sim.plants.rigid_compiled`, touch this file (or
delete its ``__pycache__/*.nb*``) so that :func:`_run` is compiled again; a stale cache shows up
as a failure of ``tests/test_sim_compiled.py``, whose reference is the pinocchio path.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from numba import njit
from numpy.typing import NDArray

from planner.sim.controllers.dual_loop import DualLoop
from planner.sim.controllers.hold_start import HoldStart
from planner.sim.plants.disturbance import Disturbance
from planner.sim.plants.rigid import RigidBodyPlant
from planner.sim.plants.rigid_compiled import (
    ModelArrays,
    PlantArrays,
    Workspace,
    advance_into,
    crba_into,
    model_arrays,
    plant_arrays,
    workspace,
)
from planner.sim.plants.robot_order import RobotOrderPlant
from planner.sim.robot_model import JointInertia
from robots.errors import InfeasibleError

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


class DualLoopArrays(NamedTuple):
    """A reset :class:`~planner.sim.controllers.DualLoop` as arrays (robot joint order).

    ``coupled``: the velocity loop is ``M(q) diag(scale) diag(Kv)`` (``model``, ``to_pin`` and
    ``scale`` of a :class:`~planner.sim.robot_model.JointInertia`, refreshed every ``every``
    samples); otherwise ``diag(gain)``.  ``drop_rate``: the reference rate and acceleration are
    replaced by zero (:class:`~planner.sim.controllers.HoldStart`'s seed 001 PID strategy).
    """

    kv: FloatArray
    kp: FloatArray
    ti: FloatArray
    gain: FloatArray
    coupled: bool
    model: ModelArrays
    to_pin: IntArray
    scale: FloatArray
    every: int
    ff: FloatArray
    has_ff: bool
    u_limit: FloatArray
    limited: bool
    h: float
    drop_rate: bool


@njit(cache=True, error_model="numpy")
def _velocity_gain(
    c: DualLoopArrays, y: FloatArray, ws: Workspace, mp: FloatArray, g: FloatArray
) -> None:
    """``g = (M(y) * scale) * Kv`` (columns), robot order, by the compiled CRBA."""
    n = y.shape[0]
    qp = np.empty(n)
    for i in range(n):
        qp[i] = y[c.to_pin[i]]
    crba_into(c.model, qp, ws, mp)
    for a in range(n):
        for b in range(n):
            g[c.to_pin[a], c.to_pin[b]] = mp[a, b]
    for a in range(n):
        for b in range(n):
            g[a, b] = (g[a, b] * c.scale[b]) * c.kv[b]


@njit(cache=True, error_model="numpy")
def _inner(c: DualLoopArrays, g: FloatArray, w: FloatArray, u: FloatArray) -> None:
    """The velocity loop's output ``u = g w`` (matrix) or ``gain * w`` (per joint)."""
    n = w.shape[0]
    for a in range(n):
        if c.coupled:
            acc = 0.0
            for b in range(n):
                acc += g[a, b] * w[b]
            u[a] = acc
        else:
            u[a] = c.gain[a] * w[a]


@njit(cache=True, error_model="numpy")
def _command(
    c: DualLoopArrays,
    k: int,
    y: FloatArray,
    yd: FloatArray,
    qr: FloatArray,
    qdr: FloatArray,
    qddr: FloatArray,
    integral: FloatArray,
    g: FloatArray,
    s: FloatArray,
    u: FloatArray,
) -> None:
    """:meth:`DualLoop.command` at sample ``k`` into ``u`` (``s``: scratch ``(4, n)``)."""
    n = y.shape[0]
    e, i_new, w, ff = s[0], s[1], s[2], s[3]
    for a in range(n):
        e[a] = qr[a] - y[a]
        i_new[a] = integral[a] + c.h * e[a]
        w[a] = c.kp[a] * (e[a] + i_new[a] / c.ti[a]) + (0.0 if c.drop_rate else qdr[a]) - yd[a]
    _inner(c, g, w, u)
    for a in range(n):
        ff[a] = 0.0
        if c.has_ff:
            qdd = 0.0 if c.drop_rate else qddr[a]
            qd = 0.0 if c.drop_rate else qdr[a]
            ff[a] = c.ff[0, a] * qdd + c.ff[1, a] * qd + c.ff[2, a] * qr[a]
            u[a] += ff[a]
    clipped = False
    if c.limited:
        for a in range(n):
            if abs(u[a]) > c.u_limit[a]:
                clipped = True
    if not clipped:
        for a in range(n):
            integral[a] = i_new[a]
        return
    winding = False
    for a in range(n):
        lim = c.u_limit[a]
        sat = min(max(u[a], -lim), lim)
        wind = u[a] != sat and e[a] * u[a] > 0.0  # clipped, and the error pushes further out
        winding = winding or wind
        if not wind:
            integral[a] = i_new[a]
        u[a] = sat
    if not winding:
        return
    for a in range(n):
        w[a] = c.kp[a] * (e[a] + integral[a] / c.ti[a]) + (0.0 if c.drop_rate else qdr[a]) - yd[a]
    _inner(c, g, w, u)
    for a in range(n):
        lim = c.u_limit[a]
        u[a] = min(max(u[a] + ff[a], -lim), lim)


@njit(cache=True, error_model="numpy")
def _run(
    p: PlantArrays,
    c: DualLoopArrays,
    to_pin: IntArray,
    tt: FloatArray,
    qr: FloatArray,
    qdr: FloatArray,
    qddr: FloatArray,
    q: FloatArray,
    v: FloatArray,
    integral: FloatArray,
    g: FloatArray,
    q_m: FloatArray,
    qd_m: FloatArray,
    u_c: FloatArray,
    ws: Workspace,
) -> int:
    """The time loop; ``q, v`` (pinocchio order), ``integral`` and ``g`` are updated in place.

    Returns the first sample whose command is not finite (the plant is not stepped past it),
    or ``-1``.
    """
    nt, n = qr.shape
    h = tt[1] - tt[0]
    sc = np.zeros((10, n))
    s = np.zeros((4, n))
    mp = np.zeros((n, n))
    y, yd, u_pin = np.empty(n), np.empty(n), np.empty(n)
    for k in range(nt):
        for i in range(n):
            y[to_pin[i]] = q[i]
            yd[to_pin[i]] = v[i]
        if c.coupled and k % c.every == 0:
            _velocity_gain(c, y, ws, mp, g)
        u = u_c[k]
        _command(c, k, y, yd, qr[k], qdr[k], qddr[k], integral, g, s, u)
        finite = True
        for a in range(n):
            q_m[k, a] = y[a]
            qd_m[k, a] = yd[a]
            finite = finite and math.isfinite(u[a])
        if not finite:
            return k
        if k + 1 < nt:
            for i in range(n):
                u_pin[i] = u[to_pin[i]]
            advance_into(p, q, v, u_pin, tt[k], h, ws, sc)
    return -1


def _dual_loop(controller: object) -> tuple[DualLoop, bool] | None:
    """The :class:`DualLoop` inside ``controller`` and whether the reference rate is dropped."""
    if type(controller) is HoldStart:
        inner, drop = controller.inner, bool(controller.drop_reference_rate)
    else:
        inner, drop = controller, False
    return (inner, drop) if type(inner) is DualLoop else None


def _controller_arrays(dl: DualLoop, drop: bool, n: int) -> DualLoopArrays | None:
    """A reset dual loop as :class:`DualLoopArrays`, or ``None`` where not covered."""
    matrix = dl.inertia_matrix
    if matrix is None:
        coupled, model = False, _placeholder_model(n)
        to_pin, scale = np.arange(n, dtype=np.int64), np.ones(n)
    elif isinstance(matrix, JointInertia) and matrix.robot.dof == n:
        arrays = model_arrays(matrix.model)
        if arrays is None:
            return None
        coupled, model = True, arrays
        to_pin = np.asarray(matrix.to_pin, dtype=np.int64)
        scale = np.ones(n) if matrix.scale is None else np.ascontiguousarray(matrix.scale, float)
    else:
        return None
    gain = np.ascontiguousarray(dl._gain if dl._gain.ndim == 1 else np.ones(n), float)
    return DualLoopArrays(
        np.ascontiguousarray(dl.kv_, float),
        np.ascontiguousarray(dl.kp_, float),
        np.ascontiguousarray(dl.ti_, float),
        gain,
        coupled,
        model,
        to_pin,
        scale,
        int(dl.inertia_every),
        np.ascontiguousarray(dl.ff_, float),
        bool(dl._has_ff),
        np.ascontiguousarray(dl.u_limit_, float),
        bool(dl._limited),
        float(dl.h),
        drop,
    )


def _placeholder_model(n: int) -> ModelArrays:
    """Placeholder :class:`ModelArrays` for a decoupled dual loop (never evaluated)."""
    return ModelArrays(
        np.full(n, -1, dtype=np.int64),
        np.zeros((n, 3, 3)),
        np.zeros((n, 3)),
        np.zeros((n, 3)),
        np.zeros(n, dtype=np.int64),
        np.zeros((n, 6, 6)),
        np.zeros(n),
        np.zeros(3),
    )


Runner = Callable[
    [FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray], None
]


def compiled_run(
    plant: object, controller: object, disturbance: Disturbance | None
) -> Runner | None:
    """The compiled time loop for this reset plant and controller, or ``None`` if not covered.

    The returned callable takes ``(tt, q_ref, qd_ref, qdd_ref, q_m, qd_m, u_c)`` (robot order),
    fills the three output arrays, and leaves the plant's state and the dual loop's integral
    and velocity gain as the Python loop does.  It raises
    :class:`~robots.errors.InfeasibleError` at a non-finite command.
    """
    rigid, to_pin = plant, None
    if type(plant) is RobotOrderPlant:
        rigid, to_pin = plant.plant, np.asarray(plant._to_pin, dtype=np.int64)
    if type(rigid) is not RigidBodyPlant:
        return None
    found = _dual_loop(controller)
    p = plant_arrays(rigid, disturbance)
    if found is None or p is None:
        return None
    n = rigid.n_axes
    dl, drop = found
    c = _controller_arrays(dl, drop, n)
    if c is None:
        return None
    perm = np.arange(n, dtype=np.int64) if to_pin is None else to_pin
    if c.coupled and not np.array_equal(c.to_pin, perm):
        return None  # the controller's joint order must be the plant's
    return lambda *arrays: _execute(rigid, dl, p, c, perm, *arrays)


def _execute(
    rigid: RigidBodyPlant,
    dl: DualLoop,
    p: PlantArrays,
    c: DualLoopArrays,
    to_pin: IntArray,
    tt: FloatArray,
    qr: FloatArray,
    qdr: FloatArray,
    qddr: FloatArray,
    q_m: FloatArray,
    qd_m: FloatArray,
    u_c: FloatArray,
) -> None:
    """Run :func:`_run` and hand the final state back to the plant and the controller."""
    n = qr.shape[1]
    q, v = rigid._q.astype(float, copy=True), rigid._v.astype(float, copy=True)
    integral = np.array(dl.integral, dtype=float)
    g = np.zeros((n, n))
    # C-contiguous inputs: one compiled signature (another layout would compile _run again)
    tt, qr, qdr, qddr = (np.ascontiguousarray(a, dtype=float) for a in (tt, qr, qdr, qddr))
    bad = _run(p, c, to_pin, tt, qr, qdr, qddr, q, v, integral, g, q_m, qd_m, u_c, workspace(n))
    if bad >= 0:
        raise InfeasibleError(
            f"closed loop diverged: non-finite command at sample {bad} (t={tt[bad]:g} s)"
        )
    # the state the Python loop leaves behind: the last sample, stepped from the one before
    rigid._q, rigid._v = q, v
    if tt.size >= 2:
        rigid._qq_prev = q_m[-2][to_pin].copy()
        rigid._h_last = float(tt[1] - tt[0])
    dl.integral = integral
    if c.coupled:
        dl._gain = g
