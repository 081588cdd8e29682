r"""Findings and verdicts: what the thesis claims for a figure, what rlbook measured, how sure that
is, and whether it reproduces the claim. The chapters' verdict tables and ``rlbook figures
--all``'s ``REPORT.md`` and ``verdicts.json`` all come from here.

A chapter module registers, for one or more figures, a *study*: the experiment behind them, the
function that turns its data into findings, and the scale the thesis used::

    @findings("4.11", experiment=large_maze_comparison, thesis_scale=dict(runs=10, episodes=1000))
    def large_maze_findings(cmp) -> list[Finding]:
        steps = {k: r.steps.sum(axis=1) for k, r in cmp.items()}      # one total per run
        e = compared("frequency", steps["frequency"], "Boltzmann", steps["Boltzmann"],
                     expect="lower", metric="total steps", episodes="episodes 1-1,000")
        return [Finding("frequency-based beats Boltzmann", thesis="fig 4.11",
                        measured=e.text, verdict=by_rule(e), evidence=e)]

Each finding has a ``kind``: ``"thesis"`` (a claim of the thesis, the only kind tallied as
reproduced), ``"book"`` (Sutton & Barto's) or ``"course"`` (a check of the course's own reading,
set-up or addition, shown apart and never called reproduced). A finding that compares settings
carries its evidence, :func:`compared` (the Welch interval of a difference of per-run values), and
its verdict follows :data:`RULE` (:func:`by_rule`): yes, no, or not shown at this scale. An exact
claim carries the numbers it was checked against (:class:`Exact`).

Verdicts are judged once, at the thesis's scale, into one store (:data:`STORE`, written by
``rlbook figures --all --store`` and re-checked by a test). A chapter shows the stored verdicts,
``figures.verdicts("4.11")``; a table from a chapter's own light-scale data,
``figures.verdicts("4.11", data)``, is labelled a preview.
"""

from __future__ import annotations

import dataclasses
import datetime
import os
import platform
import re
import subprocess
from collections.abc import Callable
from pathlib import Path

THESIS_FIGURES = (
    *("2.3", "2.5", "2.6", "2.7", "2.8"),
    *(f"3.{n}" for n in range(1, 8)),
    *(f"4.{n}" for n in range(1, 12)),
    *("5.1", "5.2", "5.3"),
    *("6.1", "6.4", "6.6", "6.7", "6.8", "6.9", "6.10"),
    *("7.2", "7.3", "7.4", "7.5"),
)
"""The figures ``../shared/thesis/EXPERIMENTS.md`` asks the course to reproduce (a test keeps the
two in step): the report covers each of them."""

LEVELS = ("yes", "partly", "no", "not shown")
KINDS = ("thesis", "book", "course")
"""``thesis``: a claim of the thesis; ``book``: a claim of Sutton & Barto's book that a chapter
checks; ``course``: a check of the course's own reading, set-up or addition. Only thesis findings
are tallied as reproduced."""
_LABEL = {"yes": "reproduced", "partly": "partly", "no": "no", "not shown": "not shown at this scale"}
_COURSE_LABEL = {"yes": "holds", "partly": "partly holds", "no": "fails", "not shown": "not shown at this scale"}
RULE = (
    "A comparison is judged by the 95 % Welch interval of the difference of per-run values: "
    "reproduced when it excludes 0 in the thesis's direction, no when it excludes 0 the other way, "
    "otherwise not shown at this scale; a finding with several comparisons is partly reproduced when "
    "some but not all are."
)
"""The rule every compared finding follows (the report and the chapters state it)."""


@dataclasses.dataclass(frozen=True)
class Verdict:
    """One of :data:`LEVELS` and why."""

    level: str
    why: str = ""

    def __post_init__(self):
        if self.level not in LEVELS:
            raise ValueError(f"level must be one of {', '.join(LEVELS)}, got {self.level!r}")

    def label(self, kind: str = "thesis") -> str:
        return (_COURSE_LABEL if kind == "course" else _LABEL)[self.level]

    def __str__(self) -> str:
        return self.label() + (f": {self.why}" if self.why else "")


