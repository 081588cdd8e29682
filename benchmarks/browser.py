"""Slider-to-visible-change latency of the chapter panels in a real browser.

    .venv/bin/python benchmarks/browser.py [--repeats 5]      (prints the result as JSON)

``measure(repeats)`` serves a temporary copy of ``chapters/`` from its own JupyterLab, opens each
chapter in headless Chromium (tests/browser_harness.py: Debian's chromium and chromium-driver,
driven by Selenium) and runs the cells the panels need (every cell, for a chapter stored
unexecuted). Then, for every slider of every live panel, after one untimed move (a first use may
compile a kernel), ``repeats`` times, alternately one step left and right: it focuses the
slider's handle, presses the arrow key and times, in the page's own clock, from the keydown
event to the first poll in which the panel's canvas pixels differ (for a slider that changes
only printed values: its status line). The page polls every 12 ms (setTimeout), hashing every
third byte of the canvas, so the polling itself does not load the two cores it is budgeted on.
The time covers the whole round trip: the slider's message to the kernel, the recompute, the
redraw, the PNG to the browser and its paint. Dropdowns are not timed (the budget is a slider's).

Budget (issue 6): median 200 ms on 2 cores; a trial measured 104-215 ms, median about 145 ms.
Like every benchmark here, a time is reported, never asserted.
"""

from __future__ import annotations

import contextlib
import json
import os
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

import browser_harness as bh  # noqa: E402 - found through the path above, wherever this is started

BUDGET_MS = 200.0
POLL_MS = 12
TIMEOUT_MS = 5_000  # a move that shows nothing within 5 s is reported as a failure, not timed
WARM_UP_MS = 60_000  # the untimed first move of each slider

# Arms the page: the first keydown anywhere starts the clock; a gentle poll stops it at the first
# change of the canvas's pixels. A slider that changes only printed values is timed to the first
# change of the status line instead (when the canvas stays the same for 2 s after it).
ARM_JS = """
const canvas = arguments[0], panel = arguments[1], poll = arguments[2], limit = arguments[3];
const text = () => [...panel.querySelectorAll('.widget-html')].map(e => e.innerText).join('\\n');
const hash0 = window.__rlbookCanvas(canvas).hash, text0 = text();
const state = window.__rlbookLatency = {t0: null, canvas: null, status: null, done: false};
document.addEventListener('keydown', () => { if (state.t0 === null) state.t0 = performance.now(); },
                          {capture: true, once: true});
const armed = performance.now();
const tick = () => {
    const now = performance.now();
    if (state.t0 !== null) {
        if (state.status === null && text() !== text0) state.status = now;
        if (window.__rlbookCanvas(canvas).hash !== hash0) { state.canvas = now; state.done = true; return; }
        if (state.status !== null && now - state.status > 2000) { state.done = true; return; }
        if (now - state.t0 > limit) { state.done = true; return; }
    } else if (now - armed > limit) { state.done = true; return; }
    setTimeout(tick, poll);
};
setTimeout(tick, poll);
"""

WAIT_JS = """
const done = arguments[arguments.length - 1];
const wait = () => window.__rlbookLatency.done ? done(window.__rlbookLatency) : setTimeout(wait, 20);
wait();
"""


def one_move(driver, panel, canvas, handle, readout, key, timeout_ms=TIMEOUT_MS):
    """Milliseconds from the key press to the first visible change, and what changed (None if
    nothing did, or the slider did not move)."""
    value = readout.text
    driver.execute_script(ARM_JS, canvas, panel, POLL_MS, timeout_ms)
    bh.press(driver, handle, key)
    driver.set_script_timeout(timeout_ms / 1000 + 10)
    result = driver.execute_async_script(WAIT_JS)
    if readout.text == value:
        return None, "did not move"
    if result["canvas"] is not None:
        return result["canvas"] - result["t0"], "canvas"
    if result["status"] is not None:
        return result["status"] - result["t0"], "status"
    return None, "no visible change"


