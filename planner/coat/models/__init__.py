"""Deposition models: one class per file behind :class:`~planner.coat.models.base.DepositionModel`.

Add a model: a frozen dataclass in a new file with ``density``, ``line_integral``, ``reach``,
``resolution`` and ``to_edge``, and its name in :data:`MODELS`.
"""

from __future__ import annotations

from planner.coat.models.base import DepositionModel
from planner.coat.models.double_beta import DoubleBeta
from planner.coat.models.gaussian import Gaussian

#: Model classes by the name a gun file gives.
MODELS = {"gaussian": Gaussian, "double_beta": DoubleBeta}

__all__ = ["DepositionModel", "Gaussian", "DoubleBeta", "MODELS"]
