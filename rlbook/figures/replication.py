r"""Findings and verdicts: what the thesis claims for a figure, what rlbook measured, and whether
that reproduces the claim. The chapters' verdict tables and ``rlbook figures --all``'s
``REPORT.md`` both come from here, so they cannot disagree in method; they differ only in scale.

A chapter module registers, for one or more figures, a *study*: the experiment behind them, the
function that turns its data into findings, and the scale the thesis used::

    @findings("4.2", "4.3", "4.4", experiment=epsilon_sweep, thesis_scale=dict(runs=50, episodes=1000),
              reading="the goal is worth 100 (the text lost its zeros)")
    def epsilon_findings(data) -> list[Finding]:
        tot, se = data.total("steps")
        return [Finding("an interior optimum", thesis="epsilon = 0.5 best",
                        measured=f"lowest total at epsilon = {data.best('steps'):g}",
                        verdict=partly("interior, but shallow"))]

A chapter then computes the data at its own (often smaller) scale and shows the same findings::

    data = figures.epsilon_sweep(runs=10, episodes=500)
    figures.verdicts("4.3", data)          # a table; its caption states the scale

and :func:`write_report` computes every study at the thesis's scale, draws every figure from the
same data, and writes the findings under each figure.

Verdicts are one of three levels, :func:`yes`, :func:`partly` and :func:`no`, each with an optional
reason; :func:`judge` picks ``yes`` or the fallback from a condition.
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

LEVELS = ("yes", "partly", "no")
_LABEL = {"yes": "reproduced", "partly": "partly", "no": "no"}


@dataclasses.dataclass(frozen=True)
class Verdict:
    """One of :data:`LEVELS` and why."""

    level: str
    why: str = ""

    def __post_init__(self):
        if self.level not in LEVELS:
            raise ValueError(f"level must be one of {', '.join(LEVELS)}, got {self.level!r}")

    def __str__(self) -> str:
        return _LABEL[self.level] + (f": {self.why}" if self.why else "")


def yes(why: str = "") -> Verdict:
    return Verdict("yes", why)


def partly(why: str = "") -> Verdict:
    return Verdict("partly", why)


def no(why: str = "") -> Verdict:
    return Verdict("no", why)


def judge(condition, *, otherwise: Verdict, why: str = "") -> Verdict:
    """``yes(why)`` when ``condition`` holds, else ``otherwise``."""
    return yes(why) if condition else otherwise


@dataclasses.dataclass(frozen=True)
class Finding:
    """A claim of the thesis and what rlbook measured for it. ``reading`` names the reading chosen
    where the text lost digits (empty when nothing had to be read)."""

    finding: str
    thesis: str
    measured: str
    verdict: Verdict
    reading: str = ""

    def __post_init__(self):
        if not isinstance(self.verdict, Verdict):
            raise TypeError(f"verdict must be made with yes(), partly() or no(), got {self.verdict!r}")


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


class VerdictTable:
    """Findings as a table: Markdown in a notebook, plain text elsewhere. States its scale."""

    def __init__(self, rows, scale: str, thesis_scale: str = "", reading: str = ""):
        self.rows, self.scale, self.thesis_scale, self.reading = list(rows), scale, thesis_scale, reading

    def caption(self) -> str:
        text = f"Scale here: {self.scale}"
        if self.thesis_scale and self.thesis_scale != self.scale:
            text += f" (the replication report uses the thesis's: {self.thesis_scale})"
        if self.reading:
            text += f". Reading: {self.reading}"
        return text + "."

    def markdown(self) -> str:
        lines = ["| finding | thesis | measured here | verdict |", "|---|---|---|---|"]
        for r in self.rows:
            verdict = f"**{_LABEL[r.verdict.level]}**" + (f": {r.verdict.why}" if r.verdict.why else "")
            measured = r.measured + (f" (reading: {r.reading})" if r.reading else "")
            lines.append("| " + " | ".join(_cell(c) for c in (r.finding, r.thesis, measured, verdict)) + " |")
        return "\n".join(lines) + "\n\n*" + _cell(self.caption()) + "*"

    _repr_markdown_ = markdown

    def __str__(self) -> str:
        out = []
        for r in self.rows:
            out.append(
                f"- {r.finding}\n    thesis:   {r.thesis}\n    measured: {r.measured}\n    verdict:  {r.verdict}"
            )
            if r.reading:
                out.append(f"    reading:  {r.reading}")
        out.append(self.caption())
        return "\n".join(out)

    __repr__ = __str__


def _cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def thesis_scale_text(study: Study) -> str:
    if not study.thesis_scale:
        return ""
    runs, episodes = study.thesis_scale.get("runs"), study.thesis_scale.get("episodes")
    if runs is None and episodes is None:
        return ", ".join(f"{k} = {v}" for k, v in study.thesis_scale.items())
    return describe_scale(type("Scale", (), {"runs": runs, "episodes": episodes})())


def verdicts(number, data=None, *, scale: str | None = None) -> VerdictTable:
    """The verdict table of figure ``number`` from ``data``, the table a chapter shows. ``scale``
    overrides the description of the data's scale."""
    study = study_of(number)
    if data is None:
        data = study.run()
    rows = evaluate(number, data)
    return VerdictTable(rows, scale or study.describe(data), thesis_scale_text(study), study.reading)


