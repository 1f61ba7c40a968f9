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
            rj = (
                c + oc * x * x, oc * x * y - s * z, oc * x * z + s * y,
                oc * x * y + s * z, c + oc * y * y, oc * y * z - s * x,
                oc * x * z - s * y, oc * y * z + s * x, c + oc * z * z,
            )  # fmt: skip
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = _block(r0, 0, 0)
            out = ws.rot[i]
            for b in range(3):
                j0, j1, j2 = rj[b], rj[3 + b], rj[6 + b]
                out[0, b] = r00 * j0 + r01 * j1 + r02 * j2
                out[1, b] = r10 * j0 + r11 * j1 + r12 * j2
                out[2, b] = r20 * j0 + r21 * j1 + r22 * j2
            for a in range(3):
                ws.trans[i, a] = m.trans[i, a]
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
def _sandwich(r: tuple, x: tuple) -> tuple:
    """``R X R^T`` of 3x3 matrices given row-major as 9-tuples (scalars stay in registers)."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = r
    x00, x01, x02, x10, x11, x12, x20, x21, x22 = x
    t00 = x00 * r00 + x01 * r01 + x02 * r02
    t01 = x00 * r10 + x01 * r11 + x02 * r12
    t02 = x00 * r20 + x01 * r21 + x02 * r22
    t10 = x10 * r00 + x11 * r01 + x12 * r02
    t11 = x10 * r10 + x11 * r11 + x12 * r12
    t12 = x10 * r20 + x11 * r21 + x12 * r22
    t20 = x20 * r00 + x21 * r01 + x22 * r02
    t21 = x20 * r10 + x21 * r11 + x22 * r12
    t22 = x20 * r20 + x21 * r21 + x22 * r22
    return (
        r00 * t00 + r01 * t10 + r02 * t20,
        r00 * t01 + r01 * t11 + r02 * t21,
        r00 * t02 + r01 * t12 + r02 * t22,
        r10 * t00 + r11 * t10 + r12 * t20,
        r10 * t01 + r11 * t11 + r12 * t21,
        r10 * t02 + r11 * t12 + r12 * t22,
        r20 * t00 + r21 * t10 + r22 * t20,
        r20 * t01 + r21 * t11 + r22 * t21,
        r20 * t02 + r21 * t12 + r22 * t22,
    )


@njit(cache=True, error_model="numpy")
def _block(x: FloatArray, i0: int, j0: int) -> tuple:
    """``x[i0:i0+3, j0:j0+3]`` as a row-major 9-tuple."""
    return (
        x[i0, j0], x[i0, j0 + 1], x[i0, j0 + 2],
        x[i0 + 1, j0], x[i0 + 1, j0 + 1], x[i0 + 1, j0 + 2],
        x[i0 + 2, j0], x[i0 + 2, j0 + 1], x[i0 + 2, j0 + 2],
    )  # fmt: skip


@njit(cache=True, error_model="numpy")
def _block_rank1(x: FloatArray, u: FloatArray, dinv: float, i0: int, j0: int) -> tuple:
    """``(x - u u^T dinv)[i0:i0+3, j0:j0+3]`` as a row-major 9-tuple."""
    a0, a1, a2 = u[i0] * dinv, u[i0 + 1] * dinv, u[i0 + 2] * dinv
    b0, b1, b2 = u[j0], u[j0 + 1], u[j0 + 2]
    return (
        x[i0, j0] - a0 * b0, x[i0, j0 + 1] - a0 * b1, x[i0, j0 + 2] - a0 * b2,
        x[i0 + 1, j0] - a1 * b0, x[i0 + 1, j0 + 1] - a1 * b1, x[i0 + 1, j0 + 2] - a1 * b2,
        x[i0 + 2, j0] - a2 * b0, x[i0 + 2, j0 + 1] - a2 * b1, x[i0 + 2, j0 + 2] - a2 * b2,
    )  # fmt: skip


@njit(cache=True, error_model="numpy")
def _add_inertia_to_parent(
    r: FloatArray, p: FloatArray, ia: FloatArray, u: FloatArray, dinv: float, out: FloatArray
) -> None:
    """``out += X^T (ia - u u^T dinv) X`` with ``X = liMi^-1`` as a motion transform, by blocks.

    ``dinv = 0`` transforms ``ia`` itself (CRBA); ABA passes ``U`` and ``1 / D``.

    With ``ia = [[A, B], [B^T, C]]``, ``A' = R A R^T`` (likewise ``B'``, ``C'``) and ``P = [p]x``:
    ``X^T ia X = [[A', T], [T^T, C' + P T + (P B')^T]]`` with ``T = B' - A' P``.
    """
    rr = _block(r, 0, 0)
    a = _sandwich(rr, _block_rank1(ia, u, dinv, 0, 0))
    b = _sandwich(rr, _block_rank1(ia, u, dinv, 0, 3))
    c = _sandwich(rr, _block_rank1(ia, u, dinv, 3, 3))
    p0, p1, p2 = p[0], p[1], p[2]
    # T = B' - A' P, row by row: (A' P)[i, :] = (A'[i,1] p2 - A'[i,2] p1, A'[i,2] p0 - A'[i,0] p2, ...)
    t = (
        b[0] - (a[1] * p2 - a[2] * p1), b[1] - (a[2] * p0 - a[0] * p2), b[2] - (a[0] * p1 - a[1] * p0),
        b[3] - (a[4] * p2 - a[5] * p1), b[4] - (a[5] * p0 - a[3] * p2), b[5] - (a[3] * p1 - a[4] * p0),
        b[6] - (a[7] * p2 - a[8] * p1), b[7] - (a[8] * p0 - a[6] * p2), b[8] - (a[6] * p1 - a[7] * p0),
    )  # fmt: skip
    for i in range(3):
        for j in range(3):
            out[i, j] += a[3 * i + j]
            out[i, 3 + j] += t[3 * i + j]
            out[3 + j, i] += t[3 * i + j]
    for j in range(3):
        # column j of P T and of P B' (p x column)
        pt0 = p1 * t[6 + j] - p2 * t[3 + j]
        pt1 = p2 * t[j] - p0 * t[6 + j]
        pt2 = p0 * t[3 + j] - p1 * t[j]
        pb0 = p1 * b[6 + j] - p2 * b[3 + j]
        pb1 = p2 * b[j] - p0 * b[6 + j]
        pb2 = p0 * b[3 + j] - p1 * b[j]
        # BR[i, j] = C'[i, j] + (P T)[i, j] + (P B')[j, i]
        out[3, 3 + j] += c[j] + pt0
        out[4, 3 + j] += c[3 + j] + pt1
        out[5, 3 + j] += c[6 + j] + pt2
        out[3 + j, 3] += pb0
        out[3 + j, 4] += pb1
        out[3 + j, 5] += pb2


@njit(cache=True, error_model="numpy")
def _joint_offset(kind: int) -> int:
    """Index of the axis block in a spatial vector: angular (3) for revolute, linear (0)."""
    return 3 if kind == REVOLUTE else 0


@njit(cache=True, error_model="numpy")
def _aba_velocities(m: ModelArrays, v: FloatArray, ws: Workspace) -> None:
    """ABA pass 1: joint velocities, bias accelerations ``c`` and forces ``pA``, ``IA = I``."""
    n = v.shape[0]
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


@njit(cache=True, error_model="numpy")
def _aba_inertias(m: ModelArrays, tau: FloatArray, ws: Workspace) -> None:
    """ABA pass 2: articulated inertias and forces from the tip to the base; ``U``, ``D``, ``u``."""
    n = tau.shape[0]
    for i in range(n - 1, -1, -1):
        o = _joint_offset(m.kind[i])
        ia = ws.art[i]
        ui = ws.u6[i]
        for a in range(6):
            ui[a] = (
                ia[a, o] * m.axis[i, 0] + ia[a, o + 1] * m.axis[i, 1] + ia[a, o + 2] * m.axis[i, 2]
            )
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
        # Ia = IA - U U^T / D (not formed: the transform applies the rank-one correction);
        # pa = pA + Ia c + U u / D = pA + IA c + U (u - U.c) / D
        dinv = 1.0 / d
        uc = 0.0
        for b in range(6):
            uc += ui[b] * ws.bias[i, b]
        ud = (ws.uu[i] - uc) * dinv
        f6 = ws.f6
        for a in range(6):
            acc = ws.force[i, a] + ui[a] * ud
            for b in range(6):
                acc += ia[a, b] * ws.bias[i, b]
            f6[a] = acc
        pf = ws.p6
        _force_act(ws.rot[i], ws.trans[i], f6, pf)
        for a in range(6):
            ws.force[par, a] += pf[a]
        _add_inertia_to_parent(ws.rot[i], ws.trans[i], ia, ui, dinv, ws.art[par])


@njit(cache=True, error_model="numpy")
def _aba_accelerations(m: ModelArrays, ws: Workspace, out: FloatArray) -> None:
    """ABA pass 3: joint accelerations from the base (accelerating against gravity) outwards."""
    n = out.shape[0]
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
    _placements(m, q, ws)
    _aba_velocities(m, v, ws)
    _aba_inertias(m, tau, ws)
    _aba_accelerations(m, ws, out)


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
            f[a] = (
                ic[a, o] * m.axis[i, 0] + ic[a, o + 1] * m.axis[i, 1] + ic[a, o + 2] * m.axis[i, 2]
            )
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
            _add_inertia_to_parent(ws.rot[i], ws.trans[i], ic, ws.f6, 0.0, ws.art[par])


def aba(m: ModelArrays, q: FloatArray, v: FloatArray, tau: FloatArray) -> FloatArray:
    """``q''`` [rad/s^2] by :func:`aba_into` (a fresh workspace; for tests and one-off calls)."""
    out = np.empty(q.shape[0])
    aba_into(
        m,
        np.ascontiguousarray(q, float),
        np.ascontiguousarray(v, float),
        np.ascontiguousarray(tau, float),
        workspace(q.shape[0]),
        out,
    )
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