def yes(why: str = "") -> Verdict:
    return Verdict("yes", why)


def partly(why: str = "") -> Verdict:
    return Verdict("partly", why)


def no(why: str = "") -> Verdict:
    return Verdict("no", why)


def not_shown(why: str = "") -> Verdict:
    return Verdict("not shown", why)


def judge(condition, *, otherwise: Verdict, why: str = "") -> Verdict:
    """``yes(why)`` when ``condition`` holds, else ``otherwise``."""
    return yes(why) if condition else otherwise


# -- evidence --------------------------------------------------------------------------------------


def _plain(value):
    """``value`` with NumPy scalars and arrays turned into JSON's numbers and lists."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if hasattr(value, "tolist"):
        return _plain(value.tolist())
    if isinstance(value, bool | int | str) or value is None:
        return value
    if isinstance(value, float):
        return value
    raise TypeError(f"evidence must be numbers, text, lists or dicts, got {type(value).__name__}")


@dataclasses.dataclass(frozen=True)
class Compared:
    """The evidence of one comparison: ``a``'s per-run ``metric`` against ``b``'s, the thesis saying
    that a's is ``expect`` ("higher" or "lower") than b's, and the difference with its interval
    (``rl.stats.difference``, Welch). Make it with :func:`compared`."""

    a: str
    b: str
    metric: str
    expect: str
    difference: object  # rl.stats.Difference
    episodes: str

    @property
    def level(self) -> str:
        """The rule (:data:`RULE`): yes, no or not shown, from the interval alone."""
        d = self.difference
        if not d.excludes_zero:
            return "not shown"
        higher = d.low > 0.0
        return "yes" if higher == (self.expect == "higher") else "no"

    @property
    def text(self) -> str:
        d = self.difference
        return _evidence_line(self.as_dict()) + f" ({d.n_a} vs {d.n_b} runs, {self.episodes})"

    def as_dict(self) -> dict:
        d = self.difference
        return {
            "type": "difference",
            "a": self.a,
            "b": self.b,
            "metric": self.metric,
            "thesis expects a's to be": self.expect,
            "episodes": self.episodes,
            "mean": float(d.mean),
            "low": float(d.low),
            "high": float(d.high),
            "confidence": float(d.confidence),
            "p_value": float(d.p_value),
            "prob_improvement": float(d.prob_improvement),
            "runs_a": int(d.n_a),
            "runs_b": int(d.n_b),
            "method": d.method,
            "result": self.level,
        }


@dataclasses.dataclass(frozen=True)
class Exact:
    """The evidence of an exact claim (a value, a fixed point, a property of a table): the numbers
    measured and what they were checked against."""

    values: dict
    against: str = ""

    def as_dict(self) -> dict:
        return {"type": "exact", "values": _plain(dict(self.values)), "against": self.against}


def _num(x) -> str:
    from ..stats import _number

    return _number(float(x))


def compared(a: str, a_values, b: str, b_values, *, expect: str, metric: str, episodes: str) -> Compared:
    """The evidence that ``a``'s ``metric`` is ``expect`` ("higher" or "lower") than ``b``'s, from
    one value per run of each (``a_values``, ``b_values``: never pooled episodes). ``episodes``
    says which episodes each run's value covers, e.g. "episodes 1-1,000, total"."""
    from ..stats import difference

    if expect not in ("higher", "lower"):
        raise ValueError(f"expect must be 'higher' or 'lower', got {expect!r}")
    d = difference(a_values, b_values, better=expect)
    return Compared(str(a), str(b), str(metric), expect, d, str(episodes))


def by_rule(*evidence: Compared, why: str = "") -> Verdict:
    """The verdict of a finding whose claim is the comparisons ``evidence`` (:data:`RULE`): yes when
    every one is, no when every one that is decided goes the other way, partly when some are yes,
    and not shown when none is decided."""
    if not evidence:
        raise ValueError("by_rule needs at least one comparison")
    levels = [e.level for e in evidence]
    if all(level == "yes" for level in levels):
        return yes(why)
    if "yes" in levels:
        return partly(why or f"{levels.count('yes')} of {len(levels)} comparisons decided in the thesis's direction")
    if "no" in levels:
        return no(why or "the interval excludes 0 the other way")
    return not_shown(why or "the interval includes 0")


