"""Every command of the README, the user's guide, the examples' page and ``cli.py --help`` runs
as written, with the exit code it claims.

Where the commands come from:

* the fenced code blocks of ``README.md``, ``examples/README.md`` and ``docs/*.md``: the lines
  starting with ``.venv/bin/python cli.py``, ``python cli.py`` or ``sprayplan`` (a trailing
  ``\\`` joins the next line);
* the examples of ``cli.py --help`` and of every sub-command's ``--help`` (the lines starting
  with ``python cli.py``), as one more page, the top-level help first, then the sub-commands in
  the order ``--help`` lists them.

A trailing comment ``# exit N`` is the exit code the page promises; without one the command must
exit 0.  Each page's commands run in the page's order, as a reader would type them, from the
root of a fresh copy of the repository (without ``.git``, virtual environment or earlier
outputs), with this interpreter in place of ``.venv/bin/python``.  Each command writes its own
directory (``-o``) under ``out/`` of that copy, thrown away with it.

What is checked without running:

* a page's lines that run an example (``.venv/bin/python examples/NN_name.py``) name a script
  that ``tests/test_examples.py`` runs and checks;
* the commands in the prose (inline code such as ``cli.py plan ... --redundancy fixed`` or
  ``python -m benchmarks.bench_speed``) name a sub-command that exists with options it has, or
  a benchmark module that exists with the options it names;
* every ``out/...`` path a command reads is written (``-o``) by an earlier command of its page.

To keep the test short (a few minutes):

* ``bench`` is not run: the suite takes minutes (``tests/test_bench.py`` covers it);
* the pages share the copy, and a command that already ran with exactly the same arguments on an
  earlier page is not run again when its output directories still hold what it wrote (no other
  command wrote there since): the page then reads the same files it would have made.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [
    ROOT / "README.md",
    ROOT / "examples" / "README.md",
    *sorted((ROOT / "docs").glob("*.md")),
]
HELP_PAGE = "cli.py --help"
PREFIXES = (".venv/bin/python cli.py", "python cli.py", "sprayplan")
EXAMPLE_PREFIX = ".venv/bin/python examples/"
SKIPPED = {"bench": "the benchmark suite takes minutes; tests/test_bench.py covers it"}
_FENCE = re.compile(r"^```([a-z]*)\s*$")
_EXIT = re.compile(r"#\s*exit\s+(\d+)\s*$")
_INLINE = re.compile(r"`([^`\n]+)`")
_OPTION = re.compile(r"(?<![\w-])(--[a-z][a-z0-9-]*)")


def _command(line: str) -> tuple[str, int]:
    """(command without its comment, expected exit code) of one command line."""
    m = _EXIT.search(line)
    code = int(m.group(1)) if m else 0
    return shlex.join(shlex.split(line, comments=True)), code


def _block_lines(text: str) -> list[str]:
    """The lines of the fenced code blocks of a Markdown text (``\\`` continuations joined)."""
    out: list[str] = []
    in_block = False
    pending = ""
    for raw in text.splitlines():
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
        out.append(line)
    return out


def commands(page: Path) -> list[tuple[str, int]]:
    """(command, expected exit code) of every CLI line in the page's code blocks, in order."""
    return [_command(ln) for ln in _block_lines(page.read_text("utf-8")) if ln.startswith(PREFIXES)]


def help_commands() -> list[tuple[str, int]]:
    """(command, expected exit code) of the examples of ``cli.py --help`` and of every
    sub-command's ``--help`` (lines without a ``<placeholder>``), top-level first."""
    import cli

    top = cli._parser()
    sub = next(a for a in top._actions if isinstance(a, argparse._SubParsersAction))
    epilogs = [top.epilog] + [sub.choices[name].epilog for name in cli.SUBCOMMANDS]
    out = []
    for text in epilogs:
        for line in (text or "").splitlines():
            line = line.strip()
            if line.startswith("python cli.py ") and "<" not in line:
                out.append(_command(line))
    return out


def _argv(command: str) -> list[str]:
    """The sprayplan arguments of a command line (after the program)."""
    words = shlex.split(command)
    if words[0] == "sprayplan":
        return words[1:]
    return words[2:]  # python cli.py ... / .venv/bin/python cli.py ...


def _outdirs(argv: list[str]) -> list[str]:
    return [argv[i + 1] for i, a in enumerate(argv[:-1]) if a in ("-o", "--outdir")]


def _reads_and_writes(argv: list[str]) -> tuple[list[str], list[str]]:
    writes = _outdirs(argv)
    reads = [a for a in argv if a.startswith("out/") and a not in writes]
    return reads, writes


def _all_pages() -> list[tuple[str, list[tuple[str, int]]]]:
    return [(p.relative_to(ROOT).as_posix(), commands(p)) for p in PAGES] + [
        (HELP_PAGE, help_commands())
    ]


ALL = [(page, cmd, code) for page, cmds in _all_pages() for cmd, code in cmds]


def test_the_pages_have_commands():
    pages = {page for page, _, _ in ALL}
    assert {"README.md", "docs/quickstart.md", HELP_PAGE} <= pages
    assert len(ALL) >= 30
    # every sub-command's help gives at least one example that this test runs
    import cli

    named = {_argv(cmd)[0] for page, cmd, _ in ALL if page == HELP_PAGE}
    assert named == set(cli.SUBCOMMANDS)


@pytest.mark.parametrize("page", [name for name, _ in _all_pages()])
def test_each_page_writes_what_it_reads(page):
    """A page's commands read only outputs written by earlier commands of the same page."""
    written: list[str] = []
    for cmd, _ in dict(_all_pages())[page]:
        reads, writes = _reads_and_writes(_argv(cmd))
        for r in reads:
            assert any(r == w.rstrip("/") or r.startswith(w.rstrip("/") + "/") for w in written), (
                f"{page}: {cmd!r} reads {r}, which no earlier command of the page writes"
            )
        written += writes