def settle(driver, canvas, quiet=0.3, timeout=10.0):
    """Wait until the canvas has not changed for ``quiet`` seconds (a redraw may come in pieces)."""
    last, since, deadline = None, time.monotonic(), time.monotonic() + timeout
    while time.monotonic() < deadline:
        now = bh.canvas_pixels(driver, canvas)["hash"]
        if now != last:
            last, since = now, time.monotonic()
        elif time.monotonic() - since >= quiet:
            return
        time.sleep(0.05)


def time_slider(driver, panel, canvas, handle, readout, repeats):
    """The timed moves of one slider: (milliseconds of each, what changed, failures)."""
    from selenium.webdriver.common.keys import Keys

    # One move first, untimed: a first use may compile a kernel (seconds).
    settle(driver, canvas)
    one_move(driver, panel, canvas, handle, readout, Keys.ARROW_RIGHT, WARM_UP_MS)
    times, changed, failures = [], set(), []
    for r in range(repeats):
        settle(driver, canvas)
        key = Keys.ARROW_LEFT if r % 2 == 0 else Keys.ARROW_RIGHT
        ms, what = one_move(driver, panel, canvas, handle, readout, key)
        if ms is None and what == "did not move":  # at the end of its range: the other way
            back = Keys.ARROW_RIGHT if key == Keys.ARROW_LEFT else Keys.ARROW_LEFT
            ms, what = one_move(driver, panel, canvas, handle, readout, back)
        if ms is None:
            failures.append(what)
        else:
            times.append(ms)
            changed.add(what)
    return times, changed, failures


def measure(repeats: int = 5, chapters=None) -> dict:
    """Latency of every chapter panel slider in Chromium; see the module docstring.

    Returns ``{"missing": reason}`` when the browser cannot run here, else ``median_ms`` (over
    every timed move), ``budget_ms``, ``ok`` (median within budget), ``repeats``, ``moves``,
    ``cpus``, ``load`` (the 1-minute load average at the start), ``rows`` (one per slider:
    chapter, panel, slider, median_ms, max_ms, what changed), ``failures`` (moves that showed
    nothing, chapters that could not be measured) and ``seconds``.
    """
    reason = bh.missing()
    if reason:
        return {"missing": reason}
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    chapters = sorted((ROOT / "chapters").glob("[0-9]*.ipynb")) if chapters is None else [Path(c) for c in chapters]
    rows, failures, every = [], [], []
    start = time.perf_counter()
    with bh.Lab(ROOT / "chapters") as lab:
        driver = bh.chromium()
        try:
            for path in chapters:
                try:
                    stored = json.loads((lab.root / path.name).read_text())
                    bh.open_notebook(driver, lab, path.name)
                    bh.run_for_panels(driver, stored)
                    for k, panel in enumerate(bh.panels(driver), start=1):
                        canvas = bh.main_canvas(panel)
                        for label, handle, readout in bh.sliders(panel):
                            if handle is None or readout is None:
                                continue
                            times, changed, failed = time_slider(driver, panel, canvas, handle, readout, repeats)
                            failures += [f"{path.stem} panel {k} {label}: {what}" for what in failed]
                            every += times
                            if times:
                                rows.append(
                                    {
                                        "chapter": path.stem,
                                        "panel": k,
                                        "slider": label,
                                        "median_ms": round(statistics.median(times), 1),
                                        "max_ms": round(max(times), 1),
                                        "changed": "/".join(sorted(changed)),
                                    }
                                )
                except Exception as error:  # noqa: BLE001 - one chapter's trouble is reported, the rest measured
                    failures.append(
                        f"{path.stem}: not measured ({type(error).__name__}: {(str(error).splitlines() or [''])[0]})"
                    )
                finally:
                    with contextlib.suppress(Exception):
                        bh.shut_down_kernels(driver)
        finally:
            driver.quit()
    median = statistics.median(every) if every else float("nan")
    return {
        "median_ms": round(median, 1),
        "budget_ms": BUDGET_MS,
        "ok": bool(every) and median <= BUDGET_MS,
        "repeats": repeats,
        "moves": len(every),
        "cpus": os.cpu_count(),
        "load": round(load, 2),  # 1-minute load average when it started: other work inflates the times
        "rows": rows,
        "failures": failures,
        "seconds": round(time.perf_counter() - start, 1),
    }


if __name__ == "__main__":
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    print(json.dumps(measure(parser.parse_args().repeats), indent=1))
