"""Gun files (TOML) and the ``[gun]`` table of a job: a gun's flow and footprint.

Units at this edge: ml/min, mm, deg (converted to SI on reading).

```toml
# a gun file (or the same keys in a job's [gun] table)
model = "gaussian"           # gaussian | double_beta
flow_ml_min = 150.0          # wet paint flow
solids_fraction = 0.30       # volume share of solids in the paint, (0, 1]
transfer_efficiency = 0.50   # share of the solids that lands, (0, 1]
standoff_mm = 200.0          # reference standoff of the footprint below
fan = "across"               # across (major axis across the travel) | tool_x
sigma_major_mm = 25.0        # gaussian: standard deviations at the reference standoff
sigma_minor_mm = 12.5
angle_major_deg = 30.0       # double_beta: full spray angles at the reference standoff
angle_minor_deg = 15.0
beta1 = 2.0                  # double_beta: exponents across the major / minor axis, >= 1
beta2 = 2.0
```
Keys left out take the defaults of :mod:`planner.coat.gun` (assumptions).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from planner.coat import DoubleBeta, Gaussian, GunParameters
from planner.coat.gun import (
    DEFAULT_EFFICIENCY,
    DEFAULT_FLOW,
    DEFAULT_SIGMAS,
    DEFAULT_SOLIDS,
    DEFAULT_STANDOFF,
)
from planner.io.trajio import atomic_write_text
from robots.errors import InputError
from robots.textfile import read_toml

__all__ = ["read_gun", "gun_from_table", "gun_toml", "write_gun", "GUN_KEYS"]

MAX_GUN_BYTES = 100_000
GUN_KEYS = {
    "model",
    "flow_ml_min",
    "solids_fraction",
    "transfer_efficiency",
    "standoff_mm",
    "fan",
    "sigma_major_mm",
    "sigma_minor_mm",
    "angle_major_deg",
    "angle_minor_deg",
    "beta1",
    "beta2",
    "name",
    "description",
}
#: double_beta defaults. assumption: a 30 x 15 deg fan with beta 2 (a rounded top).
_BETA_DEFAULTS = {"angle_major_deg": 30.0, "angle_minor_deg": 15.0, "beta1": 2.0, "beta2": 2.0}


def _num(table: dict, key: str, default: float, source: str, prefix: str) -> float:
    """A finite number > 0 from ``table`` (or ``default``); InputError naming file and key."""
    v = table.get(key, default)
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise InputError(f"expected a number, found {v!r}", source, f"key '{prefix}{key}'")
    v = float(v)
    if not (math.isfinite(v) and v > 0.0):
        raise InputError(
            f"expected a finite number > 0, found {v!r}", source, f"key '{prefix}{key}'"
        )
    return v


def gun_from_table(table: dict[str, Any], source: str, prefix: str = "") -> GunParameters:
    """A gun from a TOML table (a gun file's top level or a job's ``[gun]``)."""
    extra = sorted(set(table) - GUN_KEYS)
    if extra:
        raise InputError(
            f"unknown key; expected one of {', '.join(sorted(GUN_KEYS))}",
            source,
            f"key '{prefix}{extra[0]}'",
        )
    model = table.get("model", "gaussian")
    if model not in ("gaussian", "double_beta"):
        raise InputError(
            f"expected gaussian or double_beta, found {model!r}", source, f"key '{prefix}model'"
        )
    standoff = _num(table, "standoff_mm", DEFAULT_STANDOFF * 1e3, source, prefix) / 1e3
    try:
        if model == "gaussian":
            shape = Gaussian(
                _num(table, "sigma_major_mm", DEFAULT_SIGMAS[0] * 1e3, source, prefix) / 1e3,
                _num(table, "sigma_minor_mm", DEFAULT_SIGMAS[1] * 1e3, source, prefix) / 1e3,
            )
        else:
            b = {k: _num(table, k, d, source, prefix) for k, d in _BETA_DEFAULTS.items()}
            shape = DoubleBeta.from_angles(
                math.radians(b["angle_major_deg"]),
                math.radians(b["angle_minor_deg"]),
                b["beta1"],
                b["beta2"],
                standoff,
            )
        return GunParameters(
            flow_rate=_num(table, "flow_ml_min", DEFAULT_FLOW * 60e6, source, prefix) * 1e-6 / 60.0,
            solids_fraction=_num(table, "solids_fraction", DEFAULT_SOLIDS, source, prefix),
            transfer_efficiency=_num(
                table, "transfer_efficiency", DEFAULT_EFFICIENCY, source, prefix
            ),
            standoff=standoff,
            model=shape,
            fan=str(table.get("fan", "across")),
        )
    except InputError as exc:
        if exc.source is not None:
            raise
        raise InputError(exc.detail, source, f"key '{prefix}{exc.where}'") from None


def read_gun(path: str | Path) -> GunParameters:
    """Read a gun TOML file."""
    return gun_from_table(read_toml(path, "gun TOML", MAX_GUN_BYTES), str(path))


def gun_toml(gun: GunParameters, comment: str = "") -> str:
    """The TOML text of ``gun`` (edge units)."""
    lines = [f"# {c}" for c in comment.splitlines()] if comment else []
    lines += [
        f'model = "{gun.model.name}"',
        f"flow_ml_min = {gun.flow_rate * 60e6:.6g}",
        f"solids_fraction = {gun.solids_fraction:.6g}",
        f"transfer_efficiency = {gun.transfer_efficiency:.6g}",
        f"standoff_mm = {gun.standoff * 1e3:.6g}",
        f'fan = "{gun.fan}"',
    ]
    lines += [f"{k} = {v:.6g}" for k, v in gun.model.to_edge(gun.standoff).items()]
    return "\n".join(lines) + "\n"


def write_gun(path: str | Path, gun: GunParameters, comment: str = "") -> Path:
    """Write ``gun`` as a gun TOML file (atomically)."""
    return atomic_write_text(Path(path), gun_toml(gun, comment))


def job_gun(data: dict[str, Any], base: Path, source: str) -> tuple[GunParameters, str]:
    """The gun a job names: ``[coat] gun = "gun.toml"`` (relative to the job), else its ``[gun]``
    table, else the defaults of :mod:`planner.coat.gun`.  Returns the gun and where it came from."""
    coat = data.get("coat", {})
    if not isinstance(coat, dict):
        raise InputError("expected a table [coat]", source, "key 'coat'")
    ref = coat.get("gun")
    if ref is not None:
        if "gun" in data:
            raise InputError("give [coat] gun (a file) or a [gun] table, not both", source, "[gun]")
        if not isinstance(ref, str) or not ref.strip() or "\x00" in ref:
            raise InputError(
                f"expected a gun TOML file name, found {ref!r}", source, "key 'coat.gun'"
            )
        return read_gun(base / ref), str(base / ref)
    table = data.get("gun")
    if table is not None:
        if not isinstance(table, dict):
            raise InputError("expected a table [gun]", source, "key 'gun'")
        return gun_from_table(table, source, "gun."), f"{source} [gun]"
    return GunParameters(), "defaults (planner.coat.gun assumptions)"


def auto_spacing_mm(
    data: dict[str, Any], base: Path, source: str, pattern: dict[str, Any]
) -> float:
    """``spacing = "auto"`` of a raster ``[pattern]``: the pitch (mm) that makes the film most
    uniform for the job's gun at the pattern's standoff (:func:`planner.coat.optimal_pitch`)."""
    from planner.coat import optimal_pitch

    gun, _ = job_gun(data, base, source)
    standoff = pattern.get("standoff", 200.0)  # mm; the raster patterns' default (job.py)
    ok = isinstance(standoff, (int, float)) and not isinstance(standoff, bool)
    h = float(standoff) / 1e3 if ok and math.isfinite(standoff) and standoff > 0 else None
    return optimal_pitch(gun, h) * 1e3