def test_commands_have_no_placeholders():
    """No command line of the pages holds an unfilled placeholder such as [--path FILE]."""
    for page, cmd, _ in ALL:
        assert "[" not in cmd and "<" not in cmd, f"{page}: {cmd!r}"


def test_every_command_writes_its_own_directory():
    """Two different commands never write the same output directory: a reader who runs the
    pages in any order never finds one command's files where another's are expected (a command
    shown to be refused, exit 2, writes nothing)."""
    owner: dict[str, list[str]] = {}
    for page, cmd, code in ALL:
        if code == 2:
            continue
        argv = _argv(cmd)
        for d in _outdirs(argv):
            other = owner.setdefault(d.rstrip("/"), argv)
            assert other == argv, f"{page}: {cmd!r} writes {d}, as does {shlex.join(other)!r}"


def test_example_lines_name_tested_examples():
    """Every ``examples/NN_name.py`` a page runs exists and is run by tests/test_examples.py."""
    from tests.test_examples import CASES

    found = []
    for page in PAGES:
        for line in _block_lines(page.read_text("utf-8")):
            if line.startswith(EXAMPLE_PREFIX):
                script = shlex.split(line, comments=True)[1]
                found.append(script)
                assert (ROOT / script).is_file(), f"{page.name}: {script} does not exist"
                assert Path(script).name in CASES, f"{page.name}: {script} is not tested"
    assert found, "examples/README.md shows how to run an example"


def _inline_commands() -> list[tuple[str, str]]:
    """(page, inline code) of the commands named in the pages' prose and tables: ``cli.py ...``,
    ``python -m benchmarks...``, and a sub-command with arguments (``plan --batch JOBS``)."""
    import cli

    out = []
    for page in PAGES:
        for span in _INLINE.findall(page.read_text("utf-8")):
            words = span.split()
            if not words:
                continue
            if "cli.py" in words[:3] or " -m benchmarks." in f" {span}":
                out.append((page.relative_to(ROOT).as_posix(), span))
            elif words[0] in cli.SUBCOMMANDS and len(words) > 1:
                out.append((page.relative_to(ROOT).as_posix(), "cli.py " + span))
    return out


def test_inline_commands_name_real_sub_commands_and_options():
    """A command named in the prose (``cli.py plan ... --redundancy fixed``, ``python -m
    benchmarks.bench_speed``) names a sub-command (or a benchmark module) that exists, with
    options it has; a placeholder in capitals (``COMMAND``, ``PLANDIR``) stands for anything."""
    import cli

    top = cli._parser()
    sub = next(a for a in top._actions if isinstance(a, argparse._SubParsersAction))
    spans = _inline_commands()
    assert len(spans) >= 20
    for page, span in spans:
        words = span.split()
        options = _OPTION.findall(span)
        if "cli.py" in words:
            rest = words[words.index("cli.py") + 1 :]
            if not rest or rest[0].isupper() or rest[0] == "...":  # `cli.py COMMAND ...`
                continue
            parser = sub.choices.get(rest[0])
            assert parser is not None, f"{page}: `{span}` names no sub-command"
            known = {o for a in parser._actions for o in a.option_strings}
            for opt in options:
                assert opt in known, f"{page}: `{span}`: {rest[0]} has no option {opt}"
        else:
            module = words[words.index("-m") + 1]
            spec = importlib.util.find_spec(module)
            assert spec is not None and spec.origin, f"{page}: `{span}`: no module {module}"
            source = Path(spec.origin).read_text("utf-8")
            for opt in options:
                assert f'"{opt}"' in source, f"{page}: `{span}`: {module} has no option {opt}"


@pytest.fixture(scope="module")
def fresh_copy(tmp_path_factory) -> Path:
    """The repository as a fresh clone would have it (no .git, .venv, outputs or bytecode)."""
    dst = tmp_path_factory.mktemp("clone") / "sprayplan"
    shutil.copytree(
        ROOT,
        dst,
        ignore=shutil.ignore_patterns(
            ".git", ".venv", "out", "demo-out", "*.pyc", ".pytest_cache", "*.egg-info"
        ),  # numba's kernel caches (__pycache__/*.nbi, *.nbc) kept: compiling is not what is tested
    )
    return dst


def test_every_command_runs_as_written(fresh_copy):
    env = dict(os.environ, PYTHONPATH=str(fresh_copy), MPLBACKEND="Agg")
    done: set[tuple[str, ...]] = set()
    writer: dict[str, tuple[str, ...]] = {}  # output directory -> the last command writing it
    failures = []
    for page, cmd, code in ALL:
        argv = _argv(cmd)
        key = tuple(argv)
        outdirs = [d.rstrip("/") for d in _outdirs(argv)]
        if argv and argv[0] in SKIPPED:
            continue
        if key in done and all(writer.get(d) == key for d in outdirs):
            continue  # the same command ran on an earlier page; its outputs are still there
        done.add(key)
        proc = subprocess.run(
            [sys.executable, "cli.py", *argv],
            cwd=fresh_copy,
            env=env,
            capture_output=True,
            text=True,
            timeout=600,
        )
        writer.update({d: key for d in outdirs})
        if proc.returncode != code:
            failures.append(
                f"{page}: {cmd}\n  expected exit {code}, found {proc.returncode}\n"
                f"  {proc.stdout[-800:]}\n  {proc.stderr[-800:]}"
            )
    assert not failures, "\n".join(failures)


def test_every_option_has_help_and_every_command_an_example():
    """``--help``: a text on every option (its unit and default are in the texts), an example in
    every sub-command's epilog, and a top-level description of the program."""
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
