"""The chapters in a real browser: JupyterLab 4 in headless Chromium, driven by Selenium.

What a student sees, checked on a temporary copy of ``chapters/`` served by a JupyterLab of the
test's own (free port, no token, its own settings, windowing off, news off):

1. **Before running**, each chapter shows a picture for every live panel it stored, not
   ``VBox(children=...`` (a fresh clone's notebooks are untrusted, so JupyterLab renders the
   PNG of the panel's bundle, not the widget). A small notebook executed here by nbconvert pins
   the same for the framework itself, and, trusted, that the restored widget draws its canvas.
2. **Running** finishes with no error: no ``error`` output in the notebook as saved (the exact
   record; on the page JupyterLab draws errors and stderr alike), every cell run did run, no
   traceback printed to stderr, and no "Error displaying widget", "model not found" or
   "Loading widget...". Other stderr (numba or tqdm warnings, progress bars) is allowed: it is
   what a student sees too, and nbval leaves it out for the same reason. What runs is the cells
   the panels need, clicked and run with Ctrl+Enter, as nbval already runs every heavy
   experiment; the Run menu's "Run All Cells" with ``RLBOOK_BROWSER_RUN=all``, and for a notebook
   stored with cells never run (its panels cannot be found from its outputs).
3. **Every live panel** (an output holding a canvas and a ``.widget-slider`` or
   ``.widget-dropdown``) draws a canvas that is not blank, and each control, moved one step
   (ArrowRight on a slider's focused handle; a dropdown's next option), changes the canvas's
   pixels or the panel's status line, without an error in the status line.

4. **The Simulator** (``chapters/A-simulator.ipynb``, its own test): a small maze is built, three
   agents defined and run by clicks on the app's buttons; the result panels draw; Stop ends a long
   run within a second; the results saved, reloaded and saved again equal the first save and what
   ``rl.run`` gives for the same maze and seed.

Screenshots go to ``tests/screenshots/`` (git-ignored). Without Chromium, its driver or
selenium the test is skipped, with the reason; under CI (``CI=true``) that is a failure.
``pytest -m "not browser"`` leaves it out.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import time
import warnings
from pathlib import Path

import browser_harness as bh
import pytest

pytestmark = pytest.mark.browser

ROOT = Path(__file__).resolve().parent.parent
# The numbered chapters and appendix B (its interval panel); appendix A (A-simulator.ipynb) holds one
# app, not slider panels, and has a test of its own (test_the_simulator_builds_runs_stops_and_saves).
CHAPTERS = sorted(p for p in (ROOT / "chapters").glob("*.ipynb") if p.name[0].isdigit() or p.name.startswith("B-"))
SCREENSHOTS = Path(__file__).resolve().parent / "screenshots"
WIDGET = "application/vnd.jupyter.widget-view+json"
BROKEN_WIDGET_TEXTS = ("Error displaying widget", "model not found", "Loading widget...")
REPR_TEXT = re.compile(r"\b[HV]Box\(children=")
# What runs: "panels" (default) runs the cells the panels need (the set-up, the panel cells and,
# transitively, the cells that define what they read: browser_harness.needed_cells), since nbval
# already runs every heavy experiment; RLBOOK_BROWSER_RUN=all runs every cell, as "Run All" does.
RUN = os.environ.get("RLBOOK_BROWSER_RUN", "panels").strip().lower()
# Seconds a control's move may take to show before it counts as changing nothing. The budget is
# 0.2 s; a first use can compile a numba kernel the warm-up did not cover (seconds). Moves slower
# than SLOW_MOVE are reported as warnings, not failures.
SLIDER_TIMEOUT = 60.0
SLOW_MOVE = 2.0


def under_ci() -> bool:
    return os.environ.get("CI", "").strip().lower() in ("true", "1", "yes")


@pytest.fixture(scope="module")
def lab():
    reason = bh.missing()
    if reason:
        if under_ci():
            pytest.fail(f"CI=true and the browser test cannot run: {reason}", pytrace=False)
        pytest.skip(f"browser test skipped: {reason}")
    SCREENSHOTS.mkdir(exist_ok=True)
    for old in SCREENSHOTS.glob("*.png"):
        old.unlink()
    with bh.Lab(ROOT / "chapters") as server:
        yield server


@pytest.fixture(scope="module")
def driver(lab):
    browser = bh.chromium()
    yield browser
    browser.quit()


# -- what the stored notebook holds ----------------------------------------------------------------


def stored_outputs(cell):
    """A cell's outputs as JupyterLab shows them: consecutive stream outputs of one name merged."""
    merged = []
    for output in cell.get("outputs", []):
        if (
            output["output_type"] == "stream"
            and merged
            and merged[-1]["output_type"] == "stream"
            and merged[-1]["name"] == output["name"]
        ):
            continue
        merged.append(output)
    return merged


