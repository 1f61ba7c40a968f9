"""The interface every deposition model implements: a spray footprint on the reference plane.

A model describes where the paint of a gun lands on a plane normal to the spray axis at the gun's
reference standoff: a density ``f(u, v)`` (1/m^2, integrating to 1 over the plane), with ``u``
along the footprint's major axis and ``v`` along its minor axis (m).  The gun
(:class:`planner.coat.gun.GunParameters`) scales it by the solids flow and carries it to other
distances and incidences (:mod:`planner.coat.deposit`).  A new model is one file with one class.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

__all__ = ["DepositionModel"]


@runtime_checkable
class DepositionModel(Protocol):
    """A footprint density at the reference standoff (SI units).

    Attributes
    ----------
    name : str
        The model's name in gun files (``"gaussian"``, ``"double_beta"``).
    stripe_fields : tuple[str, ...]
        The fields a stripe (thickness across one stroke) identifies: the shape across the stroke.
    """

    name: str
    stripe_fields: tuple[str, ...]

    def density(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Footprint density, 1/m^2, at major/minor coordinates ``u``, ``v`` (m)."""
        ...

    def line_integral(self, u: np.ndarray) -> np.ndarray:
        """``integral f(u, v) dv``, 1/m: a stripe's cross-section at offset ``u`` (m) across it,
        per unit of solids volume per unit length of stroke (the fan's major axis across)."""
        ...

    def reach(self) -> tuple[float, float]:
        """Half extents (major, minor), m, beyond which the density is zero or negligible."""
        ...

    def resolution(self) -> float:
        """A length, m, that resolves the footprint along either axis (time steps follow it)."""
        ...

    def to_edge(self, standoff: float) -> dict[str, float]:
        """The parameters in gun-file units (mm, deg) at the reference ``standoff`` (m)."""
        ...
