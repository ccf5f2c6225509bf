"""The reconciliation search of notebook 10, cached: `python benchmarks/reconcile.py`.

Runs :func:`frictionlib.studies.future_lab.reconcile` over every setting of
:data:`~frictionlib.studies.future_lab.SEARCH` (one unknown apparatus detail at a time)
and every row of the experiment table, at the five encoder phases of the full reproduction
(:data:`frictionlib.thesis.PHASES`: a median over two phases of a count of reversals flips
on one run), and writes the result
to ``frictionlib/data/reconciliation.json``, which notebook 10 reads
(:func:`~frictionlib.studies.future_lab.cached_reconciliation`). It takes minutes of CPU
(the figure is stored in the file), too long for a notebook that must run in under one.

Examples
--------
``python benchmarks/reconcile.py``; ``python benchmarks/reconcile.py --out /tmp/r.json``.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import time

from frictionlib import thesis
from frictionlib.studies import future_lab

DEFAULT_OUT = (pathlib.Path(__file__).resolve().parent.parent / "frictionlib" / "data"
               / future_lab.RECONCILIATION_FILE)


def main(argv: list[str] | None = None) -> None:
    """Run the search and write its JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(DEFAULT_OUT), help="the JSON file to write")
    args = parser.parse_args(argv)
    start = time.process_time()
    checks = future_lab.reconcile(future_lab.SEARCH, phases=thesis.PHASES)
    seconds = time.process_time() - start
    payload = future_lab.reconciliation_payload(checks, future_lab.SEARCH, thesis.PHASES,
                                                seconds)
    pathlib.Path(args.out).write_text(json.dumps(payload, indent=1, ensure_ascii=False) + "\n",
                                      encoding="utf-8")
    summary = future_lab.reconcile_summary(checks)
    print(summary.to_string(index=False))
    print(f"{seconds:.0f} s of CPU; written to {args.out}")


if __name__ == "__main__":
    main()
