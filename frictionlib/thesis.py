"""The thesis's experiments (ch. 6–7) as named scenarios, and their reproduction.

The scenarios and what the thesis states about each live in
``frictionlib/data/thesis_experiments.csv`` (one row per reported result:
figure, controller, reference, duration, rate, sensing, the metric, the
thesis's number or claim). :func:`reproduce` runs every row under ideal
sensing and under the quantised apparatus over several encoder phases and
returns the thesis value beside the simulated ones. Where they differ, a
model-mismatch probe (plant friction scaled by 0.8 and 1.2 against the
controller's model) is run, and the row says whether that explains it — a
finding from a run, not a guess.
"""

from __future__ import annotations

import math
import os
import re
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from importlib import resources
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from . import metrics, text
from .design import dynamic_feedback_gains, integral_gain, lyapunov_P, spr_test
from .params import Cart, LuGre, Sensing
from .registry import (
    ALIASES,
    APPARATUS,
    CONTROLLER_DEFAULTS,
    NAMES,
    REFERENCE_ALIASES,
    Apparatus,
    controller,
    controller_kind,
    reference,
    sensing,
)
from .simulation import simulate

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from .simulation import SimulationResult

__all__ = ["Apparatus", "APPARATUS", "NAMES", "ALIASES", "CONTROLLER_DEFAULTS",
           "REFERENCE_ALIASES", "controller_kind", "controller", "sensing", "reference",
           "load_experiments", "Experiment", "run_experiment", "reproduce", "analytic_checks",
           "to_markdown", "PHASES",
           "QUICK_PHASES", "AGREEMENT_ABS_PP", "AGREEMENT_REL", "all_metrics", "agrees",
           "holds", "SHOWN_UNITS", "NEVER_WHY", "shown_unit", "spread_cell"]

#: Encoder phases of the quantised runs (the phase at start is not given, ERRATA).
PHASES: tuple[float, ...] = (0.0, 0.2, 0.4, 0.6, 0.8)
QUICK_PHASES: tuple[float, ...] = (0.0, 0.5)
#: A numeric thesis value "agrees" when within max(2 percentage points, 25 %)
#: of it: the thesis reads its values off plotted hardware runs ("about",
#: "approximately"), so closer agreement is not meaningful.
AGREEMENT_ABS_PP: float = 2.0
AGREEMENT_REL: float = 0.25
#: Plant friction scales of the model-mismatch probe.
MISMATCH_SCALES = (0.8, 1.2)
#: Tracking metrics skip the first 2 s (initial transient from rest).
TRACKING_START = 2.0


@dataclass(frozen=True)
class Experiment:
    """One row of the experiment table (see the CSV's header for the fields)."""

    id: str
    figure: str
    controller: str
    reference: str
    duration: float
    sample_rate: float
    velocity_every: int
    filter_a: float | None
    metric: str
    predicate: str
    thesis_value: float | None
    unit: str
    compare_with: str | None
    thesis_claim: str


def load_experiments() -> list[Experiment]:
    """The experiment table as a list of :class:`Experiment`."""
    with resources.files("frictionlib").joinpath("data/thesis_experiments.csv").open() as fh:
        table = pd.read_csv(fh, dtype={"figure": str})
    rows = []
    for r in table.itertuples(index=False):
        rows.append(Experiment(
            id=r.id, figure=str(r.figure), controller=r.controller, reference=r.reference,
            duration=float(r.duration), sample_rate=float(r.sample_rate),
            velocity_every=int(r.velocity_every),
            filter_a=None if pd.isna(r.filter_a) else float(r.filter_a),
            metric=r.metric, predicate=r.predicate,
            thesis_value=None if pd.isna(r.thesis_value) else float(r.thesis_value),
            unit=r.unit, compare_with=None if pd.isna(r.compare_with) else r.compare_with,
            thesis_claim=r.thesis_claim))
    return rows


def all_metrics(result: SimulationResult) -> dict[str, float]:
    """Every metric an experiment row may name, for one run (units as in the CSV)."""
    track = metrics.tracking_error(result, start=TRACKING_START)
    hunt = metrics.hunting(result)
    return {"ss_error_abs_pct": abs(metrics.steady_state_error(result)["percent"]),
            "saturation": metrics.saturation_fraction(result),
            "reversals": float(hunt["reversals"]),
            # hunting in the thesis's sense: a limit cycle that outlasts the transient
            "late_reversals": float(hunt["late_reversals"]),
            # A cart that never reaches 90 % of the step is slower than any that does.
            "rise_time": _never_is_inf(metrics.rise_time(result)),
            "max_tracking_error": track["max"], "rms_tracking_error": track["rms"],
            "time_stuck": metrics.time_stuck(result, start=TRACKING_START)}