@dataclasses.dataclass(frozen=True)
class Finding:
    """A claim (of the thesis, the book, or the course itself: ``kind``) and what rlbook measured
    for it. ``reading`` names the reading chosen where the text lost digits (empty when nothing had
    to be read). ``evidence``: the :class:`Compared` differences or :class:`Exact` numbers the
    verdict was judged from."""

    finding: str
    thesis: str
    measured: str
    verdict: Verdict
    reading: str = ""
    kind: str = "thesis"
    evidence: tuple = ()

    def __post_init__(self):
        if not isinstance(self.verdict, Verdict):
            raise TypeError(f"verdict must be made with yes(), partly(), no() or not_shown(), got {self.verdict!r}")
        if self.kind not in KINDS:
            raise ValueError(f"kind must be one of {', '.join(KINDS)}, got {self.kind!r}")
        if isinstance(self.evidence, Compared | Exact):
            object.__setattr__(self, "evidence", (self.evidence,))
        for e in self.evidence:
            if not isinstance(e, Compared | Exact):
                raise TypeError(f"evidence must be Compared or Exact items, got {type(e).__name__}")


@dataclasses.dataclass(frozen=True)
class Study:
    """The experiment behind one or more figures, and the findings it supports."""

    name: str
    figures: tuple
    findings: Callable  # data -> list[Finding]
    experiment: Callable | None  # **scale -> data; None: the recipes and findings compute alone
    thesis_scale: dict
    reading: str
    scale: Callable | None  # data -> a description of its scale, such as "20 runs x 1,000 episodes"

    def run(self, **overrides):
        """The study's data at the thesis's scale (with ``overrides``), or None without an experiment."""
        if self.experiment is None:
            return None
        return self.experiment(**{**self.thesis_scale, **overrides})

    def describe(self, data) -> str:
        if self.scale is not None:
            return self.scale(data)
        return describe_scale(data)


STUDIES: dict = {}
"""Study name (its findings function's name) -> :class:`Study`."""
BY_FIGURE: dict = {}
"""Thesis figure number -> the :class:`Study` whose findings cover it."""


def findings(*numbers, experiment=None, thesis_scale=None, reading="", scale=None):
    """Decorator: register the decorated ``data -> list[Finding]`` function as the findings of the
    thesis figures ``numbers``. ``experiment(**thesis_scale)`` computes the data the report uses
    (and the figures' recipes draw); ``scale(data)`` describes its scale (default: its ``runs``
    and ``episodes``)."""
    keys = tuple(str(n) for n in numbers)
    if not keys:
        raise ValueError("findings() needs at least one figure number")

    def register(function):
        for key in keys:
            if key in BY_FIGURE:
                raise ValueError(f"figure {key} already has findings, {BY_FIGURE[key].name}")
        study = Study(
            # "ch4.max_boltzmann_findings": two chapters may use the same function name.
            name=f"{function.__module__.rsplit('.', 1)[-1]}.{function.__name__}",
            figures=keys,
            findings=function,
            experiment=experiment,
            thesis_scale=dict(thesis_scale or {}),
            reading=reading,
            scale=scale,
        )
        if study.name in STUDIES:
            raise ValueError(f"a study named {study.name} is already registered")
        STUDIES[study.name] = study
        for key in keys:
            BY_FIGURE[key] = study
        return function

    return register


def describe_scale(data) -> str:
    """ "R runs x E episodes" from a data object's ``runs`` and ``episodes`` attributes, if any."""
    runs, episodes = getattr(data, "runs", None), getattr(data, "episodes", None)
    if runs is None and episodes is None:
        return "exact (no sampling)" if data is None else "as computed"
    parts = []
    if runs is not None:
        parts.append(f"{runs:,} run{'s' if runs != 1 else ''}")
    if episodes is not None:
        parts.append(f"{episodes:,} episodes")
    return " x ".join(parts)


