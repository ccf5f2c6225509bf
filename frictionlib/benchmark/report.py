"""The printed tables and the command line."""

from __future__ import annotations

import math
import sys
import time
import unicodedata
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .. import text
from ._common import NO_EFFECT, _choice
from .config import QUICK, STANDARD
from .contenders import CONTENDERS, contender_classes
from .plants import CONDITIONS, MODEL_SOURCES
from .runner import BenchmarkResult, run
from .tasks import AXES, TASKS
from .tuning import _outward, knob_effects
from .verdicts import _name, compare, front

# -- formatting: sentences, not sentinels -------------------------------------------------------

#: A METRICS unit → (the unit printed, the factor from the stored value): "%" metrics are
#: stored as fractions, "% of step" ones already in percent.
_SHOWN = {"mm": ("mm", 1e3), "%": ("%", 100.0), "% of step": ("%", 1.0)}


def format_value(value: float, unit: str, never: str | None = None) -> str:
    """One metric value as text: SI value shown in ``unit``; NaN → "—"; +inf → "never
    reached (why)".

    The benchmark's name for :func:`frictionlib.text.fmt_quantity` with its units (the
    library's one rule for printing a quantity: 3 significant digits, a true minus sign).

    Examples
    --------
    >>> format_value(0.00123, "mm"), format_value(float("inf"), "s", "stays outside ±5 %")
    ('1.23 mm', 'never reached (stays outside ±5 %)')
    >>> format_value(float("nan"), "V"), format_value(0.25, "%"), format_value(3.0, "")
    ('—', '25 %', '3')
    """
    shown, scale = _SHOWN.get(unit, (unit, 1.0))
    return text.fmt_quantity(value, shown, ".3g", scale=scale, missing=text.DASH, why=never)


def format_spread(values: Sequence[float], unit: str, never: str | None = None,
                  statuses: Sequence[str] | None = None) -> str:
    """``median [min–max]`` of a metric over scenarios, as text (diverged runs counted apart).

    Examples
    --------
    >>> format_spread([0.001, 0.002, 0.004], "mm")
    '2 [1–4] mm'
    >>> format_spread([0.3, float("nan")], "s", statuses=["ok", "diverged at t = 1.2 s"])
    '0.3 s; diverged in 1 of 2 phases'
    """
    shown, scale = _SHOWN.get(unit, (unit, 1.0))
    excluded = None if statuses is None else {"diverged": [s != "ok" for s in statuses]}
    return text.spread_text(values, ".3g", shown, scale=scale, why=never, missing=text.DASH,
                            excluded=excluded)


def _setting_text(key, bandwidth, knob):
    c = CONTENDERS[key]
    return f"×{bandwidth:.3g}, {c.knob_text(knob)}"


def _mm(value):
    return format_value(value, "mm")


def _volts(value):
    return text.fmt_quantity(value, "V", ".2g", missing=text.DASH)


def identification_table(result: BenchmarkResult, condition: str = "none") -> pd.DataFrame:
    """The identified parameters on a rig beside the nominal plant's truth, as text.

    Columns: parameter, truth, estimate, 95 % interval, truth inside (yes/no/—), verdict. On a
    rig identified without the bootstrap (:data:`~frictionlib.benchmark.ROBUST_INTERVALS`) the
    interval column says "(sandwich only)".
    """
    _choice("identification_table", "rig (condition)", condition, result.identified)
    params = result.identified[condition].parameters
    column = "95 % interval" + ("" if result.identified[condition].bootstrap
                                else " (sandwich only)")
    rows = []
    for _, p in params.iterrows():
        has_interval = p.verdict not in ("fixed",) and np.isfinite([p.lower, p.upper]).all() \
            and not str(p.verdict).startswith("not identifiable")
        # a parameter the plant has no truth for (the fitted input delay of a rig without one
        # stated) reads "—", never "nan"
        known = not text.is_missing(p.truth)
        inside = (text.yes_no(bool(p.lower <= p.truth <= p.upper)) if has_interval and known
                  else text.DASH)
        rows.append({"parameter": p.label, "truth": text.fmt_number(p.truth, ".4g"),
                     "estimate": text.fmt_number(p.estimate, ".4g"),
                     column: (f"[{p.lower:.4g}, {p.upper:.4g}]" if has_interval
                              else text.DASH),
                     "truth inside": inside,
                     "verdict": p.verdict + (f" ({p.why})" if isinstance(p.why, str) and p.why
                                             else "")})
    return pd.DataFrame(rows)


