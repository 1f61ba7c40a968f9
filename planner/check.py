"""Independent safety check of a joint trajectory (``cli.py check``).

This module is the gate between the planner and the servo drives.  It shares no code with the
planner: it parses ``trajectory.csv`` itself (csv/numpy, not :mod:`planner.io.trajio`), takes the
limits from the robot description (:func:`robots.load`) and the TCP from the robot's forward
kinematics (:meth:`robots.model.Robot.fk`).  SI units inside (s, rad, m); the text report uses
the CLI's units (deg, mm).

What is checked (every check on every sample; a violation is a record with the time, the joint,
the quantity, the value and the limit):

* finite values (t, q, qd, qdd);
* time strictly increasing with a uniform step (the median step); the last step may be shorter;
* position limits; velocity limits on the given ``qd``; acceleration limits on the given ``qdd``;
  jerk limits on the first differences of the given ``qdd``;
* velocity, acceleration and jerk limits on the 1st, 2nd and 3rd divided differences of the
  positions, and acceleration limits on the first differences of the given ``qd``;
* consistency of q, qd, qdd (the trapezoid integral of qd matches the change of q, the trapezoid
  integral of qdd matches the change of qd);
* with a waypoint path: the TCP visits every waypoint, in order, within ``path_tol``, and stays
  within ``path_tol`` of the path between the first and the last waypoint of each stroke;
* with a scene (a job TOML's ``[[scene.box]]`` / ``[[scene.mesh]]``): collisions at every sample
  and between samples (:func:`planner.collision.validate`, imported only when asked; without
  that module a note says they were NOT checked).

Finite-difference tolerances (why there is no O(dt^2) slack on the limits)
--------------------------------------------------------------------------
For samples of a trajectory whose (k-1)-th derivative is absolutely continuous, the k-th divided
difference times k! is a weighted *average* of the k-th derivative over the stencil
(Hermite-Genocchi: the weights are a B-spline, non-negative, summing to 1).  So
``|k! q[t_i..t_i+k]| <= max |q^(k)|`` exactly, on any time grid, whatever dt: if a divided
difference exceeds a limit, no C^(k-1) motion through these samples keeps that limit.  The O(dt^2)
error of a finite difference matters only when it is *compared with* a given derivative (the
consistency checks); there the bounds follow from the jerk limit (Peano kernel of the trapezoid
rule):

* ``|dq - h (qd_i + qd_i+1) / 2| <= h^3 j_max / 12`` (qd has a bounded second derivative, the jerk);
* ``|dqd - h (qdd_i + qdd_i+1) / 2| <= h^2 j_max / 4`` (qdd is Lipschitz with constant j_max).

At 250 Hz with j_max = 60 rad/s^3 these are 3.2e-7 rad and 2.4e-4 rad/s: a qd off by more than
h^2 j_max / 6 (1.6e-4 rad/s) or a qdd off by more than h j_max / 2 (0.12 rad/s^2) is found.  The
bounds assume the jerk limit, so intervals where the given qdd of any joint already exceeds it
(a jerk violation: the trajectory is unsafe there anyway) are not judged for consistency.  On
top of the bounds the only slack is floating-point noise: :data:`LIMIT_RTOL` relative on every
limit, :data:`FD_NOISE` (per sample, scaled by the largest |q|) propagated through the differences
(2^k FD_NOISE (1 + max|q|) / h^k for the k-th difference).

Path rule
---------
The path is the polyline through the waypoints of each stroke (the checker does not re-create the
planner's spline).  A waypoint is *visited* at the first time, after the previous waypoint's
visit, at which the TCP polyline (the TCP positions joined by straight segments) comes within
``path_tol`` of it; every waypoint must be visited, in order, except corners where a blend arc of
radius ``blend_radius`` may pass farther than ``path_tol`` from the waypoint (turn angle theta with
``blend_radius (1 / cos(theta / 2) - 1) > path_tol``).  The samples between a stroke's first and
last visit are *on the path*: each must lie within ``path_tol`` of the stroke's polyline, except
within a blend's tangent length of an exempt corner.  The waypoints must therefore resolve the
curvature: a chord c on a radius R is off the curve by the sagitta c^2 / (8 R).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from robots.errors import InputError
from robots.model import Robot

__all__ = [
    "Violation",
    "CheckReport",
    "CheckOptions",
    "parse_trajectory_csv",
    "check_trajectory",
    "check_file",
    "main_check",
]

#: Largest trajectory file read (bytes). assumption: 5 h at 250 Hz of a 7-axis robot is ~1.5 GB
#: of 17-digit text; a cell file is an order of magnitude below 256 MB.
MAX_TRAJECTORY_BYTES = 256_000_000
#: Largest number of samples. assumption: 5.5 h at 250 Hz.
MAX_SAMPLES = 5_000_000
#: Relative slack on every limit (rounding of the planner's own arithmetic). assumption: 1e-6.
LIMIT_RTOL = 1e-6
#: Absolute slack on the position limits, rad or m. assumption: 1e-9 (rounding only).
POSITION_ATOL = 1e-9
#: Floating-point noise of one sample of q (relative to 1 + max|q|). assumption: 1e-12, ~5000 ulp.
FD_NOISE = 1e-12
#: Relative tolerance on the time step (the text keeps 17 digits). assumption: 1e-6.
TIME_RTOL = 1e-6
#: Factor on the trapezoid error bounds of the consistency checks (rounding). assumption: 1.01.
CONSISTENCY_MARGIN = 1.01
#: Absolute floor of the consistency checks, rad (m) and rad/s (m/s). assumption: 1e-8, two
#: orders below a 23-bit encoder's step (7.5e-7 rad) and above the ~1e-9 at which Ruckig meets
#: its target state.
CONSISTENCY_ATOL = 1e-8
#: TCP distance from the waypoint path, m. assumption: 1 mm, well under a spray spot's size.
PATH_TOL = 1e-3
#: Largest blend radius the path may use at a corner, m. assumption: the planner's default 10 mm.
BLEND_RADIUS = 0.010
#: Segments of the TCP polyline longer than this are not searched for waypoint visits, m
#: (a jump of 0.1 m between two samples is far beyond any velocity limit). assumption.
MAX_SEARCH_SEGMENT = 0.1
#: Violation episodes recorded per (quantity, method, joint). assumption: enough to read.
MAX_EPISODES = 200
#: Violations named in the text summary.
SUMMARY_COUNT = 10


# ----------------------------------------------------------------------------------- records
@dataclass(frozen=True)
class Violation:
    """One violation episode: consecutive samples of one quantity of one joint over its limit.

    Attributes
    ----------
    time : float
        s; the first sample at which the violation is evident (for a difference: the last sample
        of its stencil).
    joint : str | None
        Joint name (``q1``...), None for time, path and scene violations.
    quantity : str
        ``finite``, ``time``, ``position``, ``velocity``, ``acceleration``, ``jerk``,
        ``consistency``, ``path`` or ``collision``.
    value : float
        The worst value of the episode (SI: rad, rad/s, ..., m, s; signed).
    limit : float
        The limit it is compared with (SI; the bound that was crossed).
    message : str
        One line naming all of the above, the method and the episode's extent.
    method : str
        ``given`` (a column of the file), ``fd(q)`` / ``fd(qd)`` / ``fd(qdd)`` (differences of a
        column), ``q~qd`` / ``qd~qdd`` (consistency), ``waypoint`` / ``deviation`` (path),
        ``scene``.
    joint_index : int | None
        Column of the joint (0-based), None where ``joint`` is None.
    t_end : float
        s; the last sample of the episode.
    """

    time: float
    joint: str | None
    quantity: str
    value: float
    limit: float
    message: str
    method: str = "given"
    joint_index: int | None = None
    t_end: float = float("nan")


@dataclass(frozen=True)
class CheckOptions:
    """Tolerances of :func:`check_trajectory` (SI).

    Attributes
    ----------
    path_tol : float
        TCP distance allowed from the waypoint path, m.
    blend_radius : float
        Largest blend radius at corners of the path, m (corners it may cut are not visited).
    limit_rtol : float
        Relative slack on the limits.
    """

    path_tol: float = PATH_TOL
    blend_radius: float = BLEND_RADIUS
    limit_rtol: float = LIMIT_RTOL


@dataclass
class CheckReport:
    """The checker's answer.

    Attributes
    ----------
    safe : bool
        True when no violation was found.
    violations : list[Violation]
        Sorted by time (then quantity and joint).
    n_samples : int
    duration : float
        s.
    step : float
        The median time step, s (NaN if the time column is unusable).
    checks : dict[str, str]
        Each check and what happened to it (``"ok"``, ``"N violations"``, ``"skipped: ..."``).
    notes : list[str]
        What was not checked and why.
    peak_ratio : dict[str, float]
        Largest |value| / limit per quantity (``velocity`` etc., from the given columns and the
        differences together), over all joints.
    path_max_deviation : float | None
        Largest distance of an on-path TCP sample from the path, m (None without a path).
    path_worst_visit : float | None
        Largest distance of a waypoint from the TCP polyline, m (None without a path).
    min_clearance : float | None
        Smallest signed distance robot-scene over the trajectory, m (None without a scene).
    robot : str
    source : str
    """

    safe: bool
    violations: list[Violation]
    n_samples: int
    duration: float
    step: float
    checks: dict[str, str] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    peak_ratio: dict[str, float] = field(default_factory=dict)
    path_max_deviation: float | None = None
    path_worst_visit: float | None = None
    min_clearance: float | None = None
    robot: str = ""
    source: str = ""

    def summary(self, count: int = SUMMARY_COUNT, revolute: Sequence[bool] | None = None) -> str:
        """A short text report naming the first ``count`` violations (deg and mm for joints)."""
        head = "SAFE" if self.safe else "UNSAFE"
        rate = f" at {1.0 / self.step:.6g} Hz" if np.isfinite(self.step) and self.step > 0 else ""
        lines = [
            f"{head}: {self.source or 'trajectory'} on robot {self.robot}: {self.n_samples} "
            f"samples, {self.duration:.6g} s{rate}"
        ]
        for name, status in self.checks.items():
            lines.append(f"  {name:12s} {status}")
        if "position" in self.peak_ratio:
            lines.append(
                f"  peak position {100.0 * self.peak_ratio['position']:.2f} % of the way "
                "from mid-range to a limit"
            )
        for key in ("velocity", "acceleration", "jerk"):
            if key in self.peak_ratio:
                lines.append(f"  peak {key} {100.0 * self.peak_ratio[key]:.2f} % of the limit")
        if self.path_max_deviation is not None:
            lines.append(
                f"  path: largest on-path deviation {self.path_max_deviation * 1e3:.4g} mm,"
                f" worst waypoint visit {self.path_worst_visit * 1e3:.4g} mm"
            )
        lines.extend(f"  note: {n}" for n in self.notes)
        if self.violations:
            shown = min(count, len(self.violations))
            lines.append(f"{len(self.violations)} violation(s); the first {shown}:")
            lines.append(
                f"  {'time [s]':>12s}  {'joint':6s} {'quantity':13s} {'method':9s} "
                f"{'value':>14s} {'limit':>14s}"
            )
            for v in self.violations[:count]:
                rev = (
                    True
                    if (revolute is None or v.joint_index is None)
                    else bool(revolute[v.joint_index])
                )
                val, lim, unit = _display(v, rev)
                lines.append(
                    f"  {v.time:12.6f}  {v.joint or '-':6s} {v.quantity:13s} {v.method:9s} "
                    f"{val:>14s} {lim:>14s} {unit}"
                )
        return "\n".join(lines)


_UNITS = {"position": 0, "velocity": 1, "acceleration": 2, "jerk": 3}


def _display(v: Violation, revolute: bool) -> tuple[str, str, str]:
    """Value, limit and unit of a violation in CLI units (deg or mm per s^k; path mm; time s)."""
    if v.quantity == "finite":
        return f"{v.value}", "-", ""
    if v.quantity in _UNITS or (v.quantity == "consistency" and v.joint_index is not None):
        k = _UNITS.get(v.quantity, 0 if v.method == "q~qd" else 1)
        scale, unit = (180.0 / math.pi, "deg") if revolute else (1e3, "mm")
        unit += "" if k == 0 else ("/s" if k == 1 else f"/s^{k}")
        return f"{v.value * scale:.6g}", f"{v.limit * scale:.6g}", unit
    if v.quantity in ("path", "collision"):
        return f"{v.value * 1e3:.6g}", f"{v.limit * 1e3:.6g}", "mm"
    if v.quantity == "time":
        return f"{v.value:.6g}", f"{v.limit:.6g}", "s"
    return f"{v.value:.6g}", f"{v.limit:.6g}", ""


# ----------------------------------------------------------------------------------- parsing
def _header(dof: int) -> list[str]:
    return (
        ["t"]
        + [f"q{i + 1}" for i in range(dof)]
        + [f"qd{i + 1}" for i in range(dof)]
        + [f"qdd{i + 1}" for i in range(dof)]
    )


def parse_trajectory_csv(
    path: str | Path, dof: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Read ``trajectory.csv`` for a robot of ``dof`` joints: (t, q, qd, qdd).

    Format: ``#`` comment lines and blank lines anywhere; the header
    ``t,q1..qN,qd1..qdN,qdd1..qddN`` (N = ``dof``); then one row of numbers per sample (s; rad or
    m; rad/s or m/s; rad/s^2 or m/s^2).  ``nan`` and ``inf`` are numbers here: the checker
    reports them as violations (the file is readable, the trajectory unsafe).

    Raises
    ------
    InputError
        Missing, oversized or non-UTF-8 file; a missing or wrong header; a row with the wrong
        number of fields or a non-numeric field (naming the line and column); fewer than 2 or
        more than :data:`MAX_SAMPLES` samples.
    """
    src = str(path)
    if not isinstance(dof, (int, np.integer)) or dof < 1:
        raise InputError(f"expected a joint count >= 1, found {dof!r}", where="dof")
    try:
        p = Path(path)
        if not p.exists():
            raise InputError("trajectory file not found", source=src)
        if not p.is_file():
            raise InputError(
                "expected a trajectory CSV file, found a directory or device", source=src
            )
        size = p.stat().st_size
        if size > MAX_TRAJECTORY_BYTES:
            raise InputError(
                f"expected a file of at most {MAX_TRAJECTORY_BYTES} bytes, found {size} bytes",
                source=src,
            )
        raw = p.read_bytes()
    except (OSError, ValueError) as exc:  # ValueError: e.g. an embedded NUL in the name
        raise InputError(f"cannot read the trajectory file: {exc}", source=src) from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputError(
            f"expected UTF-8 text, found undecodable bytes ({exc.reason})",
            source=src,
            where=raw[: exc.start].count(b"\n") + 1,
        ) from None
    if "\x00" in text:
        line = text.count("\n", 0, text.index("\x00")) + 1
        raise InputError("expected text, found a NUL byte", source=src, where=line)
    want = _header(dof)
    header_line = 0
    data_lines: list[int] = []
    rows: list[list[str]] = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        fields = [f.strip() for f in s.split(",")]
        if not header_line:
            header_line = lineno
            if fields != want:
                found = ",".join(fields[:8]) + ("..." if len(fields) > 8 else "")
                raise InputError(
                    f"expected the header {','.join(want[:4])},...,qdd{dof} "
                    f"({len(want)} columns for a robot with {dof} joints), found "
                    f"{found!r} ({len(fields)} columns)",
                    source=src,
                    where=lineno,
                )
            continue
        if len(fields) != len(want):
            raise InputError(
                f"expected {len(want)} comma-separated values, found {len(fields)}",
                source=src,
                where=lineno,
            )
        if len(rows) >= MAX_SAMPLES:
            raise InputError(
                f"expected at most {MAX_SAMPLES} samples, found more", source=src, where=lineno
            )
        rows.append(fields)
        data_lines.append(lineno)
    if not header_line:
        raise InputError(
            f"expected the header {','.join(want[:4])},...,qdd{dof}, found no "
            "header line (empty file or comments only)",
            source=src,
        )
    if len(rows) < 2:
        raise InputError(
            f"expected at least 2 samples, found {len(rows)}", source=src, where=header_line
        )
    try:
        data = np.array(rows, dtype=float)
    except ValueError:
        data = _locate_bad_number(rows, data_lines, want, src)
    return data[:, 0], data[:, 1 : 1 + dof], data[:, 1 + dof : 1 + 2 * dof], data[:, 1 + 2 * dof :]


