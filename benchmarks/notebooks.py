"""Run All of every notebook in a real kernel, timed: `python benchmarks/notebooks.py`.

What *Kernel → Restart Kernel and Run All Cells* costs a student: each notebook
is executed top to bottom by nbclient in a fresh ipykernel (the inline
matplotlib backend, as in JupyterLab: ``MPLBACKEND`` is removed from the
kernel's environment), in ``notebooks/`` as working directory. Per notebook it
reports the kernel start, the cells' total (the "Run All" time docs/labs.md
quotes, from the first cell's start to the last cell's reply) and every cell
slower than ``--slow`` seconds with the section (the last ``##`` heading above
it) and its first line. With ``--repeats N`` each notebook runs N times and
the median is reported (the spread too). The machine's load average is
recorded: on a shared machine other work slows every figure down.

Prints a Markdown table and writes the figures to ``benchmarks/notebooks.json``
(``--json`` elsewhere). Speed is reported here, never asserted in tests.

Examples
--------
``python benchmarks/notebooks.py`` (all notebooks), ``python benchmarks/notebooks.py
08_conclusions_and_future_work.ipynb --repeats 3``, ``python benchmarks/notebooks.py
09_compensator_benchmark.ipynb --cold-cache`` (a student's first run of a notebook whose
results are cached, figures to ``notebooks_cold.json``).
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import pathlib
import platform
import re
import resource
import statistics
import sys
import tempfile
import time

import nbformat
from nbclient import NotebookClient
from nbclient.exceptions import CellExecutionError

ROOT = pathlib.Path(__file__).resolve().parents[1]
NOTEBOOKS = ROOT / "notebooks"


def _seconds(cell, start_key, end_key):
    """Duration of a cell from nbclient's timing metadata (ISO timestamps), or None."""
    timing = cell.get("metadata", {}).get("execution", {})
    if start_key not in timing or end_key not in timing:
        return None
    parse = datetime.datetime.fromisoformat
    return (parse(timing[end_key].replace("Z", "+00:00"))
            - parse(timing[start_key].replace("Z", "+00:00"))).total_seconds()


def _section(source):
    """The text of a markdown cell's last ``##`` heading, or None."""
    heads = re.findall(r"^##+\s+(.+)$", source, flags=re.M)
    return heads[-1].strip() if heads else None


def run_notebook(path, timeout=600):
    """Execute ``path`` in a fresh kernel; returns dict of its timings.

    Keys: ``kernel_start_s`` (launch until ready), ``run_all_s`` (first cell
    starts → last cell replies), ``wall_s`` (the whole execution, kernel start
    and shutdown included), ``cpu_s`` (the CPU time of the kernel process and what it
    started, all threads, kernel start included: read from this process's reaped children,
    so it counts only the kernel — what the load of other work on the machine does not
    change) and ``cells``: a list of dict(``index``,
    ``section``, ``first_line``, ``seconds``) in notebook order; ``error``: None,
    or the cell that raised and the exception's name (the run stops there, as Run All does).
    """
    nb = nbformat.read(path, as_version=4)
    env_backend = os.environ.pop("MPLBACKEND", None)   # the kernel inherits this environment
    try:
        client = NotebookClient(nb, timeout=timeout, kernel_name="python3",
                                resources={"metadata": {"path": str(path.parent)}})
        wall, error = time.perf_counter(), None
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        with client.setup_kernel():
            kernel_start = time.perf_counter() - wall
            for index, cell in enumerate(nb.cells):
                try:
                    client.execute_cell(cell, index)
                except CellExecutionError as exc:
                    error = f"cell {index} raised {exc.ename}: {exc.evalue}"[:300]
                    break
        wall = time.perf_counter() - wall
        after = resource.getrusage(resource.RUSAGE_CHILDREN)  # the kernel was reaped
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    finally:
        if env_backend is not None:
            os.environ["MPLBACKEND"] = env_backend
    section, cells, first, last = None, [], None, None
    parse = datetime.datetime.fromisoformat
    for index, cell in enumerate(nb.cells):
        if cell.cell_type == "markdown":
            section = _section(cell.source) or section
            continue
        if cell.cell_type != "code":
            continue
        timing = cell.metadata.get("execution", {})
        if "iopub.execute_input" in timing and "shell.execute_reply" in timing:
            start = parse(timing["iopub.execute_input"].replace("Z", "+00:00"))
            end = parse(timing["shell.execute_reply"].replace("Z", "+00:00"))
            first = start if first is None else min(first, start)
            last = end if last is None else max(last, end)
        lines = [x for x in cell.source.splitlines() if x.strip()]
        cells.append(dict(index=index, section=section,
                          first_line=lines[0][:80] if lines else "",
                          seconds=_seconds(cell, "iopub.execute_input",
                                           "shell.execute_reply")))
    run_all = (last - first).total_seconds() if first is not None else None
    return dict(kernel_start_s=kernel_start, run_all_s=run_all, wall_s=wall, cpu_s=cpu,
                cells=cells, error=error)