def _never_is_inf(value):
    return math.inf if math.isnan(value) else value


def run_experiment(exp: Experiment, phase: float | None = None, plant_scale: float = 1.0,
                   duration: float | None = None) -> tuple[SimulationResult, dict[str, float]]:
    """Run one experiment; ``phase=None`` is ideal sensing. Returns (result, metric values).

    The controller, reference and quantised apparatus come from the registry
    (:func:`controller`, :func:`reference`, :func:`sensing`).
    """
    kind = exp.controller.split()[0]
    sens = Sensing.ideal() if phase is None else sensing(kind, phase, rate=exp.sample_rate)
    result = simulate(controller(exp.controller), reference(exp.reference),
                      duration or exp.duration, exp.sample_rate, sensing=sens,
                      friction=LuGre(), plant_friction=LuGre().scaled(plant_scale))
    return result, all_metrics(result)


#: A relative claim ("more accurate", "faster") holds only with a 10 % margin,
#: so that numerical noise between two nearly equal runs decides nothing.
RELATIVE_MARGIN = 0.10


def agrees(value: float, target: float) -> bool:
    """Whether a simulated number agrees with the thesis's: within max(2 pp, 25 %) of it."""
    return abs(value - target) <= max(AGREEMENT_ABS_PP, AGREEMENT_REL * abs(target))


def holds(predicate: str, value: float, target: float | None) -> bool | None:
    """Whether a row's predicate holds for ``value`` against ``target`` (None for "info").

    "approx" uses :func:`agrees`; "below"/"above" compare strictly; "lt_row"/"gt_row"
    need the :data:`RELATIVE_MARGIN`. Every predicate but "info" needs a ``target``
    (ValueError without one).
    """
    if predicate not in ("approx", "below", "above", "lt_row", "gt_row"):
        return None
    if target is None:
        raise ValueError(f"holds: predicate {predicate!r} needs a target value (got None)")
    if predicate in ("approx",):
        return agrees(value, target)
    if predicate == "below":
        return value < target
    if predicate == "above":
        return value > target
    if predicate == "lt_row":
        return value < (1.0 - RELATIVE_MARGIN) * target
    return value > (1.0 + RELATIVE_MARGIN) * target    # "gt_row"


#: A CSV unit → (the unit printed, the factor from the stored value); "count" and "fraction"
#: print as bare numbers (:func:`shown_unit`).
SHOWN_UNITS: dict[str, tuple[str, float]] = {"m": ("mm", 1e3), "%": ("%", 1.0), "s": ("s", 1.0)}
#: Why a metric is +∞ (the run never got there: :func:`all_metrics`), for "never reached (why)".
NEVER_WHY: dict[str, str] = {"rise_time": "stays below 90 % of the step"}


def shown_unit(unit: str) -> tuple[str, float]:
    """The unit a CSV unit prints in and the factor from the stored value.

    Examples
    --------
    >>> shown_unit("m"), shown_unit("count")
    (('mm', 1000.0), ('', 1.0))
    """
    return SHOWN_UNITS.get(unit, ("", 1.0))


def _fmt(value, unit, never=None):
    """A cell's number in the row's unit (:func:`frictionlib.text.fmt_quantity`); NaN → "—",
    +∞ → "never reached (``never``)"."""
    shown, scale = shown_unit(unit)
    return text.fmt_quantity(value, shown, ".3g", scale=scale, missing=text.DASH, why=never)


def analytic_checks() -> list[dict[str, Any]]:
    """Rows for the thesis's computed numbers that ERRATA corrects or confirms."""
    m, fr = Cart().m, LuGre()
    alpha, beta = dynamic_feedback_gains(-4 + 4j, m)
    rows = [
        dict(figure="§7.4.2", id="ki", claim="integral gain k_i ≈ 6.3 at -4±4i",
             thesis="6.3", ideal=text.fmt_number(integral_gain(alpha, 1e9, 20.0, fr), ".4g"),
             quantised="",
             verdict="differs",
             why="ERRATA E5: k_i = σ0² h/(γ α) = 200/α with α = −m(b1²+b2²) = −64 → −3.125; "
                 "6.25 only if m is dropped"),
        dict(figure="§5.3", id="omega_n", claim="ω_n = 250 rad/s", thesis="250 rad/s",
             ideal=f"{math.sqrt(fr.sigma0 / m):.4g} rad/s", quantised="", verdict="differs",
             why="ERRATA E6: ω_n = √(σ0/m); σ1 = 495 then means ξ = "
                 f"{(fr.sigma1 + fr.sigma2) / (2 * math.sqrt(fr.sigma0 * m)):.3f}, not 0.5"),
        dict(figure="§6.4.1", id="spr", claim="SPR needs k2 > 404 kg/s", thesis="404",
             ideal=f"{spr_test(350, 450).k2_min:.2f}", quantised="", verdict="agrees",
             why="analytic bound σ0 m/σ1; the numeric test agrees"),
        dict(figure="§7.4", id="P", claim="closed-form P solves PA + AᵀP = −T", thesis="—",
             ideal=f"P11 = {text.fmt_number(lyapunov_P(alpha, beta, 20, 0.1, m)[0, 0], '.4g')}",
             quantised="",
             verdict="agrees", why="checked against scipy in tests/test_design.py"),
    ]
    return rows