def holds_figure(model_id, state, seen=None) -> bool:
    """Whether a stored widget (by model id) contains a figure: an ipympl canvas or an Output widget.
    An unknown model counts as one (a panel whose widget state was not stored)."""
    seen = set() if seen is None else seen
    if model_id in seen:
        return False
    seen.add(model_id)
    model = state.get(model_id)
    if model is None:
        return True
    if model.get("model_name") in ("MPLCanvasModel", "OutputModel"):
        return True
    children = model.get("state", {}).get("children", [])
    return any(holds_figure(child.removeprefix("IPY_MODEL_"), state, seen) for child in children)


def stored_panels(notebook):
    """(cell index, output position) of every stored widget output that holds a figure."""
    state = notebook.get("metadata", {}).get("widgets", {}).get("application/vnd.jupyter.widget-state+json", {})
    state = state.get("state", {})
    found = []
    for index, cell in enumerate(notebook["cells"]):
        for position, output in enumerate(stored_outputs(cell)):
            view = output.get("data", {}).get(WIDGET)
            if view and holds_figure(view.get("model_id", ""), state):
                found.append((index, position))
    return found


def shown_picture(driver, cell, position):
    """What the page shows for output ``position`` of cell ``cell``: (mime type, image size, text)."""
    shown = [o for o in bh.outputs(driver) if o["cell"] == cell]
    if position >= len(shown):
        return None, None, f"(cell {cell} shows {len(shown)} outputs)"
    output = shown[position]
    return output["mime"], output["img"], output["text"]


def picture_problems(driver, notebook, name):
    problems = []
    for cell, position in stored_panels(notebook):
        mime, img, text = shown_picture(driver, cell, position)
        if not (img and img[0] > 0 and img[1] > 0):
            problems.append(
                f"{name} cell {cell}: a stored panel shows {mime or 'nothing'} {text[:120]!r}, not a picture"
            )
    for output in bh.outputs(driver):
        if REPR_TEXT.search(output["text"]):
            problems.append(f"{name} cell {output['cell']}: shows widget repr text {output['text'][:120]!r}")
    return problems


# -- one visit per chapter: before running, running, the panels ------------------------------------


def error_problems(driver, saved, name, ran):
    """Errors in the saved notebook (``ran``: "all", or the cells run, in order) and on the page."""
    problems = []
    for index, cell in enumerate(saved["cells"]):
        if cell["cell_type"] != "code":
            continue
        if ran == "all":
            if cell.get("execution_count") is None and "".join(cell["source"]).strip():
                problems.append(f"{name} cell {index}: did not run")
        elif index in ran:
            # A fresh kernel numbers the cells it runs 1, 2, 3...: anything else did not run.
            if cell.get("execution_count") != ran.index(index) + 1:
                problems.append(f"{name} cell {index}: did not run (execution count {cell.get('execution_count')})")
        else:
            continue  # not run: its outputs are the stored ones, which nbval checks
        for output in cell.get("outputs", []):
            if output["output_type"] == "error":
                problems.append(f"{name} cell {index}: {output['ename']}: {output['evalue']}")
    for output in bh.outputs(driver):
        if ran != "all" and output["cell"] not in ran:
            continue
        text = output["text"]
        if "stderr" in output["mime"] and "Traceback (most recent call last)" in text:
            problems.append(f"{name} cell {output['cell']}: traceback on stderr: {text[-300:]!r}")
        for broken in BROKEN_WIDGET_TEXTS:
            if broken in text:
                problems.append(f"{name} cell {output['cell']}: {broken!r}")
    return problems


