"""Command-line cases of ``make fuzz``: random arguments to every sub-command, run in-process.

In: a ``random.Random``.  Out: an argv (:func:`cli_case`) and its run in a sandbox directory
(:class:`Sandbox`) with fixed fixtures: bad waypoint files (NaN, an unterminated quote, ``5_0``,
an Arabic-Indic digit, a non-breaking space), a system-like file and a job whose ``path`` names
it, a FIFO, a directory, a bad robot, a bad trajectory.  Every input a case gives to ``plan``,
``check`` and ``simulate`` is bad, so those runs are quick and must end in exit 2; ``bench`` and
``demo`` (which would start minutes of work) only go through the parser.

The contract of one case: exit code 0, 1 or 2 (argparse: 0 for ``--help``, 2); with exit 2 a
single line ``sprayplan: error: ...`` on stderr (unless ``--debug``); no traceback; no line of
the system-like file in any message; nothing new in the sandbox unless the run succeeded (and
then only its OUTDIR); the user's file in ``full/`` untouched.
"""

from __future__ import annotations

import contextlib
import io
import os
import random
import shutil
from pathlib import Path

SECRET = "root:x:0:0:root:/root:/bin/bash"
FIXTURES = {
    "nan.csv": "x,y,z,nx,ny,nz\n-750,0,nan,0,0,-1\n-750,50,-1300,0,0,-1\n",
    "quote.csv": 'x,y,z,nx,ny,nz\n"-750,0,-1300,0,0,-1\n-750,50,-1300,0,0,-1\n',
    "under.csv": "x,y,z,nx,ny,nz\n-75_0,0,-1300,0,0,-1\n-750,50,-1300,0,0,-1\n",
    "arabic.csv": "x,y,z,nx,ny,nz\n-75\u0660,0,-1300,0,0,-1\n-750,50,-1300,0,0,-1\n",
    "nbsp.csv": "x,y,z,nx,ny,nz\n-750\u00a0,0,-1300,0,0,-1\n-750,50,-1300,0,0,-1\n",
    "passwd": SECRET + "\ndaemon:x:1:1:daemon:/usr/sbin:/usr/sbin/nologin\n",
    "job_secret.toml": 'robot = "suspended7"\nspeed = 200\npath = "passwd"\n',
    "robot_slow.toml": 'kind = "srs"\nl_bs = 0.4\nl_se = 0.7\nl_ew = 0.5\nl_wt = 0.3\n'
    "velocity = 1e-300\n",
    "traj_bad.csv": "t,q1\n0,0\n0.004,0\n",
    "afile": "a user's file\n",
    "full/notes.txt": "a user's notes\n",
    "jobs_bad/bad.toml": 'robot = "suspended7"\nspeed = "fast"\npath = "x.csv"\n',
}
BAD_INPUTS = [
    "nan.csv", "quote.csv", "under.csv", "arabic.csv", "nbsp.csv", "passwd", "job_secret.toml",
    "fifo", "adir", "/dev/zero", "missing.csv", "traj_bad.csv", "",
]  # fmt: skip
ROBOTS = ["suspended7", "spray6", "puma-rail", "robot_slow.toml", "nope", "passwd", "fifo", ""]
OUTDIRS = ["o/a/b/c/out", "out", "afile/sub", "full", "adir", "fifo", "o/../o2/x"]
NUMBERS = [
    "0", "1", "-1", "200", "1e6", "1e7", "1e309", "-1e309", "nan", "inf", "1e-300", "abc",
    "5_0", "\u0663", "0x10", "", "--", "1\u00a0",
]  # fmt: skip
JUNK = ["--force", "--debug", "-o", "--speed", "--robot", "--", "-", "--help", "--nope", "x" * 300]


def _n(rng: random.Random, k: int = 1) -> list[str]:
    return [rng.choice(NUMBERS) for _ in range(k)]


def _opts(rng: random.Random, pairs: list[tuple[str, list[str]]]) -> list[str]:
    """Each option with probability 1/2, its value from its list (or a random number)."""
    out: list[str] = []
    for flag, values in pairs:
        if rng.random() < 0.5:
            out += [flag, rng.choice(values) if values else rng.choice(NUMBERS)]
    return out


