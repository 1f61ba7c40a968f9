"""Input generators (hypothesis strategies) of the reader fuzz target: seeds changed at random.

In: the valid seeds of :mod:`tests.fuzz_seeds`.  Out: strategies drawing ``(kind, bytes, ext)``:
byte-level mutations (a span replaced by an awkward token, random bytes inserted, deletions,
duplicated, repeated or swapped lines, truncation) and typed ones (a TOML value of the wrong type
or out of range, a CSV cell replaced); and the minimal TOML writer they use.  Shared with
``tests/test_properties.py``.
"""

from __future__ import annotations

import math
from typing import Any

import tomllib
from hypothesis import strategies as st

from tests.fuzz_seeds import EXT, KINDS, MESH_EXT, SEEDS, URDF_TOML

#: Awkward tokens: non-numbers, non-finite and huge numbers, separators, quotes, brackets, NUL,
#: invalid UTF-8, very long fields.
TOKENS = [
    b"nan",
    b"inf",
    b"-inf",
    b"1e999",
    b"-1e999",
    b"1e308",
    b"-0",
    b"0",
    b"",
    b",",
    b",,",
    b'"',
    b"'",
    b"[",
    b"]",
    b"{",
    b"}",
    b"=",
    b"\n",
    b"\r\n",
    b"\x00",
    b"\xff\xfe",
    b"\xc3",
    b"9" * 400,
    b"-1",
    b"1.5",
    b"true",
    b"[1, 2]",
    b"{a = 1}",
    b'"x"',
    b"#",
    "\u00e9".encode(),
    b"\t",
    b" ",
    b"0x10",
    b"1_000",
    b"+",
    b".",
    b"e",
    b"1e-320",
    b"NaN",
    b"[[x]]",
    b"[x]",
    b"solid",
    b"facet",
    b"vertex 1 2",
    b"<",
    b">",
    b"</robot>",
    b"<joint",
    b'"""',
    b"9223372036854775808",
    b"-9223372036854775809",
    b"1" * 200_000,
]


@st.composite
def byte_mutation(draw: Any, kind: str) -> tuple[str, bytes, str]:
    """A seed of ``kind`` changed by 1-4 random byte-level edits."""
    seed = draw(st.sampled_from(SEEDS[kind]))
    ext = MESH_EXT.get(seed, EXT[kind])
    data = bytearray(seed)
    for _ in range(draw(st.integers(1, 4))):
        op = draw(
            st.sampled_from(
                [
                    "token",
                    "token",
                    "token",
                    "insert",
                    "delete",
                    "dup_line",
                    "del_line",
                    "repeat_line",
                    "truncate",
                    "swap_lines",
                ]
            )
        )
        n = len(data)
        pos = draw(st.integers(0, max(n - 1, 0)))
        if op == "token":
            span = draw(st.integers(0, 12))
            data[pos : pos + span] = draw(st.sampled_from(TOKENS))
        elif op == "insert":
            data[pos:pos] = draw(st.binary(min_size=1, max_size=16))
        elif op == "delete":
            del data[pos : pos + draw(st.integers(1, 64))]
        elif op == "truncate":
            del data[pos:]
        else:
            lines = bytes(data).split(b"\n")
            if not lines:
                continue
            i = draw(st.integers(0, len(lines) - 1))
            if op == "dup_line":
                lines.insert(i, lines[i])
            elif op == "del_line":
                del lines[i]
            elif op == "repeat_line":
                lines[i : i + 1] = [lines[i]] * draw(st.sampled_from([2, 10, 1000]))
            else:
                j = draw(st.integers(0, len(lines) - 1))
                lines[i], lines[j] = lines[j], lines[i]
            data = bytearray(b"\n".join(lines))
    return kind, bytes(data), ext


def _toml_value(v: Any) -> str:
    """TOML text of a value (floats keep nan/inf; dicts inline)."""
    import json

    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return (
            "{" + ", ".join(f"{json.dumps(str(k))} = {_toml_value(x)}" for k, x in v.items()) + "}"
        )
    raise TypeError(type(v))