def study_of(number) -> Study:
    key = str(number)
    if key not in BY_FIGURE:
        raise ValueError(
            f"figure {key} has no registered findings; those with findings: {', '.join(sorted(BY_FIGURE))}"
        )
    return BY_FIGURE[key]


def evaluate(number, data=None) -> list:
    """The findings of figure ``number``'s study from ``data`` (computed at the thesis's scale when
    None and the study has an experiment)."""
    study = study_of(number)
    if data is None:
        data = study.run()
    rows = list(study.findings(data))
    for row in rows:
        if not isinstance(row, Finding):
            raise TypeError(f"{study.name} must return Finding rows, got {type(row).__name__}")
    return rows


def scale_of(study: Study, data) -> dict:
    """The runs and episodes behind ``data`` (None for an exact study), as the store records them."""
    runs = getattr(data, "runs", None) if data is not None else None
    episodes = getattr(data, "episodes", None) if data is not None else None
    if runs is None:
        runs = study.thesis_scale.get("runs") if data is not None else None
    if episodes is None:
        episodes = study.thesis_scale.get("episodes") if data is not None else None
    plain = lambda v: int(v) if isinstance(v, int | float) and not isinstance(v, bool) else None  # noqa: E731
    return {"runs": plain(runs), "episodes": plain(episodes)}


def entries(study: Study, rows, data) -> list:
    """The store's entries (plain dicts, JSON-ready) of one study's findings ``rows``."""
    head = {"figure": ", ".join(study.figures), "study": study.name}
    return [head | _row_entry(row, study.describe(data), **scale_of(study, data)) for row in rows]


def _evidence_line(e: dict) -> str:
    """One item of evidence (its ``as_dict()``) in words, as the tables' evidence column shows it."""
    if e["type"] == "difference":
        return f"{e['a']} − {e['b']} ({e['metric']}): {_num(e['mean'])} [{_num(e['low'])}, {_num(e['high'])}]"
    shown = ", ".join(f"{k} = {_num(v) if isinstance(v, float) else v}" for k, v in e["values"].items())
    return shown + (f" (against {e['against']})" if e["against"] else "")


def _evidence_text(entry) -> str:
    return "; ".join(_evidence_line(e) for e in entry["evidence"])


