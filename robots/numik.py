"""Numerical IK: damped least squares on the pinocchio model.

Used for URDF arms (no closed form) and as the reference the benchmark compares the closed-form
families against.  Deterministic: restarts come from a ``numpy.random.Generator`` seeded by the
caller, never from the global random state.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Damping of the least-squares step. assumption: 1e-4 keeps the step bounded near singular
#: configurations while converging quadratically away from them.
DEFAULT_DAMPING = 1e-4
#: Largest joint step per iteration (rad or m). assumption: keeps DLS inside the linear region.
MAX_STEP = 0.5


@dataclass(frozen=True)
class DLSResult:
    """Outcome of one damped-least-squares solve.

    Attributes
    ----------
    q : np.ndarray
        (dof,) joint values in pinocchio (kinematic) order.
    success : bool
        Pose error below tolerance within the limits.
    iterations : int
    error : float
        Final pose error norm (m and rad combined, the norm of log6).
    """

    q: np.ndarray
    success: bool
    iterations: int
    error: float


def solve_dls(
    model,
    data,
    frame_id: int,
    target,
    q0: np.ndarray,
    *,
    lower: np.ndarray,
    upper: np.ndarray,
    tol: float = 1e-10,
    max_iter: int = 200,
    damping: float = DEFAULT_DAMPING,
    locked: np.ndarray | None = None,
) -> DLSResult:
    """Solve for a frame pose with damped least squares, joint values clamped to limits.

    Parameters
    ----------
    model, data
        pinocchio model and data (revolute / prismatic joints, nq == nv).
    frame_id : int
        The frame to place.
    target : pinocchio.SE3
        Desired world <- frame pose.
    q0 : np.ndarray
        (nq,) start (pinocchio order).
    lower, upper : np.ndarray
        (nq,) limits (pinocchio order).
    tol : float
        Stop when ``|log6(M^-1 M_target)|`` < tol.
    locked : np.ndarray | None
        Boolean (nq,) mask of joints held at their start value (e.g. a rail in the benchmark).
    """
    import pinocchio as pin

    q = np.clip(np.asarray(q0, dtype=float).copy(), lower, upper)
    free = np.ones(model.nv, dtype=bool) if locked is None else ~np.asarray(locked, bool)
    err_norm = np.inf
    for it in range(1, max_iter + 1):
        pin.framesForwardKinematics(model, data, q)
        M = data.oMf[frame_id]
        err = pin.log6(M.actInv(target)).vector
        err_norm = float(np.linalg.norm(err))
        if err_norm < tol:
            return DLSResult(q, True, it, err_norm)
        J = pin.computeFrameJacobian(model, data, q, frame_id, pin.ReferenceFrame.LOCAL)[:, free]
        JJt = J @ J.T
        step = J.T @ np.linalg.solve(JJt + damping * np.eye(6), err)
        norm = np.linalg.norm(step)
        if norm > MAX_STEP:
            step *= MAX_STEP / norm
        dq = np.zeros(model.nv)
        dq[free] = step
        q = np.clip(q + dq, lower, upper)
    return DLSResult(q, False, max_iter, err_norm)


def ik_from(
    robot,
    T: np.ndarray,
    q0: np.ndarray,
    *,
    lock_rail: bool = True,
    tol: float = 1e-10,
    max_iter: int = 200,
) -> tuple[np.ndarray, bool]:
    """Numerical IK of a :class:`robots.model.Robot` for one world <- TCP pose from ``q0``.

    Parameters
    ----------
    robot : Robot
    T : np.ndarray
        (4, 4) world <- TCP target (m).
    q0 : np.ndarray
        (dof,) start, robot joint order; for rail robots the rail is held at ``q0[-1]`` when
        ``lock_rail`` (the closed-form comparison holds the redundancy too).

    Returns
    -------
    q, success
        Robot joint order.
    """
    import pinocchio as pin

    model = robot.model
    data = robot._data
    from robots.chain import TCP_FRAME

    fid = model.getFrameId(TCP_FRAME)
    Tw = np.asarray(T, dtype=float)
    if hasattr(robot.arm, "pinocchio_model"):  # URDF models live in the URDF root frame
        from robots.transforms import inverse

        Tw = inverse(robot.mount) @ Tw
    target = pin.SE3(Tw[:3, :3].copy(), Tw[:3, 3].copy())
    locked = None
    if robot.rail is not None and lock_rail:
        mask = np.zeros(robot.dof, dtype=bool)
        mask[-1] = True
        locked = robot.to_pinocchio(mask.astype(float)) > 0.5
    res = solve_dls(
        model,
        data,
        fid,
        target,
        robot.to_pinocchio(q0),
        lower=robot.to_pinocchio(robot.lower),
        upper=robot.to_pinocchio(robot.upper),
        tol=tol,
        max_iter=max_iter,
        locked=locked,
    )
    return robot.from_pinocchio(res.q), res.success
