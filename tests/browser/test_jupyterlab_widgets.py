"""Real-browser test: every panel of notebooks 02–08 renders, responds, and how fast (issue 12).

What a student does in the lab, done by headless Chromium through Playwright
(harness in ``harness.py``): start ``jupyter lab``, and per notebook open it,
clear its outputs, *Run → Run All Cells*, wait for the kernel, check that no
cell shows an error, find every panel in the page (an output area with a
widget figure and sliders or choices) and check that they are exactly the
panels :data:`frictionlib.panels.ALL` lists for that notebook. Then per panel
drag its main slider with the mouse (press, move, release; a choice is
clicked) :data:`REPEATS` times, alternately up and down, and check that the
readout and the figure change and that no error appears.

The same drags are the latency measurement (issue 12, item 1), written to
``test-artifacts/latency.json`` with one screenshot per panel
(``test-artifacts/latency_<panel>.png``): release → new figure decoded in the
page, and for the sliders that follow the drag (``continuous_update=True``)
the interval between figures while dragging. Each change is split into where
its time goes, from the page's clock (pointer release, websocket frames,
figure decoded) and the kernel's (:func:`frictionlib.widgets.callback_log`:
compute, drawing, PNG encoding and size). Nothing here asserts a duration
(speed is reported, never asserted; ``benchmarks/latency.py`` turns the JSON
into the README's table); what is asserted is that every move reached the
figure and that every figure the JSON reports has its breakdown.

Chromium is Debian's ``chromium`` package (``/usr/bin/chromium``); without it
or without the ``playwright`` package the test is skipped with the reason.
The suite drags each control once (:data:`REPEATS`); ``benchmarks/latency.py`` drags more
for the figures it publishes.
"""

from __future__ import annotations

import datetime
import json
import os
import platform
import re
import statistics
import time
from pathlib import Path

import pytest
from harness import (
    ALL_PROMPTS_EMPTY,
    ARTIFACTS,
    CHROMIUM,
    FIND_PANELS,
    INSTRUMENT,
    RUN_ALL_DONE,
    JupyterServer,
    errors,
    figures_unfit,
    kernel_expression,
    launch_chromium,
    load_average,
    menu,
    prompts,
    wait_kernel_idle,
)

if not CHROMIUM.exists():
    pytest.skip(f"{CHROMIUM} not found: install Debian's chromium package "
                "(apt-get install -y --no-install-recommends chromium; .ci/run does) "
                "to run the real-browser test", allow_module_level=True)
sync_api = pytest.importorskip(
    "playwright.sync_api",
    reason="the Python package playwright is not installed (pinned in environment.txt: "
           "python -m pip install -r environment.txt)")

from frictionlib.panels import ALL  # noqa: E402

#: The notebooks whose panels are measured (00's one panel is the cheap steady-state curve);
#: FRICTIONLIB_LATENCY_NOTEBOOKS (comma-separated file names) chooses others.
NOTEBOOKS = [n.strip() for n in os.environ.get(
    "FRICTIONLIB_LATENCY_NOTEBOOKS",
    "02_friction_phenomena.ipynb,03_simulated_servo.ipynb,05_identification.ipynb,"
    "06_pd_and_coal.ipynb,07_new_controller.ipynb,08_conclusions_and_future_work.ipynb"
).split(",") if n.strip()]
#: Drags per control (median reported). The suite asks for one: that every control reaches
#: its figure in a real browser. The latency figures come from ``benchmarks/latency.py
#: --repeats N`` (default 5), which sets more: three here tripled the drags of the suite's
#: longest test.
REPEATS = int(os.environ.get("FRICTIONLIB_LATENCY_REPEATS", "1"))
REPORT = Path(os.environ.get("FRICTIONLIB_LATENCY_JSON", ARTIFACTS / "latency.json"))
#: Targets of issue 12 (reported in the JSON, not asserted).
TARGET_MS = 300.0
FOLLOW_TARGET_MS = 150.0
#: Each drag takes the handle this fraction of the track further (wrapping at the end), so
#: that every move lands on a value the panel has not shown yet: 1/φ² of the track, whose
#: multiples never repeat. Drags back and forth between two values (the measurement before
#: issue 29) let every move after the first reuse the first one's axis ranges and kept maps,
#: and the median of three then dropped the one move that paid: the real-browser figures
#: were 2–4 × below what a learner waits (new controller 1 182 ms, then 220 and 195 ms).
STRIDE = 0.381966
#: A follow drag sweeps to its target in FOLLOW_MOVES moves FOLLOW_PAUSE_MS apart (faster
#: than any redraw, so that the figure, not the mouse, sets the pace).
FOLLOW_MOVES = 30
FOLLOW_PAUSE_MS = 25
#: After the last figure of a change: no new figure for this long means the change is done.
QUIET_MS = 250
#: Moves in a row after which the figure stayed the same before the panel counts as broken.
MAX_UNCHANGED = 8
#: Page and kernel timestamps come from the same system clock through two routes (Chromium's
#: performance.timeOrigin + now(), Python's time.time()); matching allows this much skew.
CLOCK_SLACK_MS = 30.0

