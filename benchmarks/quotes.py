"""Every run time the texts quote, from the benchmarks' JSON: `python benchmarks/quotes.py --write`.

One source for every quoted time. The benchmark scripts measure and write
``benchmarks/*.json``; this script reads those files and

- writes ``frictionlib/data/timings.json`` — each quoted figure with its text and where it
  comes from — which ``--help`` (``frictionlib/cli.py``) and the students' hand-out README
  (``frictionlib/course.py``) read through :mod:`frictionlib.timings`;
- rewrites every quoted time in the README, the guide and the book's pages (``docs/*.md``)
  and the notebooks' Markdown cells: an inline quote is ``<!--t:KEY-->24 s<!--/t-->`` (the
  comment marks are invisible on GitHub, in JupyterLab and in the book), a generated block
  ``<!-- quote:NAME -->`` … ``<!-- /quote:NAME -->``.

``--check`` changes nothing and exits 1 when a text or the timings file differs from what
the JSON gives. ``tests/test_timings.py`` runs the same check and also fails on a run time
written by hand in those texts (:func:`hand_written`). After re-measuring (``python
benchmarks/notebooks.py``, ``commands.py``, ``handout.py``, ``grading.py``, ``run.py``,
``latency.py``), run ``--write``.

Examples
--------
``python benchmarks/quotes.py --check``, ``python benchmarks/quotes.py --write``.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import pathlib
import re
import sys
from collections.abc import Callable
from dataclasses import dataclass

ROOT = pathlib.Path(__file__).resolve().parents[1]
HERE = ROOT / "benchmarks"
sys.path.insert(0, str(ROOT))

from frictionlib import timings  # noqa: E402

#: The texts that quote run times (and may quote only through marks).
TEXTS = ("README.md", "docs/labs.md", "docs/course.md", "docs/index.md")
NOTEBOOKS = ROOT / "notebooks"


def _json(name):
    path = HERE / name
    return json.loads(path.read_text(encoding="utf-8")) if path.is_file() else None


@dataclass(frozen=True)
class Quote:
    """One quoted figure: the JSON file it is read from, how, what it is, and how it is
    written (default: a run time, :func:`frictionlib.timings.duration_text`)."""

    source: str
    read: Callable
    what: str
    fmt: Callable | None = None

    def text(self, value):
        return self.fmt(value) if self.fmt is not None else timings.duration_text(value)


def _nb(data, name, key="run_all_s"):
    return data["notebooks"][name][key]


def _cell(data, name, first):
    """Seconds of the cell of notebook ``name`` whose first line starts with ``first``."""
    return next(c["seconds"] for c in data["notebooks"][name]["cells"]
                if c["first_line"].startswith(first))


def _cmd(data, name, key):
    """``key`` of command ``name`` of ``commands.json``; None (not quoted) when it failed."""
    row = data["commands"][name]
    return row[key] if row["exit_code"] == 0 else None


def _install(data, kind, name):
    return data["installs"][kind]["notebooks"][name]["run_all_s"]


NB09 = "09_compensator_benchmark.ipynb"
NB06 = "06_pd_and_coal.ipynb"

#: key → what it quotes. Keys are what the texts and cli.py's runtime strings name.
QUOTES = {
    "cli.reproduce": Quote("commands.json", lambda d: _cmd(d, "reproduce", "wall_s"),
                           "python -m frictionlib reproduce, wall time"),
    "cli.reproduce.quick": Quote("commands.json",
                                 lambda d: _cmd(d, "reproduce.quick", "wall_s"),
                                 "python -m frictionlib reproduce --quick, wall time"),
    "cli.handout": Quote("commands.json", lambda d: _cmd(d, "handout", "wall_s"),
                         "python -m frictionlib handout OUT, its benchmark results cached"),
    "cli.benchmark.cold": Quote("commands.json",
                                lambda d: _cmd(d, "benchmark.cold", "wall_s"),
                                "python -m frictionlib benchmark, empty results cache"),
    "cli.benchmark.cold.cpu": Quote("commands.json",
                                    lambda d: _cmd(d, "benchmark.cold", "cpu_s"),
                                    "its CPU time, all threads"),
    "cli.benchmark.cached": Quote("commands.json",
                                  lambda d: _cmd(d, "benchmark.cached", "wall_s"),
                                  "python -m frictionlib benchmark, results cached"),
    "cli.benchmark.quick": Quote("commands.json",
                                 lambda d: _cmd(d, "benchmark.quick", "wall_s"),
                                 "python -m frictionlib benchmark --quick, empty cache"),
    "cli.identify": Quote("commands.json", lambda d: _cmd(d, "identify", "wall_s"),
                          "python -m frictionlib identify on lab_open_loop_sine.csv"),
    "cli.emps": Quote("commands.json", lambda d: _cmd(d, "emps", "wall_s"),
                      "python -m frictionlib emps, the EMPS files given, cached fits"),
    "cli.load": Quote("commands.json",
                      lambda d: max(c["load_average_start"][0] for c in d["commands"].values()),
                      "the 1-minute load average when the commands were timed (a number)",
                      lambda x: f"{x:.0f}"),
    "grade.per_submission": Quote("grading.json", lambda d: d["per_submission_s"],
                                  "grading 100 notebook-00 submissions, --jobs 2, per submission"),
    "grade.all": Quote("grading.json", lambda d: d["wall_s"],
                       "grading 100 notebook-00 submissions, --jobs 2, in all"),
    "grade.load": Quote("grading.json", lambda d: d["load_average_start"][0],
                        "the 1-minute load average when the grading started (a number)",
                        lambda x: f"{x:.0f}"),
    "compile.single": Quote("results.json", lambda d: d["cold_compile_single_kernel_s"],
                            "numba's cold compilation of the single-run kernel"),
    "compile.batch": Quote("results.json", lambda d: d["cold_compile_batch_kernel_s"],
                           "numba's cold compilation of the parallel batch kernel"),
    "handout.fresh.06": Quote("handout.json", lambda d: _install(d, "numba", NB06),
                              "notebook 06 Run All right after the hand-out's install"),
    "handout.fresh.09": Quote("handout.json", lambda d: _install(d, "numba", NB09),
                              "notebook 09 Run All right after the hand-out's install"),
    "handout.fallback.06": Quote("handout.json", lambda d: _install(d, "fallback", NB06),
                                 "notebook 06 Run All after the install without numba"),
    "handout.fallback.09": Quote("handout.json", lambda d: _install(d, "fallback", NB09),
                                 "notebook 09 Run All after the install without numba"),
    **{f"handout.{label}.{nb}.cpu": Quote(
        "handout.json", lambda d, k=kind, n=name: d["installs"][k]["notebooks"][n]["cpu_s"],
        f"notebook {nb}'s kernel CPU time, Run All right after the hand-out's install "
        + ("with numba" if kind == "numba" else "without numba"))
       for label, kind in (("fresh", "numba"), ("fallback", "fallback"))
       for nb, name in (("06", NB06), ("09", NB09))},
    **{f"handout.{label}.load": Quote(
        "handout.json",
        lambda d, k=kind: max(r["load_average"][0] for r in d["installs"][k]["notebooks"]
                              .values()),
        "the 1-minute load average when those notebooks ran (a number)", lambda x: f"{x:.0f}")
       for label, kind in (("fresh", "numba"), ("fallback", "fallback"))},
    "handout.how": Quote(
        "handout.json", lambda d: [d["source"]],
        "how the hand-out was installed for those figures (a phrase)",
        lambda src: ("installs it into a fresh venv from the package index as the README says"
                     if src[0] == "pip" else "installs its wheel into a fresh venv that borrows "
                     "this environment's pinned packages (`--local`, no download; the fallback "
                     "hides numba)")),
    "handout.install": Quote("handout.json", lambda d: d["installs"]["numba"]["seconds"],
                             "pip install -r requirements.txt of the hand-out, from the index"),
    "nb09.cold": Quote("notebooks_cold.json", lambda d: _nb(d, NB09),
                       "notebook 09 Run All with an empty results cache"),
    "nb09.cold.benchmark": Quote("notebooks_cold.json",
                                 lambda d: _cell(d, NB09, "bar, progress"),
                                 "notebook 09's benchmark cell with an empty results cache"),
    "nb09.warm": Quote("notebooks.json", lambda d: _nb(d, NB09),
                       "notebook 09 Run All with its results cached"),
    "run.python_single": Quote("results.json", lambda d: d["single_run_10s_5kHz_quantised_s"],
                               "a 10 s run at 5 kHz, quantised, on the Python loop"),
    "run.compiled_single": Quote("results.json",
                                 lambda d: d["compiled_single_run_10s_5kHz_quantised_s"],
                                 "the same run on the compiled engine, warm"),
    "run.radau_over_python": Quote("results.json", lambda d: d["speed_ratio_radau_over_library"],
                                   "Radau loop / Python loop (a ratio)", lambda x: f"{x:.0f}"),
    "run.batch1000": Quote("results.json", lambda d: d["batch_1000_per_scenario_s"],
                           "a batch of 1000, wall time per scenario"),
    "run.batch1000_cpu": Quote("results.json", lambda d: d["batch_1000_cpu_per_scenario_s"],
                               "a batch of 1000, CPU time per scenario"),
    "nb.slowest": Quote("notebooks.json",
                        lambda d: max(r["run_all_s"] for r in d["notebooks"].values()),
                        "the slowest notebook's Run All, results cached"),
    "nb.slowest.id": Quote("notebooks.json",
                           lambda d: [max(d["notebooks"].items(),
                                          key=lambda kv: kv[1]["run_all_s"])[0].split("_")[0]],
                           "which notebook is the slowest (its number)", lambda ids: ids[0]),
    "nb06.gain_map": Quote("notebooks.json",
                           lambda d: _cell(d, NB06, "coal_gain_map = mn.coal_map()"),
                           "notebook 06's C-O-A-L gain map cell (compiled engine)"),
    "browser.notebooks": Quote("latency.json",
                               lambda d: sorted(n.split("_")[0] for n in d["notebooks"]),
                               "the notebooks the browser test opens (a list)",
                               lambda ids: ", ".join(ids[:-1]) + " and " + ids[-1]),
    "browser.06": Quote("latency.json",
                        lambda d: d["notebooks"][NB06]["run_all_in_browser_s"],
                        "notebook 06 Run All in JupyterLab in Chromium"),
    "browser.07": Quote("latency.json",
                        lambda d: d["notebooks"]["07_new_controller.ipynb"]
                        ["run_all_in_browser_s"],
                        "notebook 07 Run All in JupyterLab in Chromium"),
    "browser.slowest_panel": Quote("latency.json",
                                   lambda d: max(p["release_ms"]["median"] for p in d["panels"])
                                   / 1e3, "the slowest panel, release → figure, median"),
}


def _per_item_quotes():
    """Quotes of every notebook's Run All (``nb.NN``) and every panel's latency
    (``browser.panel.NAME``): keys named after what the JSON files hold."""
    quotes = {}
    warm = _json("notebooks.json")
    for name in (warm or {}).get("notebooks", {}):
        quotes[f"nb.{name.split('_')[0]}"] = Quote(
            "notebooks.json", lambda d, n=name: _nb(d, n), f"{name} Run All, results cached")
    latency = _json("latency.json")
    for i, panel in enumerate((latency or {}).get("panels", [])):
        quotes[f"browser.panel.{panel['name']}"] = Quote(
            "latency.json", lambda d, i=i: d["panels"][i]["release_ms"]["median"] / 1e3,
            f"panel {panel['name']} in the browser: release → figure, median")
    return quotes


def figures():
    """``{key: (seconds, Quote)}`` of every quote whose JSON is there (others are left out)."""
    found, cache = {}, {}
    for key, q in {**QUOTES, **_per_item_quotes()}.items():
        if q.source not in cache:
            cache[q.source] = _json(q.source)
        data = cache[q.source]
        try:
            seconds = q.read(data) if data is not None else None
        except (KeyError, StopIteration, TypeError):
            seconds = None
        if isinstance(seconds, (int, float)):
            found[key] = (float(seconds), q)
        elif isinstance(seconds, list) and seconds:
            found[key] = (seconds, q)
    return found


def timings_data():
    """The content of ``frictionlib/data/timings.json``."""
    data = {"_about": "Run times measured by the scripts of benchmarks/ and collected by "
                      "`python benchmarks/quotes.py --write`; read by frictionlib.timings "
                      "(--help, the hand-out's README). Do not edit by hand."}
    for key, (value, q) in sorted(figures().items()):
        data[key] = {"value": round(value, 4) if isinstance(value, float) else value,
                     "text": q.text(value), "source": f"benchmarks/{q.source}", "what": q.what}
    return data


# -- generated blocks ---------------------------------------------------------------------------

def _fmt_time(s):
    return f"{s * 1e3:.3g} ms" if s < 0.1 else f"{s:.3g} s"


def _fmt_dx(m):
    return "0.0e+00 m" if m == 0 else f"{m * 1e6:.3g} µm"


#: The README's performance table: (measurement, value from results.json, target, met).
PERFORMANCE_ROWS = (
    ("1-minute load average when this section ran (other work on the cores)",
     lambda r: f"{r['load_average_1min_at_single_run']:.1f}", "", None),
    ("single run: 10 s, 5 kHz, dynamic feedback, quantised, Python loop (median of 5)",
     lambda r: _fmt_time(r["single_run_10s_5kHz_quantised_s"]), "≤ 0.25 s",
     lambda r: r["single_run_10s_5kHz_quantised_s"] <= 0.25),
    ("same run, compiled engine, warm (median of 20; CPU time in parentheses)",
     lambda r: f"{_fmt_time(r['compiled_single_run_10s_5kHz_quantised_s'])} "
               f"({_fmt_time(r['compiled_single_run_10s_5kHz_quantised_cpu_s'])})", "≤ 15 ms",
     lambda r: r["compiled_single_run_10s_5kHz_quantised_s"] <= 0.015),
    ("speed-up compiled / Python loop (same run, same process)",
     lambda r: f"{r['speedup_compiled_over_python_loop']:.0f}×", "≥ 15×",
     lambda r: r["speedup_compiled_over_python_loop"] >= 15),
    ("compiled vs Python loop: max \\|Δx\\|; DAC codes and encoder counts",
     lambda r: f"{r['max_abs_dx_compiled_vs_python_quantised_m']:.1e} m; "
               + ("identical" if r["identical_dac_codes_and_encoder_counts"] else "differ"),
     "≤ 1e-12 m; identical",
     lambda r: r["max_abs_dx_compiled_vs_python_quantised_m"] <= 1e-12
     and r["identical_dac_codes_and_encoder_counts"]),
    ("Python loop, 10 s", lambda r: _fmt_time(r["library_loop_10s_s"]), "", None),
    ("same loop, plant by Radau (rtol 1e-10, analytic Jacobian), 10 s",
     lambda r: _fmt_time(r["radau_loop_10s_s"]), "", None),
    ("ratio Radau / Python loop", lambda r: f"{r['speed_ratio_radau_over_library']:.0f}×",
     "≥ 50×", lambda r: r["speed_ratio_radau_over_library"] >= 50),
    ("ratio Radau / compiled engine (the same 10 s run)",
     lambda r: f"{r['speed_ratio_radau_over_compiled']:.0f}×", "≥ 50×",
     lambda r: r["speed_ratio_radau_over_compiled"] >= 50),
    ("max \\|Δx\\| Python loop vs Radau, ideal sensing, 10 s",
     lambda r: _fmt_dx(r["max_abs_dx_ideal_10s_m"]), "≤ 2 µm",
     lambda r: r["max_abs_dx_ideal_10s_m"] <= 2e-6),
    ("max \\|Δx\\| compiled engine vs Radau, ideal sensing, 10 s",
     lambda r: _fmt_dx(r["max_abs_dx_compiled_ideal_10s_m"]), "≤ 2 µm",
     lambda r: r["max_abs_dx_compiled_ideal_10s_m"] <= 2e-6),
    *(row for model, label in (("elasto_plastic", "elasto-plastic"), ("gms", "GMS")) for row in (
        (f"{label} plant: the same run, Python loop / compiled (CPU time in parentheses)",
         lambda r, m=model: f"{_fmt_time(r[f'{m}_python_loop_10s_5kHz_s'])} / "
                            f"{_fmt_time(r[f'{m}_compiled_10s_5kHz_s'])} "
                            f"({_fmt_time(r[f'{m}_compiled_10s_5kHz_cpu_s'])})", "", None),
        (f"{label} plant: speed-up compiled / Python loop",
         lambda r, m=model: f"{r[f'{m}_speedup_compiled_over_python_loop']:.0f}×", "≥ 15×",
         lambda r, m=model: r[f"{m}_speedup_compiled_over_python_loop"] >= 15),
        (f"{label} plant: compiled vs Python loop, max \\|Δx\\|; DAC codes and counts",
         lambda r, m=model: f"{r[f'{m}_max_abs_dx_compiled_vs_python_m']:.1e} m; "
                            + ("identical" if r[f"{m}_identical_codes_and_counts"] else "differ"),
         "≤ 1e-12 m; identical",
         lambda r, m=model: r[f"{m}_max_abs_dx_compiled_vs_python_m"] <= 1e-12
         and r[f"{m}_identical_codes_and_counts"]))),
    ("elasto-plastic plant by Radau (rtol 1e-10), ideal sensing, 2 s / compiled",
     lambda r: f"{_fmt_time(r['elasto_plastic_radau_loop_2s_s'])} / "
               f"{_fmt_time(r['elasto_plastic_radau_loop_2s_s'] / r['elasto_plastic_speed_ratio_radau_over_compiled'])}",  # noqa: E501
     "", None),
    ("ratio Radau / compiled, elasto-plastic",
     lambda r: f"{r['elasto_plastic_speed_ratio_radau_over_compiled']:.0f}×", "", None),
    ("max \\|Δx\\| compiled vs Radau, elasto-plastic, ideal, 2 s",
     lambda r: _fmt_dx(r["elasto_plastic_max_abs_dx_compiled_vs_radau_2s_m"]), "≤ 2 µm",
     lambda r: r["elasto_plastic_max_abs_dx_compiled_vs_radau_2s_m"] <= 2e-6),
    ("GMS against Radau",
     lambda r: "no reference: its blocks ride their thresholds (a sliding mode, a "
               "discontinuous right-hand side); tests/test_plant_models.py checks it against a "
               "100× finer run of itself and its defining properties", "", None),
    *((f"batch of {n} (compiled, 2 threads): 10 s at 5 kHz each, total / per scenario "
       f"(\\|Δx\\| vs Python loop {{dx}}); CPU per scenario, all threads",
       lambda r, n=n: f"{_fmt_time(r[f'batch_{n}_total_s'])} / "
                      f"{_fmt_time(r[f'batch_{n}_per_scenario_s'])}; "
                      f"{_fmt_time(r[f'batch_{n}_cpu_per_scenario_s'])}",
       "≤ 4 ms per scenario" if n == 1000 else "",
       (lambda r: r["batch_1000_per_scenario_s"] <= 0.004) if n == 1000 else None)
      for n in (1, 100, 1000)),
    ("gain map 50×50 (dynamic feedback, pole radius × γ), 3 s runs at 5 kHz, quantised, metrics "
     "included; CPU, all threads",
     lambda r: f"{_fmt_time(r['gain_map_50x50_3s_s'])}; {_fmt_time(r['gain_map_50x50_3s_cpu_s'])}",
     "≤ 15 s", lambda r: r["gain_map_50x50_3s_s"] <= 15),
    ("`import frictionlib` in a fresh process (imports no numba)",
     lambda r: _fmt_time(r["import_frictionlib_s"]), "", None),
    ("first compiled call in a fresh process, warm cache (imports numba, loads the kernel)",
     lambda r: _fmt_time(r["first_compiled_call_warm_cache_s"]), "≤ 2 s",
     lambda r: r["first_compiled_call_warm_cache_s"] <= 2),
    ("first batch call after it, warm cache (loads the parallel kernel)",
     lambda r: _fmt_time(r["first_batch_call_warm_cache_s"]), "", None),
    ("cold compilation: single-run kernel / parallel batch kernel",
     lambda r: f"{_fmt_time(r['cold_compile_single_kernel_s'])} / "
               f"{_fmt_time(r['cold_compile_batch_kernel_s'])}", "", None),
)


def performance_block():
    """The README's performance table from ``benchmarks/results.json``."""
    r = _json("results.json")
    lines = [f"Measured by `python benchmarks/run.py` on {r['date']} ({r['machine']}, Python "
             f"{r['python']}); the figures are in `benchmarks/results.json`.", "",
             "| measurement | value | target | met |", "|---|---|---|---|"]
    for label, value, target, met in PERFORMANCE_ROWS:
        if "{dx}" in label:
            n = re.search(r"batch of (\d+)", label).group(1)
            label = label.replace("{dx}", f"{r[f'batch_{n}_max_abs_dx_vs_single_m']:.1e} m")
        mark = "" if met is None else ("yes" if met(r) else "**no**")
        lines.append(f"| {label} | {value(r)} | {target} | {mark} |")
    return "\n".join(lines)