def status_error(panel) -> str | None:
    """The error a panel shows in its status line (LivePanel writes "<b>Error</b> Type: message")."""
    from selenium.webdriver.common.by import By

    for html in panel.find_elements(By.CSS_SELECTOR, ".widget-html"):
        if "<b>Error</b>" in (html.get_attribute("innerHTML") or ""):
            return html.get_attribute("innerText").strip()
    return None


def move_control(driver, canvas, panel, control):
    """Move a control one step (ArrowRight on a slider's handle, the next option of a dropdown;
    the other way at the end of its range); return (value before, value after, what changed:
    "canvas", "status" or None, seconds)."""

    def look():
        return bh.canvas_pixels(driver, canvas)["hash"], bh.panel_text(panel)

    before = look()
    value = control.value()
    start = time.monotonic()
    for forward in (True, False):
        control.move(driver, forward)
        start = time.monotonic()
        try:
            bh.wait_for(lambda: control.value() != value, 2, 0.05)
            break
        except TimeoutError:  # at the end of its range: the other way
            continue
    else:
        return value, control.value(), None, 0.0
    try:
        after = bh.wait_for(lambda: (now := look()) != before and now, SLIDER_TIMEOUT, 0.05)
    except TimeoutError:
        return value, control.value(), None, time.monotonic() - start
    changed = "canvas" if after[0] != before[0] else "status"
    return value, control.value(), changed, time.monotonic() - start


def visit_chapter(lab, driver, path):
    name = path.name
    stem = path.stem
    record = {
        "name": name,
        "problems": {"picture": [], "errors": [], "panels": []},
        "panels": [],
        "slow": [],
        "shots": [],
    }

    def shot(label, element=None):
        target = SCREENSHOTS / f"{stem}-{label}.png"
        if element is not None:
            driver.execute_script("arguments[0].scrollIntoView({block: 'start'});", element)
            element.screenshot(str(target))
        else:
            driver.save_screenshot(str(target))
        record["shots"].append(target.name)

    stored = json.loads((lab.root / name).read_text())
    t0 = time.monotonic()
    bh.open_notebook(driver, lab, name)
    record["open_seconds"] = time.monotonic() - t0
    # 1. Before running: the stored panels show pictures.
    record["stored_panels"] = len(stored_panels(stored))
    record["problems"]["picture"] = picture_problems(driver, stored, name)
    first = stored_panels(stored)
    if first:
        driver.execute_script(
            "const c = document.querySelector(`.jp-NotebookPanel:not(.lm-mod-hidden) "
            ".jp-Cell[data-windowed-list-index='${arguments[0]}']`); if (c) c.scrollIntoView();",
            first[0][0],
        )
    shot("1-stored")
    # 2. Run (all cells, or those the panels need); the saved copy is the exact record of errors.
    # The panels are found by their stored outputs: a notebook stored with cells never run (a
    # chapter not yet executed) is run whole, so that its panels are found and checked too.
    if RUN == "all":
        record["ran"], record["run_seconds"] = "all", bh.run_all(driver)
    else:
        record["ran"], record["run_seconds"] = bh.run_for_panels(driver, stored)
    saved = bh.save_notebook(driver, lab, name)
    record["problems"]["errors"] = error_problems(driver, saved, name, record["ran"])
    record["stderr"] = [
        (o["cell"], o["text"][:200])
        for o in bh.outputs(driver)
        if "stderr" in o["mime"] and "Traceback" not in o["text"]
    ]
    # 3. The live panels. LivePanel's bundle is the only widget bundle that also carries a PNG.
    record["stored_unrun"] = bh.stored_unrun(stored)
    live = [
        index
        for index, cell in enumerate(saved["cells"])
        for output in cell.get("outputs", [])
        if WIDGET in output.get("data", {}) and "image/png" in output.get("data", {})
    ]
    expected = len(live)
    # A panel that shows when run but was not stored: a reader without a kernel sees nothing there.
    pictured = {cell for cell, _ in stored_panels(stored)}
    for index in sorted(set(live) - pictured):
        record["problems"]["picture"].append(f"{name} cell {index}: shows a panel when run, but stores no picture")
    found = bh.panels(driver)
    record["expected_panels"] = expected
    if len(found) < expected:
        record["problems"]["panels"].append(f"{name}: {expected} panels displayed, {len(found)} drawn on the page")
    t0 = time.monotonic()
    for k, panel in enumerate(found):
        canvas = bh.main_canvas(panel)
        driver.execute_script("arguments[0].scrollIntoView({block: 'center'});", panel)
        pixels = bh.canvas_pixels(driver, canvas)
        entry = {"canvas": pixels, "controls": []}
        record["panels"].append(entry)
        where = f"{name} panel {k + 1}"
        if not (pixels["width"] > 0 and pixels["height"] > 0):
            record["problems"]["panels"].append(f"{where}: canvas is {pixels['width']}x{pixels['height']}")
        elif pixels["colours"] < 2:
            record["problems"]["panels"].append(f"{where}: canvas is blank (one colour)")
        shot(f"panel{k + 1}-before", panel)
        for control in bh.controls(panel):
            what = f"{control.kind} {control.label!r}"
            if control.target is None or control.value() is None:
                record["problems"]["panels"].append(f"{where}: {what} has no handle or readout")
                continue
            before, after, changed, seconds = move_control(driver, canvas, panel, control)
            entry["controls"].append((control.label, before, after, changed, round(seconds, 3)))
            if before == after:
                record["problems"]["panels"].append(f"{where}: {what} did not move on a key press")
            elif changed is None:
                record["problems"]["panels"].append(
                    f"{where}: {what} {before} -> {after} changed neither the canvas nor the status line "
                    f"within {SLIDER_TIMEOUT:.0f} s"
                )
            if changed is not None and seconds > SLOW_MOVE:
                record["slow"].append(f"{where}: {what} {before} -> {after} took {seconds:.1f} s to show")
            error = status_error(panel)
            if error:
                record["problems"]["panels"].append(f"{where}: {what} {before} -> {after}: {error}")
        shot(f"panel{k + 1}-after", panel)
    record["slider_seconds"] = time.monotonic() - t0
    return record