class VerdictTable:
    """Findings as tables, thesis (and book) findings apart from the course's own checks: Markdown
    in a notebook, plain text elsewhere. ``judged`` says at what scale: ``"thesis"`` for entries
    from the store (judged at the thesis's scale), ``"preview"`` for a chapter's light-scale data,
    which the caption labels as a preview, never as a verdict."""

    def __init__(self, rows, scale: str, thesis_scale: str = "", reading: str = "", *, judged: str = "preview",
                 figure: str = ""):  # fmt: skip
        if judged not in ("thesis", "preview"):
            raise ValueError(f"judged must be 'thesis' or 'preview', got {judged!r}")
        self.rows = [r if isinstance(r, dict) else _row_entry(r, scale) for r in rows]
        self.scale, self.thesis_scale, self.reading, self.judged = scale, thesis_scale, reading, judged
        self.figure = figure

    def levels(self, kind=None) -> list:
        """The verdict levels of the rows (of one ``kind`` when given), in order."""
        return [r["verdict"] for r in self.rows if kind is None or r["kind"] == kind]

    def caption(self) -> str:
        if self.judged == "thesis" and self.scale.startswith("exact"):
            text = "Exact (no sampling): judged from the replication store (`rlbook figures --all`)"
        elif self.judged == "thesis":
            text = f"Judged at the thesis's scale ({self.scale}), from the replication store (`rlbook figures --all`)"
        else:
            text = f"**Preview** at this chapter's scale ({self.scale}): not a verdict"
            if self.thesis_scale:
                text += f"; the verdicts are judged at the thesis's scale, {self.thesis_scale}"
            if self.figure:
                text += f' (`figures.verdicts("{self.figure}")`)'
        if self.reading:
            text += f". Reading: {self.reading}"
        if any(r["evidence"] and r["evidence"][0]["type"] == "difference" for r in self.rows):
            text += ". " + RULE
        return text if text.endswith(".") else text + "."

    def _groups(self):
        thesis = [r for r in self.rows if r["kind"] != "course"]
        course = [r for r in self.rows if r["kind"] == "course"]
        return thesis, course

    def markdown(self) -> str:
        thesis, course = self._groups()
        lines = []
        if thesis:
            lines += ["| finding | claimed by | measured | evidence | verdict |", "|---|---|---|---|---|"]
            for r in thesis:
                verdict = f"**{_LABEL[r['verdict']]}**" + (f": {r['why']}" if r["why"] else "")
                measured = r["measured"] + (f" (reading: {r['reading']})" if r["reading"] else "")
                source = ("S&B: " if r["kind"] == "book" else "") + r["thesis"]
                cells = (r["claim"], source, measured, _evidence_text(r), verdict)
                lines.append("| " + " | ".join(_cell(c) for c in cells) + " |")
        if course:
            if lines:
                lines.append("")
            lines += [
                "*The course's own checks (of its readings, set-up or additions; not tallied as reproductions):*",
                "",
                "| check | measured | evidence | result |",
                "|---|---|---|---|",
            ]
            for r in course:
                result = f"**{_COURSE_LABEL[r['verdict']]}**" + (f": {r['why']}" if r["why"] else "")
                cells = (r["claim"], r["measured"], _evidence_text(r), result)
                lines.append("| " + " | ".join(_cell(c) for c in cells) + " |")
        return "\n".join(lines) + "\n\n*" + _cell(self.caption()) + "*"

    _repr_markdown_ = markdown

    def __str__(self) -> str:
        out = []
        thesis, course = self._groups()
        for title, group, labels in (("findings", thesis, _LABEL), ("the course's own checks", course, _COURSE_LABEL)):
            if not group:
                continue
            out.append(f"{title}:")
            for r in group:
                verdict = labels[r["verdict"]] + (f": {r['why']}" if r["why"] else "")
                out.append(f"- {r['claim']}\n    claim:    {r['thesis']}\n    measured: {r['measured']}")
                if r["evidence"]:
                    out.append(f"    evidence: {_evidence_text(r)}")
                out.append(f"    verdict:  {verdict}")
                if r["reading"]:
                    out.append(f"    reading:  {r['reading']}")
        out.append(self.caption())
        return "\n".join(out)

    __repr__ = __str__


def _row_entry(row: Finding, scale: str, **counts) -> dict:
    """A finding as a store entry (JSON-ready); ``counts``: its runs and episodes, when known."""
    return {
        "claim": row.finding,
        "thesis": row.thesis,
        "measured": row.measured,
        "kind": row.kind,
        "verdict": row.verdict.level,
        "why": row.verdict.why,
        "reading": row.reading,
        "scale": scale,
        **counts,
        "evidence": [e.as_dict() for e in row.evidence],
    }


def _cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def thesis_scale_text(study: Study) -> str:
    if not study.thesis_scale:
        return ""
    runs, episodes = study.thesis_scale.get("runs"), study.thesis_scale.get("episodes")
    if runs is None and episodes is None:
        return ", ".join(f"{k} = {v}" for k, v in study.thesis_scale.items())
    return describe_scale(type("Scale", (), {"runs": runs, "episodes": episodes})())


# -- the verdict store -----------------------------------------------------------------------------

STORE = Path(__file__).with_name("verdicts.json")
"""The committed store: every finding judged at the thesis's scale by ``rlbook figures --all``
(tests/test_verdict_store.py re-computes it and requires the same numbers)."""


def read_store(path=None) -> list:
    """The entries of a verdict store (default: the committed one)."""
    import json

    path = Path(path or STORE)
    if not path.exists():
        raise FileNotFoundError(
            f"no verdict store at {path}; write it with `rlbook figures --all --store` (the thesis's scale)"
        )
    data = json.loads(path.read_text())
    if not isinstance(data, dict) or "findings" not in data:
        raise ValueError(f"{path} is not a verdict store (no 'findings' list)")
    return data["findings"]


