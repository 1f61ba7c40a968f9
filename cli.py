"""sprayplan command line: thin - parse arguments, call the library, map errors to exit codes.

Exit codes: 0 success, 1 infeasible or unsafe result, 2 bad input or usage.  No traceback
unless ``--debug``.  Units at this edge: mm, mm/s, degrees, Hz.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

from planner import EXAMPLES_DIR

EXIT_OK, EXIT_INFEASIBLE, EXIT_INPUT = 0, 1, 2
EXAMPLES = EXAMPLES_DIR


def _hidden_debug(parser: argparse.ArgumentParser) -> None:
    """``--debug`` after the sub-command too (the top-level flag is the documented one)."""
    parser.add_argument(
        "--debug", action="store_true", default=argparse.SUPPRESS, help=argparse.SUPPRESS
    )


def _args_plan(pl: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """The ``plan`` sub-command's arguments."""
    from planner.conventions import DEFAULT_RATE_HZ
    from planner.redundancy import METHODS, RedundancyOptions
    from planner.sim import CONTROLLERS
    from solvers.qp import BACKENDS

    pl.add_argument("input", nargs="?", help="waypoint CSV (x,y,z,nx,ny,nz in mm) or job TOML")
    pl.add_argument("--robot", help="bundled robot name or robot TOML path")
    pl.add_argument("--speed", type=float, help="commanded TCP spray speed, mm/s")
    pl.add_argument(
        "--redundancy",
        choices=tuple(METHODS),
        help=f"method (default {RedundancyOptions.method})",
    )
    pl.add_argument(
        "--solver",
        choices=tuple(BACKENDS),
        help=f"QP backend (default {RedundancyOptions.solver})",
    )
    pl.add_argument(
        "--rate", type=float, help=f"output sample rate, Hz (default {DEFAULT_RATE_HZ:g})"
    )
    pl.add_argument("-o", "--outdir", help="output directory")
    pl.add_argument("--force", action="store_true", help="replace the files of a non-empty OUTDIR")
    pl.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    pl.add_argument("--progress", action="store_true", help="progress bar over strokes")
    pl.add_argument(
        "--verify",
        choices=tuple(CONTROLLERS),
        help="simulate the controller on the plan right after planning (into OUTDIR/verify/); "
        "a failed verification exits 1 and keeps the plan's files",
    )
    _verdict_args(pl)
    pl.add_argument("--batch", metavar="JOBS_DIR", help="plan every *.toml job of a directory")
    pl.add_argument("--workers", type=int, default=None, help="worker processes for --batch")
    pl.add_argument("--scheduler", help="dask.distributed scheduler address for --batch")
    pl.epilog = (
        "exit codes: 0 the plan is feasible (and, with --verify, the verification passed); "
        "1 the plan is infeasible (report.json only) or the verification failed (the plan's "
        "files stay, the reasons are printed); 2 bad input or usage"
    )
    return pl


