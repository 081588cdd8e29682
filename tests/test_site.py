"""The offline site (``make site``, site/build.py) in a real browser: headless Chromium.

The site is built once for this module into a temporary folder (from the committed notebooks,
never executed), served by ``http.server`` on a free port of 127.0.0.1 in a thread, and two
chapters are opened in Debian's Chromium under Selenium. Checked:

1. **nothing leaves the site**: every request the browser makes (the DevTools protocol's
   ``Network.requestWillBeSent`` events, from Chromium's performance log) goes to the test's
   server, or is a ``data:``/``blob:`` URL. Chromium also runs with
   ``--host-resolver-rules="MAP * ~NOTFOUND, EXCLUDE 127.0.0.1"``, so a request that tried to
   leave would fail rather than reach the network; the log still names it;
2. **every image loads** (``naturalWidth > 0``);
3. **math is typeset**: ``mjx-container`` elements exist, and no math element is left raw;
4. **the panels render their stored state**: the embed manager draws the stored widgets, at least
   one ipympl canvas holds its stored picture (not blank) and no "Error displaying widget" shows;
   the verdict tables (markdown outputs) are HTML tables;
5. **no page names an outside URL** in a ``<script src>``, ``<link href>`` or ``<img src>``
   (http:, https:, //): a static scan of every HTML file of the site.

Without Chromium, its driver, selenium, npm or the site's Python packages (the ``site`` extra,
which ``make test`` installs) it is skipped with the reason; under CI (``CI=true``) that is a
failure. Neither the server nor a browser process outlives the test: the server thread is shut
down and every browser process (chromedriver's process group, and the crash handlers Chromium
starts outside it) waited for and, if need be, killed in the fixtures' teardown, whatever the outcome.
"""

from __future__ import annotations

import contextlib
import functools
import html.parser
import http.server
import importlib.util
import json
import os
import re
import shutil
import signal
import sys
import threading
import time
import urllib.parse
from pathlib import Path

import browser_harness as bh
import pytest

pytestmark = pytest.mark.browser

ROOT = Path(__file__).resolve().parent.parent
BUILD = ROOT / "site" / "build.py"
# Two chapters: chapter 1 (a small one with an ipympl panel) and chapter 4 (three panels, many
# pictures); and chapter 4's replication notebook, for its verdict tables.
PAGES = ("chapters/01-introduction.html", "chapters/04-exploration.html")
TABLES_PAGE = "replication/04-exploration.html"
BROKEN_WIDGET_TEXTS = ("Error displaying widget", "model not found")
PAGE_TIMEOUT = 90.0
SCREENSHOTS = Path(__file__).resolve().parent / "screenshots"  # git-ignored


def under_ci() -> bool:
    return os.environ.get("CI", "").strip().lower() in ("true", "1", "yes")


def cannot_run(reason: str):
    if under_ci():
        pytest.fail(f"CI=true and the site test cannot run: {reason}", pytrace=False)
    pytest.skip(f"site test skipped: {reason}")


def load_build():
    """site/build.py as a module (``site`` itself would be the standard library's)."""
    spec = importlib.util.spec_from_file_location("rlbook_site_build", BUILD)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


# -- the site and its server -----------------------------------------------------------------------


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    missing = [name for name in ("sphinx", "myst_nb", "sphinx_book_theme") if importlib.util.find_spec(name) is None]
    if missing:
        cannot_run(f"{', '.join(missing)} not installed (`make test` installs the site extra)")
    build = load_build()
    if not build.NODE_STAMP.is_file() and shutil.which("npm") is None:
        cannot_run("npm is not installed, and node_modules/ is not either (the site's scripts come from npm)")
    SCREENSHOTS.mkdir(exist_ok=True)
    work = tmp_path_factory.mktemp("site")
    start = time.monotonic()
    out = build.build(work / "site")
    print(f"site built in {time.monotonic() - start:.1f} s")
    return out


class QuietHandler(http.server.SimpleHTTPRequestHandler):
    """Serves the site's folder; records each request's path instead of printing it."""

    def __init__(self, *args, directory=None, seen=None, **kwargs):
        self.seen = seen
        super().__init__(*args, directory=directory, **kwargs)

    def log_message(self, format, *args):  # noqa: A002 - the base class's signature
        pass

    def log_request(self, code="-", size="-"):
        self.seen.append((self.path, int(code) if str(code).isdigit() else code))


