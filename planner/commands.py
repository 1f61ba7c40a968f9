"""The command glue of the small sub-commands (``robots``, ``ik``, ``fk``, the demo's kinematics).

In: the parsed command line (``argparse.Namespace``; mm and degrees at this edge).  Out: lines on
stdout and the exit code.  ``cli.py`` stays thin: it parses and maps exceptions to exit codes.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any, NoReturn

#: assumption: an argument error quoting more than this of the command line is cut (a value
#: may be a whole file pasted by mistake).
MAX_USAGE_ERROR_CHARS = 300


def cli_number(text: str) -> float:
    """argparse type of a number option: an ASCII decimal number, as in the CSV files
    (:func:`float` also takes ``5_0``, Arabic-Indic digits and a non-breaking space)."""
    from robots.textfile import excerpt, plain_number

    try:
        return plain_number(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, found {excerpt(text)}") from None


def cli_integer(text: str) -> int:
    """argparse type of a whole-number option: ASCII digits only (see :func:`cli_number`)."""
    import re

    from robots.textfile import excerpt

    if not re.fullmatch(r"[+-]?[0-9]{1,18}", text.strip(" "), re.ASCII):
        raise argparse.ArgumentTypeError(f"expected a whole number, found {excerpt(text)}")
    return int(text)


class OneLineParser(argparse.ArgumentParser):
    """argparse with a one-line usage error (``sprayplan: error: plan: ... (see ... --help)``),
    exit code 2, instead of the usage block."""

    def error(self, message: str) -> NoReturn:
        text = " ".join(message.split())
        if len(text) > MAX_USAGE_ERROR_CHARS:
            text = text[:MAX_USAGE_ERROR_CHARS] + "..."
        cmd = self.prog.split(" ", 1)[1] + ": " if " " in self.prog else ""
        self.exit(2, f"sprayplan: error: {cmd}{text} (see `{self.prog} --help`)\n")


def print_bundled_kinematics() -> None:
    """Per bundled robot: FK at a sample configuration, then every IK solution of that pose."""
    import numpy as np

    import robots

    print("Bundled robots - FK at a sample configuration, then every IK solution of that pose:")
    for name in robots.bundled_names():
        r = robots.load(name)
        q = 0.5 * (r.lower + r.upper) + 0.25 * (r.upper - r.lower) * np.sin(np.arange(r.dof) + 1.0)
        T = r.fk(q)
        sols = r.ik(T, r.redundancy_of(q))
        print(
            f"{name}: TCP at {np.array2string(T[:3, 3] * 1000, precision=1)} mm, "
            f"{len(sols)} IK solutions"
        )
        print(format_solutions(r, sols))


def main_robots(args: Any) -> int:
    """``cli.py robots``: the bundled robots, one line each."""
    import robots

    for name in robots.bundled_names():
        r = robots.load(name)
        print(
            f"{name:12s} {r.kind:5s} dof={r.dof} redundancy={r.redundancy or '-'} "
            f"ik={r.solver or '-'}"
        )
    return 0


def main_ik(args: Any) -> int:
    """``cli.py ik``: every IK solution of a pose (mm, deg) within the limits; 1 when none."""
    import numpy as np

    import robots
    from robots.errors import InputError
    from robots.transforms import pose_from_xyz_rpy

    robot = robots.load(args.robot)
    T = pose_from_xyz_rpy(np.array(args.xyz) / 1000.0, np.radians(args.rpy))
    red = None
    if args.redundancy is None and robot.redundancy is not None:
        what = "arm angle, deg" if robot.redundancy == "arm_angle" else "rail position, mm"
        raise InputError(f"robot {robot.name!r} needs --redundancy ({what})", where="--redundancy")
    if args.redundancy is not None and robot.redundancy is None:
        raise InputError(
            f"robot {robot.name!r} has no redundancy: omit --redundancy", where="--redundancy"
        )
    if args.redundancy is not None:
        red = (
            np.radians(args.redundancy)
            if robot.redundancy == "arm_angle"
            else args.redundancy / 1000
        )
    sols = robot.ik(T, red)
    print(format_solutions(robot, sols))
    return 0 if len(sols) else 1


def format_solutions(robot: Any, sols: Any) -> str:
    """IK solutions, one line each: branch, redundancy and the controller's joint values (deg;
    rail mm; ``robots.display.joint_value``)."""
    from robots.display import format_redundancy, joint_value

    lines = []
    for row in sols:
        vals = [
            f"{joint_value(robot, j, v):8.3f} deg" if rev else f"{joint_value(robot, j, v):8.1f} mm"
            for j, (v, rev) in enumerate(zip(row, robot.revolute))
        ]
        red = (
            ""
            if robot.redundancy is None
            else f" ({format_redundancy(robot, robot.redundancy_of(row))})"
        )
        lines.append(f"  branch {int(robot.branch_of(row)):d}{red}: " + " ".join(vals))
    return "\n".join(lines) if lines else "  no solution within the limits"


def main_fk(args: Any) -> int:
    """``cli.py fk``: the TCP pose (mm) of the controller's joint values (deg; rail mm)."""
    import numpy as np

    import robots
    from robots.errors import InputError

    robot = robots.load(args.robot)
    if len(args.q) != robot.dof:
        unit = "deg" if robot.rail is None else "deg, the rail last in mm"
        raise InputError(
            f"expected {robot.dof} joint values of robot {robot.name!r} ({unit}), found "
            f"{len(args.q)}",
            where="fk",
        )
    q = np.where(robot.revolute, np.radians(args.q), np.array(args.q) / 1000.0)
    T = robot.fk(robot.joint_convention.to_family(q))  # the arguments are the controller's values
    x, y, z = T[:3, 3] * 1000
    print(f"kinematics: {robot.solver}")
    print(f"TCP position [mm]: {x:.3f} {y:.3f} {z:.3f}")
    print("TCP rotation (columns x, y, z = spray axis):")
    for row in T[:3, :3]:
        print("  " + " ".join(f"{v:+.6f}" for v in row))
    return 0


