"""Argument checks shared by the pattern generators: 3-vectors, positive and finite numbers.

In: what a caller (a job file, a test) passed.  Out: floats and float arrays, or an
:class:`~robots.errors.InputError` naming the argument.
"""

from __future__ import annotations

import math

import numpy as np

from robots.arrays import float_array
from robots.errors import InputError

__all__ = ["vec3", "positive", "finite", "orthogonal", "speed_arg"]


def vec3(value: object, name: str, *, unit: bool = False) -> np.ndarray:
    """A finite 3-vector (normalised if ``unit``) or InputError naming ``name``."""
    v = float_array(
        value, "expected a 3-vector of numbers for {where}, found {value!r}", where=name
    )
    if v.shape != (3,):
        raise InputError(f"expected a 3-vector for {name}, found shape {v.shape}", where=name)
    if not np.isfinite(v).all():
        raise InputError(f"expected finite values in {name}, found {v.tolist()}", where=name)
    if unit:
        n = float(np.linalg.norm(v))
        if n <= 1e-12:
            raise InputError(
                f"expected a non-zero direction for {name}, found {v.tolist()}", where=name
            )
        v = v / n
    return v


def positive(value: object, name: str, *, allow_zero: bool = False) -> float:
    """A finite number > 0 (>= 0 if ``allow_zero``) or InputError naming ``name``."""
    v = _number(value, name)
    if not math.isfinite(v) or v < 0.0 or (v == 0.0 and not allow_zero):
        raise InputError(
            f"expected a finite {name} {'>=' if allow_zero else '>'} 0, found {value!r}", where=name
        )
    return v


def finite(value: object, name: str) -> float:
    """A finite number or InputError naming ``name``."""
    v = _number(value, name)
    if not math.isfinite(v):
        raise InputError(f"expected a finite {name}, found {value!r}", where=name)
    return v


def _number(value: object, name: str) -> float:
    """``float(value)`` or InputError naming ``name``."""
    try:
        return float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InputError(f"expected a number for {name}, found {value!r}", where=name) from None


def orthogonal(a: np.ndarray, b: np.ndarray, na: str, nb: str) -> None:
    """InputError unless the unit vectors ``a`` (named ``na``) and ``b`` (``nb``) are perpendicular."""
    if abs(float(a @ b)) > 1e-9:
        raise InputError(
            f"expected {na} perpendicular to {nb}, found cos = {float(a @ b):.3g}", where=nb
        )


def speed_arg(speed: float | None) -> float | None:
    """A TCP speed > 0, m/s, or None (the job default)."""
    return None if speed is None else positive(speed, "speed")
