"""Build the course's offline site: ``python site/build.py [OUT]`` (``make site``: ``_build/site/``).

The committed notebooks are rendered as they are stored, never executed (Sphinx + myst-nb with
``nb_execution_mode = "off"``; the configuration is site/conf.py). Steps:

1. ``npm ci`` into ``node_modules/`` (git-ignored) when ``package-lock.json`` is newer than the
   last install, so the browser scripts are the locked versions from the npm registry;
2. stage the pages: site/*.md and the notebooks of ``SOURCES`` into ``_build/site-src/`` (file
   times kept, so Sphinx rebuilds only what changed);
3. ``sphinx-build`` into OUT (its doctrees beside it, not inside the site);
4. give every panel its stored picture: myst-nb renders a widget output as its view only, so the
   PNG stored beside the view becomes an ``<img class="jupyter-widget">`` just before it, which
   the embed manager replaces by the widget it draws (and which stays where it cannot draw it);
5. copy the scripts into ``OUT/_static/``: RequireJS, the widget embed manager (with its fonts),
   ipympl's widget (jupyter-matplotlib) and MathJax 3 (tex-chtml and what it loads lazily).

tests/test_site.py calls ``build`` the same way and checks the result in Chromium.
"""

from __future__ import annotations

import argparse
import base64
import html
import json
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
NODE_MODULES = ROOT / "node_modules"
NODE_STAMP = NODE_MODULES / ".installed"  # the Makefile's stamp too
# The folders whose notebooks become pages, in the toctree's order (site/index.md globs them).
SOURCES = ("chapters", "replication")

# What the pages load, from node_modules/ into OUT/_static/: (source, destination, what to leave out)
WIDGET_FILES = (
    ("requirejs/require.js", "widgets/require.js"),
    ("jupyter-matplotlib/dist/index.js", "widgets/jupyter-matplotlib/index.js"),
    ("jupyter-matplotlib/LICENSE", "widgets/jupyter-matplotlib/LICENSE"),
)
# The embed manager: its AMD bundle and the icon fonts its CSS asks for (next to the script).
EMBED_DIST = "@jupyter-widgets/html-manager/dist"
EMBED_KEEP = (".woff2", ".woff", ".ttf", ".eot", ".svg", ".txt")
# MathJax: the combined TeX + CommonHTML component and the folders it loads on demand (fonts,
# TeX extensions, the accessibility menu and its speech rules).
MATHJAX = "mathjax/es5"
MATHJAX_FILES = ("tex-chtml.js",)
MATHJAX_DIRS = ("input", "output", "a11y", "ui", "sre", "adaptors")


def ensure_node_modules(npm: str | None = None) -> None:
    """``npm ci`` when node_modules/ is missing or older than the lock file (as the Makefile does)."""
    lock = ROOT / "package-lock.json"
    if NODE_STAMP.is_file() and NODE_STAMP.stat().st_mtime >= lock.stat().st_mtime:
        return
    npm = npm or shutil.which("npm")
    if npm is None:
        raise RuntimeError("npm is not installed: the site's browser scripts come from the npm registry")
    subprocess.run(
        [npm, "ci", "--no-audit", "--no-fund", "--ignore-scripts"], cwd=ROOT, check=True, stdin=subprocess.DEVNULL
    )
    NODE_STAMP.touch()


def stage(folder: Path) -> list[Path]:
    """Copy the pages Sphinx reads into ``folder`` (emptied first); returns the notebooks staged."""
    if folder.exists():
        shutil.rmtree(folder)
    folder.mkdir(parents=True)
    for page in sorted(HERE.glob("*.md")):
        shutil.copy2(page, folder / page.name)
    notebooks = []
    for source in SOURCES:
        for notebook in sorted((ROOT / source).glob("*.ipynb")):
            target = folder / source / notebook.name
            target.parent.mkdir(exist_ok=True)
            shutil.copy2(notebook, target)
            notebooks.append(target)
    return notebooks


WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"
# A widget view in a built page, with the picture a previous build put before it (Sphinx leaves an
# unchanged page as it was, so the step must not add a second one).
VIEW_TAG = re.compile(
    r'(?:<img class="jupyter-widget" [^>]*/>)?'
    r'(<script type="application/vnd\.jupyter\.widget-view\+json">(\{.*?\})</script>)',
    re.S,
)


