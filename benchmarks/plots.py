"""The suite's PNG plots: per-case bars, planner scaling (log-log), controllers beside the seeds.

In: a suite result (:func:`benchmarks.suite.run`), a directory and a file stem.  Out: the PNG
files written (``<stem>-cases.png``, ``-scaling.png``, ``-controllers.png``; each only when its
part of the result is present).  Every figure says in its title what it shows, with the run's
date and commit; every bar and line is named in a legend; a target is drawn as a named line.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.controllers import SOURCE_OURS
from benchmarks.targets import TARGET_MS_PER_SAMPLE
from planner.io.trajio import atomic_write

#: The per-case panels: (row key, axis label, panel title, log scale).
_CASE_PANELS = (
    ("completion", "completion [-]", "share of the path followed (1 = all)", False),
    ("max_indicator", "largest indicator [-]", "worst indicator J (1 = undesirable)", False),
    ("time_per_sample_ms", "time per sample [ms]", "planning time per path sample", True),
    ("peak_joint_accel_ratio", "peak a / a_max [-]", "peak joint acceleration / limit", True),
)


def _save_png(fig: Any, path: Path) -> Path:
    """Write ``fig`` as PNG atomically and close it."""
    import matplotlib.pyplot as plt

    try:
        return atomic_write(path, lambda fh: fig.savefig(fh, format="png", dpi=110))
    finally:
        plt.close(fig)


def _run_name(result: dict) -> str:
    """``date commit`` of the run, for the titles."""
    return f"{result.get('date', '?')} {result.get('commit', '?')}"


def plot(result: dict, out_dir: Path, stem: str) -> list[Path]:
    """PNG plots beside the JSON: per-case bars, scaling (log-log), controllers vs seeds."""
    import matplotlib

    matplotlib.use("Agg")

    written = []
    run = _run_name(result)
    if result["rows"]:
        written.append(_plot_cases(result, out_dir / f"{stem}-cases.png"))
    if result["scaling"]:
        written.append(_plot_scaling(result["scaling"], out_dir / f"{stem}-scaling.png", run))
    if result["controllers"]:
        written.append(
            _plot_controllers(result["controllers"], out_dir / f"{stem}-controllers.png", run)
        )
    return written


#: Legend names of the suite's methods (the others by their own name, e.g. ``qp-proxqp``).
_METHOD_NAMES = {
    "numik": "numik (numerical IK sample to sample, the baseline)",
    "fixed": "fixed (redundancy held)",
}


def _plot_cases(result: dict, path: Path) -> Path:
    """Bars per case and method: completion, largest indicator, time per sample (with its
    target), peak a/a_max (with the limit)."""
    import matplotlib.pyplot as plt

    rows = result["rows"]
    cases = list(dict.fromkeys(r["case"] for r in rows))
    meths = list(dict.fromkeys(r["method"] for r in rows))
    by = {(r["case"], r["method"]): r for r in rows}
    fig, axes = plt.subplots(
        2, 2, figsize=(max(10, 1.1 * len(cases) + 4), 8.5), layout="constrained"
    )
    x = np.arange(len(cases))
    w = 0.8 / max(len(meths), 1)
    for ax, (key, label, title, log) in zip(axes.ravel(), _CASE_PANELS):
        for j, m in enumerate(meths):
            vals = [by.get((c, m), {}).get(key) for c in cases]
            vals = [np.nan if v is None else v for v in vals]
            ax.bar(x + (j - (len(meths) - 1) / 2) * w, vals, w, label=_METHOD_NAMES.get(m, m))
        if key == "time_per_sample_ms":
            ax.axhline(
                TARGET_MS_PER_SAMPLE,
                color="k",
                ls="--",
                lw=1.0,
                label=f"target {TARGET_MS_PER_SAMPLE:g} ms",
            )
        if key == "peak_joint_accel_ratio":
            ax.axhline(1.0, color="tab:red", ls="--", lw=1.0, label="limit (1)")
        ax.set_title(title, fontsize=10)
        ax.set_xticks(x, cases, rotation=35, ha="right", fontsize=8)
        ax.set_ylabel(label)
        if log:
            ax.set_yscale("log")
        ax.grid(axis="y", alpha=0.3)
        lines = [h for h in ax.get_lines() if not h.get_label().startswith("_")]
        if lines:  # the panel's own target or limit; the methods are named once, below
            ax.legend(handles=lines, fontsize=7, loc="upper left")
    handles, names = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, names, loc="outside lower center", ncol=len(meths), fontsize=8)
    fig.suptitle(f"sprayplan benchmark per case and redundancy method ({_run_name(result)})")
    return _save_png(fig, path)


def _plot_scaling(sc: dict, path: Path, run: str) -> Path:
    """Planning time against path samples (log-log), the fitted power law and the target."""
    import matplotlib.pyplot as plt

    n = np.array([x["samples"] for x in sc["points"]], float)
    t = np.array([x["planning_time_s"] for x in sc["points"]])
    fig, ax = plt.subplots(figsize=(7, 5), constrained_layout=True)
    ax.loglog(n, t, "o-", label=f"measured ({sc.get('method', '?')}, {sc.get('robot', '?')})")
    nn = np.geomspace(n.min(), n.max(), 50)
    ax.loglog(
        nn,
        sc["coefficient_s"] * nn ** sc["exponent"],
        "--",
        label=f"fit: time ~ samples^{sc['exponent']:.3f}",
    )
    ax.loglog(
        nn,
        TARGET_MS_PER_SAMPLE * 1e-3 * nn,
        ":",
        color="k",
        label=f"target {TARGET_MS_PER_SAMPLE:g} ms / sample",
    )
    ax.set_xlabel("path samples [-]")
    ax.set_ylabel("planning time [s]")
    ax.set_title(f"Planner scaling: time against path samples ({run})", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return _save_png(fig, path)


def _controller_pairs(
    ctr: list[dict], seed001: bool
) -> tuple[list[str], list[float], list[float], list[str]]:
    """Labels, our errors and the matching seed's errors (mm, NaN if none) and the seed rows'
    sources, of one error kind: seed 001's mean TCP error (``seed001``) or, for the other
    trajectories, the largest error over the x, y, z axes (seed 000 Table 8)."""

    def error(row: dict) -> float:
        if seed001:
            v = row.get("mean_tcp_error_mm")
        else:
            v = max(row["max_abs_error_mm"].values()) if row.get("max_abs_error_mm") else None
        return np.nan if v is None else float(v)

    labels, ours, seeds, sources = [], [], [], []
    for c in ctr:
        if c["source"] != SOURCE_OURS or c["trajectory"].startswith("s001") != seed001:
            continue
        match = [
            s
            for s in ctr
            if s["source"] != SOURCE_OURS
            and s["trajectory"] == c["trajectory"]
            and s["controller"] == c["controller"]
        ]
        labels.append(f"{c['trajectory']}\n{c['controller']}")
        ours.append(error(c))
        seeds.append(error(match[0]) if match else np.nan)
        if match:
            sources.append(match[0]["source"])
    return labels, ours, seeds, sorted(set(sources))


def _plot_controllers(ctr: list[dict], path: Path, run: str) -> Path:
    """Our controller errors beside the seeds' (log scale): one panel per error kind, so a
    largest-per-axis error and a mean error never share an axis."""
    import matplotlib.pyplot as plt

    kinds = [
        (False, "largest error over x, y, z [mm]", "seed 000 trajectories: max |error| per axis"),
        (True, "mean TCP error [mm]", "seed 001 trajectories: mean TCP position error"),
    ]
    panels = [(k, _controller_pairs(ctr, k[0])) for k in kinds]
    panels = [(k, p) for k, p in panels if p[0]]
    width = max(7, sum(0.9 * len(p[0]) + 2 for _, p in panels))
    fig, axes = plt.subplots(1, len(panels), figsize=(width, 5), constrained_layout=True)
    for ax, ((_, ylabel, title), (labels, ours, seeds, sources)) in zip(
        np.atleast_1d(axes), panels
    ):
        x = np.arange(len(labels))
        ax.bar(x - 0.2, ours, 0.4, label=SOURCE_OURS)
        seed_name = "; ".join(sources) if sources else "seed (none reported)"
        ax.bar(x + 0.2, seeds, 0.4, label=seed_name)
        ax.set_xticks(x, labels, fontsize=7)
        ax.set_yscale("log")
        ax.set_ylabel(ylabel)
        ax.set_title(title, fontsize=10)
        ax.legend(fontsize=7)
        ax.grid(axis="y", alpha=0.3)
    fig.suptitle(f"Tracking error of the controllers, ours beside the seeds' ({run})")
    return _save_png(fig, path)


__all__ = ["plot"]
