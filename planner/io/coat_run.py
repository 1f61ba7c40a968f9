"""The coat commands: predict the film of a plan directory, add it to ``plan --coat``, and
calibrate a gun from a stripe.  The command line (``cli.py coat``) is a thin call of these.

Motion sources: ``plan`` reads ``PLANDIR/trajectory.csv`` (the references); ``tracking`` reads a
simulated ``SIMDIR/tracking.csv`` (the columns ``q1..qN`` after the references: the plant's
joints).  The gun is on during the strokes' time ranges of ``PLANDIR/report.json``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

import robots
from planner.coat import GunParameters, SprayTrajectory, fit_stripe
from planner.io.coat_files import (
    CoatSetup,
    coat_report,
    coat_setup,
    predict_setup,
    read_stripe,
    write_coat,
)
from planner.io.gun_file import gun_toml, read_gun
from planner.io.progress import working
from planner.io.trajio import OutputDir, read_trajectory
from robots.errors import InputError
from robots.textfile import read_text

__all__ = ["plan_spans", "read_tracking", "motion", "run_coat", "coat_for_plan", "calibrate"]

#: Largest report.json read. assumption: 10 MB holds thousands of strokes.
MAX_REPORT_BYTES = 10_000_000
#: Largest tracking.csv read. assumption: as trajectory.csv (1 h at 250 Hz).
MAX_TRACKING_BYTES = 200_000_000


def plan_spans(plan_dir: Path) -> tuple[list[tuple[float, float]], str]:
    """Gun-on spans (s) and the robot name from ``plan_dir/report.json``."""
    src = plan_dir / "report.json"
    try:
        rep = json.loads(read_text(src, "plan report", MAX_REPORT_BYTES))
    except json.JSONDecodeError as exc:
        raise InputError(f"invalid JSON: {exc}", str(src)) from None
    if not isinstance(rep, dict) or not rep.get("feasible"):
        raise InputError("expected the report of a feasible plan", str(src), "key 'feasible'")
    spans = []
    for i, st in enumerate(rep.get("strokes", [])):
        try:
            on = st.get("gun_on_s") or (st["t_start_s"], st["t_end_s"])  # split: no overruns
            spans.append((float(on[0]), float(on[1])))
        except (KeyError, TypeError, ValueError):
            raise InputError(
                "expected t_start_s and t_end_s", str(src), f"key 'strokes[{i}]'"
            ) from None
    return spans, str(rep.get("robot", ""))


def read_tracking(path: Path, dof: int) -> tuple[np.ndarray, np.ndarray]:
    """(t, q simulated) from a ``tracking.csv`` of ``planner.io.tracking.write_tracking``."""
    lines = [ln for ln in read_text(path, "tracking CSV", MAX_TRACKING_BYTES).splitlines()]
    body = [ln for ln in lines if ln.strip() and not ln.lstrip().startswith("#")]
    want = ["t"] + [f"q{j + 1}_ref" for j in range(dof)] + [f"q{j + 1}" for j in range(dof)]
    if not body or [h.strip() for h in body[0].split(",")] != want:
        raise InputError(f"expected the header {','.join(want)}", str(path))
    try:
        data = np.loadtxt(body[1:], delimiter=",", ndmin=2)
    except ValueError as exc:
        raise InputError(f"expected numbers: {str(exc)[:120]}", str(path)) from None
    if data.shape[0] < 2 or data.shape[1] != len(want) or not np.isfinite(data).all():
        raise InputError("expected at least 2 rows of finite numbers", str(path))
    if not np.all(np.diff(data[:, 0]) > 0.0):
        raise InputError("expected increasing time", str(path), "column 't'")
    return data[:, 0], data[:, 1 + dof :]


def motion(
    plan_dir: str | Path, source: str = "plan", sim_dir: str | Path | None = None, robot=None
) -> tuple[SprayTrajectory, str]:
    """The gun's motion from a plan directory (``source`` plan or tracking) and its label."""
    pdir = Path(plan_dir)
    spans, name = plan_spans(pdir)
    rb = robot if robot is not None else robots.load(name or "suspended7")
    if source == "plan":
        t, q, _, _ = read_trajectory(pdir / "trajectory.csv", rb.dof)
        q = rb.joint_convention.to_family(q)  # the file holds the controller's values
        label = "plan"
    elif source == "tracking":
        sdir = Path(sim_dir) if sim_dir is not None else pdir / "verify"
        t, q = read_tracking(sdir / "tracking.csv", rb.dof)
        q = rb.joint_convention.to_family(q)  # the file holds the controller's values
        meta = sdir / "tracking.json"
        ctrl = "?"
        if meta.is_file():
            try:
                ctrl = str(json.loads(meta.read_text(encoding="utf-8")).get("controller", "?"))
            except (OSError, json.JSONDecodeError):
                ctrl = "?"
        label = f"tracking ({ctrl})"
    else:
        raise InputError(f"expected plan or tracking, found {source!r}", where="--from")
    return SprayTrajectory.from_joints(rb, t, q, spans), label


def run_coat(
    plan_dir: str | Path,
    outdir: str | Path,
    setup: CoatSetup,
    source: str = "plan",
    sim_dir: str | Path | None = None,
    robot=None,
    force: bool = False,
    plots: bool = True,
    progress: bool = False,
) -> dict[str, Any]:
    """Predict the coat of a plan directory and write it to ``outdir`` (all or nothing); with
    ``progress`` a status line with the elapsed time on stderr while it predicts."""
    plan = Path(plan_dir)  # the plan's files are inputs: a forced OUTDIR must not hold them
    out = OutputDir(outdir, force=force, inputs=[plan / "report.json", plan / "trajectory.csv"])
    with out:
        traj, label = motion(plan_dir, source, sim_dir, robot)
        with working("predicting the film", progress):
            result = predict_setup(traj, setup)
        report = coat_report(result, setup, traj, label)
        write_coat(out, result, report, traj, plots=plots)
        out.commit()
    return report


