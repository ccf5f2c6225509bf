"""The ``identify`` command: ``python -m frictionlib identify RECORD --out MODEL.json``.

:func:`configure_cli` adds its options to an ``argparse`` parser and :func:`run_cli` runs it
(see :mod:`frictionlib.cli`): read a record (:meth:`~frictionlib.records.Record.load`),
:func:`~frictionlib.identification.identify` it, print the report, optionally validate on a
second record, and write the model (:func:`~frictionlib.identification.save_model`).
"""

from __future__ import annotations

import argparse
import sys

import pandas as pd

from ..records import Record, existing_file
from .model_io import save_model
from .output_error import identify
from .replay import INPUT_HOLDS
from .uncertainty import ROBUST_WEIGHT

__all__ = ["configure_cli", "run_cli"]


def _parse_pairs(text: str | None, what: str) -> dict[str, str]:
    out = {}
    for item in filter(None, (s.strip() for s in (text or "").split(","))):
        key, sep, value = item.partition("=")
        if not sep or not key.strip() or not value.strip():
            raise ValueError(f"{what}: {item!r} is not NAME=VALUE")
        out[key.strip()] = value.strip()
    return out


def configure_cli(parser: argparse.ArgumentParser) -> None:
    """Options of ``python -m frictionlib identify`` (see :func:`run_cli`)."""
    parser.add_argument("record", help="the log: .csv, .txt, .parquet or .mat")
    parser.add_argument("--columns", default="",
                        help="ROLE=COLUMN,... with roles t (s), x (m) or counts, u (V) or "
                             "force (N), e.g. t=time,x=pos,u=volt (default: the role names)")
    parser.add_argument("--K", default=None,
                        help="force constant [N/V] for a voltage input (a number, or the name "
                             "of a scalar variable of a .mat file)")
    parser.add_argument("--count-size", type=float, default=None,
                        help="one encoder count [m], with the counts role")
    parser.add_argument("--resolution", type=float, default=None,
                        help="one encoder count [m] when x is in metres (default: read from "
                             "the data, the step of the position increments)")
    parser.add_argument("--glides", default=None,
                        help="CSV of steady glides with columns v_ss [m/s] and F_ss [N]")
    parser.add_argument("--directional", action="store_true",
                        help="separate friction for v > 0 and v < 0")
    parser.add_argument("--fix", default="",
                        help="NAME=VALUE,... parameters held fixed (SI), e.g. sigma0=1e5")
    parser.add_argument("--starts", type=int, default=3, help="output-error starts (default 3)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the starts (default 0)")
    parser.add_argument("--loss", default="linear", choices=sorted(ROBUST_WEIGHT),
                        help="least-squares loss (default linear)")
    parser.add_argument("--input-hold", default="zoh", choices=list(INPUT_HOLDS),
                        help="how the logged input reached the plant between samples: zoh "
                             "(held, a DAC; default) or linear (a continuous signal logged at "
                             "its samples)")
    parser.add_argument("--delay", type=float, default=None,
                        help="input delay [s] held fixed (default: fitted, with its interval)")
    parser.add_argument("--bootstrap", type=int, default=40,
                        help="re-fits behind the robust intervals (default 40; 0: the "
                             "correlated-residual sandwich alone)")
    parser.add_argument("--quiet", action="store_true",
                        help="no progress lines while fitting")
    parser.add_argument("--validate", default=None, metavar="OTHER",
                        help="a second record (same columns) to validate on")
    parser.add_argument("--out", required=True, help="where to write the model (JSON)")


def _progress(message: str) -> None:
    """A progress line on stderr (the report on stdout stays clean)."""
    print(f"  … {message}", file=sys.stderr, flush=True)


def run_cli(args: argparse.Namespace) -> int:
    """Run ``identify`` from the command line; prints the report, writes the JSON; exit status."""
    try:
        columns = _parse_pairs(args.columns, "--columns") or None
        K = args.K
        if K is not None:
            try:
                K = float(K)
            except ValueError:
                if not str(args.record).lower().endswith(".mat"):
                    raise ValueError(f"--K {args.K!r} is not a number (the name of a variable "
                                     "works only for a .mat record)") from None
        fixed = {k: float(v) for k, v in _parse_pairs(args.fix, "--fix").items()}
        kw = dict(K=K, count_size=args.count_size, resolution=args.resolution)
        record = Record.load(args.record, columns, **kw)
        glides = None
        if args.glides:
            glides = pd.read_csv(existing_file(args.glides, "glides CSV"), comment="#")
        print(f"read {record!r} from {args.record}", flush=True)
        fit = identify(record, directional=args.directional, glides=glides, fixed=fixed,
                       starts=args.starts, seed=args.seed, loss=args.loss,
                       input_hold=args.input_hold, delay=args.delay,
                       bootstrap=args.bootstrap,
                       progress=None if args.quiet else _progress)
        validation = None
        if args.validate:
            other = Record.load(args.validate, columns, **kw)
            validation = [fit.validate(other)]
        print(fit.report(validation))
        path = save_model(fit, args.out)
        print(f"\nmodel written to {path}")
        return 0
    except (ValueError, FileNotFoundError, ImportError, OSError) as exc:
        print(f"python -m frictionlib identify: error: {exc}", file=sys.stderr)
        return 2