def cli_case(rng: random.Random) -> dict:
    """One command line: ``{"argv": [...], "run": bool}`` (``run``: through ``cli.main``)."""
    cmd = rng.choice(["plan"] * 6 + ["check", "simulate", "ik", "ik", "fk", "fk", "workspace"] + [
        "coat", "bench", "demo", "junk", "junk"] + (["robots"] if rng.random() < 0.1 else []))  # fmt: skip
    run = cmd not in ("bench", "demo")
    out = ["-o", rng.choice(OUTDIRS)] if rng.random() < 0.9 else []
    force = ["--force"] if rng.random() < 0.4 else []
    if cmd == "plan":
        argv = ["plan", rng.choice(BAD_INPUTS)] if rng.random() < 0.9 else ["plan"]
        argv += _opts(rng, [("--robot", ROBOTS), ("--speed", []), ("--rate", []),
                            ("--redundancy", ["qp", "rail", "x"]), ("--clearance-margin", []),
                            ("--path-tolerance-mm", []), ("--verify", ["mdc", "pid", "x"]),
                            ("--tolerance-mm", []), ("--max-saturation", []),
                            ("--workers", ["0", "1", "2", "-1", "x"]),
                            ("--batch", ["adir", "jobs_bad", "missing", "afile"])])  # fmt: skip
        argv += out + force + (["--no-plots"] if rng.random() < 0.5 else [])
    elif cmd in ("check", "simulate"):
        argv = [cmd, rng.choice(["traj_bad.csv", "nan.csv", "fifo", "/dev/zero", "passwd"])]
        argv += ["--robot", rng.choice(ROBOTS)] if rng.random() < 0.9 else []
        extra = [("--path", BAD_INPUTS), ("--scene", BAD_INPUTS), ("--clearance-margin", [])]
        if cmd == "simulate":
            extra = [
                ("--controller", ["mdc", "pid", "dff", "x"]),
                ("--rate", []),
                ("--plant", ["axis", "rigid", "x"]),
            ] + out  # type: ignore[list-item]
            extra = extra[:3]
            argv += out + force
        argv += _opts(rng, extra)
    elif cmd == "ik":
        argv = ["ik", "--robot", rng.choice(ROBOTS), "--xyz", *_n(rng, 3)]
        argv += ["--rpy", *_n(rng, 3)] if rng.random() < 0.5 else []
        argv += ["--redundancy", rng.choice(NUMBERS)] if rng.random() < 0.5 else []
    elif cmd == "fk":
        argv = ["fk", "--robot", rng.choice(ROBOTS), *_n(rng, rng.randint(0, 8))]
    elif cmd == "robots":
        argv = ["robots"]
    elif cmd == "workspace":
        argv = ["workspace", "--robot", rng.choice(ROBOTS), "--axis", *_n(rng, 3)]
        argv += ["--step", rng.choice(["nan", "-1", "0", "1e-9", "abc", "inf", "1e9", "5000"])]
        argv += out + force
    elif cmd == "coat":
        argv = ["coat", rng.choice(["adir", "missing", "full", "passwd", "calibrate"])]
        argv += _opts(rng, [("--job", BAD_INPUTS), ("--target", ["1,2", "x", "nan,1"])])
        argv += out + force
    elif cmd in ("bench", "demo"):
        argv = [cmd] + _opts(rng, [("--workers", []), ("--cases", ["nope", "shell"])]) + out
    else:
        argv = [rng.choice(JUNK) for _ in range(rng.randint(0, 4))]
    for _ in range(rng.choice([0, 0, 0, 1, 2])):
        argv.insert(rng.randint(0, len(argv)), rng.choice(JUNK + NUMBERS))
    if "--help" in argv or "-h" in argv:
        run = False  # the help text: the parser alone
    return {"argv": argv, "run": run}


