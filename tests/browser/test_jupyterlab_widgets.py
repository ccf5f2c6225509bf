"""Real-browser test: the chapter-7 panel renders and responds in JupyterLab (issue 8, item 3).

What a student does in the lab, done by headless Chromium through Playwright:
start ``jupyter lab`` (same Python as the tests) on 127.0.0.1 with a random
free port and a token, open the notebook, *Run → Run All Cells*, wait for the
kernel, check that the ipywidgets sliders render, move the γ slider with the
keyboard, and check that the panel's figure changes and that no cell shows an
error. A screenshot of the panel is saved in ``test-artifacts/`` (git-ignored).

Chromium is Debian's ``chromium`` package (``/usr/bin/chromium``), driven
through Playwright's ``executable_path``; Playwright never downloads a browser
here (``.ci/run`` installs the Debian package). Without Chromium or without the
``playwright`` package the test is skipped with the reason.

Isolation from the rest of ``python -m pytest`` (which executes notebooks with
nbmake): the server serves a temporary copy of ``notebooks/`` and keeps its
runtime files, settings and workspaces in a temporary folder; it and the
browser are shut down in the fixtures' finalizers, the server's process group
killed if it does not stop by itself.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path
from secrets import token_hex

import pytest

REPO_ROOT = Path(__file__).resolve().parents[2]
#: The notebook and the label of the slider to move (one line each to switch).
NOTEBOOK = "07_new_controller.ipynb"
SLIDER_LABEL = "γ"
CHROMIUM = Path("/usr/bin/chromium")
ARTIFACTS = REPO_ROOT / "test-artifacts"
#: Flags for a machine without network: no sandbox (root in CI), no GPU, no
#: background traffic (component updates, sync, QUIC, first-run pages).
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                 "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync"]

# Timeouts (s): generous for a shared 2-core CI machine; a normal run takes about 25 s in all.
SERVER_START = 60
PAGE_LOAD = 60
RUN_ALL = 180
FIGURE_UPDATE = 60

if not CHROMIUM.exists():
    pytest.skip(f"{CHROMIUM} not found: install Debian's chromium package "
                "(apt-get install -y --no-install-recommends chromium; .ci/run does) "
                "to run the real-browser test", allow_module_level=True)
sync_api = pytest.importorskip(
    "playwright.sync_api",
    reason="the Python package playwright is not installed (pinned in environment.txt: "
           "python -m pip install -r environment.txt)")


def _free_port():
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _write_settings(folder):
    """JupyterLab user settings: every cell in the DOM, no news or update checks."""
    settings = {
        # Windowed (virtual) notebooks leave off-screen cells out of the DOM.
        "@jupyterlab/notebook-extension/tracker.jupyterlab-settings": {"windowingMode": "none"},
        # No network here: no news fetch, no update check, no toast covering the screenshot.
        "@jupyterlab/apputils-extension/notification.jupyterlab-settings":
            {"fetchNews": "false", "checkForUpdates": False},
    }
    for name, value in settings.items():
        path = folder / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(value), encoding="utf-8")


class JupyterServer:
    """A ``jupyter lab`` subprocess on 127.0.0.1 with a token, its log in a file."""

    def __init__(self, base):
        self.root = base / "notebooks"
        shutil.copytree(REPO_ROOT / "notebooks", self.root,
                        ignore=shutil.ignore_patterns(".ipynb_checkpoints"))
        home = base / "jupyter"
        _write_settings(home / "settings")
        self.port = _free_port()
        self.token = token_hex(16)
        self.log_path = base / "jupyter-lab.log"
        env = dict(os.environ)
        # The kernel must use the inline backend, as in a student's JupyterLab
        # (CI exports MPLBACKEND=Agg for nbmake; with it no figure is drawn).
        env.pop("MPLBACKEND", None)
        env.update(JUPYTER_RUNTIME_DIR=str(home / "runtime"),
                   JUPYTER_CONFIG_DIR=str(home / "config"),
                   JUPYTERLAB_WORKSPACES_DIR=str(home / "workspaces"),
                   PYTHONUNBUFFERED="1")
        cmd = [sys.executable, "-m", "jupyter", "lab", "--no-browser",
               "--ServerApp.ip=127.0.0.1", f"--ServerApp.port={self.port}",
               "--ServerApp.port_retries=0", f"--IdentityProvider.token={self.token}",
               f"--ServerApp.root_dir={self.root}",
               f"--LabApp.user_settings_dir={home / 'settings'}",
               f"--LabApp.workspaces_dir={home / 'workspaces'}",
               # No network: no news feed, update check or extension-manager queries.
               "--LabApp.news_url=",
               "--LabApp.check_for_updates_class=jupyterlab.NeverCheckForUpdate",
               "--LabApp.extension_manager=readonly"]
        if hasattr(os, "geteuid") and os.geteuid() == 0:
            cmd.append("--allow-root")   # CI runs as root
        self._log = open(self.log_path, "wb")
        # Own process group, so that the kernel dies with the server if it must be killed.
        self.proc = subprocess.Popen(cmd, stdout=self._log, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL, env=env, cwd=base,
                                     start_new_session=True)
        self.url = f"http://127.0.0.1:{self.port}"

    def log(self):
        self._log.flush()
        return self.log_path.read_text(encoding="utf-8", errors="replace")

    def wait_ready(self, timeout):
        deadline = time.monotonic() + timeout
        last = None
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(f"jupyter lab exited with code {self.proc.returncode} before "
                                   f"answering; its log:\n{self.log()}")
            try:
                with urllib.request.urlopen(f"{self.url}/api/status?token={self.token}",
                                            timeout=2) as r:
                    if r.status == 200:
                        return
            except (urllib.error.URLError, OSError) as exc:
                last = exc
            time.sleep(0.25)
        raise RuntimeError(f"jupyter lab did not answer on {self.url} within {timeout} s "
                           f"(last error: {last}); its log:\n{self.log()}")

    def stop(self):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)   # the server shuts its kernels down
            try:
                self.proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                pass
        try:  # anything left of this server's process group (a kernel)
            os.killpg(self.proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        self.proc.wait(timeout=10)
        self._log.close()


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
    pw = sync_api.sync_playwright().start()
    try:
        b = pw.chromium.launch(executable_path=str(CHROMIUM), headless=True,
                               args=CHROMIUM_ARGS, timeout=60_000)
    except Exception:
        pw.stop()
        raise
    try:
        yield b
    finally:
        try:
            b.close()
        finally:
            pw.stop()


# Code-cell prompts: "[ ]:" not run, "[*]:" queued or running, "[12]:" done.
_RUN_ALL_DONE = """() => {
    const prompts = [...document.querySelectorAll('.jp-Notebook .jp-CodeCell .jp-InputPrompt')]
        .map(e => e.textContent.trim());
    return prompts.length > 0 && !prompts.some(t => t.includes('*')) && /\\d/.test(prompts[0]);
}"""

_ALL_PROMPTS_EMPTY = """() => [...document.querySelectorAll(
        '.jp-Notebook .jp-CodeCell .jp-InputPrompt')]
    .every(e => !/[\\d*]/.test(e.textContent))"""

# The status bar's kernel item reads "No Kernel | Initializing", then
# "Python 3 (ipykernel) | Connecting", "... | Busy", "... | Idle".
_KERNEL_IDLE = """() => {
    const item = document.querySelector('.jp-StatusBar-TextItem[title^="Change kernel for"]');
    const text = item ? item.textContent : '';
    return !/No Kernel/.test(text) && /\\|\\s*Idle\\s*$/.test(text);
}"""

_IMG_CHANGED = """([cellIndex, before]) => {
    const cell = document.querySelectorAll('.jp-Notebook .jp-Cell')[cellIndex];
    const img = cell && cell.querySelector('.jupyter-widgets .jp-OutputArea-output img');
    return !!img && !!img.src && img.src !== before;
}"""


def _menu(page, menu, item):
    """Click JupyterLab's menu bar entry ``menu``, then its item labelled ``item``."""
    page.locator(".lm-MenuBar-item", has_text=re.compile(rf"^{re.escape(menu)}$")).click()
    page.locator(".lm-Menu-content .lm-Menu-itemLabel",
                 has_text=re.compile(rf"^{re.escape(item)}$")).click()