def _study_order(entry):
    return _thesis_order(entry["figure"].split(", ")[0])


def store_text(found: list) -> str:
    """The store's JSON text: sorted by figure, stable, every float written exactly (repr)."""
    import json

    ordered = sorted(found, key=lambda e: (_study_order(e), e["study"]))  # stable within a study
    return json.dumps({"rule": RULE, "findings": ordered}, indent=1, ensure_ascii=False, sort_keys=False) + "\n"


def write_store(path, found: list, *, merge: bool = False) -> Path:
    """Write ``found`` (store entries) to ``path``; with ``merge``, replace only the studies they
    cover and keep the others (under a lock, so two authors' runs cannot lose each other's)."""
    import fcntl

    path = Path(path)
    lock = path.with_suffix(".lock")
    with open(lock, "w") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        kept = []
        if merge and path.exists():
            new = {e["study"] for e in found}
            kept = [e for e in read_store(path) if e["study"] not in new]
        tmp = path.with_suffix(".json.tmp")
        tmp.write_text(store_text(kept + list(found)))
        tmp.replace(path)
    lock.unlink(missing_ok=True)
    return path


def judged(number, *, path=None) -> list:
    """The stored entries of figure ``number``'s study (judged at the thesis's scale)."""
    study = study_of(number)
    rows = [e for e in read_store(path) if e["study"] == study.name]
    if not rows:
        raise ValueError(
            f"the verdict store has no findings for figure {number} ({study.name}); "
            f"run `rlbook figures --only {study.figures[0]} --store`"
        )
    return rows


def verdicts(number, data=None, *, scale: str | None = None) -> VerdictTable:
    """The verdict table of figure ``number``. Without ``data``: the stored verdicts, judged at the
    thesis's scale (what a chapter shows). With ``data`` (a chapter's light-scale run): the same
    findings computed from it, labelled as a preview, never as a verdict. ``scale`` overrides the
    description of the data's scale."""
    study = study_of(number)
    if data is None:
        rows = judged(number)
        return VerdictTable(rows, rows[0]["scale"], reading=study.reading, judged="thesis")
    rows = evaluate(number, data)
    return VerdictTable(rows, scale or study.describe(data), thesis_scale_text(study), study.reading,
                        judged="preview", figure=str(number))  # fmt: skip


def judge_study(study: Study, overrides=None) -> tuple:
    """``(data, entries)``: one study computed at the thesis's scale (with the ``overrides`` it takes)
    and its findings as store entries."""
    data = None
    if study.experiment is not None:
        applicable = {k: v for k, v in (overrides or {}).items() if k in study.thesis_scale}
        data = study.run(**applicable)
    rows = evaluate(study.figures[0], data)
    return data, entries(study, rows, data)


# -- the replication report ------------------------------------------------------------------------


def _thesis_order(number):
    """Thesis figures in their order ("2.3" < "2.10"), then the other keys ("S&B 8.2", "closing")."""
    parts = str(number).split(".")
    if all(p.isdigit() for p in parts):
        return (0, *map(int, parts))
    return (1, str(number))


def expected_figures(experiments_md: Path) -> list:
    """Every figure number that ``EXPERIMENTS.md`` asks to reproduce ("Fig 2.5", "Figs 4.1-4.4")."""
    text = Path(experiments_md).read_text()
    out = set()
    for m in re.finditer(r"Figs? (\d+)\.(\d+)(?:\s*-\s*(?:(\d+)\.)?(\d+))?", text):
        chapter, first = int(m.group(1)), int(m.group(2))
        last = int(m.group(4)) if m.group(4) else first
        if m.group(3) and int(m.group(3)) != chapter:
            continue
        if chapter < 2:  # "Fig 8.2 of their book" and the like are not the thesis's
            continue
        out.update(f"{chapter}.{n}" for n in range(first, last + 1))
    return sorted(out, key=_thesis_order)