class Sandbox:
    """A directory with the fixtures; runs a case in it and finds what a case left behind."""

    def __init__(self, root: Path):
        import argparse

        self.root = root
        self.tree: set[str] | None = None
        # argparse looks every message up in gettext's catalogues (file system probes): once
        # per process in the product, once per case here; no catalogue is installed anyway
        argparse._ = lambda text: text  # type: ignore[attr-defined]
        # and asks for the terminal size per help formatter: fixed here (nothing is displayed)
        shutil.get_terminal_size = lambda *a: os.terminal_size((100, 24))  # type: ignore
        _cache_parsers()
        self.reset()

    def reset(self) -> None:
        """(Re)create the fixtures."""
        for e in list(self.root.iterdir()):
            if e.is_dir() and not e.is_symlink():
                shutil.rmtree(e)
            else:
                e.unlink()
        for name, text in FIXTURES.items():
            p = self.root / name
            p.parent.mkdir(parents=True, exist_ok=True)
            p.write_text(text, encoding="utf-8")
        (self.root / "adir").mkdir()
        os.mkfifo(self.root / "fifo")
        self.tree = None
        self._top = set(os.listdir(self.root))
        self._inner = {os.path.join(d, n) for d in ("full", "adir", "jobs_bad") for n in
                       os.listdir(self.root / d)}  # fmt: skip
        self.tree = self._tree()

    def _tree(self) -> set[str]:
        """Every path under the sandbox (cheap when nothing new is at the top level)."""
        top = set(os.listdir(self.root))
        if getattr(self, "tree", None) is not None and top == self._top:
            inner = {os.path.join(d, n) for d in ("full", "adir", "jobs_bad") for n in
                     os.listdir(self.root / d)}  # fmt: skip
            if inner == self._inner:
                return self.tree
        found = set()
        for d, dirs, files in os.walk(self.root):
            rel = os.path.relpath(d, self.root)
            found.update(os.path.normpath(os.path.join(rel, n)) for n in dirs + files)
        return found

    def run(self, case: dict) -> str:
        """Run the case; its outcome ``exit<N>``; AssertionError when the contract is broken."""
        import cli

        argv, out, err = case["argv"], io.StringIO(), io.StringIO()
        cwd = os.getcwd()
        os.chdir(self.root)
        try:
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                try:
                    code = cli.main(argv) if case["run"] else _parse(argv)
                except SystemExit as exc:
                    code = exc.code if isinstance(exc.code, int) else 2
        finally:
            os.chdir(cwd)
        text, errs = out.getvalue() + err.getvalue(), err.getvalue()
        assert code in (0, 1, 2), f"exit code {code}: {errs[-300:]}"
        assert "Traceback" not in text or "--debug" in argv, errs[-300:]
        assert SECRET not in text and "root:x" not in text, "a system file's line in a message"
        if code == 2 and "--debug" not in argv:
            lines = errs.strip().splitlines()
            assert len(lines) == 1 and lines[0].startswith("sprayplan: error: "), errs[-500:]
        self._last_code = code
        return f"exit{code}"

    def leftovers(self) -> list[str]:
        """What the last case left that it should not have (and clean a success's OUTDIR)."""
        new = self._tree() - self.tree
        if not new:
            return []
        # a run that ended in 0 or 1 may have written its OUTDIR (an infeasible plan's report,
        # an empty workspace); staging directories and lock files (dot names) never stay
        hidden = any(part.startswith(".") for n in new for part in n.split(os.sep))
        if getattr(self, "_last_code", None) in (0, 1) and not hidden:
            for top in {n.split(os.sep)[0] for n in new}:
                shutil.rmtree(self.root / top, ignore_errors=True)
            self.reset()
            return []
        return [f"left {n}" for n in sorted(new)]

    def close(self) -> None:
        shutil.rmtree(self.root, ignore_errors=True)


def _cache_parsers() -> None:
    """Build the parser of each sub-command once (the product builds it once per process;
    ``cli._parser`` depends on argv only through the sub-command chosen, and parse_args does not
    change a parser)."""
    import cli

    if getattr(cli._parser, "cached", False):
        return
    build, cache = cli._parser, {}

    def parser(argv: list[str] | None = None):
        chosen = None if argv is None else next((a for a in argv if not a.startswith("-")), None)
        key = chosen if chosen in cli.SUBCOMMANDS else None
        if key not in cache:
            cache[key] = build(argv if key is not None else [])
        return cache[key]

    parser.cached = True  # type: ignore[attr-defined]
    cli._parser = parser


def _parse(argv: list[str]) -> int:
    import cli

    cli._parser(argv).parse_args(argv)
    return 0