@pytest.fixture(scope="module")
def server(site):
    seen = []
    handler = functools.partial(QuietHandler, directory=str(site), seen=seen)
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    httpd.daemon_threads = True
    thread = threading.Thread(target=httpd.serve_forever, name="site-server", daemon=True)
    thread.start()
    try:
        yield {"base": f"http://127.0.0.1:{httpd.server_address[1]}", "seen": seen, "thread": thread}
    finally:
        httpd.shutdown()
        httpd.server_close()
        thread.join(10)
    assert not thread.is_alive(), "the site's server thread did not stop"


# -- the browser -----------------------------------------------------------------------------------


def _own_process_group():
    """In chromedriver's process, before it starts: a process group of its own, so the teardown can
    end it and every Chromium process it started together, and (Linux) SIGTERM when the test run
    that started it dies."""
    os.setpgid(0, 0)
    if sys.platform.startswith("linux"):
        import ctypes

        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)  # 1: PR_SET_PDEATHSIG


def browser_processes(pgid: int, marker: str) -> list[int]:
    """The live processes of the test's browser (Linux /proc; empty elsewhere): those of process
    group ``pgid`` (chromedriver, Chromium and its helpers), and those whose command line names
    ``marker``, the test's own config folder (Chromium's crash handlers, which it starts in
    sessions of their own, with their database in that folder)."""
    found = []
    for proc in Path("/proc").glob("[0-9]*"):
        with contextlib.suppress(OSError, ValueError, IndexError):
            fields = (proc / "stat").read_text().rsplit(")", 1)[1].split()  # state, ppid, pgrp, ...
            if fields[0] == "Z":
                continue
            if int(fields[2]) == pgid or marker.encode() in (proc / "cmdline").read_bytes():
                found.append(int(proc.name))
    return found


@pytest.fixture(scope="module")
def driver(server, tmp_path_factory):
    reason = bh.missing()
    if reason:
        cannot_run(reason)
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = bh.CHROMIUM
    for arg in (
        "--headless=new",
        "--window-size=1400,1000",
        "--disable-dev-shm-usage",
        "--disable-gpu",
        # Nothing resolves but 127.0.0.1: a request for another host fails here, never reaches out.
        "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
    ):
        options.add_argument(arg)
    if hasattr(os, "geteuid") and os.geteuid() == 0:
        options.add_argument("--no-sandbox")  # Chromium's sandbox refuses to run as root
    options.set_capability("goog:loggingPrefs", {"browser": "ALL", "performance": "ALL"})
    # Chromium's settings and crash reports go to a folder of the test's (not ~/.config), whose name
    # then marks its crash handlers.
    config = tmp_path_factory.mktemp("chromium-config")
    service = Service(
        executable_path=bh.CHROMEDRIVER,
        env=dict(os.environ, XDG_CONFIG_HOME=str(config)),
        popen_kw={"preexec_fn": _own_process_group},
    )
    browser = webdriver.Chrome(service=service, options=options)
    pgid = service.process.pid
    ours = functools.partial(browser_processes, pgid, str(config))
    print(f"browser: {len(ours())} processes (chromedriver, Chromium and its helpers)")
    try:
        browser.set_script_timeout(30)
        browser.set_page_load_timeout(PAGE_TIMEOUT)
        yield browser
    finally:
        with contextlib.suppress(Exception):
            browser.quit()
        deadline = time.monotonic() + 10
        while ours() and time.monotonic() < deadline:
            time.sleep(0.2)
        for pid in ours():  # still there after 10 s: end them (ours only, by pid)
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.kill(pid, signal.SIGKILL)
        deadline = time.monotonic() + 5
        while ours() and time.monotonic() < deadline:
            time.sleep(0.2)
    left = ours()
    assert not left, f"browser processes left behind: {left}"


def requests_made(driver) -> list[str]:
    """The URLs of the requests the page made since the last call (the performance log)."""
    urls = []
    for entry in driver.get_log("performance"):
        message = json.loads(entry["message"])["message"]
        if message.get("method") == "Network.requestWillBeSent":
            urls.append(message["params"]["request"]["url"])
    return urls