def _locate_bad_number(
    rows: list[list[str]], lines: list[int], names: list[str], src: str
) -> np.ndarray:
    """Raise the InputError naming the first field that is not a number (the slow path)."""
    for fields, lineno in zip(rows, lines):
        for name, f in zip(names, fields):
            try:
                float(f)
            except ValueError:
                raise InputError(
                    f"expected a number in column '{name}', found {f[:40]!r}",
                    source=src,
                    where=lineno,
                ) from None
    raise InputError("expected numbers, found an unreadable value", source=src)  # unreachable


# ----------------------------------------------------------------------------------- episodes
def _episodes(
    bad: np.ndarray,
    times: np.ndarray,
    values: np.ndarray,
    limits: np.ndarray,
    quantity: str,
    method: str,
    names: Sequence[str],
    unit: Sequence[str],
    what: str,
    severity: np.ndarray | None = None,
) -> list[Violation]:
    """Violation records for the runs of consecutive True entries of ``bad`` (K, n), per column.

    ``times`` (K,) stamps each row; ``values``/``limits`` are (K, n) (limits may broadcast); the
    worst sample of a run is the largest ``severity`` (default |value| / |limit|).
    """
    out: list[Violation] = []
    limits = np.broadcast_to(limits, values.shape)
    cols = np.flatnonzero(bad.any(axis=0))
    for j in cols:
        idx = np.flatnonzero(bad[:, j])
        cut = np.flatnonzero(np.diff(idx) > 1) + 1
        starts = np.r_[idx[0], idx[cut]]
        ends = np.r_[idx[cut - 1], idx[-1]] if cut.size else np.array([idx[-1]])
        for k, (a, b) in enumerate(zip(starts, ends)):
            if k >= MAX_EPISODES:
                out.append(
                    Violation(
                        float(times[a]),
                        names[j],
                        quantity,
                        float("nan"),
                        float("nan"),
                        f"{names[j]} {quantity} ({what}): more than {MAX_EPISODES} "
                        "episodes; the rest are not listed",
                        method,
                        int(j),
                        float(times[idx[-1]]),
                    )
                )
                break
            seg = values[a : b + 1, j]
            ratio = (
                np.abs(seg) / np.maximum(np.abs(limits[a : b + 1, j]), 1e-300)
                if severity is None
                else severity[a : b + 1, j]
            )
            ratio = np.where(np.isnan(ratio), np.inf, ratio)
            w = a + int(np.argmax(ratio))
            v, lim = float(values[w, j]), float(limits[w, j])
            n = b - a + 1
            extent = (
                f"at t={times[a]:.6f} s"
                if n == 1
                else f"{n} samples from t={times[a]:.6f} s to {times[b]:.6f} s, worst at "
                f"{times[w]:.6f} s"
            )
            msg = (
                f"{names[j]} {quantity} ({what}) {v:.6g} {unit[j]} beyond the limit {lim:.6g} "
                f"{unit[j]}, {extent}"
            )
            out.append(
                Violation(
                    float(times[a]),
                    names[j],
                    quantity,
                    v,
                    lim,
                    msg,
                    method,
                    int(j),
                    float(times[b]),
                )
            )
    return out


