"""Speed is a requirement: the slow sections of a plan's spraying parts below the lowest allowed
share of the commanded speed, as failure entries.

In: a stroke's slow sections as report entries (``s_start_mm``, ``s_end_mm``, ``speed_ratio``,
``joint``, ``limit``: :func:`planner.timing.join.time_and_join`), the range of the stroke where the
gun sprays (mm; a split stroke's overruns are outside it), the lowest allowed ratio and, for a
section at a corner the sizing could not fix, what that corner needs.  Out: one failure entry per
section below the ratio (``stage`` "speed"), and the lowest ratio on the spraying part.  Stops at
stop corners are not slow sections (the timing lists them apart), so they never count here.
"""

from __future__ import annotations

__all__ = ["spraying_sections", "speed_failures"]


def spraying_sections(sections: list[dict], spray_mm: tuple[float, float] | None) -> list[dict]:
    """The sections that overlap the spraying range ``spray_mm`` (all with None)."""
    if spray_mm is None:
        return list(sections)
    a, b = spray_mm
    return [x for x in sections if x["s_end_mm"] > a + 1e-9 and x["s_start_mm"] < b - 1e-9]


def speed_failures(
    stroke: int, sections: list[dict], min_ratio: float, corner_notes: dict[int, str]
) -> list[dict]:
    """Failure entries of the sections of stroke ``stroke`` (from 1) below ``min_ratio``.

    ``corner_notes`` maps a section's position in ``sections`` to a sentence on the corner it
    lies at (what its blend needs against what the joints allow), added to the reason.
    """
    out = []
    for k, x in enumerate(sections):
        if x["speed_ratio"] >= min_ratio:
            continue
        reason = (
            f"spray speed {100 * x['speed_ratio']:.1f} % of commanded from "
            f"{x['s_start_mm']:.1f} to {x['s_end_mm']:.1f} mm along stroke {stroke} "
            f"({x['joint']} {x['limit']} limit), below the required {100 * min_ratio:g} % "
            "(min_speed_ratio)"
        )
        if k in corner_notes:
            reason += "; " + corner_notes[k]
        out.append(
            {
                "stage": "speed",
                "stroke": stroke,
                "s_start_mm": x["s_start_mm"],
                "s_end_mm": x["s_end_mm"],
                "speed_ratio": x["speed_ratio"],
                "joint": x["joint"],
                "limit": x["limit"],
                "min_speed_ratio": min_ratio,
                "reason": reason,
            }
        )
    return out