def outside(url: str, base: str) -> bool:
    """Whether a request's URL leaves the test's server."""
    parsed = urllib.parse.urlsplit(url)
    if parsed.scheme in ("data", "blob", "about"):
        return False
    return not (parsed.scheme == "http" and f"{parsed.scheme}://{parsed.netloc}" == base)


# What a page shows once its scripts have run: images, math, the widgets the embed manager drew.
PAGE_JS = (
    bh.CANVAS_JS
    + """
const outputs = document.querySelectorAll('.cell_output');
const images = [...document.querySelectorAll('img')].map(i => ({
    src: (i.getAttribute('src') || '').slice(0, 120), complete: i.complete, width: i.naturalWidth}));
const math = document.querySelectorAll('span.math, div.math');
const canvases = [...document.querySelectorAll('.cell_output canvas')].map(c => window.__rlbookCanvas(c));
return {
    mathjax: !!(window.MathJax && window.MathJax.startup && window.MathJax.startup.document),
    mjx: document.querySelectorAll('mjx-container').length,
    math: math.length,
    raw_math: [...math].filter(m => !m.querySelector('mjx-container')).map(m => m.textContent.slice(0, 80)),
    images: images,
    widget_views: document.querySelectorAll('script[type="application/vnd.jupyter.widget-view+json"]').length,
    widgets: document.querySelectorAll('.cell_output .jupyter-widgets').length,
    panel_pictures: [...document.querySelectorAll('.cell_output img.jupyter-widget')]
        .filter(i => getComputedStyle(i).display !== 'none').length,
    sliders: document.querySelectorAll('.cell_output .widget-slider').length,
    canvases: canvases,
    tables: [...outputs].filter(o => o.querySelector('table')).length,
    raw_tables: [...outputs].filter(o => /\\|\\s*-{3,}\\s*\\|/.test(o.innerText)).length,
    broken: [...outputs].map(o => o.innerText).filter(t => BROKEN_TEXTS.some(b => t.includes(b))).length,
};
""".replace("BROKEN_TEXTS", json.dumps(BROKEN_WIDGET_TEXTS))
)


def page_state(driver, url):
    """Open ``url``, wait until MathJax and the widget manager are done, return what it shows."""
    driver.get(url)

    def ready():
        state = driver.execute_script(PAGE_JS)
        images_done = all(i["complete"] for i in state["images"])
        drawn = state["widget_views"] == 0 or any(c["colours"] > 1 for c in state["canvases"])
        math_done = state["math"] == 0 or (state["mathjax"] and not state["raw_math"])
        return state if images_done and drawn and math_done else None

    try:
        bh.wait_for(ready, PAGE_TIMEOUT, interval=0.5, message=f"{url} to finish loading")
    except TimeoutError:
        pass  # report what it shows
    time.sleep(1.0)  # let the last canvases draw their stored image
    return driver.execute_script(PAGE_JS)


# -- the tests -------------------------------------------------------------------------------------


