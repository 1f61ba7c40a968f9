"""One violation record: what every check returns, and what the report lists."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Violation"]


@dataclass(frozen=True)
class Violation:
    """One violation episode: consecutive samples of one quantity of one joint over its limit.

    Attributes
    ----------
    time : float
        s; the first sample at which the violation is evident (for a difference: the last sample
        of its stencil).
    joint : str | None
        Joint name (``q1``...), None for time, path and scene violations.
    quantity : str
        ``finite``, ``time``, ``position``, ``velocity``, ``acceleration``, ``jerk``,
        ``consistency``, ``path``, ``collision`` or ``clearance`` (below the scene's margin).
    value : float
        The worst value of the episode (SI: rad, rad/s, ..., m, s; signed).
    limit : float
        The limit it is compared with (SI; the bound that was crossed).
    message : str
        One line naming all of the above, the method and the episode's extent.
    method : str
        ``given`` (a column of the file), ``fd(q)`` / ``fd(qd)`` / ``fd(qdd)`` (differences of a
        column), ``q~qd`` / ``qd~qdd`` (consistency), ``waypoint`` / ``deviation`` (path),
        ``scene``.
    joint_index : int | None
        Column of the joint (0-based), None where ``joint`` is None.
    t_end : float
        s; the last sample of the episode.
    """

    time: float
    joint: str | None
    quantity: str
    value: float
    limit: float
    message: str
    method: str = "given"
    joint_index: int | None = None
    t_end: float = float("nan")