def _machine() -> str:
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, timeout=5, check=False
        ).stdout.strip()
    except OSError:
        commit = ""
    return f"{platform.node()} ({platform.machine()}, {platform.python_version()})" + (
        f", commit {commit}" if commit else ""
    )


def _scale_statement(overrides, note) -> list:
    """The header's lines on scale: a warning when ``overrides`` shrank the studies, and ``note``."""
    lines = []
    if overrides:
        settings = ", ".join(f"{k} = {v}" for k, v in sorted(overrides.items()))
        lines.append(
            f"**Not at the thesis's scale.** Every study that takes them ran with {settings}; "
            "its verdicts show that the pipeline works, not whether the thesis's claims reproduce."
        )
    if note:
        lines.append(" ".join(str(note).split()))
    return [line for text in lines for line in (text, "")]


def _report_study(study, numbers_here, overrides, out, dpi, bar, sections, summary, found):
    """Draw the figures of one study (or one figure without findings) and add its report section
    and its store entries (to ``found``)."""
    import matplotlib.pyplot as plt

    from . import FIGURES

    data = None
    if study is not None and study.experiment is not None:
        applicable = {k: v for k, v in (overrides or {}).items() if k in study.thesis_scale}
        data = study.run(**applicable)
    images = []
    for n in numbers_here:
        if n not in FIGURES:  # findings without a picture of their own
            if bar is not None:
                bar.update(1)
            continue
        fig = FIGURES[n](data) if data is not None else FIGURES[n]()
        name = f"fig-{n}.png"
        fig.savefig(out / name, dpi=dpi)
        plt.close(fig)
        images.append((n, name))
        if bar is not None:
            bar.update(1)
    if study is None:
        for n, name in images:
            sections.append(f"## Figure {n}\n\n![figure {n}]({name})\n\nNo findings are registered for this figure.\n")
            summary.append((n, "-", "no findings registered", "-"))
        return
    rows = entries(study, evaluate(numbers_here[0], data), data)
    found.extend(rows)
    table = VerdictTable(rows, study.describe(data), thesis_scale_text(study), study.reading,
                         judged="preview" if overrides else "thesis")  # fmt: skip
    title = ", ".join(numbers_here)
    body = [f"## Figure{'s' if len(numbers_here) > 1 else ''} {title}", ""]
    body += [f"![figure {n}]({name})" for n, name in images]
    body += ["", table.markdown(), ""]
    sections.append("\n".join(body))
    summary.append((title, *_tally(rows)))


def _tally(rows) -> tuple:
    """``(thesis findings, their verdicts, the course's and book's checks)`` as report cells."""
    thesis = [r["verdict"] for r in rows if r["kind"] == "thesis"]
    counts = ", ".join(f"{thesis.count(level)} {_LABEL[level]}" for level in LEVELS if level in thesis) or "-"
    checks = []
    for kind, labels, name in (("course", _COURSE_LABEL, "course"), ("book", _LABEL, "book")):
        levels = [r["verdict"] for r in rows if r["kind"] == kind]
        if levels:
            shown = ", ".join(f"{levels.count(level)} {labels[level]}" for level in LEVELS if level in levels)
            checks.append(f"{name}: {shown}")
    return str(len(thesis)), counts, "; ".join(checks) or "-"