def panel_pictures(notebook: Path) -> dict[str, bytes]:
    """The PNG stored with each widget view of a notebook, by the view's model id."""
    pictures = {}
    for cell in json.loads(notebook.read_text(encoding="utf-8"))["cells"]:
        for output in cell.get("outputs", []):
            data = output.get("data", {})
            if WIDGET_VIEW in data and "image/png" in data:
                png = data["image/png"]
                pictures[data[WIDGET_VIEW]["model_id"]] = base64.b64decode(
                    "".join(png) if isinstance(png, list) else png
                )
    return pictures


def add_panel_pictures(out: Path, source: Path, notebooks: list[Path]) -> int:
    """Put each panel's stored PNG before its widget view in the built pages; returns how many."""
    added = 0
    for notebook in notebooks:
        page = out / notebook.relative_to(source).with_suffix(".html")
        pictures = panel_pictures(notebook)
        if not pictures or not page.is_file():
            continue
        images = out / "_images"
        images.mkdir(exist_ok=True)

        def with_picture(match, page=page, pictures=pictures, images=images):
            nonlocal added
            model = json.loads(html.unescape(match.group(2))).get("model_id")
            if model not in pictures:
                return match.group(1)
            picture = images / f"panel-{model}.png"
            picture.write_bytes(pictures[model])
            added += 1
            src = os.path.relpath(picture, page.parent).replace(os.sep, "/")
            alt = "the panel as it was saved (a static picture)"
            return f'<img class="jupyter-widget" src="{src}" alt="{alt}"/>' + match.group(1)

        text = page.read_text(encoding="utf-8")
        page.write_text(VIEW_TAG.sub(with_picture, text), encoding="utf-8")
    return added


def copy_scripts(out: Path) -> None:
    """The local copies of the browser scripts, into ``out/_static/``."""
    static = out / "_static"
    for source, destination in WIDGET_FILES:
        (static / destination).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(NODE_MODULES / source, static / destination)
    shutil.copy2(HERE / "widgets-setup.js", static / "widgets" / "widgets-setup.js")
    for path in (NODE_MODULES / EMBED_DIST).iterdir():
        if path.name == "embed-amd.js" or path.suffix in EMBED_KEEP:
            shutil.copy2(path, static / "widgets" / path.name)
    mathjax = static / "mathjax"
    if mathjax.exists():
        shutil.rmtree(mathjax)
    mathjax.mkdir()
    for name in MATHJAX_FILES:
        shutil.copy2(NODE_MODULES / MATHJAX / name, mathjax / name)
    for name in MATHJAX_DIRS:
        shutil.copytree(NODE_MODULES / MATHJAX / name, mathjax / name)
    shutil.copy2(NODE_MODULES / "mathjax" / "LICENSE", mathjax / "LICENSE")


def build(out: Path | str = ROOT / "_build" / "site", *, work: Path | str | None = None, quiet: bool = True) -> Path:
    """Build the site into ``out``; ``work`` holds the staged pages and Sphinx's doctrees
    (default: ``out``'s siblings ``site-src`` and ``site-doctrees``). Returns ``out``."""
    out = Path(out).resolve()
    work = Path(work).resolve() if work is not None else out.parent
    ensure_node_modules()
    source = work / f"{out.name}-src"
    notebooks = stage(source)
    command = [sys.executable, "-m", "sphinx", "-b", "html", "-c", str(HERE), "-d", str(work / f"{out.name}-doctrees")]
    command += ["-q"] if quiet else []
    command += [str(source), str(out)]
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
    subprocess.run(command, cwd=ROOT, check=True, env=env, stdin=subprocess.DEVNULL)
    add_panel_pictures(out, source, notebooks)
    copy_scripts(out)
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", nargs="?", default=str(ROOT / "_build" / "site"), help="the site's folder")
    parser.add_argument("-v", "--verbose", action="store_true", help="Sphinx's progress, not only its warnings")
    args = parser.parse_args(argv)
    start = time.monotonic()
    out = build(args.out, quiet=not args.verbose)
    pages = sum(1 for page in out.rglob("*.html") if "_static" not in page.relative_to(out).parts)
    size = sum(p.stat().st_size for p in out.rglob("*") if p.is_file())
    seconds = time.monotonic() - start
    print(f"site: {pages} pages, {size / 1e6:.0f} MB in {seconds:.0f} s; open {out / 'index.html'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