def pattern_error(exc: Exception, src: Path, path: Any) -> Exception:
    """A planning InputError on a stroke of a job's ``[pattern]`` (its source is the pattern's
    name, e.g. ``rectangle``, not a file line) again, naming the job file; else ``exc``."""
    import re

    from robots.errors import InputError

    pattern_sources = {
        s.source for s in path.strokes if s.source and not re.search(r":\d+$", s.source)
    }
    if not isinstance(exc, InputError) or exc.source is not None:
        return exc
    if src.suffix.lower() != ".toml" or exc.where not in pattern_sources:
        return exc
    return InputError(exc.detail, source=str(src), where=f"[pattern] {exc.where}")


def plan_located(path: Any, robot: Any, options: Any, src: Path) -> Any:
    """``planner.pipeline.plan``, its InputError on a job's pattern stroke naming the job file
    (:func:`pattern_error`)."""
    from planner.pipeline import plan
    from robots.errors import InputError

    try:
        return plan(path, robot, options)
    except InputError as exc:
        raise pattern_error(exc, src, path) from exc


def plan_coat(src: Path, out, result, plots: bool) -> None:
    """``plan --coat``: the film on the job's workpiece into the report (and coat_map.png)."""
    from planner.io.coat_run import coat_for_plan

    coat_for_plan(out, src, result, plots=plots)


def print_coat(report: dict) -> None:
    """One line of coat statistics when the report has them (um)."""
    if "coat" not in report:
        return
    st = report["coat"]["statistics"]
    band = f", {100 * st['in_band_share']:.0f} % of the area in band" if "target_um" in st else ""
    probes = "".join(f"; {p['name']} {p['thickness_um']:.1f}" for p in report["coat"]["probes"])
    print(
        f"coat: mean {st['mean_um']:.1f} um, min {st['min_um']:.1f}, max {st['max_um']:.1f}, "
        f"CV {100 * st['cv']:.1f} %{band}{probes}"
    )


def plan_verify(out, result, robot, options, plots: bool = True) -> tuple[str, bool]:
    """Simulate the plan into ``OUTDIR/verify/``: the console summary and whether it passed
    (``plots`` False: ``plan --no-plots``, no PNG in ``verify/`` either).

    A diverged closed loop is a failed verification too (the plan's files stay, no verify/).
    """
    from planner.io.tracking import verification_summary, write_tracking
    from planner.sim import simulate_references
    from robots.errors import InfeasibleError

    spans = [(s.t_start, s.t_end) for s in result.strokes]
    try:
        ver = simulate_references(
            robot, result.t, result.q, result.qd, result.qdd, options, spans=spans
        )
    except InfeasibleError as exc:
        return f"verification FAILED: {exc}", False
    simdir = out.path("verify")
    simdir.mkdir()
    write_tracking(simdir, ver, robot, spans, plots=plots)
    return verification_summary(ver), ver.passed