def _wait_kernel_idle(page, timeout, what):
    try:
        page.wait_for_function(_KERNEL_IDLE, timeout=timeout * 1000, polling=250)
    except sync_api.TimeoutError:
        kernel_item = '.jp-StatusBar-TextItem[title^="Change kernel for"]'
        status = page.locator(kernel_item).all_text_contents()
        dialogs = page.locator(".jp-Dialog").all_text_contents()
        raise AssertionError(f"the kernel was not idle {what} within {timeout} s (status bar: "
                             f"{status}; dialogs: {dialogs}; prompts: {_prompts(page)})") from None


def _prompts(page):
    return page.eval_on_selector_all(".jp-Notebook .jp-CodeCell .jp-InputPrompt",
                                     "els => els.map(e => e.textContent.trim())")


def _errors(page):
    """Texts of error outputs anywhere in the notebook (stderr, tracebacks, widget errors)."""
    return page.evaluate("""() => {
        const found = [];
        for (const el of document.querySelectorAll(
                '.jp-OutputArea-output[data-mime-type="application/vnd.jupyter.stderr"]'))
            found.push('stderr: ' + el.textContent.slice(0, 600));
        for (const el of document.querySelectorAll('.jp-OutputArea-output')) {
            const t = el.textContent;
            if (/Traceback \\(most recent call last\\)|Error displaying widget/.test(t))
                found.push('output: ' + t.slice(0, 600));
        }
        for (const el of document.querySelectorAll('.jupyter-widgets.widget-html'))
            if (/error:/.test(el.textContent)) found.push('widget status: ' + el.textContent);
        return found;
    }""")


