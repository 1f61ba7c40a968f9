"""A controller's joint convention: per-joint sign, zero offset and name, applied at the edges.

Inside sprayplan every joint value is in the kinematic family's own convention (the SRS, PUMA,
UR or OPW module's angles).  A robot controller may count a joint the other way or from another
zero.  With ``joint_signs`` s_i = +-1 and ``joint_offsets`` o_i (rad; m for the rail) of the robot
file, a controller value q_c and the family value q_f are related by

    q_f = s_i q_c - o_i,        q_c = s_i (q_f + o_i)

(the convention of opw_kinematics' ``sign_corrections`` and ``offsets``, so its parameter sets copy
verbatim).  Rates scale by s_i.  Files and commands that show or take joint values (trajectory.csv,
``ik`` / ``fk``, ``check``, ``simulate``) convert here; nothing else sees controller values.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from robots.tables import TomlTable

#: The robot-file keys read here.
KEYS = ("joint_signs", "joint_offsets", "joint_names")


@dataclass(frozen=True)
class JointConvention:
    """Per-joint sign (+-1) and offset (rad or m) of the controller, one entry per robot joint.

    Attributes
    ----------
    signs : np.ndarray
        (dof,) +1 or -1.
    offsets : np.ndarray
        (dof,) rad (m for the rail): q_f = s q_c - o.
    """

    signs: np.ndarray
    offsets: np.ndarray
    _identity: bool = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        identity = bool(np.all(self.signs == 1.0) and np.all(self.offsets == 0.0))
        object.__setattr__(self, "_identity", identity)

    @classmethod
    def identity(cls, dof: int) -> JointConvention:
        """The family's own convention (signs 1, offsets 0)."""
        return cls(np.ones(dof), np.zeros(dof))

    def after(self, first: JointConvention) -> JointConvention:
        """The convention of ``first`` followed by this one: ``self.to_family(first.to_family(q))``
        (a robot file's own signs and offsets on top of those a URDF fit found)."""
        return JointConvention(self.signs * first.signs, self.signs * first.offsets + self.offsets)

    def with_rail(self) -> JointConvention:
        """This convention with a rail joint appended (sign 1, offset 0 m)."""
        return JointConvention(np.append(self.signs, 1.0), np.append(self.offsets, 0.0))

    @property
    def is_identity(self) -> bool:
        """True when controller and family values coincide."""
        return self._identity

    def to_controller(self, q: np.ndarray) -> np.ndarray:
        """Family joint values (..., dof) -> controller values."""
        q = np.asarray(q, dtype=float)
        # + 0.0: a sign of -1 on a zero gives -0.0, which a file would print as "-0.0"
        return q.copy() if self._identity else self.signs * (q + self.offsets) + 0.0

    def to_family(self, q: np.ndarray) -> np.ndarray:
        """Controller joint values (..., dof) -> family values."""
        q = np.asarray(q, dtype=float)
        return q.copy() if self._identity else self.signs * q - self.offsets + 0.0

    def rates(self, dq: np.ndarray) -> np.ndarray:
        """Velocities, accelerations or jerks (..., dof), either direction (the sign only)."""
        dq = np.asarray(dq, dtype=float)
        return dq.copy() if self._identity else self.signs * dq + 0.0

    def trajectory_to_controller(
        self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Family positions, velocities, accelerations (..., dof) -> the controller's."""
        return self.to_controller(q), self.rates(qd), self.rates(qdd)

    def trajectory_to_family(
        self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Controller positions, velocities, accelerations (..., dof) -> the family's."""
        return self.to_family(q), self.rates(qd), self.rates(qdd)

    def limits_to_family(
        self, lower: np.ndarray, upper: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Controller position limits (dof,) -> family limits (a negative sign swaps them)."""
        a, b = self.to_family(lower), self.to_family(upper)
        return np.minimum(a, b), np.maximum(a, b)


def read_convention(keys: TomlTable, arm_dof: int) -> JointConvention:
    """The ``joint_signs`` and ``joint_offsets`` of a robot file (arm joints; default: the
    family's own convention, signs 1 and offsets 0).

    Raises
    ------
    RobotDescriptionError
        A sign other than +-1, a non-finite offset or a wrong count (the key named).
    """
    signs = keys.array("joint_signs", arm_dof, default=1.0)
    bad = np.flatnonzero((signs != 1.0) & (signs != -1.0))
    if bad.size:
        i = int(bad[0])
        raise keys.err("joint_signs", f"expected +1 or -1 for joint {i + 1}, found {signs[i]:g}")
    return JointConvention(signs, keys.array("joint_offsets", arm_dof, default=0.0))


def read_joint_names(keys: TomlTable, dof: int, default: list[str] | None = None) -> list[str]:
    """The ``joint_names`` of a robot file, arm joints then the rail (default ``default``, else
    q1..qN).

    Raises
    ------
    RobotDescriptionError
        Not ``dof`` distinct non-empty names without commas.
    """
    if not keys.has("joint_names"):
        return list(default) if default is not None else [f"q{i + 1}" for i in range(dof)]
    raw = keys.table["joint_names"]
    if not (
        isinstance(raw, list)
        and len(raw) == dof
        and all(isinstance(n, str) and n.strip() and n.isprintable() and "," not in n for n in raw)
    ):
        raise keys.err(
            "joint_names",
            f"expected {dof} non-empty names (strings without commas; arm joints, then the "
            f"rail), found {raw!r}"[:300],
        )
    seen: set[str] = set()
    for name in raw:
        if name in seen:
            raise keys.err("joint_names", f"expected distinct names, found {name[:40]!r} twice")
        seen.add(name)
    return [str(n) for n in raw]
