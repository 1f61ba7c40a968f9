"""Job TOML text for the tests, written from keys instead of repeated literal blocks.

In: the job keys as Python values (tables as dicts, arrays of tables as lists of dicts).
Out: the TOML text (:func:`job_toml`), plain keys first, then each table in the given order.
"""

from __future__ import annotations

import json


def _value(value) -> str:
    """One TOML value: strings quoted, booleans lower-case, lists element by element."""
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    return repr(value)


def _is_table_array(value) -> bool:
    return isinstance(value, list) and bool(value) and all(isinstance(v, dict) for v in value)


def _table(lines: list[str], keys: dict, prefix: str) -> None:
    """Append the plain keys of one table, then its sub-tables (``[a.b]``, ``[[a.b]]``)."""
    for key, value in keys.items():
        if not isinstance(value, dict) and not _is_table_array(value):
            lines.append(f"{key} = {_value(value)}")
    for key, value in keys.items():
        name = prefix + key
        if isinstance(value, dict):
            lines.append(f"[{name}]")
            _table(lines, value, name + ".")
        elif _is_table_array(value):
            for item in value:
                lines.append(f"[[{name}]]")
                _table(lines, item, name + ".")


def job_toml(**keys) -> str:
    """The TOML text of a job with these keys (one key a line, ending in a newline)."""
    lines: list[str] = []
    _table(lines, keys, "")
    return "\n".join(lines) + "\n"
