"""Read robot description files (TOML, SI units as in URDF: metres, radians, seconds).

``load(name_or_path)`` takes a bundled robot name (a ``robots/<name>.toml`` file) or a path to a
TOML file.  Every problem names the file and the key, what was expected and what was found.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from robots.chain import LinkInertia
from robots.errors import RobotDescriptionError
from robots.indicators import INDICATORS
from robots.joint_convention import JointConvention, read_convention, read_joint_names
from robots.model import AxisPlant, Capsule, Rail, Robot
from robots.tables import ROBOT_WORDING, TomlTable
from robots.textfile import read_toml
from robots.transforms import pose_from_xyz_rpy

BUNDLED_DIR = Path(__file__).resolve().parent

#: Limits used when a user file gives only position limits. assumption: moderate values for a
#: mid-size industrial arm; the file should override them.
DEFAULT_VELOCITY = 1.0  # rad/s
DEFAULT_ACCELERATION = 5.0  # rad/s^2
DEFAULT_JERK = 50.0  # rad/s^3
#: The limit keys that take the defaults above when missing (recorded in ``Robot.defaulted_keys``).
DEFAULTED_LIMITS = {
    "velocity": DEFAULT_VELOCITY,
    "acceleration": DEFAULT_ACCELERATION,
    "jerk": DEFAULT_JERK,
}

#: Largest robot description file read (bytes). assumption: real files are a few kB.
MAX_FILE_BYTES = 2_000_000
#: Largest |joint position limit| of a revolute joint, rad. assumption: no joint of a spray robot
#: turns more than 4 turns either way (8 pi rad); larger values (1e300) break the timing stage.
MAX_REVOLUTE_LIMIT = 8 * np.pi
#: Largest |rail position limit|, m. assumption: no rail is longer than 1 km.
MAX_RAIL_LIMIT = 1000.0
#: Largest link length of a closed-form arm, m. assumption: no spray arm has a 20 m link; a larger
#: value is a length written in millimetres.
MAX_LINK_LENGTH = 20.0
#: Sane bounds of the derivative limits, per joint (rad or m per s, s^2, s^3) and of the torque
#: limits (N m or N). assumption: no spray robot axis is slower than 1 um/s (or 1 urad/s) or faster
#: than 1 km/s (krad/s), and so on up the derivatives; a value outside (1e-300, 1e300) breaks
#: the timing stage's arithmetic rather than describing a robot.
RATE_BOUNDS = {
    "velocity": (1e-6, 1e3),
    "acceleration": (1e-6, 1e5),
    "jerk": (1e-6, 1e7),
    "torque": (1e-6, 1e7),
}
#: A rail axis is a unit vector: one within this of length 1 is normalised (rounding in a file),
#: any other length is refused. assumption: a typed direction has at least 4 correct digits.
RAIL_AXIS_LENGTH_TOL = 1e-3
_LENGTH_KEYS = {
    "srs": ("l_bs", "l_se", "l_ew", "l_wt"),
    "puma": ("L1", "L2", "L3", "L4", "d23"),
    "ur": ("d1", "a2", "a3", "d4", "d5", "d6"),
    "opw": ("a1", "a2", "b", "c1", "c2", "c3", "c4"),
}

_COMMON_KEYS = {
    "name",
    "kind",
    "description",
    "lower",
    "upper",
    "velocity",
    "acceleration",
    "jerk",
    "torque",
    "mount",
    "tool",
    "rail",
    "capsule",
    "inertia",
    "armature",
    "axis_plant",
    "indicators",
    "redundancy_home",
    "home",
    "joint_names",
    "joint_signs",
    "joint_offsets",
    "collision_exclude",
}
_KIND_KEYS = {
    "srs": {"l_bs", "l_se", "l_ew", "l_wt"},
    "puma": {"L1", "L2", "L3", "L4", "d23", "q3_min"},
    "ur": {"d1", "a2", "a3", "d4", "d5", "d6", "offsets"},
    "opw": {"a1", "a2", "b", "c1", "c2", "c3", "c4"},
    "urdf": {"urdf", "tcp_frame", "tcp"},
}
_ARM_DOF = {"srs": 7, "puma": 6, "ur": 6, "opw": 6}


def bundled_names() -> list[str]:
    """Names of the robots shipped in ``robots/``."""
    return sorted(p.stem for p in BUNDLED_DIR.glob("*.toml"))


def load(name_or_path: str | Path) -> Robot:
    """Load a bundled robot by name or a robot TOML file by path.

    Raises
    ------
    RobotDescriptionError
        Unknown name, unreadable file, invalid TOML, missing key, wrong type, inconsistent limits.
    """
    text = str(name_or_path)
    if not text.strip() or "\x00" in text:
        raise RobotDescriptionError(
            f"expected a bundled robot name or a robot TOML path, found "
            f"{text[:80]!r}; bundled robots: {', '.join(bundled_names())}"
        )
    path = Path(text)
    if path.suffix.lower() == ".urdf":
        raise RobotDescriptionError(
            'a URDF needs a small TOML beside it: kind = "urdf", urdf = "file.urdf", '
            'tcp_frame = "<frame name>"',
            source=text,
        )
    try:
        if not path.suffix and not path.exists():
            candidate = BUNDLED_DIR / f"{text}.toml"
            if not candidate.exists():
                raise RobotDescriptionError(
                    f"unknown robot {text!r}; bundled robots: {', '.join(bundled_names())} "
                    "(or give the path of a robot TOML file)"
                )
            path = candidate
    except RobotDescriptionError:
        raise
    except (OSError, ValueError) as exc:  # e.g. a NUL byte in the name
        raise RobotDescriptionError(
            f"cannot read: {getattr(exc, 'strerror', None) or exc}", source=text
        ) from None
    data = read_toml(path, "robot TOML", MAX_FILE_BYTES, RobotDescriptionError)
    return from_dict(data, source=str(path), default_name=path.stem)


def _pose(keys: TomlTable | None) -> np.ndarray:
    if keys is None:
        return np.eye(4)
    keys.reject_unknown({"xyz", "rpy"})
    xyz = keys.array("xyz", 3, default=[0.0, 0.0, 0.0])
    rpy = keys.array("rpy", 3, default=[0.0, 0.0, 0.0])
    return pose_from_xyz_rpy(xyz, rpy)


def robot_table(data: dict[str, Any], source: str) -> TomlTable:
    """A robot description as a :class:`TomlTable` (robot wording, RobotDescriptionError)."""
    return TomlTable(data, source, error=RobotDescriptionError, wording=ROBOT_WORDING)


def from_dict(data: dict[str, Any], source: str = "<dict>", default_name: str = "robot") -> Robot:
    """Build a :class:`Robot` from a parsed description (see :func:`load`)."""
    keys = robot_table(data, source)
    kind = keys.string("kind", choices=tuple(sorted(_KIND_KEYS)))
    keys.reject_unknown(_COMMON_KEYS | _KIND_KEYS[kind])
    name = keys.string("name", default_name)

    fit, urdf = None, None
    if kind == "urdf":
        from robots.urdf import urdf_arm  # pinocchio's parser; only needed for URDF robots

        urdf = urdf_arm(keys, Path(source).parent)
        fit, solver = urdf.closed_form()
        arm = fit.arm if fit is not None else urdf
    else:
        arm = _closed_form_arm(kind, keys)
        solver = f"closed form ({kind})"
    n = arm.arm_dof

    file_convention = read_convention(keys, n)  # limits in the file are the controller's values
    convention = file_convention if fit is None else fit.convention.after(file_convention)
    limits = _arm_limits(keys, urdf or arm, file_convention, convention)
    kinds = ["revolute"] * n
    rail, rail_torque = _rail(keys, need_torque=limits.torque is not None)
    if rail is not None:
        kinds.append("prismatic")
        limits = limits.with_rail(rail, rail_torque)
        convention = convention.with_rail()
    dof = len(kinds)
    names = read_joint_names(
        keys, dof, None if urdf is None else urdf.joint_names + ["rail"][: dof - n]
    )

    inertias = _inertias(keys, n, dof, rail is not None)
    armature = _armature(keys, n, dof, rail is not None)
    capsules = _capsules(keys, n)
    plant = _axis_plant(keys, n)
    thresholds = _indicator_thresholds(keys)

    redundancy_home = _redundancy_home(keys, rail)
    exclude = _collision_exclude(keys, capsules)
    robot = Robot(
        name=name,
        kind=kind,
        arm=arm,
        joint_names=tuple(names),
        joint_kinds=tuple(kinds),
        lower=limits.lower,
        upper=limits.upper,
        velocity_limit=limits.velocity,
        acceleration_limit=limits.acceleration,
        jerk_limit=limits.jerk,
        torque_limit=limits.torque,
        mount=_pose(keys.sub("mount")) @ (np.eye(4) if fit is None else fit.mount),
        tool=(np.eye(4) if fit is None else fit.tool) @ _pose(keys.sub("tool")),
        rail=rail,
        capsules=tuple(capsules),
        inertias=tuple(inertias) if any(i is not None for i in inertias) else (),
        armature=armature,
        axis_plant=plant,
        indicator_thresholds=thresholds,
        redundancy_home=redundancy_home,
        collision_exclude=tuple(exclude),
        source=source,
        convention=convention,
        solver=solver,
        defaulted_keys=tuple(k for k in DEFAULTED_LIMITS if not keys.has(k)),
    )
    return robot


@dataclass(frozen=True)
class _JointLimits:
    """Per-joint limits in robot order (rad or m, per s, s^2, s^3; N m or N)."""

    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray
    torque: np.ndarray | None

    def with_rail(self, rail: Rail, rail_torque: float | None) -> _JointLimits:
        """These limits with the rail appended as the last joint."""
        return _JointLimits(
            lower=np.append(self.lower, rail.lower),
            upper=np.append(self.upper, rail.upper),
            velocity=np.append(self.velocity, rail.velocity),
            acceleration=np.append(self.acceleration, rail.acceleration),
            jerk=np.append(self.jerk, rail.jerk),
            torque=None if self.torque is None else np.append(self.torque, rail_torque),
        )


def _arm_limits(
    keys: TomlTable, arm: Any, file_convention: JointConvention, convention: JointConvention
) -> _JointLimits:
    """Position (in the family's convention), velocity, acceleration, jerk and torque limits of
    the arm joints; the file's ``lower`` / ``upper`` are the controller's values (a URDF's own
    limits are in its joint values, which ``file_convention`` maps; ``convention`` maps the
    controller's values to the family's)."""
    n = arm.arm_dof
    default_lower, default_upper = _controller_defaults(arm, file_convention)
    lower = keys.array("lower", n, default=default_lower)
    upper = keys.array("upper", n, default=default_upper)
    bad = np.nonzero(lower > upper)[0]
    if bad.size:
        i = int(bad[0])
        raise keys.err("lower", f"lower > upper for joint {i + 1} ({lower[i]:g} > {upper[i]:g})")
    same = np.nonzero(lower == upper)[0]
    if same.size:  # a joint that cannot move is not a joint of the arm
        i = int(same[0])
        raise keys.err(
            "lower", f"expected lower < upper for joint {i + 1}, found both {lower[i]:g}"
        )
    for key, values in (("lower", lower), ("upper", upper)):
        _check_bound(keys, key, values, MAX_REVOLUTE_LIMIT, "rad")
    lower, upper = convention.limits_to_family(lower, upper)
    velocity = keys.array("velocity", n, DEFAULT_VELOCITY, positive=True, allow_scalar=True)
    acceleration = keys.array(
        "acceleration", n, DEFAULT_ACCELERATION, positive=True, allow_scalar=True
    )
    jerk = keys.array("jerk", n, DEFAULT_JERK, positive=True, allow_scalar=True)
    torque = (
        keys.array("torque", n, positive=True, allow_scalar=True) if keys.has("torque") else None
    )
    for key, values in (("velocity", velocity), ("acceleration", acceleration), ("jerk", jerk)):
        _check_rate(keys, key, values)
    if torque is not None:
        _check_rate(keys, "torque", torque)
    return _JointLimits(lower, upper, velocity, acceleration, jerk, torque)


def _controller_defaults(
    arm: Any, convention: JointConvention
) -> tuple[np.ndarray | None, np.ndarray | None]:
    """An arm's own default limits (a URDF's, in its joint values) as the controller's values
    (lower, upper; a negative sign swaps them), or ``(None, None)``."""
    lo, hi = getattr(arm, "default_lower", None), getattr(arm, "default_upper", None)
    if lo is None or hi is None:
        return None, None
    a, b = convention.to_controller(lo), convention.to_controller(hi)
    return np.minimum(a, b), np.maximum(a, b)


def _check_rate(keys: TomlTable, key: str, values: Any) -> None:
    """Refuse a derivative or torque limit outside :data:`RATE_BOUNDS` (naming key and joint)."""
    lo, hi = RATE_BOUNDS[key]
    values = np.atleast_1d(np.asarray(values, dtype=float))
    out = np.nonzero((values < lo) | (values > hi))[0]
    if out.size:
        i = int(out[0])
        joint = f" for joint {i + 1}" if values.size > 1 else ""
        raise keys.err(key, f"expected a limit in [{lo:g}, {hi:g}]{joint}, found {values[i]:g}")


def _rail_axis(rail_keys: TomlTable) -> np.ndarray:
    """The rail's unit direction (normalised within :data:`RAIL_AXIS_LENGTH_TOL`, else refused)."""
    axis = rail_keys.array("axis", 3, default=[1.0, 0.0, 0.0])
    norm = float(np.linalg.norm(axis))
    if abs(norm - 1.0) > RAIL_AXIS_LENGTH_TOL:
        raise rail_keys.err("axis", f"expected a unit direction (length 1), found length {norm:g}")
    return axis / norm


