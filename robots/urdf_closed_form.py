"""Closed forms found in a URDF: when a URDF arm's joint axes are those of an OPW, UR or SRS arm.

At the URDF's zero configuration the joint axes (unit directions u_i, points p_i on them, in the
URDF root frame) are read from pinocchio.  A family fitter checks the family's structure (which
axes are parallel, perpendicular, which meet in a point, to ``GEOMETRY_TOL``) and, when it holds,
reads off the family's lengths, its base frame in the URDF root (``mount``), each joint's sign
and zero (a :class:`~robots.joint_convention.JointConvention` from the URDF's joint values to the
family's angles) and the tool (family flange <- URDF TCP frame).  Nothing is trusted on that
alone: :func:`find_closed_form` compares the composed forward kinematics with pinocchio's on
``PROOF_SAMPLES`` seeded random configurations within the URDF's limits and uses the closed form
only when every pose agrees to ``PROOF_TOL``; otherwise the arm stays numerical and the returned
note says why.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from robots import families, opw, srs, ur
from robots.arm import ArmKinematics
from robots.errors import InputError
from robots.joint_convention import JointConvention
from robots.transforms import inverse

#: Largest deviation (rad for directions, m for distances) of a URDF's axes from a family's
#: structure that still counts as that structure.  assumption: URDFs write axes and origins to
#: 4-17 digits; 1e-9 accepts exact files and the proof below guards the rest.
GEOMETRY_TOL = 1e-9
#: Forward-kinematics agreement (m, and rad through the rotation matrix) the closed form must
#: reach against pinocchio at load (issue 16: 1e-9).
PROOF_TOL = 1e-9
#: Seeded random configurations of the proof.  assumption: 200 cover the joint ranges.
PROOF_SAMPLES = 200
#: Seed of the proof's configurations (fixed: a load is reproducible).
PROOF_SEED = 20_161_016


@dataclass(frozen=True)
class ClosedFormFit:
    """A family arm equivalent to a URDF chain: ``T_urdf(q) = mount @ fk(conv(q)) @ tool``.

    ``convention`` maps the URDF's joint values to the family's angles (theta = s q - o).
    """

    arm: ArmKinematics
    mount: np.ndarray
    tool: np.ndarray
    convention: JointConvention
    family: str


@dataclass(frozen=True)
class AxisLines:
    """The URDF's joint axes at q = 0 in its root frame: directions (n, 3), points (n, 3), and
    the TCP frame's pose (4, 4)."""

    u: np.ndarray
    p: np.ndarray
    tcp: np.ndarray


def axis_lines(model, frame_id: int) -> AxisLines:
    """Joint axes and points of a pinocchio model at its zero configuration (robot joint order)."""
    import pinocchio as pin

    q0 = np.zeros(model.nq)
    data = model.createData()
    pin.computeJointJacobians(model, data, q0)
    pin.framesForwardKinematics(model, data, q0)
    J = pin.getFrameJacobian(model, data, frame_id, pin.ReferenceFrame.WORLD)
    u = J[3:].T.copy()  # angular part of each column: the joint's axis in the root frame
    p = np.array([data.oMi[j].translation for j in range(1, model.njoints)])
    order = [model.idx_vs[j] for j in range(1, model.njoints)]
    pts = np.empty_like(p)
    pts[order] = p
    return AxisLines(u, pts, data.oMf[frame_id].homogeneous.copy())


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _signed_angle(a: np.ndarray, b: np.ndarray, axis: np.ndarray) -> float:
    """Angle (rad) turning unit vector a into b about the unit axis (both normal to it)."""
    return math.atan2(float(np.cross(a, b) @ axis), float(a @ b))


def _meet(
    p1: np.ndarray, u1: np.ndarray, p2: np.ndarray, u2: np.ndarray
) -> tuple[np.ndarray, float]:
    """The point nearest two non-parallel lines (midpoint of their common normal), and the
    lines' distance (m)."""
    w = p1 - p2
    b = float(u1 @ u2)
    d, e = float(u1 @ w), float(u2 @ w)
    den = 1.0 - b * b
    s = (b * e - d) / den
    t = (e - b * d) / den
    x1, x2 = p1 + s * u1, p2 + t * u2
    return 0.5 * (x1 + x2), float(np.linalg.norm(x1 - x2))