def reproduce(quick: bool = False, phases: Sequence[float] | None = None,
              progress: Callable[[int, int, str], object] | None = None,
              figures_dir: str | os.PathLike[str] | None = None, ids: Sequence[str] | None = None,
              keep_runs: bool = False) -> Any:
    """Run every experiment and set the thesis beside the simulation.

    Parameters
    ----------
    quick : bool
        Two encoder phases instead of five (and no mismatch probe).
    phases : sequence of float, optional
        Encoder phases for the quantised runs.
    progress : callable, optional
        Called as ``progress(i, n, experiment_id)`` before each row, and once more as
        ``progress(n, n, "done")`` when every row has run (a bar then ends at 100 %).
    figures_dir : path-like, optional
        If given, a PNG of each row's ideal and median quantised run is saved there.
    ids : sequence of str, optional
        Run only these rows (in table order), plus the rows they compare with
        (``compare_with``); default all. The analytic rows are always included.
    keep_runs : bool
        Also return the runs behind the table (for a notebook that plots them).

    Returns
    -------
    pandas.DataFrame, or (pandas.DataFrame, dict) with ``keep_runs``
        Columns figure, id, claim, thesis, ideal, quantised (median [min–max]
        over phases), verdict (agrees / holds / fails / differs / info), why.
        The dict maps each experiment id to ``ideal`` (SimulationResult),
        ``quantised`` (list of SimulationResults, one per phase),
        ``ideal_metrics`` (dict, :func:`all_metrics`) and ``quantised_metrics``
        (list of dicts).
    """
    phases = (QUICK_PHASES if quick else PHASES) if phases is None else tuple(phases)
    experiments = load_experiments()
    if ids is not None:
        experiments = _select(experiments, ids)
    runs, kept = {}, {}
    for i, exp in enumerate(experiments):
        if progress:
            progress(i, len(experiments), exp.id)
        ideal_result, ideal_metrics = run_experiment(exp)
        quantised = [run_experiment(exp, phase=ph) for ph in phases]
        runs[exp.id] = (ideal_metrics, [q for _, q in quantised])
        if keep_runs:
            kept[exp.id] = dict(ideal=ideal_result, quantised=[r for r, _ in quantised],
                                ideal_metrics=ideal_metrics,
                                quantised_metrics=[q for _, q in quantised])
        if figures_dir is not None:
            _save_figure(figures_dir, exp, ideal_result, quantised[len(quantised) // 2][0])
    if progress:
        progress(len(experiments), len(experiments), "done")
    rows = []
    for exp in experiments:
        ideal_m, q_m = runs[exp.id]
        ideal = ideal_m[exp.metric]
        why_never = NEVER_WHY.get(exp.metric)
        q = np.array([m[exp.metric] for m in q_m], dtype=float)
        q_med = float(np.nanmedian(q)) if (~np.isnan(q)).any() else float("nan")
        target_ideal: float | None
        target_q: float | None
        if exp.predicate in ("lt_row", "gt_row"):
            if exp.compare_with is None:
                raise ValueError(f"experiment {exp.id}: {exp.predicate} needs compare_with")
            other_ideal, other_q = runs[exp.compare_with]
            target_ideal = other_ideal[exp.metric]
            other = np.array([m[exp.metric] for m in other_q], dtype=float)
            target_q = float(np.nanmedian(other)) if (~np.isnan(other)).any() else float("nan")
            word = "<" if exp.predicate == "lt_row" else ">"
            thesis = f"{word} {exp.compare_with} ({_fmt(target_ideal, exp.unit, why_never)} / " \
                     f"{_fmt(target_q, exp.unit, why_never)})"
        else:
            target_ideal = target_q = exp.thesis_value
            thesis = "—" if exp.thesis_value is None else (
                {"approx": "≈ ", "below": "< ", "above": "> "}[exp.predicate]
                + _fmt(exp.thesis_value, exp.unit))
        holds_q = holds(exp.predicate, q_med, target_q)
        holds_i = holds(exp.predicate, ideal, target_ideal)
        why = ""
        if holds_q is None:
            verdict = "info"
        elif holds_q:
            verdict = "agrees" if exp.predicate == "approx" else "holds"
            if holds_i is False:
                why = "holds with quantised sensing only: the effect comes from the apparatus"
        else:
            verdict = "differs" if exp.predicate == "approx" else "fails"
            why = _explain(exp, target_q, phases, quick, holds_i)
        spread = spread_cell(q, exp.unit, why_never)
        rows.append(dict(figure=exp.figure, id=exp.id, claim=exp.thesis_claim, thesis=thesis,
                         ideal=_fmt(ideal, exp.unit, why_never), quantised=spread, verdict=verdict,
                         why=why))
    rows.extend(analytic_checks())
    table = pd.DataFrame(rows, columns=["figure", "id", "claim", "thesis", "ideal", "quantised",
                                        "verdict", "why"])
    return (table, kept) if keep_runs else table


def spread_cell(values: ArrayLike, unit: str, never: str | None = None) -> str:
    """A quantised-column cell: the median and range over encoder phases, as a reader says it.

    The library's spread sentence (:func:`frictionlib.text.spread_text`) in the row's
    unit: NaN does not apply ("—" if no phase has a value), +∞ is never reached,
    ``never`` says why.

    Examples
    --------
    >>> spread_cell([0.1, 0.3, 0.2], "%"), spread_cell([5.0, 5.0], "s")
    ('0.2 [0.1–0.3] %', '5 s in both phases')
    >>> spread_cell([float("inf")] * 3, "s"), spread_cell([1.0, float("inf")], "s")
    ('never reached in any of the 3 phases', '1 s; never reached in 1 of 2 phases')
    >>> spread_cell([1.0, float("inf")], "s", "stays below 90 % of the step")
    '1 s; never reached in 1 of 2 phases (stays below 90 % of the step)'
    """
    shown, scale = shown_unit(unit)
    return text.spread_text(values, ".3g", shown, scale=scale, why=never, missing=text.DASH)


#: Verdicts a summary counts as disagreements (each has its reason in ``why``).
DISAGREE = ("differs", "fails")


def summary(table, width=100):
    """A terminal-width summary of a :func:`reproduce` table.

    The counts of each verdict first, then every row that differs or fails with
    its reason (whether a run explained it), wrapped to ``width`` columns.

    Examples
    --------
    >>> rows = pd.DataFrame([dict(id="a", claim="x", thesis="≈ 2 %", ideal="2 %",
    ...                           quantised="3 %", verdict="agrees", why=""),
    ...                      dict(id="b", claim="y", thesis="≈ 5 %", ideal="1 %",
    ...                           quantised="1 %", verdict="differs", why="too small")])

    A number keeps its unit on its line: the space between them is a
    non-breaking one (shown here as "~": the doctest's whitespace rule would
    not see it otherwise).

    >>> print(summary(rows, width=60).replace("\\u00a0", "~"))
    2 rows: 1 agrees, 1 differs (1 with a reason from the runs).
    <BLANKLINE>
    Rows that differ or fail:
    - b (y): thesis ≈ 5~%; ideal sensing 1~%; quantised 1~%
      → differs: too small
    """
    import textwrap

    counts = table.verdict.value_counts()
    order = ["agrees", "holds", "differs", "fails", "info"]
    parts = [f"{counts[v]} {v}" for v in order if v in counts]
    bad = table[table.verdict.isin(DISAGREE)]
    explained = int((bad.why.str.len() > 0).sum())
    lines = [f"{len(table)} rows: {', '.join(parts)} ({explained} with a reason from the runs)."]
    if len(bad):
        lines += ["", "Rows that differ or fail:"]
        for r in bad.itertuples(index=False):
            head = (f"- {r.id} ({r.claim}): thesis {r.thesis}; ideal sensing {r.ideal}"
                    + (f"; quantised {r.quantised}" if r.quantised else ""))
            # a number (or a range's closing bracket) and its unit stay on one line; a
            # lookahead, not \b, ends the unit: \b never matched after "%"
            head = re.sub(r"([\d\]]) (%|mm|µm|m|s|rad/s)(?!\w)", "\\1\u00a0\\2", head)
            lines += textwrap.wrap(head, width, subsequent_indent="  ")
            lines += textwrap.wrap(f"→ {r.verdict}: {r.why or 'no reason found'}", width,
                                   initial_indent="  ", subsequent_indent="    ")
    return "\n".join(lines)


def _select(experiments, ids):
    """The rows named in ``ids`` and, transitively, the rows they compare with."""
    by_id = {e.id: e for e in experiments}
    ids = [ids] if isinstance(ids, str) else list(ids)
    unknown = [i for i in ids if i not in by_id]
    if unknown or not ids:
        raise ValueError(f"reproduce: unknown experiment ids {unknown}" if unknown else
                         "reproduce: ids is empty")
    keep, todo = set(), list(ids)
    while todo:
        i = todo.pop()
        if i not in keep:
            keep.add(i)
            if by_id[i].compare_with:
                todo.append(by_id[i].compare_with)
    return [e for e in experiments if e.id in keep]


def _explain(exp, target, phases, quick, holds_ideal):
    """Reason for a disagreement, from runs: sensing, then friction mismatch."""
    parts = []
    if holds_ideal:
        parts.append("holds under ideal sensing: quantised sensing changes the outcome")
    if quick or exp.predicate not in ("approx", "below", "above"):
        parts.append("mismatch probe skipped" if quick else
                     "relative claim: the ordering does not hold in the simulation")
        return "; ".join(parts)
    mid_phase = phases[len(phases) // 2]
    probe = {s: run_experiment(exp, phase=mid_phase, plant_scale=s)[1][exp.metric]
             for s in MISMATCH_SCALES}
    probed = ", ".join(f"plant friction ×{s}: {_fmt(v, exp.unit, NEVER_WHY.get(exp.metric))}"
                       for s, v in probe.items())
    explained = [s for s, v in probe.items() if holds(exp.predicate, v, target)]
    if explained:
        parts.append(f"consistent with model mismatch ({probed})")
    else:
        parts.append(f"not explained by ±20 % friction mismatch ({probed}): hardware effects "
                     "the model lacks (unmodelled dynamics, non-uniform track friction, "
                     "sliding below Fs seen in fig. 5.8)")
    return "; ".join(parts)


def _save_figure(directory, exp, ideal, quantised):
    import pathlib

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = pathlib.Path(directory)
    path.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(ideal.data.t, ideal.data.x_d * 100, "k:", label="x_d")
    ax.plot(ideal.data.t, ideal.data.x * 100, label="ideal sensing")
    ax.plot(quantised.data.t, quantised.data.x * 100, label="quantised sensing")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("x [cm]")
    ax.set_title(f"cf. thesis fig. {exp.figure}: {exp.controller}, {exp.reference}")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path / f"{exp.id}.png", dpi=100)
    plt.close(fig)


def to_markdown(table: pd.DataFrame) -> str:
    """The reproduction table as a Markdown string (:func:`frictionlib.text.markdown_table`)."""
    return text.markdown_table(table.columns, table.itertuples(index=False))


def configure_cli(parser):
    """Options of ``python -m frictionlib reproduce`` (see :mod:`frictionlib.cli`)."""
    parser.add_argument("--quick", action="store_true", help="two encoder phases, no probes")
    parser.add_argument("--figures", metavar="DIR", help="save a figure per experiment")
    parser.add_argument("--format", choices=("summary", "markdown", "csv"), default="summary",
                        help="what to print: the summary (default), or the full table")
    parser.add_argument("--out", metavar="FILE",
                        help="also write the full table (.csv, else Markdown)")


def run_cli(args):
    """Run ``reproduce`` with the parsed ``args``; print the summary or table; return 0."""
    import shutil
    import sys

    start = time.perf_counter()

    def progress(i, n, name):
        print(f"[{i}/{n}] {name}" if name == "done" else f"[{i + 1}/{n}] {name}",
              file=sys.stderr, flush=True)

    table = reproduce(quick=args.quick, progress=progress, figures_dir=args.figures)
    if args.format == "csv":
        print(table.to_csv(index=False), end="")
    elif args.format == "markdown":
        print(to_markdown(table))
    else:
        print(summary(table, width=min(100, shutil.get_terminal_size((100, 24)).columns)))
    if args.out:
        import pathlib

        out = pathlib.Path(args.out)
        out.write_text(table.to_csv(index=False) if out.suffix.lower() == ".csv"
                       else to_markdown(table) + "\n", encoding="utf-8")
    import textwrap

    phases = QUICK_PHASES if args.quick else PHASES
    print("\n" + textwrap.fill(
        f"{len(table)} rows in {time.perf_counter() - start:.1f} s; quantised: median "
        f"[min–max] over encoder phases {', '.join(f'{p:g}' for p in phases)}"
        + (f"; full table in {args.out}" if args.out else ""), width=100))
    return 0