def _check_bound(keys: TomlTable, key: str, values: Any, bound: float, unit: str) -> None:
    """Refuse position limits of magnitude above ``bound`` (naming the key and the joint)."""
    values = np.atleast_1d(np.asarray(values, dtype=float))
    over = np.nonzero(np.abs(values) > bound)[0]
    if over.size:
        i = int(over[0])
        joint = f" for joint {i + 1}" if values.size > 1 else ""
        raise keys.err(
            key, f"expected a limit within +-{bound:.4g} {unit}{joint}, found {values[i]:g}"
        )


def _check_metres(keys: TomlTable, kind: str) -> None:
    """Refuse link lengths that look like millimetres (robot files are in metres)."""
    for key in _LENGTH_KEYS.get(kind, ()):
        v = keys.number(key) if keys.has(key) else None
        if v is not None and abs(v) > MAX_LINK_LENGTH:
            raise keys.err(
                key,
                f"lengths look like millimetres: robot files are in metres (expected at most "
                f"{MAX_LINK_LENGTH:g} m, found {v:g})",
            )


def _rail(keys: TomlTable, *, need_torque: bool) -> tuple[Rail | None, float | None]:
    """The ``[rail]`` table (or ``None``) and its torque limit (read when ``need_torque``)."""
    rail_keys = keys.sub("rail")
    if rail_keys is None:
        return None, None
    rail_keys.reject_unknown(
        {
            "axis",
            "lower",
            "upper",
            "velocity",
            "acceleration",
            "jerk",
            "home",
            "relay_speed",
            "torque",
        }
    )
    axis = _rail_axis(rail_keys)
    r_lo, r_hi = rail_keys.number("lower"), rail_keys.number("upper")
    for key, value in (("lower", r_lo), ("upper", r_hi)):
        if value is not None:
            _check_bound(rail_keys, key, value, MAX_RAIL_LIMIT, "m")
    if r_lo >= r_hi:
        raise rail_keys.err("lower", f"expected lower < upper, found {r_lo:g} >= {r_hi:g}")
    home = rail_keys.number("home", 0.0)
    if not r_lo <= home <= r_hi:
        raise rail_keys.err("home", f"expected a value within [{r_lo:g}, {r_hi:g}], found {home:g}")
    for key in ("velocity", "acceleration", "jerk"):
        _check_rate(rail_keys, key, rail_keys.number(key, positive=True))
    rail = Rail(
        axis=axis,
        lower=r_lo,
        upper=r_hi,
        velocity=rail_keys.number("velocity", positive=True),
        acceleration=rail_keys.number("acceleration", positive=True),
        jerk=rail_keys.number("jerk", positive=True),
        home=home,
        relay_speed=rail_keys.number("relay_speed", 0.0, nonnegative=True),
    )
    torque = rail_keys.number("torque", positive=True) if need_torque else None
    if torque is not None:
        _check_rate(rail_keys, "torque", torque)
    return rail, torque