def _units(robot: Robot, k: int) -> list[str]:
    base = ["rad" if r else "m" for r in robot.revolute]
    return [u if k == 0 else u + ("/s" if k == 1 else f"/s^{k}") for u in base]


# ----------------------------------------------------------------------------------- checks
def _as_samples(
    t: Any, q: Any, qd: Any, qdd: Any, dof: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    try:
        t = np.asarray(t, dtype=float)
        arrs = [np.asarray(a, dtype=float) for a in (q, qd, qdd)]
    except (TypeError, ValueError) as exc:
        raise InputError(f"expected numeric arrays, found {exc}", where="trajectory") from None
    if t.ndim != 1 or t.size < 2:
        raise InputError(f"expected t of shape (M,) with M >= 2, found shape {t.shape}", where="t")
    for name, a in zip(("q", "qd", "qdd"), arrs):
        if a.shape != (t.size, dof):
            raise InputError(
                f"expected {name} of shape ({t.size}, {dof}), found {a.shape}", where=name
            )
    return t, arrs[0], arrs[1], arrs[2]


def check_trajectory(
    t: Any,
    q: Any,
    qd: Any,
    qdd: Any,
    robot: Robot,
    *,
    path: Any = None,
    options: CheckOptions | None = None,
    scene: str | Path | None = None,
    source: str = "",
) -> CheckReport:
    """Check a sampled joint trajectory against a robot's limits (and a path, and a scene).

    Parameters
    ----------
    t : array_like
        (M,) sample times, s.
    q, qd, qdd : array_like
        (M, dof) positions (rad; m for a rail), velocities (rad/s; m/s), accelerations
        (rad/s^2; m/s^2), robot joint order.  Non-finite entries are violations, not errors.
    robot : Robot
        Limits and forward kinematics.
    path : SprayPath | sequence of (N, 3) arrays | (N, 3) array | None
        Waypoints (m, world frame) the TCP must follow, one array per stroke.
    options : CheckOptions | None
        Tolerances (default :class:`CheckOptions`).
    scene : str | Path | None
        A job TOML with a scene, checked for collisions if :mod:`planner.collision.scene` exists.
    source : str
        Name of the trajectory for the report.

    Returns
    -------
    CheckReport
        ``safe`` is True only when no check found a violation.

    Raises
    ------
    InputError
        Arrays of the wrong shape or not numeric, bad options or path.
    """
    if not isinstance(robot, Robot):
        raise InputError(f"expected a Robot, found {type(robot).__name__}", where="robot")
    opts = options or CheckOptions()
    for name in ("path_tol", "blend_radius", "limit_rtol"):
        v = getattr(opts, name)
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
            raise InputError(f"expected a finite number >= 0, found {v!r}", where=name)
    dof = robot.dof
    t, q, qd, qdd = _as_samples(t, q, qd, qdd, dof)
    names = list(robot.joint_names)
    rtol = opts.limit_rtol
    viol: list[Violation] = []
    checks: dict[str, str] = {}
    notes: list[str] = []
    peak: dict[str, float] = {}

    def record(key: str, found: list[Violation]) -> None:
        viol.extend(found)
        prev = checks.get(key)
        n = len(found) + (int(prev.split()[0]) if prev and prev[0].isdigit() else 0)
        checks[key] = f"{n} violation(s)" if n else "ok"

    def peak_of(key: str, values: np.ndarray, lim: np.ndarray) -> None:
        with np.errstate(invalid="ignore"):
            r = np.abs(values) / lim
        r = r[np.isfinite(r)]
        if r.size:
            peak[key] = max(peak.get(key, 0.0), float(r.max()))

    # finite values --------------------------------------------------------------------------
    finite_t = np.isfinite(t)
    fin: list[Violation] = []
    if not finite_t.all():
        k = np.flatnonzero(~finite_t)
        stamp = np.where(finite_t, t, np.nan)
        for i in k[:MAX_EPISODES]:
            prev = stamp[:i][np.isfinite(stamp[:i])]
            tt = float(prev[-1]) if prev.size else float("nan")
            fin.append(
                Violation(
                    tt,
                    None,
                    "finite",
                    float(t[i]),
                    float("nan"),
                    f"t is {t[i]} at sample {i} (after t={tt:.6f} s)",
                    "given",
                )
            )
    stamp_t = np.where(finite_t, t, np.nan)
    for col, a in (("q", q), ("qd", qd), ("qdd", qdd)):
        bad = ~np.isfinite(a)
        if bad.any():
            fin.extend(
                _episodes(
                    bad,
                    stamp_t,
                    a,
                    np.full(dof, np.nan),
                    "finite",
                    "given",
                    [f"{n}" for n in names],
                    [col] * dof,
                    f"column {col}",
                )
            )
    record("finite", fin)

    # time -----------------------------------------------------------------------------------
    step = float("nan")
    time_ok = bool(finite_t.all())
    if not time_ok:
        checks["time"] = "skipped: non-finite times"
    else:
        dt = np.diff(t)
        tv: list[Violation] = []
        nonpos = dt <= 0
        if nonpos.any():
            time_ok = False
            for i in np.flatnonzero(nonpos)[:MAX_EPISODES]:
                tv.append(
                    Violation(
                        float(t[i + 1]),
                        None,
                        "time",
                        float(dt[i]),
                        0.0,
                        f"time not increasing: t={t[i]:.9g} s then {t[i + 1]:.9g} s "
                        f"(samples {i}, {i + 1})",
                        "given",
                    )
                )
        else:
            step = float(np.median(dt))
            tol = TIME_RTOL * step
            irregular = np.abs(dt - step) > tol
            irregular[-1] = dt[-1] > step + tol  # the last step may be shorter
            for i in np.flatnonzero(irregular)[:MAX_EPISODES]:
                tv.append(
                    Violation(
                        float(t[i + 1]),
                        None,
                        "time",
                        float(dt[i]),
                        step,
                        f"time step {dt[i]:.9g} s from t={t[i]:.9g} s to "
                        f"{t[i + 1]:.9g} s, expected the uniform step {step:.9g} s",
                        "given",
                    )
                )
        record("time", tv)

    # position, velocity, acceleration on the given columns ------------------------------------
    lo, hi = robot.lower, robot.upper
    vmax, amax, jmax = robot.velocity_limit, robot.acceleration_limit, robot.jerk_limit
    with np.errstate(invalid="ignore"):
        below = q < lo - POSITION_ATOL - rtol * np.abs(lo)
        above = q > hi + POSITION_ATOL + rtol * np.abs(hi)
    lim_q = np.where(below, lo, hi)
    record(
        "position",
        _episodes(
            below | above,
            stamp_t,
            q,
            lim_q,
            "position",
            "given",
            names,
            _units(robot, 0),
            "given q",
            severity=np.abs(q - lim_q),
        ),
    )
    # peak: distance from the middle of the range over the half range (1.0 = at a limit)
    with np.errstate(invalid="ignore"):
        used = np.abs(q - 0.5 * (lo + hi)) / np.maximum(0.5 * (hi - lo), 1e-300)
    used = used[np.isfinite(used)]
    if used.size:
        peak["position"] = float(used.max())
    for key, a, lim, k, what in (
        ("velocity", qd, vmax, 1, "given qd"),
        ("acceleration", qdd, amax, 2, "given qdd"),
    ):
        with np.errstate(invalid="ignore"):
            bad = np.abs(a) > lim * (1.0 + rtol)
        record(key, _episodes(bad, stamp_t, a, lim, key, "given", names, _units(robot, k), what))
        peak_of(key, a, lim)

    # differences ------------------------------------------------------------------------------
    if not time_ok:
        checks["differences"] = "skipped: time not strictly increasing or not finite"
        checks["consistency"] = "skipped: time not strictly increasing or not finite"
    else:
        h = np.diff(t)
        hmin = float(h.min())
        qscale = 1.0 + np.nanmax(np.where(np.isfinite(q), np.abs(q), np.nan), axis=0, initial=0.0)
        noise = FD_NOISE * qscale  # (dof,)
        with np.errstate(invalid="ignore", over="ignore"):
            d1 = np.diff(q, axis=0) / h[:, None]  # at t[1:]
            dd2 = np.diff(d1, axis=0) / (t[2:] - t[:-2])[:, None]  # at t[2:]
            dd3 = np.diff(dd2, axis=0) / (t[3:] - t[:-3])[:, None]  # at t[3:]
            a_fd, j_fd = 2.0 * dd2, 6.0 * dd3
            a_qd = np.diff(qd, axis=0) / h[:, None]
            j_qdd = np.diff(qdd, axis=0) / h[:, None]
        # (quantity, values, limit, difference order, method, stamps, description)
        fd_specs = (
            ("velocity", d1, vmax, 1, "fd(q)", t[1:], "1st difference of q"),
            ("acceleration", a_fd, amax, 2, "fd(q)", t[2:], "2nd difference of q"),
            ("jerk", j_fd, jmax, 3, "fd(q)", t[3:], "3rd difference of q"),
            ("acceleration", a_qd, amax, 1, "fd(qd)", t[1:], "1st difference of qd"),
            ("jerk", j_qdd, jmax, 1, "fd(qdd)", t[1:], "1st difference of qdd"),
        )
        for key, val, lim, k, method, stamps, what in fd_specs:
            if val.shape[0] == 0:
                continue
            if method == "fd(q)":
                slack = (2.0**k) * noise / hmin**k
            else:  # a difference of a given column: that column's own noise
                col = qd if method == "fd(qd)" else qdd
                cs = 1.0 + np.nanmax(
                    np.where(np.isfinite(col), np.abs(col), np.nan), axis=0, initial=0.0
                )
                slack = 2.0 * FD_NOISE * cs / hmin
            with np.errstate(invalid="ignore"):
                bad = np.abs(val) > lim * (1.0 + rtol) + slack
            record(
                key,
                _episodes(
                    bad, stamps, val, lim, key, method, names, _units(robot, _UNITS[key]), what
                ),
            )
            peak_of(key, val, lim)
        if t.size < 4:
            notes.append("fewer than 4 samples: the jerk from 3rd differences of q is not checked")
        checks["differences"] = "done (fd of q, qd, qdd)"

        # consistency: trapezoid rule error bounds from the jerk limit (module docstring)
        with np.errstate(invalid="ignore", over="ignore"):
            c1 = np.diff(q, axis=0) - 0.5 * h[:, None] * (qd[1:] + qd[:-1])
            c2 = np.diff(qd, axis=0) - 0.5 * h[:, None] * (qdd[1:] + qdd[:-1])
            qds = 1.0 + np.nanmax(
                np.where(np.isfinite(qd), np.abs(qd), np.nan), axis=0, initial=0.0
            )
            qdds = 1.0 + np.nanmax(
                np.where(np.isfinite(qdd), np.abs(qdd), np.nan), axis=0, initial=0.0
            )
            tol1 = (
                CONSISTENCY_MARGIN * h[:, None] ** 3 * jmax / 12.0
                + 2.0 * noise
                + h[:, None] * FD_NOISE * qds
                + CONSISTENCY_ATOL
            )
            tol2 = (
                CONSISTENCY_MARGIN * h[:, None] ** 2 * jmax / 4.0
                + 2.0 * FD_NOISE * qds
                + h[:, None] * FD_NOISE * qdds
                + CONSISTENCY_ATOL
            )
            # the bounds assume the jerk limit: where the given qdd already shows a jerk beyond
            # it on any joint (reported above; the trajectory is unsafe there anyway), they do
            # not hold, so those intervals and their neighbours are not judged here on any joint
            # (a time-law switch steps every joint's qdd, most of them by less than h j_max)
            jerky = (np.abs(j_qdd) > jmax * (1.0 + rtol)).any(axis=1)
            jerky[1:] |= jerky[:-1].copy()
            jerky[:-1] |= jerky[1:].copy()
            jerky = np.broadcast_to(jerky[:, None], c1.shape)
            bad1 = (np.abs(c1) > tol1) & ~jerky
            bad2 = (np.abs(c2) > tol2) & ~jerky
        if jerky.any():
            notes.append(
                f"consistency not judged on {int(jerky.any(axis=1).sum())} interval(s) "
                "where the given qdd exceeds the jerk limit (its bounds assume it)"
            )
        # beyond a bound: the columns disagree, or the motion between the samples has a jerk
        # above the limit (the bounds are exact for motions within it)
        cons = _episodes(
            bad1,
            t[1:],
            c1,
            tol1,
            "consistency",
            "q~qd",
            names,
            _units(robot, 0),
            "change of q minus the trapezoid integral of qd; q and qd disagree or "
            "the jerk limit is exceeded between the samples",
        )
        cons += _episodes(
            bad2,
            t[1:],
            c2,
            tol2,
            "consistency",
            "qd~qdd",
            names,
            _units(robot, 1),
            "change of qd minus the trapezoid integral of qdd; qd and qdd disagree "
            "or the jerk limit is exceeded between the samples",
        )
        record("consistency", cons)

    # path -------------------------------------------------------------------------------------
    path_dev = path_visit = None
    strokes = _path_strokes(path)
    if strokes is None:
        checks["path"] = "not given"
    else:
        ok_rows = np.isfinite(q).all(axis=1) & finite_t
        if not ok_rows.all():
            notes.append("samples with non-finite values are left out of the path check")
        if ok_rows.sum() < 2:
            checks["path"] = "skipped: fewer than 2 finite samples"
        else:
            p = robot.fk(q[ok_rows])[:, :3, 3]
            found, path_dev, path_visit = _check_path(t[ok_rows], p, strokes, opts)
            record("path", found)

    # scene ------------------------------------------------------------------------------------
    clearance = None
    if scene is None:
        checks["scene"] = "not given"
    elif not (
        time_ok and np.isfinite(q).all() and np.isfinite(qd).all() and np.isfinite(qdd).all()
    ):
        checks["scene"] = "NOT CHECKED"
        notes.append(
            "collisions were NOT checked: the time column or joint values are unusable "
            "(see the violations above)"
        )
    else:
        found, note, clearance = _check_scene(robot, t, q, qd, qdd, scene)
        if note:
            notes.append(note)
            checks["scene"] = "NOT CHECKED"
        else:
            record("scene", found)
            checks["scene"] += (
                " (no obstacles in the scene)"
                if clearance == math.inf
                else f" (min clearance {clearance * 1e3:.4g} mm)"
            )

    viol.sort(
        key=lambda v: (
            v.time if np.isfinite(v.time) else -np.inf,
            v.quantity,
            v.joint_index if v.joint_index is not None else -1,
        )
    )
    duration = float(t[-1] - t[0]) if time_ok or np.isfinite(t[[0, -1]]).all() else float("nan")
    return CheckReport(
        safe=not viol,
        violations=viol,
        n_samples=int(t.size),
        duration=duration,
        step=step,
        checks=checks,
        notes=notes,
        peak_ratio=peak,
        path_max_deviation=path_dev,
        path_worst_visit=path_visit,
        min_clearance=clearance,
        robot=robot.name,
        source=source,
    )


# ----------------------------------------------------------------------------------- path
def _path_strokes(path: Any) -> list[np.ndarray] | None:
    """Waypoint arrays (N, 3) per stroke, consecutive duplicates removed, or None."""
    if path is None:
        return None
    if hasattr(path, "strokes"):
        raw = [s.points for s in path.strokes]
    elif isinstance(path, np.ndarray) and path.ndim == 2:
        raw = [path]
    else:
        raw = list(path)
    out = []
    for i, pts in enumerate(raw):
        try:
            a = np.asarray(pts, dtype=float)
        except (TypeError, ValueError):
            raise InputError("expected (N, 3) waypoint arrays", where=f"path stroke {i}") from None
        if a.ndim != 2 or a.shape[1] != 3 or a.shape[0] < 1 or not np.isfinite(a).all():
            raise InputError(
                f"expected a finite (N, 3) waypoint array, found shape {a.shape}",
                where=f"path stroke {i}",
            )
        keep = np.r_[True, np.linalg.norm(np.diff(a, axis=0), axis=1) > 1e-9]
        out.append(a[keep])
    if not out:
        raise InputError("expected at least one stroke", where="path")
    return out


def _seg_dist(x: np.ndarray, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance from points x to segments a-b (rows broadcast) and the segment parameter."""
    ab = b - a
    L2 = np.einsum("...i,...i->...", ab, ab)
    u = np.einsum("...i,...i->...", x - a, ab) / np.where(L2 > 0, L2, 1.0)
    u = np.clip(np.where(L2 > 0, u, 0.0), 0.0, 1.0)
    d = np.linalg.norm(x - (a + u[..., None] * ab), axis=-1)
    return d, u


def _exempt_corners(w: np.ndarray, opts: CheckOptions) -> tuple[np.ndarray, np.ndarray]:
    """Waypoints a blend may cut by more than path_tol, and their tangent lengths (m)."""
    n = w.shape[0]
    exempt = np.zeros(n, dtype=bool)
    zone = np.zeros(n)
    if n < 3 or opts.blend_radius <= 0:
        return exempt, zone
    seg = np.diff(w, axis=0)
    L = np.linalg.norm(seg, axis=1)
    e = seg / L[:, None]
    cos = np.clip(np.einsum("ij,ij->i", e[:-1], e[1:]), -1.0, 1.0)
    theta = np.arccos(cos)  # turn angle at interior waypoints 1..n-2
    half = 0.5 * theta
    with np.errstate(divide="ignore"):
        cut = opts.blend_radius * (1.0 / np.maximum(np.cos(half), 1e-12) - 1.0)
        tangent = np.minimum(
            opts.blend_radius * np.tan(np.minimum(half, 1.5)), 0.5 * np.minimum(L[:-1], L[1:])
        )
    ex = cut > opts.path_tol
    exempt[1:-1] = ex
    zone[1:-1] = np.where(ex, tangent + opts.path_tol, 0.0)
    return exempt, zone


def _check_path(
    t: np.ndarray, p: np.ndarray, strokes: list[np.ndarray], opts: CheckOptions
) -> tuple[list[Violation], float, float]:
    """Waypoint visits in order and on-path deviation (see the module docstring's path rule)."""
    from scipy.spatial import cKDTree

    tol = opts.path_tol
    seg_a, seg_b = p[:-1], p[1:]
    seg_len = np.linalg.norm(seg_b - seg_a, axis=1)
    radius = tol + 0.5 * min(float(seg_len.max()), MAX_SEARCH_SEGMENT) + 1e-12
    tree = cKDTree(p)
    out: list[Violation] = []
    k_prev, u_prev = 0, 0.0
    worst_visit, worst_dev = 0.0, 0.0
    n_seg = seg_a.shape[0]
    for si, w in enumerate(strokes):
        exempt, zone = _exempt_corners(w, opts)
        visit_t = np.full(w.shape[0], np.nan)
        missed: list[int] = []
        cand_lists = tree.query_ball_point(w, radius)
        for i, pt in enumerate(w):
            if exempt[i]:
                continue
            c = np.asarray(cand_lists[i], dtype=int)
            segs = np.unique(np.r_[c - 1, c])
            segs = segs[(segs >= k_prev) & (segs < n_seg)]
            hit = None
            if segs.size:
                d, u = _seg_dist(pt, seg_a[segs], seg_b[segs])
                later = (segs > k_prev) | (u >= u_prev - 1e-12)
                ok = np.flatnonzero((d <= tol) & later)
                if ok.size:
                    m = ok[0]
                    # the best point of the first close pass: follow it while it gets closer
                    run = ok[(ok - m) == np.arange(ok.size)] if ok.size > 1 else ok
                    m = run[int(np.argmin(d[run]))]
                    hit = (int(segs[m]), float(u[m]), float(d[m]))
            if hit is None:
                missed.append(i)
                continue
            k_prev, u_prev, d = hit
            worst_visit = max(worst_visit, d)
            visit_t[i] = t[k_prev] + u_prev * (t[k_prev + 1] - t[k_prev])
        if missed:
            out.extend(_missed_waypoints(si, w, np.asarray(missed), tree, t, tol))
            d_near, _ = tree.query(w[missed])
            worst_visit = max(worst_visit, float(np.max(d_near)))
        # on-path samples: between the stroke's first and last visit
        vt = visit_t[np.isfinite(visit_t)]
        if vt.size < 2:
            continue
        on = (t >= vt[0]) & (t <= vt[-1])
        if not on.any():
            continue
        dist = _polyline_distance(p[on], w)
        if exempt.any():
            dc = (
                np.linalg.norm(p[on][:, None, :] - w[exempt][None, :, :], axis=2)
                if exempt.sum() * on.sum() <= 5_000_000
                else None
            )
            if dc is not None:
                near = (dc <= zone[exempt][None, :]).any(axis=1)
            else:
                ctree = cKDTree(w[exempt])
                near = np.zeros(on.sum(), dtype=bool)
                for j, lst in enumerate(ctree.query_ball_point(p[on], float(zone.max()))):
                    near[j] = any(
                        np.linalg.norm(p[on][j] - w[exempt][c]) <= zone[exempt][c] for c in lst
                    )
            dist = np.where(near, 0.0, dist)
        worst_dev = max(worst_dev, float(dist.max()))
        bad = dist > tol
        if bad.any():
            tt = t[on]
            out.extend(
                _episodes(
                    bad[:, None],
                    tt,
                    dist[:, None],
                    np.array([tol]),
                    "path",
                    "deviation",
                    [f"stroke {si + 1}"],
                    ["m"],
                    "TCP distance from the waypoint polyline",
                )
            )
    for k, v in enumerate(out):  # path records carry no joint
        if v.method == "deviation":
            out[k] = Violation(
                v.time, None, v.quantity, v.value, v.limit, v.message, v.method, None, v.t_end
            )
    return out, worst_dev, worst_visit


def _missed_waypoints(
    si: int, w: np.ndarray, missed: np.ndarray, tree: Any, t: np.ndarray, tol: float
) -> list[Violation]:
    """One record per run of consecutive waypoints of stroke ``si`` that were not visited."""
    d, k = tree.query(w[missed])
    cut = np.flatnonzero(np.diff(missed) > 1) + 1
    out = []
    for run in np.split(np.arange(missed.size), cut):
        worst = run[int(np.argmax(d[run]))]
        a, b = int(missed[run[0]]), int(missed[run[-1]])
        which = f"waypoint {a + 1}" if a == b else f"waypoints {a + 1}..{b + 1}"
        out.append(
            Violation(
                float(t[k[run[0]]]),
                None,
                "path",
                float(d[worst]),
                tol,
                f"stroke {si + 1} {which} (of {w.shape[0]}) not visited in order within "
                f"{tol * 1e3:.4g} mm; waypoint {int(missed[worst]) + 1} at "
                f"{np.array2string(w[missed[worst]] * 1e3, precision=3)} mm is {d[worst] * 1e3:.4g} mm "
                f"from the nearest TCP sample (t={t[k[worst]]:.6f} s)",
                "waypoint",
                None,
                float(t[k[run[-1]]]),
            )
        )
    return out


def _polyline_distance(x: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Distance (m) from points x (K, 3) to the polyline through w (N, 3).

    Candidates: the segments next to the 8 nearest vertices of the polyline densified to
    0.5 mm (assumption: exact when the curvature radius of the waypoints is >> 0.5 mm).
    """
    from scipy.spatial import cKDTree

    if w.shape[0] == 1:
        return np.linalg.norm(x - w[0], axis=1)
    seg = np.diff(w, axis=0)
    L = np.linalg.norm(seg, axis=1)
    n_sub = np.maximum(np.ceil(L / 5e-4).astype(int), 1)
    owner = np.repeat(np.arange(L.size), n_sub)
    frac = np.concatenate([np.arange(n) / n for n in n_sub]) if n_sub.sum() < 2_000_000 else None
    if frac is None:
        raise InputError(
            f"expected a path of at most 1 km of polyline, found {L.sum():.4g} m", where="path"
        )
    verts = w[owner] + frac[:, None] * seg[owner]
    verts = np.vstack([verts, w[-1]])
    owner = np.r_[owner, L.size - 1]
    k = min(8, verts.shape[0])
    _, idx = cKDTree(verts).query(x, k=k)
    idx = idx.reshape(x.shape[0], k)
    cand = np.concatenate(
        [owner[idx], np.maximum(owner[idx] - 1, 0), np.minimum(owner[idx] + 1, L.size - 1)], axis=1
    )
    d, _ = _seg_dist(x[:, None, :], w[cand], w[cand + 1])
    return d.min(axis=1)


# ----------------------------------------------------------------------------------- scene
def _check_scene(
    robot: Robot, t: np.ndarray, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, scene: str | Path
) -> tuple[list[Violation], str | None, float | None]:
    """Collisions with a job's ``[scene]`` through :mod:`planner.collision.scene`, if it is installed.

    Uses ``scene_from_job(path, robot)``, ``Scene(robot, obstacles)`` and ``validate(robot, t, q,
    scene, qd=, qdd=)`` (every sample, plus its motion bound between samples).  Returns
    (violations, note, min clearance m); the note says why nothing was checked.
    """
    import importlib

    try:
        found = Path(scene).is_file()
    except (OSError, ValueError) as exc:  # e.g. a NUL in the name
        raise InputError(f"cannot read the scene job file: {exc}", source=str(scene)) from None
    if not found:
        raise InputError("scene job file not found", source=str(scene))
    try:
        collision = importlib.import_module("planner.io.scene")
    except ImportError:
        return (
            [],
            (
                f"collisions with the scene {scene} were NOT checked: planner.collision.scene is "
                "not available in this installation"
            ),
            None,
        )
    if not all(hasattr(collision, n) for n in ("scene_from_job", "Scene", "validate")):
        return (
            [],
            (
                f"collisions with the scene {scene} were NOT checked: planner.collision.scene has "
                "no scene_from_job / Scene / validate"
            ),
            None,
        )
    obstacles = collision.scene_from_job(scene, robot)
    if not obstacles:
        return [], None, math.inf  # nothing to hit
    val = collision.validate(robot, t, q, collision.Scene(robot, obstacles), qd=qd, qdd=qdd)
    out: list[Violation] = []
    c = val.collision
    if c is not None:
        out.append(
            Violation(
                float(c.time),
                None,
                "collision",
                -float(c.depth),
                0.0,
                f"collision {c.pair[0]} - {c.pair[1]} at t={c.time:.6f} s, depth "
                f"{c.depth * 1e3:.4g} mm",
                "scene",
            )
        )
    for a, b in val.uncertified:
        out.append(
            Violation(
                float(a),
                None,
                "collision",
                float("nan"),
                0.0,
                f"clearance not certified from t={a:.6f} s to {b:.6f} s (the motion "
                "bound could not exclude a contact between the samples)",
                "scene",
                None,
                float(b),
            )
        )
    if not out and not val.collision_free:
        out.append(
            Violation(
                float(val.closest_time),
                None,
                "collision",
                float(val.min_clearance),
                0.0,
                f"not collision free (closest {val.closest_pair} at t={val.closest_time:.6f} s)",
                "scene",
            )
        )
    return out, None, float(val.min_clearance)


# ----------------------------------------------------------------------------------- files
def check_file(
    traj_path: str | Path,
    robot: Robot | str | Path,
    path_csv: str | Path | None = None,
    *,
    scene: str | Path | None = None,
    options: CheckOptions | None = None,
) -> CheckReport:
    """Check a ``trajectory.csv`` file (see :func:`check_trajectory`).

    Parameters
    ----------
    traj_path
        The trajectory file (s, rad, m).
    robot
        A Robot, or a bundled name / robot TOML path (loaded with :func:`robots.load`).
    path_csv
        Waypoint CSV (mm) the TCP must follow, or None.
    scene
        Job TOML with a scene, or None.
    options
        Tolerances.

    Raises
    ------
    InputError
        Unreadable or malformed files (see :func:`parse_trajectory_csv`).
    """
    if not isinstance(robot, Robot):
        import robots

        robot = robots.load(robot)
    t, q, qd, qdd = parse_trajectory_csv(traj_path, robot.dof)
    spray = None
    if path_csv is not None:
        # the product's validated waypoint reader: the format is the product's; the geometry
        # computed from it here is the checker's own
        from planner.path.waypoints import read_waypoints_csv

        spray = read_waypoints_csv(path_csv)
    return check_trajectory(
        t, q, qd, qdd, robot, path=spray, options=options, scene=scene, source=str(traj_path)
    )


def main_check(args: Any) -> int:
    """``cli.py check``: print the report; 0 when safe, 1 when unsafe (InputError -> cli's 2)."""
    import robots

    robot = robots.load(args.robot)
    report = check_file(
        args.trajectory, robot, getattr(args, "path", None), scene=getattr(args, "scene", None)
    )
    print(report.summary(revolute=list(robot.revolute)))
    return 0 if report.safe else 1
