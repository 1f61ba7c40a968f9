"""Property tests (hypothesis, bounded): IK round trip, planner output passes the checker,
malformed files give exit code 2 with a message, the readers never crash.

Every test is bounded by ``max_examples`` and runs without a deadline; the file takes well under
a minute.  The input generators are those of ``tests/fuzz_readers.py`` (``make fuzz``).
"""

from __future__ import annotations

import json
import math
import string
from pathlib import Path

import numpy as np
import pytest
import tomllib
from hypothesis import HealthCheck, assume, given, note, settings
from hypothesis import strategies as st

import cli
import robots
from planner.check import check_trajectory
from planner.io.trajio import trajectory_text
from planner.path import SprayPath, make_stroke, patterns, write_waypoints_csv
from planner.pipeline import PlanOptions, plan
from robots.transforms import rotation_angle_between
from tests.fuzz_readers import (
    JOBS,
    ROBOTS,
    TRAJECTORY,
    WAYPOINTS_PLAIN,
    any_input,
    dump_toml,
    run_reader,
    write_support,
)

BUNDLED = robots.bundled_names()
S2 = 1.0 / math.sqrt(2.0)
COMMON = dict(
    deadline=None,
    database=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
_ROBOTS = {name: robots.load(name) for name in BUNDLED}


# ----------------------------------------------------------------------------------- IK
def _angle_diff(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs(np.mod(a - b + np.pi, 2 * np.pi) - np.pi)


@pytest.mark.parametrize("name", BUNDLED)
@settings(max_examples=40, **COMMON)
@given(
    frac=st.lists(
        st.lists(st.floats(1e-6, 1 - 1e-6), min_size=7, max_size=7), min_size=1, max_size=8
    )
)
def test_ik_round_trip(name, frac):
    robot = _ROBOTS[name]
    f = np.asarray(frac)[:, : robot.dof]
    q = robot.lower + f * (robot.upper - robot.lower)
    T = robot.fk(q)
    sols = robot.ik_all(T, robot.redundancy_of(q))
    valid = ~np.isnan(sols).any(axis=-1)
    # every solution reproduces the pose
    Tf = robot.fk(sols[valid])
    Tref = np.broadcast_to(T[:, None], sols.shape[:2] + (4, 4))[valid]
    assert np.abs(Tf[:, :3, 3] - Tref[:, :3, 3]).max() < 1e-9
    assert rotation_angle_between(Tf[:, :3, :3], Tref[:, :3, :3]).max() < 1e-9
    # the configuration itself is the row of its own branch, except where the branch is not
    # unique (a singular configuration: the pose is then reproduced, the joints need not be)
    own = sols[np.arange(q.shape[0]), robot.branch_of(q)]
    err = np.where(robot.revolute, _angle_diff(own, q), np.abs(own - q)).max(axis=-1)
    for i in np.flatnonzero(~(err < 1e-9)):
        sigma = _fixed_redundancy_sigma_min(robot, q[i])
        note(f"q={q[i].tolist()} err={err[i]} sigma_min={sigma}")
        assert sigma < 1e-5


def _fixed_redundancy_sigma_min(robot, q: np.ndarray) -> float:
    """Smallest singular value of the TCP Jacobian restricted to motions that keep the
    redundancy (arm angle or rail) constant: zero where the IK at that redundancy is singular.

    The constraint gradient d(redundancy)/dq is taken by central differences (1e-7 rad), so the
    restriction is generic over the robot families.
    """
    J = robot.jacobian(q)
    red = robot.redundancy_of(q)
    if red is None:
        return float(np.linalg.svd(J, compute_uv=False).min())
    h = 1e-7
    g = np.array(
        [
            (robot.redundancy_of(q + h * e) - robot.redundancy_of(q - h * e)) / (2 * h)
            for e in np.eye(robot.dof)
        ]
    )
    if np.linalg.norm(g) < 1e-6:  # the redundancy is stationary: its parametrisation degenerates
        return 0.0
    _, _, vt = np.linalg.svd(g[None, :])
    null = vt[1:].T  # (dof, dof - 1): directions with d(redundancy) = 0
    return float(np.linalg.svd(J @ null, compute_uv=False).min())


# ----------------------------------------------------------------------------------- planner
@st.composite
def small_path(draw):
    """A circle (radius 0.05-0.2 m) or a line in the 45-degree panel in front of suspended7."""
    centre = np.array([-0.75, 0.0, -1.3]) + np.array(
        [draw(st.floats(-0.05, 0.05)), draw(st.floats(-0.1, 0.1)), draw(st.floats(-0.05, 0.05))]
    )
    axis = np.array([-S2, 0.0, -S2])  # spray axis (-1, 0, -1)/sqrt(2)
    a = draw(st.floats(0.0, 2 * math.pi))
    in_plane = math.cos(a) * np.array([0.0, 1.0, 0.0]) + math.sin(a) * np.array([S2, 0.0, -S2])
    speed = draw(st.floats(0.1, 0.3))
    if draw(st.booleans()):
        r = draw(st.floats(0.05, 0.2))
        return patterns.circle(
            start=centre - r * in_plane,
            radius=r,
            center_dir=in_plane,
            normal=-axis,
            axis=axis,
            speed=speed,
        )
    half = draw(st.floats(0.05, 0.2))
    return SprayPath(
        (make_stroke([centre - half * in_plane, centre + half * in_plane], axis, speed=speed),),
        name="line",
    )


PLANNED = {"feasible": 0, "infeasible": 0}


@settings(max_examples=10, **COMMON)
@given(spray=small_path(), method=st.sampled_from(["qp", "fixed"]))
def test_every_feasible_plan_passes_check(spray, method):
    from planner.redundancy import RedundancyOptions

    robot = _ROBOTS["suspended7"]
    result = plan(spray, robot, PlanOptions(redundancy=RedundancyOptions(method=method)))
    PLANNED["feasible" if result.feasible else "infeasible"] += 1
    assume(result.feasible)
    rep = check_trajectory(result.t, result.q, result.qd, result.qdd, robot, path=spray)
    assert rep.safe, rep.summary()
    assert rep.path_max_deviation < 0.05e-3  # the planner reports ~1e-6 mm; the polyline
    # through 2 mm chords of a >= 50 mm circle is within 0.01 mm of it


def test_planner_respects_the_jerk_limit():
    from planner.redundancy import RedundancyOptions

    robot = _ROBOTS["suspended7"]
    # found by test_every_feasible_plan_passes_check: a 0.21 m line at 0.25 m/s, fixed psi
    spray = SprayPath(
        (
            make_stroke(
                [[-0.82437623, -0.06753779, -1.22562377], [-0.67562377, 0.06753779, -1.37437623]],
                [-S2, 0.0, -S2],
                speed=0.25,
            ),
        ),
        name="line",
    )
    # with psi fixed the line dips to 89 % of its speed (q1 velocity): asked for less than the
    # default 95 % here, where the jerk limit is what is tested
    opts = PlanOptions(redundancy=RedundancyOptions(method="fixed"), min_speed_ratio=0.8)
    result = plan(spray, robot, opts)
    assert result.feasible
    rep = check_trajectory(result.t, result.q, result.qd, result.qdd, robot, path=spray)
    assert rep.safe, rep.summary()


def test_planned_file_round_trip_through_cli(tmp_path, capsys):
    robot = _ROBOTS["suspended7"]
    spray = patterns.circle(start=(-0.75, -0.08, -1.3), radius=0.08, speed=0.25)
    result = plan(spray, robot, PlanOptions())
    assert result.feasible
    (tmp_path / "t.csv").write_text(
        trajectory_text(result.t, result.q, result.qd, result.qdd, robot.name)
    )
    write_waypoints_csv(tmp_path / "p.csv", spray)
    assert (
        cli.main(
            [
                "check",
                str(tmp_path / "t.csv"),
                "--robot",
                "suspended7",
                "--path",
                str(tmp_path / "p.csv"),
            ]
        )
        == 0
    )


@st.composite
def sine_trajectory(draw, robot_name: str):
    """Per joint c + A sin(w t + phi) with every derivative's peak at `share` of its limit."""
    robot = _ROBOTS[robot_name]
    n = robot.dof
    share = draw(st.lists(st.floats(0.05, 0.999), min_size=n, max_size=n))
    w = np.asarray(draw(st.lists(st.floats(0.5, 20.0), min_size=n, max_size=n)))
    phi = np.asarray(draw(st.lists(st.floats(0, 2 * math.pi), min_size=n, max_size=n)))
    # the largest amplitude whose velocity, acceleration and jerk peaks are within the limits
    A = np.min(
        [
            robot.velocity_limit / w,
            robot.acceleration_limit / w**2,
            robot.jerk_limit / w**3,
            0.45 * (robot.upper - robot.lower),
        ],
        axis=0,
    )
    A = A * np.asarray(share)
    c = 0.5 * (robot.lower + robot.upper)
    t = np.arange(draw(st.integers(4, 400))) * 0.004
    ph = w * t[:, None] + phi
    return robot, t, c + A * np.sin(ph), A * w * np.cos(ph), -A * w**2 * np.sin(ph), A, w


@pytest.mark.parametrize("name", ["suspended7", "puma-rail"])
@settings(max_examples=25, **COMMON)
@given(data=st.data())
def test_trajectories_within_limits_are_safe_and_beyond_are_not(name, data):
    robot, t, q, qd, qdd, _, _ = data.draw(sine_trajectory(name))
    rep = check_trajectory(t, q, qd, qdd, robot)
    assert rep.safe, rep.summary()  # no false alarm at up to 99.9 % of every limit
    # one joint made 2 % too fast: a sine whose velocity peak (at t = 0) is 1.02 x its limit
    # while its acceleration and jerk peaks stay below theirs
    vmax, amax, jmax = robot.velocity_limit, robot.acceleration_limit, robot.jerk_limit
    w_lo = 1.02 * vmax / (0.45 * (robot.upper - robot.lower))  # the amplitude fits the range
    w_hi = np.minimum(amax / vmax, np.sqrt(jmax / vmax)) / 1.05
    ok = np.flatnonzero(w_lo < w_hi)
    assert ok.size
    j = int(data.draw(st.sampled_from(ok.tolist())))
    wj = data.draw(st.floats(float(w_lo[j]), float(w_hi[j])))
    Aj = 1.02 * vmax[j] / wj
    c = 0.5 * (robot.lower[j] + robot.upper[j])
    q2, qd2, qdd2 = q.copy(), qd.copy(), qdd.copy()
    q2[:, j] = c + Aj * np.sin(wj * t)
    qd2[:, j] = Aj * wj * np.cos(wj * t)
    qdd2[:, j] = -Aj * wj**2 * np.sin(wj * t)
    rep = check_trajectory(t, q2, qd2, qdd2, robot)
    assert not rep.safe
    assert {v.joint for v in rep.violations} == {robot.joint_names[j]}
    assert {v.quantity for v in rep.violations} == {"velocity"}
    assert rep.violations[0].time == 0.0


# ----------------------------------------------------------------------------------- malformed
BAD_NUMBERS = ["abc", "nan", "inf", "-inf", "1e999", "", "0x1p3", "--1", "1.2.3", "1e300", "\x00"]


def _run(argv: list[str], capsys) -> tuple[int, str]:
    code = cli.main(argv)
    return code, capsys.readouterr().err


def _assert_input_error(
    code: int, err: str, name: str | tuple[str, ...], out: Path | None = None
) -> None:
    """Exit 2, one line naming the file, no traceback, nothing left in (or beside) OUTDIR."""
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("sprayplan: error: "), err
    names = (name,) if isinstance(name, str) else name
    assert "Traceback" not in err and any(n in err for n in names), err
    if out is not None:
        assert not out.exists() or not any(out.iterdir())
        assert not any(p.name.startswith(f".{out.name}.") for p in out.parent.iterdir())


def _write_bad(tmp_path_factory, prefix: str, name: str, data: str | bytes) -> tuple[Path, Path]:
    """A malformed file ``name`` in a fresh directory (text as UTF-8), and the OUTDIR beside it."""
    d = tmp_path_factory.mktemp(prefix)
    bad = d / name
    if isinstance(data, bytes):
        bad.write_bytes(data)
    else:
        bad.write_text(data, encoding="utf-8")
    return bad, d / "out"


@st.composite
def bad_waypoints(draw) -> str:
    """A waypoint CSV with one fault that the reader must refuse."""
    lines = WAYPOINTS_PLAIN.decode().splitlines()
    fault = draw(
        st.sampled_from(
            ["number", "count", "unknown", "missing", "axis", "single", "stroke", "speed", "empty"]
        )
    )
    row = draw(st.integers(1, len(lines) - 1))
    cells = lines[row].split(",")
    if fault == "number":
        cells[draw(st.integers(0, 5))] = draw(st.sampled_from(BAD_NUMBERS))
        lines[row] = ",".join(cells)
    elif fault == "count":
        lines[row] = (
            ",".join(cells + ["1"] * draw(st.integers(1, 3)))
            if draw(st.booleans())
            else ",".join(cells[: draw(st.integers(1, 5))])
        )
    elif fault == "unknown":
        lines[0] += "," + draw(
            st.text(string.ascii_lowercase, min_size=3, max_size=8).filter(
                lambda s: s not in ("stroke", "speed")
            )
        )
        lines[1:] = [line + ",0" for line in lines[1:]]
    elif fault == "missing":
        j = draw(st.integers(0, 5))
        lines = [",".join(c for k, c in enumerate(line.split(",")) if k != j) for line in lines]
    elif fault == "axis":
        lines[row] = ",".join(cells[:3] + ["0", "0", "0"])
    elif fault == "single":
        lines = lines[:2]
    elif fault == "stroke":
        lines[0] = "stroke," + lines[0]
        lines[1:] = [f"{draw(st.sampled_from(['1.5', 'x', '1e999']))},{line}" for line in lines[1:]]
    elif fault == "speed":
        lines[0] += ",speed"
        lines[1:] = [
            line + "," + draw(st.sampled_from(["0", "-5", "abc", "nan"])) for line in lines[1:]
        ]
    else:
        lines = [f"# {draw(st.text(string.printable, max_size=20))}".replace("\n", " ")]
    return "\n".join(lines) + "\n"


@settings(max_examples=100, **COMMON)
@given(text=bad_waypoints())
def test_malformed_waypoint_csv_exit_2(tmp_path_factory, capsys, text):
    bad, out = _write_bad(tmp_path_factory, "wp", "bad.csv", text)
    code, err = _run(
        ["plan", str(bad), "--robot", "suspended7", "--speed", "200", "-o", str(out)], capsys
    )
    _assert_input_error(code, err, "bad.csv", out)


@st.composite
def bad_trajectory(draw) -> bytes:
    """A trajectory CSV with one fault (refused by both `check` and `simulate`)."""
    lines = TRAJECTORY.decode().splitlines()
    fault = draw(st.sampled_from(["number", "count", "header", "rows", "utf8", "nul"]))
    row = draw(st.integers(2, len(lines) - 1))
    cells = lines[row].split(",")
    if fault == "number":
        cells[draw(st.integers(0, len(cells) - 1))] = draw(
            st.sampled_from(["abc", "", "0x1p3", "--1", "1.2.3", "1e", "+-2"])
        )
        lines[row] = ",".join(cells)
    elif fault == "count":
        lines[row] = ",".join(cells[: draw(st.integers(1, len(cells) - 1))])
    elif fault == "header":
        head = lines[1].split(",")
        j = draw(st.integers(0, len(head) - 1))
        if draw(st.booleans()):
            del head[j]
        else:
            head[j] = draw(st.text(string.ascii_letters, min_size=1, max_size=4))
            assume(head != lines[1].split(","))
        lines[1] = ",".join(head)
    elif fault == "rows":
        lines = lines[: draw(st.integers(0, 3))]
    elif fault == "utf8":
        return ("\n".join(lines) + "\n").encode() + b"\xff\xfe\n"
    else:
        lines[row] = lines[row][:5] + "\x00" + lines[row][5:]
    return ("\n".join(lines) + "\n").encode()


@settings(max_examples=100, **COMMON)
@given(data=bad_trajectory(), command=st.sampled_from(["check", "simulate"]))
def test_malformed_trajectory_csv_exit_2(tmp_path_factory, capsys, data, command):
    bad, out = _write_bad(tmp_path_factory, "tr", "bad_traj.csv", data)
    argv = [command, str(bad), "--robot", "suspended7"]
    argv += ["-o", str(out)] if command == "simulate" else []
    code, err = _run(argv, capsys)
    _assert_input_error(code, err, "bad_traj.csv", out if command == "simulate" else None)


JOB_FAULTS = {
    ("speed",): ["fast", -1, 0, math.nan, math.inf, True, [1]],
    ("rate",): [0, -5, 1e9, "x"],
    ("redundancy",): ["magic", 1],
    ("robot",): [5, "", "nosuch", "\x00"],
    ("pattern", "kind"): ["hexagon", 3],
    ("pattern", "radius"): [-1, "r", 1e12, math.nan],
    ("pattern", "start"): [[1, 2], ["a", 1, 2], [math.nan, 0, 0], [1e300, 0, 0], "s"],
    ("path_options", "spacing"): [0, 1e-9, "x", -3],
    ("path_options", "corner_rule"): ["round"],
    ("weights", "rate"): [-1, "w"],
    ("limits", "velocity_scale"): [2, 0, -0.5],
    ("path",): ["missing.csv", 3],
    ("pattern",): [3, "circle"],
}


@st.composite
def bad_job(draw) -> str:
    """A job TOML with one fault: a key of the wrong type or range, an unknown key, bad syntax."""
    data = tomllib.loads(JOBS[1].decode())  # the circle job
    data["path_options"] = {"spacing": 1.0}
    data["weights"] = {"rate": 0.01}
    data["limits"] = {"velocity_scale": 1.0}
    fault = draw(st.sampled_from(["value"] * 4 + ["unknown", "syntax"]))
    if fault == "value":
        path = draw(st.sampled_from(sorted(JOB_FAULTS)))
        value = draw(st.sampled_from(JOB_FAULTS[path]))
        table = data
        for k in path[:-1]:
            table = table[k]
        table[path[-1]] = value
        return dump_toml(data)
    if fault == "unknown":
        key = draw(
            st.text(string.ascii_lowercase, min_size=1, max_size=10).filter(lambda s: s not in data)
        )
        where = draw(st.sampled_from([None, "pattern", "limits", "weights", "path_options"]))
        (data if where is None else data[where])[key] = 1
        return dump_toml(data)
    text = dump_toml(data)
    cut = draw(st.sampled_from(["[pattern", "= [", "radius =", '"kind" = "circle"\n"kind"']))
    if cut == '"kind" = "circle"\n"kind"':
        return text.replace('"kind" = "circle"', '"kind" = "circle"\n"kind" = "rectangle"')
    i = text.find(cut.split()[0])
    return text[: i + len(cut)] + "\n" + text[i + len(cut) + 3 :] + "\n[broken\n"


@settings(max_examples=100, **COMMON)
@given(text=bad_job())
def test_malformed_job_toml_exit_2(tmp_path_factory, capsys, text):
    bad, out = _write_bad(tmp_path_factory, "job", "bad_job.toml", text)
    code, err = _run(["plan", str(bad), "-o", str(out)], capsys)
    _assert_input_error(code, err, ("bad_job.toml", "missing.csv"), out)


MINI_SRS = {
    "kind": "srs",
    "l_bs": 0.4,
    "l_se": 0.7,
    "l_ew": 0.5,
    "l_wt": 0.3,
    "lower": [-3.0, -2.0, -3.0, -2.0, -3.0, -2.0, -3.0],
    "upper": [3.0, 2.0, 3.0, 2.0, 3.0, 2.0, 3.0],
    "velocity": 1.5,
    "acceleration": 5.0,
    "jerk": 50.0,
    "tool": {"xyz": [0.0, 0.0, 0.1]},
    "capsule": [{"frame": 3, "p0": [0.0, 0.0, 0.0], "p1": [0.0, 0.0, 0.7], "radius": 0.07}],
    "inertia": [{"joint": 2, "mass": 10.0, "com": [0.0, 0.0, 0.3], "inertia": [0.1, 0.1, 0.01]}],
}
ROBOT_FAULTS = {
    ("l_se",): [-1, 0, "x", math.nan, math.inf, [1]],
    ("kind",): ["scara", 1],
    ("lower",): [[-1.0] * 3, ["a"] * 7, [5.0] * 7, 3.0, [math.nan] * 7],
    ("velocity",): [[0.0] * 7, -1, "fast", [1.0] * 6],
    ("jerk",): [0, [-1.0] * 7],
    ("tool",): [{"xyz": [1, 2]}, {"rpy": ["a", 0, 0]}, {"size": 1}, 3],
    ("capsule", 0, "frame"): [99, 1.5, -1, "f"],
    ("capsule", 0, "radius"): [0, -0.1],
    ("inertia", 0, "joint"): [0, 1.5, 99],
    ("inertia", 0, "mass"): [0, -3],
    ("inertia", 0, "inertia"): [[1.0, 2.0], [-1.0, 0.1, 0.1], [0.1, 5.0, 0, 0.1, 0, 0.1]],
    ("inertia",): [3, [1, 2]],
}


@st.composite
def bad_robot(draw) -> str:
    """A robot TOML with one fault."""
    data = json.loads(json.dumps(MINI_SRS))
    fault = draw(st.sampled_from(["value"] * 5 + ["unknown", "syntax"]))
    if fault == "value":
        path = draw(st.sampled_from(sorted(ROBOT_FAULTS, key=str)))
        table = data
        for k in path[:-1]:
            table = table[k]
        table[path[-1]] = draw(st.sampled_from(ROBOT_FAULTS[path]))
        return dump_toml(data)
    if fault == "unknown":
        key = draw(
            st.text(string.ascii_lowercase, min_size=1, max_size=10).filter(
                lambda s: (
                    s not in data
                    and s
                    not in (
                        "name",
                        "description",
                        "mount",
                        "rail",
                        "torque",
                        "armature",
                        "home",
                        "indicators",
                    )
                )
            )
        )
        data[key] = 1
        return dump_toml(data)
    text = dump_toml(data)
    return text.replace("[[", "[[[", 1) if draw(st.booleans()) else text + "\nl_bs = 0.5\n"


@settings(max_examples=100, **COMMON)
@given(text=bad_robot())
def test_malformed_robot_toml_exit_2(tmp_path_factory, capsys, text):
    bad, _ = _write_bad(tmp_path_factory, "rob", "bad_robot.toml", text)
    code, err = _run(["fk", "--robot", str(bad), "0", "0", "0", "0", "0", "0", "0"], capsys)
    _assert_input_error(code, err, "bad_robot.toml")


def test_valid_variants_of_the_generators_are_accepted(tmp_path, capsys):
    """The fault generators start from valid files (so a refusal is due to the fault)."""
    d = tmp_path
    write_support(d)
    (d / "ok_traj.csv").write_bytes(TRAJECTORY)
    assert cli.main(["check", str(d / "ok_traj.csv"), "--robot", "suspended7"]) == 0
    (d / "mini.toml").write_text(dump_toml(MINI_SRS))
    assert cli.main(["fk", "--robot", str(d / "mini.toml"), "0", "0", "0", "0", "0", "0", "0"]) == 0
    data = tomllib.loads(JOBS[1].decode())
    data.update(
        path_options={"spacing": 1.0}, weights={"rate": 0.01}, limits={"velocity_scale": 1.0}
    )
    (d / "job.toml").write_text(dump_toml(data))
    from planner.io.job import read_job

    assert read_job(d / "job.toml").path.strokes
    from planner.path.waypoints import read_waypoints_csv

    assert read_waypoints_csv(d / "ok.csv").strokes
    capsys.readouterr()


# ----------------------------------------------------------------------------------- readers
@settings(max_examples=600, **COMMON)
@given(case=any_input())
def test_readers_never_crash(tmp_path_factory, case):
    kind, data, ext = case
    d = tmp_path_factory.getbasetemp() / "fuzz"
    if not d.exists():
        d.mkdir()
        write_support(d)
    assert run_reader(kind, data, d, ext) in ("ok", "input_error", "other_error")


#: Inputs that crashed a reader before this issue's fixes (found by hand and by
#: tests/fuzz_readers.py); each must now be an InputError, except those in NOT_AN_ERROR (valid
#: files that crashed: they must now be read).
REGRESSIONS = [
    # csv.Error: field larger than field limit (131072)
    ("waypoints", b"x,y,z,nx,ny,nz\n" + b"1" * 200_000 + b",2,3,0,0,1\n", "csv"),
    # OverflowError: a coordinate of 1e300 mm overflowed in the resampling
    ("waypoints", b"x,y,z,nx,ny,nz\n-750,-400,-1400,0,0,-1\n1e300,-400,-1400,0,0,-1\n", "csv"),
    # RecursionError in tomllib on deeply nested arrays (job and robot files)
    ("job", b"robot = 'suspended7'\nx = " + b"[" * 100_000 + b"]" * 100_000 + b"\n", "toml"),
    ("robot", b"kind = 'srs'\nx = " + b"[" * 100_000 + b"]" * 100_000 + b"\n", "toml"),
    # ValueError: an integer of more than 4300 digits in a TOML file
    ("job", b"robot = 'suspended7'\nspeed = " + b"4" * 5000 + b"\n", "toml"),
    ("robot", b"kind = 'srs'\nl_bs = " + b"4" * 5000 + b"\n", "toml"),
    # MemoryError: a circle of radius 5e15 mm
    (
        "job",
        b"robot = 'suspended7'\nspeed = 1\n[pattern]\nkind = 'circle'\nradius = 5e15\n",
        "toml",
    ),
    # TypeError: an [[inertia]] table without 'inertia' (default with unknown length)
    ("robot", ROBOTS[0].replace(b"inertia = [1.75418, 1.75418, 0.34144]\n", b""), "toml"),
    # ValueError: a mesh with 2-D vertices broke trimesh's apply_scale
    ("mesh", b"v 0 0\nv 1 0\nv 0 1\nf 1 2 3\n", "obj"),
    # silently accepted before: a joint number 1.5, negative QP weights, NaN in a vector
    ("robot", ROBOTS[0].replace(b"joint = 1\n", b"joint = 1.5\n"), "toml"),
    (
        "job",
        b"robot = 'suspended7'\nspeed = 200\n[pattern]\nkind = 'circle'\n[weights]\nrate = -1\n",
        "toml",
    ),
    (
        "job",
        b"robot = 'suspended7'\nspeed = 200\n[pattern]\nkind = 'circle'\nstart = [nan, 0, 0]\n",
        "toml",
    ),
    # TypeError / OverflowError: an integer beyond int64 / beyond 1e308 where a number is due
    ("job", JOBS[0].replace(b"rate = 0.01", b"rate = 92233720368547758081"), "toml"),
    (
        "job",
        b"robot = 'suspended7'\nspeed = 200\n[pattern]\nkind = 'circle'\nstart = [1"
        + b"0" * 400
        + b", 0, 0]\n",
        "toml",
    ),
    ("robot", b"kind = 'srs'\nl_bs = 1" + b"0" * 400 + b"\n", "toml"),
    (
        "robot",
        ROBOTS[0].replace(b"velocity     = [1.5,", b"velocity     = [1" + b"0" * 400 + b","),
        "toml",
    ),
    # a NUL byte in a file name (ValueError from the file system layer)
    ("job", b"robot = 'suspended7'\npath = \"a\\u0000.csv\"\n", "toml"),
    ("job", b'robot = "suspended7\\u0000"\npath = "a.csv"\n', "toml"),
    (
        "urdf",
        b'<robot name="x"><link name="a"/><joint name="j" type="revolute"><parent link="a"/>'
        b'<child link="b"/></joint></robot>',
        "urdf",
    ),
]


@pytest.mark.parametrize(
    "kind,data,ext", REGRESSIONS, ids=[f"{k}-{i}" for i, (k, _, _) in enumerate(REGRESSIONS)]
)
def test_regressions_are_input_errors(tmp_path, kind, data, ext):
    write_support(tmp_path)
    want = "ok" if REGRESSIONS.index((kind, data, ext)) in NOT_AN_ERROR else "input_error"
    assert run_reader(kind, data, tmp_path, ext) == want


#: Indices of REGRESSIONS that are valid files: an [[inertia]] table without 'inertia' (zero
#: inertia by default), a QP weight of 9.2e19 (finite; it crashed as an integer beyond int64).
NOT_AN_ERROR = {7, 12}
