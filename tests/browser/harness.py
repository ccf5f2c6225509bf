"""JupyterLab in headless Chromium, for the real-browser tests and ``benchmarks/latency.py``.

- :class:`JupyterServer`: ``jupyter lab`` (same Python as the tests) on
  127.0.0.1 with a random free port and a token, serving a temporary copy of
  ``notebooks/`` with its runtime files, settings and workspaces in a
  temporary folder; :meth:`JupyterServer.stop` kills its process group.
- :func:`launch_chromium`: Debian's ``/usr/bin/chromium`` through Playwright's
  ``executable_path`` (Playwright never downloads a browser here).
- :data:`INSTRUMENT`: a script run in the page before JupyterLab loads. It
  timestamps (on the browser's wall clock, ms since the epoch) every pointer
  release and click, every figure that arrives in a widget ``img`` (``load``
  and decoded), and every kernel websocket frame with its message type, comm
  method, state keys and binary-buffer size. The test reads these back with
  ``page.evaluate`` and lines them up with the kernel's own timings
  (:func:`frictionlib.widgets.callback_log`, read by :func:`kernel_expression`).
- page helpers: menus, waiting for Run All and an idle kernel, error outputs.
"""

from __future__ import annotations

import ast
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

REPO_ROOT = Path(__file__).resolve().parents[2]
CHROMIUM = Path("/usr/bin/chromium")
ARTIFACTS = REPO_ROOT / "test-artifacts"
#: Flags for a machine without network: no sandbox (root in CI), no GPU, no
#: background traffic (component updates, sync, QUIC, first-run pages).
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                 "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync"]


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
        self.runtime_dir = home / "runtime"
        self.port = _free_port()
        self.token = token_hex(16)
        self.log_path = base / "jupyter-lab.log"
        env = dict(os.environ)
        # The kernel runs as in a student's JupyterLab: inline backend for the notebooks'
        # static figures (CI exports MPLBACKEND=Agg for nbmake; with it those are not shown).
        env.pop("MPLBACKEND", None)
        env.update(JUPYTER_RUNTIME_DIR=str(self.runtime_dir),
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
        # Own process group, so that the kernels die with the server if it must be killed.
        self.proc = subprocess.Popen(cmd, stdout=self._log, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL, env=env, cwd=base,
                                     start_new_session=True)
        self.url = f"http://127.0.0.1:{self.port}"

    def log(self):
        self._log.flush()
        return self.log_path.read_text(encoding="utf-8", errors="replace")

    def api(self, path, method="GET"):
        """JSON answer of the server's REST API at ``path`` (e.g. ``/api/sessions``)."""
        request = urllib.request.Request(f"{self.url}{path}", method=method,
                                         headers={"Authorization": f"token {self.token}"})
        with urllib.request.urlopen(request, timeout=10) as r:
            body = r.read()
        return json.loads(body) if body else None

    def wait_ready(self, timeout):
        deadline = time.monotonic() + timeout
        last = None
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(f"jupyter lab exited with code {self.proc.returncode} before "
                                   f"answering; its log:\n{self.log()}")
            try:
                self.api("/api/status")
                return
            except (urllib.error.URLError, OSError) as exc:
                last = exc
            time.sleep(0.25)
        raise RuntimeError(f"jupyter lab did not answer on {self.url} within {timeout} s "
                           f"(last error: {last}); its log:\n{self.log()}")

    def kernel_id(self, notebook):
        """Id of the kernel of the session of ``notebook`` (a file name under the root)."""
        for session in self.api("/api/sessions"):
            if Path(session.get("path", "")).name == notebook and session.get("kernel"):
                return session["kernel"]["id"]
        raise LookupError(f"no kernel session for {notebook}")

    def shutdown_kernel(self, notebook):
        """Stop the kernel of ``notebook`` (frees its memory before the next notebook)."""
        try:
            self.api(f"/api/kernels/{self.kernel_id(notebook)}", method="DELETE")
        except (LookupError, urllib.error.URLError, OSError):
            pass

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


def kernel_expression(server, notebook, expression, timeout=30):
    """Evaluate ``expression`` in the kernel of ``notebook``; returns its ``repr`` literal.

    A second client on the kernel (as ``jupyter console --existing`` would be),
    through its connection file; ``silent`` execution with a user expression,
    so the notebook's prompts and outputs do not change.
    """
    from jupyter_client import BlockingKernelClient

    client = BlockingKernelClient(
        connection_file=str(server.runtime_dir / f"kernel-{server.kernel_id(notebook)}.json"))
    client.load_connection_file()
    client.start_channels()
    try:
        client.wait_for_ready(timeout=timeout)
        msg_id = client.execute("", silent=True, user_expressions={"x": expression})
        while True:
            reply = client.get_shell_msg(timeout=timeout)
            if reply["parent_header"].get("msg_id") == msg_id:
                break
        result = reply["content"]["user_expressions"]["x"]
        if result.get("status") != "ok":
            raise RuntimeError(f"{expression!r} failed in the kernel: {result}")
        return ast.literal_eval(result["data"]["text/plain"])
    finally:
        client.stop_channels()


def launch_chromium(sync_api):
    """(playwright, browser): Debian's Chromium, headless, driven by Playwright."""
    pw = sync_api.sync_playwright().start()
    try:
        return pw, pw.chromium.launch(executable_path=str(CHROMIUM), headless=True,
                                      args=CHROMIUM_ARGS, timeout=60_000)
    except Exception:
        pw.stop()
        raise


#: Runs in the page before JupyterLab: timestamps of input, figures and websocket frames.
INSTRUMENT = r"""
(() => {
  const L = window.__latency = {input: [], images: [], frames: []};
  const now = () => performance.timeOrigin + performance.now();
  const cellOf = el => {
    const cell = el.closest('.jp-Cell');
    return cell ? [...document.querySelectorAll('.jp-Notebook .jp-Cell')].indexOf(cell) : -1;
  };
  for (const type of ['pointerdown', 'pointerup', 'click'])
    window.addEventListener(type, () => L.input.push({t: now(), kind: type}), true);
  // Figures: a widget Image's <img> gets a new blob URL per update; 'load' does not bubble,
  // so listen in the capture phase; decode() resolves when it can be painted.
  document.addEventListener('load', e => {
    const el = e.target;
    if (!(el instanceof HTMLImageElement) || !el.classList.contains('widget-image')) return;
    const rec = {t_load: now(), t_decoded: null, cell: cellOf(el), src: el.src};
    L.images.push(rec);
    el.decode().then(() => { rec.t_decoded = now(); },
                     () => { rec.t_decoded = rec.t_load; });
  }, true);
  // Kernel websocket frames: protocol v1.kernel.websocket.jupyter.org (binary, offsets
  // table) or JSON text.
  const decoder = new TextDecoder('utf-8');
  const describe = data => {
    try {
      if (typeof data === 'string') {
        const m = JSON.parse(data);
        return {bytes: data.length, channel: m.channel, type: m.header.msg_type,
                state: m.content && m.content.execution_state,
                method: m.content && m.content.data && m.content.data.method,
                keys: Object.keys((m.content && m.content.data && m.content.data.state) || {}),
                buffer_bytes: 0};
      }
      const view = new DataView(data);
      const n = Number(view.getBigUint64(0, true));
      const off = [];
      for (let i = 0; i < n; i++) off.push(Number(view.getBigUint64(8 * (i + 1), true)));
      const part = i => decoder.decode(data.slice(off[i], off[i + 1]));
      const header = JSON.parse(part(1)), content = JSON.parse(part(4));
      let buffer_bytes = 0;
      for (let i = 5; i < off.length - 1; i++) buffer_bytes += off[i + 1] - off[i];
      const d = content.data || {};
      return {bytes: data.byteLength, channel: part(0), type: header.msg_type,
              state: content.execution_state, method: d.method,
              keys: Object.keys(d.state || {}), buffer_bytes};
    } catch (err) {
      return {bytes: data.byteLength || data.length || 0, type: 'unparsed'};
    }
  };
  const Native = window.WebSocket;
  class Instrumented extends Native {
    constructor(...args) {
      super(...args);
      if (!/\/api\/kernels\//.test(String(args[0]))) return;
      this.addEventListener('message',
        e => L.frames.push({t: now(), dir: 'in', ...describe(e.data)}));
    }
    send(data) {
      if (/\/api\/kernels\//.test(this.url))
        L.frames.push({t: now(), dir: 'out', ...describe(data)});
      return super.send(data);
    }
  }
  window.WebSocket = Instrumented;
})();
"""

# Code-cell prompts: "[ ]:" not run, "[*]:" queued or running, "[12]:" done.
RUN_ALL_DONE = """() => {
    const prompts = [...document.querySelectorAll('.jp-Notebook .jp-CodeCell .jp-InputPrompt')]
        .map(e => e.textContent.trim());
    return prompts.length > 0 && !prompts.some(t => t.includes('*')) && /\\d/.test(prompts[0]);
}"""

ALL_PROMPTS_EMPTY = """() => [...document.querySelectorAll(
        '.jp-Notebook .jp-CodeCell .jp-InputPrompt')]
    .every(e => !/[\\d*]/.test(e.textContent))"""

# The status bar's kernel item reads "No Kernel | Initializing", then
# "Python 3 (ipykernel) | Connecting", "... | Busy", "... | Idle".
KERNEL_IDLE = """() => {
    const item = document.querySelector('.jp-StatusBar-TextItem[title^="Change kernel for"]');
    const text = item ? item.textContent : '';
    return !/No Kernel/.test(text) && /\\|\\s*Idle\\s*$/.test(text);
}"""

#: Every output area that holds a panel: a widget figure and a slider or a choice.
FIND_PANELS = """() => {
    const cells = [...document.querySelectorAll('.jp-Notebook .jp-Cell')];
    const found = [];
    cells.forEach((cell, index) => {
        const img = cell.querySelector('.jp-OutputArea-output img.widget-image');
        const controls = cell.querySelectorAll('.widget-slider, .widget-toggle-buttons');
        if (!img || !controls.length) return;
        const title = cell.querySelector('.widget-html b');
        found.push({cell: index, title: title ? title.textContent.trim() : '',
                    controls: [...controls].map(c => {
                        const label = c.querySelector('.widget-label');
                        return label ? label.textContent.trim() : '';
                    })});
    });
    return found;
}"""


def menu(page, name, item):
    """Click JupyterLab's menu bar entry ``name``, then its item labelled ``item``."""
    page.locator(".lm-MenuBar-item", has_text=re.compile(rf"^{re.escape(name)}$")).click()
    page.locator(".lm-Menu-content .lm-Menu-itemLabel",
                 has_text=re.compile(rf"^{re.escape(item)}$")).click()


def prompts(page):
    return page.eval_on_selector_all(".jp-Notebook .jp-CodeCell .jp-InputPrompt",
                                     "els => els.map(e => e.textContent.trim())")


def wait_kernel_idle(page, sync_api, timeout, what):
    try:
        page.wait_for_function(KERNEL_IDLE, timeout=timeout * 1000, polling=250)
    except sync_api.TimeoutError:
        kernel_item = '.jp-StatusBar-TextItem[title^="Change kernel for"]'
        status = page.locator(kernel_item).all_text_contents()
        dialogs = page.locator(".jp-Dialog").all_text_contents()
        raise AssertionError(f"the kernel was not idle {what} within {timeout} s (status bar: "
                             f"{status}; dialogs: {dialogs}; prompts: {prompts(page)})") from None


def errors(page):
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


def load_average():
    """The 1, 5 and 15 min load averages (None where the platform has none)."""
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except (AttributeError, OSError):
        return None


#: Every figure and output box of the page that a reader cannot see whole at its own size:
#: a figure (a PNG output or a panel's widget image) shown narrower than its pixels (shrunk:
#: its text gets smaller than designed) or wider (enlarged: blurred), and a box that scrolls
#: sideways. ``root`` is the CSS selector of the part of the page to check.
FIGURES_UNFIT = """root => {
    const found = [];
    const where = el => {
        const cell = el.closest('.jp-Cell');
        if (!cell) return 'page';
        const index = [...document.querySelectorAll('.jp-Notebook .jp-Cell')].indexOf(cell);
        const line = cell.querySelector('.jp-InputArea-editor .cm-line');
        return `cell ${index} (${line ? line.textContent.trim().slice(0, 50) : ''})`;
    };
    for (const scope of document.querySelectorAll(root)) {
        for (const img of scope.querySelectorAll('img')) {
            if (!img.naturalWidth || img.offsetParent === null) continue;
            const shown = img.getBoundingClientRect().width;
            const say = how => `${where(img)}: a ${img.naturalWidth} px figure shown ` +
                               `${shown.toFixed(0)} px wide (${how})`;
            if (shown < img.naturalWidth - 1) found.push(say('shrunk'));
            else if (shown > img.naturalWidth + 1) found.push(say('enlarged'));
        }
        for (const el of [scope, ...scope.querySelectorAll('*')]) {
            const style = getComputedStyle(el);
            if (!['auto', 'scroll'].includes(style.overflowX) || el.offsetParent === null) continue;
            if (el.scrollWidth > el.clientWidth + 1)
                found.push(`${where(el)}: a box ${el.clientWidth} px wide scrolls sideways to ` +
                           `${el.scrollWidth} px (${el.className || el.tagName})`);
        }
    }
    return found;
}"""


def figures_unfit(page, root=".jp-Notebook .jp-OutputArea"):
    """Sentences for every figure shrunk or enlarged and every box that scrolls sideways
    (see :data:`FIGURES_UNFIT`); empty when a reader sees every output whole."""
    return page.evaluate(FIGURES_UNFIT, root)
