"""The suite's PNG plots: per-case bars, planner scaling (log-log), controllers beside the seeds.

In: a suite result (:func:`benchmarks.suite.run`), a directory and a file stem.  Out: the PNG
files written (``<stem>-cases.png``, ``-scaling.png``, ``-controllers.png``; each only when its
part of the result is present).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.controllers import SOURCE_OURS
from benchmarks.targets import TARGET_MS_PER_SAMPLE
from planner.io.trajio import atomic_write


def _save_png(fig: Any, path: Path) -> Path:
    """Write ``fig`` as PNG atomically and close it."""
    import matplotlib.pyplot as plt

    try:
        return atomic_write(path, lambda fh: fig.savefig(fh, format="png", dpi=110))
    finally:
        plt.close(fig)


def plot(result: dict, out_dir: Path, stem: str) -> list[Path]:
    """PNG plots beside the JSON: per-case bars, scaling (log-log), controllers vs seeds."""
    import matplotlib

    matplotlib.use("Agg")

    written = []
    if result["rows"]:
        written.append(_plot_cases(result, out_dir / f"{stem}-cases.png"))
    if result["scaling"]:
        written.append(_plot_scaling(result["scaling"], out_dir / f"{stem}-scaling.png"))
    if result["controllers"]:
        written.append(
            _plot_controllers(result["controllers"], out_dir / f"{stem}-controllers.png")
        )
    return written


def _plot_cases(result: dict, path: Path) -> Path:
    """Bars per case and method: completion, largest indicator, time per sample, peak a/a_max."""
    import matplotlib.pyplot as plt

    rows = result["rows"]
    cases = list(dict.fromkeys(r["case"] for r in rows))
    meths = list(dict.fromkeys(r["method"] for r in rows))
    by = {(r["case"], r["method"]): r for r in rows}
    panels = [
        ("completion", "completion [-]", False),
        ("max_indicator", "largest indicator J", False),
        ("time_per_sample_ms", "planning time per sample [ms]", True),
        ("peak_joint_accel_ratio", "peak a / a_max needed", True),
    ]
    fig, axes = plt.subplots(
        2, 2, figsize=(max(10, 1.1 * len(cases) + 4), 8), constrained_layout=True
    )
    x = np.arange(len(cases))
    w = 0.8 / max(len(meths), 1)
    for ax, (key, label, log) in zip(axes.ravel(), panels):
        for j, m in enumerate(meths):
            vals = [by.get((c, m), {}).get(key) for c in cases]
            vals = [np.nan if v is None else v for v in vals]
            ax.bar(x + (j - (len(meths) - 1) / 2) * w, vals, w, label=m)
        ax.set_xticks(x, cases, rotation=35, ha="right", fontsize=8)
        ax.set_ylabel(label)
        if log:
            ax.set_yscale("log")
        ax.grid(axis="y", alpha=0.3)
    axes[0, 0].legend(fontsize=7, ncol=2)
    fig.suptitle(f"sprayplan benchmark {result['date']} {result['commit']}")
    return _save_png(fig, path)


def _plot_scaling(sc: dict, path: Path) -> Path:
    """Planning time against path samples (log-log), the fitted power law and 0.5 ms / sample."""
    import matplotlib.pyplot as plt

    n = np.array([x["samples"] for x in sc["points"]], float)
    t = np.array([x["planning_time_s"] for x in sc["points"]])
    fig, ax = plt.subplots(figsize=(6, 4.5), constrained_layout=True)
    ax.loglog(n, t, "o-", label="measured")
    nn = np.geomspace(n.min(), n.max(), 50)
    ax.loglog(
        nn,
        sc["coefficient_s"] * nn ** sc["exponent"],
        "--",
        label=f"fit: exponent {sc['exponent']:.3f}",
    )
    ax.loglog(nn, TARGET_MS_PER_SAMPLE * 1e-3 * nn, ":", label="0.5 ms / sample")
    ax.set_xlabel("path samples")
    ax.set_ylabel("planning time [s]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    return _save_png(fig, path)


def _controller_pairs(ctr: list[dict]) -> tuple[list[str], list[float], list[float]]:
    """Labels and errors (mm) of our controller rows and of the matching seed rows (NaN if none).

    The error is seed 001's mean TCP error on its trajectories, else the largest per-axis error.
    """
    labels, ours, seeds = [], [], []
    for c in ctr:
        if c["source"] != SOURCE_OURS:
            continue
        match = [
            s
            for s in ctr
            if s["source"] != SOURCE_OURS
            and s["trajectory"] == c["trajectory"]
            and s["controller"] == c["controller"]
        ]
        val = (
            c["mean_tcp_error_mm"]
            if c["trajectory"].startswith("s001")
            else (max(c["max_abs_error_mm"].values()) if c.get("max_abs_error_mm") else None)
        )
        sval = None
        if match:
            s = match[0]
            sval = (
                s["mean_tcp_error_mm"]
                if c["trajectory"].startswith("s001")
                else (max(s["max_abs_error_mm"].values()))
            )
        labels.append(f"{c['trajectory']}\n{c['controller']}")
        ours.append(np.nan if val is None else val)
        seeds.append(np.nan if sval is None else sval)
    return labels, ours, seeds


def _plot_controllers(ctr: list[dict], path: Path) -> Path:
    """Bars of our controller errors beside the seeds' (log scale)."""
    import matplotlib.pyplot as plt

    labels, ours, seeds = _controller_pairs(ctr)
    fig, ax = plt.subplots(figsize=(max(7, 0.9 * len(labels) + 2), 4.5), constrained_layout=True)
    x = np.arange(len(labels))
    ax.bar(x - 0.2, ours, 0.4, label=SOURCE_OURS)
    ax.bar(x + 0.2, seeds, 0.4, label="seed (hardware or their simulation)")
    ax.set_xticks(x, labels, fontsize=7)
    ax.set_yscale("log")
    ax.set_ylabel("error [mm] (s000: max per axis; s001: mean TCP)")
    ax.legend()
    ax.grid(axis="y", alpha=0.3)
    return _save_png(fig, path)


__all__ = ["plot"]
