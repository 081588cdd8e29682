"""The lessons (``chapters/0[1-8]-*.ipynb``) as a student reads them (issue 20).

* each one's markdown prose is at most ``MAX_WORDS`` word tokens (whitespace-separated), about 90
  minutes of reading and running, exercises apart;
* none speaks of the developers' side: ``rl.sized``, ``light=``, ``tests/`` or a "backend", in
  markdown or code (the thesis archaeology and the sizing live in ``replication/`` and
  ``rlbook/figures``);
* every relative link from a notebook of ``chapters/`` or ``replication/`` to another notebook
  resolves to a file that exists.

A lesson not yet done is marked ``xfail(strict=True)``: add its number to ``SHORTENED`` (word
budget) or ``CLEAN`` (developer talk) when it passes, and strict xfail fails the moment it passes
without being added.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from urllib.parse import unquote, urlparse

import pytest

ROOT = Path(__file__).resolve().parent.parent
LESSONS = sorted((ROOT / "chapters").glob("0[1-8]-*.ipynb"))
MAX_WORDS = 4000
SHORTENED = {"01", "02", "03", "04", "05", "06", "07", "08"}  # the lessons already within MAX_WORDS
CLEAN = {"01", "02", "03", "04", "05", "06", "07", "08"}  # the lessons already free of developer talk
NOT_YET = pytest.mark.xfail(strict=True, reason="not yet shortened (issue 20)")
FORBIDDEN = {
    "rl.sized": re.compile(r"rl\.sized"),
    "light=": re.compile(r"\blight\s*="),
    "tests/": re.compile(r"\btests/"),
    "backend": re.compile(r"backend", re.IGNORECASE),
}
LINK = re.compile(r"\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")  # the target of [text](target)


def _cells(path: Path) -> list:
    return json.loads(path.read_text(encoding="utf-8"))["cells"]


def _source(cell) -> str:
    source = cell["source"]
    return source if isinstance(source, str) else "".join(source)


def _lesson_params(done):
    return [pytest.param(path, id=path.stem, marks=() if path.name[:2] in done else NOT_YET) for path in LESSONS]


def markdown_words(path: Path) -> int:
    """The word tokens of a notebook's markdown cells: ``len(re.findall(r"\\w+", source))`` summed (so
    "S&B's fig. 8.4" is five tokens: a count that splits at punctuation, as a reviewer's does)."""
    return sum(len(re.findall(r"\w+", _source(c))) for c in _cells(path) if c["cell_type"] == "markdown")


def test_every_lesson_is_found():
    assert [p.name[:2] for p in LESSONS] == [f"{n:02d}" for n in range(1, 9)]


@pytest.mark.parametrize("lesson", _lesson_params(SHORTENED))
def test_lesson_prose_within_word_budget(lesson):
    words = markdown_words(lesson)
    assert words <= MAX_WORDS, f"{lesson.name}: {words} word tokens of markdown, at most {MAX_WORDS}"


@pytest.mark.parametrize("lesson", _lesson_params(CLEAN))
def test_lesson_has_no_developer_talk(lesson):
    found = []
    for i, cell in enumerate(_cells(lesson)):
        if cell["cell_type"] not in ("markdown", "code"):
            continue
        text = _source(cell)
        found += [
            f"cell {i} ({cell['cell_type']}): {name!r}" for name, pattern in FORBIDDEN.items() if pattern.search(text)
        ]
    assert found == [], f"{lesson.name} speaks of the developers' side: " + "; ".join(found)


def _notebook_links(path: Path) -> list:
    """The relative links to notebooks in ``path``'s markdown cells: ``(cell index, target)``."""
    links = []
    for i, cell in enumerate(_cells(path)):
        if cell["cell_type"] != "markdown":
            continue
        for target in LINK.findall(_source(cell)):
            url = urlparse(target)
            if url.scheme or url.netloc or target.startswith("#"):
                continue  # a web address, or an anchor in the same notebook
            if unquote(url.path).endswith(".ipynb"):
                links.append((i, unquote(url.path)))
    return links


LINKING = sorted((ROOT / "chapters").glob("*.ipynb")) + sorted((ROOT / "replication").glob("*.ipynb"))


@pytest.mark.parametrize("notebook", LINKING, ids=[f"{p.parent.name}/{p.stem}" for p in LINKING])
def test_links_to_notebooks_resolve(notebook):
    broken = [
        f"cell {i}: {target}" for i, target in _notebook_links(notebook) if not (notebook.parent / target).is_file()
    ]
    assert broken == [], f"{notebook.relative_to(ROOT)} links to notebooks that do not exist: " + "; ".join(broken)


def test_link_pattern_reads_markdown_links():
    text = "see [the replication](../replication/01-introduction.ipynb#seeds) and [B](B-methodology.ipynb)"
    assert LINK.findall(text) == ["../replication/01-introduction.ipynb#seeds", "B-methodology.ipynb"]


STORED = LINKING + sorted((ROOT / "solutions").glob("*.ipynb"))


@pytest.mark.parametrize("notebook", STORED, ids=[f"{p.parent.name}/{p.stem}" for p in STORED])
def test_no_stored_output_is_an_empty_or_redrawn_stderr_box(notebook):
    # A progress bar's carriage returns, or a warning filtered to nothing, leave a red box with no
    # message (or a half-drawn bar) in the stored notebook and on the site.
    bad = [
        f"cell {i}"
        for i, cell in enumerate(_cells(notebook))
        for out in cell.get("outputs", [])
        if out.get("output_type") == "stream"
        and out.get("name") == "stderr"
        and (not "".join(out["text"]).strip() or "\r" in "".join(out["text"]))
    ]
    assert bad == [], f"{notebook.relative_to(ROOT)}: empty or redrawn stderr outputs in " + ", ".join(bad)
