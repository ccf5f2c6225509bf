"""Grading many submissions, each in its own sandbox, timed: `python benchmarks/grading.py`.

Makes ``--n`` submissions of notebook 00 (one folder per student, as learning systems
download them), a mix of what a class hands in — every exercise right, one wrong, a cell that
raises, an exercise left unanswered — and grades them with ``python -m frictionlib grade
SUBMISSIONS --jobs J`` as an instructor would: each submission in its own bubblewrap sandbox
(``frictionlib.sandbox``), ``--jobs`` at a time. Records the wall time in all and per
submission, the rows it wrote and the machine's load average (other work on the cores slows
every figure down). Not the CPU time: the kernels run inside bubblewrap's own process tree,
whose CPU time does not reach this process's ``RUSAGE_CHILDREN`` (it read 0.1 CPU-s per
submission), so it would be a false figure.

Writes ``benchmarks/grading.json`` (``--json`` elsewhere); ``python benchmarks/quotes.py
--write`` carries the figures into the texts that quote them. Speed is reported here, never
asserted in tests.

Examples
--------
``python benchmarks/grading.py`` (100 submissions, 2 jobs), ``python benchmarks/grading.py
--n 10 --jobs 1``.
"""

from __future__ import annotations

import argparse
import csv
import datetime
import json
import os
import pathlib
import platform
import subprocess
import sys
import tempfile
import time

import nbformat

ROOT = pathlib.Path(__file__).resolve().parents[1]
NB00 = ROOT / "notebooks" / "00_start_here.ipynb"
_SOLUTIONS = json.loads((ROOT / "solutions" / "00.json").read_text(encoding="utf-8"))
#: The right answers, and a known mistake for "one wrong" (the instructor's solutions/00.json).
RIGHT = {i: _SOLUTIONS[i]["answer"] for i in ("00.1", "00.2", "00.3")}
WRONG = _SOLUTIONS["00.2"]["wrong"][0]["answer"]
KINDS = ("right", "one wrong", "a cell raises", "one unanswered")


def submission(kind):
    """Notebook 00 as a student of ``kind`` (one of :data:`KINDS`) hands it in."""
    nb = nbformat.read(NB00, as_version=4)
    answers = dict(RIGHT)
    if kind == "one wrong":
        answers["00.2"] = WRONG
    if kind == "one unanswered":
        del answers["00.3"]
    for cell in nb.cells:
        for exercise, value in answers.items():
            if cell.cell_type == "code" and f'check("{exercise}"' in cell.source:
                cell.source = cell.source.replace("answer = None", f"answer = {value!r}")
    if kind == "a cell raises":
        nb.cells.insert(len(nb.cells) - 1, nbformat.v4.new_code_cell("x = 1 / 0"))
    return nb


def _load():
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except (AttributeError, OSError):
        return None


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--n", type=int, default=100, help="submissions (default 100)")
    parser.add_argument("--jobs", type=int, default=2, help="graded at once (default 2)")
    parser.add_argument("--timeout", type=float, default=120.0)
    parser.add_argument("--json", default=str(pathlib.Path(__file__).with_name("grading.json")))
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="grading-bench-") as tmp:
        subs = pathlib.Path(tmp) / "submissions"
        for i in range(args.n):
            (subs / f"student{i:03d}").mkdir(parents=True)
            nbformat.write(submission(KINDS[i % len(KINDS)]),
                           subs / f"student{i:03d}" / NB00.name)
        out = pathlib.Path(tmp) / "grades.csv"
        load_start = _load()
        start = time.perf_counter()
        done = subprocess.run([sys.executable, "-m", "frictionlib", "grade", str(subs),
                               "--out", str(out), "--jobs", str(args.jobs), "--timeout",
                               str(args.timeout)], cwd=tmp, capture_output=True, text=True,
                              env={**os.environ, "PYTHONPATH": str(ROOT)})
        wall = time.perf_counter() - start
        if done.returncode != 0:
            raise SystemExit(f"grade failed ({done.returncode}):\n{done.stderr[-2000:]}")
        with open(out, encoding="utf-8", newline="") as f:
            rows = list(csv.DictReader(f))
    report = dict(
        measured=datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
        machine=platform.platform(), cpus=os.cpu_count(), python=platform.python_version(),
        notebook=NB00.name, submissions=args.n, jobs=args.jobs, kinds=list(KINDS),
        wall_s=wall, per_submission_s=wall / args.n, rows=len(rows),
        rows_correct=sum(r["correct"] == "yes" for r in rows),
        rows_with_error=sum(bool(r["error"]) for r in rows),
        load_average_start=load_start, load_average_end=_load(),
        grader_summary=done.stdout.strip().splitlines()[-1])
    pathlib.Path(args.json).write_text(json.dumps(report, indent=1, ensure_ascii=False) + "\n",
                                       encoding="utf-8")
    print(f"{args.n} submissions of {NB00.name}, --jobs {args.jobs}: {wall:.0f} s in all, "
          f"{wall / args.n:.1f} s per submission; "
          f"{report['rows_correct']} of {len(rows)} rows correct; load average "
          f"{load_start[0] if load_start else '—'} at the start\n(figures written to {args.json})")


if __name__ == "__main__":
    main()