# Timeouts (s): generous for a shared 2-core CI machine.
SERVER_START = 60
PAGE_LOAD = 60
RUN_ALL = 180
FIGURE_UPDATE = 30


def _control_facts(name, control, role):
    kind = "choice" if hasattr(control, "options") and not hasattr(control, "step") else "slider"
    return dict(control=name, label=control.description, kind=kind, role=role,
                follows=kind == "slider" and bool(control.continuous_update))


def _panel_facts(spec):
    """What the page shows of a panel, from building it here: title, the controls to move.

    The controls measured: the first slider (the one a learner reaches first, and the one
    the independent measurement of issue 29 dragged) and the registry's main control, once
    each if they are the same; a panel without a slider has its main choice only.
    """
    box, update = spec.build()
    title = re.sub(r"<[^>]+>", "", box.children[0].value).strip()
    controls = update.controls
    first = next((n for n, w in controls.items() if hasattr(w, "step")), None)
    measured = []
    if first is not None:
        role = "first slider" + (", main control" if first == spec.main else "")
        measured.append(_control_facts(first, controls[first], role))
    if first != spec.main:
        measured.append(_control_facts(spec.main, controls[spec.main], "main control"))
    return dict(name=spec.name, notebook=spec.notebook, title=title, controls=measured)


#: The keys of a report row that say which panel and control it measured.
ROW_KEYS = ("name", "notebook", "title", "control", "label", "kind", "role", "follows")


@pytest.fixture(scope="module")
def jupyter_server(tmp_path_factory):
    server = JupyterServer(tmp_path_factory.mktemp("jupyterlab"))
    try:
        server.wait_ready(SERVER_START)
        yield server
    finally:
        server.stop()


@pytest.fixture(scope="module")
def browser():
    pw, b = launch_chromium(sync_api)
    try:
        yield b
    finally:
        try:
            b.close()
        finally:
            pw.stop()


@pytest.fixture(scope="module")
def report():
    """The latency report, written to :data:`REPORT` when the module's tests are done."""
    data = dict(measured=datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
                machine=platform.platform(), cpus=os.cpu_count(),
                browser=f"{CHROMIUM} (headless, Playwright)", repeats=REPEATS,
                target_ms=TARGET_MS, follow_target_ms=FOLLOW_TARGET_MS,
                load_average_start=load_average(),
                what=("release_ms: pointer release → the new figure decoded in the page "
                      "(median of the drags); interval_ms: between figures while dragging a "
                      "slider that follows the drag; breakdown_ms: medians of browser_send "
                      "(release → the change leaves the page; negative for a slider that "
                      "follows the drag when the change left before the release), "
                      "to_kernel (→ the callback "
                      "starts), compute (the callback before drawing: simulation, metrics), "
                      "draw, encode (drawing the figure, PNG encoding), to_page (the PNG "
                      "handed to the widget's comm → its frame in the page: serialisation, "
                      "ZeroMQ, the server, the websocket), browser_show (→ decoded); they "
                      "add up to release_ms of "
                      "an on-release change; full_redraws: how many changes drew the whole "
                      "figure (axes ranges or texts changed) instead of only its lines; "
                      "clocks: browser "
                      "performance.timeOrigin + now() and the kernel's time.time(), both "
                      "the system clock of this machine"),
                notebooks={}, panels=[])
    yield data
    data["load_average_end"] = load_average()
    ARTIFACTS.mkdir(exist_ok=True)
    REPORT.parent.mkdir(parents=True, exist_ok=True)
    REPORT.write_text(json.dumps(data, indent=1, ensure_ascii=False), encoding="utf-8")
    print(f"latency report: {REPORT}")