def dump_toml(data: dict, prefix: str = "") -> str:
    """A minimal TOML writer (tables, arrays of tables, inline values) for the fuzz inputs."""
    import json

    lines, tables = [], []
    for k, v in data.items():
        key = json.dumps(str(k))
        if isinstance(v, dict) and v:
            tables.append((f"{prefix}{key}", v, False))
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            tables.append((f"{prefix}{key}", v, True))
        else:
            lines.append(f"{key} = {_toml_value(v)}")
    out = "\n".join(lines) + ("\n" if lines else "")
    for name, v, many in tables:
        for item in v if many else [v]:
            out += f"\n[[{name}]]\n" if many else f"\n[{name}]\n"
            out += (
                dump_toml(item, prefix=name + ".")
                if any(isinstance(x, dict) for x in item.values())
                else dump_toml(item)
            )
    return out


def _finite_or_not(allow_weird: bool = True) -> st.SearchStrategy:
    return st.floats(allow_nan=allow_weird, allow_infinity=allow_weird, width=64)


TOML_VALUES = st.one_of(
    st.integers(-(2**63), 2**63 - 1),
    st.sampled_from([0, -1, 1, 2, 7, 1000000]),
    _finite_or_not(),
    st.sampled_from([0.0, -0.0, 1e-300, 1e300, -5.0, 0.5]),
    st.text(max_size=12),
    st.sampled_from(["", "suspended7", "qp", "circle", "shell", "\x00"]),
    st.booleans(),
    st.lists(_finite_or_not(), max_size=8),
    st.lists(st.integers(-10, 10), max_size=8),
    st.lists(st.text(max_size=3), max_size=3),
    st.dictionaries(st.text(max_size=5), st.integers(-3, 3), max_size=2),
)


def _paths(d: Any, prefix: tuple = ()) -> list[tuple]:
    out = []
    if isinstance(d, dict):
        for k, v in d.items():
            out.append(prefix + (k,))
            out.extend(_paths(v, prefix + (k,)))
    elif isinstance(d, list):
        for i, v in enumerate(d):
            if isinstance(v, dict):
                out.extend(_paths(v, prefix + (i,)))
    return out


@st.composite
def toml_mutation(draw: Any, kind: str) -> tuple[str, bytes, str]:
    """A TOML seed of ``kind`` with 1-3 keys set to random values, deleted or added."""
    seeds = SEEDS[kind] if kind != "urdf" else [URDF_TOML]
    data = tomllib.loads(draw(st.sampled_from(seeds)).decode())
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(data)
        op = draw(st.sampled_from(["set", "set", "set", "delete", "add"]))
        if not paths:
            op = "add"
        if op == "add":
            data[draw(st.text(min_size=1, max_size=8))] = draw(TOML_VALUES)
            continue
        path = draw(st.sampled_from(paths))
        parent = data
        for p in path[:-1]:
            parent = parent[p]
        if op == "delete":
            del parent[path[-1]]
        else:
            parent[path[-1]] = draw(TOML_VALUES)
    ext = "toml"
    return ("job" if kind == "job" else "robot"), dump_toml(data).encode(), ext


CELL_VALUES = st.one_of(
    st.sampled_from(
        [
            "abc",
            "nan",
            "inf",
            "-inf",
            "1e999",
            "",
            "0",
            "-0",
            "1e308",
            "1e-320",
            "1e300",
            "-1e300",
            "0x1p3",
            " ",
            '"1"',
            "1,2",
            "--1",
            "1e6",
            "1e7",
        ]
    ),
    st.floats(allow_nan=True, allow_infinity=True, width=64).map(repr),
    st.integers(-(10**30), 10**30).map(str),
    st.text(max_size=6),
)


@st.composite
def csv_mutation(draw: Any, kind: str) -> tuple[str, bytes, str]:
    """A CSV seed of ``kind`` with 1-3 cells replaced by awkward values."""
    text = draw(st.sampled_from(SEEDS[kind])).decode()
    lines = text.splitlines()
    for _ in range(draw(st.integers(1, 3))):
        i = draw(st.integers(0, len(lines) - 1))
        cells = lines[i].split(",")
        j = draw(st.integers(0, len(cells) - 1))
        cells[j] = draw(CELL_VALUES)
        lines[i] = ",".join(cells)
    return kind, ("\n".join(lines) + "\n").encode(), "csv"


def any_input() -> st.SearchStrategy:
    """Every kind, every mutation family."""
    parts = [byte_mutation(k) for k in KINDS]
    parts += [toml_mutation(k) for k in ("job", "robot", "urdf")]
    parts += [csv_mutation(k) for k in ("waypoints", "trajectory")]
    return st.one_of(*parts)
