"""Compiled rigid-body dynamics of a chain of 1-dof joints: ABA, CRBA and the plant's sub-steps.

In: a pinocchio ``Model`` whose joints are all revolute or prismatic (any axis, ``nq == nv``),
read once into plain arrays by :func:`model_arrays` (joint placements, axes, spatial inertias,
armature, gravity); then joint positions [rad, m], rates [rad/s, m/s] and torques [N m, N].
Out: the joint accelerations of the articulated-body algorithm (the same quantity as
``pinocchio.aba``), the joint-space inertia of the composite-rigid-body algorithm (as
``pinocchio.crba``, armature on the diagonal, both triangles filled) and the sub-steps of
:class:`~planner.sim.plants.RigidBodyPlant` (explicit midpoint or RK4, friction, saturation, an
optional sine disturbance), all compiled with numba (``cache=True``).

This is the hot loop of the rigid plant at 4 kHz; the pinocchio path of
:class:`~planner.sim.plants.RigidBodyPlant` stays the reference, and the tests hold the two to
agree (``tests/test_sim_compiled.py``).  Spatial vectors follow pinocchio: motion
``[v; w]``, force ``[f; n]``, 6x6 inertias linear block first.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pinocchio as pin
from numba import njit
from numpy.typing import NDArray

from planner.sim.plants.disturbance import Disturbance, SineDisturbance
from planner.sim.plants.rigid import RigidBodyPlant

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

REVOLUTE, PRISMATIC = 0, 1

#: pinocchio joint short names with a fixed axis: (type, axis).
_FIXED_AXIS: dict[str, tuple[int, tuple[float, float, float]]] = {
    "JointModelRX": (REVOLUTE, (1.0, 0.0, 0.0)),
    "JointModelRY": (REVOLUTE, (0.0, 1.0, 0.0)),
    "JointModelRZ": (REVOLUTE, (0.0, 0.0, 1.0)),
    "JointModelPX": (PRISMATIC, (1.0, 0.0, 0.0)),
    "JointModelPY": (PRISMATIC, (0.0, 1.0, 0.0)),
    "JointModelPZ": (PRISMATIC, (0.0, 0.0, 1.0)),
}
_UNALIGNED: dict[str, int] = {
    "JointModelRevoluteUnaligned": REVOLUTE,
    "JointModelPrismaticUnaligned": PRISMATIC,
}


class ModelArrays(NamedTuple):
    """A pinocchio model of 1-dof joints as arrays (joint ``i`` of pinocchio is row ``i - 1``).

    Attributes
    ----------
    parent
        Parent row per joint, ``-1`` for the universe, shape ``(n,)``.
    rot, trans
        Joint placement in its parent (``model.jointPlacements``): rotation ``(n, 3, 3)``,
        translation [m] ``(n, 3)``.
    axis
        Unit joint axis in the joint frame, ``(n, 3)``.
    kind
        :data:`REVOLUTE` or :data:`PRISMATIC` per joint, ``(n,)``.
    inertia
        Spatial inertia in the joint frame (``model.inertias[i].matrix()``), ``(n, 6, 6)``,
        kg and kg m^2.
    armature
        Rotor inertia per joint, kg m^2 (kg on a prismatic joint), ``(n,)``.
    gravity
        ``model.gravity.linear``, m/s^2, ``(3,)``.
    """

    parent: IntArray
    rot: FloatArray
    trans: FloatArray
    axis: FloatArray
    kind: IntArray
    inertia: FloatArray
    armature: FloatArray
    gravity: FloatArray


def model_arrays(model: pin.Model) -> ModelArrays | None:
    """The arrays of ``model``, or ``None`` if a joint is not a 1-dof revolute/prismatic joint.

    Joint ``i`` must own velocity index ``i - 1`` (pinocchio's order for such chains and trees).
    """
    n = model.njoints - 1
    if n < 1 or model.nq != n or model.nv != n:
        return None
    parent = np.empty(n, dtype=np.int64)
    rot, trans = np.empty((n, 3, 3)), np.empty((n, 3))
    axis, kind = np.empty((n, 3)), np.empty(n, dtype=np.int64)
    inertia = np.empty((n, 6, 6))
    for i in range(1, n + 1):
        joint = model.joints[i]
        name = joint.shortname()
        if joint.idx_v != i - 1 or joint.nv != 1 or joint.idx_q != i - 1:
            return None
        if name in _FIXED_AXIS:
            kind[i - 1], ax = _FIXED_AXIS[name][0], np.array(_FIXED_AXIS[name][1])
        elif name in _UNALIGNED:
            kind[i - 1], ax = _UNALIGNED[name], np.array(joint.extract().axis, dtype=float)
        else:
            return None
        axis[i - 1] = ax
        parent[i - 1] = int(model.parents[i]) - 1
        placement = model.jointPlacements[i]
        rot[i - 1] = placement.rotation
        trans[i - 1] = placement.translation
        inertia[i - 1] = model.inertias[i].matrix()
    return ModelArrays(
        parent,
        rot,
        trans,
        axis,
        kind,
        inertia,
        np.array(model.armature, dtype=float),
        np.array(model.gravity.linear, dtype=float),
    )


class Workspace(NamedTuple):
    """Scratch arrays of :func:`aba_into` and :func:`crba_into` for ``n`` joints (allocated once)."""

    rot: FloatArray  # (n, 3, 3) joint-to-parent rotation at q
    trans: FloatArray  # (n, 3) joint-to-parent translation at q, m
    vel: FloatArray  # (n, 6) spatial velocity, then acceleration
    bias: FloatArray  # (n, 6) velocity-product acceleration c
    art: FloatArray  # (n, 6, 6) articulated (or composite) inertia
    force: FloatArray  # (n, 6) articulated bias force
    u6: FloatArray  # (n, 6) U = IA S
    dd: FloatArray  # (n,) D = S^T U + armature
    uu: FloatArray  # (n,) tau - S^T pA
    m6: FloatArray  # (6, 6) scratch
    x6: FloatArray  # (6, 6) motion transform parent -> joint
    f6: FloatArray  # (6,) scratch force
    s6: FloatArray  # (6,) scratch motion
    h6: FloatArray  # (6,) scratch momentum
    p6: FloatArray  # (6,) scratch force
    a0: FloatArray  # (6,) base acceleration
    t3: FloatArray  # (3, 3) scratch


def workspace(n: int) -> Workspace:
    """Fresh scratch arrays for ``n`` joints."""
    return Workspace(
        np.zeros((n, 3, 3)),
        np.zeros((n, 3)),
        np.zeros((n, 6)),
        np.zeros((n, 6)),
        np.zeros((n, 6, 6)),
        np.zeros((n, 6)),
        np.zeros((n, 6)),
        np.zeros(n),
        np.zeros(n),
        np.zeros((6, 6)),
        np.zeros((6, 6)),
        np.zeros(6),
        np.zeros(6),
        np.zeros(6),
        np.zeros(6),
        np.zeros(6),
        np.zeros((3, 3)),
    )


@njit(cache=True, error_model="numpy")
def _placements(m: ModelArrays, q: FloatArray, ws: Workspace) -> None:
    """Joint-to-parent transforms ``liMi`` at ``q`` into ``ws.rot``, ``ws.trans``."""
    for i in range(q.shape[0]):
        r0 = m.rot[i]
        ax = m.axis[i]
        if m.kind[i] == REVOLUTE:
            s, c = math.sin(q[i]), math.cos(q[i])
            x, y, z = ax[0], ax[1], ax[2]
            oc = 1.0 - c
            # Rodrigues: I + s [a]x + (1 - c) [a]x^2 (as pinocchio's toRotationMatrix)
            rj = ws.t3
            rj[0, 0] = c + oc * x * x
            rj[0, 1] = oc * x * y - s * z
            rj[0, 2] = oc * x * z + s * y
            rj[1, 0] = oc * x * y + s * z
            rj[1, 1] = c + oc * y * y
            rj[1, 2] = oc * y * z - s * x
            rj[2, 0] = oc * x * z - s * y
            rj[2, 1] = oc * y * z + s * x
            rj[2, 2] = c + oc * z * z
            for a in range(3):
                ws.trans[i, a] = m.trans[i, a]
                for b in range(3):
                    ws.rot[i, a, b] = r0[a, 0] * rj[0, b] + r0[a, 1] * rj[1, b] + r0[a, 2] * rj[2, b]
        else:
            for a in range(3):
                ws.trans[i, a] = m.trans[i, a] + q[i] * (
                    r0[a, 0] * ax[0] + r0[a, 1] * ax[1] + r0[a, 2] * ax[2]
                )
                for b in range(3):
                    ws.rot[i, a, b] = r0[a, b]


@njit(cache=True, error_model="numpy")
def _motion_inv(r: FloatArray, p: FloatArray, src: FloatArray, dst: FloatArray) -> None:
    """``dst = liMi^-1 src`` for a motion ``src`` of the parent: ``[R^T (v - p x w); R^T w]``."""
    v0 = src[0] - (p[1] * src[5] - p[2] * src[4])
    v1 = src[1] - (p[2] * src[3] - p[0] * src[5])
    v2 = src[2] - (p[0] * src[4] - p[1] * src[3])
    for a in range(3):
        dst[a] = r[0, a] * v0 + r[1, a] * v1 + r[2, a] * v2
        dst[3 + a] = r[0, a] * src[3] + r[1, a] * src[4] + r[2, a] * src[5]


@njit(cache=True, error_model="numpy")
def _force_act(r: FloatArray, p: FloatArray, src: FloatArray, dst: FloatArray) -> None:
    """``dst = liMi src`` for a force of the joint: ``[R f; R n + p x R f]``."""
    f0 = r[0, 0] * src[0] + r[0, 1] * src[1] + r[0, 2] * src[2]
    f1 = r[1, 0] * src[0] + r[1, 1] * src[1] + r[1, 2] * src[2]
    f2 = r[2, 0] * src[0] + r[2, 1] * src[1] + r[2, 2] * src[2]
    dst[0], dst[1], dst[2] = f0, f1, f2
    dst[3] = r[0, 0] * src[3] + r[0, 1] * src[4] + r[0, 2] * src[5] + (p[1] * f2 - p[2] * f1)
    dst[4] = r[1, 0] * src[3] + r[1, 1] * src[4] + r[1, 2] * src[5] + (p[2] * f0 - p[0] * f2)
    dst[5] = r[2, 0] * src[3] + r[2, 1] * src[4] + r[2, 2] * src[5] + (p[0] * f1 - p[1] * f0)


@njit(cache=True, error_model="numpy")
def _rotate_block(
    r: FloatArray, x: FloatArray, i0: int, j0: int, tmp: FloatArray, out: FloatArray, k0: int, l0: int
) -> None:
    """``out[k0:k0+3, l0:l0+3] = R x[i0:i0+3, j0:j0+3] R^T``."""
    for a in range(3):
        for b in range(3):
            tmp[a, b] = (
                x[i0 + a, j0] * r[b, 0] + x[i0 + a, j0 + 1] * r[b, 1] + x[i0 + a, j0 + 2] * r[b, 2]
            )
    for a in range(3):
        for b in range(3):
            out[k0 + a, l0 + b] = r[a, 0] * tmp[0, b] + r[a, 1] * tmp[1, b] + r[a, 2] * tmp[2, b]


@njit(cache=True, error_model="numpy")
def _add_inertia_to_parent(
    r: FloatArray, p: FloatArray, ia: FloatArray, out: FloatArray, ws: Workspace
) -> None:
    """``out += X^T ia X`` with ``X = liMi^-1`` as a motion transform, by 3x3 blocks.

    With ``ia = [[A, B], [B^T, C]]``, ``A' = R A R^T`` (likewise ``B'``, ``C'``) and ``P = [p]x``:
    ``X^T ia X = [[A', T], [T^T, C' + P T + (P B')^T]]`` with ``T = B' - A' P``.
    """
    rot, tmp, t = ws.m6, ws.x6, ws.t3
    _rotate_block(r, ia, 0, 0, t, rot, 0, 0)  # A'
    _rotate_block(r, ia, 0, 3, t, rot, 0, 3)  # B'
    _rotate_block(r, ia, 3, 3, t, rot, 3, 3)  # C'
    p0, p1, p2 = p[0], p[1], p[2]
    for a in range(3):
        # T = B' - A' P  (into tmp[0:3, 0:3]); (A' P)[a, :] = A'[a, :] x-ed with p
        tmp[a, 0] = rot[a, 3] - (rot[a, 1] * p2 - rot[a, 2] * p1)
        tmp[a, 1] = rot[a, 4] - (rot[a, 2] * p0 - rot[a, 0] * p2)
        tmp[a, 2] = rot[a, 5] - (rot[a, 0] * p1 - rot[a, 1] * p0)
    for b in range(3):
        # P T and P B' column by column (p x column) into tmp[3:6, 0:3] and tmp[0:3, 3:6]
        tmp[3, b] = p1 * tmp[2, b] - p2 * tmp[1, b]
        tmp[4, b] = p2 * tmp[0, b] - p0 * tmp[2, b]
        tmp[5, b] = p0 * tmp[1, b] - p1 * tmp[0, b]
    for b in range(3):
        tmp[b, 3] = p1 * rot[2, 3 + b] - p2 * rot[1, 3 + b]  # (P B')[0, b] stored at [b, 3]
        tmp[b, 4] = p2 * rot[0, 3 + b] - p0 * rot[2, 3 + b]  # (P B')[1, b] at [b, 4]
        tmp[b, 5] = p0 * rot[1, 3 + b] - p1 * rot[0, 3 + b]  # (P B')[2, b] at [b, 5]
    for a in range(3):
        for b in range(3):
            out[a, b] += rot[a, b]
            out[a, 3 + b] += tmp[a, b]
            out[3 + b, a] += tmp[a, b]
            # (P B')^T[a, b] = (P B')[b, a], stored at tmp[a, 3 + b]
            out[3 + a, 3 + b] += rot[3 + a, 3 + b] + tmp[3 + a, b] + tmp[a, 3 + b]


@njit(cache=True, error_model="numpy")
def _joint_offset(kind: int) -> int:
    """Index of the axis block in a spatial vector: angular (3) for revolute, linear (0)."""
    return 3 if kind == REVOLUTE else 0


@njit(cache=True, error_model="numpy")
def aba_into(
    m: ModelArrays,
    q: FloatArray,
    v: FloatArray,
    tau: FloatArray,
    ws: Workspace,
    out: FloatArray,
) -> None:
    """Articulated-body forward dynamics: ``out = q''`` [rad/s^2] (as ``pinocchio.aba``).

    ``(M(q) + diag(armature)) q'' + h(q, q') = tau`` with gravity ``m.gravity``.
    """
    n = q.shape[0]
    _placements(m, q, ws)
    for i in range(n):
        o = _joint_offset(m.kind[i])
        vi = ws.vel[i]
        par = m.parent[i]
        if par >= 0:
            _motion_inv(ws.rot[i], ws.trans[i], ws.vel[par], vi)
        else:
            for a in range(6):
                vi[a] = 0.0
        for a in range(3):
            vi[o + a] += m.axis[i, a] * v[i]
        # c = v x (S q'): motion cross product [w x vs + v x ws; w x ws]
        sv = ws.s6
        sv[:] = 0.0
        for a in range(3):
            sv[o + a] = m.axis[i, a] * v[i]
        c = ws.bias[i]
        c[0] = vi[4] * sv[2] - vi[5] * sv[1] + vi[1] * sv[5] - vi[2] * sv[4]
        c[1] = vi[5] * sv[0] - vi[3] * sv[2] + vi[2] * sv[3] - vi[0] * sv[5]
        c[2] = vi[3] * sv[1] - vi[4] * sv[0] + vi[0] * sv[4] - vi[1] * sv[3]
        c[3] = vi[4] * sv[5] - vi[5] * sv[4]
        c[4] = vi[5] * sv[3] - vi[3] * sv[5]
        c[5] = vi[3] * sv[4] - vi[4] * sv[3]
        # pA = v x* (I v): [w x hf; w x hn + v x hf]
        hv = ws.h6
        for a in range(6):
            acc = 0.0
            for b in range(6):
                acc += m.inertia[i, a, b] * vi[b]
                ws.art[i, a, b] = m.inertia[i, a, b]
            hv[a] = acc
        pa = ws.force[i]
        pa[0] = vi[4] * hv[2] - vi[5] * hv[1]
        pa[1] = vi[5] * hv[0] - vi[3] * hv[2]
        pa[2] = vi[3] * hv[1] - vi[4] * hv[0]
        pa[3] = vi[4] * hv[5] - vi[5] * hv[4] + vi[1] * hv[2] - vi[2] * hv[1]
        pa[4] = vi[5] * hv[3] - vi[3] * hv[5] + vi[2] * hv[0] - vi[0] * hv[2]
        pa[5] = vi[3] * hv[4] - vi[4] * hv[3] + vi[0] * hv[1] - vi[1] * hv[0]
    for i in range(n - 1, -1, -1):
        o = _joint_offset(m.kind[i])
        ia = ws.art[i]
        ui = ws.u6[i]
        for a in range(6):
            ui[a] = ia[a, o] * m.axis[i, 0] + ia[a, o + 1] * m.axis[i, 1] + ia[a, o + 2] * m.axis[i, 2]
        d = m.armature[i]
        su = 0.0
        for a in range(3):
            d += m.axis[i, a] * ui[o + a]
            su += m.axis[i, a] * ws.force[i, o + a]
        ws.dd[i] = d
        ws.uu[i] = tau[i] - su
        par = m.parent[i]
        if par < 0:
            continue
        # Ia = IA - U U^T / D ; pa = pA + Ia c + U u / D
        dinv = 1.0 / d
        f6 = ws.f6
        for a in range(6):
            f6[a] = ui[a] * dinv
        for a in range(6):
            for b in range(6):
                ia[a, b] -= f6[a] * ui[b]
        ud = ws.uu[i] * dinv
        for a in range(6):
            acc = ws.force[i, a] + ui[a] * ud
            for b in range(6):
                acc += ia[a, b] * ws.bias[i, b]
            f6[a] = acc
        pf = ws.p6
        _force_act(ws.rot[i], ws.trans[i], f6, pf)
        for a in range(6):
            ws.force[par, a] += pf[a]
        _add_inertia_to_parent(ws.rot[i], ws.trans[i], ia, ws.art[par], ws)
    a0 = ws.a0
    for a in range(3):
        a0[a] = -m.gravity[a]
        a0[3 + a] = 0.0  # the base accelerates against gravity
    for i in range(n):
        o = _joint_offset(m.kind[i])
        ai = ws.vel[i]  # the velocity is no longer needed: reuse it for the acceleration
        par = m.parent[i]
        src = a0 if par < 0 else ws.vel[par]
        _motion_inv(ws.rot[i], ws.trans[i], src, ai)
        for a in range(6):
            ai[a] += ws.bias[i, a]
        ua = 0.0
        for a in range(6):
            ua += ws.u6[i, a] * ai[a]
        qdd = (ws.uu[i] - ua) / ws.dd[i]
        out[i] = qdd
        for a in range(3):
            ai[o + a] += m.axis[i, a] * qdd


@njit(cache=True, error_model="numpy")
def crba_into(m: ModelArrays, q: FloatArray, ws: Workspace, out: FloatArray) -> None:
    """Joint-space inertia ``out = M(q) + diag(armature)`` (both triangles; as ``pinocchio.crba``)."""
    n = q.shape[0]
    _placements(m, q, ws)
    for i in range(n):
        for a in range(6):
            for b in range(6):
                ws.art[i, a, b] = m.inertia[i, a, b]
    f = ws.f6
    g = ws.p6
    for i in range(n - 1, -1, -1):
        o = _joint_offset(m.kind[i])
        ic = ws.art[i]
        for a in range(6):
            f[a] = ic[a, o] * m.axis[i, 0] + ic[a, o + 1] * m.axis[i, 1] + ic[a, o + 2] * m.axis[i, 2]
        d = m.armature[i]
        for a in range(3):
            d += m.axis[i, a] * f[o + a]
        out[i, i] = d
        j = i
        while m.parent[j] >= 0:
            _force_act(ws.rot[j], ws.trans[j], f, g)
            for a in range(6):
                f[a] = g[a]
            j = m.parent[j]
            oj = _joint_offset(m.kind[j])
            mij = 0.0
            for a in range(3):
                mij += m.axis[j, a] * f[oj + a]
            out[i, j] = mij
            out[j, i] = mij
        par = m.parent[i]
        if par >= 0:
            _add_inertia_to_parent(ws.rot[i], ws.trans[i], ic, ws.art[par], ws)


def aba(m: ModelArrays, q: FloatArray, v: FloatArray, tau: FloatArray) -> FloatArray:
    """``q''`` [rad/s^2] by :func:`aba_into` (a fresh workspace; for tests and one-off calls)."""
    out = np.empty(q.shape[0])
    aba_into(m, np.ascontiguousarray(q, float), np.ascontiguousarray(v, float),
             np.ascontiguousarray(tau, float), workspace(q.shape[0]), out)
    return out


def crba(m: ModelArrays, q: FloatArray) -> FloatArray:
    """``M(q) + diag(armature)`` [kg m^2] by :func:`crba_into` (both triangles)."""
    out = np.empty((q.shape[0], q.shape[0]))
    crba_into(m, np.ascontiguousarray(q, float), workspace(q.shape[0]), out)
    return out


class PlantArrays(NamedTuple):
    """:class:`~planner.sim.plants.RigidBodyPlant` as arrays (pinocchio joint order).

    Attributes
    ----------
    model
        :class:`ModelArrays` of the plant's model.
    viscous, coulomb
        Friction per joint, N m s/rad and N m.
    inv_vc
        ``1 / coulomb_velocity``, s/rad.
    torque_limit
        Saturation per joint, N m (``inf``: none).
    midpoint
        Explicit midpoint (``True``) or RK4.
    substeps
        Sub-steps per control period.
    dist_kind
        0 no disturbance, 1 added to ``q''`` (rad/s^2), 2 added to the torque (N m).
    dist_amplitude, dist_phase
        Per joint ``d(t) = amplitude sin(omega t + phase)``.
    dist_omega
        rad/s.
    """

    model: ModelArrays
    viscous: FloatArray
    coulomb: FloatArray
    inv_vc: float
    torque_limit: FloatArray
    midpoint: bool
    substeps: int
    dist_kind: int
    dist_amplitude: FloatArray
    dist_omega: float
    dist_phase: FloatArray


@njit(cache=True, error_model="numpy")
def _acceleration(
    p: PlantArrays,
    q: FloatArray,
    v: FloatArray,
    tau: FloatArray,
    t: float,
    ws: Workspace,
    net: FloatArray,
    out: FloatArray,
) -> None:
    """``q''`` for the saturated torque ``tau`` minus friction, plus the disturbance at ``t``."""
    n = q.shape[0]
    for i in range(n):
        net[i] = tau[i] - (p.viscous[i] * v[i] + p.coulomb[i] * math.tanh(v[i] * p.inv_vc))
    if p.dist_kind == 2:
        for i in range(n):
            net[i] += p.dist_amplitude[i] * math.sin(p.dist_omega * t + p.dist_phase[i])
    aba_into(p.model, q, v, net, ws, out)
    if p.dist_kind == 1:
        for i in range(n):
            out[i] += p.dist_amplitude[i] * math.sin(p.dist_omega * t + p.dist_phase[i])


@njit(cache=True, error_model="numpy")
def advance_into(
    p: PlantArrays,
    q: FloatArray,
    v: FloatArray,
    u: FloatArray,
    t0: float,
    h: float,
    ws: Workspace,
    sc: FloatArray,
) -> None:
    """Advance ``q, v`` in place from ``t0`` to ``t0 + h`` [s] with ``u`` [N m] saturated and held.

    The arithmetic of :meth:`RigidBodyPlant._advance` (``sc``: scratch ``(10, n)``).
    """
    n = q.shape[0]
    tau, net, k1v, k2v, k3v, k4v, k2q, k3q, k4q, qs = (
        sc[0],
        sc[1],
        sc[2],
        sc[3],
        sc[4],
        sc[5],
        sc[6],
        sc[7],
        sc[8],
        sc[9],
    )
    for i in range(n):
        tau[i] = min(max(u[i], -p.torque_limit[i]), p.torque_limit[i])
    dt = h / p.substeps
    half = 0.5 * dt
    sixth = dt / 6.0
    t = t0
    for _ in range(p.substeps):
        if p.midpoint:
            _acceleration(p, q, v, tau, t, ws, net, k1v)
            for i in range(n):
                k2q[i] = v[i] + half * k1v[i]  # v_mid
                qs[i] = q[i] + half * v[i]
            _acceleration(p, qs, k2q, tau, t + half, ws, net, k2v)
            for i in range(n):
                q[i] = q[i] + dt * k2q[i]
                v[i] = v[i] + dt * k2v[i]
        else:
            _acceleration(p, q, v, tau, t, ws, net, k1v)
            for i in range(n):
                k2q[i] = v[i] + half * k1v[i]
                qs[i] = q[i] + half * v[i]
            _acceleration(p, qs, k2q, tau, t + half, ws, net, k2v)
            for i in range(n):
                k3q[i] = v[i] + half * k2v[i]
                qs[i] = q[i] + half * k2q[i]
            _acceleration(p, qs, k3q, tau, t + half, ws, net, k3v)
            for i in range(n):
                k4q[i] = v[i] + dt * k3v[i]
                qs[i] = q[i] + dt * k3q[i]
            _acceleration(p, qs, k4q, tau, t + dt, ws, net, k4v)
            for i in range(n):
                q[i] = q[i] + sixth * (v[i] + 2.0 * (k2q[i] + k3q[i]) + k4q[i])
                v[i] = v[i] + sixth * (k1v[i] + 2.0 * (k2v[i] + k3v[i]) + k4v[i])
        t += dt


def plant_arrays(plant: RigidBodyPlant, disturbance: Disturbance | None) -> PlantArrays | None:
    """``plant`` and ``disturbance`` as :class:`PlantArrays`, or ``None`` where not covered.

    Covered: a :class:`~planner.sim.plants.RigidBodyPlant` (exactly that class) without encoder
    quantisation whose joints :func:`model_arrays` reads, and no disturbance or a
    :class:`~planner.sim.plants.SineDisturbance` of one or ``n`` amplitudes and phases.
    """
    if type(plant) is not RigidBodyPlant or plant._resolution is not None:
        return None
    arrays = model_arrays(plant.model)
    if arrays is None:
        return None
    n = plant.n_axes
    kind, amp, phase, omega = 0, np.zeros(n), np.zeros(n), 0.0
    if disturbance is not None:
        if not isinstance(disturbance, SineDisturbance):
            return None
        a, ph = np.asarray(disturbance.amplitude, float), np.asarray(disturbance.phase, float)
        if a.ndim != 1 or ph.ndim != 1 or a.size not in (1, n) or ph.size not in (1, n):
            return None
        kind = 2 if plant.disturbance_entry == "torque" else 1
        amp, phase = np.broadcast_to(a, (n,)).copy(), np.broadcast_to(ph, (n,)).copy()
        omega = float(disturbance.omega)
    return PlantArrays(
        arrays,
        np.ascontiguousarray(plant.viscous, float),
        np.ascontiguousarray(plant.coulomb, float),
        float(plant._inv_vc),
        np.ascontiguousarray(plant.torque_limit, float),
        plant.integrator == "midpoint",
        int(plant.substeps),
        kind,
        amp,
        omega,
        phase,
    )