def _inertias(keys: TomlTable, n: int, dof: int, has_rail: bool) -> list[LinkInertia | None]:
    """The ``[[inertia]]`` tables, in kinematic order (``None`` for a link without one)."""
    # Inertias are given per robot joint (1-based, rail = dof) and stored in kinematic order.
    inertias: list[LinkInertia | None] = [None] * dof
    given: set[int] = set()
    for ik_ in keys.subs("inertia"):
        ik_.reject_unknown({"joint", "mass", "com", "inertia"})
        j = ik_.integer("joint")
        if not 1 <= j <= dof:
            raise ik_.err("joint", f"expected a joint number 1..{dof}, found {j}")
        if j in given:
            raise ik_.err("joint", f"expected one [[inertia]] per joint, found joint {j} twice")
        given.add(j)
        I = ik_.array("inertia", None, default=[0.0, 0.0, 0.0])
        if I.shape == (3,):
            I = np.diag(I)
        elif I.shape == (6,):  # ixx, ixy, ixz, iyy, iyz, izz as in URDF
            I = np.array([[I[0], I[1], I[2]], [I[1], I[3], I[4]], [I[2], I[4], I[5]]])
        else:
            raise ik_.err("inertia", "expected 3 (diagonal) or 6 (ixx ixy ixz iyy iyz izz) values")
        if np.linalg.eigvalsh(I).min() < -1e-12 * max(1.0, float(np.abs(I).max())):
            raise ik_.err(
                "inertia",
                f"expected a positive semi-definite inertia matrix, found "
                f"eigenvalues {np.round(np.linalg.eigvalsh(I), 9).tolist()}",
            )
        chain_pos = (j - 1 + (1 if has_rail else 0)) if j <= n else 0
        inertias[chain_pos] = LinkInertia(
            ik_.number("mass", positive=True), ik_.array("com", 3, default=[0.0, 0.0, 0.0]), I
        )
    return inertias