# -- the replication report ------------------------------------------------------------------------


def _thesis_order(number):
    return tuple(int(part) for part in number.split("."))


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


def _report_study(study, numbers_here, overrides, out, dpi, bar, sections, summary):
    """Draw the figures of one study (or one figure without findings) and add its report section."""
    import matplotlib.pyplot as plt

    from . import FIGURES

    data = None
    if study is not None and study.experiment is not None:
        applicable = {k: v for k, v in (overrides or {}).items() if k in study.thesis_scale}
        data = study.run(**applicable)
    images = []
    for n in numbers_here:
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
            summary.append((n, "-", "no findings registered"))
        return
    rows = evaluate(numbers_here[0], data)
    table = VerdictTable(rows, study.describe(data), thesis_scale_text(study), study.reading)
    title = ", ".join(n for n, _ in images)
    body = [f"## Figure{'s' if len(images) > 1 else ''} {title}", ""]
    body += [f"![figure {n}]({name})" for n, name in images]
    body += ["", table.markdown(), ""]
    sections.append("\n".join(body))
    levels = [r.verdict.level for r in rows]
    counts = ", ".join(f"{levels.count(level)} {_LABEL[level]}" for level in LEVELS if level in levels)
    summary.append((title, str(len(rows)), counts))


def write_report(out_dir, *, numbers=None, overrides=None, progress=True, dpi=100, note="", errors=None) -> Path:
    """Draw every figure (or ``numbers``) into ``out_dir`` and write ``out_dir/REPORT.md``: per
    figure its findings at the thesis's scale. ``overrides`` (a dict) replaces scale settings in
    every study that takes them (tests use it for a quick report); the report's header then says
    that it is not at the thesis's scale. ``note`` is a statement added to the header (``rlbook
    figures --quick`` says there why). ``errors``: a list to collect ``(figures, reason)`` of the
    studies that raised, each reported as failed while the rest go on; None (the default) raises.
    Returns the report's path."""
    from . import FIGURES

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if not out.is_dir():
        raise ValueError(f"{out} is not a folder")
    wanted = sorted(FIGURES if numbers is None else [str(n) for n in numbers], key=_thesis_order)
    for n in wanted:
        if n not in FIGURES:
            raise ValueError(f"no recipe for figure {n}")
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
    sections, summary = [], []
    # One bar for the report: the runs inside the studies keep quiet (rl.run reads RLBOOK_PROGRESS).
    quiet, os.environ["RLBOOK_PROGRESS"] = os.environ.get("RLBOOK_PROGRESS"), "0"
    try:
        for key in order:
            study, numbers_here = studies[key]
            start = bar.n if bar is not None else 0
            try:
                _report_study(study, numbers_here, overrides, out, dpi, bar, sections, summary)
            except Exception as error:
                if errors is None:
                    raise
                # keep going: one broken recipe must not cost the hours the other figures take
                title = ", ".join(numbers_here)
                reason = " ".join(f"{type(error).__name__}: {error}".split())
                errors.append((title, reason))
                sections.append(f"## Figure{'s' if len(numbers_here) > 1 else ''} {title}\n\n**Failed**: {reason}\n")
                summary.append((title, "-", "failed"))
                if bar is not None:
                    bar.update(len(numbers_here) - (bar.n - start))
    finally:
        if quiet is None:
            os.environ.pop("RLBOOK_PROGRESS", None)
        else:
            os.environ["RLBOOK_PROGRESS"] = quiet
        if bar is not None:
            bar.close()

    head = [
        "# rlbook: the replication report",
        "",
        f"Written by `rlbook figures --all` on {datetime.date.today().isoformat()}, {_machine()}.",
        "Each figure below is drawn by the recipe the chapters use, from the same data as its findings;",
        "the findings are computed by the same code as the chapters' verdict tables, at the scale each",
        "section states (the thesis's, unless the command was told otherwise).",
        "",
        *([f"It covers figures {', '.join(wanted)} only.", ""] if numbers is not None else []),
        *_scale_statement(overrides, note),
        "| figures | findings | verdicts |",
        "|---|---|---|",
        *[f"| {a} | {b} | {c} |" for a, b, c in summary],
        "",
    ]
    path = out / "REPORT.md"
    tmp = path.with_suffix(".md.tmp")
    tmp.write_text("\n".join(head + sections))
    tmp.replace(path)
    return path


__all__ = [
    "THESIS_FIGURES",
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