def _now(page):
    return page.evaluate("() => performance.timeOrigin + performance.now()")


def _events_since(page, t0):
    return page.evaluate("""t0 => {
        const L = window.__latency;
        return {input: L.input.filter(e => e.t >= t0),
                images: L.images.filter(e => e.t_load >= t0)
                                .map(({src, ...r}) => r),
                frames: L.frames.filter(e => e.t >= t0)};
    }""", t0)


def _wait_settled(page, cell, t0, timeout):
    """Wait until the change made after ``t0`` is over; returns what it did.

    Over: the pointer was released, the kernel went idle after the last message of the
    change (the page's last comm message, or the last figure's: the idle status follows it;
    the page decodes the figure later; a slider that follows the drag may have had its last
    figure before the release), every figure of ``cell`` since ``t0`` is decoded and nothing
    new came for QUIET_MS. Returns ``"figure"`` (a new figure), ``"unchanged"``
    (the kernel handled the change but sent no figure: the picture was the same),
    ``"not sent"`` (the control sent nothing) or ``"timeout"``.
    """
    try:
        return page.wait_for_function("""([cell, t0, quiet]) => {
            const L = window.__latency, now = performance.timeOrigin + performance.now();
            const up = L.input.find(e => e.kind === 'pointerup' && e.t >= t0);
            if (!up) return false;
            const imgs = L.images.filter(r => r.cell === cell && r.t_load >= t0);
            if (imgs.some(r => r.t_decoded === null)) return false;
            const outs = L.frames.filter(f => f.dir === 'out' && f.type === 'comm_msg'
                                              && f.t >= t0);
            if (!outs.length) return now - up.t > 1500 ? 'not sent' : false;
            const pngs = L.frames.filter(f => f.dir === 'in' && f.buffer_bytes > 0 && f.t >= t0);
            // a figure on its way: its frame is in, no <img> has loaded since. (Not a count:
            // of two figures in quick succession, a refining panel's quick one and its exact
            // one, the page may load only the second, and counting waited forever.)
            const lastPng = Math.max(...pngs.map(f => f.t));
            if (pngs.length && !imgs.some(r => r.t_load >= lastPng)) return false;
            const after = Math.max(...outs.map(f => f.t), ...pngs.map(f => f.t));
            const idle = L.frames.find(f => f.dir === 'in' && f.type === 'status'
                                            && f.state === 'idle' && f.t >= after);
            if (!idle) return false;
            const last = Math.max(idle.t, ...imgs.map(r => r.t_decoded));
            if (now - last <= quiet) return false;
            return imgs.length ? 'figure' : 'unchanged';
        }""", arg=[cell, t0, QUIET_MS], timeout=timeout * 1000, polling=50).json_value()
    except sync_api.TimeoutError:
        return "timeout"


def _drag(page, handle, track, fraction_to, follow):
    """Press the handle, move it to ``fraction_to`` of the track, release."""
    hb, tb = handle.bounding_box(), track.bounding_box()
    x0, y = hb["x"] + hb["width"] / 2, hb["y"] + hb["height"] / 2
    x1 = tb["x"] + fraction_to * tb["width"]
    page.mouse.move(x0, y)
    page.mouse.down()
    if follow:
        for i in range(1, FOLLOW_MOVES + 1):
            page.mouse.move(x0 + (x1 - x0) * i / FOLLOW_MOVES, y)
            page.wait_for_timeout(FOLLOW_PAUSE_MS)
    else:
        page.mouse.move(x1, y, steps=4)
    page.mouse.up()


