"""sprayplan command line: thin - parse arguments, call the library, map errors to exit codes.

Exit codes: 0 success, 1 infeasible or unsafe result, 2 bad input or usage.  No traceback
unless ``--debug``.  Units at this edge: mm, mm/s, degrees, Hz.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from planner import EXAMPLES_DIR

EXIT_OK, EXIT_INFEASIBLE, EXIT_INPUT = 0, 1, 2
EXAMPLES = EXAMPLES_DIR


def _hidden_debug(parser: argparse.ArgumentParser) -> None:
    """``--debug`` after the sub-command too (the top-level flag is the documented one)."""
    parser.add_argument(
        "--debug", action="store_true", default=argparse.SUPPRESS, help=argparse.SUPPRESS
    )


def _add_plan(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """The ``plan`` sub-command's arguments."""
    pl = sub.add_parser("plan", help="plan joint references for a spray path or job")
    pl.add_argument("input", nargs="?", help="waypoint CSV (x,y,z,nx,ny,nz in mm) or job TOML")
    pl.add_argument("--robot", help="bundled robot name or robot TOML path")
    pl.add_argument("--speed", type=float, help="commanded TCP spray speed, mm/s")
    pl.add_argument("--redundancy", choices=("qp", "relay", "fixed"), help="method (default qp)")
    pl.add_argument(
        "--solver", choices=("proxqp", "osqp", "daqp"), help="QP backend (default proxqp)"
    )
    pl.add_argument("--rate", type=float, help="output sample rate, Hz (default 250)")
    pl.add_argument("-o", "--outdir", help="output directory")
    pl.add_argument("--force", action="store_true", help="replace the files of a non-empty OUTDIR")
    pl.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    pl.add_argument("--progress", action="store_true", help="progress bar over strokes")
    pl.add_argument(
        "--verify",
        choices=("mdc", "pid", "dff"),
        help="simulate the controller on the plan right after planning",
    )
    pl.add_argument(
        "--coat",
        action="store_true",
        help="predict the film on the job's workpiece: statistics in the report, coat_map.png",
    )
    pl.add_argument("--batch", metavar="JOBS_DIR", help="plan every *.toml job of a directory")
    pl.add_argument("--workers", type=int, default=None, help="worker processes for --batch")
    pl.add_argument("--scheduler", help="dask.distributed scheduler address for --batch")
    return pl


