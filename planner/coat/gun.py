"""The spray gun: how much solid paint it sends and where (a deposition model at a standoff)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from planner.coat.models import DepositionModel, Gaussian
from robots.errors import InputError

__all__ = ["GunParameters"]

#: Paint flow rate, m^3/s. assumption: 150 ml/min, a usual air-spray gun's fluid delivery
#: (the bundled shell example calibrates it, planner/examples/gun.toml).
DEFAULT_FLOW = 150e-6 / 60.0
#: Volume share of solids in the wet paint. assumption: 30 % (a solvent-borne base coat).
DEFAULT_SOLIDS = 0.30
#: Share of the sprayed solids that lands on the part. assumption: 50 % (air spray, 30-60 %).
DEFAULT_EFFICIENCY = 0.50
#: Reference gun-to-part distance, m. assumption: 200 mm, the bundled shell job's standoff.
DEFAULT_STANDOFF = 0.20
#: Footprint at the reference standoff, m. assumption: a fan 4 sigma = 100 mm wide across the
#: stroke and 50 mm along it (sigma 25 and 12.5 mm).
DEFAULT_SIGMAS = (0.025, 0.0125)


@dataclass(frozen=True)
class GunParameters:
    """A gun's solids flow and footprint (SI).

    Attributes
    ----------
    flow_rate : float
        Wet paint flow, m^3/s.
    solids_fraction : float
        Volume fraction of solids in the paint, in (0, 1].
    transfer_efficiency : float
        Share of the solids that lands, in (0, 1].
    standoff : float
        Reference standoff at which ``model`` describes the footprint, m.
    model : DepositionModel
        The footprint on the plane normal to the spray axis at ``standoff``.
    fan : str
        ``"across"``: the major axis across the direction of travel (a fan held across the
        stroke); ``"tool_x"``: along the TCP x axis.
    """

    flow_rate: float = DEFAULT_FLOW
    solids_fraction: float = DEFAULT_SOLIDS
    transfer_efficiency: float = DEFAULT_EFFICIENCY
    standoff: float = DEFAULT_STANDOFF
    model: DepositionModel = field(default_factory=lambda: Gaussian(*DEFAULT_SIGMAS))
    fan: str = "across"

    def __post_init__(self) -> None:
        checks = (
            ("flow_rate", self.flow_rate, 0.0, 1e-2),
            ("solids_fraction", self.solids_fraction, 0.0, 1.0),
            ("transfer_efficiency", self.transfer_efficiency, 0.0, 1.0),
            ("standoff", self.standoff, 0.0, 10.0),
        )
        for key, v, lo, hi in checks:
            ok = isinstance(v, (int, float)) and math.isfinite(v) and lo < v <= hi
            if not ok:
                raise InputError(f"expected {key} in ({lo:g}, {hi:g}], found {v!r}", where=key)
        if not isinstance(self.model, DepositionModel):
            raise InputError(f"expected a deposition model, found {self.model!r}", where="model")
        if self.fan not in ("across", "tool_x"):
            raise InputError(f"expected fan across or tool_x, found {self.fan!r}", where="fan")

    @property
    def solids_rate(self) -> float:
        """Solids volume that lands per second on a surface that catches it all, m^3/s."""
        return self.flow_rate * self.solids_fraction * self.transfer_efficiency
