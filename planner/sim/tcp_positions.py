"""TCP positions along a joint trajectory, compiled: the forward kinematics of the run's metrics.

In: a :class:`~robots.model.Robot` and joints ``(M, dof)`` in robot order (rad; rail m).
Out: the world TCP positions ``(M, 3)``, m -- the translation of ``robot.fk(q)``.

The robot's pinocchio model (every bundled robot: a chain of 1-dof joints with the mount in the
first placement and the frame ``robots.chain.TCP_FRAME``) is read into the arrays of
:func:`~planner.sim.plants.rigid_compiled.model_arrays`, and one numba call walks the chain per
sample with the joint transforms of the compiled rigid plant.  ``robot.fk`` (numpy, the robot
family's own closed form) is the reference and the fallback for a model those arrays do not
cover; the tests hold the two to agree to 1e-12 m on every bundled robot
(``tests/test_sim_compiled.py``).  Measured on the bench's 60 s at 4 kHz (240,001 samples,
suspended7): 0.16-0.37 s per ``robot.fk`` call, the compiled walk a tenth of that.

Compilation: numba ``cache=True`` (the first call in a fresh checkout compiles, about a second);
after editing :mod:`planner.sim.plants.rigid_compiled`, touch this file (numba's cache is keyed on
the defining file only).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from planner.sim.plants.rigid_compiled import REVOLUTE, ModelArrays, model_arrays
from robots.chain import TCP_FRAME
from robots.model import Robot

FloatArray = NDArray[np.float64]


def tcp_positions(robot: Robot, q: FloatArray) -> FloatArray:
    """World TCP positions ``(M, 3)`` [m] of joints ``q (M, dof)`` [rad; rail m], robot order."""
    qq = np.asarray(q, dtype=float)
    model = robot.model
    arrays = model_arrays(model) if qq.ndim == 2 and qq.shape[1] == robot.dof else None
    frame = model.frames[model.getFrameId(TCP_FRAME)] if model.existFrame(TCP_FRAME) else None
    serial = arrays is not None and np.array_equal(arrays.parent, np.arange(robot.dof) - 1)
    if not serial or frame is None or frame.parentJoint != robot.dof or not np.isfinite(qq).all():
        return robot.fk(qq)[..., :3, 3]
    out = np.empty((qq.shape[0], 3))
    offset = np.array(frame.placement.translation, dtype=float)
    _walk(arrays, np.ascontiguousarray(robot.to_pinocchio(qq)), offset, out)
    return out


@njit(cache=True, error_model="numpy")
def _walk(m: ModelArrays, q: FloatArray, offset: FloatArray, out: FloatArray) -> None:
    """``out[k]`` = world position of ``offset`` [m] in the last joint's frame at ``q[k]``.

    The chain is serial (joint ``i``'s parent is ``i - 1``); per joint ``oMi = oMp liMi`` with
    ``liMi = (rot_i Rj(q_i), trans_i)`` for a revolute joint (Rodrigues, as pinocchio) and
    ``(rot_i, trans_i + q_i rot_i axis_i)`` for a prismatic one.
    """
    n = q.shape[1]
    for k in range(q.shape[0]):
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
        p0, p1, p2 = 0.0, 0.0, 0.0
        for i in range(n):
            t0, t1, t2 = m.trans[i, 0], m.trans[i, 1], m.trans[i, 2]
            a = m.rot[i]
            if m.kind[i] != REVOLUTE:
                ax = m.axis[i]
                d0 = a[0, 0] * ax[0] + a[0, 1] * ax[1] + a[0, 2] * ax[2]
                d1 = a[1, 0] * ax[0] + a[1, 1] * ax[1] + a[1, 2] * ax[2]
                d2 = a[2, 0] * ax[0] + a[2, 1] * ax[1] + a[2, 2] * ax[2]
                t0, t1, t2 = t0 + q[k, i] * d0, t1 + q[k, i] * d1, t2 + q[k, i] * d2
            p0, p1, p2 = (
                p0 + r00 * t0 + r01 * t1 + r02 * t2,
                p1 + r10 * t0 + r11 * t1 + r12 * t2,
                p2 + r20 * t0 + r21 * t1 + r22 * t2,
            )
            # R <- R rot_i
            b00 = r00 * a[0, 0] + r01 * a[1, 0] + r02 * a[2, 0]
            b01 = r00 * a[0, 1] + r01 * a[1, 1] + r02 * a[2, 1]
            b02 = r00 * a[0, 2] + r01 * a[1, 2] + r02 * a[2, 2]
            b10 = r10 * a[0, 0] + r11 * a[1, 0] + r12 * a[2, 0]
            b11 = r10 * a[0, 1] + r11 * a[1, 1] + r12 * a[2, 1]
            b12 = r10 * a[0, 2] + r11 * a[1, 2] + r12 * a[2, 2]
            b20 = r20 * a[0, 0] + r21 * a[1, 0] + r22 * a[2, 0]
            b21 = r20 * a[0, 1] + r21 * a[1, 1] + r22 * a[2, 1]
            b22 = r20 * a[0, 2] + r21 * a[1, 2] + r22 * a[2, 2]
            if m.kind[i] == REVOLUTE:
                s, c = math.sin(q[k, i]), math.cos(q[k, i])
                x, y, z = m.axis[i, 0], m.axis[i, 1], m.axis[i, 2]
                oc = 1.0 - c
                j00, j01, j02 = c + oc * x * x, oc * x * y - s * z, oc * x * z + s * y
                j10, j11, j12 = oc * x * y + s * z, c + oc * y * y, oc * y * z - s * x
                j20, j21, j22 = oc * x * z - s * y, oc * y * z + s * x, c + oc * z * z
                r00 = b00 * j00 + b01 * j10 + b02 * j20
                r01 = b00 * j01 + b01 * j11 + b02 * j21
                r02 = b00 * j02 + b01 * j12 + b02 * j22
                r10 = b10 * j00 + b11 * j10 + b12 * j20
                r11 = b10 * j01 + b11 * j11 + b12 * j21
                r12 = b10 * j02 + b11 * j12 + b12 * j22
                r20 = b20 * j00 + b21 * j10 + b22 * j20
                r21 = b20 * j01 + b21 * j11 + b22 * j21
                r22 = b20 * j02 + b21 * j12 + b22 * j22
            else:
                r00, r01, r02 = b00, b01, b02
                r10, r11, r12 = b10, b11, b12
                r20, r21, r22 = b20, b21, b22
        out[k, 0] = p0 + r00 * offset[0] + r01 * offset[1] + r02 * offset[2]
        out[k, 1] = p1 + r10 * offset[0] + r11 * offset[1] + r12 * offset[2]
        out[k, 2] = p2 + r20 * offset[0] + r21 * offset[1] + r22 * offset[2]


__all__ = ["tcp_positions"]