def latency_block():
    """The README's browser table, as ``benchmarks/latency.py`` formats ``latency.json``."""
    spec = importlib.util.spec_from_file_location("_latency", HERE / "latency.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.table(_json("latency.json"))


def _slow_cells(row, threshold=0.5):
    cells = [c for c in row.get("cells", row.get("slow_cells", []))
             if (c.get("seconds") or 0) > threshold]
    return "; ".join(f"{c['section'] or 'first cells'} "
                     f"({timings.duration_text(c['seconds'])})" for c in cells) or "none"


def notebook_times_block():
    """The guide's table of Run All times, from ``notebooks.json`` and
    ``notebooks_cold.json``."""
    warm, cold = _json("notebooks.json"), _json("notebooks_cold.json")
    load = warm.get("load_average_start") or ["—"]
    lines = [f"Measured by `python benchmarks/notebooks.py` on {warm['measured'][:10]} "
             f"({warm['cpus']} cores, load average {load[0]} at the start; "
             "`benchmarks/notebooks.json`): *Run All* in a fresh kernel, one run each, with the "
             "benchmark's results cached. A notebook's first run with an empty cache is "
             "measured by `--cold-cache` (`benchmarks/notebooks_cold.json`).", "",
             "| notebook | Run All | first run, empty cache | cells over 0.5 s (section) |",
             "|---|---|---|---|"]
    for name, row in warm["notebooks"].items():
        first = cold["notebooks"].get(name) if cold else None
        lines.append(f"| `{name.removesuffix('.ipynb')}` | "
                     f"{timings.duration_text(row['run_all_s'])} | "
                     + (timings.duration_text(first["run_all_s"]) if first else "—")
                     + f" | {_slow_cells(row)} |")
    return "\n".join(lines)


BLOCKS = {"performance": performance_block, "latency": latency_block,
          "notebook-times": notebook_times_block}

# -- marks ----------------------------------------------------------------------------------------

INLINE = re.compile(r"<!--t:(?P<key>[\w.]+)-->(?P<text>.*?)<!--/t-->", re.S)
BLOCK = re.compile(r"(?P<open><!-- quote:(?P<name>[\w-]+) -->\n)(?P<body>.*?)"
                   r"(?P<close>\n<!-- /quote:(?P=name) -->)", re.S)
# The README's browser table: benchmarks/latency.py --readme writes it between its own marks.
LATENCY = re.compile(r"(?P<open><!-- latency:begin -->\n)(?P<body>.*?)"
                     r"(?P<close>\n<!-- latency:end -->)", re.S)


def rewrite(text, known=None):
    """``text`` with every inline quote and block refreshed; raises ValueError on an unknown
    key or block (naming it)."""
    known = figures() if known is None else known

    def inline(m):
        if m.group("key") not in known:
            raise ValueError(f"quote {m.group('key')!r} has no measurement (known: "
                             f"{', '.join(sorted(known))})")
        value, q = known[m.group("key")]
        return f"<!--t:{m.group('key')}-->{q.text(value)}<!--/t-->"

    def block(m):
        if m.group("name") not in BLOCKS:
            raise ValueError(f"block {m.group('name')!r} is not one of {', '.join(BLOCKS)}")
        return m.group("open") + BLOCKS[m.group("name")]() + m.group("close")

    text = BLOCK.sub(block, INLINE.sub(inline, text))
    return LATENCY.sub(lambda m: m.group("open") + latency_block() + m.group("close"), text)


def unquoted(text):
    """``text`` without its quotes and generated blocks (what was written by hand)."""
    return INLINE.sub(" ", LATENCY.sub(" ", BLOCK.sub(" ", text)))


# A duration as a text writes one: a number and a unit of time, or words ("a minute").
_DURATION = re.compile(
    r"(?<![\w.])(?:\d+(?:[.,]\d+)?|½|\d+½)(?:\s?[–-]\s?\d+(?:\.\d+)?)?\s?"
    r"(?:ms|s|sec|secs|seconds?|min|mins|minutes?|h|hours?|CPU-s)(?![\w/²·])"
    r"|\b(?:a|an|one|two|three|a few|few|several|half an?|a couple of)\s+"
    r"(?:seconds?|minutes?|hours?)\b", re.I)
# What makes a duration a run time (of a computer) rather than a time of the simulated world.
_RUN_TIME = re.compile(
    r"\b(?:takes?|took|taking|run all|runs? in|ran in|wall|cpu|computes?|computed|computing|"
    r"cach(?:e|ed|es|ing)|first run|later runs?|builds?|built|rebuild\w*|compil\w*|"
    r"install\w*|latency|waits?|finish\w*|grad(?:e|es|ing|ed)|idle|load average|2-core|"
    r"machine|chromium|browser|jupyterlab|suite|pytest|seconds of|minutes of|headless|"
    r"to answer|answered|respond\w*|slow cells?)\b", re.I)
# A time of the simulated world next to a duration: "3 s at 3 kHz", "runs of 3 s", "for 1 s",
# "the last second of 5 s", "within 20 s:" of a simulated run.
_SIMULATED = re.compile(r"^\s?(?:at \d|runs? at|of simulat|simulated|at the |"
                        r"on a (?![\w-]*core|machine|laptop|computer))|"
                        r"(?:runs? of|for|last second of|over|within|after|every|each) ?$", re.I)


# A setting next to a duration — a limit, a budget, a default ("the time limit plus 30 s",
# "--timeout, default 120 s", "60 s after the time limit"): a number the code sets, not a run
# time that was measured.
_SETTING_BEFORE = re.compile(r"(?:plus|limit(?: of)?|budget(?: of)?|default|timeout[ ,=]*)\s?$",
                             re.I)
_SETTING_AFTER = re.compile(r"^\s?(?:after\s(?:the|its)\s[\w'’\s]*?limit|limit\b)", re.I)


def _sentences(text):
    """Sentences and table rows of a Markdown text (a row or list item is one unit)."""
    for block in re.split(r"\n\s*\n|\n(?=\s*[-*|] )|\n(?=#)", text):
        yield from re.split(r"(?<=[.!?])\s+(?=[A-Z(*`])", block)


def hand_written(text):
    """Run times written by hand in ``text``: ``[(duration, sentence)]``.

    A duration outside the quotes and generated blocks whose sentence speaks of running,
    computing, building, installing, waiting or grading (:data:`_RUN_TIME`) — "the first run
    takes about 24 s", "under a minute" — is a hand-written run time; a time of the simulated
    world ("a 10 s run at 5 kHz", "0.5 s after the reversal") is not, nor is a setting of the
    code ("the time limit plus 30 s", "--timeout, default 120 s"): :data:`_SETTING_BEFORE`.
    """
    found = []
    for sentence in _sentences(unquoted(text)):
        if not _RUN_TIME.search(sentence):
            continue
        for m in _DURATION.finditer(sentence):
            after = sentence[m.end():m.end() + 40]
            before = sentence[max(0, m.start() - 20):m.start()]
            if (_SIMULATED.search(after[:16]) or _SIMULATED.search(before)
                    or _SETTING_BEFORE.search(before) or _SETTING_AFTER.search(after)):
                continue
            found.append((m.group(), " ".join(sentence.split())[:200]))
    return found


def notebook_markdown(path):
    """The Markdown cells of a notebook, joined (what a student reads between the code)."""
    nb = json.loads(pathlib.Path(path).read_text(encoding="utf-8"))
    return "\n\n".join("".join(c["source"]) if isinstance(c["source"], list) else c["source"]
                       for c in nb["cells"] if c["cell_type"] == "markdown")


def _rewrite_notebook(path, known):
    """(old text, new text) of a notebook file with its Markdown cells' quotes refreshed."""
    old = pathlib.Path(path).read_text(encoding="utf-8")
    nb = json.loads(old)
    for cell in nb["cells"]:
        if cell["cell_type"] == "markdown":
            source = "".join(cell["source"]) if isinstance(cell["source"], list) else cell["source"]
            new = rewrite(source, known)
            if new != source:
                cell["source"] = new.splitlines(keepends=True)
    return old, json.dumps(nb, indent=1, ensure_ascii=False) + "\n"


def changes():
    """``{path: (old, new)}`` of every file ``--write`` would change."""
    known = figures()
    out = {}
    for rel in TEXTS:
        path = ROOT / rel
        old = path.read_text(encoding="utf-8")
        new = rewrite(old, known)
        if new != old:
            out[path] = (old, new)
    for path in sorted(NOTEBOOKS.glob("*.ipynb")):
        old, new = _rewrite_notebook(path, known)
        if json.loads(new) != json.loads(old):
            out[path] = (old, new)
    path = timings.DATA
    new = json.dumps(timings_data(), indent=1, ensure_ascii=False) + "\n"
    old = path.read_text(encoding="utf-8") if path.is_file() else ""
    if new != old:
        out[path] = (old, new)
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    group = parser.add_mutually_exclusive_group(required=True)
    group.add_argument("--write", action="store_true", help="rewrite the texts and the data")
    group.add_argument("--check", action="store_true", help="exit 1 if anything differs")
    args = parser.parse_args(argv)
    todo = changes()
    for path in todo:
        print(("rewrote " if args.write else "out of date: ") + str(path.relative_to(ROOT)))
    if args.write:
        for path, (_, new) in todo.items():
            path.write_text(new, encoding="utf-8")
        return 0
    return 1 if todo else 0


if __name__ == "__main__":
    sys.exit(main())