def test_widgets_render_and_respond_in_jupyterlab(jupyter_server, browser):
    assert (jupyter_server.root / NOTEBOOK).is_file(), f"notebooks/{NOTEBOOK} does not exist"
    ARTIFACTS.mkdir(exist_ok=True)
    stem = f"jupyterlab_{Path(NOTEBOOK).stem}"
    page = browser.new_page(viewport={"width": 1400, "height": 1000})
    console = []
    page.on("console",
            lambda m: console.append(f"{m.type}: {m.text}") if m.type == "error" else None)
    t0 = time.monotonic()
    step = "open"
    try:
        page.goto(f"{jupyter_server.url}/lab/tree/{NOTEBOOK}?token={jupyter_server.token}",
                  wait_until="domcontentloaded", timeout=PAGE_LOAD * 1000)
        page.locator(".jp-NotebookPanel .jp-Notebook .jp-Cell").first.wait_for(
            state="visible", timeout=PAGE_LOAD * 1000)
        _wait_kernel_idle(page, PAGE_LOAD, "after opening the notebook")
        n_code = page.locator(".jp-Notebook .jp-CodeCell").count()
        assert n_code > 0, f"{NOTEBOOK} shows no code cells"

        # Stored outputs or execution counts would fool the checks below: clear them first.
        step = "clear outputs"
        _menu(page, "Edit", "Clear Outputs of All Cells")
        page.wait_for_function(_ALL_PROMPTS_EMPTY, timeout=PAGE_LOAD * 1000, polling=250)

        step = "run all"
        t_click = time.monotonic()
        _menu(page, "Run", "Run All Cells")
        try:
            page.wait_for_function(_RUN_ALL_DONE, timeout=RUN_ALL * 1000, polling=500)
        except sync_api.TimeoutError:
            raise AssertionError(f"Run All Cells did not finish within {RUN_ALL} s; prompts: "
                                 f"{_prompts(page)}; dialogs: "
                                 f"{page.locator('.jp-Dialog').all_text_contents()}") from None
        _wait_kernel_idle(page, RUN_ALL, "after Run All Cells")
        t_run = time.monotonic() - t_click
        errors = _errors(page)
        assert not errors, "error output after Run All Cells:\n" + "\n".join(errors)
        prompts = _prompts(page)
        not_run = [i for i, p in enumerate(prompts) if not re.search(r"\d", p)]
        assert not not_run, f"code cells {not_run} did not run (prompts {prompts})"

        step = "widgets"
        assert page.locator(".jupyter-widgets").count() > 0, "no ipywidgets rendered"
        sliders = page.locator(".widget-slider")
        assert sliders.count() > 0, "no .widget-slider rendered (is jupyterlab_widgets installed?)"
        slider = sliders.filter(has=page.locator(".widget-label", has_text=re.compile(
            rf"^\s*{re.escape(SLIDER_LABEL)}\s*$")))
        labels = page.locator(".widget-slider .widget-label").all_text_contents()
        assert slider.count() == 1, (f"expected one slider labelled {SLIDER_LABEL!r}, found "
                                     f"{slider.count()}; slider labels: {labels}")
        cell = page.locator(".jp-Notebook .jp-Cell").filter(has=slider)
        cell_index = cell.evaluate(
            "c => [...document.querySelectorAll('.jp-Notebook .jp-Cell')].indexOf(c)")
        img = cell.locator(".jupyter-widgets .jp-OutputArea-output img").first
        img.wait_for(state="visible", timeout=FIGURE_UPDATE * 1000)
        before = img.get_attribute("src")
        assert before and before.startswith("data:image/png"), \
            f"the panel's figure is {before!r:.80}"
        readout = slider.locator(".widget-readout")
        value_before = readout.inner_text()

        step = f"move {SLIDER_LABEL}"
        cell.scroll_into_view_if_needed()
        handle = slider.locator(".noUi-handle").first
        handle.focus()
        handle.press("ArrowLeft")   # one step down (γ: one decade)
        try:
            page.wait_for_function(_IMG_CHANGED, arg=[cell_index, before],
                                   timeout=FIGURE_UPDATE * 1000, polling=250)
        except sync_api.TimeoutError:
            raise AssertionError(f"the figure did not change within {FIGURE_UPDATE} s after moving "
                                 f"{SLIDER_LABEL} from {value_before} to {readout.inner_text()}; "
                                 "status: "
                                 f"{cell.locator('.widget-html').all_text_contents()}") from None
        value_after = readout.inner_text()
        assert value_after != value_before, f"{SLIDER_LABEL} readout stayed at {value_before}"
        _wait_kernel_idle(page, FIGURE_UPDATE, f"after moving {SLIDER_LABEL}")
        errors = _errors(page)
        assert not errors, f"error output after moving {SLIDER_LABEL}:\n" + "\n".join(errors)
        after = img.get_attribute("src")
        assert after != before

        step = "screenshot"
        page.screenshot(path=str(ARTIFACTS / f"{stem}_page.png"))
        # Tall enough for the whole panel (sliders, status line, figure) in one picture.
        height = int(cell.bounding_box()["height"]) + 300
        page.set_viewport_size({"width": 1400, "height": max(1000, min(height, 4000))})
        cell.evaluate("c => c.scrollIntoView({block: 'start'})")
        page.wait_for_timeout(300)   # let JupyterLab lay out after the resize
        cell.screenshot(path=str(ARTIFACTS / f"{stem}.png"))
        print(f"{NOTEBOOK}: Run All {t_run:.1f} s, {sliders.count()} sliders, {SLIDER_LABEL} "
              f"{value_before} → {value_after}, figure changed; "
              f"total {time.monotonic() - t0:.1f} s; "
              f"screenshot {ARTIFACTS / (stem + '.png')}")
    except BaseException:
        try:
            page.screenshot(path=str(ARTIFACTS / f"{stem}_FAILED.png"))
        except Exception as exc:  # the page may be gone
            print(f"(no failure screenshot: {exc})")
        print(f"failed at step {step!r} after {time.monotonic() - t0:.1f} s")
        print("browser console errors:\n" + "\n".join(console[-30:]))
        print("jupyter lab log:\n" + jupyter_server.log()[-20_000:])
        raise
    finally:
        page.close()