def _one_change(ev, cell, follows):
    """Timings (ms, page clock) of one change from its events; None where absent."""
    up = next((e["t"] for e in ev["input"] if e["kind"] == "pointerup"), None)
    down = next((e["t"] for e in ev["input"] if e["kind"] == "pointerdown"), None)
    imgs = sorted((r for r in ev["images"] if r["cell"] == cell and r["t_decoded"]),
                  key=lambda r: r["t_decoded"])
    after = [r for r in imgs if r["t_load"] > up] if up is not None else []
    out = dict(t_up=up, figures=len(imgs), figures_after_release=len(after))
    if up is None:
        return out
    if follows:
        # The figure shows the final value at release, or when the last one after it arrives.
        out["release_ms"] = max(0.0, after[-1]["t_decoded"] - up) if after else 0.0
        during = [r["t_decoded"] for r in imgs if down is not None and down <= r["t_load"] <= up]
        out["intervals_ms"] = [b - a for a, b in zip(during, during[1:])]
        out["redraws_while_dragging"] = len(during)
        last = after[-1] if after else None
    else:
        last = after[0] if after else None
        if last is not None:
            out["release_ms"] = last["t_decoded"] - up
    if last is None:
        return out
    png = [f for f in ev["frames"] if f["dir"] == "in" and f.get("buffer_bytes", 0) > 0
           and f["t"] <= last["t_load"]]
    # The change that produced this figure: the last one that left the page before its PNG
    # (on release: after the release; while dragging it may have left before the release).
    sent = [f for f in ev["frames"] if f["dir"] == "out" and f.get("type") == "comm_msg"
            and (follows or f["t"] >= up) and (not png or f["t"] <= png[-1]["t"])]
    sent = sent[-1] if sent else None
    out["t_sent"] = sent["t"] if sent else None
    out["t_png_frame"] = png[-1]["t"] if png else None
    out["png_frame_bytes"] = png[-1]["buffer_bytes"] if png else None
    out["t_figure"] = last["t_decoded"]
    window = [f for f in ev["frames"] if up <= f["t"] <= last["t_decoded"]]
    out["comm_messages"] = dict(
        sent=sum(f["dir"] == "out" and f.get("type") == "comm_msg" for f in window),
        received=sum(f["dir"] == "in" and f.get("type") == "comm_msg" for f in window),
        all_frames=len(window), bytes_in=sum(f["bytes"] for f in window if f["dir"] == "in"))
    return out


def _attach_kernel(change, log, title, control=None):
    """Add the kernel's side of the callback that drew the change's figure, and the breakdown.

    The callback: of this panel's callbacks that started after the change left the page and
    had their PNG ready before the PNG's frame reached the page, the one ready last
    (CLOCK_SLACK_MS either way for the two clocks). The breakdown's parts add up to release
    → figure: browser_send + to_kernel + compute (the callback before drawing) + draw +
    encode + to_page (the PNG handed to the widget's comm → its frame in the page: comm
    serialisation, ZeroMQ, the server, the websocket) + browser_show (→ decoded).
    """
    sent, png = change.get("t_sent"), change.get("t_png_frame")
    if change.get("t_figure") is None or sent is None or png is None:
        return
    done = [r for r in log if r["panel"] == title and r.get("figure_ready")
            and (control is None or r.get("control") in (None, control))
            and sent - CLOCK_SLACK_MS <= 1e3 * r["start"]
            and 1e3 * r["figure_ready"] <= png + CLOCK_SLACK_MS]
    if not done:   # kept for the report: what the kernel did around this change
        change["kernel_nearby"] = [
            {k: r.get(k) for k in ("start", "render_start", "figure_ready", "callback_ms",
                                   "value")}
            for r in log if r["panel"] == title and abs(1e3 * r["start"] - sent) < 3000]
        return
    r = max(done, key=lambda r: r["figure_ready"])
    start, drawing, ready = (1e3 * r[k] for k in ("start", "render_start", "figure_ready"))
    change["kernel"] = {k: r[k] for k in ("callback_ms", "compute_ms", "draw_ms", "encode_ms",
                                          "png_bytes", "relayout", "full", "axes_redrawn",
                                          "control", "value")}
    change["breakdown_ms"] = dict(
        browser_send=sent - change["t_up"], to_kernel=start - sent, compute=drawing - start,
        draw=r["draw_ms"], encode=ready - drawing - r["draw_ms"], to_page=png - ready,
        browser_show=change["t_figure"] - png)


