"""Time ``python -m frictionlib benchmark`` as a student meets it, cold and cached.

Each configuration (``--quick`` and the full run) is run in a fresh process with an empty result
cache (a temporary ``FRICTIONLIB_CACHE_DIR``, so nothing is served from an earlier run), and
then once more with that cache filled. Per run it records the wall time, the CPU time of the
child process (user + system, from ``resource.getrusage``) and the load average before and
after: on a shared machine other work slows the wall time down, the CPU time much less. The
compiled engine's own disk cache (``frictionlib/__pycache__/kernels``) is left alone; with
``--cold-kernel`` the runs use an empty numba cache folder instead (``NUMBA_CACHE_DIR``), so the
first run includes compiling the engine.

Prints a Markdown table and writes ``benchmarks/benchmark_cli.json`` (``--json`` elsewhere).
Speed is reported here, never asserted in tests (issue 24: ``--quick`` ≤ 30 s and the full run
≤ 3 min on the 2-core machine).

Examples
--------
``python benchmarks/benchmark_cli.py`` (both), ``python benchmarks/benchmark_cli.py --only
quick``, ``python benchmarks/benchmark_cli.py --cold-kernel``.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import pathlib
import platform
import resource
import subprocess
import sys
import tempfile
import time
from typing import Any

ROOT = pathlib.Path(__file__).resolve().parent.parent
CONFIGS = {"quick": ["--quick"], "full": []}


def _child_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def time_run(flags: list[str], env: dict[str, str]) -> dict[str, Any]:
    """One ``python -m frictionlib benchmark`` run: wall and CPU time [s], load, exit code."""
    load0 = os.getloadavg()
    cpu0, t0 = _child_cpu(), time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "frictionlib", "benchmark", *flags],
                          cwd=ROOT, env=env, capture_output=True, text=True)
    wall, cpu = time.perf_counter() - t0, _child_cpu() - cpu0
    progress = [ln for ln in proc.stderr.splitlines() if ln.startswith("[")]
    return {"wall_s": round(wall, 2), "cpu_s": round(cpu, 2), "returncode": proc.returncode,
            "load_average_before": [round(x, 2) for x in load0],
            "load_average_after": [round(x, 2) for x in os.getloadavg()],
            "progress_lines": len(progress), "last_line": (proc.stdout.strip().splitlines()
                                                           or [""])[-1],
            "stderr_tail": proc.stderr.strip().splitlines()[-3:] if proc.returncode else []}


def main(argv: list[str] | None = None) -> int:
    """Time the configurations, print a table, write the JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", choices=sorted(CONFIGS), help="time one configuration")
    parser.add_argument("--cold-kernel", action="store_true",
                        help="an empty numba cache: the first run compiles the engine")
    parser.add_argument("--json", default=str(ROOT / "benchmarks" / "benchmark_cli.json"))
    args = parser.parse_args(argv)
    out: dict[str, Any] = {"measured": datetime.datetime.now(datetime.UTC).isoformat(
        timespec="seconds"), "machine": platform.platform(), "cpus": os.cpu_count(),
        "python": platform.python_version(), "cold_kernel": args.cold_kernel, "runs": {}}
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, FRICTIONLIB_CACHE_DIR=str(pathlib.Path(tmp) / "results"),
                   PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
        if args.cold_kernel:
            env["NUMBA_CACHE_DIR"] = str(pathlib.Path(tmp) / "numba")
        for name, flags in CONFIGS.items():
            if args.only and name != args.only:
                continue
            for when in ("first run", "cached"):
                r = time_run(flags, env)
                out["runs"][f"{name}, {when}"] = r
                rows.append(f"| {name} | {when} | {r['wall_s']:.1f} | {r['cpu_s']:.1f} | "
                            f"{r['load_average_before'][0]:.1f} | {r['returncode']} |")
    print("| configuration | run | wall [s] | CPU [s] | load (1 min) | exit |")
    print("|---|---|---|---|---|---|")
    print("\n".join(rows))
    pathlib.Path(args.json).write_text(json.dumps(out, indent=1, ensure_ascii=False) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
