"""Every command of the README and the user's guide runs as written, with the exit code it claims.

The shell commands are taken from the fenced code blocks of ``README.md`` and ``docs/*.md``: the
lines starting with ``.venv/bin/python cli.py``, ``python cli.py`` or ``sprayplan`` (a trailing
``\\`` joins the next line).  A trailing comment ``# exit N`` is the exit code the page promises;
without one the command must exit 0.  Each page's commands run in the page's order, as a reader
would type them, from the root of a fresh copy of the repository (without ``.git``, virtual
environment or earlier outputs), with this interpreter in place of ``.venv/bin/python``.

To keep the test short:

* ``bench`` is skipped: the suite takes minutes (``tests/test_bench.py`` covers it);
* the pages share one copy of the repository and a command already run with exactly the same
  text on an earlier page is not run again (its outputs are there).  That this does not hide a
  page which depends on another page's outputs is checked statically: every ``out/...`` path a
  command reads must be written (``-o``) by an earlier command of the same page.
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
PREFIXES = (".venv/bin/python cli.py", "python cli.py", "sprayplan")
SKIPPED = {"bench": "the benchmark suite takes minutes; tests/test_bench.py covers it"}
_FENCE = re.compile(r"^```([a-z]*)\s*$")
_EXIT = re.compile(r"#\s*exit\s+(\d+)\s*$")


def commands(page: Path) -> list[tuple[str, int]]:
    """(command without its comment, expected exit code) of every CLI line in the page's code
    blocks, in order."""
    out: list[tuple[str, int]] = []
    in_block = False
    pending = ""
    for raw in page.read_text(encoding="utf-8").splitlines():
        if _FENCE.match(raw.strip()):
            in_block = not in_block
            continue
        if not in_block:
            continue
        line = pending + raw.strip()
        if line.endswith("\\"):
            pending = line[:-1] + " "
            continue
        pending = ""
        if not line.startswith(PREFIXES):
            continue
        m = _EXIT.search(line)
        code = int(m.group(1)) if m else 0
        words = shlex.split(line, comments=True)
        out.append((shlex.join(words), code))
    return out


def _argv(command: str) -> list[str]:
    """The sprayplan arguments of a command line (after the program)."""
    words = shlex.split(command)
    if words[0] == "sprayplan":
        return words[1:]
    return words[2:]  # python cli.py ... / .venv/bin/python cli.py ...


def _reads_and_writes(argv: list[str]) -> tuple[list[str], list[str]]:
    writes = [argv[i + 1] for i, a in enumerate(argv[:-1]) if a in ("-o", "--outdir")]
    reads = [a for a in argv if a.startswith("out/") and a not in writes]
    return reads, writes


ALL = [(page, cmd, code) for page in PAGES for cmd, code in commands(page)]


def test_the_pages_have_commands():
    pages = {page.name for page, _, _ in ALL}
    assert {"README.md", "quickstart.md"} <= pages
    assert len(ALL) >= 20


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_each_page_writes_what_it_reads(page):
    """A page's commands read only outputs written by earlier commands of the same page."""
    written: list[str] = []
    for cmd, _ in commands(page):
        reads, writes = _reads_and_writes(_argv(cmd))
        for r in reads:
            assert any(r == w.rstrip("/") or r.startswith(w.rstrip("/") + "/") for w in written), (
                f"{page.name}: {cmd!r} reads {r}, which no earlier command of the page writes"
            )
        written += writes


def test_commands_have_no_placeholders():
    """No command line of the pages holds an unfilled placeholder such as [--path FILE]."""
    for page, cmd, _ in ALL:
        assert "[" not in cmd and "<" not in cmd, f"{page.name}: {cmd!r}"


@pytest.fixture(scope="module")
def fresh_copy(tmp_path_factory) -> Path:
    """The repository as a fresh clone would have it (no .git, .venv, outputs or caches)."""
    dst = tmp_path_factory.mktemp("clone") / "sprayplan"
    shutil.copytree(
        ROOT,
        dst,
        ignore=shutil.ignore_patterns(
            ".git", ".venv", "out", "demo-out", "__pycache__", ".pytest_cache", "*.egg-info"
        ),
    )
    return dst


def test_every_command_runs_as_written(fresh_copy):
    env = dict(os.environ, PYTHONPATH=str(fresh_copy), MPLBACKEND="Agg")
    done: set[str] = set()
    failures = []
    for page, cmd, code in ALL:
        argv = _argv(cmd)
        if argv and argv[0] in SKIPPED or cmd in done:
            continue
        done.add(cmd)
        proc = subprocess.run(
            [sys.executable, "cli.py", *argv],
            cwd=fresh_copy,
            env=env,
            capture_output=True,
            text=True,
            timeout=600,
        )
        if proc.returncode != code:
            failures.append(
                f"{page.name}: {cmd}\n  expected exit {code}, found {proc.returncode}\n"
                f"  {proc.stdout[-800:]}\n  {proc.stderr[-800:]}"
            )
    assert not failures, "\n".join(failures)


def test_every_option_has_help_and_every_command_an_example():
    """``--help``: a text on every option (its unit and default are in the texts), an example in
    every sub-command's epilog, and a top-level description of the program."""
    import argparse

    import cli

    top = cli._parser()
    assert "spray" in top.description and "Exit codes" in top.description
    sub = next(a for a in top._actions if isinstance(a, argparse._SubParsersAction))
    assert set(sub.choices) == set(cli.SUBCOMMANDS)
    for name, parser in sub.choices.items():
        assert parser.epilog and "python cli.py " + name in parser.epilog, name
        assert parser.formatter_class is argparse.RawDescriptionHelpFormatter
        for action in parser._actions:
            if action.help == argparse.SUPPRESS or isinstance(action, argparse._HelpAction):
                continue
            assert action.help and len(action.help) > 10, f"{name} {action.dest}: no help text"
            has_default = action.default not in (None, False, argparse.SUPPRESS)
            if has_default and not isinstance(action, argparse.BooleanOptionalAction):
                assert "default" in action.help, f"{name} {action.dest}: default not stated"
