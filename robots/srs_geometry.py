"""Link lengths of the SRS arm and the checks of the arguments of :mod:`robots.srs`.

What enters: user values (lengths in m, joint angles and arm angles in rad, poses as 4x4
homogeneous transforms in m).  What leaves: validated float arrays, or an
:class:`~robots.errors.InputError` / :class:`~robots.errors.PoseError` naming the argument.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from robots.arrays import float_array
from robots.errors import InputError, PoseError

__all__ = ["SRSGeometry", "SEED_000_GEOMETRY"]

# assumption: tolerance on |R^T R - I| (max entry) and on the bottom row of a pose.
_ORTHO_TOL = 1e-6
_BOTTOM_TOL = 1e-9
#: Message of a pose numpy cannot convert (a :func:`~robots.arrays.float_array` template).
NOT_A_POSE = "expected a real array of shape (..., 4, 4), found {value!r}"


@dataclass(frozen=True)
class SRSGeometry:
    """Link lengths of the SRS arm (seed 000, Table 4 / Fig. 4).

    Parameters
    ----------
    l_bs
        Base to shoulder, DH ``d_1`` (m).
    l_se
        Shoulder to elbow, DH ``d_3`` (m).
    l_ew
        Elbow to wrist, DH ``d_5`` (m).
    l_wt
        Wrist to flange, DH ``d_7`` (m).
    """

    l_bs: float
    l_se: float
    l_ew: float
    l_wt: float

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            try:
                x = float(value)
            except (TypeError, ValueError):
                raise InputError(
                    f"expected a positive finite length in m, found {value!r}",
                    source="SRSGeometry",
                    where=f.name,
                ) from None
            if not (math.isfinite(x) and x > 0.0):
                raise InputError(
                    f"expected a positive finite length in m, found {x!r}",
                    source="SRSGeometry",
                    where=f.name,
                )
            object.__setattr__(self, f.name, x)


# seed 000, Sec. 3.3 (text under Table 4): l_bs = 422, l_se = 760, l_ew = 516, l_wt = 360 mm.
SEED_000_GEOMETRY = SRSGeometry(l_bs=0.422, l_se=0.760, l_ew=0.516, l_wt=0.360)


# ----------------------------------------------------------------------------------------------
# Input validation
# ----------------------------------------------------------------------------------------------


def _check_geom(geom: Any) -> SRSGeometry:
    if not isinstance(geom, SRSGeometry):
        raise InputError(f"expected an SRSGeometry, found {type(geom).__name__}", where="geom")
    return geom


def _as_q(q: Any, name: str = "q") -> np.ndarray:
    a = float_array(
        q, "expected a real array of shape (..., 7) in rad, found {value!r}", where=name
    )
    if a.ndim < 1 or a.shape[-1] != 7:
        raise InputError(f"expected shape (..., 7) in rad, found shape {a.shape}", where=name)
    if not np.all(np.isfinite(a)):
        raise InputError("expected finite joint angles, found NaN or inf", where=name)
    return a


def _as_pose(T: Any, name: str = "T") -> np.ndarray:
    """Validate a batch of homogeneous transforms (..., 4, 4)."""
    a = float_array(T, NOT_A_POSE, where=name, error=PoseError)
    if a.ndim < 2 or a.shape[-2:] != (4, 4):
        raise PoseError(f"expected shape (..., 4, 4), found shape {a.shape}", where=name)
    if not np.all(np.isfinite(a)):
        raise PoseError("expected a finite transform, found NaN or inf", where=name)
    bottom = a[..., 3, :] - np.array([0.0, 0.0, 0.0, 1.0])
    if a.size and np.max(np.abs(bottom)) > _BOTTOM_TOL:
        raise PoseError(
            f"expected bottom row [0, 0, 0, 1], found max deviation {np.max(np.abs(bottom)):.3g}",
            where=name,
        )
    if a.size:
        c = np.moveaxis(a[..., :3, :3], (-2, -1), (0, 1))
        cols = [(c[0, j], c[1, j], c[2, j]) for j in range(3)]
        err = 0.0
        for i in range(3):
            for j in range(i, 3):
                dot = cols[i][0] * cols[j][0] + cols[i][1] * cols[j][1] + cols[i][2] * cols[j][2]
                err = max(err, float(np.max(np.abs(dot - (1.0 if i == j else 0.0)))))
        x, y, z = cols
        det = (
            (x[1] * y[2] - x[2] * y[1]) * z[0]
            + (x[2] * y[0] - x[0] * y[2]) * z[1]
            + (x[0] * y[1] - x[1] * y[0]) * z[2]
        )
        if err > _ORTHO_TOL or np.any(det <= 0.0):
            raise PoseError(
                f"expected a proper rotation block (|R^T R - I| <= {_ORTHO_TOL:g}, "
                f"det > 0), found |R^T R - I| = {err:.3g}, min det = {np.min(det):.3g}",
                where=name,
            )
    return a


def _pose_py(T: np.ndarray, name: str = "T") -> list[list[float]]:
    """Scalar-path validation of one (4, 4) pose; same rules as :func:`_as_pose`."""
    t = T.tolist()
    flat = t[0] + t[1] + t[2] + t[3]
    if not all(math.isfinite(x) for x in flat):
        raise PoseError("expected a finite transform, found NaN or inf", where=name)
    dev = max(abs(t[3][0]), abs(t[3][1]), abs(t[3][2]), abs(t[3][3] - 1.0))
    if dev > _BOTTOM_TOL:
        raise PoseError(
            f"expected bottom row [0, 0, 0, 1], found max deviation {dev:.3g}", where=name
        )
    c = [(t[0][j], t[1][j], t[2][j]) for j in range(3)]
    err = 0.0
    for i in range(3):
        for j in range(i, 3):
            dot = c[i][0] * c[j][0] + c[i][1] * c[j][1] + c[i][2] * c[j][2]
            err = max(err, abs(dot - (1.0 if i == j else 0.0)))
    a, b, e = c
    det = (
        (a[1] * b[2] - a[2] * b[1]) * e[0]
        + (a[2] * b[0] - a[0] * b[2]) * e[1]
        + (a[0] * b[1] - a[1] * b[0]) * e[2]
    )
    if err > _ORTHO_TOL or det <= 0.0:
        raise PoseError(
            f"expected a proper rotation block (|R^T R - I| <= {_ORTHO_TOL:g}, "
            f"det > 0), found |R^T R - I| = {err:.3g}, det = {det:.3g}",
            where=name,
        )
    return t


def _as_psi(psi: Any) -> np.ndarray:
    a = float_array(psi, "expected a real array of arm angles in rad, found {value!r}", where="psi")
    if not np.all(np.isfinite(a)):
        raise InputError("expected finite arm angles, found NaN or inf", where="psi")
    return a
