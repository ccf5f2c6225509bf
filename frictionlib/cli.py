"""The command line: ``python -m frictionlib COMMAND [options]``.

Every command is one entry of :data:`COMMANDS`: its name, a one-line summary,
the run time to expect, and two functions in the module that owns the work,
named ``"module:function"`` so that ``--help`` imports nothing heavy:

- ``configure(parser)`` adds the command's options to its ``argparse`` parser;
- ``run(args) -> int`` does the work and returns the exit status.

A new command is one new entry here and those two functions beside the code
they call (for example :func:`frictionlib.thesis.configure_cli` and
:func:`frictionlib.thesis.run_cli` for ``reproduce``).
"""

from __future__ import annotations

import argparse
import importlib
import shutil
import textwrap
from dataclasses import dataclass

__all__ = ["Command", "COMMANDS", "MAX_COLUMNS", "build_parser", "main"]

#: The widest line any command prints [columns]: a wider terminal still gets lines that a
#: reader's eye can follow (and a narrower one gets lines wrapped to it).
MAX_COLUMNS = 100


def _columns():
    """The width to wrap to: the terminal's, at most :data:`MAX_COLUMNS`."""
    return min(MAX_COLUMNS, shutil.get_terminal_size((MAX_COLUMNS, 24)).columns)


class _HelpFormatter(argparse.HelpFormatter):
    """argparse's help, wrapped to :func:`_columns` (argparse alone fills any terminal)."""

    def __init__(self, prog):
        super().__init__(prog, width=_columns())


class _RawHelpFormatter(argparse.RawDescriptionHelpFormatter):
    """The top-level help: description and epilog as written (wrapped by
    :func:`build_parser`), options wrapped to :func:`_columns`."""

    def __init__(self, prog):
        super().__init__(prog, width=_columns())


@dataclass(frozen=True)
class Command:
    """One sub-command of ``python -m frictionlib``.

    Parameters
    ----------
    summary : str
        One line for ``--help``.
    runtime : str
        The run time to expect on a 2-core machine, e.g. ``"≈ 6 s (--quick ≈ 4 s)"``
        (measured with ``time python -m frictionlib COMMAND``; the notebooks' times are
        measured by ``benchmarks/notebooks.py``).
    configure, run : str
        ``"module:function"`` of the functions that add the options and run the command.
    """

    summary: str
    runtime: str
    configure: str
    run: str

    def load(self, which):
        """The function named by ``self.configure`` or ``self.run`` (``which``)."""
        module, _, name = getattr(self, which).partition(":")
        return getattr(importlib.import_module(module), name)


#: The commands, in the order ``--help`` lists them.
COMMANDS = {
    "reproduce": Command(
        summary="re-run the thesis's experiments of ch. 6–7 and compare with its numbers",
        runtime="≈ 6 s (--quick ≈ 4 s) with the compiled engine",
        configure="frictionlib.thesis:configure_cli", run="frictionlib.thesis:run_cli"),
    "handout": Command(
        summary="write the student hand-out OUT/ and OUT.zip (notebooks, wheel; no solutions)",
        runtime="≈ 5 s",
        configure="frictionlib.course:configure_handout", run="frictionlib.course:run_handout"),
    "grade": Command(
        summary="re-run submitted notebooks, grade them against solutions/ (CSV, Gradescope)",
        runtime="≈ 5–30 s per notebook (at most --timeout, default 120 s)",
        configure="frictionlib.course:configure_grade", run="frictionlib.course:run_grade"),
    "benchmark": Command(
        summary="is model-based compensation worth it? rank PD, PID, feed-forward, ADRC, "
                "C-O-A-L and the new controller on five tasks (notebook 09's tables; CSV)",
        runtime="≈ 30 s on an idle 2-core machine (27 CPU-s), a second once cached "
                "(--quick ≈ 7 CPU-s)",
        configure="frictionlib.benchmark:configure_cli", run="frictionlib.benchmark:run_cli"),
    "identify": Command(
        summary="identify a LuGre model from your own log (CSV, Parquet, .mat): parameters "
                "with standard errors, intervals and verdicts, fit and validation; writes the "
                "model JSON",
        runtime="≈ 10–60 s for a few seconds of log at 1 kHz (more with --starts)",
        configure="frictionlib.identification:configure_cli",
        run="frictionlib.identification:run_cli"),
}

DESCRIPTION = """\
Friction Compensation Lab: friction models, a simulated servo cart and model-based
friction compensation, after the thesis "Nonlinear Model-Based Friction Compensation
in Control Systems: Theory and Experiment". The notebooks are the main way in
(`jupyter lab notebooks/`); these commands run the same library headless."""


def build_parser():
    """The ``argparse`` parser of every command (options of each added by its module).

    Examples
    --------
    >>> parser = build_parser()
    >>> parser.parse_args(["reproduce", "--quick"]).quick
    True
    """
    width = max(len(name) for name in COMMANDS)
    indent = " " * (width + 4)
    columns = _columns()
    epilog = "commands (expected run time):\n" + "\n".join(
        textwrap.fill(cmd.summary, columns, initial_indent=f"  {name:<{width}}  ",
                      subsequent_indent=indent)
        + "\n" + textwrap.fill(f"({cmd.runtime})", columns, initial_indent=indent,
                               subsequent_indent=indent)
        for name, cmd in COMMANDS.items())
    parser = argparse.ArgumentParser(
        prog="python -m frictionlib", description=textwrap.fill(
            " ".join(DESCRIPTION.split()), columns), epilog=epilog,
        formatter_class=_RawHelpFormatter)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, cmd in COMMANDS.items():
        child = sub.add_parser(name, help=cmd.summary, description=f"{cmd.summary} "
                               f"({cmd.runtime}).", formatter_class=_HelpFormatter)
        cmd.load("configure")(child)
    return parser


def main(argv=None):
    """Parse ``argv`` (default ``sys.argv[1:]``), run the command, return its exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 0
    return int(COMMANDS[args.command].load("run")(args) or 0)