def _load():
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except (AttributeError, OSError):
        return None


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("notebooks", nargs="*",
                        help="file names under notebooks/ (default: every notebook)")
    parser.add_argument("--repeats", type=int, default=1, help="runs per notebook (median)")
    parser.add_argument("--slow", type=float, default=0.5,
                        help="list cells slower than this many seconds (default 0.5)")
    parser.add_argument("--cold-cache", action="store_true",
                        help="give each run an empty results cache (FRICTIONLIB_CACHE_DIR: a "
                             "new temporary folder), as on a student's first run; figures to "
                             "notebooks_cold.json beside this file unless --json")
    parser.add_argument("--json", default=None)
    parser.add_argument("--folder", default=str(NOTEBOOKS),
                        help="where the notebooks are (default notebooks/ of this checkout; "
                             "benchmarks/handout.py passes a hand-out's)")
    args = parser.parse_args(argv)
    folder = pathlib.Path(args.folder)
    if args.json is None:
        args.json = str(pathlib.Path(__file__).with_name(
            "notebooks_cold.json" if args.cold_cache else "notebooks.json"))
    if args.repeats < 1:
        parser.error(f"--repeats {args.repeats}: must be at least 1")
    names = args.notebooks or sorted(p.name for p in folder.glob("*.ipynb"))
    missing = [n for n in names if not (folder / n).is_file()]
    if missing:
        parser.error(f"no such notebook under {folder}: {', '.join(missing)}")
    report = dict(measured=datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
                  machine=platform.platform(), cpus=os.cpu_count(),
                  python=platform.python_version(), interpreter=sys.executable,
                  repeats=args.repeats,
                  cache="cold" if args.cold_cache else "as found",
                  load_average_start=_load(), notebooks={})
    for name in names:
        runs = []
        for _ in range(args.repeats):
            if args.cold_cache:  # the kernel inherits this environment
                os.environ["FRICTIONLIB_CACHE_DIR"] = tempfile.mkdtemp(prefix="frictionlib-cold-")
            runs.append(run_notebook(folder / name))
            print(f"{name}: Run All {runs[-1]['run_all_s']:.1f} s "
                  f"(kernel start {runs[-1]['kernel_start_s']:.1f} s; kernel CPU "
                  f"{runs[-1]['cpu_s']:.1f} s)"
                  + (f"; STOPPED: {runs[-1]['error']}" if runs[-1]["error"] else ""),
                  file=sys.stderr)
        median = statistics.median(r["run_all_s"] for r in runs)
        # The slow cells of the run closest to the median.
        typical = min(runs, key=lambda r: abs(r["run_all_s"] - median))
        slow = [c for c in typical["cells"] if (c["seconds"] or 0) > args.slow]
        report["notebooks"][name] = dict(
            run_all_s=median, run_all_s_samples=[r["run_all_s"] for r in runs],
            kernel_start_s=statistics.median(r["kernel_start_s"] for r in runs),
            cpu_s=statistics.median(r["cpu_s"] for r in runs),
            load_average=_load(), slow_cells=slow, cells=typical["cells"],
            errors=[r["error"] for r in runs if r["error"]])
    report["load_average_end"] = _load()
    load = report["load_average_start"]
    print(f"Run All in a fresh kernel (nbclient), {report['measured'][:10]}, "
          f"{report['cpus']} cores, load average {load[0] if load else '—'} at the start; "
          f"median of {args.repeats} run{'s' if args.repeats > 1 else ''}"
          + ("; each run with an empty results cache" if args.cold_cache else "") + "\n")
    print(f"| notebook | Run All | kernel start | cells over {args.slow:g} s |\n|---|---|---|---|")
    for name, row in report["notebooks"].items():
        samples = row["run_all_s_samples"]
        spread = (f" ({min(samples):.1f}–{max(samples):.1f})" if len(samples) > 1 else "")
        slow = "; ".join(f"{c['section'] or 'first cells'}: `{c['first_line'][:40]}` "
                         f"{c['seconds']:.1f} s" for c in row["slow_cells"]) or "none"
        if row["errors"]:
            spread += f" — stopped early: {row['errors'][0]}"
        print(f"| `{name.removesuffix('.ipynb')}` | {row['run_all_s']:.1f} s{spread} | "
              f"{row['kernel_start_s']:.1f} s | {slow} |")
    pathlib.Path(args.json).write_text(json.dumps(report, indent=1, ensure_ascii=False),
                                       encoding="utf-8")
    print(f"\n(figures written to {args.json})")


if __name__ == "__main__":
    main()