def _effect_text(effects, key):
    sub = effects[effects.contender == key]
    c = CONTENDERS[key]
    if not sub.measurable.any():
        return f"{c.knob}: no measurable effect (< {100 * NO_EFFECT:g} % at every bandwidth)"
    none_at = [f"×{b:g}" for b in sub[~sub.measurable].bandwidth]
    big = sub.effect.max()
    most = "some values diverge" if math.isinf(big) else f"up to {100 * big:.0f} %"
    return f"{c.knob}: {most}" + (f"; no measurable effect at {', '.join(none_at)}"
                                  if none_at else "")


def _edge_tasks(stats, key, c):
    """Tasks whose most accurate setting still lies on the edge of the searched box."""
    sub = stats[stats.contender == key]
    bws, knobs = sorted(set(sub.bandwidth)), sorted(set(sub.knob))
    out = []
    for task, g in sub.groupby("task", sort=False):
        ok = g.dropna(subset=["error"])
        if ok.empty:
            continue
        best = ok.sort_values(["error", "noise"], kind="stable").iloc[0]
        if any(True for _ in _outward(best, bws, knobs, c, True)):
            out.append(TASKS[task].label)
    return out


def search_table(result: BenchmarkResult) -> pd.DataFrame:
    """Per contender: the budget spent, diverged settings, the knob's effect, the refinements
    and where a most accurate setting still lies on the searched edge."""
    cols = ["controller", "settings run", "diverged", "own knob", "refinements",
            "most accurate on the searched edge"]
    if result.tuning is None or result.log is None:
        return pd.DataFrame(columns=cols)
    stats = result.stats("tuning")
    effects = knob_effects(stats, result.config)
    rows = []
    for key in result.config.contenders:
        c = CONTENDERS[key]
        log = result.log[result.log.contender == key]
        sub = stats[stats.contender == key]
        diverged = sub[sub.diverged > 0].drop_duplicates(["bandwidth", "knob"])
        refine = [f"{_setting_text(key, r.bandwidth, r.knob)} ({r.why.split(': ')[-1]})"
                  for r in log[log["round"] > 0].itertuples()]
        edge = _edge_tasks(stats, key, c)
        rows.append({"controller": c.label, "settings run": str(len(log)),
                     "diverged": str(len(diverged)), "own knob": _effect_text(effects, key),
                     "refinements": "; ".join(refine) or text.DASH,
                     "most accurate on the searched edge": ("yes: " + ", ".join(edge)
                                                            if edge else "no")})
    return pd.DataFrame(rows, columns=cols)


def front_table(result: BenchmarkResult, task: str, *, sample: str = "evaluation",
                condition: str = "none", model: str = "identified",
                axis: str = "noise") -> pd.DataFrame:
    """Every contender's front on a task, as text: one row per front setting, by contender.

    Columns: controller, setting, error (mean), noise, effort, scenarios.
    """
    rows = []
    for key in result.config.contenders:
        f = front(result, task, key, sample=sample, condition=condition, model=model, axis=axis)
        on = f[f.on_front]
        if on.empty:
            rows.append({"controller": CONTENDERS[key].label, "setting": "every setting "
                         "diverged", "error": text.DASH, "noise": text.DASH,
                         "effort": text.DASH, "scenarios": str(int(f.scenarios.max()))
                         if len(f) else "0"})
        for r in on.itertuples():
            rows.append({"controller": CONTENDERS[key].label,
                         "setting": _setting_text(key, r.bandwidth, r.knob),
                         "error": _mm(r.error), "noise": _volts(r.noise),
                         "effort": _volts(r.effort), "scenarios": str(int(r.scenarios))})
    return pd.DataFrame(rows, columns=["controller", "setting", "error", "noise", "effort",
                                       "scenarios"])