def _armature(keys: TomlTable, n: int, dof: int, has_rail: bool) -> np.ndarray | None:
    """Rotor inertias: given in robot order, returned in kinematic order (rail first)."""
    if not keys.has("armature"):
        return None
    arm_robot_order = keys.array("armature", dof)
    if np.any(arm_robot_order < 0):
        raise keys.err("armature", f"expected numbers >= 0, found {arm_robot_order.tolist()}")
    order = ([dof - 1] if has_rail else []) + list(range(n))
    return arm_robot_order[order]


def _capsules(keys: TomlTable, n: int) -> list[Capsule]:
    """The ``[[capsule]]`` collision shapes (frame 0 base .. n + 1 flange)."""
    capsules = []
    for ck in keys.subs("capsule"):
        ck.reject_unknown({"frame", "p0", "p1", "radius", "name"})
        frame = ck.integer("frame")
        if not 0 <= frame <= n + 1:
            raise ck.err("frame", f"expected 0..{n + 1} (0 base, {n + 1} flange), found {frame}")
        capsules.append(
            Capsule(
                frame,
                ck.array("p0", 3),
                ck.array("p1", 3),
                ck.number("radius", positive=True),
                ck.string("name", ""),
            )
        )
    return capsules


def _axis_plant(keys: TomlTable, n: int) -> AxisPlant | None:
    """The ``[axis_plant]`` table (or ``None``)."""
    pk = keys.sub("axis_plant")
    if pk is None:
        return None
    pk.reject_unknown({"a1", "a2", "b"})
    return AxisPlant(pk.array("a1", n), pk.array("a2", n), pk.array("b", n, positive=True))


