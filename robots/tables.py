"""Typed access to a parsed TOML table, every error naming the file and the key.

One reader for the product's TOML files: robot descriptions (:mod:`robots.loader`, raising
:class:`~robots.errors.RobotDescriptionError`) and job files (:mod:`planner.io.job`, raising
:class:`~robots.errors.InputError`).  The two families grew their own phrasing of the same
checks (and users and tests know those messages), so a :class:`TableWording` is part of a table:
:data:`ROBOT_WORDING` and :data:`JOB_WORDING` keep each family's messages as they were.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from robots.errors import InputError

__all__ = ["JOB_WORDING", "ROBOT_WORDING", "TableWording", "TomlTable", "short_repr"]


@dataclass(frozen=True)
class TableWording:
    """How a family of files phrases a table's messages (by default, as the job files do).

    The templates are ``str.format`` strings with the fields ``type`` (type name of the value
    found), ``found`` (its repr, cut by :func:`short_repr`), ``value`` (the number found, see
    ``value_as_g``) and ``key``.

    Parameters
    ----------
    missing_raises
        A key without a default: ``True`` raises "missing (expected ...)", ``False`` returns
        ``None`` (the caller words its own "missing" message).
    not_a_number, not_positive, negative, not_a_string, not_a_table
        Message templates of those checks.
    value_as_g
        ``True``: a number is shown as ``f"{float(v):g}"``; ``False``: as the repr of the TOML
        value.
    """

    missing_raises: bool = False
    not_a_number: str = "expected a finite number, found {found}"
    not_positive: str = "expected a number > 0, found {value}"
    negative: str = "expected a number >= 0, found {value}"
    not_a_string: str = "expected a string, found {found}"
    not_a_table: str = "expected a table [{key}], found {type} {found}"
    value_as_g: bool = False


#: Job files (planner.io.job) and the default.
JOB_WORDING = TableWording()

#: Robot description files (robots.loader, robots.urdf): the same ``negative``, the rest their own.
ROBOT_WORDING = TableWording(
    missing_raises=True,
    not_a_number="expected a number, found {type} {found}",
    not_positive="expected a positive number, found {value}",
    not_a_string="expected a string, found {type} {found}",
    not_a_table="expected a table [{key}], found {type}",
    value_as_g=True,
)


def short_repr(v: Any, n: int = 60) -> str:
    """repr of a TOML value, cut to ``n`` characters for messages."""
    r = repr(v)
    return r if len(r) <= n else r[:n] + "..."


def _is_number(v: Any) -> bool:
    """A TOML integer or float (TOML booleans are Python ``bool``, a subclass of ``int``)."""
    return isinstance(v, (int, float)) and not isinstance(v, bool)


class TomlTable:
    """Typed access to one TOML table, errors naming the file and the key.

    Parameters
    ----------
    table
        The parsed table.
    source
        The file it came from (for messages).
    prefix
        Dotted path of the table inside the file (``"rail."``, ``"inertia[0]."``); sub-tables
        extend it.
    error
        The :class:`InputError` subclass raised.
    wording
        The family's phrasing of the messages (:data:`ROBOT_WORDING`, :data:`JOB_WORDING`).
    max_abs
        Largest magnitude accepted by :meth:`vec` (``None``: no bound), in the file's unit.

    Sub-tables (:meth:`sub`, :meth:`subs`) inherit ``source``, ``error``, ``wording`` and
    ``max_abs``.
    """

    def __init__(
        self,
        table: dict[str, Any],
        source: str,
        prefix: str = "",
        *,
        error: type[InputError] = InputError,
        wording: TableWording = JOB_WORDING,
        max_abs: float | None = None,
    ):
        self.table = table
        self.source = source
        self.prefix = prefix
        self.error_type = error
        self.wording = wording
        self.max_abs = max_abs

    # ------------------------------------------------------------------------------ basics
    def err(self, key: str, message: str) -> InputError:
        """The error (not raised) for ``key`` of this table: ``source: key 'prefix.key': msg``."""
        return self.error_type(message, source=self.source, where=f"key '{self.prefix}{key}'")

    def has(self, key: str) -> bool:
        """True when ``key`` is present."""
        return key in self.table

    def reject_unknown(self, allowed: set[str]) -> None:
        """Raise on the first key (sorted) not in ``allowed``."""
        unknown = sorted(set(self.table) - allowed)
        if unknown:
            raise self.err(unknown[0], f"unknown key; expected one of {', '.join(sorted(allowed))}")

    def _missing(self, key: str, expected: str, default: Any) -> Any:
        """The value of a missing key: ``default``, ``None`` or the "missing" error."""
        if default is None and self.wording.missing_raises:
            raise self.err(key, f"missing (expected {expected})")
        return default

    def _shown(self, raw: Any, v: float) -> str:
        return f"{v:g}" if self.wording.value_as_g else repr(raw)

    # ------------------------------------------------------------------------------ scalars
    def number(
        self,
        key: str,
        default: float | None = None,
        *,
        positive: bool = False,
        nonnegative: bool = False,
        bounds: tuple[float, float] | None = None,
    ) -> float | None:
        """A finite number (TOML integer or float) as a float.

        Parameters
        ----------
        key
            The key.
        default
            Value when the key is missing (``None``: see ``TableWording.missing_raises``).
        positive, nonnegative
            Require ``> 0`` / ``>= 0``.
        bounds
            Closed range ``(lo, hi)`` required.
        """
        if key not in self.table:
            d = self._missing(key, "a number", default)
            return None if d is None else float(d)
        raw = self.table[key]
        w = self.wording
        if not _is_number(raw):
            found = short_repr(raw)
            raise self.err(key, w.not_a_number.format(type=type(raw).__name__, found=found))
        try:
            v = float(raw)
        except OverflowError:  # TOML integers are unbounded
            raise self.err(key, f"expected a finite number, found {short_repr(raw)}") from None
        if not math.isfinite(v):
            raise self.err(key, f"expected a finite number, found {short_repr(raw)}")
        if positive and v <= 0:
            raise self.err(key, w.not_positive.format(value=self._shown(raw, v)))
        if nonnegative and v < 0:
            raise self.err(key, w.negative.format(value=self._shown(raw, v)))
        if bounds is not None and not bounds[0] <= raw <= bounds[1]:
            raise self.err(
                key,
                f"expected a number in [{bounds[0]:g}, {bounds[1]:g}], found {self._shown(raw, v)}",
            )
        return v

    def integer(self, key: str) -> int:
        """A required whole number (TOML integer, or a float with an integral value)."""
        v = self.number(key)
        if v is None:
            raise self.err(key, "missing (expected a whole number)")
        if v != int(v):
            raise self.err(key, f"expected a whole number, found {v:g}")
        return int(v)

    def string(
        self, key: str, default: str | None = None, choices: tuple[str, ...] | None = None
    ) -> str | None:
        """A string, optionally one of ``choices`` (``default`` as in :meth:`number`)."""
        if key not in self.table:
            return self._missing(key, "a string", default)
        v = self.table[key]
        if not isinstance(v, str):
            found = short_repr(v)
            raise self.err(
                key, self.wording.not_a_string.format(type=type(v).__name__, found=found)
            )
        if choices and v not in choices:
            raise self.err(key, f"expected one of {', '.join(choices)}, found {v!r}")
        return v

    #: The job reader's name of :meth:`string` (used by the mesh reader).
    text = string

    def file(self, key: str) -> str | None:
        """A file name: a non-empty string without NUL bytes (relative to the file read)."""
        v = self.string(key)
        if v is not None and (not v.strip() or "\x00" in v):
            raise self.err(key, f"expected a file name, found {v!r}")
        return v

    # ------------------------------------------------------------------------------ arrays
    def array(
        self,
        key: str,
        n: int | None,
        default: Any = None,
        *,
        positive: bool = False,
        allow_scalar: bool = False,
    ) -> np.ndarray | None:
        """A list of ``n`` finite numbers (any length for ``n = None``) as a float array.

        ``default`` (missing key) is broadcast to ``n`` values; ``allow_scalar`` accepts one
        number for all ``n``.
        """
        if key not in self.table:
            if default is None:
                return self._missing(key, f"a list of {n} numbers", None)
            if n is None:  # any length: the default as it is
                return np.array(default, dtype=float)
            return np.broadcast_to(np.asarray(default, float), (n,)).copy()
        v = self.table[key]
        if allow_scalar and _is_number(v):
            v = [v] * (n or 1)
        if not isinstance(v, list) or not all(_is_number(x) for x in v):
            raise self.err(key, f"expected a list of numbers, found {short_repr(v)}")
        try:
            a = np.asarray(v, dtype=float)
        except OverflowError:  # TOML integers are unbounded
            raise self.err(key, f"expected finite numbers, found {short_repr(v)}") from None
        if n is not None and a.shape != (n,):
            raise self.err(key, f"expected {n} values, found {a.size}")
        if not np.all(np.isfinite(a)):
            raise self.err(key, "expected finite numbers")
        if positive and np.any(a <= 0):
            raise self.err(key, f"expected positive numbers, found {short_repr(v)}")
        return a

    def vec(self, key: str, default: Any = None) -> np.ndarray | None:
        """A list of 3 finite numbers (of magnitude <= ``max_abs``) as a float array."""
        if key not in self.table:
            if default is None:
                return self._missing(key, "a list of 3 numbers", None)
            return np.asarray(default, float)
        v = self.table[key]
        if not isinstance(v, list) or len(v) != 3 or not all(_is_number(x) for x in v):
            raise self.err(key, f"expected a list of 3 numbers, found {short_repr(v)}")
        if not all(_finite(x) for x in v):
            raise self.err(key, f"expected 3 finite numbers, found {short_repr(v)}")
        a = np.asarray(v, float)
        if self.max_abs is not None and np.any(np.abs(a) > self.max_abs):
            raise self.err(
                key, f"expected 3 finite numbers of magnitude <= {self.max_abs:g}, found {v!r}"
            )
        return a

    # ------------------------------------------------------------------------------ tables
    def _child(self, table: dict[str, Any], prefix: str) -> TomlTable:
        return TomlTable(
            table,
            self.source,
            prefix,
            error=self.error_type,
            wording=self.wording,
            max_abs=self.max_abs,
        )

    def sub(self, key: str) -> TomlTable | None:
        """The sub-table ``[key]``, or ``None`` when missing."""
        if key not in self.table:
            return None
        v = self.table[key]
        if not isinstance(v, dict):
            found = short_repr(v)
            raise self.err(
                key, self.wording.not_a_table.format(key=key, type=type(v).__name__, found=found)
            )
        return self._child(v, f"{self.prefix}{key}.")

    def subs(self, key: str) -> list[TomlTable]:
        """The array of tables ``[[key]]`` (empty when missing)."""
        if key not in self.table:
            return []
        v = self.table[key]
        if not isinstance(v, list) or not all(isinstance(x, dict) for x in v):
            raise self.err(key, f"expected an array of tables [[{key}]]")
        return [self._child(x, f"{self.prefix}{key}[{i}].") for i, x in enumerate(v)]


def _finite(v: int | float) -> bool:
    """True for a number that converts to a finite float (TOML integers are unbounded)."""
    try:
        return math.isfinite(float(v))
    except OverflowError:
        return False