@pytest.fixture(scope="module", params=CHAPTERS, ids=[p.stem for p in CHAPTERS])
def visit(request, lab, driver):
    try:
        record = visit_chapter(lab, driver, request.param)
    finally:
        with contextlib.suppress(Exception):  # also after a failure, so the next chapter has the CPU
            bh.shut_down_kernels(driver)
    print(f"\n{json.dumps(record, indent=1, default=str)}")
    return record


def test_stored_panels_show_a_picture_before_running(visit):
    assert not visit["problems"]["picture"], "\n".join(visit["problems"]["picture"])


def test_the_cells_run_without_an_error(visit):
    assert not visit["problems"]["errors"], "\n".join(visit["problems"]["errors"])


def test_every_panel_draws_and_follows_its_controls(visit):
    for slow in visit["slow"]:
        warnings.warn(f"slow panel: {slow}", stacklevel=1)
    assert not visit["problems"]["panels"], "\n".join(visit["problems"]["panels"])
    assert len(visit["panels"]) >= visit["expected_panels"]


# -- the framework's static picture, on a notebook executed here -----------------------------------

PROBE = """\
import ipywidgets as w
from rlbook.widgets import LivePanel


def draw(fig, k):
    ax = fig.add_subplot()
    (line,) = ax.plot(range(10), [i * k for i in range(10)], color="C1")
    ax.set_ylim(0, 50)
    return lambda k: line.set_ydata([i * k for i in range(10)])


panel = LivePanel({"k": w.IntSlider(value=2, min=0, max=5)}, lambda k: k, draw, figsize=(4, 2),
                  status=lambda k: f"k = {k}", title="probe")
panel
"""


