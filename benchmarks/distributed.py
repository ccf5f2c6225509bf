"""simulate_batch on a dask LocalCluster: throughput against the local batch, and a study of
10⁵ scenarios over a PlantDistribution: `python benchmarks/distributed.py`.

Two parts, both on a :class:`distributed.LocalCluster` of ``--workers`` processes of one
thread each (``frictionlib.simulation.distributed.connect``):

1. **Throughput.** ``--scenarios`` runs (the study's scenario, below) as one local batch (this
   process, the compiled kernel on all cores) and on the cluster in chunks of each
   ``--chunks`` size. Per run: wall time, CPU time (this process plus every worker, from
   ``time.process_time`` in each), scenarios per second, per second per core, and the
   overhead per scenario against the local batch (wall and CPU). The kernel is loaded (or
   compiled) everywhere by a small warm-up batch first, so compile time is not counted.
2. **The study.** ``--study`` scenarios (default 10⁵): each controller of :data:`CONTROLLERS`,
   tuned on the nominal model, on the same ``--study // len(CONTROLLERS)`` plants drawn from
   :data:`DISTRIBUTION` (plants it was not tuned on: the benchmark out of sample), in blocks
   of ``--block`` scenarios per ``simulate_batch`` call (each block's records are reduced to
   their steady-state error and dropped, so memory stays at one block). Its progress goes to
   stderr (``text_progress``). Per controller: the median and 95th percentile of the
   steady-state error |e_ss| [µm] over the last quarter second, the fraction within 1 mm
   (10 % of the step), the fraction that diverged; and the study's throughput.

The full benchmark of ``frictionlib.benchmark`` (its tasks and contenders) is being rewritten
elsewhere; this study runs its question — how do the controllers fare on plants that are not
the model? — directly through ``simulate_batch`` over a ``PlantDistribution``.

The report goes to ``--json`` (default ``benchmarks/distributed.json``) and as Markdown to
stdout; ``--docs`` writes it into docs/distributed.md between ``<!-- distributed:begin -->``
and ``<!-- distributed:end -->``. ``--from-json FILE`` only formats a report. On a machine
shared with other work the wall times are noisy (the header gives the load average); the CPU
times less so. Speed is reported here, never asserted in tests.

Examples
--------
``python benchmarks/distributed.py --scenarios 4000 --chunks 250 1000 2000 --study 100000``
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import sys
import time

# This file's name is dask's `distributed`: its folder, first on sys.path when it runs as a
# script, must not shadow the package.
HERE = pathlib.Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if pathlib.Path(p or os.curdir).resolve() != HERE]

import numpy as np  # noqa: E402

from frictionlib import simulate_batch  # noqa: E402
from frictionlib.distributions import PlantDistribution, Spread, batch_kwargs  # noqa: E402
from frictionlib.maps import make_controller  # noqa: E402
from frictionlib.params import Sensing  # noqa: E402
from frictionlib.references import Step  # noqa: E402
from frictionlib.simulation import SimulationError  # noqa: E402
from frictionlib.simulation.distributed import connect, kernel_status, text_progress  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]
DEFAULT_JSON = pathlib.Path(__file__).with_name("distributed.json")
DOCS = ROOT / "docs" / "distributed.md"
BEGIN, END = "<!-- distributed:begin -->", "<!-- distributed:end -->"

#: Each scenario: a 1 cm step, 1 s at 5 kHz on the thesis's quantised apparatus, kept at 100 Hz.
RUN = dict(reference=Step(0.01), duration=1.0, sample_rate=5000.0, record_every=50)
#: The contenders, tuned on the nominal model: the thesis's PD (poles −13 ± 13i) and its new
#: dynamic feedback (−10 ± 10i, the thesis runs it at 5 kHz).
CONTROLLERS = {"PD": ("pd", dict(k1=676.0, k2=47.4)),
               "dynamic feedback": ("dynamic_feedback", dict(pole_radius=10.0 * 2 ** 0.5))}
#: The plants: ±20 % on F_C, F_S − F_C, σ2, σ0, σ1; ±10 % mass; a delay of up to 1 ms.
DISTRIBUTION = PlantDistribution(friction=Spread(0.2), viscous=Spread(0.2),
                                 bristles=Spread(0.2), mass=Spread(0.1), delay=(0.0, 1e-3))
SENSING = Sensing.quantised()
#: Steady-state window at the end of each run [s].
WINDOW = 0.25
#: A run ends "on target" within this steady-state error [m]: 10 % of the step.
TOLERANCE = 1e-3


def _batch(kind, plants, **kw):
    key, params = CONTROLLERS[kind]
    controllers = [make_controller(key, **params) for _ in plants]
    return simulate_batch(controllers, sensing=SENSING, errors="return",
                          **batch_kwargs(plants), **RUN, **kw)


def _cpu(client):
    """CPU seconds so far of this process and of every worker."""
    return time.process_time() + sum(client.run(time.process_time).values())


def throughput(client, n, chunks, seed=1):
    """Rows of wall time, CPU time and scenarios/s: the local batch, then each chunk size."""
    plants = DISTRIBUTION.sample(n, seed)
    kind = next(iter(CONTROLLERS))
    _batch(kind, plants[:8])  # the kernel loaded here and on every worker before timing
    _batch(kind, plants[:8], executor=client, chunk_size=4)
    _batch(kind, plants[:1], executor=client)
    cores = os.cpu_count() or 1
    slots = sum(client.nthreads().values())
    rows = []
    for chunk in [None, *chunks]:
        cpu0, wall0 = _cpu(client), time.perf_counter()
        if chunk is None:
            _batch(kind, plants)
        else:
            _batch(kind, plants, executor=client, chunk_size=chunk)
        wall, cpu = time.perf_counter() - wall0, _cpu(client) - cpu0
        used = cores if chunk is None else slots
        rows.append(dict(where="local batch" if chunk is None else "LocalCluster",
                         chunk=chunk, scenarios=n, cores=used, wall_s=wall, cpu_s=cpu,
                         per_s=n / wall, per_s_per_core=n / wall / used))
    for row in rows:
        row["wall_overhead"] = row["wall_s"] / rows[0]["wall_s"] - 1.0
        row["cpu_overhead"] = row["cpu_s"] / rows[0]["cpu_s"] - 1.0
    return rows


def _errors(results):
    """|e_ss| [m] of each run (NaN: diverged): |mean of x − x_d| over the last :data:`WINDOW`
    (:func:`frictionlib.metrics.steady_state_error`, on the arrays: 100 times faster)."""
    out = np.full(len(results), np.nan)
    for i, r in enumerate(results):
        if isinstance(r, SimulationError):
            continue
        t, x, xd = (r.data[c].to_numpy() for c in ("t", "x", "x_d"))
        tail = t >= t[-1] - WINDOW
        out[i] = abs(float((x[tail] - xd[tail]).mean()))
    return out


def study(client, n, block, chunk, seed=2, save=None):
    """The study of n scenarios: per controller the spread of |e_ss| over the same plants.

    ``save(summary)`` after each block (the report so far survives a stop).
    """
    per = n // len(CONTROLLERS)
    plants = DISTRIBUTION.sample(per, seed)
    show = text_progress(every=5.0)
    errors = {kind: [] for kind in CONTROLLERS}
    done, wall0, cpu0 = 0, time.perf_counter(), _cpu(client)
    for kind in CONTROLLERS:
        for b0 in range(0, per, block):
            results = _batch(kind, plants[b0:b0 + block], executor=client, chunk_size=chunk)
            errors[kind].append(_errors(results))
            done += len(results)
            show(done, per * len(CONTROLLERS), "scenarios")
            if save is not None:
                save(_summary(client, errors, done, per, block, chunk, wall0, cpu0))
    return _summary(client, errors, done, per, block, chunk, wall0, cpu0)


def _summary(client, errors, done, per, block, chunk, wall0, cpu0):
    wall, cpu = time.perf_counter() - wall0, _cpu(client) - cpu0
    out = dict(scenarios=done, planned=per * len(CONTROLLERS), plants=per, block=block,
               chunk=chunk, wall_s=wall, cpu_s=cpu, per_s=done / wall,
               per_s_per_core=done / wall / sum(client.nthreads().values()),
               tolerance_m=TOLERANCE, duration_s=RUN["duration"], controllers={})
    for kind, parts in errors.items():
        if not parts:
            continue
        e = np.concatenate(parts)
        ok = e[np.isfinite(e)]
        out["controllers"][kind] = dict(
            median_um=float(np.median(ok) * 1e6) if len(ok) else None,
            p95_um=float(np.percentile(ok, 95) * 1e6) if len(ok) else None,
            within=float(np.mean(ok <= TOLERANCE)) if len(ok) else None,
            diverged=float(np.mean(~np.isfinite(e))))
    return out


def _fmt(value, spec):
    return "—" if value is None else format(value, spec)


def markdown(report):
    """The report as the Markdown of docs/distributed.md."""
    head = report["machine"]
    lines = [f"Measured by `python benchmarks/distributed.py` on {head['cores']} cores "
             f"(load average {head['load']:.1f} at the start: the machine is shared, so wall "
             f"times are noisy), a LocalCluster of {head['workers']} workers × 1 thread; each "
             f"scenario {head.get('duration_s', RUN['duration']):g} s at "
             f"{RUN['sample_rate']:g} Hz.", "",
             "| run | chunk | scenarios | wall [s] | CPU [s] | scenarios/s | per core | "
             "overhead (wall) | overhead (CPU) |", "|---|---|---|---|---|---|---|---|---|"]
    for r in report["throughput"]:
        lines.append(f"| {r['where']} ({r['cores']} cores) | {r['chunk'] or '—'} | "
                     f"{r['scenarios']:,} | {r['wall_s']:.1f} | {r['cpu_s']:.1f} | "
                     f"{r['per_s']:,.0f} | {r['per_s_per_core']:,.0f} | "
                     f"{r['wall_overhead']:+.0%} | {r['cpu_overhead']:+.0%} |")
    s = report.get("study")
    if s:
        stopped = (f" (stopped after {s['scenarios']:,} of {s['planned']:,})"
                   if s["scenarios"] < s["planned"] else "")
        note = f" {s['note']}" if s.get("note") else ""
        lines += ["", f"The study{note}: {s['scenarios']:,} scenarios{stopped} "
                  f"({s['plants']:,} drawn plants × {len(s['controllers'])} controllers, "
                  f"each run {s['duration_s']:g} s) "
                  f"in {s['wall_s'] / 60:.1f} min, "
                  f"{s['per_s']:,.0f} scenarios/s ({s['per_s_per_core']:,.0f} per core), in "
                  f"blocks of {s['block']:,}, chunks of {s['chunk']:,}.", "",
                  "| controller | median abs e_ss [µm] | 95th percentile [µm] | "
                  f"within {s['tolerance_m'] * 1e3:g} mm | diverged |", "|---|---|---|---|---|"]
        for kind, c in s["controllers"].items():
            within = None if c["within"] is None else 100 * c["within"]
            lines.append(f"| {kind} | {_fmt(c['median_um'], '.3g')} | "
                         f"{_fmt(c['p95_um'], '.3g')} | {_fmt(within, '.1f')} % | "
                         f"{100 * c['diverged']:.2f} % |")
    return "\n".join(lines)


def write_docs(text, path=DOCS):
    page = path.read_text(encoding="utf-8")
    if BEGIN not in page or END not in page:
        raise SystemExit(f"{path} has no {BEGIN} … {END} block to replace")
    head, rest = page.split(BEGIN, 1)
    path.write_text(f"{head}{BEGIN}\n{text}\n{END}{rest.split(END, 1)[1]}", encoding="utf-8")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--duration", type=float, default=RUN["duration"],
                        help="length of each run [s] (the last WINDOW s are the steady state)")
    parser.add_argument("--scenarios", type=int, default=4000)
    parser.add_argument("--chunks", type=int, nargs="+", default=[250, 1000, 2000])
    parser.add_argument("--study", type=int, default=100_000)
    parser.add_argument("--block", type=int, default=10_000)
    parser.add_argument("--chunk", type=int, default=1000, help="the study's chunk size")
    parser.add_argument("--json", type=pathlib.Path, default=DEFAULT_JSON)
    parser.add_argument("--from-json", type=pathlib.Path)
    parser.add_argument("--docs", action="store_true")
    args = parser.parse_args(argv)
    RUN["duration"] = args.duration
    if args.duration <= 2 * WINDOW:
        raise SystemExit(f"--duration {args.duration} s: give more than {2 * WINDOW} s (twice "
                         "the steady-state window)")
    if args.from_json:
        report = json.loads(args.from_json.read_text())
    else:
        report = dict(machine=dict(cores=os.cpu_count(), load=os.getloadavg()[0],
                                   workers=args.workers, duration_s=args.duration))
        with connect(workers=args.workers) as client:
            print(f"workers: {sorted(s['pid'] for s in client.run(kernel_status).values())}",
                  file=sys.stderr)
            report["throughput"] = throughput(client, args.scenarios, args.chunks)
            args.json.write_text(json.dumps(report, indent=1) + "\n")
            print(markdown(report), file=sys.stderr)
            if args.study:
                def save(summary):
                    report["study"] = summary
                    args.json.write_text(json.dumps(report, indent=1) + "\n")

                save(study(client, args.study, args.block, args.chunk, save=save))
    text = markdown(report)
    print(text)
    if args.docs:
        write_docs(text)


if __name__ == "__main__":
    main()