def _class_pairs(config):
    classes = list(contender_classes(config.contenders))
    base = classes[0]
    pairs = [(c, base) for c in classes[1:]]
    pairs += [(classes[j], classes[i]) for i in range(1, len(classes))
              for j in range(i + 1, len(classes))]
    return pairs


def verdict_table(result: BenchmarkResult, *, sample: str = "evaluation",
                  condition: str = "none", model: str = "identified",
                  axis: str = "noise") -> pd.DataFrame:
    """Per task and pair of classes: the verdict, the error ratio with its interval, the range.

    The pairs: every class against the first (no friction model), then the others pairwise.
    """
    rows = []
    for task in result.config.tasks:
        for a, b in _class_pairs(result.config):
            c = compare(result, task, a, b, sample=sample, condition=condition, model=model,
                        axis=axis)
            rows.append({"task": TASKS[task].label, "comparison": f"{a} vs {b}",
                         "verdict": c.verdict, "error ratio [95 % CI]": c.ratio_text(),
                         f"{axis} range": c.range_text()})
    return pd.DataFrame(rows)


def _short(c):
    if c.winner is not None:
        return f"{_name(c.winner)} better, {c.ratio_text()}"
    return f"{c.verdict.split(':')[0]}, {c.ratio_text()}"


def condition_table(result: BenchmarkResult, axis: str = "noise") -> pd.DataFrame:
    """Per task and class pair: the out-of-sample verdict on every rig (which effects change it).

    Cells: "<winner> better, <ratio> [CI]" or "neither dominates, …"; ``changed`` lists the rigs
    whose winner differs from the rig without effects.
    """
    rows = []
    for task in result.config.tasks:
        for a, b in _class_pairs(result.config):
            row = {"task": TASKS[task].label, "comparison": f"{a} vs {b}"}
            winners = {}
            for cond in result.config.conditions:
                c = compare(result, task, a, b, condition=cond, axis=axis)
                winners[cond] = c.winner
                row[CONDITIONS[cond].label] = _short(c)
            changed = [CONDITIONS[k].label for k, w in winners.items() if w != winners["none"]]
            row["changed"] = ", ".join(changed) or "no"
            rows.append(row)
    return pd.DataFrame(rows)


def model_table(result: BenchmarkResult, axis: str = "noise") -> pd.DataFrame:
    """Per task and class with a friction model: its verdict against the model-free class
    with each model source (how much of the advantage survives identification error)."""
    classes = list(contender_classes(result.config.contenders))
    rows = []
    for task in result.config.tasks:
        for cls in classes[1:]:
            row = {"task": TASKS[task].label, "comparison": f"{cls} vs {classes[0]}"}
            for src in result.config.models:
                row[MODEL_SOURCES[src]] = _short(compare(result, task, cls, classes[0],
                                                         model=src, axis=axis))
            rows.append(row)
    return pd.DataFrame(rows)


def in_out(result: BenchmarkResult, axis: str = "noise") -> pd.DataFrame:
    """Per task and contender: its most accurate in-sample setting's mean error in sample and
    out of sample (rig without effects, identified model), as numbers.

    Columns: task, contender, bandwidth, knob, in_sample [m], out_of_sample [m] (NaN if that
    setting diverged out of sample), ratio (out ÷ in: the search's optimism).
    """
    _choice("in_out", "axis", axis, AXES)
    tune, ev = result.stats("tuning"), result.stats("evaluation")
    rows = []
    for task in result.config.tasks:
        for key in result.config.contenders:
            t = tune[(tune.contender == key) & (tune.task == task)].dropna(subset=["error"])
            if t.empty:
                continue
            best = t.sort_values(["error", axis], kind="stable").iloc[0]
            e = ev[(ev.contender == key) & (ev.task == task) & (ev.condition == "none")
                   & (ev.model == "identified") & (ev.bandwidth == best.bandwidth)
                   & (ev.knob == best.knob)]
            out = float(e.error.iloc[0]) if len(e) else math.nan
            rows.append(dict(task=task, contender=key, bandwidth=float(best.bandwidth),
                             knob=float(best.knob), in_sample=float(best.error),
                             out_of_sample=out, ratio=out / float(best.error)))
    return pd.DataFrame(rows, columns=["task", "contender", "bandwidth", "knob", "in_sample",
                                       "out_of_sample", "ratio"])


