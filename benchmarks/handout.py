"""A student's first session on the hand-out, timed: `python benchmarks/handout.py`.

What installing the hand-out costs and how long the notebooks then take, measured the way a
student meets them:

1. the hand-out is built (``python -m frictionlib handout``: the stripped notebooks, the wheel
   with the instructor's cached benchmark results, ``requirements.txt`` with numba and
   ``requirements-without-numba.txt``);
2. each of the two installs goes into a new virtual environment exactly as the hand-out's
   README says (``python -m pip install -r requirements.txt ./frictionlib-….whl``, from the
   package index; its wall time and the environment's size are recorded);
3. each notebook asked for is run top to bottom in a fresh kernel of that environment
   (``benchmarks/notebooks.py --cold-cache --folder`` on the hand-out's notebooks), with every
   cache empty: a new results folder (``FRICTIONLIB_CACHE_DIR``), a new Matplotlib folder
   (``MPLCONFIGDIR``: its font cache is built again), and the fresh install's numba has
   compiled nothing yet.

``--local`` (an offline machine): instead of the package index, the new environment borrows
this project's installed packages through a ``.pth`` file (the same pinned versions) and
installs only the wheel; the fallback hides numba behind a module that fails to import, as if
it were not installed. Install times are then not those of a download, and are not reported.

Writes ``benchmarks/handout.json`` (``--json`` elsewhere); ``python benchmarks/quotes.py
--write`` carries its figures into the texts that quote them. Speed is reported here, never
asserted in tests.

Examples
--------
``python benchmarks/handout.py`` (notebooks 06 and 09, both installs),
``python benchmarks/handout.py --notebooks 00 09 --installs numba``.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import pathlib
import platform
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
INSTALLS = {"numba": "requirements.txt", "fallback": "requirements-without-numba.txt"}


def _size_mb(folder):
    return sum(p.stat().st_size for p in pathlib.Path(folder).rglob("*")
               if p.is_file() and not p.is_symlink()) / 1e6


def _load():
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except (AttributeError, OSError):
        return None


def build_handout(out):
    """Build the hand-out into ``out`` with this checkout's library; its wall time [s]."""
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "frictionlib", "handout", str(out)], check=True,
                   cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)},
                   stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def install(handout, install, venv, local):
    """A new environment at ``venv`` with the hand-out installed as its README says.

    Returns ``{"seconds": wall time of pip, or None with --local, "size_mb": …}``.
    """
    subprocess.run([sys.base_prefix + "/bin/python3", "-m", "venv", str(venv)], check=True)
    py = str(venv / "bin" / "python")
    wheel = next(handout.glob("frictionlib-*.whl"))
    site = pathlib.Path(subprocess.run([py, "-c", "import sysconfig; print(sysconfig."
                                        "get_paths()['purelib'])"], capture_output=True,
                                       text=True, check=True).stdout.strip())
    if local:
        (site / "project_env.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
        if install == "fallback":  # found before the borrowed numba
            (site / "numba").mkdir()
            (site / "numba" / "__init__.py").write_text(
                'raise ImportError("numba is not installed (the hand-out\'s fallback)")\n')
        cmd = [py, "-m", "pip", "install", "--no-deps", "--quiet", str(wheel)]
    else:
        cmd = [py, "-m", "pip", "install", "--quiet", "-r",
               str(handout / INSTALLS[install]), str(wheel)]
    start = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    seconds = time.perf_counter() - start
    return {"seconds": None if local else seconds, "size_mb": _size_mb(venv),
            "requirements": INSTALLS[install]}


def run_notebooks(venv, folder, names, out_json):
    """Run All of ``names`` in the environment's own kernel, caches empty; the report."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "NUMBA_CACHE_DIR", "FRICTIONLIB_CACHE_DIR", "MPLBACKEND")}
    # Matplotlib's font cache empty too, as on a student's first session.
    env["MPLCONFIGDIR"] = tempfile.mkdtemp(prefix="handout-mpl-", dir=venv)
    subprocess.run([str(venv / "bin" / "python"), str(ROOT / "benchmarks" / "notebooks.py"),
                    *names, "--cold-cache", "--folder", str(folder), "--json", str(out_json)],
                   check=True, env=env, cwd=folder)
    return json.loads(pathlib.Path(out_json).read_text(encoding="utf-8"))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--notebooks", nargs="*", default=["06", "09"],
                        help="notebook ids to run (default 06 09)")
    parser.add_argument("--installs", nargs="*", default=list(INSTALLS), choices=list(INSTALLS))
    parser.add_argument("--local", action="store_true",
                        help="borrow this project's packages instead of downloading them")
    parser.add_argument("--json", default=str(pathlib.Path(__file__).with_name("handout.json")))
    args = parser.parse_args(argv)
    report = dict(measured=datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
                  machine=platform.platform(), cpus=os.cpu_count(),
                  python=platform.python_version(), source="local" if args.local else "pip",
                  load_average_start=_load(), installs={})
    with tempfile.TemporaryDirectory(prefix="handout-bench-") as tmp:
        tmp = pathlib.Path(tmp)
        report["build_s"] = build_handout(tmp / "lab")
        notebooks = tmp / "lab" / "notebooks"
        names = [p.name for n in args.notebooks for p in sorted(notebooks.glob(f"{n}_*.ipynb"))]
        if len(names) != len(args.notebooks):
            parser.error(f"notebooks {args.notebooks}: found only {names}")
        for kind in args.installs:
            venv = tmp / f"venv-{kind}"
            entry = install(tmp / "lab", kind, venv, args.local)
            print(f"{kind}: installed ({entry['size_mb']:.0f} MB"
                  + (f", {entry['seconds']:.0f} s" if entry["seconds"] else "") + ")",
                  file=sys.stderr)
            run = run_notebooks(venv, notebooks, names, tmp / f"{kind}.json")
            entry["notebooks"] = {n: {k: run["notebooks"][n].get(k) for k in
                                      ("run_all_s", "kernel_start_s", "cpu_s", "load_average",
                                       "slow_cells", "errors")}
                                  for n in names}
            report["installs"][kind] = entry
            shutil.rmtree(venv)
            report["load_average_end"] = _load()
            # after each install, so that a stopped run keeps what it finished
            pathlib.Path(args.json).write_text(
                json.dumps(report, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
    for kind, entry in report["installs"].items():
        for name, row in entry["notebooks"].items():
            print(f"{kind:8s} {name}: Run All {row['run_all_s']:.1f} s"
                  + (f" (kernel CPU {row['cpu_s']:.1f} s)" if row.get("cpu_s") else "")
                  + (f" — stopped: {row['errors'][0]}" if row["errors"] else ""))
    print(f"(figures written to {args.json})")


if __name__ == "__main__":
    main()