def test_a_stored_panel_shows_its_picture_trusted_or_not(lab, driver):
    # A panel executed by nbconvert stores its widget, a PNG and a line of text. Untrusted (a fresh
    # clone), JupyterLab shows the PNG; trusted, it rebuilds the widget from the notebook's saved
    # widget state, and the canvas must draw the picture stored in its model (not stay 0x0).
    import subprocess
    import sys

    import nbformat
    from nbclient import NotebookClient

    notebook = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(PROBE)])
    notebook.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    NotebookClient(notebook, timeout=120, kernel_name="python3").execute()
    bundle = notebook.cells[0].outputs[-1]["data"]
    assert {WIDGET, "image/png", "text/plain"} <= set(bundle)
    assert not REPR_TEXT.search(bundle["text/plain"])
    for name in ("probe-untrusted.ipynb", "probe-trusted.ipynb"):
        # Trust is kept by the notebook's digest, not its path: the two must differ.
        notebook.metadata["probe"] = name
        nbformat.write(notebook, lab.root / name)
    env = dict(os.environ, JUPYTER_DATA_DIR=str(lab.tmp / "data"), JUPYTER_CONFIG_DIR=str(lab.tmp / "config"))
    subprocess.run(
        [sys.executable, "-m", "jupyter", "trust", str(lab.root / "probe-trusted.ipynb")],
        env=env,
        check=True,
        capture_output=True,
    )

    bh.open_notebook(driver, lab, "probe-untrusted.ipynb")
    driver.save_screenshot(str(SCREENSHOTS / "probe-untrusted.png"))
    mime, img, text = shown_picture(driver, 0, 0)
    assert mime == "image/png" and img and img[0] > 0, f"untrusted: shows {mime} {text[:120]!r}"

    bh.open_notebook(driver, lab, "probe-trusted.ipynb")

    def drawn():
        found = bh.panels(driver)
        return found and bh.canvas_pixels(driver, bh.main_canvas(found[0]))

    try:
        pixels = bh.wait_for(lambda: (p := drawn()) and p["colours"] > 1 and p, 15, message="the restored canvas")
    finally:
        driver.save_screenshot(str(SCREENSHOTS / "probe-trusted.png"))
        bh.shut_down_kernels(driver)
    assert pixels["width"] > 0 and pixels["height"] > 0


# -- the Simulator app (chapters/A-simulator.ipynb) -----------------------------------------------

SIMULATOR = "A-simulator.ipynb"
STOP_SECONDS = 2.0  # a click, a comm message, the stop flag, a poll and a redraw; on a loaded 2-core machine


def simulator_cells(notebook) -> list[int]:
    """The cells that show the app: the set-up, the cell that makes ``sim`` and the one showing it."""
    code = [(i, "".join(c["source"]).strip()) for i, c in enumerate(notebook["cells"]) if c["cell_type"] == "code"]
    setup = code[0][0]
    make = next(i for i, src in code if src.startswith("sim = Simulator("))
    show = next(i for i, src in code if src == "sim")
    return [setup, make, show]