def in_out_table(result: BenchmarkResult, axis: str = "noise") -> pd.DataFrame:
    """:func:`in_out` as text: task, controller, setting, in sample, out of sample, out ÷ in."""
    rows = [{"task": TASKS[r.task].label, "controller": CONTENDERS[r.contender].label,
             "setting": _setting_text(r.contender, r.bandwidth, r.knob),
             "in sample": _mm(r.in_sample), "out of sample": _mm(r.out_of_sample),
             "out ÷ in": text.ratio_text(r.ratio)} for r in in_out(result, axis).itertuples()]
    return pd.DataFrame(rows, columns=["task", "controller", "setting", "in sample",
                                       "out of sample", "out ÷ in"])


def tables(result: BenchmarkResult) -> list[tuple[str, pd.DataFrame]]:
    """Every printed table of a result, in order: [(title, DataFrame), …].

    The notebook (through :mod:`frictionlib.studies.compensators`) and the command line print
    exactly these.
    """
    out = [("identified model on the rig without effects (truth: the nominal plant)",
            identification_table(result, "none")),
           ("search: the same budget for every contender", search_table(result))]
    for task in result.config.tasks:
        out.append((f"{TASKS[task].label}: out-of-sample fronts (error against control noise)",
                    front_table(result, task)))
    out += [("verdicts out of sample (evaluation scenarios, identified models)",
             verdict_table(result)),
            ("verdicts in sample (tuning scenarios)", verdict_table(result, sample="tuning")),
            ("in sample against out of sample: each contender's most accurate setting",
             in_out_table(result)),
            ("verdicts on rigs that are not the model", condition_table(result)),
            ("verdicts with each friction model (identification error)", model_table(result))]
    return out


def to_markdown(table: pd.DataFrame) -> str:
    """A table as Markdown (:func:`frictionlib.text.markdown_table`)."""
    return text.markdown_table(list(table.columns), table.itertuples(index=False))


#: The command line's width [columns] (:data:`frictionlib.text.MAX_COLUMNS`, as the CLI's).
TERMINAL_COLUMNS = text.MAX_COLUMNS


def _columns(line):
    """Terminal columns of ``line``: two for a wide character, none for a combining mark."""
    return sum(0 if unicodedata.combining(ch) else
               2 if unicodedata.east_asian_width(ch) in ("W", "F") else 1 for ch in line)


def _wrap(line, width, indent):
    """``line`` wrapped at spaces to ``width`` terminal columns (textwrap counts characters,
    and a combining mark — v̂, ẋ — takes none), continued lines after ``indent``; a word longer
    than a line (a path) stays whole."""
    lead = line[:len(line) - len(line.lstrip(" "))]
    out, current = [], lead
    for word in line.split():
        if current.strip() and _columns(current) + 1 + _columns(word) > width:
            out.append(current)
            current = indent + word
        else:
            current = f"{current} {word}" if current.strip() else current + word
    out.append(current)
    return "\n".join(out)


def _key_columns(table):
    """The leading columns that name a row (one, or two where the first repeats: a task)."""
    cols = list(table.columns)
    if len(cols) > 2 and table[cols[0]].duplicated().any():
        return cols[:2]
    return cols[:1]