def _median(values):
    values = [v for v in values if v is not None]
    return statistics.median(values) if values else None


def _summarise(facts, changes, load_before, load_after):
    release = [c.get("release_ms") for c in changes if c["outcome"] == "figure"]
    row = dict(facts, load_average=[load_before, load_after], changes=changes,
               release_ms=dict(median=_median(release),
                               min=min((v for v in release if v is not None), default=None),
                               max=max((v for v in release if v is not None), default=None),
                               samples=release))
    keys = ("browser_send", "to_kernel", "compute", "draw", "encode", "to_page",
            "browser_show")
    parts = [c["breakdown_ms"] for c in changes if "breakdown_ms" in c]
    row["breakdown_ms"] = {k: _median([p[k] for p in parts]) for k in keys} if parts else None
    row["moves_with_the_same_picture"] = [f"{c['value_before']} → {c['value_after']}"
                                          for c in changes if c["outcome"] == "unchanged"]
    row["full_redraws"] = sum(bool(c["kernel"]["full"]) for c in changes if "kernel" in c)
    row["png_kB"] = _median([c["kernel"]["png_bytes"] / 1e3 for c in changes if "kernel" in c])
    row["comm_messages_received"] = _median([c["comm_messages"]["received"] for c in changes
                                             if "comm_messages" in c])
    if facts["follows"]:
        intervals = [v for c in changes for v in c.get("intervals_ms", [])]
        row["interval_ms"] = dict(median=_median(intervals), samples=len(intervals),
                                  p90=(sorted(intervals)[int(0.9 * (len(intervals) - 1))]
                                       if intervals else None))
    row["verdict"] = _verdict(row)
    return row


def _verdict(row):
    """One sentence: within the targets, or the measured time and where it goes."""
    med = row["release_ms"]["median"]
    if med is None:
        return "not measured: no figure arrived after the release"
    notes = []
    if med <= TARGET_MS:
        notes.append(f"release → figure {med:.0f} ms, within {TARGET_MS:.0f} ms")
    else:
        b = row["breakdown_ms"] or {}
        where = ", ".join(f"{k.replace('_', ' ')} {v:.0f} ms" for k, v in b.items()
                          if v is not None)
        notes.append(f"release → figure {med:.0f} ms, over {TARGET_MS:.0f} ms; where it goes: "
                     f"{where or 'no breakdown (see changes)'}; PNG {row['png_kB'] or 0:.0f} kB")
    if row["follows"]:
        iv = row["interval_ms"]["median"]
        if iv is None:
            notes.append("no two figures while dragging")
        elif iv <= FOLLOW_TARGET_MS:
            notes.append(f"redraws every {iv:.0f} ms while dragging, within "
                         f"{FOLLOW_TARGET_MS:.0f} ms")
        else:
            b = row["breakdown_ms"] or {}
            kernel = sum(b.get(k) or 0 for k in ("compute", "draw", "encode"))
            notes.append(f"redraws every {iv:.0f} ms while dragging, over "
                         f"{FOLLOW_TARGET_MS:.0f} ms (the kernel's part of one redraw "
                         f"{kernel:.0f} ms)")
    same = row.get("moves_with_the_same_picture")
    if same:
        notes.append(f"the figure stayed the same after {len(same)} move(s) of "
                     f"{row['control']} ({', '.join(same)}): no new picture to send")
    return "; ".join(notes)


