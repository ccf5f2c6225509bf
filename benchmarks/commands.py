"""Every command of ``python -m frictionlib``, timed: `python benchmarks/commands.py`.

The run time ``--help`` quotes for each command (``frictionlib/cli.py``'s ``runtime``
strings) is measured here: each command runs in a fresh process as a user types it, in a
scratch folder, and its wall time, the CPU time of everything it started and the machine's
load average are recorded. The benchmark runs twice — with an empty results cache
(``FRICTIONLIB_CACHE_DIR`` a new folder: it computes) and again (it reads the cache) — and
``--quick`` with an empty one; ``handout`` runs with the results cached (it ships them).
``grade`` is timed per submission by ``benchmarks/grading.py``.

Writes ``benchmarks/commands.json`` (``--json`` elsewhere); ``python benchmarks/quotes.py
--write`` carries the figures into ``--help`` and the texts. Speed is reported here, never
asserted in tests.

Examples
--------
``python benchmarks/commands.py``, ``python benchmarks/commands.py reproduce benchmark.quick``.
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

ROOT = pathlib.Path(__file__).resolve().parents[1]
LOG = ROOT / "frictionlib" / "data" / "lab_open_loop_sine.csv"

#: name → (arguments after ``python -m frictionlib``, results cache: "empty", or "shared":
#: one folder for the run, that ``benchmark.cold`` fills and the later ones read)
COMMANDS = {
    "reproduce": (["reproduce"], "empty"),
    "reproduce.quick": (["reproduce", "--quick"], "empty"),
    "benchmark.cold": (["benchmark"], "shared"),
    "benchmark.cached": (["benchmark"], "shared"),
    "benchmark.quick": (["benchmark", "--quick"], "empty"),
    "handout": (["handout", "lab"], "shared"),  # the results it ships are cached
    "identify": (["identify", str(LOG), "--columns", "t=t,x=x_meas,u=u", "--K", "0.667",
                  "--resolution", "4.5378e-5", "--out", "model.json"], "empty"),
    # issue 25's speed target: a 20 s record at 1 kHz, three starts and the robust intervals
    # (the default): the coverage study's plant, continuous input and unlogged disturbance
    # (frictionlib.identification.coverage.mismatch_records, seed 0), written where {STUDY_20S}
    "identify.20s": (["identify", "{STUDY_20S}", "--K", "0.667", "--out", "model.json"],
                     "empty"),
    # the EMPS files are not shipped: measured only where FRICTIONLIB_EMPS_DIR names them
    "emps": (["emps"], "empty"),
}

#: Seconds of the identify.20s record.
STUDY_SECONDS = 20.0


def write_study_record(folder):
    """The 20 s study record of ``identify.20s`` as a CSV in ``folder`` (columns t, x, u); its path.

    Made here, before the clock starts: the timed command reads it like a user's log.
    """
    sys.path.insert(0, str(ROOT))
    import pandas as pd

    from frictionlib.identification.coverage import mismatch_records

    rec = mismatch_records(1, seed=0, duration=STUDY_SECONDS)[0]
    path = pathlib.Path(folder) / "study_20s.csv"
    pd.DataFrame({"t": rec.t, "x": rec.x, "u": rec.u}).to_csv(path, index=False)
    return str(path)


def _load():
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except (AttributeError, OSError):
        return None


def time_command(args, cache_dir):
    """Run ``python -m frictionlib *args`` in a scratch folder; its figures."""
    env = {**os.environ, "PYTHONPATH": str(ROOT), "FRICTIONLIB_CACHE_DIR": str(cache_dir)}
    with tempfile.TemporaryDirectory(prefix="command-bench-") as cwd:
        load, before = _load(), resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        done = subprocess.run([sys.executable, "-m", "frictionlib", *args], cwd=cwd, env=env,
                              capture_output=True, text=True)
        wall = time.perf_counter() - start
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return dict(argv=["python", "-m", "frictionlib", *args], wall_s=wall, cpu_s=cpu,
                exit_code=done.returncode, load_average_start=load,
                stderr_tail=done.stderr.strip().splitlines()[-3:] if done.returncode else [])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("commands", nargs="*", default=list(COMMANDS), help="names to time "
                        f"(default all: {', '.join(COMMANDS)})")
    parser.add_argument("--json", default=str(pathlib.Path(__file__).with_name("commands.json")))
    args = parser.parse_args(argv)
    unknown = [c for c in args.commands if c not in COMMANDS]
    if unknown:
        parser.error(f"unknown commands {unknown}; known: {', '.join(COMMANDS)}")
    path = pathlib.Path(args.json)
    report = json.loads(path.read_text(encoding="utf-8")) if path.is_file() else {}
    report.update(machine=platform.platform(), cpus=os.cpu_count(),
                  python=platform.python_version())
    report.setdefault("commands", {})
    with tempfile.TemporaryDirectory(prefix="command-cache-") as shared:
        records = {}
        for name in args.commands:
            command, cache = COMMANDS[name]
            if "{STUDY_20S}" in command and "STUDY_20S" not in records:
                records["STUDY_20S"] = write_study_record(shared)
            command = [a.format(**records) if a.startswith("{") else a for a in command]
            with tempfile.TemporaryDirectory(prefix="command-cache-") as empty:
                row = time_command(command, shared if cache == "shared" else empty)
            row["cache"] = cache
            row["measured"] = datetime.datetime.now().astimezone().isoformat(timespec="seconds")
            report["commands"][name] = row
            print(f"{name}: {row['wall_s']:.1f} s ({row['cpu_s']:.1f} CPU-s), exit "
                  f"{row['exit_code']}, load {row['load_average_start']}", file=sys.stderr)
    path.write_text(json.dumps(report, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
    print(f"(figures written to {path})")


if __name__ == "__main__":
    main()
