"""The terms of the stroke QP, each one small object used by ``build_qp`` and the objective.

In: a ``Linearisation`` of the stroke's knots (for the QP) or a ``PathState`` (for the
objective's value).  Out: quadratic cost blocks (:data:`COSTS`), linearised limit rows
(:data:`ROWS`), the elastic slack, the bounds on the step (trust region, rail range), and the indicator residuals.
A new term is one small class in its own module, appended to its list here.
"""

from planner.redundancy.terms.acceleration import RedundancyAcceleration
from planner.redundancy.terms.base import (
    CostTerm,
    Linearisation,
    PathState,
    Quadratic,
    RowBlock,
    RowTerm,
    trapezoid_weights,
)
from planner.redundancy.terms.clearance import ClearanceRows
from planner.redundancy.terms.elastic import ElasticSlack
from planner.redundancy.terms.indicator_cost import IndicatorCost
from planner.redundancy.terms.indicator_residuals import RESIDUALS, indicator_terms, residuals
from planner.redundancy.terms.indicator_squares import IndicatorSquares
from planner.redundancy.terms.joint_position import JointPositionLimits
from planner.redundancy.terms.joint_speed import JointSpeedLimits
from planner.redundancy.terms.proximal import Proximal
from planner.redundancy.terms.rail_acceleration import RailAcceleration
from planner.redundancy.terms.rail_range import RailRange
from planner.redundancy.terms.rail_speed import RailSpeed
from planner.redundancy.terms.rate import RedundancyRate
from planner.redundancy.terms.soft_threshold import SoftThresholdHinge
from planner.redundancy.terms.trust_region import TrustRegion

#: The objective's terms, in the order their blocks are summed (the sums' order is kept).
COSTS: tuple[CostTerm, ...] = (
    IndicatorCost(),
    RedundancyRate(),
    RedundancyAcceleration(),
    Proximal(),
)
#: The limit rows, in the order they are stacked.
ROWS: tuple[RowTerm, ...] = (
    JointPositionLimits(),
    JointSpeedLimits(),
    RailSpeed(),
    RailAcceleration(),
    ClearanceRows(),
)
#: The slack of the elastic rows.
ELASTIC = ElasticSlack()
#: The bounds on the step: the trust region, then the rail's travel inside it.
TRUST_REGION = TrustRegion()
RAIL_RANGE = RailRange()
#: The clearance rows' term (also the clearance shortfall in the objective's value).
CLEARANCE = ROWS[-1]

__all__ = [
    "CLEARANCE",
    "COSTS",
    "ELASTIC",
    "RAIL_RANGE",
    "RESIDUALS",
    "ROWS",
    "TRUST_REGION",
    "ClearanceRows",
    "CostTerm",
    "ElasticSlack",
    "IndicatorCost",
    "IndicatorSquares",
    "JointPositionLimits",
    "JointSpeedLimits",
    "Linearisation",
    "PathState",
    "Proximal",
    "Quadratic",
    "RailAcceleration",
    "RailRange",
    "RailSpeed",
    "RedundancyAcceleration",
    "RedundancyRate",
    "RowBlock",
    "RowTerm",
    "SoftThresholdHinge",
    "TrustRegion",
    "indicator_terms",
    "residuals",
    "trapezoid_weights",
]