def _control(page, cell_index, facts):
    """The one slider or choice of the panel in cell ``cell_index`` labelled as ``facts``
    says, scrolled into view."""
    cell = page.locator(".jp-Notebook .jp-Cell").nth(cell_index)
    label = re.compile(rf"^\s*{re.escape(facts['label'])}\s*$")
    selector = ".widget-slider" if facts["kind"] == "slider" else ".widget-toggle-buttons"
    control = cell.locator(selector).filter(has=page.locator(".widget-label", has_text=label))
    assert control.count() == 1, (f"{facts['name']}: expected one control labelled "
                                  f"{facts['label']!r} in its cell, found {control.count()}")
    control.scroll_into_view_if_needed()
    return control


def _restore(page, cell_index, facts, shown):
    """Put a control back to the value it showed (``shown``, its readout or active choice)
    as a learner would: type it into the slider's readout, or click the choice.

    Each control is measured from the panel's starting point: a control moved before can
    make another one irrelevant (F_C dragged above F_S leaves no Stribeck drop, so v_s then
    changes nothing), and a panel that ignores a control must still fail."""
    control = _control(page, cell_index, facts)
    t0 = _now(page)
    if facts["kind"] == "slider":
        readout = control.locator(".widget-readout")
        if readout.inner_text() == shown:
            return
        readout.click()
        page.keyboard.press("Control+A")
        page.keyboard.type(shown)
        page.keyboard.press("Enter")
        now = lambda: readout.inner_text()  # noqa: E731
    else:
        if control.locator("button.mod-active").inner_text() == shown:
            return
        control.locator("button", has_text=shown).first.click()
        now = lambda: control.locator("button.mod-active").inner_text()  # noqa: E731
    outcome = _wait_settled(page, cell_index, t0, FIGURE_UPDATE)
    assert now() == shown and outcome in ("figure", "unchanged"), (
        f"{facts['name']}.{facts['control']}: could not be put back to {shown} "
        f"(shows {now()}, {outcome})")


def _measure(page, cell_index, facts):
    """Drag (or click) one control of a panel until REPEATS changes drew a new figure.

    A slider is dragged :data:`STRIDE` of its track further each time (from where it is,
    wrapping at the end): every move shows a value not shown before, as a learner's
    exploring does. A move after which the figure stayed the same (the kernel sent none:
    the picture did not change) is kept in the report and followed by the next move (at
    most MAX_UNCHANGED in a row). A choice is clicked to its next option. Returns
    (changes, problems).
    """
    control = _control(page, cell_index, facts)
    changes, problems, unchanged = [], [], 0
    while sum(c["outcome"] == "figure" for c in changes) < REPEATS:
        t0 = _now(page)
        if facts["kind"] == "slider":
            before = control.locator(".widget-readout").inner_text()
            handle = control.locator(".noUi-handle").first
            track = control.locator(".noUi-target").first
            hb, tb = handle.bounding_box(), track.bounding_box()
            where = (hb["x"] + hb["width"] / 2 - tb["x"]) / tb["width"]
            _drag(page, handle, track, (where + STRIDE) % 1.0, facts["follows"])
            after = lambda: control.locator(".widget-readout").inner_text()  # noqa: E731
        else:
            buttons = control.locator("button")
            before = control.locator("button.mod-active").inner_text()
            names = buttons.all_inner_texts()
            buttons.nth((names.index(before) + 1) % len(names)).click()
            after = lambda: control.locator("button.mod-active").inner_text()  # noqa: E731
        outcome = _wait_settled(page, cell_index, t0, FIGURE_UPDATE)
        value = after()
        events = _events_since(page, t0)
        change = _one_change(events, cell_index, facts["follows"])
        if outcome == "unchanged" and facts["follows"] and change["figures"] and value != before:
            # a panel that follows the drag drew the final value before the release (under
            # load the last drag frame is the release's): the move reached the figure
            outcome = "figure"
        changes.append(dict(change, value_before=before, value_after=value, outcome=outcome))
        if outcome == "timeout":   # what the page saw, for the report
            changes[-1]["trace"] = dict(input=events["input"][-6:],
                                        images=events["images"][-6:],
                                        frames=events["frames"][-20:])
        if outcome == "figure":
            unchanged = 0
            continue
        where = f"{facts['name']}.{facts['control']}: {before} → {value}"
        if outcome == "unchanged" and value != before and unchanged < MAX_UNCHANGED:
            unchanged += 1           # the same picture: move on
            continue
        problems.append(f"{where}: {outcome}" + (" (the readout did not move)"
                                                   if value == before else ""))
        break
    return changes, problems


