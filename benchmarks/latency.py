"""Panel latency in a real browser, as a Markdown table: `python benchmarks/latency.py`.

Runs the real-browser test (``tests/browser/``: JupyterLab in headless Chromium, every
panel of notebooks 02, 03, 05, 06, 07 and 08; its first slider and its main control each
moved with the mouse to values not shown before) with ``--repeats`` moves per control, then
turns its report (``test-artifacts/latency.json``) into the table the README quotes: per
panel, pointer release → the new figure decoded in the page (median, min–max), the
interval between figures while dragging a slider that follows the drag, and where the
median change's time goes (kernel: compute, drawing, PNG encoding; the rest: page →
kernel → page and decoding). A panel over its target gets a line saying where the time
goes. The machine's load average is part of the header: on a shared machine other work
slows every figure down.

The report goes to ``--json`` (default ``test-artifacts/latency.json``) and, without the
kernels' raw callback logs, to ``benchmarks/latency.json``, which the README's table cites.
``--from-json FILE`` only formats an existing report; ``--readme`` also writes the table
into README.md between the ``<!-- latency:begin -->`` and ``<!-- latency:end -->`` marks.
Speed is reported here, never asserted in tests (the test asserts that every move reached
the figure and that every timed figure has its breakdown).

Examples
--------
``python benchmarks/latency.py --repeats 7``; ``python benchmarks/latency.py --from-json
test-artifacts/latency.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
DEFAULT_JSON = ROOT / "test-artifacts" / "latency.json"
#: The report without the kernels' raw logs, kept with the project (the README's source).
SUMMARY_JSON = pathlib.Path(__file__).with_name("latency.json")
BEGIN, END = "<!-- latency:begin -->", "<!-- latency:end -->"


def run_browser_test(repeats, report, notebooks=None):
    """Run tests/browser with ``repeats`` drags per panel; returns pytest's exit code."""
    env = dict(os.environ, FRICTIONLIB_LATENCY_REPEATS=str(repeats),
               FRICTIONLIB_LATENCY_JSON=str(report))
    if notebooks:
        env["FRICTIONLIB_LATENCY_NOTEBOOKS"] = ",".join(notebooks)
    cmd = [sys.executable, "-m", "pytest", str(ROOT / "tests" / "browser"), "-o", "addopts=",
           "-q", "-p", "no:cacheprovider"]
    return subprocess.run(cmd, cwd=ROOT, env=env).returncode


def _ms(value):
    return "—" if value is None else f"{value:.0f} ms"