def _add_simulate(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """The ``simulate`` sub-command's arguments."""
    si = sub.add_parser("simulate", help="simulate controllers tracking a trajectory.csv")
    si.add_argument("trajectory", help="trajectory.csv written by plan")
    si.add_argument("--robot", required=True, help="bundled robot name or robot TOML path")
    si.add_argument("--controller", choices=("mdc", "pid", "dff"), default="mdc")
    si.add_argument(
        "--plant",
        choices=("axis", "rigid"),
        default=None,
        help="per-axis identified plant (seed 000) or rigid body (default: axis for "
        "mdc/pid, rigid for dff)",
    )
    si.add_argument("-o", "--outdir", required=True, help="output directory")
    si.add_argument("--force", action="store_true")
    return si


def _add_check(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """The ``check`` sub-command's arguments."""
    ch = sub.add_parser("check", help="independent safety check of a trajectory.csv")
    ch.add_argument("trajectory")
    ch.add_argument("--robot", required=True)
    ch.add_argument("--path", help="waypoint CSV the TCP must follow (mm)")
    ch.add_argument("--scene", help="job TOML with a [scene]")
    return ch


def _add_coat(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """The ``coat`` sub-command's arguments (``coat PLANDIR`` or ``coat calibrate STRIPE.csv``)."""
    co = sub.add_parser(
        "coat",
        help="predict the film thickness of a plan (coat PLANDIR), or fit a gun to a measured "
        "stripe (coat calibrate STRIPE.csv)",
    )
    co.add_argument(
        "target",
        nargs="+",
        metavar="PLANDIR",
        help="a plan's output directory (trajectory.csv, report.json); or: calibrate STRIPE.csv",
    )
    co.add_argument("--job", help="job TOML naming the workpiece, gun, target and probes")
    co.add_argument("--workpiece", metavar="MESH", help="workpiece STL/OBJ (instead of the job's)")
    co.add_argument("--unit", choices=("mm", "m"), default="mm", help="unit of --workpiece")
    co.add_argument("--gun", help="gun TOML (calibrate: the base gun)")
    co.add_argument(
        "--from",
        dest="source",
        nargs="+",
        default=["plan"],
        metavar=("plan|tracking", "SIMDIR"),
        help="the plan's references (default) or a simulated tracking run (default SIMDIR: "
        "PLANDIR/verify)",
    )
    co.add_argument("--target", dest="band", metavar="MIN,MAX", help="film band, um")
    co.add_argument("--occlusion", action="store_true", default=None, help="ray test the part")
    co.add_argument("--robot", help="robot (default: the plan report's)")
    co.add_argument("-o", "--outdir", help="output directory (default PLANDIR/coat) or gun TOML")
    co.add_argument("--force", action="store_true", help="replace existing outputs")
    co.add_argument("--no-plots", action="store_true", help="skip coat_map.png")
    co.add_argument("--model", choices=("gaussian", "double_beta"), help="calibrate: the model")
    co.add_argument("--speed", type=float, help="calibrate: stripe stroke speed, mm/s")
    co.add_argument("--standoff", type=float, help="calibrate: stripe standoff, mm")
    return co


def _add_robots(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """The ``robots`` sub-command's arguments."""
    ro = sub.add_parser("robots", help="list the bundled robots")
    return ro


def _add_ik(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """The ``ik`` sub-command's arguments."""
    ik = sub.add_parser("ik", help="closed-form IK of a pose (mm, deg)")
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


def _add_fk(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """The ``fk`` sub-command's arguments."""
    fk = sub.add_parser("fk", help="forward kinematics of a configuration (deg; rail mm)")
    fk.add_argument("--robot", required=True)
    fk.add_argument("q", type=float, nargs="+", help="joint values, deg (rail mm)")
    return fk


def _add_demo(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """The ``demo`` sub-command's arguments."""
    de = sub.add_parser("demo", help="plan the bundled example (motorcycle-shell raster)")
    de.add_argument("-o", "--outdir", default="demo-out")
    de.add_argument("--force", action="store_true")
    return de


def _add_bench(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """The ``bench`` sub-command's arguments."""
    be = sub.add_parser("bench", help="benchmark suite")
    be.add_argument("--quick", action="store_true")
    be.add_argument("--cases", nargs="*")
    be.add_argument("--workers", type=int)
    be.add_argument("-o", "--outdir")
    return be


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="sprayplan", description=__doc__.splitlines()[0])
    p.add_argument("--debug", action="store_true", help="show tracebacks")
    sub = p.add_subparsers(dest="command", required=True)
    for add in (
        _add_plan,
        _add_simulate,
        _add_check,
        _add_coat,
        _add_robots,
        _add_ik,
        _add_fk,
        _add_demo,
        _add_bench,
    ):
        _hidden_debug(add(sub))
    return p


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    from robots.errors import InfeasibleError, InputError, SprayplanError

    try:
        return _COMMANDS[args.command](args)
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
    from planner.redundancy.methods import RedundancyOptions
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
    if getattr(args, "coat", False) and Path(args.input).suffix.lower() != ".toml":
        raise InputError("--coat needs a job TOML that names a workpiece", where="--coat")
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
        if getattr(args, "coat", False) and result.feasible:
            _plan_coat(src, out, result, plots=not args.no_plots)
        write_plan(out, result, plots=not args.no_plots)
        code = EXIT_OK if result.feasible else EXIT_INFEASIBLE
        if result.feasible and args.verify:
            from planner.sim.verify import VerifyOptions, simulate_references, write_tracking

            ver = simulate_references(
                robot,
                result.t,
                result.q,
                result.qd,
                result.qdd,
                VerifyOptions(controller=args.verify),
                spans=[(s.t_start, s.t_end) for s in result.strokes],
            )
            simdir = out.path("verify")
            simdir.mkdir()
            write_tracking(simdir, ver, robot)
        out.commit()
    print(summary(result))
    _print_coat(result.report)
    print(f"wrote {args.outdir}/" + ("" if result.feasible else " (report.json only: infeasible)"))
    return code


def _plan_coat(src: Path, out, result, plots: bool) -> None:
    """``plan --coat``: the film on the job's workpiece into the report (and coat_map.png)."""
    from planner.io.coat_run import coat_for_plan

    coat_for_plan(out, src, result, plots=plots)


def _print_coat(report: dict) -> None:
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


def _cmd_simulate(args) -> int:
    import robots
    from planner.io.trajio import OutputDir, read_trajectory
    from planner.sim.verify import VerifyOptions, simulate_references, write_tracking

    robot = robots.load(args.robot)
    t, q, qd, qdd = read_trajectory(args.trajectory, robot.dof)
    from planner.io.trajio import check_uniform_time

    check_uniform_time(t, args.trajectory)
    out = OutputDir(args.outdir, force=args.force)
    with out:
        opts = VerifyOptions(controller=args.controller, plant=args.plant)
        ver = simulate_references(robot, t, q, qd, qdd, opts)
        write_tracking(out.tmp, ver, robot)
        out.commit()
    m = ver.metrics
    print(
        json.dumps(
            {
                k: m[k]
                for k in ("max_abs_error_mm", "mean_tcp_error_mm", "max_tcp_error_mm")
                if k in m
            },
            indent=1,
        )
    )
    return EXIT_OK


def _cmd_coat(args) -> int:
    """``coat PLANDIR``: the film of a plan; ``coat calibrate STRIPE.csv``: a gun from a stripe."""
    from robots.errors import InputError

    if args.target[0] == "calibrate":
        if len(args.target) != 2:
            raise InputError("usage: coat calibrate STRIPE.csv -o GUN.toml", where="coat")
        if not args.outdir:
            raise InputError("give the gun TOML to write with -o GUN.toml", where="coat calibrate")
        from planner.io.coat_run import calibrate

        rep = calibrate(
            args.target[1],
            args.outdir,
            args.gun,
            args.model,
            args.speed,
            args.standoff,
            force=args.force,
        )
        print(json.dumps(rep, indent=1))
        print(f"wrote {args.outdir}")
        return EXIT_OK
    if len(args.target) != 1:
        raise InputError("expected one PLANDIR (or: calibrate STRIPE.csv)", where="coat")
    source = args.source
    if (
        source[0] not in ("plan", "tracking")
        or len(source) > 2
        or (source[0] == "plan" and len(source) > 1)
    ):
        raise InputError(f"expected plan or tracking SIMDIR, found {' '.join(source)}", "--from")
    import robots
    from planner.io.coat_files import coat_setup
    from planner.io.coat_run import run_coat

    plan_dir = Path(args.target[0])
    sim_dir = source[1] if len(source) == 2 else None
    default = (
        (Path(sim_dir) if sim_dir else plan_dir / "verify") if source[0] == "tracking" else plan_dir
    )
    outdir = args.outdir or str(default / "coat")
    setup = coat_setup(args.job, args.workpiece, args.unit, args.gun, args.band, args.occlusion)
    robot = robots.load(args.robot) if args.robot else None
    rep = run_coat(
        plan_dir, outdir, setup, source[0], sim_dir, robot, args.force, not args.no_plots
    )
    st = rep["statistics"]
    keys = ("mean_um", "min_um", "max_um", "std_um", "cv", "in_band_share")
    print(json.dumps({k: st[k] for k in keys if k in st}, indent=1))
    for p in rep["probes"]:
        print(f"  {p['name']}: {p['thickness_um']:.1f} um")
    print(f"wrote {outdir}/")
    return EXIT_OK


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
        coat=True,  # the film on the shell (planner/examples/shell.toml [coat])
        batch=None,
        debug=args.debug,
    )
    print("\nPlanning the bundled example", ns.input)
    return _cmd_plan(ns)


def _cmd_bench(args) -> int:
    from benchmarks.suite import main_bench

    return main_bench(args)


_COMMANDS = {
    "plan": _cmd_plan,
    "simulate": _cmd_simulate,
    "check": _cmd_check,
    "coat": _cmd_coat,
    "robots": _cmd_robots,
    "ik": _cmd_ik,
    "fk": _cmd_fk,
    "demo": _cmd_demo,
    "bench": _cmd_bench,
}


if __name__ == "__main__":
    sys.exit(main())
