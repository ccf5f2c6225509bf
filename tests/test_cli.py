"""The command line (frictionlib.cli): every registered command parses and has help."""

import subprocess
import sys

import pytest

from frictionlib import cli


def test_help_lists_every_command_with_its_runtime():
    # wrapped to the terminal (at most 100 columns): compared with its line breaks as spaces
    text = " ".join(cli.build_parser().format_help().split())
    for name, cmd in cli.COMMANDS.items():
        assert name in text and cmd.summary in text and cmd.runtime in text


@pytest.mark.parametrize("name", sorted(cli.COMMANDS))
def test_every_command_resolves_its_functions(name):
    cmd = cli.COMMANDS[name]
    assert callable(cmd.load("configure")) and callable(cmd.load("run"))


def test_no_command_prints_help_and_exits_zero():
    out = subprocess.run([sys.executable, "-m", "frictionlib"], capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 0 and "reproduce" in out.stdout


def test_unknown_command_exits_nonzero():
    out = subprocess.run([sys.executable, "-m", "frictionlib", "no-such-command"],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode != 0 and "invalid choice" in out.stderr
