"""The clearance figures and failure entries of a plan's report, from a :class:`Validation`.

In: a :class:`~planner.collision.certify.Validation` of the sampled output, a ``locate`` callable
naming the stroke or move that holds a time (the pipeline's, from the timing stage's spans) and
the clearance rule.  Out: the ``report.json`` figures (mm, s) and the failure entry, if any.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from planner.collision.certify import Validation

__all__ = ["clearance_report"]

#: ``locate(t)``: (``{"stroke": i}`` or ``{"move": name}``, the words for it) of a time t (s).
Locate = Callable[[float], tuple[dict, str]]


def clearance_report(val: Validation, locate: Locate, rule: str) -> tuple[dict, dict | None]:
    """Report figures and failure entry of a validated output.

    Parameters
    ----------
    val
        Validated with the margin the plan was asked to keep (``val.margin``, m).
    locate
        Names the stroke or move of a time.
    rule
        ``"refuse"``: a clearance below the margin is a failure; ``"warn"``: the figures get
        ``clearance_warning``.

    Returns
    -------
    figures, failure
        ``min_clearance_mm``, ``clearance_lower_bound_mm``, ``closest_pair``, ``closest_time_s``,
        ``clearance_margin_mm``, ``clearance_rule`` (and ``collision`` or ``clearance_warning``);
        the failure entry (None when the output is collision free and, under ``"refuse"``, keeps
        the margin).
    """
    figures = {
        "min_clearance_mm": float(val.min_clearance * 1000.0),
        "clearance_lower_bound_mm": float(val.lower_bound * 1000.0),
        "closest_pair": list(val.closest_pair) if val.closest_pair else None,
        "closest_time_s": float(val.closest_time),
        "clearance_margin_mm": float(val.margin * 1000.0),
        "clearance_rule": rule,
    }
    if not val.collision_free:
        figures["collision"] = _collision_entry(val, locate)
        return figures, figures["collision"]
    if not val.below_margin:
        return figures, None
    where, name = locate(val.closest_time)
    entry = {
        **where,
        "pair": figures["closest_pair"],
        "time_s": figures["closest_time_s"],
        "min_clearance_mm": figures["min_clearance_mm"],
        "clearance_margin_mm": figures["clearance_margin_mm"],
        "reason": f"clearance {figures['min_clearance_mm']:.1f} mm of "
        f"{' with '.join(figures['closest_pair'] or [])} at t = {val.closest_time:.3f} s "
        f"({name}) is below the clearance margin {figures['clearance_margin_mm']:.1f} mm",
    }
    if rule == "warn":
        figures["clearance_warning"] = entry["reason"]
        return figures, None
    return figures, entry


def _collision_entry(val: Validation, locate: Locate) -> dict:
    """The failure entry of an output that is not collision free: the pair of the deepest
    penetration of the first contact, at the stroke or move of that time (or the first
    uncertified span)."""
    c = val.collision
    if c is None:
        a, b = val.uncertified[0] if val.uncertified else (val.closest_time, val.closest_time)
        where, name = locate(a)
        return {
            **where,
            "time_s": float(a),
            "reason": f"clearance not certified between samples from t = {a:.3f} s to "
            f"{b:.3f} s ({name})",
        }
    when = c.deepest_time if np.isfinite(c.deepest_time) else c.time
    where, name = locate(when)
    return {
        **where,
        "pair": list(c.pair),
        "time_s": float(c.time),
        "deepest_time_s": float(when),
        "depth_mm": float(c.depth * 1000.0),
        "reason": f"collision of {c.pair[0]} with {c.pair[1]} on {name}: depth "
        f"{c.depth * 1000.0:.1f} mm at t = {when:.3f} s (contact from t = {c.time:.3f} s)",
    }


def stroke_clearance(scene, strokes: list[tuple[int, np.ndarray]], margin: float, report: dict):
    """Clearance of the stroke samples of an infeasible plan (no trajectory to validate), into
    ``report``: ``strokes`` holds (stroke number from 1, (N, dof) joint values, NaN where none)
    and ``margin`` (m) is the clearance asked for; a contact adds a failure naming the stroke,
    the sample and the deepest pair."""
    best = (np.inf, None, None, None)
    for number, q in strokes:
        ok = ~np.isnan(q).any(axis=1)
        if not ok.any():
            continue
        d, pair, _ = scene.distances(q[ok])
        k = int(np.argmin(d))
        if d[k] < best[0]:
            best = (float(d[k]), number, int(np.nonzero(ok)[0][k]), pair[k])
    if best[1] is None:
        return
    names = scene.pair_names[best[3]] if best[3] is not None else None
    report["min_clearance_mm"] = best[0] * 1000.0
    report["closest_pair"] = list(names) if names is not None else None
    report["clearance_margin_mm"] = margin * 1000.0
    if best[0] < 0:
        report["collision"] = {
            "stroke": best[1],
            "sample": best[2],
            "pair": report["closest_pair"],
            "depth_mm": -best[0] * 1000.0,
            "reason": f"stroke {best[1]} sample {best[2]}: "
            f"{' with '.join(report['closest_pair'] or [])} "
            f"penetrate by {-best[0] * 1000.0:.1f} mm",
        }
        report["failure"] = list(report.get("failure", [])) + [report["collision"]]
