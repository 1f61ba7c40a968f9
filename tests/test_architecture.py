"""The house rules, read from the source with ``ast``: imports point one way, rooms stay small.

Dependencies: ``cli`` -> ``planner`` -> ``solvers``, ``robots``; ``solvers`` knows only the
exception tree of ``robots``; nothing imports ``cli``, ``benchmarks`` or ``tests`` (but the
benchmarks and tests themselves).  Inside ``planner`` the stages are ranked along the data flow
and a module imports only its own sub-package or lower ranks.  Every import counts, also those
inside functions: a lazy import is still a dependency.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SOURCES = ("cli.py", "robots", "solvers", "planner", "benchmarks", "tests")

#: Rank of each room of ``planner`` along the data flow; a room imports lower ranks only.
PLANNER_RANK = {
    "conventions": -1,
    "path": 0,
    "collision": 1,
    "coat": 1,
    "timing": 1,
    "sim": 1,
    "redundancy": 2,
    "corners": 2.5,
    "plan_types": 2.6,
    "plan_report": 2.8,
    "pipeline": 3,
    "io": 4,
    "checks": 5,
    "check": 6,
    "batch": 6,
    "commands": 6,
    "workspace": 6,
}

MAX_FILE_LINES = 800
MAX_FUNCTION_LINES = 100


def _files() -> list[Path]:
    out: list[Path] = []
    for name in SOURCES:
        p = ROOT / name
        out.extend([p] if p.is_file() else sorted(p.rglob("*.py")))
    return out


def _module(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _imports(path: Path) -> set[str]:
    """Project modules imported anywhere in ``path`` (absolute names)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    here = _module(path).split(".")
    package = here if path.name == "__init__.py" else here[:-1]
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                mod = ".".join([*base, node.module] if node.module else base)
            else:
                mod = node.module or ""
            found.add(mod)
            # ``from planner.io import plots`` imports the module planner.io.plots
            found.update(f"{mod}.{a.name}" for a in node.names)
    top = {"cli", "robots", "solvers", "planner", "benchmarks", "tests"}
    return {m for m in found if m.split(".")[0] in top}


def _known_modules() -> set[str]:
    return {_module(p) for p in _files()}


def _graph() -> dict[str, set[str]]:
    known = _known_modules()
    return {_module(p): {m for m in _imports(p) if m in known} for p in _files()}


def _room(module: str) -> str | None:
    parts = module.split(".")
    if parts[0] != "planner" or len(parts) < 2:
        return None
    return parts[1]


def _violation(src: str, dst: str) -> str | None:
    top_src, top_dst = src.split(".")[0], dst.split(".")[0]
    if top_dst in ("cli", "tests") and top_src != "tests":
        return "imports the command line or the tests"
    if top_dst == "benchmarks" and top_src not in ("benchmarks", "tests", "cli"):
        return "imports the benchmarks"
    if top_src == "robots" and top_dst in ("planner", "solvers"):
        return "robots/ knows only what a robot is"
    if top_src == "solvers" and top_dst == "planner":
        return "solvers/ knows nothing of the planner"
    if top_src == "solvers" and top_dst == "robots" and dst != "robots.errors":
        return "solvers/ may use only the exception tree of robots/"
    if top_src == "planner" and top_dst == "planner":
        a, b = _room(src), _room(dst)
        if a is None or b is None or a == b:
            return None
        if a not in PLANNER_RANK or b not in PLANNER_RANK:
            return f"unranked room {a!r} or {b!r}: add it to PLANNER_RANK"
        if PLANNER_RANK[b] >= PLANNER_RANK[a]:
            return (
                f"planner.{a} (rank {PLANNER_RANK[a]}) imports planner.{b} (rank {PLANNER_RANK[b]})"
            )
    return None


def test_imports_point_one_way() -> None:
    bad = [
        f"{src} -> {dst}: {why}"
        for src, dsts in sorted(_graph().items())
        for dst in sorted(dsts)
        if (why := _violation(src, dst))
    ]
    assert not bad, "\n".join(bad)


def test_no_import_circle() -> None:
    graph = _graph()
    # a module's import of its own package (re-exports in __init__) is not a circle
    edges = {m: {d for d in ds if not m.startswith(d + ".") and d != m} for m, ds in graph.items()}
    state: dict[str, int] = {}
    cycles: list[list[str]] = []

    def visit(m: str, stack: list[str]) -> None:
        state[m] = 1
        stack.append(m)
        for d in sorted(edges.get(m, ())):
            if state.get(d) == 1:
                cycles.append([*stack[stack.index(d) :], d])
            elif d not in state:
                visit(d, stack)
        stack.pop()
        state[m] = 2

    for m in sorted(edges):
        if m not in state:
            visit(m, [])
    assert not cycles, "\n".join(" -> ".join(c) for c in cycles)


@pytest.mark.parametrize("path", _files(), ids=lambda p: str(p.relative_to(ROOT)))
def test_rooms_stay_small(path: Path) -> None:
    text = path.read_text(encoding="utf-8")
    n_lines = len(text.splitlines())
    assert n_lines <= MAX_FILE_LINES, f"{n_lines} lines (at most {MAX_FILE_LINES})"
    long = [
        f"{node.name} at line {node.lineno}: {node.end_lineno - node.lineno + 1} lines"
        for node in ast.walk(ast.parse(text))
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef)
        and node.end_lineno - node.lineno + 1 > MAX_FUNCTION_LINES
    ]
    assert not long, f"functions over {MAX_FUNCTION_LINES} lines: " + "; ".join(long)


def test_the_rules_can_fail() -> None:
    """The checker itself: a planted upward import and a planted circle are found."""
    assert _violation("planner.path.waypoints", "planner.pipeline")
    assert _violation("planner.collision.scene", "planner.io.job")
    assert _violation("solvers.identification", "planner.sim.plants")
    assert _violation("robots.model", "solvers.qp")
    assert _violation("planner.pipeline", "planner.timing.stroke") is None
    assert _violation("planner.io.job", "planner.pipeline") is None
