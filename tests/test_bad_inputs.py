"""The bad-input corpus: every malformed file in tests/bad_inputs/ gives its exit code and message.

``tests/bad_inputs/expected.toml`` maps each corpus file to the CLI arguments that read it, the
expected exit code and a fragment of the expected message.  Every command runs through
``cli.main`` in-process; the message must be one line without a traceback, and an output
directory given to the command must stay empty (no partial output, no staging directory left).
"""

from __future__ import annotations

from pathlib import Path

import pytest
import tomllib

import cli

CORPUS = Path(__file__).resolve().parent / "bad_inputs"
EXPECTED = tomllib.loads((CORPUS / "expected.toml").read_text(encoding="utf-8"))
HELPERS = set(EXPECTED.pop("helpers"))


def test_every_corpus_file_has_an_entry_or_is_a_helper():
    files = {p.name for p in CORPUS.iterdir() if p.is_file() and p.name != "expected.toml"}
    assert files == set(EXPECTED) | HELPERS
    assert not set(EXPECTED) & HELPERS


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_corpus_entry(name, tmp_path, capsys):
    entry = EXPECTED[name]
    out = tmp_path / "out"
    argv = [
        a.replace("{file}", str(CORPUS / name))
        .replace("{dir}", str(CORPUS))
        .replace("{out}", str(out))
        for a in entry["command"]
    ]
    code = cli.main(argv)
    captured = capsys.readouterr()
    text = captured.out if entry.get("stream") == "stdout" else captured.err
    assert code == entry["exit"], captured.err + captured.out
    assert entry["message"] in text, text
    assert "Traceback" not in captured.err
    if code == 2:
        lines = captured.err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("sprayplan: error: ")
    if "{out}" in entry["command"]:
        assert not out.exists() or not any(out.iterdir())
        assert [p.name for p in tmp_path.iterdir() if p.name != "out"] == []  # no staging left
