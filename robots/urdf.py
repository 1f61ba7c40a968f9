"""Arbitrary serial arms from URDF, solved numerically (pinocchio's URDF parser, DLS IK) unless
their axes are those of a closed-form family (``URDFArm.closed_form``, robots.urdf_closed_form)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from robots.arm import ArmKinematics
from robots.branches import check_branch
from robots.chain import FLANGE_FRAME, TCP_FRAME
from robots.errors import RobotDescriptionError
from robots.numik import solve_dls
from robots.transforms import inverse

#: Restarts of the numerical IK per pose. assumption: 12 finds the usual 8 branches of 6-axis arms
#: on most poses within ~50 ms.
IK_RESTARTS = 12
#: Largest URDF read (bytes). assumption: real robot URDFs without meshes are < 1 MB.
MAX_URDF_BYTES = 10_000_000
#: Two solutions closer than this (rad, max norm) are the same branch.
SAME_SOLUTION_TOL = 1e-6


@dataclass(frozen=True)
class URDFArm(ArmKinematics):
    """A URDF serial arm (revolute / prismatic joints only) ending at a named frame."""

    model: object
    frame_name: str
    source: str
    n_branches: int = 8
    internal_redundancy: str | None = None
    seed: int = 0
    _cache: dict = field(default_factory=dict, compare=False, repr=False)

    @property
    def arm_dof(self) -> int:
        return int(self.model.nq)

    @property
    def frame_id(self) -> int:
        return int(self.model.getFrameId(self.frame_name))

    @property
    def data(self):
        if "data" not in self._cache:
            self._cache["data"] = self.model.createData()
        return self._cache["data"]

    @property
    def default_lower(self) -> np.ndarray:
        return np.asarray(self.model.lowerPositionLimit, float)

    @property
    def default_upper(self) -> np.ndarray:
        return np.asarray(self.model.upperPositionLimit, float)

    def fk_flange(self, q: np.ndarray) -> np.ndarray:
        import pinocchio as pin

        q = np.asarray(q, dtype=float)
        flat = q.reshape(-1, self.arm_dof)
        out = np.empty((flat.shape[0], 4, 4))
        for k, qk in enumerate(flat):
            pin.framesForwardKinematics(self.model, self.data, qk)
            out[k] = self.data.oMf[self.frame_id].homogeneous
        return out.reshape(q.shape[:-1] + (4, 4))

    def _ik(
        self, T: np.ndarray, psi: np.ndarray | None, branch: int | None, check: bool
    ) -> np.ndarray:
        """Distinct DLS solutions from seeded restarts, NaN-padded to ``n_branches`` rows.

        ``branch`` picks one row (the restarts have no fixed configuration order: a URDF arm's
        rows are numbered by the order in which the restarts found them).
        """
        if branch is not None:
            b = check_branch(branch, self.n_branches)
            return self.ik_flange(T, psi)[..., b, :]
        import pinocchio as pin

        T = np.asarray(T, dtype=float)
        flat = T.reshape(-1, 4, 4)
        lo, hi = self.default_lower, self.default_upper
        out = np.full((flat.shape[0], self.n_branches, self.arm_dof), np.nan)
        for k, Tk in enumerate(flat):
            rng = np.random.default_rng(self.seed)
            target = pin.SE3(Tk[:3, :3].copy(), Tk[:3, 3].copy())
            starts = [0.5 * (lo + hi)] + [rng.uniform(lo, hi) for _ in range(IK_RESTARTS - 1)]
            found: list[np.ndarray] = []
            for q0 in starts:
                res = solve_dls(
                    self.model, self.data, self.frame_id, target, q0, lower=lo, upper=hi
                )
                if res.success and all(
                    np.max(np.abs(res.q - f)) > SAME_SOLUTION_TOL for f in found
                ):
                    found.append(res.q)
                if len(found) == self.n_branches:
                    break
            for b, qf in enumerate(found):
                out[k, b] = qf
        return out.reshape(T.shape[:-2] + (self.n_branches, self.arm_dof))

    def branch_of(self, q: np.ndarray) -> np.ndarray:
        # A numerically solved arm has no closed-form branch labels.
        return np.zeros(np.asarray(q).shape[:-1], dtype=int)

    def arm_angle(self, q: np.ndarray) -> np.ndarray:
        raise NotImplementedError("URDF arms have no arm-angle parameterisation")

    def chain_joints(self):
        raise NotImplementedError("URDF arms carry their own pinocchio model")

    def pinocchio_model(self, tool: np.ndarray, mount: np.ndarray):
        """Copy of the URDF model with frames ``flange`` and ``tcp`` (mount not included)."""
        import pinocchio as pin

        model = self.model.copy()
        f = model.frames[self.frame_id]
        flange = pin.Frame(
            FLANGE_FRAME, f.parentJoint, self.frame_id, f.placement, pin.FrameType.OP_FRAME
        )
        fid = model.addFrame(flange)
        tcp_place = f.placement * pin.SE3(tool[:3, :3].copy(), tool[:3, 3].copy())
        model.addFrame(pin.Frame(TCP_FRAME, f.parentJoint, fid, tcp_place, pin.FrameType.OP_FRAME))
        return model

    @property
    def joint_names(self) -> list[str]:
        """The URDF's joint names, in joint order."""
        return [str(self.model.names[j]) for j in range(1, self.model.njoints)]

    def closed_form(self):
        """``(fit, note)``: the closed-form family this URDF's axes are, proven against pinocchio
        at load (``robots.urdf_closed_form``), or ``(None, note)`` saying why it stays numerical."""
        from robots.urdf_closed_form import find_closed_form

        return find_closed_form(self.model, self.frame_id, self.default_lower, self.default_upper)

    def indicator_parts(self, q: np.ndarray) -> dict[str, np.ndarray]:
        # No closed-form singular sets are known for an arbitrary arm: only J1 (limits) and the
        # manipulability apply; J2-J4 are reported as 0.
        zeros = np.zeros(np.asarray(q).shape[:-1])
        return {"J2": zeros, "J3": zeros, "J4": zeros}


