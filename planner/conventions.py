"""Numbers that hold across the whole pipeline, defined once.

Every stage and every edge (job files, the command line, the outputs) takes these from here.
"""

from typing import Final

#: Control (sample) rate of the joint references, Hz: seed 000 Table 7 (250 Hz).
DEFAULT_RATE_HZ: Final[float] = 250.0

#: Largest |coordinate| accepted at any edge (waypoints, jobs, scenes), mm.  assumption: no spray
#: cell is larger than 1 km; the bound keeps squares of coordinates finite (1e300 mm would
#: overflow to inf) and distances meaningful.
MAX_ABS_MM: Final[float] = 1e6

#: Largest trajectory.csv (bytes) that the readers (planner.io.trajio for simulate, the checker's
#: planner.checks.parse) accept and the planner writes.  assumption: 256 MB, about 30 min of a
#: 7-axis robot at 250 Hz (a row of 22 values at 17 digits is ~320 bytes).
TRAJECTORY_MAX_BYTES: Final[int] = 256_000_000
#: Largest number of trajectory samples read or written.  assumption: 5.5 h at 250 Hz.
TRAJECTORY_MAX_SAMPLES: Final[int] = 5_000_000
#: Longest text of one value of trajectory.csv (``%.17g``: sign, 17 digits, point, ``e-308``)
#: plus its separator, so the planner bounds a file's size before writing it.
TRAJECTORY_VALUE_CHARS: Final[int] = 25

#: Largest job TOML read (bytes), by the job reader (planner.io.job) and the scene reader
#: (planner.io.scene) alike.  assumption: 1 MB, far above a hand-written job file.
MAX_JOB_BYTES: Final[int] = 1_000_000


#: The event columns after the joints: ``stroke`` (1-based stroke index, 0 between strokes) and
#: ``gun`` (1 while spraying, else 0).  Files written before them (without) are still read.
TRAJECTORY_EVENT_COLUMNS: Final[tuple[str, ...]] = ("stroke", "gun")


def trajectory_columns(dof: int, events: bool = True) -> list[str]:
    """The columns of a trajectory file with ``dof`` joints: t, q1..qN, qd1..qdN, qdd1..qddN,
    then (``events``) stroke, gun.

    The file format's one definition: the writer (planner.io.trajio) and the independent checker
    (planner.checks.parse) each read and write the numbers with their own code.  Joint values
    are the controller's (``robots.joint_convention``).
    """
    return (
        ["t"]
        + [f"q{i + 1}" for i in range(dof)]
        + [f"qd{i + 1}" for i in range(dof)]
        + [f"qdd{i + 1}" for i in range(dof)]
        + (list(TRAJECTORY_EVENT_COLUMNS) if events else [])
    )