def _frame(x: np.ndarray, y: np.ndarray, z: np.ndarray, origin: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = x, y, z, origin
    return T


class _Mismatch(Exception):
    """The URDF's axes are not those of the family (the message says which condition fails)."""


def _require(ok: bool, what: str) -> None:
    if not ok:
        raise _Mismatch(what)


def fit_opw(lines: AxisLines) -> ClosedFormFit:
    """An OPW arm (robots.opw) with the URDF's axes, or :class:`_Mismatch`.

    Structure: axis 2 normal to axis 1, axes 2 and 3 parallel, axis 4 normal to them, axes 4, 5
    and 6 meeting in the wrist centre W (5 normal to 4, 6 normal to 5).  Base frame: z0 = u1,
    y1 = u2, x1 = y1 x z0 at the URDF's zero, origin p1; lengths from the paper's Fig. 1 read in
    that frame; the zero angles theta_0 from the link directions (the convention's offsets are
    -theta_0).
    """
    u, p = lines.u, lines.p
    tol = GEOMETRY_TOL
    _require(len(u) == 6, f"6 joints (found {len(u)})")
    _require(abs(u[0] @ u[1]) < tol, "axis 2 normal to axis 1")
    _require(np.linalg.norm(np.cross(u[1], u[2])) < tol, "axes 2 and 3 parallel")
    _require(abs(u[2] @ u[3]) < tol, "axis 4 normal to axes 2 and 3")
    _require(abs(u[3] @ u[4]) < tol and abs(u[4] @ u[5]) < tol, "axes 4, 5, 6 mutually normal")
    W, d45 = _meet(p[3], u[3], p[4], u[4])
    _, d46 = _meet(p[3], u[3], p[5], u[5]) if abs(u[3] @ u[5]) < 1 - tol else (W, 0.0)
    off6 = np.linalg.norm(np.cross(W - p[5], u[5]))
    _require(d45 < tol and d46 < tol and off6 < tol, "axes 4, 5, 6 meeting in one point")
    z0, y1 = u[0], u[1]
    x1 = np.cross(y1, z0)
    O = p[0]
    a1, c1, b = float((p[1] - O) @ x1), float((p[1] - O) @ z0), float((W - O) @ y1)
    d23 = (p[2] - p[1]) - ((p[2] - p[1]) @ y1) * y1
    c2 = float(np.linalg.norm(d23))
    _require(c2 > tol, "an upper arm (axes 2 and 3 apart)")
    th2 = math.atan2(float(d23 @ x1), float(d23 @ z0))
    z_fa = u[3] if (W - p[2]) @ u[3] >= 0 else -u[3]
    c3 = float((W - p[2]) @ z_fa)
    _require(c3 > tol, "a forearm (joint 3 to the wrist centre along axis 4)")
    a2 = float((W - p[2]) @ np.cross(y1, z_fa))
    th23 = math.atan2(float(z_fa @ x1), float(z_fa @ z0))
    y5 = u[4]
    z6 = u[5] if u[5] @ z_fa >= 0 else -u[5]
    th4 = _signed_angle(y1, y5, z_fa)
    th5 = _signed_angle(z_fa, z6, y5)
    c4 = float((lines.tcp[:3, 3] - W) @ z6)
    geom = opw.OPWGeometry(a1, a2, b, c1, c2, c3, c4)
    theta0 = np.array([0.0, th2, th23 - th2, th4, th5, 0.0])
    signs = np.array([1.0, 1.0, np.sign(u[2] @ y1), np.sign(u[3] @ z_fa), 1.0, np.sign(u[5] @ z6)])
    mount = _frame(x1, y1, z0, O)
    tool = inverse(mount @ opw.fk(geom, theta0)) @ lines.tcp
    return ClosedFormFit(families.OPWArm(geom), mount, tool, JointConvention(signs, -theta0), "opw")


def fit_srs(lines: AxisLines) -> ClosedFormFit:
    """A seed-000 SRS arm (robots.srs) with the URDF's axes, or :class:`_Mismatch`.

    Structure: axes 1, 2, 3 meeting in the shoulder S, axes 3, 4, 5 in the elbow E, axes 5, 6, 7
    in the wrist W, each axis normal to its neighbours.  The family's chain at theta = 0 stands
    along z0 with axis 2 along +y0; the zero angles are read joint by joint with the family's own
    chain (``SRSArm.chain_joints``), which keeps this fitter free of a second copy of its DH.
    """
    u, p = lines.u, lines.p
    tol = GEOMETRY_TOL
    _require(len(u) == 7, f"7 joints (found {len(u)})")
    for i in range(6):
        _require(abs(u[i] @ u[i + 1]) < tol, f"axis {i + 2} normal to axis {i + 1}")
    S, dS = _meet(p[0], u[0], p[1], u[1])
    E, dE = _meet(p[3], u[3], p[4], u[4])
    W, dW = _meet(p[5], u[5], p[6], u[6])
    on = [np.linalg.norm(np.cross(X - p[k], u[k])) for X, k in ((S, 2), (E, 2), (W, 4), (E, 4))]
    _require(max(dS, dE, dW, *on) < tol, "shoulder, elbow and wrist axes meeting in points")
    l_se, l_ew = float(np.linalg.norm(E - S)), float(np.linalg.norm(W - E))
    _require(l_se > tol and l_ew > tol, "an upper arm and a forearm")
    z0 = u[0]
    l_bs = float((S - p[0]) @ z0)
    if l_bs <= tol:  # the family's base sits below the shoulder: move it down the axis
        l_bs = max(l_se, 0.1)  # assumption: any positive length (the mount absorbs it)
    l_wt = float((lines.tcp[:3, 3] - W) @ _unit(u[6]))
    if l_wt <= tol:
        l_wt = max(l_ew, 0.1)  # assumption: as above (the tool absorbs it)
    arm = families.SRSArm(srs.SRSGeometry(l_bs, l_se, l_ew, l_wt))
    y0 = u[1]
    mount = _frame(np.cross(y0, z0), y0, z0, S - l_bs * z0)
    return _align_by_chain(arm, mount, lines, "srs")


def fit_ur(lines: AxisLines) -> ClosedFormFit:
    """A UR-type arm (robots.ur) with the URDF's axes, or :class:`_Mismatch`.

    Structure: axis 2 normal to axis 1 and meeting it, axes 2, 3, 4 parallel, axis 5 normal to
    axis 4 and meeting it, axis 6 normal to axis 5 and meeting it.  Lengths: d1 from joint 1's
    origin to the shoulder along axis 1, a2 and a3 the distances of the parallel axes, d4 the
    lateral offset along them, d5 and d6 along axes 5 and 6; the signs of a3, d4 and d5 are tried
    both ways (the chain alignment decides).
    """
    u, p = lines.u, lines.p
    tol = GEOMETRY_TOL
    _require(len(u) == 6, f"6 joints (found {len(u)})")
    _require(abs(u[0] @ u[1]) < tol, "axis 2 normal to axis 1")
    par = [np.linalg.norm(np.cross(u[1], u[k])) for k in (2, 3)]
    _require(max(par) < tol, "axes 2, 3, 4 parallel")
    _require(abs(u[3] @ u[4]) < tol and abs(u[4] @ u[5]) < tol, "axes 5, 6 normal to 4, 5")
    S, d12 = _meet(p[0], u[0], p[1], u[1])
    W5, d45 = _meet(p[3], u[3], p[4], u[4])
    W6, d56 = _meet(p[4], u[4], p[5], u[5])
    _require(max(d12, d45, d56) < tol, "axes 1-2, 4-5 and 5-6 meeting")
    n2 = u[1]

    def planar(x: np.ndarray, y: np.ndarray) -> float:
        v = y - x
        return float(np.linalg.norm(v - (v @ n2) * n2))

    a2, a3 = planar(p[1], p[2]), planar(p[2], p[3])
    d1 = float((S - p[0]) @ u[0])
    d4 = float((W5 - S) @ n2)
    d5 = float(np.linalg.norm(W6 - W5))
    d6 = float((lines.tcp[:3, 3] - W6) @ u[5])
    d6 = d6 if abs(d6) > tol else 0.1  # assumption: any nonzero length (the tool absorbs it)
    _require(min(a2, a3, d5) > tol, "nonzero a2, a3, d5")
    x0 = _unit(np.cross(n2, u[0]))
    mount = _frame(x0, np.cross(u[0], x0), u[0], p[0])
    last = _Mismatch("a UR-type chain")
    for s3 in (1.0, -1.0):
        for s4 in (1.0, -1.0):
            for s5 in (1.0, -1.0):
                geom = ur.URGeometry(d1, -a2, -s3 * a3, s4 * d4, s5 * d5, d6)
                try:
                    return _align_by_chain(families.URArm(geom), mount, lines, "ur")
                except _Mismatch as exc:
                    last = exc
    raise last


def _line_distance(x: np.ndarray, p: np.ndarray, u: np.ndarray) -> float:
    """Distance (m) of point x from the line through p along unit u."""
    return float(np.linalg.norm(np.cross(x - p, u)))


def _align_by_chain(arm, mount: np.ndarray, lines: AxisLines, name: str) -> ClosedFormFit:
    """Zero angles and signs of a family arm under ``mount``, read from its own chain.

    Joint by joint (depth first): the family's axis k must lie on the URDF's axis k (sign: their
    directions); theta_k turns the family's next axis about axis k onto the URDF's next axis - by
    its direction (two turns, theta and theta + pi) or, when the two axes are parallel, by its
    place (one turn).  The first complete assignment wins; the last angle is 0 (the tool absorbs
    the flange's roll).  :class:`_Mismatch` when no assignment puts every axis on its line.
    """
    joints, flange = arm.chain_joints()
    n = len(joints)

    def solve(k: int, T: np.ndarray, thetas: list[float], signs: list[float]):
        T = T @ joints[k].placement
        axis = _unit(T[:3, :3] @ joints[k].axis)
        if abs(abs(axis @ lines.u[k]) - 1.0) > GEOMETRY_TOL or (
            _line_distance(T[:3, 3], lines.p[k], lines.u[k]) > GEOMETRY_TOL
        ):
            return None
        signs = signs + [1.0 if axis @ lines.u[k] > 0 else -1.0]
        if k == n - 1:
            return T, thetas + [0.0], signs
        for t in _turns(T, axis, joints[k + 1], lines.u[k + 1], lines.p[k + 1]):
            found = solve(k + 1, T @ _rot(joints[k].axis, t), thetas + [t], signs)
            if found is not None:
                return found
        return None

    found = solve(0, mount, [], [])
    _require(found is not None, f"zero angles putting every axis on the {name} arm's")
    T, thetas, signs = found
    tool = inverse(T @ flange) @ lines.tcp
    theta = (np.array(thetas) + math.pi) % (2 * math.pi) - math.pi
    return ClosedFormFit(arm, mount, tool, JointConvention(np.array(signs), -theta), name)


def _turns(T: np.ndarray, axis: np.ndarray, nxt, u: np.ndarray, p: np.ndarray) -> list[float]:
    """Candidate angles (rad) of the joint at frame T (its unit axis ``axis``) that put the next
    joint's axis on the URDF line (p, u)."""
    P = T @ nxt.placement
    d, o = _unit(P[:3, :3] @ nxt.axis), P[:3, 3]
    c = T[:3, 3] + ((o - T[:3, 3]) @ axis) * axis  # the next origin's centre on this axis
    if np.linalg.norm(np.cross(d, axis)) > 1e-6:  # by direction: two turns
        a, b = d - (d @ axis) * axis, u - (u @ axis) * axis
        if np.linalg.norm(b) < 1e-9:
            return []
        base = _signed_angle(_unit(a), _unit(b), axis)
        return [base, base + math.pi]
    L = p + ((o - p) @ u) * u  # parallel: by place, the URDF line's point in the origin's plane
    r0, r1 = o - c, L - c
    if np.linalg.norm(r0) < 1e-9:
        return [0.0]  # the next axis lies on this one: any turn (0)
    if abs(np.linalg.norm(r0) - np.linalg.norm(r1)) > 1e-9:
        return []
    return [_signed_angle(_unit(r0), _unit(r1), axis)]


def _rot(axis: np.ndarray, angle: float) -> np.ndarray:
    from robots.transforms import homogeneous, rodrigues

    return homogeneous(rodrigues(np.asarray(axis, float), np.asarray(angle)))


#: The family fitters tried in order.
FITTERS: dict[str, Callable[[AxisLines], ClosedFormFit]] = {
    "opw": fit_opw,
    "ur": fit_ur,
    "srs": fit_srs,
}


def _proof(fit: ClosedFormFit, model, frame_id: int, lower, upper) -> float:
    """Largest |T_closed_form - T_pinocchio| entry (m; rotation entries) over the proof's
    seeded random configurations within the URDF's limits."""
    import pinocchio as pin

    rng = np.random.default_rng(PROOF_SEED)
    lo = np.where(np.isfinite(lower), lower, -np.pi)
    hi = np.where(np.isfinite(upper), upper, np.pi)
    q = rng.uniform(lo, hi, (PROOF_SAMPLES, model.nq))
    T_cf = fit.mount @ fit.arm.fk_flange(fit.convention.to_family(q)) @ fit.tool
    data = model.createData()
    worst = 0.0
    for k in range(PROOF_SAMPLES):
        pin.framesForwardKinematics(model, data, q[k])
        worst = max(worst, float(np.abs(data.oMf[frame_id].homogeneous - T_cf[k]).max()))
    return worst


def find_closed_form(model, frame_id: int, lower, upper) -> tuple[ClosedFormFit | None, str]:
    """The first family of :data:`FITTERS` whose structure the URDF has and whose forward
    kinematics agree with pinocchio's to :data:`PROOF_TOL`, with a note for the user; ``(None,
    note)`` when there is none (the note names the nearest miss)."""
    misses = []
    for name, fitter in FITTERS.items():
        try:
            fit = fitter(axis_lines(model, frame_id))
        except _Mismatch as exc:
            misses.append(f"{name}: no {exc}")
            continue
        except InputError as exc:  # the family refused the lengths (a degenerate arm)
            misses.append(f"{name}: {exc.detail}")
            continue
        err = _proof(fit, model, frame_id, lower, upper)
        if err <= PROOF_TOL:
            return fit, (
                f"closed form ({name}) found in the URDF; forward kinematics agree with "
                f"pinocchio's to {err:.1e} m at {PROOF_SAMPLES} random configurations"
            )
        misses.append(
            f"{name}: the axes look like one but forward kinematics differ by {err:.1e} "
            f"(> {PROOF_TOL:g})"
        )
    return None, "numerical (damped least squares): " + "; ".join(misses)
