"""JupyterLab in headless Chromium, driven by Selenium: what the browser test and the latency
benchmark (``benchmarks/browser.py``) share.

Facts this relies on (../shared/BROWSER.md): Debian's ``chromium`` and ``chromium-driver`` give
``/usr/bin/chromium`` and a matching ``/usr/bin/chromedriver``; naming the driver in the Service
keeps Selenium Manager from downloading anything. JupyterLab 4 draws only the cells near the
viewport unless the notebook's windowing mode is "none"; its first load asks about news unless
news is off. ipympl figures are ``<canvas>`` elements; a slider is a ``.widget-slider`` whose
handle moves one step per arrow key.

Nothing here touches the repository's notebooks or the user's Jupyter settings: the server runs on
a copy, with its own settings, workspaces, runtime, config and data folders.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"


def missing() -> str | None:
    """Why the browser test cannot run here (None: it can)."""
    problems = [f"{path} not found" for path in (CHROMIUM, CHROMEDRIVER) if not Path(path).is_file()]
    try:
        import selenium  # noqa: F401
    except ImportError:
        problems.append("the Python package selenium is not installed")
    if not problems:
        return None
    return "; ".join(problems) + " (`make browser` installs Chromium; `make test` installs selenium)"


# -- the server ------------------------------------------------------------------------------------

# Settings the test's JupyterLab starts with: every cell in the DOM, no news or update questions.
LAB_SETTINGS = {
    "@jupyterlab/notebook-extension/tracker.jupyterlab-settings": {"windowingMode": "none"},
    "@jupyterlab/apputils-extension/notification.jupyterlab-settings": {
        "fetchNews": "false",
        "checkForUpdates": False,
    },
}


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _end_with_the_test_run():
    """In the server's process, before it starts: on Linux, ask the kernel to SIGTERM it when the
    process that started it dies, however that dies (a time limit's exit, SIGKILL, a closed
    terminal). The server is in a session of its own, so nothing else would stop it, and SIGTERM
    makes it shut its kernels down too."""
    import ctypes

    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)  # 1: PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass  # not Linux: __exit__ still stops it after a normal end


class Lab:
    """A JupyterLab server on a free localhost port, serving a temporary copy of some notebooks.

    ``with Lab(folder_or_paths) as lab:`` copies the notebooks into a temporary root (so nothing
    autosaves into the repository), starts the server and waits until it answers; on exit it
    shuts the server and its kernels down and removes the folder. ``lab.url(name)`` is the
    address of a copied notebook.
    """

    def __init__(self, notebooks, *, env=None, startup_timeout=60.0):
        # A folder (copied whole, as the chapters may read files next to them) or a list of files.
        self.notebooks = Path(notebooks) if isinstance(notebooks, (str, Path)) else [Path(p) for p in notebooks]
        self.extra_env = dict(env or {})
        self.startup_timeout = startup_timeout
        self.process = None
        self.tmp = None
        self.port = None

    def __enter__(self):
        self.tmp = Path(tempfile.mkdtemp(prefix="rlbook-lab-"))
        self.root = self.tmp / "root"
        if isinstance(self.notebooks, Path):
            shutil.copytree(self.notebooks, self.root, ignore=shutil.ignore_patterns(".ipynb_checkpoints"))
        else:
            self.root.mkdir()
            for path in self.notebooks:
                shutil.copy2(path, self.root / path.name)
        settings = self.tmp / "settings"
        for name, value in LAB_SETTINGS.items():
            target = settings / name
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_text(json.dumps(value))
        for sub in ("workspaces", "runtime", "config", "data"):
            (self.tmp / sub).mkdir()
        self.port = free_port()
        env = dict(os.environ)
        env.pop("MPLBACKEND", None)  # as `make lab`: the kernels choose their own backend
        env.update(
            JUPYTER_CONFIG_DIR=str(self.tmp / "config"),
            JUPYTER_DATA_DIR=str(self.tmp / "data"),
            JUPYTER_RUNTIME_DIR=str(self.tmp / "runtime"),
            JUPYTERLAB_SETTINGS_DIR=str(settings),
            JUPYTERLAB_WORKSPACES_DIR=str(self.tmp / "workspaces"),
            RLBOOK_PROGRESS="0",
        )
        env.update(self.extra_env)
        command = [
            sys.executable,
            "-m",
            "jupyterlab",
            "--no-browser",
            "--ServerApp.ip=127.0.0.1",
            f"--ServerApp.port={self.port}",
            "--ServerApp.port_retries=0",
            "--IdentityProvider.token=",
            "--ServerApp.password=",
            f"--ServerApp.root_dir={self.root}",
            f"--LabApp.user_settings_dir={settings}",
            f"--LabApp.workspaces_dir={self.tmp / 'workspaces'}",
            "--LabApp.news_url=",
        ]
        if hasattr(os, "geteuid") and os.geteuid() == 0:
            command.append("--allow-root")
        self.log = open(self.tmp / "server.log", "w")  # noqa: SIM115 - closed in __exit__
        self.process = subprocess.Popen(
            command,
            cwd=self.root,
            env=env,
            stdin=subprocess.DEVNULL,
            stdout=self.log,
            stderr=subprocess.STDOUT,
            start_new_session=True,
            preexec_fn=_end_with_the_test_run if sys.platform.startswith("linux") else None,
        )
        try:
            self._wait_until_up()
        except BaseException:
            self.__exit__(None, None, None)
            raise
        return self

    def _wait_until_up(self):
        deadline = time.monotonic() + self.startup_timeout
        while time.monotonic() < deadline:
            if self.process.poll() is not None:
                raise RuntimeError(f"JupyterLab exited with {self.process.returncode}:\n{self.server_log()}")
            try:
                with urllib.request.urlopen(f"{self.base}/api/status", timeout=2) as response:
                    if response.status == 200:
                        return
            except OSError:
                pass
            time.sleep(0.2)
        raise RuntimeError(f"JupyterLab did not answer within {self.startup_timeout:.0f} s:\n{self.server_log()}")

    @property
    def base(self) -> str:
        return f"http://127.0.0.1:{self.port}"

    def url(self, name: str) -> str:
        return f"{self.base}/lab/tree/{name}"

    def kernel_state(self, name: str) -> str | None:
        """The server's view of the kernel of notebook ``name``: "idle", "busy", "starting"... or None."""
        with urllib.request.urlopen(f"{self.base}/api/sessions", timeout=5) as response:
            sessions = json.load(response)
        for session in sessions:
            if Path(session.get("path", "")).name == name and session.get("kernel"):
                return session["kernel"].get("execution_state")
        return None

    def server_log(self) -> str:
        try:
            self.log.flush()
            return (self.tmp / "server.log").read_text()[-4000:]
        except (OSError, ValueError):
            return ""

    def __exit__(self, *exc):
        process = self.process
        if process is not None and process.poll() is None:
            # SIGTERM is a clean stop for Jupyter Server: it shuts its kernels down before exiting.
            for sig, wait in ((signal.SIGTERM, 15), (signal.SIGKILL, 5)):
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(process.pid, sig)
                try:
                    process.wait(wait)
                    break
                except subprocess.TimeoutExpired:
                    continue
        # The kernels run in the server's process group; end any left behind (ours only).
        if process is not None:
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(process.pid, signal.SIGKILL)
        if getattr(self, "log", None):
            self.log.close()
        if self.tmp is not None:
            shutil.rmtree(self.tmp, ignore_errors=True)
        return False


