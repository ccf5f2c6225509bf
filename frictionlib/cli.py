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
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Literal

from . import text, timings

__all__ = ["Command", "COMMANDS", "MAX_COLUMNS", "build_parser", "main"]

#: The widest line any command prints [columns] (:data:`frictionlib.text.MAX_COLUMNS`).
MAX_COLUMNS = text.MAX_COLUMNS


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
    timing : str
        The run time to expect, as a template of measured figures, e.g. ``"{cli.reproduce}
        (--quick {cli.reproduce.quick})"``: each ``{key}`` is a time measured by
        ``benchmarks/commands.py`` or ``benchmarks/grading.py`` and collected by ``python
        benchmarks/quotes.py --write`` (:mod:`frictionlib.timings`); never a number written
        by hand (``tests/test_timings.py``).
    configure, run : str
        ``"module:function"`` of the functions that add the options and run the command.
    """

    summary: str
    timing: str
    configure: str
    run: str

    @property
    def runtime(self) -> str:
        """:attr:`timing` with the measured figures filled in (``--help`` shows it)."""
        return timings.measured(self.timing)

    def load(self, which: Literal["configure", "run"]) -> Callable[..., Any]:
        """The function named by ``self.configure`` or ``self.run`` (``which``)."""
        module, _, name = getattr(self, which).partition(":")
        return getattr(importlib.import_module(module), name)


#: The commands, in the order ``--help`` lists them.
COMMANDS = {
    "reproduce": Command(
        summary="re-run the thesis's experiments of ch. 6–7 and compare with its numbers",
        timing="{cli.reproduce} (--quick {cli.reproduce.quick}) with the compiled engine",
        configure="frictionlib.thesis:configure_cli", run="frictionlib.thesis:run_cli"),
    "handout": Command(
        summary="write the student hand-out OUT/ and OUT.zip (notebooks, wheel; no solutions)",
        timing="{cli.handout}",
        configure="frictionlib.course:configure_handout", run="frictionlib.course:run_handout"),
    "grade": Command(
        summary="re-run submitted notebooks, grade them against solutions/ (CSV, Gradescope)",
        timing="{grade.per_submission} per notebook-00 submission with --jobs 2 (each "
               "notebook at most --timeout, default 120 s)",
        configure="frictionlib.course:configure_grade", run="frictionlib.course:run_grade"),
    "benchmark": Command(
        summary="is model-based compensation worth it? PD, PID, ADRC, feed-forward PDs, C-O-A-L "
                "and the new controller with identified models, tuned and judged on different "
                "scenarios, as Pareto fronts of error against control noise (notebook 09's "
                "tables; CSV)",
        timing="{cli.benchmark.cold} with an empty results cache ({cli.benchmark.cold.cpu} "
               "of CPU), {cli.benchmark.cached} once cached (--quick {cli.benchmark.quick})",
        configure="frictionlib.benchmark:configure_cli", run="frictionlib.benchmark:run_cli"),
    "identify": Command(
        summary="identify a LuGre model from your own log (CSV, Parquet, .mat): parameters "
                "with standard errors, intervals and verdicts, fit and validation; writes the "
                "model JSON",
        timing="{cli.identify} for the lab's open-loop sine log, lab_open_loop_sine.csv "
               "(more with --starts)",
        configure="frictionlib.identification.cli:configure_cli",
        run="frictionlib.identification.cli:run_cli"),
    "emps": Command(
        summary="the EMPS benchmark (real servo data, not shipped): IDIM-LS against closed-loop "
                "output-error Coulomb and LuGre models, force prediction and closed-loop "
                "position (notebook 05b's table; --markdown for the README's)",
        timing="{cli.emps} from the cached fits; --refit fits again",
        configure="frictionlib.studies.own_data:configure_cli",
        run="frictionlib.studies.own_data:run_cli"),
}

DESCRIPTION = """\
Friction Compensation Lab: friction models, a simulated servo cart and model-based
friction compensation, after the thesis "Nonlinear Model-Based Friction Compensation
in Control Systems: Theory and Experiment". The notebooks are the main way in
(`jupyter lab notebooks/`); these commands run the same library headless."""


def build_parser() -> argparse.ArgumentParser:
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
    epilog = textwrap.fill(timings.measured(
        "commands (run time measured by benchmarks/commands.py on the project's 2-core test "
        "machine, at a 1-minute load average of up to {cli.load}: wall times include waiting "
        "for a core):"), columns) + "\n" + "\n".join(
        textwrap.fill(cmd.summary, columns, initial_indent=f"  {name:<{width}}  ",
                      subsequent_indent=indent, break_on_hyphens=False)
        + "\n" + textwrap.fill(f"({cmd.runtime})", columns, initial_indent=indent,
                               subsequent_indent=indent, break_on_hyphens=False)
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


def main(argv: Sequence[str] | None = None) -> int:
    """Parse ``argv`` (default ``sys.argv[1:]``), run the command, return its exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 0
    return int(COMMANDS[args.command].load("run")(args) or 0)