def test_the_simulator_builds_runs_stops_and_saves(lab, driver):
    import numpy as np
    from selenium.webdriver.common.by import By

    import rlbook as rl

    stored = json.loads((lab.root / SIMULATOR).read_text())
    bh.open_notebook(driver, lab, SIMULATOR)
    shot = lambda label: driver.save_screenshot(str(SCREENSHOTS / f"simulator-{label}.png"))  # noqa: E731
    try:
        # Before running: the stored app shows its picture, not widget repr text.
        show = simulator_cells(stored)[-1]
        mime, img, text = shown_picture(driver, show, 0)
        assert img and img[0] > 0, f"the stored Simulator shows {mime} {text[:120]!r}, not a picture"
        bh.run_cells(driver, simulator_cells(stored))
        app = bh.wait_for(
            lambda: driver.find_elements(By.CSS_SELECTOR, ".jp-NotebookPanel:not(.lm-mod-hidden) .rlbook-simulator"),
            60,
            message="the Simulator app",
        )[0]

        def status():
            # Read in one script: the status line's element is replaced at every message.
            return driver.execute_script(
                "const e = arguments[0].querySelector('.rlbook-sim-status'); return e ? e.textContent.trim() : '';",
                app,
            )

        def wait_status(prefix, timeout=60.0):
            return bh.wait_for(lambda: status().startswith(prefix) and status(), timeout, 0.05, f"status {prefix!r}")

        def results_canvas():
            return bh.main_canvas(app.find_element(By.CSS_SELECTOR, ".rlbook-sim-results"))

        # 1. A small maze, by clicks: 5 x 6, seed 2.
        bh.type_into(driver, bh.labelled(app, "rows"), 5)
        bh.type_into(driver, bh.labelled(app, "cols"), 6)
        bh.type_into(driver, bh.labelled(app, "maze seed"), 2)
        bh.click(driver, bh.button(app, "New random maze"))
        wait_status("new random maze 5x6")
        # 2. Three agents: Q-learning, Sarsa(lambda), policy iteration.
        for option in ("one-step: QLearning", "trace: SarsaLambda", "dynamic programming: PolicyIteration"):
            bh.choose(app, "learner", option)
            time.sleep(0.5)  # the form of the learner's parameters is rebuilt
            bh.click(driver, bh.button(app, "Add agent"))
            wait_status("added agent")
        assert len(bh.labelled(app, "agents", "select").find_elements(By.TAG_NAME, "option")) == 3
        # 3. Run: 30 episodes, 2 runs, seed 5; the result panels draw.
        bh.type_into(driver, bh.labelled(app, "episodes"), 30)
        bh.type_into(driver, bh.labelled(app, "runs"), 2)
        bh.type_into(driver, bh.labelled(app, "seed"), 5)
        before = bh.canvas_pixels(driver, results_canvas())
        bh.click(driver, bh.button(app, "Run"))
        assert wait_status("run finished", 180) == "run finished: 3 agents, 2 runs of 30 episodes"
        after = bh.wait_for(
            lambda: (p := bh.canvas_pixels(driver, results_canvas()))["hash"] != before["hash"] and p,
            30,
            message="the result panels to draw",
        )
        assert after["width"] > 0 and after["colours"] > 1
        shot("1-results")
        # 4. Save the results.
        bh.type_into(driver, bh.labelled(app, "file"), "browser-results")
        bh.click(driver, bh.button(app, "Save results"))
        wait_status("saved 3 results")
        first = rl.Comparison.load(lab.root / "browser-results.npz")
        # 5. A long run, stopped: within a second of the click the status says so.
        bh.type_into(driver, bh.labelled(app, "episodes"), 10_000_000)
        bh.click(driver, bh.button(app, "Run"))
        wait_status("running")
        time.sleep(1.5)
        stop = bh.button(app, "Stop")
        bh.wait_for(lambda: stop.is_enabled(), 10, message="Stop to be enabled")
        clicked = time.monotonic()
        bh.click(driver, stop)
        wait_status("stopped", 10)
        took = time.monotonic() - clicked
        shot("2-stopped")
        assert took < STOP_SECONDS, f"Stop took {took:.2f} s to stop the run"
        # 6. Load the saved results and save them again: the same, bit for bit.
        bh.click(driver, bh.button(app, "Load results"))
        wait_status("loaded 3 results")
        bh.type_into(driver, bh.labelled(app, "file"), "browser-reloaded")
        bh.click(driver, bh.button(app, "Save results"))
        wait_status("saved 3 results")
        again = rl.Comparison.load(lab.root / "browser-reloaded.npz")
        assert again == first
    finally:
        shot("3-end")
        with contextlib.suppress(Exception):
            bh.shut_down_kernels(driver)
    # What the app ran is what the library runs for the same maze and seed.
    meta = json.loads((lab.root / "browser-results.json").read_text())
    world = rl.GridWorld(meta["problem"]["map"])
    assert world.text == rl.generators.random_maze(5, 6, density=0.2, seed=2)
    assert first.names() == ["QLearning", "SarsaLambda", "PolicyIteration"]
    for name, agent in (("QLearning", rl.QLearning()), ("SarsaLambda", rl.SarsaLambda())):
        expected = rl.run(world, agent, episodes=30, runs=2, seed=5)
        for record in ("steps", "reward", "updates", "Q"):
            assert np.array_equal(getattr(first[name], record), getattr(expected, record)), (name, record)