def write_report(out_dir, *, numbers=None, overrides=None, progress=True, dpi=100, note="", errors=None) -> Path:
    """Draw every figure (or ``numbers``) into ``out_dir`` and write ``out_dir/REPORT.md``: per
    figure its findings at the thesis's scale, and ``out_dir/verdicts.json``: every finding with
    its kind, verdict, scale and evidence (the store's format, :func:`read_store`). ``overrides``
    (a dict) replaces scale settings in every study that takes them (tests use it for a quick
    report); the report's header then says that it is not at the thesis's scale. ``note`` is a
    statement added to the header (``rlbook figures --quick`` says there why). ``errors``: a list
    to collect ``(figures, reason)`` of the studies that raised, each reported as failed while the
    rest go on; None (the default) raises.
    Returns the report's path."""
    from . import FIGURES

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if not out.is_dir():
        raise ValueError(f"{out} is not a folder")
    # Every figure with a recipe, and the studies registered under keys without one ("closing").
    every = set(FIGURES) | set(BY_FIGURE)
    wanted = sorted(every if numbers is None else [str(n) for n in numbers], key=_thesis_order)
    for n in wanted:
        if n not in every:
            raise ValueError(f"no recipe or findings for figure {n}")
    studies, order = {}, []
    for n in wanted:
        study = BY_FIGURE.get(n)
        key = study.name if study else f"figure {n}"
        if key not in studies:
            studies[key] = (study, [])
            order.append(key)
        studies[key][1].append(n)

    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(wanted), desc="figures", unit="fig")
    sections, summary, found = [], [], []
    # One bar for the report: the runs inside the studies keep quiet (rl.run reads RLBOOK_PROGRESS).
    quiet, os.environ["RLBOOK_PROGRESS"] = os.environ.get("RLBOOK_PROGRESS"), "0"
    try:
        for key in order:
            study, numbers_here = studies[key]
            start = bar.n if bar is not None else 0
            try:
                _report_study(study, numbers_here, overrides, out, dpi, bar, sections, summary, found)
            except Exception as error:
                if errors is None:
                    raise
                # keep going: one broken recipe must not cost the hours the other figures take
                title = ", ".join(numbers_here)
                reason = " ".join(f"{type(error).__name__}: {error}".split())
                errors.append((title, reason))
                sections.append(f"## Figure{'s' if len(numbers_here) > 1 else ''} {title}\n\n**Failed**: {reason}\n")
                summary.append((title, "-", "failed", "-"))
                if bar is not None:
                    bar.update(len(numbers_here) - (bar.n - start))
    finally:
        if quiet is None:
            os.environ.pop("RLBOOK_PROGRESS", None)
        else:
            os.environ["RLBOOK_PROGRESS"] = quiet
        if bar is not None:
            bar.close()

    every = [r["verdict"] for r in found if r["kind"] == "thesis"]
    tally = ", ".join(f"{every.count(level)} {_LABEL[level]}" for level in LEVELS if level in every)
    head = [
        "# rlbook: the replication report",
        "",
        f"Written by `rlbook figures --all` on {datetime.date.today().isoformat()}, {_machine()}.",
        "Each figure below is drawn by the recipe the chapters use, from the same data as its findings;",
        "the findings are computed by the same code as the chapters' verdict tables, at the scale each",
        "section states (the thesis's, unless the command was told otherwise). Every finding, with its",
        "evidence, is also in `verdicts.json` beside this report.",
        "",
        RULE,
        "",
        *([f"It covers figures {', '.join(wanted)} only.", ""] if numbers is not None else []),
        *_scale_statement(overrides, note),
        f"**Thesis findings: {len(every)}** ({tally or 'none'}). The course's own checks and the book's claims",
        "are listed apart and not counted here.",
        "",
        "| figures | thesis findings | verdicts | the course's and book's checks |",
        "|---|---|---|---|",
        *[f"| {a} | {b} | {c} | {d} |" for a, b, c, d in summary],
        "",
    ]
    write_store(out / "verdicts.json", found)
    path = out / "REPORT.md"
    tmp = path.with_suffix(".md.tmp")
    tmp.write_text("\n".join(head + sections))
    tmp.replace(path)
    return path


__all__ = [
    "THESIS_FIGURES",
    "KINDS",
    "RULE",
    "STORE",
    "Compared",
    "Exact",
    "compared",
    "by_rule",
    "not_shown",
    "read_store",
    "write_store",
    "judged",
    "judge_study",
    "Finding",
    "Verdict",
    "Study",
    "STUDIES",
    "BY_FIGURE",
    "findings",
    "yes",
    "partly",
    "no",
    "judge",
    "verdicts",
    "evaluate",
    "describe_scale",
    "expected_figures",
    "write_report",
]