# -- the browser -----------------------------------------------------------------------------------


def chromium(width=1600, height=1200):
    """Headless Chromium under Selenium, with the Debian binary and driver (nothing downloaded)."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for arg in ("--headless=new", f"--window-size={width},{height}", "--disable-dev-shm-usage", "--disable-gpu"):
        options.add_argument(arg)
    if hasattr(os, "geteuid") and os.geteuid() == 0:
        options.add_argument("--no-sandbox")  # Chromium's sandbox refuses to run as root
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(executable_path=CHROMEDRIVER), options=options)
    driver.set_script_timeout(30)
    return driver


# -- the page --------------------------------------------------------------------------------------

# Pixels of a canvas: its size, a hash of every third byte, and whether it holds more than one colour.
CANVAS_JS = """
window.__rlbookCanvas = window.__rlbookCanvas || function (canvas) {
    const w = canvas.width, h = canvas.height;
    if (!w || !h) return {width: w, height: h, hash: 0, colours: 0};
    const data = canvas.getContext('2d').getImageData(0, 0, w, h).data;
    let hash = 0;
    for (let i = 0; i < data.length; i += 3) hash = (hash * 31 + data[i]) | 0;
    const seen = new Set();
    for (let i = 0; i < data.length && seen.size < 3; i += 4 * 7)
        seen.add((data[i] << 24) | (data[i + 1] << 16) | (data[i + 2] << 8) | data[i + 3]);
    return {width: w, height: h, hash: hash, colours: seen.size};
};
"""

# What a notebook shows: prompts still running, the kernel's state, and every output.
STATE_JS = """
const panel = document.querySelector('.jp-NotebookPanel:not(.lm-mod-hidden)');
if (!panel) return null;
const indicator = panel.querySelector('.jp-Notebook-ExecutionIndicator');
const status = [...document.querySelectorAll('.jp-StatusBar-TextItem')].map(e => e.textContent).join(' | ');
return {
    running: [...panel.querySelectorAll('.jp-InputPrompt')].filter(p => p.textContent.includes('[*]')).length,
    indicator: indicator ? indicator.getAttribute('data-status') : null,
    status: status,
    cells: panel.querySelectorAll('.jp-Cell').length,
};
"""

OUTPUTS_JS = """
const panel = document.querySelector('.jp-NotebookPanel:not(.lm-mod-hidden)');
const out = [];
for (const cell of panel.querySelectorAll('.jp-Cell')) {
    const index = Number(cell.getAttribute('data-windowed-list-index'));
    for (const o of cell.querySelectorAll('.jp-OutputArea-output')) {
        const img = o.querySelector('img');
        out.push({
            cell: index,
            mime: o.getAttribute('data-mime-type') || '',
            text: o.innerText.slice(0, 2000),
            img: img ? [img.naturalWidth, img.naturalHeight] : null,
            canvases: o.querySelectorAll('canvas').length,
            sliders: o.querySelectorAll('.widget-slider').length,
        });
    }
}
return out;
"""


def wait_for(condition, timeout, interval=0.25, message="condition"):
    """Poll ``condition()`` until it returns something true; return it, or raise TimeoutError."""
    deadline = time.monotonic() + timeout
    while True:
        value = condition()
        if value:
            return value
        if time.monotonic() > deadline:
            raise TimeoutError(f"timed out after {timeout:.0f} s waiting for {message}")
        time.sleep(interval)


def notebook_state(driver):
    return driver.execute_script(STATE_JS)


def outputs(driver):
    """Every output element of the open notebook: its cell index, mime type, text and content."""
    return driver.execute_script(OUTPUTS_JS)


def open_notebook(driver, lab, name, timeout=90):
    """Open a notebook in a fresh tab (an empty workspace), and wait until all its cells are drawn
    and its kernel is idle (the toolbar's indicator says "idle" before the kernel is even started,
    so the server is asked too)."""
    cells = len(json.loads((lab.root / name).read_text())["cells"])
    previous = driver.current_window_handle if driver.window_handles else None
    driver.switch_to.new_window("tab")
    if previous is not None:
        current = driver.current_window_handle
        driver.switch_to.window(previous)
        driver.close()
        driver.switch_to.window(current)
    driver.get(lab.url(name) + "?reset")

    def ready():
        state = notebook_state(driver)
        if not (state and state["cells"] == cells and state["indicator"] == "idle"):
            return False
        return lab.kernel_state(name) == "idle"

    wait_for(ready, timeout, message=f"{name} to open with an idle kernel")
    driver.execute_script(CANVAS_JS)


def run_all(driver, timeout=900, settle=2.0):
    """Run every cell (the Run menu's "Run All Cells"), and wait until none is queued or running and
    the kernel has stayed idle for ``settle`` seconds. Returns the seconds the run took."""
    start = time.monotonic()
    menu_command(driver, "Run", "runmenu:run-all")
    return _wait_until_done(driver, start, timeout, settle)


def _wait_until_done(driver, start, timeout, settle):
    # A sign that the run began; a very short run may end before it is seen, and a run that never
    # began shows as cells that did not run, so this wait is not fatal.
    with contextlib.suppress(TimeoutError):
        wait_for(
            lambda: (s := notebook_state(driver)) and (s["running"] or s["indicator"] == "busy"),
            5,
            0.05,
            message="the cells to start running",
        )
    idle_since = None
    deadline = start + timeout
    while True:
        state = notebook_state(driver)
        if state["running"] == 0 and state["indicator"] == "idle":
            idle_since = idle_since or time.monotonic()
            if time.monotonic() - idle_since >= settle:
                return idle_since - start
        else:
            idle_since = None
        if time.monotonic() > deadline:
            raise TimeoutError(f"the notebook was still running after {timeout:.0f} s ({state})")
        time.sleep(0.25)


def menu_command(driver, menu, command, timeout=10):
    """Click menu bar item ``menu``, then its item with ``data-command`` = ``command``."""
    from selenium.webdriver.common.by import By

    items = [e for e in driver.find_elements(By.CSS_SELECTOR, ".lm-MenuBar-item") if e.text.strip() == menu]
    if not items:
        raise RuntimeError(f"no {menu} menu in the menu bar")
    items[0].click()
    entry = wait_for(
        lambda: driver.find_elements(By.CSS_SELECTOR, f'.lm-Menu-item[data-command="{command}"]'),
        timeout,
        message=f"the {command} menu item",
    )
    entry[0].click()


def save_notebook(driver, lab, name, timeout=30) -> dict:
    """Save the open notebook (File > Save) into the server's temporary copy and return its JSON:
    the exact record of what ran (an error output is an ``"output_type": "error"``; on the page
    JupyterLab draws errors and stderr alike, as ``application/vnd.jupyter.stderr``)."""
    path = lab.root / name
    before = path.stat().st_mtime_ns
    menu_command(driver, "File", "docmanager:save")

    def saved():
        if path.stat().st_mtime_ns == before:
            return None
        try:
            return json.loads(path.read_text())
        except ValueError:  # caught mid-write
            return None

    return wait_for(saved, timeout, message=f"{name} to be saved")


def shut_down_kernels(driver):
    """End every kernel session of the server, from the page (which holds the XSRF cookie)."""
    driver.execute_async_script(
        """
        const done = arguments[arguments.length - 1];
        const m = document.cookie.match(/_xsrf=([^;]*)/);
        const headers = m ? {'X-XSRFToken': decodeURIComponent(m[1])} : {};
        fetch('/api/sessions').then(r => r.json()).then(async sessions => {
            for (const s of sessions) await fetch('/api/sessions/' + s.id, {method: 'DELETE', headers});
            done(sessions.length);
        }).catch(e => done(String(e)));
        """
    )


# The controls a panel may have: sliders (moved with the arrow keys on their handle) and
# dropdowns (a <select>, moved with the arrow keys too).
CONTROLS = ".widget-slider, .widget-dropdown"


def panels(driver):
    """The live panels of the open notebook: every output area holding a canvas and a control."""
    from selenium.webdriver.common.by import By

    found = []
    for output in driver.find_elements(By.CSS_SELECTOR, ".jp-NotebookPanel:not(.lm-mod-hidden) .jp-OutputArea-output"):
        if output.find_elements(By.CSS_SELECTOR, CONTROLS) and output.find_elements(By.TAG_NAME, "canvas"):
            found.append(output)
    return found


def main_canvas(panel):
    """The panel's figure: its largest canvas (ipympl stacks a transparent one on top for the rubber band)."""
    from selenium.webdriver.common.by import By

    canvases = panel.find_elements(By.TAG_NAME, "canvas")
    return max(canvases, key=lambda c: int(c.get_attribute("width") or 0) * int(c.get_attribute("height") or 0))


def canvas_pixels(driver, canvas) -> dict:
    return driver.execute_script("return window.__rlbookCanvas(arguments[0]);", canvas)


def panel_text(panel) -> str:
    """The printed values of a panel: the text of its HTML lines (the title and the status line).
    Not the sliders' readouts: those change in the browser, before the kernel has done anything."""
    from selenium.webdriver.common.by import By

    return "\n".join(e.get_attribute("innerText") for e in panel.find_elements(By.CSS_SELECTOR, ".widget-html"))


def sliders(panel):
    """(label, handle, readout) of every slider of a panel, in order."""
    return [(c.label, c.target, c.readout) for c in controls(panel) if c.kind == "slider"]


class Control:
    """A control of a panel: ``kind`` ("slider" or "dropdown"), ``label``, ``target`` (the element
    that takes the keys: a slider's handle, a dropdown's <select>), ``readout`` (a slider's
    readout element) and ``value()`` (what the browser shows as its value)."""

    def __init__(self, kind, label, target, readout=None):
        self.kind, self.label, self.target, self.readout = kind, label, target, readout

    def value(self):
        if self.kind == "slider":
            return self.readout.text if self.readout is not None else None
        return self.target.get_property("value") if self.target is not None else None

    def move(self, driver, forward=True):
        """Move it one step, as a student does: a slider by the arrow key on its focused handle, a
        dropdown by choosing the next option (the previous one with ``forward=False``). Chromium
        opens a focused <select>'s list on an arrow key instead of stepping, so it is chosen."""
        from selenium.webdriver.common.keys import Keys
        from selenium.webdriver.support.select import Select

        if self.kind == "slider":
            press(driver, self.target, Keys.ARROW_RIGHT if forward else Keys.ARROW_LEFT)
            return
        driver.execute_script("arguments[0].scrollIntoView({block: 'center'});", self.target)
        select = Select(self.target)
        index = [o.get_property("selected") for o in select.options].index(True) + (1 if forward else -1)
        if 0 <= index < len(select.options):
            select.select_by_index(index)


def controls(panel):
    """Every slider and dropdown of a panel, in order."""
    from selenium.webdriver.common.by import By

    found = []
    for element in panel.find_elements(By.CSS_SELECTOR, CONTROLS):
        label = element.find_elements(By.CSS_SELECTOR, ".widget-label")
        label = label[0].text.strip() if label else "?"
        if "widget-slider" in (element.get_attribute("class") or ""):
            handle = element.find_elements(By.CSS_SELECTOR, ".noUi-handle")
            readout = element.find_elements(By.CSS_SELECTOR, ".widget-readout")
            found.append(Control("slider", label, handle[0] if handle else None, readout[0] if readout else None))
        else:
            select = element.find_elements(By.TAG_NAME, "select")
            found.append(Control("dropdown", label, select[0] if select else None))
    return found


def press(driver, element, key):
    """Focus ``element`` and press ``key`` on it, as a student does with the keyboard."""
    from selenium.webdriver.common.action_chains import ActionChains

    # No click (ActionChains.send_keys_to_element clicks first): a click on a slider may move it.
    driver.execute_script("arguments[0].scrollIntoView({block: 'center'}); arguments[0].focus();", element)
    ActionChains(driver).send_keys(key).perform()


# -- which cells a notebook's panels need ------------------------------------------------------------

WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"


def _python(source: str) -> str:
    """A cell's source as plain Python (IPython magics turned into calls)."""
    from IPython.core.inputtransformer2 import TransformerManager

    return TransformerManager().transform_cell(source)


def _names(tree):
    """(names a cell defines at top level, names it needs from earlier cells) of a parsed cell.

    A name the cell binds itself (x = ..., import x, def x, for x in ...) is not needed from
    earlier; one it changes (x.attr = ..., x[i] = ..., x += ...) is both defined and needed."""
    import ast

    defined, bound, used = set(), set(), set()

    def target(node):
        changed = isinstance(node, (ast.Attribute, ast.Subscript))
        while isinstance(node, (ast.Attribute, ast.Subscript, ast.Starred)):
            node = node.value
        if isinstance(node, ast.Name):
            defined.add(node.id)
            (used if changed else bound).add(node.id)
        elif isinstance(node, (ast.Tuple, ast.List)):
            for element in node.elts:
                target(element)

    def top(statements):
        for node in statements:
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                defined.add(node.name)
                bound.add(node.name)
                continue  # its body is a scope of its own
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                for alias in node.names:
                    defined.add((alias.asname or alias.name).split(".")[0])
                    bound.add((alias.asname or alias.name).split(".")[0])
            elif isinstance(node, ast.AugAssign):
                target(node.target)
                if isinstance(node.target, ast.Name):
                    used.add(node.target.id)
            elif isinstance(node, (ast.Assign, ast.AnnAssign)):
                for t in node.targets if isinstance(node, ast.Assign) else [node.target]:
                    target(t)
            elif isinstance(node, (ast.For, ast.AsyncFor)):
                target(node.target)
            elif isinstance(node, (ast.With, ast.AsyncWith)):
                for item in node.items:
                    if item.optional_vars is not None:
                        target(item.optional_vars)
            for field in ("body", "orelse", "finalbody"):  # if/for/while/with/try blocks
                top(getattr(node, field, None) or [])
            for handler in getattr(node, "handlers", None) or []:
                top(handler.body)

    top(tree.body)
    for node in ast.walk(tree):
        if isinstance(node, ast.NamedExpr):
            target(node.target)
        elif isinstance(node, ast.Name) and isinstance(node.ctx, ast.Load) and node.id not in bound:
            used.add(node.id)
    return defined, used


def panel_cells(notebook) -> list[int]:
    """The code cells that display a widget (in the notebook as stored)."""
    return [
        i
        for i, cell in enumerate(notebook["cells"])
        if cell["cell_type"] == "code"
        and any(WIDGET_VIEW in output.get("data", {}) for output in cell.get("outputs", []))
    ]


def needed_cells(notebook) -> list[int]:
    """The code cells the panels need: the first code cell (the set-up), every cell that displays a
    widget, and, transitively, the last cell before each that defines a name it reads. A cell that
    cannot be parsed is kept whole (it may define anything); a heavy experiment no panel reads is
    left out (nbval runs it)."""
    import ast

    code = [i for i, cell in enumerate(notebook["cells"]) if cell["cell_type"] == "code"]
    names = {}
    for i in code:
        try:
            names[i] = _names(ast.parse(_python("".join(notebook["cells"][i]["source"]))))
        except SyntaxError:
            names[i] = None
    wanted = set(panel_cells(notebook)) | set(code[:1])
    todo = sorted(wanted)
    while todo:
        cell = todo.pop()
        if names[cell] is None:
            continue
        for name in names[cell][1]:
            for earlier in reversed([i for i in code if i < cell]):
                if names[earlier] is None or name in names[earlier][0]:
                    if earlier not in wanted:
                        wanted.add(earlier)
                        todo.append(earlier)
                    if names[earlier] is not None:
                        break
    return sorted(wanted)


def stored_unrun(notebook) -> list[int]:
    """Code cells (with code) the stored notebook never ran: a chapter not yet executed."""
    return [
        i
        for i, cell in enumerate(notebook["cells"])
        if cell["cell_type"] == "code" and cell.get("execution_count") is None and "".join(cell["source"]).strip()
    ]


def run_for_panels(driver, notebook):
    """Run what the panels need (``needed_cells``), or every cell when the stored notebook has
    cells never run (its panels cannot be found from its outputs). Returns ("all" or the cells
    run, seconds)."""
    if stored_unrun(notebook):
        return "all", run_all(driver)
    cells = needed_cells(notebook)
    return cells, run_cells(driver, cells)


def run_cells(driver, indices, timeout=600, settle=2.0):
    """Run the given cells, in order, as a student does: click a cell, press Ctrl+Enter. Waits as
    ``run_all`` does; returns the seconds the run took."""
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys

    start = time.monotonic()
    for index in indices:
        cell = driver.find_element(
            By.CSS_SELECTOR,
            f'.jp-NotebookPanel:not(.lm-mod-hidden) .jp-Cell[data-windowed-list-index="{index}"]',
        )
        prompt = cell.find_element(By.CSS_SELECTOR, ".jp-InputArea-prompt")
        driver.execute_script("arguments[0].scrollIntoView({block: 'center'});", prompt)
        prompt.click()  # selects the cell, in command mode
        ActionChains(driver).key_down(Keys.CONTROL).send_keys(Keys.ENTER).key_up(Keys.CONTROL).perform()
    return _wait_until_done(driver, start, timeout, settle)


# -- widget forms (the Simulator's test): buttons, labelled inputs and dropdowns --------------------


def button(root, text):
    """The widget button whose label is ``text`` (ipywidgets draws a <button> with its description)."""
    from selenium.webdriver.common.by import By

    found = [b for b in root.find_elements(By.CSS_SELECTOR, "button.jupyter-button") if b.text.strip() == text]
    if not found:
        raise RuntimeError(f"no button {text!r}")
    return found[0]


def click(driver, element):
    """Scroll an element into view and click it, as a student does."""
    driver.execute_script("arguments[0].scrollIntoView({block: 'center'});", element)
    element.click()


def labelled(root, label, tag="input"):
    """The <input> (or <select>) of the widget whose description label is ``label``."""
    from selenium.webdriver.common.by import By

    xpath = (
        f".//div[contains(@class, 'widget-inline-hbox')][./label[normalize-space()='{label}']]//{tag}"
        f" | .//div[contains(@class, 'widget-inline-hbox')][.//label[normalize-space()='{label}']]//{tag}"
    )
    found = root.find_elements(By.XPATH, xpath)
    if not found:
        raise RuntimeError(f"no {tag} labelled {label!r}")
    return found[0]


def type_into(driver, element, text):
    """Replace an input's text and commit it (Enter), as a student types a number."""
    from selenium.webdriver.common.keys import Keys

    driver.execute_script("arguments[0].scrollIntoView({block: 'center'});", element)
    element.click()
    element.send_keys(Keys.CONTROL, "a")
    element.send_keys(str(text), Keys.ENTER)


def choose(root, label, option):
    """Pick the option shown as ``option`` in the dropdown labelled ``label``."""
    from selenium.webdriver.support.ui import Select

    Select(labelled(root, label, "select")).select_by_visible_text(option)