def _screenshot(page, cell_index, path):
    cell = page.locator(".jp-Notebook .jp-Cell").nth(cell_index)
    height = int(cell.bounding_box()["height"]) + 200
    page.set_viewport_size({"width": 1400, "height": max(1000, min(height, 4000))})
    cell.evaluate("c => c.scrollIntoView({block: 'start'})")
    page.wait_for_timeout(200)   # let JupyterLab lay out after the resize
    cell.screenshot(path=str(path))
    page.set_viewport_size({"width": 1400, "height": 1000})


#: Notebooks with a known open problem (xfail, not strict), by name, with the reason. Empty:
#: the last one (the stribeck panel's v_s "reaching no figure") was the test's — F_C had been
#: left above F_S by its own drags; :func:`_restore` puts each control back.
KNOWN_OPEN: dict[str, str] = {}


@pytest.mark.parametrize("notebook", [
    pytest.param(n, marks=pytest.mark.xfail(reason=KNOWN_OPEN[n], strict=False))
    if n in KNOWN_OPEN else n for n in NOTEBOOKS])
def test_every_panel_renders_and_responds(notebook, jupyter_server, browser, report):
    assert (jupyter_server.root / notebook).is_file(), f"notebooks/{notebook} does not exist"
    specs = [s for s in ALL.values() if s.notebook == notebook]
    assert specs, f"frictionlib.panels.ALL lists no panel of {notebook}"
    facts = [_panel_facts(s) for s in specs]
    ARTIFACTS.mkdir(exist_ok=True)
    stem = Path(notebook).stem
    page = browser.new_page(viewport={"width": 1400, "height": 1000})
    page.add_init_script(INSTRUMENT)
    console = []
    page.on("console",
            lambda m: console.append(f"{m.type}: {m.text}") if m.type == "error" else None)
    t0 = time.monotonic()
    step = "open"
    try:
        # A workspace of its own: the default one would reopen the previous notebook's tab
        # beside this one (its cells hidden, its prompts in the way).
        page.goto(f"{jupyter_server.url}/lab/workspaces/{stem}/tree/{notebook}"
                  f"?reset&token={jupyter_server.token}",
                  wait_until="domcontentloaded", timeout=PAGE_LOAD * 1000)
        page.locator(".jp-NotebookPanel .jp-Notebook .jp-Cell").first.wait_for(
            state="visible", timeout=PAGE_LOAD * 1000)
        wait_kernel_idle(page, sync_api, PAGE_LOAD, "after opening the notebook")

        # Stored outputs or execution counts would fool the checks below: clear them first.
        step = "clear outputs"
        menu(page, "Edit", "Clear Outputs of All Cells")
        page.wait_for_function(ALL_PROMPTS_EMPTY, timeout=PAGE_LOAD * 1000, polling=250)

        step = "run all"
        t_click = time.monotonic()
        menu(page, "Run", "Run All Cells")
        try:
            page.wait_for_function(RUN_ALL_DONE, timeout=RUN_ALL * 1000, polling=250)
        except sync_api.TimeoutError:
            raise AssertionError(f"Run All Cells did not finish within {RUN_ALL} s; prompts: "
                                 f"{prompts(page)}; dialogs: "
                                 f"{page.locator('.jp-Dialog').all_text_contents()}") from None
        wait_kernel_idle(page, sync_api, RUN_ALL, "after Run All Cells")
        t_run = time.monotonic() - t_click
        report["notebooks"][notebook] = dict(run_all_in_browser_s=round(t_run, 1),
                                             load_average=load_average())
        found_errors = errors(page)
        assert not found_errors, "error output after Run All Cells:\n" + "\n".join(found_errors)
        ps = prompts(page)
        not_run = [i for i, p in enumerate(ps) if not re.search(r"\d", p)]
        assert not not_run, f"code cells {not_run} did not run (prompts {ps})"

        step = "find panels"
        in_page = page.evaluate(FIND_PANELS)
        by_title = {p["title"]: p for p in in_page}
        expected = [f["title"] for f in facts]
        assert sorted(by_title) == sorted(expected), (
            f"panels in the page {sorted(by_title)} are not those frictionlib.panels.ALL lists "
            f"for {notebook}: {sorted(expected)}")

        step = "figure sizes"
        unfit = figures_unfit(page)
        assert not unfit, ("figures shrunk, enlarged or scrolling at a 1 400 px window:\n"
                           + "\n".join(unfit))

        not_moved = []
        for f in facts:
            cell_index = by_title[f["title"]]["cell"]
            for c in f["controls"]:
                step = f"drag {f['name']}.{c['control']}"
                row = dict({k: f[k] for k in ("name", "notebook", "title")}, **c)
                load_before = load_average()
                changes, problems = _measure(page, cell_index, row)
                not_moved += problems
                if changes and not problems:
                    step = f"restore {f['name']}.{c['control']}"
                    _restore(page, cell_index, row, changes[0]["value_before"])
                report["panels"].append(_summarise(row, changes, load_before, load_average()))
            _screenshot(page, cell_index, ARTIFACTS / f"latency_{f['name']}.png")
        step = "kernel timings"   # before the checks, so that the report explains a failure
        log = json.loads(kernel_expression(
            jupyter_server, notebook,
            "__import__('json').dumps(__import__('frictionlib.widgets', "
            "fromlist=['callback_log']).callback_log())"))
        report["notebooks"][notebook]["kernel_log"] = log
        no_breakdown = []
        for row in report["panels"]:
            if row["notebook"] != notebook:
                continue
            for change in row["changes"]:
                _attach_kernel(change, log, row["title"], row["control"])
            row.update(_summarise({k: row[k] for k in ROW_KEYS}, row["changes"],
                                  *row["load_average"]))
            # Every figure the report times has its breakdown (the JSON explains each miss).
            no_breakdown += [f"{row['name']}.{row['control']}: {c['value_before']} → "
                             f"{c['value_after']}"
                             for c in row["changes"] if c.get("release_ms") is not None
                             and c.get("figures_after_release") and "breakdown_ms" not in c]
            print(f"{row['name']}.{row['control']}: {row['verdict']}")

        step = "checks"
        found_errors = errors(page)
        assert not found_errors, "error output after moving the controls:\n" + "\n".join(
            found_errors)
        assert not not_moved, f"moves that did not reach the figure: {not_moved}"
        assert not no_breakdown, f"timed changes without their kernel side: {no_breakdown}"
        page.screenshot(path=str(ARTIFACTS / f"jupyterlab_{stem}_page.png"))
        print(f"{notebook}: Run All {t_run:.1f} s, {len(facts)} panels, "
              f"total {time.monotonic() - t0:.1f} s")
    except BaseException:
        try:
            page.screenshot(path=str(ARTIFACTS / f"jupyterlab_{stem}_FAILED.png"))
        except Exception as exc:  # the page may be gone
            print(f"(no failure screenshot: {exc})")
        print(f"failed at step {step!r} after {time.monotonic() - t0:.1f} s")
        print("browser console errors:\n" + "\n".join(console[-30:]))
        print("jupyter lab log:\n" + jupyter_server.log()[-20_000:])
        raise
    finally:
        page.close()
        jupyter_server.shutdown_kernel(notebook)