@pytest.mark.timeout(900)
def test_two_chapters_load_everything_from_the_site_and_show_their_outputs(server, driver):
    requests_made(driver)  # drop what the browser did before the first page
    report = {}
    for page in PAGES:
        state = page_state(driver, f"{server['base']}/{page}")
        urls = requests_made(driver)
        away = [u for u in urls if outside(u, server["base"])]
        broken_images = [i for i in state["images"] if not i["width"]]
        pictures = [c for c in state["canvases"] if c["width"] and c["height"] and c["colours"] > 1]
        console = [e["message"][:300] for e in driver.get_log("browser") if e["level"] == "SEVERE"]
        driver.save_screenshot(str(SCREENSHOTS / f"site-{Path(page).stem}.png"))
        report[page] = {
            "requests": len(urls),
            "outside": away,
            "images": len(state["images"]),
            "broken images": broken_images,
            "mjx-container": state["mjx"],
            "raw math": state["raw_math"][:5],
            "widget views": state["widget_views"],
            "widgets drawn": state["widgets"],
            "panel pictures shown instead of their widget": state["panel_pictures"],
            "sliders": state["sliders"],
            "canvases with a picture": f"{len(pictures)} of {len(state['canvases'])}",
            "output tables": state["tables"],
            "console errors": console[:5],
        }
        print(page, json.dumps(report[page], indent=1))
        assert not away, f"{page} made requests outside the site: {away[:10]}"
        assert state["images"] and not broken_images, f"{page}: images not loaded: {broken_images[:5]}"
        assert state["mjx"] > 0 and not state["raw_math"], f"{page}: math not typeset: {state['raw_math'][:5]}"
        assert state["widget_views"] > 0, f"{page} has no stored panel (the test's choice of pages is stale)"
        assert state["widgets"] > 0 and pictures, f"{page}: no panel drew its stored state: {report[page]}"
        assert state["panel_pictures"] < state["widget_views"], f"{page}: no stored picture gave way to its widget"
        assert not state["broken"], f"{page}: a widget failed to display"
        assert not state["raw_tables"], f"{page}: a markdown output shows as raw text, not a table"
        errors = [m for m in console if "favicon.ico" not in m]  # the browser asks for one; the site has none
        assert not errors, f"{page}: errors in the browser's console: {errors}"
    state = page_state(driver, f"{server['base']}/{TABLES_PAGE}")
    away = [u for u in requests_made(driver) if outside(u, server["base"])]
    assert not away, f"{TABLES_PAGE} made requests outside the site: {away[:10]}"
    assert state["tables"] > 0, "the replication notebook's verdict tables are not rendered as tables"
    assert not state["raw_tables"], f"{TABLES_PAGE}: a markdown output shows as raw text, not a table"
    # Every file a page asked for is in the site (the browser's own /favicon.ico aside).
    served = server["seen"]
    missing = [(path, code) for path, code in served if code not in (200, 304) and path != "/favicon.ico"]
    assert served and not missing, f"requests the site could not answer: {missing}"
    print(f"server: {len(served)} requests answered")


class _Links(html.parser.HTMLParser):
    """The URLs of ``<script src>``, ``<link href>`` and ``<img src>`` (and ``srcset``) of a page."""

    ATTRIBUTES = {"script": ("src",), "link": ("href",), "img": ("src", "srcset"), "source": ("src", "srcset")}

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.urls = []

    def handle_starttag(self, tag, attrs):
        for name, value in attrs:
            if name in self.ATTRIBUTES.get(tag, ()) and value:
                self.urls += (
                    [(tag, part.strip().split(" ")[0]) for part in value.split(",")]
                    if name == "srcset"
                    else [(tag, value.strip())]
                )


OUTSIDE_IN_CSS = re.compile(r"""(url\(\s*['"]?|@import\s+['"])(https?:|//)""", re.I)


def external(url: str) -> bool:
    return url.lower().startswith(("http:", "https:", "//"))


@pytest.mark.timeout(900)
def test_no_page_names_a_script_stylesheet_or_image_outside_the_site(site):
    pages = sorted(site.rglob("*.html"))
    # the landing page, 10 chapters, 8 replication notebooks, search and index
    assert len(pages) >= 21, [str(p.relative_to(site)) for p in pages]
    found, named = {}, 0
    for page in pages:
        parser = _Links()
        parser.feed(page.read_text(encoding="utf-8", errors="replace"))
        named += len(parser.urls)
        bad = [f"<{tag}> {url}" for tag, url in parser.urls if external(url)]
        if bad:
            found[str(page.relative_to(site))] = bad
    print(f"{len(pages)} HTML files, {named} script/link/img URLs, none outside the site")
    # Each panel's stored picture is on its page, for a reader whose browser does not run the widgets.
    for page in sorted(site.glob("chapters/*.html")):
        text = page.read_text(encoding="utf-8")
        views = text.count('<script type="application/vnd.jupyter.widget-view+json">')
        pictures = text.count('<img class="jupyter-widget" ')
        assert pictures == views, f"{page.name}: {views} widget views, {pictures} stored panel pictures"
    assert not found, f"pages that load from outside the site: {found}"
    # The stylesheets must not pull fonts or other sheets from outside either.
    imports = [
        str(css.relative_to(site))
        for css in site.rglob("*.css")
        if OUTSIDE_IN_CSS.search(css.read_text(errors="replace"))
    ]
    assert not imports, f"stylesheets that load from outside the site: {imports}"
    index = (site / "index.html").read_text()
    assert "static pictures" in index and "make lab" in index and "Binder" in index and "bundle" in index
