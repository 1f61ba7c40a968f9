"""sprayplan command line: thin - parse arguments, call the library, map errors to exit codes.

Exit codes: 0 success, 1 infeasible or unsafe result, 2 bad input or usage, 130 / 143 interrupted
(SIGINT / SIGTERM).  No traceback unless ``--debug``.  Units at this edge: mm, mm/s, degrees, Hz.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from os import environ  # for one BLAS thread before numpy loads: small matrices, expm 60x faster
from pathlib import Path
from typing import NamedTuple

environ |= {v: environ.get(v, "1") for v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS")}
from planner import EXAMPLES_DIR  # noqa: E402
from planner.commands import OneLineParser, cli_integer, cli_number  # noqa: E402

EXIT_OK, EXIT_INFEASIBLE, EXIT_INPUT = 0, 1, 2
EXAMPLES = EXAMPLES_DIR


def _hidden_debug(parser: argparse.ArgumentParser) -> None:
    """``--debug`` after the sub-command too (the top-level flag is the documented one)."""
    parser.add_argument(
        "--debug", action="store_true", default=argparse.SUPPRESS, help=argparse.SUPPRESS
    )


def _force(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--force",
        action="store_true",
        help="replace sprayplan's own outputs (report.json, trajectory.csv, plots, verify/, ...: "
        "docs/commands.md) in a non-empty OUTDIR, never other files nor the run's inputs "
        "(default: a non-empty OUTDIR is refused, exit 2)",
    )


def _progress(parser: argparse.ArgumentParser, what: str) -> None:
    parser.add_argument(
        "--progress",
        action=argparse.BooleanOptionalAction,
        default=None,
        help=f"progress bar over {what} on stderr (default: on when stderr is a terminal)",
    )


def _no_plots(parser: argparse.ArgumentParser, what: str) -> None:
    parser.add_argument("--no-plots", action="store_true", help=f"skip {what} (default: drawn)")


def show_progress(flag: bool | None) -> bool:
    """``--progress`` / ``--no-progress``, or by default whether stderr is a terminal."""
    return sys.stderr.isatty() if flag is None else bool(flag)


EPILOG_PLAN = """\
examples:
  python cli.py plan examples/panel.csv --robot suspended7 --speed 200 -o out/panel --force
  python cli.py plan examples/hood_raster.toml -o out/hood --verify mdc --force
  python cli.py plan --batch examples/jobs/ -o out/batch --workers 2 --force

exit codes: 0 feasible (and, with --verify, the verification passed); 1 infeasible (only
report.json is written: where and why) or the verification failed (the plan's files stay, the
reasons are printed); 2 bad input.
Job file keys: docs/job-toml.md; waypoint CSV: docs/waypoint-csv.md; outputs: docs/outputs.md.
"""


def _format(p) -> None:
    """``plan --format``: the extra trajectory format (planner.io.outputs.FORMATS)."""
    p.add_argument(
        "--format",
        choices=("csv", "ros2"),
        default="csv",
        help="csv: trajectory.csv (default); ros2: also trajectory.yaml, a ROS 2 JointTrajectory",
    )


def _args_plan(pl: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """The ``plan`` sub-command's arguments."""
    from planner.commands import failure_plot_arg, planning_args, speed_args, verdict_args
    from planner.sim.names import CONTROLLER_NAMES

    pl.add_argument(
        "input",
        nargs="?",
        help="waypoint CSV (x,y,z,nx,ny,nz in mm, world frame; optional stroke, speed in mm/s) "
        "or job TOML (docs/job-toml.md)",
    )
    pl.add_argument(
        "--robot",
        help="bundled robot name (see `robots`) or robot TOML path; required with a CSV, "
        "overrides the job's `robot`",
    )
    pl.add_argument(
        "--speed",
        type=cli_number,
        help="commanded TCP spray speed, mm/s (overrides the job's `speed`; a CSV speed column "
        "wins for its strokes; at most 1e6 as in a job; default: each robot's limits decide)",
    )
    planning_args(pl)
    pl.add_argument(
        "-o", "--outdir", help="output directory (created; required; refused when not empty)"
    )
    _force(pl)
    _no_plots(pl, "the PNG plots")
    _format(pl)
    failure_plot_arg(pl)
    _progress(pl, "strokes (with --batch: over jobs)")
    speed_args(pl)
    pl.add_argument(
        "--verify",
        choices=CONTROLLER_NAMES,
        help="simulate this controller on a feasible plan right after planning, into "
        "OUTDIR/verify/; a failed verification exits 1 and keeps the plan's files "
        "(default: no simulation)",
    )
    verdict_args(pl)
    pl.add_argument(
        "--batch",
        metavar="JOBS_DIR",
        help="plan every *.toml job of a directory into OUTDIR/<job name>/ (summary "
        "OUTDIR/batch.json)",
    )
    pl.add_argument(
        "--workers",
        type=cli_integer,
        default=None,
        metavar="N",
        help="worker processes for --batch (default: the number of CPUs; 1: in this process)",
    )
    pl.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="dask.distributed scheduler address for --batch, e.g. tcp://10.0.0.5:8786 "
        "(default: local worker processes)",
    )
    pl.add_argument(
        "--coat",
        action="store_true",
        help="predict the film on the job's workpiece: statistics in report.json, coat_map.png "
        "(default: off; needs a job with a [coat] table)",
    )
    return pl