def urdf_arm(keys, base_dir: Path) -> URDFArm:
    """Build a :class:`URDFArm` from the ``urdf`` and ``tcp_frame`` keys of a robot TOML."""
    import pinocchio as pin

    rel = keys.string("urdf")
    if not rel.strip() or "\x00" in rel:
        raise RobotDescriptionError(
            f"expected a URDF file name, found {rel[:80]!r}", source=keys.source, where="key 'urdf'"
        )
    try:
        path = (base_dir / rel).resolve()
        found = path.is_file()
        size = path.stat().st_size if found else 0
    except (OSError, ValueError) as exc:
        raise RobotDescriptionError(
            f"cannot read the URDF file {rel!r}: {exc}", source=keys.source, where="key 'urdf'"
        ) from None
    if not found:
        raise RobotDescriptionError(
            f"URDF file not found: {path}", source=keys.source, where="key 'urdf'"
        )
    if size == 0 or size > MAX_URDF_BYTES:
        raise RobotDescriptionError(
            f"expected a URDF of 1 to {MAX_URDF_BYTES} bytes, found {size} bytes", source=str(path)
        )
    from robots.native import captured_stderr, first_line

    try:
        with captured_stderr() as native:  # urdfdom prints its C++ complaints on descriptor 2
            model = pin.buildModelFromUrdf(str(path))
    except Exception as exc:  # pinocchio raises ValueError/RuntimeError with the parser's text
        detail = first_line(native.text) or first_line(str(exc), 300)
        raise RobotDescriptionError(f"unreadable URDF: {detail}", source=str(path)) from None
    try:  # names reach Python as str: bytes that are not UTF-8 fail there, not in the parser
        _ = [str(n) for n in model.names] + [str(f.name) for f in model.frames]
    except UnicodeDecodeError:
        raise RobotDescriptionError(
            "expected joint and link names in UTF-8 text, found bytes that are not UTF-8",
            source=str(path),
        ) from None
    if model.nq != model.nv or model.nq == 0:
        raise RobotDescriptionError(
            f"expected revolute/prismatic joints only (nq == nv > 0), found nq={model.nq}, "
            f"nv={model.nv} (continuous or floating joints are not supported)",
            source=str(path),
        )
    frame = keys.string("tcp_frame")
    if not model.existFrame(frame):
        names = ", ".join(f.name for f in model.frames)
        raise RobotDescriptionError(
            f"frame {frame!r} not in the URDF; frames: {names}",
            source=keys.source,
            where="key 'tcp_frame'",
        )
    lo, hi = np.asarray(model.lowerPositionLimit), np.asarray(model.upperPositionLimit)
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(lo < hi)):
        if not (keys.has("lower") and keys.has("upper")):
            raise RobotDescriptionError(
                "the URDF has no finite joint limits; give lower/upper in the TOML",
                source=str(path),
            )
        model.lowerPositionLimit = keys.array("lower", model.nq)
        model.upperPositionLimit = keys.array("upper", model.nq)
    # every joint must move the TCP frame: a zero axis, or a joint on a branch that does not
    # lead to the frame, would be an arm joint that does nothing (a singular IK everywhere)
    data = model.createData()
    fid = model.getFrameId(frame)
    q_mid = 0.5 * (np.asarray(model.lowerPositionLimit) + np.asarray(model.upperPositionLimit))
    J = pin.computeFrameJacobian(model, data, q_mid, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    if not np.all(np.isfinite(J)):
        raise RobotDescriptionError(
            "expected finite joint placements and axes, found NaN or Inf", source=str(path)
        )
    idle = np.flatnonzero(np.linalg.norm(J, axis=0) < 1e-12)
    if idle.size:
        names = ", ".join(
            str(model.names[j]) for j in range(1, model.njoints) if model.idx_vs[j] in idle.tolist()
        )
        raise RobotDescriptionError(
            f"expected every joint to move frame {frame!r}, found joint(s) "
            f"{names} without effect (zero axis, or not on the chain "
            f"to {frame!r})",
            source=str(path),
        )
    return URDFArm(model=model, frame_name=frame, source=str(path))


def mount_jacobian(J: np.ndarray, mount: np.ndarray) -> np.ndarray:
    """Rotate a (6, n) Jacobian from the URDF root frame into the world frame."""
    R = mount[:3, :3]
    out = J.copy()
    out[:3] = R @ J[:3]
    out[3:] = R @ J[3:]
    return out


__all__ = ["URDFArm", "urdf_arm", "mount_jacobian", "inverse"]
