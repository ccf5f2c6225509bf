"""Every line the command line prints fits in :data:`frictionlib.cli.MAX_COLUMNS` columns.

Columns are what a terminal shows: one per character, two for a wide (East Asian) one,
none for a combining mark. Not bytes: "→", "−", "σ0²" and the non-breaking space that keeps
a number with its unit are 2–3 bytes in UTF-8 each, so a byte count (``awk length``,
``wc -L`` in the C locale) finds lines of 101–117 "columns" that a terminal shows in 100.
The help of every command is checked in a terminal wider than the limit (and the top level
in a narrow one, to which it wraps); the ``--quick`` outputs of ``reproduce`` and ``benchmark``,
which run simulations (seconds of CPU), are in the slow set.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import unicodedata
from pathlib import Path

import pytest

from frictionlib import cli

ROOT = Path(__file__).resolve().parent.parent


def columns(line: str) -> int:
    """How many terminal columns ``line`` takes."""
    width = 0
    for ch in line:
        if unicodedata.combining(ch):
            continue
        width += 2 if unicodedata.east_asian_width(ch) in ("W", "F") else 1
    return width


def too_wide(text: str, limit: int) -> list[str]:
    return [f"{columns(line)} columns: {line}" for line in text.splitlines()
            if columns(line) > limit]


def test_columns_counts_what_a_terminal_shows():
    assert columns("k_i = σ0² h/(γ α) → −3.125 %") == 28   # each a single column
    assert columns("表") == 2 and columns("e\u0301") == 1   # wide; combining accent
    assert too_wide("short\n" + "x" * 101, 100) == [f"101 columns: {'x' * 101}"]


def _helps():
    """The help of the top level and of every command, as ``--help`` prints it."""
    parser = cli.build_parser()
    yield "python -m frictionlib", parser.format_help()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for name, child in sub.choices.items():
        yield name, child.format_help()


@pytest.mark.parametrize("terminal", [200, 100])
def test_every_help_fits_100_columns(terminal, monkeypatch):
    # 200: a wide terminal, where argparse alone filled 194 columns; 100: the limit itself
    # (argparse wraps to 2 columns less than it is given)
    monkeypatch.setenv("COLUMNS", str(terminal))
    found = [f"{name}: {line}" for name, text in _helps()
             for line in too_wide(text, cli.MAX_COLUMNS)]
    assert not found, "\n".join(found)


def test_the_top_level_help_wraps_to_a_narrow_terminal(monkeypatch):
    # its description and command list are the project's text, wrapped to the terminal
    # (a sub-command's usage lines are argparse's, indented under the program's name)
    monkeypatch.setenv("COLUMNS", "60")
    found = too_wide(cli.build_parser().format_help(), 60)
    assert not found, "\n".join(found)


def _run(*args: str) -> str:
    env = dict(os.environ, COLUMNS="200", PYTHONPATH=str(ROOT))
    done = subprocess.run([sys.executable, "-m", "frictionlib", *args], cwd=ROOT, env=env,
                          capture_output=True, text=True, encoding="utf-8", timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    return done.stdout + done.stderr


@pytest.mark.slow
@pytest.mark.parametrize("command", [
    ["reproduce", "--quick"],
    # its tables are Markdown, one row a line where that fits, else one record per row
    # wrapped to 100 columns (frictionlib.benchmark.to_terminal); they were up to 251 wide
    ["benchmark", "--quick"],
], ids=["reproduce", "benchmark"])
def test_quick_runs_print_at_most_100_columns(command, tmp_path):
    out = _run(*command) if command[0] == "reproduce" else _run(
        *command, "--out", str(tmp_path / "benchmark"))
    assert out.strip(), f"{command}: printed nothing"
    found = too_wide(out, cli.MAX_COLUMNS)
    assert not found, "\n".join(found)