EPILOG_SIMULATE = """\
examples:
  python cli.py simulate out/panel/trajectory.csv --robot suspended7 --controller mdc -o out/panel-sim --force
  python cli.py simulate out/panel/trajectory.csv --robot suspended7 --controller pid -o out/panel-pid --force  # exit 1

Writes tracking.json (errors per axis, mm; per joint, deg), tracking.csv and plots
(docs/outputs.md).  The file's stroke column marks the strokes: the tolerance applies there
(a file without it counts as one stroke), the plots shade them.  Exit codes: 0 the verification
passed; 1 it failed (unstable loop, torque saturation or an error above --tolerance-mm: the
files are written, FAILED and the reasons are printed) or the closed loop diverged (nothing
written); 2 bad input.  On a terminal a status line shows the elapsed time (--no-progress: none).
"""


def _trajectory_and_robot(parser: argparse.ArgumentParser, trajectory: str, robot: str) -> None:
    """The trajectory file and ``--robot`` arguments that ``simulate`` and ``check`` share."""
    parser.add_argument("trajectory", help=trajectory)
    parser.add_argument(
        "--robot", required=True, help=f"bundled robot name or robot TOML path ({robot})"
    )


def _args_simulate(si: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """The ``simulate`` sub-command's arguments."""
    from planner.commands import verdict_args
    from planner.io.job import MAX_RATE_HZ
    from planner.sim.names import CONTROLLER_NAMES, PLANT_NAMES
    from planner.sim.rates import DUAL_LOOP_RATE_HZ, MDC_RATE_HZ

    _trajectory_and_robot(
        si, "trajectory.csv written by plan (t in s, q in rad, rail in m)", "the plan's robot"
    )
    si.add_argument(
        "--controller",
        choices=CONTROLLER_NAMES,
        default="mdc",
        help="mdc: manifold deformation control (seed 000 eqs. 45-47); mdc-ff: mdc with the "
        "model's feedforward; pid: PID per axis; dff: seed 001 dual loop with dynamic "
        "feedforward (needs [[inertia]]) (default mdc)",
    )
    si.add_argument(
        "--plant",
        choices=PLANT_NAMES,
        default=None,
        help="per-axis identified plant (seed 000 eq. 41: the robot's [axis_plant], else derived "
        "from [[inertia]]) or rigid body (pinocchio, needs [[inertia]]) (default: axis for "
        "mdc/pid, rigid for dff)",
    )
    si.add_argument(
        "--rate",
        type=cli_number,
        metavar="HZ",
        help=f"control rate, Hz, in (0, {MAX_RATE_HZ:g}] (default: {MDC_RATE_HZ:g} for mdc and "
        f"for pid on the axis plant, seed 000 Table 7; {DUAL_LOOP_RATE_HZ:g} for dff and for pid "
        "on the rigid plant, an assumption: seed 001 gives none)",
    )
    verdict_args(si)
    si.add_argument("-o", "--outdir", required=True, help="output directory (required)")
    _force(si)
    _no_plots(si, "tracking_error.png and joint_errors.png")
    _progress(si, "the simulation (elapsed time)")
    return si


EPILOG_CHECK = """\
examples:
  python cli.py check out/panel/trajectory.csv --robot suspended7
  python cli.py check out/panel/trajectory.csv --robot suspended7 --path examples/panel.csv

Exit codes: 0 safe, 1 unsafe (every violation listed with time, joint, value and limit),
2 bad input.  The checker shares no planning code with `plan` (docs/outputs.md).
"""


def _args_check(ch: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """The ``check`` sub-command's arguments."""
    _trajectory_and_robot(
        ch, "trajectory CSV to check (t,q1..,qd1..,qdd1..,stroke,gun; s, rad, m)", "its limits"
    )
    ch.add_argument(
        "--path",
        help="waypoint CSV the TCP must follow (mm; within 1 mm, corners cut by <= 10 mm "
        "blends allowed) (default: no path check)",
    )
    ch.add_argument(
        "--scene",
        help="job TOML with [[scene.box]] / [[scene.mesh]] obstacles: collisions at and between "
        "samples (default: no collision check)",
    )
    ch.add_argument(
        "--clearance-margin",
        type=cli_number,
        metavar="MM",
        help="clearance asked for against the --scene obstacles, mm (default: the job's [scene] "
        "clearance_margin, else 20 mm, an assumption); below it the check is UNSAFE, or warns "
        "when the job's clearance_rule is warn",
    )
    return ch


def _args_coat(co: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """The ``coat`` sub-command's arguments (``coat PLANDIR`` or ``coat calibrate STRIPE.csv``)."""
    from planner.coat import MODELS

    co.add_argument(
        "target",
        nargs="+",
        metavar="PLANDIR",
        help="a plan's output directory (trajectory.csv, report.json); or: calibrate STRIPE.csv",
    )
    co.add_argument(
        "--job", help="job TOML naming the workpiece, gun, target and probes (default: none)"
    )
    co.add_argument(
        "--workpiece", metavar="MESH", help="workpiece STL/OBJ (default: the job's workpiece)"
    )
    co.add_argument(
        "--unit", choices=("mm", "m"), default="mm", help="unit of --workpiece (default mm)"
    )
    co.add_argument(
        "--gun",
        help="gun TOML (calibrate: the base gun) (default: the job's, else the default gun)",
    )
    co.add_argument(
        "--from",
        dest="source",
        nargs="+",
        default=["plan"],
        metavar=("plan|tracking", "SIMDIR"),
        help="the plan's references (default) or a simulated tracking run (default SIMDIR: "
        "PLANDIR/verify)",
    )
    co.add_argument(
        "--target", dest="band", metavar="MIN,MAX", help="film band, um (default: the job's)"
    )
    co.add_argument(
        "--occlusion",
        action="store_true",
        default=None,
        help="ray test the part (default: the job's [coat] occlusion, else off)",
    )
    co.add_argument("--robot", help="robot (default: the plan report's)")
    co.add_argument("-o", "--outdir", help="output directory (default PLANDIR/coat) or gun TOML")
    _force(co)
    _progress(co, "the film prediction (elapsed time)")
    co.add_argument("--no-plots", action="store_true", help="skip coat_map.png (default: write it)")
    co.add_argument(
        "--model", choices=tuple(MODELS), help="calibrate: the model (default: the base gun's)"
    )
    co.add_argument(
        "--speed",
        type=cli_number,
        help="calibrate: stripe stroke speed, mm/s (default: the file's)",
    )
    co.add_argument(
        "--standoff", type=cli_number, help="calibrate: stripe standoff, mm (default: the file's)"
    )
    return co


def _args_robots(ro: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """The ``robots`` sub-command's arguments."""
    return ro


EPILOG_IK = """\
examples:
  python cli.py ik --robot spray6 --xyz 300 100 200 --rpy 180 0 0
  python cli.py ik --robot suspended7 --xyz -1000 0 -1200 --rpy 0 -90 0 --redundancy 90

Prints every branch within the joint limits (deg; a rail in mm), in the controller's joint values
(the robot file's joint_signs / joint_offsets).  Exit 1: no solution.
"""


def _triple(parser: argparse.ArgumentParser, flag: str, names: str, help: str, **kw) -> None:
    """An option of three numbers (``names``: their metavars, e.g. ``"X Y Z"``)."""
    parser.add_argument(
        flag, type=cli_number, nargs=3, metavar=tuple(names.split()), help=help, **kw
    )


def _args_ik(ik: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """The ``ik`` sub-command's arguments."""
    ik.add_argument("--robot", required=True, help="bundled robot name or robot TOML path")
    _triple(ik, "--xyz", "X Y Z", "TCP position, mm, world frame", required=True)
    _triple(
        ik,
        "--rpy",
        "ROLL PITCH YAW",
        "TCP orientation, deg (URDF rpy: about fixed x, then y, then z; the TCP z axis is "
        "the spray axis) (default 0 0 0)",
        default=(0.0, 0.0, 0.0),
    )
    ik.add_argument(
        "--redundancy",
        type=cli_number,
        help="arm angle, deg (SRS arms) or rail position, mm (rail robots); required for "
        "redundant robots, refused for others",
    )
    return ik


EPILOG_FK = """\
example:
  python cli.py fk --robot spray6 0 -90 90 0 90 0
"""


def _args_fk(fk: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """The ``fk`` sub-command's arguments."""
    fk.add_argument("--robot", required=True, help="bundled robot name or robot TOML path")
    fk.add_argument(
        "q", type=cli_number, nargs="+", help="joint values q1..qN, deg (a rail, last, in mm)"
    )
    return fk


def _args_demo(de: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """The ``demo`` sub-command's arguments."""
    de.add_argument(
        "-o", "--outdir", default="demo-out", help="output directory (default demo-out)"
    )
    _force(de)
    return de


EPILOG_BENCH = """\
examples:
  python cli.py bench --quick                      # 30-40 s on 2 cores
  python cli.py bench --cases s000-circle shell -o out/bench

Writes <date>-<commit>.json, .md and plots; prints the Markdown table.  Exit 0 (a report,
even when a target is missed).  Progress is always shown (the suite has no switch for it).
"""


def _args_bench(be: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """The ``bench`` sub-command's arguments."""
    be.add_argument(
        "--quick",
        action="store_true",
        help="shorter random and shell cases (30-40 s on 2 cores) (default: the full suite)",
    )
    be.add_argument(
        "--cases",
        nargs="*",
        metavar="NAME",
        help="run only these cases: s000-rectangle, s000-circle, s002-puma-rail, "
        "s002-rv2fb-rail, random-<robot>, shell, s001-line, s001-circle, corners-rectangle, "
        "corners-serpentine, urdf-spray6, and the tasks "
        "scaling, controllers (default: all)",
    )
    be.add_argument(
        "--workers",
        type=cli_integer,
        metavar="N",
        help="worker processes (default: chosen from the CPUs and the task count)",
    )
    be.add_argument(
        "-o",
        "--outdir",
        help="directory of the result files (default benchmarks/results/)",
    )
    return be


EPILOG_WORKSPACE = """\
examples:
  python cli.py workspace --robot suspended7 --axis -1 0 0 --step 200 -o out/workspace --force
  python cli.py workspace --robot spray6 --axis 0 0 -1 --step 50 -o out/ws6 --force

Prints the bounding box of the reachable TCP positions (x [min, max] mm ...) and writes
OUTDIR/workspace.png (an x-z and an x-y slice through the box) and OUTDIR/workspace.json.
Place the part so that the gun positions (part surface + standoff) lie in the green region.
Closed-form robots only (srs, puma, ur, opw; a URDF arm found as one).  Exit 0; 1 when nothing is reachable; 2 bad input.
"""


def _args_workspace(ws: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """The ``workspace`` sub-command's arguments."""
    ws.add_argument("--robot", required=True, help="bundled robot name or robot TOML path")
    _triple(
        ws,
        "--axis",
        "NX NY NZ",
        default=(0.0, 0.0, -1.0),
        help="spray axis, gun -> part, world frame (any length) (default 0 0 -1: straight down)",
    )
    ws.add_argument(
        "--step",
        type=cli_number,
        default=100.0,
        metavar="MM",
        help="grid step, mm: the box is exact to one step (default 100; the slices use half)",
    )
    ws.add_argument("-o", "--outdir", required=True, help="output directory (required)")
    _force(ws)
    return ws


EPILOG_COAT = """\
examples:
  python cli.py plan planner/examples/shell.toml -o out/coat-shell --verify mdc --coat --force
  python cli.py coat out/coat-shell --job planner/examples/shell.toml --force
  python cli.py coat calibrate planner/examples/stripe.csv -o out/gun.toml --force

Writes per-vertex thickness (thickness.ply, thickness.csv), coat.json (mean, min, max, standard deviation,
coefficient of variation, share of area in the target band, worst spots, probe points),
coat_map.png and coat.html (offline 3-D view).  Film in um, positions in mm.
Exit 0; 1 when no paint lands; 2 bad input.
"""


DESCRIPTION = """\
sprayplan: trajectory and redundancy planning for spray-coating robots.

Give it a spray path (a waypoint CSV, or a job TOML with a pattern over a part) and a robot; it
writes joint references (trajectory.csv) that keep the gun on the path at the commanded speed,
a report (report.json) and plots, and can verify them by simulating a controller.
Units at this edge: mm, mm/s, degrees, Hz.  Exit codes: 0 success, 1 infeasible or unsafe
result, 2 bad input or usage.  User's guide: docs/README.md.
"""

EPILOG_TOP = """\
start here:
  python cli.py robots
  python cli.py plan examples/panel.csv --robot suspended7 --speed 200 -o out/panel --force
  python cli.py <command> --help     # every option, its unit and default, an example
"""


def _parser(argv: list[str] | None = None) -> argparse.ArgumentParser:
    """The argument parser; with ``argv``, only the named sub-command's arguments are built.

    Building one sub-command keeps start-up low: the plan and simulate choices come from the
    registries (redundancy methods, QP backends, controllers, plants), which import numerics.
    """
    raw = argparse.RawDescriptionHelpFormatter
    p = OneLineParser(
        prog="sprayplan", description=DESCRIPTION, epilog=EPILOG_TOP, formatter_class=raw
    )
    p.add_argument("--debug", action="store_true", help="show tracebacks (default: one line)")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    chosen = None if argv is None else next((a for a in argv if not a.startswith("-")), None)
    for name, command in SUBCOMMANDS.items():
        parser = sub.add_parser(
            name,
            help=command.help,
            description=command.help[0].upper() + command.help[1:] + ".",
            epilog=command.epilog,
            formatter_class=raw,
        )
        if chosen is None or chosen == name:
            _hidden_debug(command.build(parser))
    return p


def main(argv: list[str] | None = None) -> int:
    from planner.io import signals

    signals.install()  # SIGTERM as SIGINT (exit 128 + signal), even while imports still run
    return signals.guarded(_main, sys.argv[1:] if argv is None else list(argv))


def _main(argv: list[str]) -> int:
    args = _parser(argv).parse_args(argv)
    import warnings

    with warnings.catch_warnings():
        if not args.debug:  # a Python warning is one line of ours, never a source-line dump
            warnings.showwarning = _one_line_warning
        return _run(args)


def _one_line_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Show a warning that escaped the library as one ``sprayplan: warning:`` line."""
    text = " ".join(str(message).split())
    print(f"sprayplan: warning: {text} ({category.__name__})", file=sys.stderr)


def _run(args: argparse.Namespace) -> int:
    """Run the sub-command; map its exception to the exit code (with ``--debug`` the traceback
    is printed too, and the exit code is the same)."""
    from planner.io import signals
    from robots.errors import InfeasibleError, InputError, SprayplanError

    try:
        code = SUBCOMMANDS[args.command].run(args)
        signals.raise_if_signalled()  # a library swallowed the signal's exception
        return code
    except Exception as exc:
        signals.raise_if_signalled()  # ... or turned it into its own error (a C extension)
        if isinstance(exc, InputError):
            code, text = EXIT_INPUT, f"sprayplan: error: {exc}"
        elif isinstance(exc, InfeasibleError):
            code, text = EXIT_INFEASIBLE, f"sprayplan: infeasible: {exc}"
        elif isinstance(exc, SprayplanError):
            code, text = EXIT_INFEASIBLE, f"sprayplan: error: {exc}"
        else:  # a defect of ours: say so in one line, never a half-written output
            code = EXIT_INFEASIBLE
            text = (
                f"sprayplan: internal error: {type(exc).__name__}: {exc} (run with --debug for "
                "the traceback; nothing was written)"
            )
        if args.debug:
            import traceback

            traceback.print_exc()
        print(text, file=sys.stderr)
        return code


# ----------------------------------------------------------------------------- commands
def _cmd_plan(args) -> int:
    from dataclasses import replace

    from planner import commands as pc
    from planner.io.job import check_bounds, parse_spin, read_job, speed_options
    from planner.io.outputs import summary, write_plan
    from planner.io.plausibility import emit, input_warnings
    from planner.io.plot_worker import plot_workers
    from planner.io.trajio import OutputDir
    from planner.path.waypoints import read_waypoints_csv
    from planner.pipeline import PlanOptions
    from planner.redundancy import RedundancyOptions
    from robots.errors import InputError

    if args.batch:
        from planner.batch import plan_batch

        args.progress = show_progress(args.progress)
        return plan_batch(args)
    if not args.input:
        raise InputError("give a waypoint CSV or a job TOML", where="plan")
    if not args.outdir:
        raise InputError("give an output directory with -o OUTDIR", where="plan")
    check_bounds(args.speed, args.rate)  # the job file's bounds, before OUTDIR is touched
    spin = RedundancyOptions.spin if args.spin is None else parse_spin(args.spin, "--spin")
    if getattr(args, "coat", False) and Path(args.input).suffix.lower() != ".toml":
        raise InputError("--coat needs a job TOML that names a workpiece", where="--coat")
    verify = pc.verify_options(args, controller=args.verify) if args.verify else None
    out = OutputDir(args.outdir, force=args.force, inputs=[args.input, args.robot])
    progress = show_progress(args.progress)  # default: a progress bar on an interactive terminal
    with out:
        src = Path(args.input)
        overrides = pc.plan_overrides(args)
        if src.suffix.lower() == ".toml":
            job = read_job(src, overrides)
            robot, path, opts = job.robot, job.path, replace(job.options, progress=progress)
        else:
            import robots

            if not args.robot:
                raise InputError("give --robot NAME (or use a job TOML)", where="plan")
            robot = robots.load(args.robot)
            path = read_waypoints_csv(src)
            margin = (
                {}
                if args.clearance_margin is None
                else {"clearance_margin": args.clearance_margin / 1000.0}
            )
            opts = PlanOptions(
                speed=None if args.speed is None else args.speed / 1000.0,
                redundancy=RedundancyOptions(
                    method=args.redundancy or RedundancyOptions.method,
                    solver=args.solver or "proxqp",
                    spin=spin,
                    **margin,
                ),
                rate_hz=args.rate or 250.0,
                progress=progress,
            )
            opts = speed_options(None, overrides, opts)
        warnings = emit(input_warnings(robot, path))  # before planning: it may refuse the path
        out.add_inputs(s.source.rsplit(":", 1)[0] for s in path.strokes if s.source)
        # plot workers warm up while the plan is made; they draw while verify runs; the block
        # waits for every plot (and raises a plot's failure) before the commit
        with plot_workers(enabled=not args.no_plots) as workers:
            result = pc.plan_located(path, robot, opts, src)  # errors name the job file
            result.report["warnings"] = warnings
            if getattr(args, "coat", False) and result.feasible:
                pc.plan_coat(src, out, result, plots=not args.no_plots)
            write_plan(out, result, not args.no_plots, (args.format,), args.failure_plot, workers)
            code = EXIT_OK if result.feasible else EXIT_INFEASIBLE
            verified = None
            if result.feasible and verify:
                verified = pc.plan_verify(out, result, robot, verify, plots=not args.no_plots)
        out.commit()
    print(summary(result))
    pc.print_coat(result.report)
    print(
        f"wrote {args.outdir}/" + ("" if result.feasible else " (infeasible: why in report.json)")
    )
    if verified is not None:
        print(verified[0])
        code = EXIT_OK if verified[1] else EXIT_INFEASIBLE
    elif args.verify:
        print("verification skipped: the plan is infeasible")
    return code


def _cmd_simulate(args) -> int:
    import robots
    from planner.commands import verify_options
    from planner.io.job import MAX_RATE_HZ
    from planner.io.progress import working
    from planner.io.tracking import read_reference, verification_summary, write_tracking
    from planner.io.trajio import OutputDir
    from planner.sim import simulate_references
    from robots.errors import InputError

    if args.rate is not None and not 0.0 < args.rate <= MAX_RATE_HZ:  # NaN fails too
        raise InputError(
            f"expected a rate in (0, {MAX_RATE_HZ:g}] Hz, found {args.rate:g}", where="--rate"
        )
    opts = verify_options(args, controller=args.controller, plant=args.plant, rate_hz=args.rate)
    robot = robots.load(args.robot)
    t, q, qd, qdd, spans = read_reference(args.trajectory, robot)  # strokes: its stroke column
    from planner.io.trajio import check_uniform_time

    check_uniform_time(t, args.trajectory)
    out = OutputDir(args.outdir, force=args.force, inputs=[args.trajectory, args.robot])
    with out:
        with working(f"simulating {args.controller}", show_progress(args.progress)):
            ver = simulate_references(robot, t, q, qd, qdd, opts, spans=spans)
        write_tracking(out.tmp, ver, robot, spans, plots=not args.no_plots)
        out.commit()
    print(verification_summary(ver))
    print(f"wrote {args.outdir}/")
    return EXIT_OK if ver.passed else EXIT_INFEASIBLE


def _cmd_coat(args) -> int:
    from planner.io.coat_run import main_coat

    args.progress = show_progress(args.progress)
    return main_coat(args)


def _cmd_check(args) -> int:
    from planner.check import main_check

    return main_check(args)


def _cmd_robots(args) -> int:
    from planner.commands import main_robots

    return main_robots(args)


def _cmd_ik(args) -> int:
    from planner.commands import main_ik

    return main_ik(args)


def _cmd_fk(args) -> int:
    from planner.commands import main_fk

    return main_fk(args)


def _cmd_demo(args) -> int:
    """Print the bundled robots' kinematics at a sample pose, then plan the bundled example job
    (with its coat) as ``plan planner/examples/shell.toml --coat`` would."""
    from planner.commands import print_bundled_kinematics

    print_bundled_kinematics()
    argv = ["plan", str(EXAMPLES / "shell.toml"), "-o", args.outdir, "--coat", "--progress"]
    ns = _parser(argv).parse_args(argv + (["--force"] if args.force else []))
    ns.debug = args.debug
    print("\nPlanning the bundled example", ns.input)
    return _cmd_plan(ns)


def _cmd_workspace(args) -> int:
    from planner.workspace import main_workspace

    return main_workspace(args)


def _cmd_bench(args) -> int:
    from benchmarks.suite import main_bench

    return main_bench(args)


class Subcommand(NamedTuple):
    """One sub-command: its one-line help, the builder of its arguments, the command itself."""

    help: str
    build: Callable[[argparse.ArgumentParser], argparse.ArgumentParser]
    run: Callable[[argparse.Namespace], int]
    #: Examples and exit codes under the sub-command's ``--help``.
    epilog: str | None = None


#: The sub-commands by name.
SUBCOMMANDS: dict[str, Subcommand] = {
    "plan": Subcommand(
        "plan joint references for a spray path or job", _args_plan, _cmd_plan, EPILOG_PLAN
    ),
    "simulate": Subcommand(
        "simulate a controller tracking a trajectory.csv",
        _args_simulate,
        _cmd_simulate,
        EPILOG_SIMULATE,
    ),
    "check": Subcommand(
        "independent safety check of a trajectory.csv", _args_check, _cmd_check, EPILOG_CHECK
    ),
    "robots": Subcommand(
        "list the bundled robots", _args_robots, _cmd_robots, "example:\n  python cli.py robots\n"
    ),
    "ik": Subcommand("closed-form IK of a pose (mm, deg)", _args_ik, _cmd_ik, EPILOG_IK),
    "fk": Subcommand(
        "forward kinematics of the controller's joint values (deg; rail mm)",
        _args_fk,
        _cmd_fk,
        EPILOG_FK,
    ),
    "workspace": Subcommand(
        "where the robot can place the TCP with a spray axis (box in mm, slice PNG)",
        _args_workspace,
        _cmd_workspace,
        EPILOG_WORKSPACE,
    ),
    "demo": Subcommand(
        "plan the bundled example (motorcycle-shell raster)",
        _args_demo,
        _cmd_demo,
        "example:\n  python cli.py demo -o demo-out --force\n",
    ),
    "bench": Subcommand("benchmark suite", _args_bench, _cmd_bench, EPILOG_BENCH),
    "coat": Subcommand(
        "predict the film thickness of a plan (coat PLANDIR), or fit a gun to a measured "
        "stripe (coat calibrate STRIPE.csv)",
        _args_coat,
        _cmd_coat,
        EPILOG_COAT,
    ),
}


if __name__ == "__main__":
    sys.exit(main())