def _indicator_thresholds(keys: TomlTable) -> np.ndarray:
    """The thresholds of ``[indicators]``, one per indicator of ``robots.indicators.INDICATORS``
    (or their defaults, seed 002 Sec. 6.3: J_th 0.8 for J1-J3, 0.7 for J4)."""
    thresholds = np.array([i.default_threshold for i in INDICATORS])
    ind = keys.sub("indicators")
    if ind is not None:
        ind.reject_unknown({"thresholds"})
        thresholds = ind.array("thresholds", len(INDICATORS))
        if np.any(thresholds <= 0) or np.any(thresholds > 1):
            raise ind.err(
                "thresholds",
                f"expected {len(INDICATORS)} thresholds in (0, 1], found {thresholds.tolist()}",
            )
    return thresholds


def _redundancy_home(keys: TomlTable, rail: Rail | None) -> float | None:
    """Key ``redundancy_home`` (m or rad), else the rail's home, else ``None``."""
    if keys.has("redundancy_home"):
        return keys.number("redundancy_home")
    if rail is not None:
        return rail.home
    return None


def _collision_exclude(keys: TomlTable, capsules: list[Capsule]) -> list[tuple[str, str]]:
    """The ``collision_exclude`` capsule pairs (the first name must be a capsule)."""
    exclude: list[tuple[str, str]] = []
    if keys.has("collision_exclude"):
        raw = keys.table["collision_exclude"]
        cap_names = {c.name for c in capsules}
        if not isinstance(raw, list) or not all(
            isinstance(p, list) and len(p) == 2 and all(isinstance(x, str) for x in p) for p in raw
        ):
            raise keys.err(
                "collision_exclude", f"expected a list of [name, name] pairs, found {raw!r}"
            )
        for a, b in raw:
            if a not in cap_names:
                raise keys.err(
                    "collision_exclude",
                    f"no capsule named {a!r}; capsules: {', '.join(sorted(cap_names))}",
                )
            exclude.append((a, b))
    return exclude


