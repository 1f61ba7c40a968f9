"""Start-up: the heavy packages are imported where they are used, not by every command.

Each check runs the command line in a fresh interpreter and reads which modules it imported
(``sys.modules`` at exit): the oracle is the module list, not a timing.  What a CSV plan without
plots needs stays allowed (numpy, scipy.interpolate, toppra, the QP backends, pinocchio for the
report's TCP speed); what only other commands, other inputs or the plots need must not appear.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from planner.path import patterns
from planner.path.waypoints import write_waypoints_csv

ROOT = Path(__file__).resolve().parent.parent

#: Imported by ``cli.py`` at exit, written as JSON to the file named by argv[1].
_PROBE = """
import json, runpy, sys
out, sys.argv = sys.argv[1], ["cli.py", *sys.argv[2:]]
try:
    runpy.run_path("cli.py", run_name="__main__")
except SystemExit as exc:
    code = exc.code
else:
    code = 0
with open(out, "w") as fh:
    json.dump({"code": code, "modules": sorted(sys.modules)}, fh)
"""

#: Never needed by a waypoint-CSV plan without plots or verification: the controllers' filter
#: design (scipy.signal, ~1.4 s), meshes and the collision room (trimesh, networkx, fcl), the
#: plots (matplotlib, PIL), the simulation's registries and plants, scipy.ndimage (~0.1 s; its
#: filters are planner.timing.filters1d).
NOT_FOR_A_CSV_PLAN = (
    "scipy.signal",
    "scipy.ndimage",
    "trimesh",
    "networkx",
    "fcl",
    "matplotlib",
    "PIL",
    "planner.collision",
    "planner.io.scene",
    "planner.io.plots",
    "planner.sim.controller_setup",
    "planner.sim.plant_setup",
    "planner.sim.plants",
    "planner.sim.controllers",
)


def _imported(tmp_path: Path, *argv: str) -> tuple[int, set[str]]:
    """Exit code and the modules imported by ``cli.py argv`` in a fresh interpreter."""
    dump = tmp_path / "modules.json"
    res = subprocess.run(
        [sys.executable, "-c", _PROBE, str(dump), *argv],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert dump.exists(), res.stderr
    data = json.loads(dump.read_text())
    return data["code"], set(data["modules"])


def _loaded(modules: set[str], names: tuple[str, ...]) -> list[str]:
    """The ``names`` imported, each a package or one of its modules."""
    return [n for n in names if any(m == n or m.startswith(n + ".") for m in modules)]


def test_csv_plan_without_plots_imports_no_heavy_package(tmp_path: Path) -> None:
    """``plan`` of seed 000 Table 7's rectangle (the start-up target's case) with --no-plots."""
    src = tmp_path / "rect.csv"
    write_waypoints_csv(src, patterns.rectangle())
    out = tmp_path / "out"
    argv = ("plan", str(src), "--robot", "suspended7", "--speed", "300", "-o", str(out))
    code, modules = _imported(tmp_path, *argv, "--no-plots")
    assert code == 0
    assert {"trajectory.csv", "report.json"} <= {p.name for p in out.iterdir()}
    assert not list(out.glob("*.png"))
    assert "toppra" in modules and "scipy.interpolate" in modules  # it did plan
    assert _loaded(modules, NOT_FOR_A_CSV_PLAN) == []
    # the speed method's NLP (CasADi) runs only on a stroke that falls short of its speed;
    # this one does not (speed ratio 1), so CasADi is not imported
    report = json.loads((out / "report.json").read_text())
    assert report["min_speed_ratio"] >= 0.999
    assert "casadi" not in modules


@pytest.mark.parametrize("argv", [("--help",), ("plan", "--help"), ("simulate", "--help")])
def test_help_builds_the_parser_without_the_numerics_it_lists(tmp_path: Path, argv) -> None:
    """The choices of ``--verify``, ``--controller`` and ``--plant`` come from
    :mod:`planner.sim.names`, not from the registries (which import scipy.signal, pinocchio)."""
    code, modules = _imported(tmp_path, *argv)
    assert code == 0
    heavy = ("scipy.signal", "trimesh", "matplotlib", "pinocchio", "toppra", "casadi")
    assert _loaded(modules, heavy + NOT_FOR_A_CSV_PLAN[6:]) == []


def _run(code: str) -> str:
    res = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120
    )
    assert res.returncode == 0, res.stderr
    return res.stdout.strip()


def test_toppra_is_imported_without_matplotlib_and_its_plt_still_works() -> None:
    """planner.timing.toppra_import: toppra's ``plt`` is a stand-in until used, then the real
    pyplot; nothing of matplotlib is left in ``sys.modules`` by the import itself."""
    out = _run(
        "import sys\n"
        "from planner.timing.toppra_import import import_toppra\n"
        "import_toppra()\n"
        "import toppra.algorithm.algorithm as a, toppra.parametrizer as p\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] == 'matplotlib'))\n"
        "import matplotlib.pyplot as plt\n"
        "print(a.plt.figure is plt.figure, p.plt.close is plt.close, type(plt).__name__)\n"
    )
    assert out.splitlines() == ["[]", "True True module"]


def test_toppra_after_matplotlib_gets_the_real_pyplot() -> None:
    out = _run(
        "import matplotlib.pyplot as plt\n"
        "from planner.timing.toppra_import import import_toppra\n"
        "import_toppra()\n"
        "import toppra.algorithm.algorithm as a\n"
        "print(a.plt is plt)\n"
    )
    assert out == "True"


def test_a_thread_importing_matplotlib_during_toppra_s_import_gets_the_real_one() -> None:
    """Thread B imports matplotlib for the first time while thread A's toppra import stands
    in for it (held open here by a slow ``import toppra``): B's matplotlib works, submodules
    included, and A's toppra gets the stand-in."""
    out = _run(
        "import importlib, threading, time\n"
        "import planner.timing.toppra_import as ti\n"
        "real = importlib.import_module\n"
        "def slow(name, *a):\n"
        "    if name == 'toppra':\n"
        "        started.set(); time.sleep(1.0)\n"
        "    return real(name, *a)\n"
        "started = threading.Event()\n"
        "ti.importlib.import_module = slow\n"
        "a = threading.Thread(target=ti.import_toppra); a.start(); started.wait()\n"
        "import matplotlib\n"
        "stood_in = type(matplotlib).__name__\n"
        "matplotlib.use('Agg')\n"
        "from matplotlib.patches import Patch\n"
        "import matplotlib.pyplot as plt\n"
        "fig = plt.figure(); plt.close(fig)\n"
        "a.join()\n"
        "import toppra.algorithm.algorithm as alg, sys\n"
        "print(stood_in, Patch.__module__, type(alg.plt).__name__, matplotlib.get_backend().lower())\n"
    )
    assert out == "_Deferred matplotlib.patches _Deferred agg"


def test_the_startup_benchmark_runs_its_four_commands(capsys) -> None:
    """benchmarks/bench_startup.py: one run of each command, a row each (no timing asserted)."""
    from benchmarks import bench_startup

    assert bench_startup.main(["--repeats", "1"]) == 0
    out = capsys.readouterr().out
    for name in ("plan, plots", "plan --no-plots", "cli.py --help", "import planner.pipeline"):
        assert f"| {name} | " in out
    assert "target plan with plots <= 2 s wall:" in out
