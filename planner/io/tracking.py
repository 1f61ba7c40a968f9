"""The tracking files of a verification run: ``tracking.csv``, ``tracking.json`` and two plots.

In: a :class:`~planner.sim.Verification` (from :func:`planner.sim.simulate_references`), the
robot simulated and the strokes' time spans (from the plan, or from a trajectory file's
``stroke`` column: :func:`read_reference`).  Out: the files in the output directory, each
written atomically, and the console summary of the run (:func:`verification_summary`: errors in
mm, warnings, the verdict).  Joint values and errors are shown in the controller's convention
(``robots.joint_convention``), as trajectory.csv holds them.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from planner.io.trajio import atomic_write_text, read_trajectory_strokes
from planner.sim import Verification
from robots.errors import InputError
from robots.model import Robot


def stroke_spans(t: np.ndarray, stroke: np.ndarray | None) -> list[tuple[float, float]] | None:
    """The (t_first, t_last) [s] of the samples of each stroke of a ``stroke`` column (1-based
    index, 0 between strokes), in stroke order; None without the column or with no stroke in it.

    A stroke's span runs from its first to its last sample (the plan's own stroke times lie at
    most one sample period outside).
    """
    if stroke is None:
        return None
    on = np.flatnonzero(stroke > 0)
    if on.size == 0:
        return None
    k = stroke[on]
    _, first = np.unique(k, return_index=True)  # the first sample of each stroke
    _, back = np.unique(k[::-1], return_index=True)  # ... and its last, counted from the end
    last = k.size - 1 - back
    return [(float(t[on[a]]), float(t[on[b]])) for a, b in zip(first, last)]


def read_reference(
    path: str | os.PathLike[str], robot: Robot
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, list[tuple[float, float]] | None]:
    """A trajectory file to simulate: t [s], q, qd, qdd in the family's convention (the file
    holds the controller's values) and its strokes' spans (:func:`stroke_spans`; None for a file
    without the ``stroke`` column: then the whole run counts as spraying)."""
    t, q, qd, qdd, stroke = read_trajectory_strokes(path, robot.dof)
    q, qd, qdd = robot.joint_convention.trajectory_to_family(q, qd, qdd)
    return t, q, qd, qdd, stroke_spans(t, stroke)


def write_tracking(
    simdir: str | os.PathLike[str],
    verification: Verification,
    robot: Robot,
    spans: list[tuple[float, float]] | None = None,
    plots: bool = True,
) -> list[Path]:
    """Write ``tracking.csv``, ``tracking.json`` and the error plots into ``simdir``.

    ``tracking.csv``: a ``#`` comment with the units, the header ``t,q1_ref,...,qN_ref,q1,...,qN``
    and one row per control sample (s; rad, rail m; ``%.9g``).  ``tracking.json``: the metrics.
    PNGs (``tracking_error.png``, ``joint_errors.png``) via :mod:`planner.io.plots`, skipped if that
    module cannot be imported.  Every file is written atomically.

    Parameters
    ----------
    simdir
        Output directory (created if missing).
    verification
        Result of :func:`planner.sim.simulate_references`.
    robot
        The robot simulated (joint names and kinds for the plot).
    spans
        The strokes' (t_start, t_end) [s], shaded and numbered in the plots (None: none).
    plots
        False: no PNG (``--no-plots``; matplotlib is never imported).

    Returns
    -------
    list[pathlib.Path]
        The files written.
    """
    out = _output_directory(simdir, verification, robot)
    m = verification.metrics
    written = []
    csv_path = out / "tracking.csv"
    atomic_write_text(csv_path, tracking_csv_text(verification, robot))
    written.append(csv_path)
    json_path = out / "tracking.json"
    atomic_write_text(json_path, json.dumps(m, indent=2, allow_nan=False) + "\n")
    written.append(json_path)
    if plots:
        written.extend(_write_plots(out, verification, robot, spans))
    return written


def _output_directory(
    simdir: str | os.PathLike[str], verification: Verification, robot: Robot
) -> Path:
    """Check the arguments of :func:`write_tracking`; the output directory, created if missing."""
    if not isinstance(verification, Verification):
        raise InputError(
            f"expected a Verification, found {type(verification).__name__}", where="verification"
        )
    if not isinstance(robot, Robot) or robot.dof != verification.q_ref.shape[1]:
        raise InputError(
            f"expected the robot of the verification ({verification.q_ref.shape[1]} joints)",
            where="robot",
        )
    out = Path(os.fspath(simdir))
    if out.exists() and not out.is_dir():
        raise InputError("expected a directory, found a file", source=str(out))
    out.mkdir(parents=True, exist_ok=True)
    return out


def tracking_csv_text(verification: Verification, robot: Robot) -> str:
    """The text of ``tracking.csv``: comment, header, one ``%.9g`` row per control sample."""
    n = robot.dof
    v = verification
    header = ",".join(["t"] + [f"q{j + 1}_ref" for j in range(n)] + [f"q{j + 1}" for j in range(n)])
    m = v.metrics
    comment = (
        f"# sprayplan tracking; robot={robot.name}; controller={m.get('controller')}; plant={m.get('plant')}; "
        f"rate={m.get('rate_hz')} Hz; t [s], qj_ref reference and qj simulated joint [rad, rail m]"
    )
    conv = robot.joint_convention  # the file holds the controller's joint values
    rows = np.column_stack([v.t, conv.to_controller(v.q_ref), conv.to_controller(v.q_meas)])
    body = "\n".join(",".join(f"{x:.9g}" for x in row) for row in rows)
    return f"{comment}\n{header}\n{body}\n"


def _write_plots(
    out: Path, verification: Verification, robot: Robot, spans: list[tuple[float, float]] | None
) -> list[Path]:
    """``tracking_error.png`` (TCP error) and ``joint_errors.png`` in ``out``, strokes marked."""
    from planner.io import plots

    v = verification
    m = v.metrics
    run = f"{m.get('controller')} on the {m.get('plant')} plant at {m.get('rate_hz'):g} Hz"
    verdict = "PASSED" if v.passed else "FAILED"
    title = f"{robot.name}: TCP tracking error, {run} ({verdict})"
    conv = robot.joint_convention  # the joints as the controller counts them (sign only)
    return [
        plots.plot_tracking_error(
            out / "tracking_error.png",
            v.t,
            v.tcp_err,
            title,
            spans=spans,
            tolerance=v.verdict.tolerance_mm / 1000.0,
        ),
        plots.plot_joint_errors(
            out / "joint_errors.png",
            v.t,
            conv.rates(v.q_meas - v.q_ref),
            list(robot.joint_names),
            robot.revolute,
            spans=spans,
            title=f"{robot.name}: joint tracking error (simulated - reference), {run}",
        ),
    ]


def verification_summary(verification: Verification) -> str:
    """The console lines of a run: what ran, errors (mm), warnings, ``PASSED`` or ``FAILED: ...``.

    The largest absolute TCP error per world axis (with the tolerance), the mean and largest
    Euclidean TCP error, one ``warning:`` line per warning, then the verdict with its reasons.
    """
    m = verification.metrics
    verdict = verification.verdict

    def per_axis(key: str) -> str:
        return ", ".join(f"{ax} {err:.3f} mm" for ax, err in m[key].items())

    lines = [
        f"verification: {m['controller']} on the {m['plant']} plant at {m['rate_hz']:g} Hz, "
        f"{m['duration_s']:.2f} s",
        f"  largest error per axis on the strokes: {per_axis('max_abs_error_strokes_mm')} "
        f"(tolerance {verdict.tolerance_mm:g} mm)",
        f"  largest error per axis over the whole run (with the moves): "
        f"{per_axis('max_abs_error_mm')}",
        f"  mean TCP error {m['mean_tcp_error_mm']:.3f} mm, largest {m['max_tcp_error_mm']:.3f} mm",
        *(f"  warning: {w}" for w in m["warnings"]),
    ]
    if verdict.passed:
        lines.append("verification PASSED")
    else:
        lines.append("verification FAILED: " + "; ".join(verdict.reasons))
    return "\n".join(lines)
