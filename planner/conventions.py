"""Numbers that hold across the whole pipeline, defined once.

Every stage and every edge (job files, the command line, the outputs) takes these from here.
"""

from typing import Final

#: Control (sample) rate of the joint references, Hz: seed 000 Table 7 (250 Hz).
DEFAULT_RATE_HZ: Final[float] = 250.0
