"""Shared by the numbered examples: where the repository is, where an example writes, and running
a ``cli.py`` command in this process while printing the command line a user would type.

Every example takes one optional argument, its output directory (default
``examples/out/<NN>/``).  Each command of an example writes into its own sub-directory with
``--force``, so a re-run replaces the files of the previous run and nothing else.
"""

from __future__ import annotations

import shlex
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
if str(ROOT) not in sys.path:  # run as `python examples/NN_name.py` from anywhere
    sys.path.insert(0, str(ROOT))


def out_dir(number: str) -> Path:
    """The example's output directory: the first command-line argument, or examples/out/NN."""
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else HERE / "out" / number
    out.mkdir(parents=True, exist_ok=True)
    return out.resolve()


def rel(path: Path) -> str:
    """A path as short as possible for printing (relative to the current directory)."""
    try:
        return str(Path(path).resolve().relative_to(Path.cwd()))
    except ValueError:
        return str(path)


def sprayplan(*args: object, expect: int = 0) -> int:
    """Run ``python cli.py ARGS...`` in this process; print the command; check the exit code.

    A ``str`` argument is split at white space (``"--robot suspended7 --speed 200"``); a path
    or a number is one argument.
    """
    import cli

    argv = [w for a in args for w in (a.split() if isinstance(a, str) else [str(a)])]
    line = " ".join(shlex.quote(rel(a) if Path(a).exists() else a) for a in argv)
    print(f"$ python cli.py {line}", flush=True)
    code = cli.main(argv)
    if code != expect:
        raise SystemExit(f"expected exit code {expect}, found {code}")
    return code
