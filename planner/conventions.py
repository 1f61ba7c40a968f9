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