def _closed_form_arm(kind: str, keys: TomlTable) -> Any:
    from robots import families, opw, puma, srs, ur
    from robots.errors import InputError

    _check_metres(keys, kind)
    try:
        if kind == "srs":
            geom = srs.SRSGeometry(
                *(keys.number(k, positive=True) for k in ("l_bs", "l_se", "l_ew", "l_wt"))
            )
            return families.SRSArm(geom)
        if kind == "puma":
            d23 = keys.number("d23", 0.0, nonnegative=True)
            geom = puma.PumaGeometry(
                keys.number("L1", positive=True),
                keys.number("L2", positive=True),
                keys.number("L3", positive=True),
                keys.number("L4", positive=True),
                d23,
            )
            return families.PumaArm(
                geom,
                q3_min=keys.number(
                    "q3_min", keys.array("lower", 6)[2] if keys.has("lower") else -np.pi
                ),
            )
        if kind == "opw":
            return families.OPWArm(opw.OPWGeometry(*(keys.number(k) for k in _LENGTH_KEYS["opw"])))
        geom = ur.URGeometry(
            *(keys.number(k) for k in ("d1", "a2", "a3", "d4", "d5", "d6")),
            **({"offsets": tuple(keys.array("offsets", 6))} if keys.has("offsets") else {}),
        )
        return families.URArm(geom)
    except RobotDescriptionError:
        raise
    except InputError as exc:  # geometry validation inside the family module
        raise RobotDescriptionError(
            exc.detail, source=keys.source, where=str(exc.where) if exc.where else None
        ) from exc