def to_terminal(table: pd.DataFrame, width: int = TERMINAL_COLUMNS) -> str:
    """A table as Markdown that fits ``width`` terminal columns: the table itself where every
    line fits, else one record per row (a list: the row's name, then each column's value on
    its own line, wrapped with a hanging indent).

    The cells are exactly :func:`to_markdown`'s (and the CSV files'); only the layout differs.

    Examples
    --------
    >>> t = pd.DataFrame({"task": ["sine", "sine"], "controller": ["PD", "PID"],
    ...                   "verdict": ["a sentence long enough to need a line of its own"] * 2})
    >>> print(to_terminal(t))
    | task | controller | verdict |
    |---|---|---|
    | sine | PD | a sentence long enough to need a line of its own |
    | sine | PID | a sentence long enough to need a line of its own |
    >>> print(to_terminal(t, width=40))
    - **sine · PD**
      - verdict: a sentence long enough to
        need a line of its own
    - **sine · PID**
      - verdict: a sentence long enough to
        need a line of its own
    """
    width = _check_width(width)
    flat = to_markdown(table)
    if all(_columns(line) <= width for line in flat.splitlines()):
        return flat
    keys = _key_columns(table)
    lines = []
    for _, row in table.astype(str).iterrows():
        name = " · ".join(row[k].replace("|", "/") for k in keys)
        lines.append(_wrap(f"- **{name}**", width, "  "))
        for col in table.columns:
            if col not in keys:
                lines.append(_wrap(f"  - {col}: {row[col]}", width, "    "))
    return "\n".join(lines)


def _check_width(width):
    """``width`` if it is an integer of at least 40 columns, else ValueError."""
    if isinstance(width, bool) or not isinstance(width, (int, np.integer)) or width < 40:
        raise ValueError(f"to_terminal: width = {width!r}: expected an integer >= 40 "
                         "(terminal columns)")
    return int(width)


# -- command line -------------------------------------------------------------------------------

def configure_cli(parser: Any) -> None:
    """Options of ``python -m frictionlib benchmark`` (see :mod:`frictionlib.cli`)."""
    parser.add_argument("--quick", action="store_true",
                        help="two tasks, a smaller search and evaluation, two rigs (QUICK)")
    parser.add_argument("--out", metavar="DIR", help="write every table and the raw runs "
                        "as CSV files into DIR")
    parser.add_argument("--no-cache", action="store_true",
                        help="compute afresh and do not store the result")


def _slug(title):
    keep = "".join(ch if ch.isalnum() else "_" for ch in title.split(":")[0].lower())
    return "_".join(p for p in keep.split("_") if p)[:60]


def _write_csv(out_dir, result, printed):
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for title, table in printed:
        path = out_dir / f"{_slug(title)}.csv"
        table.to_csv(path, index=False)
        written.append(path)
    for name in ("tuning", "evaluation"):
        frame = getattr(result, name)
        if frame is not None:
            frame.to_csv(out_dir / f"{name}_runs.csv", index=False)
            written.append(out_dir / f"{name}_runs.csv")
    return written


def run_cli(args: Any) -> int:
    """Run the benchmark with progress on stderr, print its tables as Markdown that fits 100
    columns (:func:`to_terminal`), optionally write them as CSV."""
    config = QUICK if args.quick else STANDARD
    last = [0.0]

    def progress(done, total, what):
        now = time.perf_counter()
        if now - last[0] > 2.0 or done == total:
            last[0] = now
            print(f"[{done}/{total} runs] {what}", file=sys.stderr, flush=True)

    start = time.perf_counter()
    result = run(config, progress=progress, cache=not args.no_cache)
    _say(f"Benchmark ({'quick' if args.quick else 'standard'}): {config.describe()}.")
    print()
    if result.interrupted:
        _say("Interrupted: nothing to compare (the partial result is not kept).")
        return 1
    printed = tables(result)
    for title, table in printed:
        print(f"## {title}\n\n{to_terminal(table)}\n")
    if args.out:
        written = _write_csv(Path(args.out), result, printed)
        _say(f"wrote {len(written)} CSV files to {args.out}")
    _say(f"({result.source}; computed in {result.elapsed:.1f} s; this command "
        f"{time.perf_counter() - start:.1f} s)")
    return 0


def _say(sentence):
    print(_wrap(sentence, TERMINAL_COLUMNS, ""))