def coat_for_plan(out: OutputDir, job: str | Path, plan: Any, plots: bool = True) -> dict:
    """``plan --coat``: the coat of a fresh plan into its report (and the map into ``out``)."""
    setup = coat_setup(job)
    from planner.io.outputs import gun_spans

    traj = SprayTrajectory.from_joints(plan.robot, plan.t, plan.q, gun_spans(plan))
    with working("predicting the film", bool(plan.options.progress)):
        result = predict_setup(traj, setup)
    rep = coat_report(result, setup, traj, "plan")
    if plots:
        from planner.io.coat_files import mean_axis, spray_polylines
        from planner.io.coat_plots import plot_coat_map

        band = setup.target
        plot_coat_map(
            out.path("coat_map.png"),
            result.surface,
            result.thickness,
            mean_axis(traj),
            spray_polylines(traj),
            rep["probes"],
            band,
            title=f"{plan.robot.name}: dry film thickness on the workpiece (planned motion), "
            "seen along the mean spray axis",
        )
    plan.report["coat"] = {k: rep[k] for k in rep if k != "assumptions"} | {"job": str(job)}
    return rep


def calibrate(
    stripe_path: str | Path,
    out_path: str | Path,
    base_gun: str | Path | None = None,
    model: str | None = None,
    speed_mm_s: float | None = None,
    standoff_mm: float | None = None,
    force: bool = False,
) -> dict[str, Any]:
    """Fit a gun to a stripe file and write the gun TOML (``out_path``)."""
    from dataclasses import replace

    from planner.coat import DoubleBeta, Gaussian

    stripe = read_stripe(stripe_path, speed_mm_s, standoff_mm)
    base = read_gun(base_gun) if base_gun is not None else GunParameters()
    if model is not None and model != base.model.name:
        shape = (
            Gaussian(0.025, 0.0125)  # assumption: the default gun's sigmas as the start
            if model == "gaussian"
            else DoubleBeta.from_angles(np.radians(30.0), np.radians(15.0), 2.0, 2.0, base.standoff)
        )
        base = replace(base, model=shape)
    res = fit_stripe(stripe, base)
    dest = Path(out_path)
    if dest.exists() and not force:
        raise InputError("exists (use --force to replace it)", str(dest))
    summary = {
        "stripe": str(stripe_path),
        "points": int(stripe.offset.size),
        "model": res.gun.model.name,
        "flow_ml_min": res.gun.flow_rate * 60e6,
        **res.gun.model.to_edge(res.gun.standoff),
        "line_offset_mm": res.offset * 1e3,
        "rms_residual_um": res.rms_residual * 1e6,
        "max_residual_um": res.max_residual * 1e6,
        "relative_rms": res.relative_rms,
    }
    comment = (
        f"sprayplan gun fitted to {Path(stripe_path).name}: rms residual "
        f"{res.rms_residual * 1e6:.3g} um ({100 * res.relative_rms:.2g} % of the peak)\n"
        "solids_fraction and transfer_efficiency are the base gun's: a stripe gives their product "
        "with the flow"
    )
    from planner.io.trajio import atomic_write_text

    if not dest.parent.is_dir():
        raise InputError("the output directory does not exist", str(dest.parent))
    atomic_write_text(dest, gun_toml(res.gun, comment))
    return summary


def main_coat(args: Any) -> int:
    """``cli.py coat PLANDIR``: the film of a plan; ``coat calibrate STRIPE.csv``: a gun from a
    stripe.  Prints the figures; the exit code (0; infeasible and bad input raise)."""
    if args.target[0] == "calibrate":
        if len(args.target) != 2:
            raise InputError("usage: coat calibrate STRIPE.csv -o GUN.toml", where="coat")
        if not args.outdir:
            raise InputError("give the gun TOML to write with -o GUN.toml", where="coat calibrate")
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
        return 0
    if len(args.target) != 1:
        raise InputError("expected one PLANDIR (or: calibrate STRIPE.csv)", where="coat")
    source = args.source
    if (
        source[0] not in ("plan", "tracking")
        or len(source) > 2
        or (source[0] == "plan" and len(source) > 1)
    ):
        raise InputError(f"expected plan or tracking SIMDIR, found {' '.join(source)}", "--from")
    plan_dir = Path(args.target[0])
    sim_dir = source[1] if len(source) == 2 else None
    default = (
        (Path(sim_dir) if sim_dir else plan_dir / "verify") if source[0] == "tracking" else plan_dir
    )
    outdir = args.outdir or str(default / "coat")
    setup = coat_setup(args.job, args.workpiece, args.unit, args.gun, args.band, args.occlusion)
    robot = robots.load(args.robot) if args.robot else None
    rep = run_coat(
        plan_dir,
        outdir,
        setup,
        source[0],
        sim_dir,
        robot,
        args.force,
        not args.no_plots,
        progress=bool(getattr(args, "progress", False)),
    )
    st = rep["statistics"]
    keys = ("mean_um", "min_um", "max_um", "std_um", "cv", "in_band_share")
    print(json.dumps({k: st[k] for k in keys if k in st}, indent=1))
    for p in rep["probes"]:
        print(f"  {p['name']}: {p['thickness_um']:.1f} um")
    print(f"wrote {outdir}/")
    return 0