def planning_args(pl: Any) -> None:
    """How ``plan`` plans: redundancy method, spin, QP backend, rate, clearance, tolerance."""
    from planner.conventions import DEFAULT_RATE_HZ
    from planner.redundancy import METHODS, RedundancyOptions
    from solvers.qp import BACKENDS

    pl.add_argument(
        "--redundancy",
        choices=tuple(METHODS),
        help=f"redundancy method (default {RedundancyOptions.method}; docs/redundancy.md)",
    )
    pl.add_argument(
        "--spin",
        metavar="free|fixed|reference|DEG",
        help="the gun's turn about its spray axis: free (a round gun; the planner picks it, "
        "the default), fixed (TCP x across the stroke), reference (TCP x near one world axis) "
        "or DEG, degrees of TCP x from the stroke direction (overrides the job's `spin`; "
        "docs/redundancy.md)",
    )
    pl.add_argument(
        "--solver",
        choices=tuple(BACKENDS),
        help=f"QP backend of the qp method (default {RedundancyOptions.solver})",
    )
    pl.add_argument(
        "--rate",
        type=cli_number,
        metavar="HZ",
        help=f"output sample rate, Hz (default {DEFAULT_RATE_HZ:g}, seed 000 Table 7; at most 10000 as in a job)",
    )
    pl.add_argument(
        "--clearance-margin",
        type=cli_number,
        metavar="MM",
        help="clearance the links and gun body keep from the job's [scene] obstacles, mm "
        "(default: the job's [scene] clearance_margin, else 20 mm, an assumption); below it the "
        "plan is refused or warned as the job's clearance_rule says (default refuse)",
    )
    pl.add_argument(
        "--path-tolerance-mm",
        type=cli_number,
        metavar="MM",
        help="largest TCP deviation from the input path on its straight parts, mm (default "
        "0.01, an assumption: the planner's TCP target; corner blends add their own)",
    )


def failure_plot_arg(parser: Any) -> None:
    """``plan --failure-plot``: an infeasible plan also draws path3d.png with its failures."""
    parser.add_argument(
        "--failure-plot",
        action="store_true",
        help="with an infeasible plan, also write path3d.png, the path with each failure "
        "marked (default: an infeasible plan writes report.json only)",
    )


def plan_overrides(args: Any) -> dict[str, Any]:
    """``plan``'s command-line values that override a job file's (None: not given; mm, mm/s as
    typed, converted by :func:`planner.io.job.read_job` and :func:`~planner.io.job.speed_options`)."""
    return {
        "robot": args.robot,
        "speed": args.speed,
        "redundancy": args.redundancy,
        "spin": args.spin,
        "rate": args.rate,
        "solver": args.solver,
        "clearance_margin": args.clearance_margin,
        "tolerance": args.path_tolerance_mm,
        "min_speed_ratio": args.min_speed_ratio,
        "corner_tolerance": args.corner_tolerance_mm,
        "corner_rule": args.corner_rule,
    }


def speed_args(parser: Any) -> None:
    """``plan``'s spray speed requirement, corner rule and corner tolerance (their defaults from
    PlanOptions)."""
    from planner.pipeline import PlanOptions

    parser.add_argument(
        "--min-speed-ratio",
        type=cli_number,
        metavar="RATIO",
        help="lowest spray speed / commanded speed on the spraying parts, in (0, 1]; below it "
        f"the plan is infeasible (default {PlanOptions.min_speed_ratio:g}, an assumption)",
    )
    parser.add_argument(
        "--corner-tolerance-mm",
        type=cli_number,
        metavar="MM",
        help="largest deviation of a corner blend sized to the robot from the input path, mm "
        f"(default {PlanOptions.corner_tolerance * 1000:g}, an assumption: like a controller "
        "zone)",
    )
    parser.add_argument(
        "--corner-rule",
        choices=("blend", "stop", "split"),
        help="at a sharp corner inside a stroke: blend (round it, sized to the robot), stop (the "
        "gun stops and goes) or split (end the stroke, gun-off turn-around outside the painted "
        f"area, as painters raster) (default: the job's [path_options], else "
        f"{PlanOptions.corner_rule})",
    )


def verdict_args(parser: Any) -> None:
    """The pass criteria of a verification (``simulate``, ``plan --verify``)."""
    from planner.sim import MAX_SATURATION_PERCENT, TOLERANCE_MM

    parser.add_argument(
        "--tolerance-mm",
        type=cli_number,
        default=TOLERANCE_MM,
        metavar="MM",
        help="the verification fails when the largest TCP error along a world axis exceeds "
        f"this, mm (default {TOLERANCE_MM:g}: seed 000 Table 8, assumed for every controller)",
    )
    parser.add_argument(
        "--max-saturation",
        type=cli_number,
        default=MAX_SATURATION_PERCENT,
        metavar="PERCENT",
        help="the verification fails when more than this share of the samples has a joint at "
        f"its torque limit, percent (default {MAX_SATURATION_PERCENT:g}: an assumption)",
    )


def verify_options(args: Any, **fields: object):
    """``VerifyOptions`` from the criteria flags and ``fields``; a bad value names its flag."""
    from planner.sim import VerifyOptions
    from robots.errors import InputError

    flags = {
        "rate_hz": "--rate",
        "tolerance_mm": "--tolerance-mm",
        "max_saturation_percent": "--max-saturation",
    }
    try:
        return VerifyOptions(
            tolerance_mm=args.tolerance_mm,
            max_saturation_percent=args.max_saturation,
            **fields,  # type: ignore[arg-type]
        )
    except InputError as exc:
        if exc.where in flags:
            raise InputError(exc.detail, where=flags[exc.where]) from None
        raise