def _args_simulate(si: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """The ``simulate`` sub-command's arguments."""
    from planner.io.job import MAX_RATE_HZ
    from planner.sim import CONTROLLERS, DUAL_LOOP_RATE_HZ, MDC_RATE_HZ, PLANTS

    si.add_argument("trajectory", help="trajectory.csv written by plan")
    si.add_argument("--robot", required=True, help="bundled robot name or robot TOML path")
    si.add_argument("--controller", choices=tuple(CONTROLLERS), default="mdc")
    si.add_argument(
        "--plant",
        choices=tuple(PLANTS),
        default=None,
        help="per-axis identified plant (seed 000) or rigid body (default: axis for "
        "mdc/pid, rigid for dff)",
    )
    si.add_argument(
        "--rate",
        type=float,
        metavar="HZ",
        help=f"control rate, Hz, in (0, {MAX_RATE_HZ:g}] (default: {MDC_RATE_HZ:g} for mdc and "
        f"for pid on the axis plant, seed 000 Table 7; {DUAL_LOOP_RATE_HZ:g} for dff and for pid "
        "on the rigid plant, an assumption: seed 001 gives none)",
    )
    _verdict_args(si)
    si.add_argument("-o", "--outdir", required=True, help="output directory")
    si.add_argument("--force", action="store_true")
    si.epilog = (
        "exit codes: 0 the verification passed; 1 it failed (unstable loop, torque saturation "
        "or an error above the tolerance: the files are written, FAILED and the reasons are "
        "printed) or the closed loop diverged (nothing written); 2 bad input or usage"
    )
    return si


def _verdict_args(parser: argparse.ArgumentParser) -> None:
    """The pass criteria of a verification (``simulate``, ``plan --verify``)."""
    from planner.sim import MAX_SATURATION_PERCENT, TOLERANCE_MM

    parser.add_argument(
        "--tolerance-mm",
        type=float,
        default=TOLERANCE_MM,
        metavar="MM",
        help="the verification fails when the largest TCP error along a world axis exceeds "
        f"this, mm (default {TOLERANCE_MM:g}: seed 000 Table 8, assumed for every controller)",
    )
    parser.add_argument(
        "--max-saturation",
        type=float,
        default=MAX_SATURATION_PERCENT,
        metavar="PERCENT",
        help="the verification fails when more than this share of the samples has a joint at "
        f"its torque limit, percent (default {MAX_SATURATION_PERCENT:g}: an assumption)",
    )


def _verify_options(args: argparse.Namespace, **fields: object):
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


def _args_check(ch: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """The ``check`` sub-command's arguments."""
    ch.add_argument("trajectory")
    ch.add_argument("--robot", required=True)
    ch.add_argument("--path", help="waypoint CSV the TCP must follow (mm)")
    ch.add_argument("--scene", help="job TOML with a [scene]")
    return ch


def _args_robots(ro: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """The ``robots`` sub-command's arguments."""
    return ro


def _args_ik(ik: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """The ``ik`` sub-command's arguments."""
    ik.add_argument("--robot", required=True)
    ik.add_argument(
        "--xyz",
        type=float,
        nargs=3,
        required=True,
        metavar=("X", "Y", "Z"),
        help="TCP position, mm",
    )
    ik.add_argument(
        "--rpy",
        type=float,
        nargs=3,
        default=(0.0, 0.0, 0.0),
        metavar=("ROLL", "PITCH", "YAW"),
        help="TCP orientation, deg (URDF rpy)",
    )
    ik.add_argument(
        "--redundancy",
        type=float,
        help="arm angle (deg) or rail position (mm); required for redundant robots",
    )
    return ik


def _args_fk(fk: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """The ``fk`` sub-command's arguments."""
    fk.add_argument("--robot", required=True)
    fk.add_argument("q", type=float, nargs="+", help="joint values, deg (rail mm)")
    return fk


def _args_demo(de: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """The ``demo`` sub-command's arguments."""
    de.add_argument("-o", "--outdir", default="demo-out")
    de.add_argument("--force", action="store_true")
    return de


def _args_bench(be: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """The ``bench`` sub-command's arguments."""
    be.add_argument("--quick", action="store_true")
    be.add_argument("--cases", nargs="*")
    be.add_argument("--workers", type=int)
    be.add_argument("-o", "--outdir")
    return be


def _parser(argv: list[str] | None = None) -> argparse.ArgumentParser:
    """The argument parser; with ``argv``, only the named sub-command's arguments are built.

    Building one sub-command keeps start-up low: the plan and simulate choices come from the
    registries (redundancy methods, QP backends, controllers, plants), which import numerics.
    """
    p = argparse.ArgumentParser(prog="sprayplan", description=__doc__.splitlines()[0])
    p.add_argument("--debug", action="store_true", help="show tracebacks")
    sub = p.add_subparsers(dest="command", required=True)
    chosen = None if argv is None else next((a for a in argv if not a.startswith("-")), None)
    for name, command in SUBCOMMANDS.items():
        parser = sub.add_parser(name, help=command.help)
        if chosen is None or chosen == name:
            _hidden_debug(command.build(parser))
    return p


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    args = _parser(argv).parse_args(argv)
    from robots.errors import InfeasibleError, InputError, SprayplanError

    try:
        return SUBCOMMANDS[args.command].run(args)
    except InputError as exc:
        if args.debug:
            raise
        print(f"sprayplan: error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    except InfeasibleError as exc:
        if args.debug:
            raise
        print(f"sprayplan: infeasible: {exc}", file=sys.stderr)
        return EXIT_INFEASIBLE
    except SprayplanError as exc:
        if args.debug:
            raise
        print(f"sprayplan: error: {exc}", file=sys.stderr)
        return EXIT_INFEASIBLE
    except KeyboardInterrupt:
        print("sprayplan: interrupted; nothing was written", file=sys.stderr)
        return 130
    except Exception as exc:  # a defect of ours: say so in one line, never a half-written output
        if args.debug:
            raise
        print(
            f"sprayplan: internal error: {type(exc).__name__}: {exc} (run with --debug for the "
            "traceback; nothing was written)",
            file=sys.stderr,
        )
        return EXIT_INFEASIBLE


# ----------------------------------------------------------------------------- commands
def _cmd_plan(args) -> int:
    from planner.io.job import read_job
    from planner.io.outputs import summary, write_plan
    from planner.io.trajio import OutputDir
    from planner.path.waypoints import read_waypoints_csv
    from planner.pipeline import PlanOptions, plan
    from planner.redundancy import RedundancyOptions
    from robots.errors import InputError

    if args.batch:
        from planner.batch import plan_batch

        return plan_batch(args)
    if not args.input:
        raise InputError("give a waypoint CSV or a job TOML", where="plan")
    if not args.outdir:
        raise InputError("give an output directory with -o OUTDIR", where="plan")
    for name in ("speed", "rate"):
        v = getattr(args, name)
        if v is not None and not v > 0:
            raise InputError(f"expected a value > 0, found {v}", where=f"--{name}")
    verify = _verify_options(args, controller=args.verify) if args.verify else None
    out = OutputDir(args.outdir, force=args.force)  # refuse a non-empty OUTDIR before working
    progress = args.progress or sys.stderr.isatty()  # a progress bar on an interactive terminal
    with out:
        src = Path(args.input)
        overrides = {
            "robot": args.robot,
            "speed": args.speed,
            "redundancy": args.redundancy,
            "rate": args.rate,
            "solver": args.solver,
        }
        if src.suffix.lower() == ".toml":
            from dataclasses import replace

            job = read_job(src, overrides)
            robot, path, opts = job.robot, job.path, replace(job.options, progress=progress)
        else:
            import robots

            if not args.robot:
                raise InputError("give --robot NAME (or use a job TOML)", where="plan")
            robot = robots.load(args.robot)
            path = read_waypoints_csv(src)
            opts = PlanOptions(
                speed=None if args.speed is None else args.speed / 1000.0,
                redundancy=RedundancyOptions(
                    method=args.redundancy or "qp", solver=args.solver or "proxqp"
                ),
                rate_hz=args.rate or 250.0,
                progress=progress,
            )
        result = plan(path, robot, opts)
        write_plan(out, result, plots=not args.no_plots)
        code = EXIT_OK if result.feasible else EXIT_INFEASIBLE
        verified = _plan_verify(out, result, robot, verify) if result.feasible and verify else None
        out.commit()
    print(summary(result))
    print(f"wrote {args.outdir}/" + ("" if result.feasible else " (report.json only: infeasible)"))
    if verified is not None:
        print(verified[0])
        code = EXIT_OK if verified[1] else EXIT_INFEASIBLE
    elif args.verify:
        print("verification skipped: the plan is infeasible")
    return code


def _plan_verify(out, result, robot, options) -> tuple[str, bool]:
    """Simulate the plan into ``OUTDIR/verify/``: the console summary and whether it passed.

    A diverged closed loop is a failed verification too (the plan's files stay, no verify/).
    """
    from planner.io.tracking import verification_summary, write_tracking
    from planner.sim import simulate_references
    from robots.errors import InfeasibleError

    try:
        ver = simulate_references(
            robot,
            result.t,
            result.q,
            result.qd,
            result.qdd,
            options,
            spans=[(s.t_start, s.t_end) for s in result.strokes],
        )
    except InfeasibleError as exc:
        return f"verification FAILED: {exc}", False
    simdir = out.path("verify")
    simdir.mkdir()
    write_tracking(simdir, ver, robot)
    return verification_summary(ver), ver.passed


def _cmd_simulate(args) -> int:
    import robots
    from planner.io.job import MAX_RATE_HZ
    from planner.io.tracking import verification_summary, write_tracking
    from planner.io.trajio import OutputDir, read_trajectory
    from planner.sim import simulate_references
    from robots.errors import InputError

    if args.rate is not None and not 0.0 < args.rate <= MAX_RATE_HZ:  # NaN fails too
        raise InputError(
            f"expected a rate in (0, {MAX_RATE_HZ:g}] Hz, found {args.rate:g}", where="--rate"
        )
    opts = _verify_options(args, controller=args.controller, plant=args.plant, rate_hz=args.rate)
    robot = robots.load(args.robot)
    t, q, qd, qdd = read_trajectory(args.trajectory, robot.dof)
    from planner.io.trajio import check_uniform_time

    check_uniform_time(t, args.trajectory)
    out = OutputDir(args.outdir, force=args.force)
    with out:
        ver = simulate_references(robot, t, q, qd, qdd, opts)
        write_tracking(out.tmp, ver, robot)
        out.commit()
    print(verification_summary(ver))
    print(f"wrote {args.outdir}/")
    return EXIT_OK if ver.passed else EXIT_INFEASIBLE


def _cmd_check(args) -> int:
    from planner.check import main_check

    return main_check(args)


def _cmd_robots(args) -> int:
    import robots

    for name in robots.bundled_names():
        r = robots.load(name)
        print(f"{name:12s} {r.kind:5s} dof={r.dof} redundancy={r.redundancy or '-'}")
    return EXIT_OK


def _cmd_ik(args) -> int:
    import numpy as np

    import robots
    from robots.transforms import pose_from_xyz_rpy

    robot = robots.load(args.robot)
    T = pose_from_xyz_rpy(np.array(args.xyz) / 1000.0, np.radians(args.rpy))
    red = None
    if args.redundancy is not None:
        red = (
            np.radians(args.redundancy)
            if robot.redundancy == "arm_angle"
            else args.redundancy / 1000
        )
    sols = robot.ik(T, red)
    print(_format_solutions(robot, sols))
    return EXIT_OK if len(sols) else EXIT_INFEASIBLE


def _format_solutions(robot, sols) -> str:
    import numpy as np

    lines = []
    for row in sols:
        vals = [
            f"{np.degrees(v):8.3f}" if rev else f"{v * 1000:8.1f}mm"
            for v, rev in zip(row, robot.revolute)
        ]
        lines.append(f"  branch {int(robot.branch_of(row)):d}: " + " ".join(vals))
    return "\n".join(lines) if lines else "  no solution within the limits"


def _cmd_fk(args) -> int:
    import numpy as np

    import robots
    from robots.errors import InputError

    robot = robots.load(args.robot)
    if len(args.q) != robot.dof:
        raise InputError(f"expected {robot.dof} joint values, found {len(args.q)}", where="q")
    q = np.where(robot.revolute, np.radians(args.q), np.array(args.q) / 1000.0)
    T = robot.fk(q)
    x, y, z = T[:3, 3] * 1000
    print(f"TCP position [mm]: {x:.3f} {y:.3f} {z:.3f}")
    print("TCP rotation (columns x, y, z = spray axis):")
    for row in T[:3, :3]:
        print("  " + " ".join(f"{v:+.6f}" for v in row))
    return EXIT_OK


def _cmd_demo(args) -> int:
    """Plan the bundled example job and print, per robot, the kinematics at a sample pose."""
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
        print(_format_solutions(r, sols))
    ns = argparse.Namespace(
        input=str(EXAMPLES / "shell.toml"),
        outdir=args.outdir,
        force=args.force,
        robot=None,
        speed=None,
        redundancy=None,
        rate=None,
        solver=None,
        no_plots=False,
        progress=True,
        verify=None,
        batch=None,
        debug=args.debug,
    )
    print("\nPlanning the bundled example", ns.input)
    return _cmd_plan(ns)


def _cmd_bench(args) -> int:
    from benchmarks.suite import main_bench

    return main_bench(args)


class Subcommand(NamedTuple):
    """One sub-command: its one-line help, the builder of its arguments, the command itself."""

    help: str
    build: Callable[[argparse.ArgumentParser], argparse.ArgumentParser]
    run: Callable[[argparse.Namespace], int]


#: The sub-commands by name.
SUBCOMMANDS: dict[str, Subcommand] = {
    "plan": Subcommand("plan joint references for a spray path or job", _args_plan, _cmd_plan),
    "simulate": Subcommand(
        "simulate controllers tracking a trajectory.csv", _args_simulate, _cmd_simulate
    ),
    "check": Subcommand("independent safety check of a trajectory.csv", _args_check, _cmd_check),
    "robots": Subcommand("list the bundled robots", _args_robots, _cmd_robots),
    "ik": Subcommand("closed-form IK of a pose (mm, deg)", _args_ik, _cmd_ik),
    "fk": Subcommand("forward kinematics of a configuration (deg; rail mm)", _args_fk, _cmd_fk),
    "demo": Subcommand("plan the bundled example (motorcycle-shell raster)", _args_demo, _cmd_demo),
    "bench": Subcommand("benchmark suite", _args_bench, _cmd_bench),
}


if __name__ == "__main__":
    sys.exit(main())