def table(report):
    """The Markdown header sentence, table and notes of a latency report (a dict)."""
    start, end = report.get("load_average_start"), report.get("load_average_end")
    load = (f"1-minute load average {start[0]:.1f} at the start and {end[0]:.1f} at the end"
            if start and end else "load average not available")
    # Below one runnable process per core at the start nothing else was competing; the rise
    # during the run is the browser, the server and the kernel themselves.
    if start and start[0] < 0.5 * report["cpus"]:
        load += "; no other work on the machine when it started"
    elif start:
        load += "; other work was using the same cores"
    lines = [
        f"Measured by `python benchmarks/latency.py` on {report['measured'][:10]} on this "
        f"project's {report['cpus']}-core machine in JupyterLab in headless Chromium "
        f"({load}). Per panel, its first slider and its main control (one row each; once "
        f"if they are the same) are each moved {report['repeats']} times, every move to a "
        f"value the panel has not shown yet (0.38 of the slider's track further, wrapping "
        f"at its end; a choice: its next option): release of the mouse → the new figure "
        f"decoded in the page, median (min–max) of the moves that changed the figure; for "
        f"a slider that follows the drag, also the median interval between figures while "
        f"dragging. Where the time goes, medians of each part: in the kernel, "
        f"compute (simulation, metrics), draw and encode (the figure, PNG); transport is "
        f"page → kernel (while dragging, also waiting for the kernel to finish the previous "
        f"change) and kernel → page; browser is decoding the PNG. Targets: "
        f"{report['target_ms']:.0f} ms after "
        f"release, a figure at least every {report['follow_target_ms']:.0f} ms while "
        f"dragging. The figures are in `benchmarks/latency.json`.",
        "",
        "| panel (notebook) | control moved | release → figure | while dragging | "
        "compute / draw / encode | PNG | transport / browser | met |",
        "|---|---|---|---|---|---|---|---|",
    ]
    notes = []
    for row in report["panels"]:
        rel = row["release_ms"]
        b = row.get("breakdown_ms") or {}
        transport = sum(b.get(k) or 0.0 for k in ("browser_send", "to_kernel", "to_page"))
        interval = (row.get("interval_ms") or {}).get("median")
        met = rel["median"] is not None and rel["median"] <= report["target_ms"]
        if row["follows"]:
            met = met and interval is not None and interval <= report["follow_target_ms"]
        span = (f"{rel['median']:.0f} ms ({rel['min']:.0f}–{rel['max']:.0f})"
                if rel["median"] is not None else "no figure")
        how = "dragged" if row["kind"] == "slider" else "clicked"
        role = f"; {row['role']}" if row.get("role") else ""
        lines.append(
            f"| {row['name']} ({row['notebook'][:2]}) | {row['label']} ({how}{role}) | {span} | "
            f"{'every ' + _ms(interval) if row['follows'] else 'acts on release'} | "
            + (" / ".join(_ms(b.get(k)) for k in ("compute", "draw", "encode")) if b else "—")
            + f" | {row['png_kB']:.0f} kB | " if row.get("png_kB") else " | — | ")
        lines[-1] += (f"{_ms(transport)} / {_ms(b.get('browser_show'))}" if b else "—")
        lines[-1] += f" | {'yes' if met else '**no**'} |"
        if not met or row.get("moves_with_the_same_picture"):
            notes.append(f"- **{row['name']}**, {row.get('control', '')}: {row['verdict']}.")
    return "\n".join(lines + ([""] + notes if notes else []))


def write_readme(markdown, readme=ROOT / "README.md"):
    """Replace the block between the latency marks of README.md by ``markdown``."""
    text = readme.read_text(encoding="utf-8")
    if BEGIN not in text or END not in text:
        raise SystemExit(f"{readme} has no {BEGIN} … {END} block to replace")
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    readme.write_text(f"{head}{BEGIN}\n{markdown}\n{END}{tail}", encoding="utf-8")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=5, help="drags per panel (median)")
    parser.add_argument("--notebooks", help="comma-separated notebook file names "
                                            "(default: the test's, 02–08)")
    parser.add_argument("--json", default=str(DEFAULT_JSON), help="where the report goes")
    parser.add_argument("--from-json", help="format this report; run nothing")
    parser.add_argument("--readme", action="store_true",
                        help="write the table into README.md between the latency marks")
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error(f"--repeats {args.repeats}: must be at least 1")
    code = 0
    path = pathlib.Path(args.from_json or args.json)
    if not args.from_json:
        code = run_browser_test(args.repeats, path,
                                args.notebooks.split(",") if args.notebooks else None)
    if not path.is_file():
        raise SystemExit(f"no report at {path} (the browser test skipped or failed early)")
    report = json.loads(path.read_text(encoding="utf-8"))
    markdown = table(report)
    print(markdown)
    if not args.from_json:
        for notebook in report.get("notebooks", {}).values():
            notebook.pop("kernel_log", None)   # raw; the full report stays at --json
        SUMMARY_JSON.write_text(json.dumps(report, indent=1, ensure_ascii=False),
                                encoding="utf-8")
    if code:
        print(f"\n(the browser test failed, exit code {code}: the table shows what it measured)",
              file=sys.stderr)
    if args.readme:
        write_readme(markdown)
    return code


if __name__ == "__main__":
    sys.exit(main())
