"""Checks that the exercises call: a verdict per criterion that says what is wrong.

A check runs the student's function on many cases against the reference and prints a short
report, like an autograder would: a score and a reason for each criterion, never a traceback,
never the test code, "k more checks are hidden" where some are (their cases live in the
repository's grader-only folder ``grading/``, outside the wheel and the student bundle: the
teacher's ``rlbook grade`` runs them; a student's check runs the visible cases), and a time
limit per case, so that an endless loop gets a verdict ("did not return within 2 s on case 3")
instead of freezing the notebook. Random learners are checked
exactly: the student's learner and the reference run from the same seeds on the reference backend
and must agree to the last bit.

    import rlbook as rl
    rl.check.evaluation_sweep(my_sweep)        # prints the report and returns it

Layout: this module is the framework (reports, time limits, hidden cases, exercises from
solutions); ``cases.py`` holds the worlds the checks share; ``ch1.py``, ``ch2.py``, ... hold the
checks of each chapter's exercise. A new check is a function there that builds a ``Report`` with
``criterion(...)`` calls and ends with ``show(report, quiet)``.

Each check returns a :class:`Report` (``.passed``, ``.score``, ``.total``); its text is what the
notebook shows. Instructors: ``python -m rlbook.check strip solutions/ exercises/`` writes the
exercise notebooks from the solutions by replacing what lies between ``### BEGIN SOLUTION`` and
``### END SOLUTION`` (nbgrader's markers) with a stub.

Every verdict shown is recorded (``export.py``): ``rl.check.export("ada.json", student="ada")``
writes a student's verdicts, and ``rlbook verdicts FOLDER -o summary.csv`` collects a class's.
"""

from __future__ import annotations

import contextlib
import functools
import inspect
import math
import os
import signal
import sys
import threading
from dataclasses import dataclass, field

import numpy as np

TIME_LIMIT = 2.0  # seconds per case


# -- reports -----------------------------------------------------------------------------------------
@dataclass
class Criterion:
    name: str
    points: int
    passed: bool
    reason: str = ""


@dataclass
class Report:
    """The verdict of one check: one line per criterion, the score, and the hidden checks."""

    title: str
    criteria: list = field(default_factory=list)
    hidden: int = 0

    @property
    def score(self) -> int:
        return sum(c.points for c in self.criteria if c.passed)

    @property
    def total(self) -> int:
        return sum(c.points for c in self.criteria)

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.criteria)

    def text(self) -> str:
        lines = [f"{self.title}: {self.score}/{self.total} points"]
        for c in self.criteria:
            mark = "PASS" if c.passed else "FAIL"
            lines.append(
                f"  {mark}  {c.name} ({c.points if c.passed else 0}/{c.points})" + ("" if c.passed else f": {c.reason}")
            )
        if self.hidden:
            lines.append(
                f"  {self.hidden} more check{'s are' if self.hidden > 1 else ' is'} hidden (your instructor runs them)."
            )
        elif self.passed:
            lines.append("  All checks passed.")
        return "\n".join(lines)

    def __post_init__(self):
        _LATEST.report = self  # the report a check is building, for a verdict if the check breaks

    def __repr__(self):
        return self.text()


_LATEST = threading.local()


def grading() -> bool:
    """Whether the hidden cases run too: under ``rlbook grade`` (:mod:`rlbook.check.grade`, which
    reads no environment), or where the instructor sets ``RLBOOK_GRADING=1`` for ``rl.check`` in a
    checkout (the cases are read from its ``grading/``; without one they cannot run)."""
    return _GRADER.active or os.environ.get("RLBOOK_GRADING") == "1"


class _Grader(threading.local):
    """What ``rlbook grade`` sets in its own process: grading on, and the extra hidden cases read
    from the grader-only folder ``grading/`` (``{(exercise, criterion name): [cases]}``, None when
    there is none: the hidden cases cannot run)."""

    active = False
    extra: dict | None = None


_GRADER = _Grader()
_CALLING = threading.local()  # the case number and time limit of the call() running, for a grader's proxy


def _exercise_of(title) -> str:
    import re

    match = re.search(r"Exercise (\S+) -", title)
    return match.group(1) if match else title


class Fail(Exception):
    """A case failed; the message is the reason shown to the student."""


# -- running the student's code safely -------------------------------------------------------------
class _TimeLimit(BaseException):
    """Raised inside the student's code when its time is up (BaseException: a bare ``except
    Exception`` in the student's code cannot swallow it)."""


@contextlib.contextmanager
def _time_limit(seconds):
    """Stop the block after ``seconds``: a SIGALRM timer in the main thread (a Jupyter cell runs
    there), a trace function elsewhere. Either raises _TimeLimit inside the running Python code.
    Under ``rlbook grade`` the student's code runs in a worker process that the grader kills at the
    limit (``grade.py``), so no timer runs here."""
    if _GRADER.active:
        yield
    elif threading.current_thread() is threading.main_thread() and hasattr(signal, "setitimer"):

        def on_alarm(signum, frame):
            raise _TimeLimit

        previous = signal.signal(signal.SIGALRM, on_alarm)
        signal.setitimer(signal.ITIMER_REAL, seconds)
        try:
            yield
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, previous)
    else:
        import time

        deadline = time.monotonic() + seconds

        def tracer(frame, event, arg):
            if time.monotonic() > deadline:
                raise _TimeLimit
            return tracer

        old = sys.gettrace()
        sys.settrace(tracer)
        try:
            yield
        finally:
            sys.settrace(old)


def call(fn, args, case, limit=TIME_LIMIT):
    """``fn(*args)``, turning a timeout or an exception into a Fail with a one-line reason."""
    import time

    _CALLING.case, _CALLING.limit, _CALLING.deadline = case, limit, time.monotonic() + limit
    try:
        with _time_limit(limit):
            return fn(*args)
    except _TimeLimit:
        raise Fail(f"did not return within {limit:g} s on case {case} (an endless loop?)") from None
    except Fail:  # a grader's verdict on the call (rlbook grade: a time limit, a library function called)
        raise
    except NotImplementedError:
        raise Fail("not written yet (the function raises NotImplementedError)") from None
    except SystemExit:  # exit() or sys.exit() in the student's code: a verdict, not a dead kernel
        raise Fail(f"called exit() on case {case}; return a value instead") from None
    except Exception as error:  # noqa: BLE001 - the student's error, reported in one line
        raise Fail(f"raised {type(error).__name__}: {_said(error)} on case {case}") from None


def _said(error) -> str:
    """An exception's message, even if making it fails (a hostile ``__str__``)."""
    try:
        return str(error)
    except Exception:  # noqa: BLE001
        return "(a message that cannot be shown)"


def _shown(value, width=60) -> str:
    try:
        text = repr(value)
    except Exception:  # noqa: BLE001
        text = f"a {type(value).__name__}"
    return text if len(text) <= width else text[: width - 3] + "..."


def _hidden_cases(exercise, name):
    """The hidden cases of criterion ``name`` of ``exercise`` ("2.1"), from the grader-only folder
    ``grading/`` of the repository (never in the wheel nor the student bundle): those ``rlbook grade``
    loaded, or, with ``RLBOOK_GRADING=1`` in a checkout, those of its ``grading/``. None where no
    such folder is there (a student's installed rlbook): then only the visible cases can run."""
    if _GRADER.active:
        table = _GRADER.extra
    elif os.environ.get("RLBOOK_GRADING") == "1":
        table = _checkout_cases()
    else:
        return None
    return None if table is None else list(table.get((exercise, name), []))


_CHECKOUT: list = []  # the checkout's grading/ cases, read once ([None] where there is none)


def _checkout_cases():
    if not _CHECKOUT:
        from .grade import load_cases, repository_cases

        folder = repository_cases()
        _CHECKOUT.append(None if folder is None else load_cases(folder))
    return _CHECKOUT[0]


def criterion(report, name, points, cases, run_case):
    """Run ``run_case(i, case)`` over the visible cases, and the hidden ones when grading; the first
    failure is the criterion's reason. ``cases`` is ``(visible, hidden)``: ``hidden`` is the number
    of hidden cases the grader-only folder ``grading/`` holds for this criterion (the report counts
    them, "k more checks are hidden", while the student's run cannot see them), or a list of cases
    kept inline."""
    visible, hidden = cases
    announced, inline = (hidden, []) if isinstance(hidden, int) else (0, list(hidden))
    extra = _hidden_cases(_exercise_of(report.title), name) if grading() else None
    todo = list(visible) + (inline if grading() else []) + (extra or [])
    report.hidden += (0 if grading() else len(inline)) + (announced if extra is None else 0)
    try:
        for i, case in enumerate(todo, start=1):
            try:
                run_case(i, case)
            except Fail:
                raise
            except Exception as error:  # noqa: BLE001 - what the student returned broke the comparison
                raise Fail(
                    f"case {i}: the check could not use what your function returned "
                    f"({type(error).__name__}: {_said(error)})"
                ) from None
    except Fail as fail:
        report.criteria.append(Criterion(name, points, False, str(fail)))
        return False
    report.criteria.append(Criterion(name, points, True))
    return True


def show(report, quiet):
    """Print the report (unless ``quiet``), record its verdict for :func:`export`, return it."""
    record(report)
    if not quiet:
        print(report.text())
    return report


def num(x) -> str:
    return f"{x:.6g}"


# -- instructors: exercises from solutions -----------------------------------------------------------
BEGIN, END = "### BEGIN SOLUTION", "### END SOLUTION"
STUB = 'raise NotImplementedError("write your code here")'


def strip_source(source: str) -> str:
    """The cell source with every solution block replaced by a stub at the block's indentation."""
    out, skipping = [], False
    for line in source.splitlines(keepends=True):
        stripped = line.strip()
        if stripped == BEGIN:
            indent = line[: len(line) - len(line.lstrip())]
            out.append(f"{indent}# YOUR CODE HERE\n{indent}{STUB}\n")
            skipping = True
        elif stripped == END:
            if not skipping:
                raise ValueError(f"{END} without {BEGIN}")
            skipping = False
        elif not skipping:
            out.append(line)
    if skipping:
        raise ValueError(f"{BEGIN} without {END}")
    return "".join(out)


def strip_notebook(src, dst) -> None:
    """Write the exercise notebook ``dst`` from the solution notebook ``src``: solution blocks
    become stubs, outputs and execution counts are cleared, and cells tagged ``solution`` (worked
    answers in markdown) are dropped."""
    import nbformat

    nb = nbformat.read(src, as_version=4)
    cells = []
    for cell in nb.cells:
        if "solution" in cell.get("metadata", {}).get("tags", []):
            continue
        if cell.cell_type == "code":
            cell.source = strip_source(cell.source)
            cell.outputs, cell.execution_count = [], None
        cells.append(cell)
    nb.cells = cells
    nbformat.write(nb, dst)


def _main(argv=None):
    import argparse
    from pathlib import Path

    parser = argparse.ArgumentParser(
        prog="python -m rlbook.check", description="Write exercise notebooks from solution notebooks."
    )
    parser.add_argument("command", choices=["strip"])
    parser.add_argument("solutions", type=Path)
    parser.add_argument("exercises", type=Path)
    args = parser.parse_args(argv)
    args.exercises.mkdir(parents=True, exist_ok=True)
    for src in sorted(args.solutions.glob("*.ipynb")):
        strip_notebook(src, args.exercises / src.name)
        print(f"{src} -> {args.exercises / src.name}")
    return 0


# The checks of each chapter's exercise, one module per chapter (ch1.py, ch2.py, ...), imported
# last: they use the framework above. Their public names (__all__) are names of this package.
from .._chapters import import_chapters  # noqa: E402
from .cases import problem, random_mdp  # noqa: E402
from .export import clear_history, export, history, record  # noqa: E402

__all__ = ["Report", "Criterion", "grading", "strip_source", "strip_notebook", "problem", "random_mdp"]
__all__ += ["export", "history", "clear_history"]
__all__ += import_chapters(__name__, __path__, globals())

# Appendix B's checks: its module name is a letter, which import_chapters (numbered chapters) skips.
from . import chB  # noqa: E402

for _n in chB.__all__:
    if _n in __all__:
        raise ImportError(f"rlbook.check.chB exports {_n!r}, which a chapter module exports too: rename one")
    globals()[_n] = getattr(chB, _n)
__all__ += chB.__all__
del _n


def _guarded(check):
    """A check that always gives a verdict. An argument that is not a function is replaced by one
    that raises a TypeError saying so (each criterion then fails with that reason), and an error
    while the check prepares the student's code (registering a learner from it, say) becomes a
    failed criterion of the check's report instead of a traceback. Ctrl-C still stops it."""
    signature = inspect.signature(check)

    @functools.wraps(check)
    def guarded(*functions, quiet=False, **kwargs):
        signature.bind(*functions, quiet=quiet, **kwargs)  # a wrong call of the check itself: its TypeError
        functions = tuple(f if callable(f) else _not_a_function(k, f) for k, f in enumerate(functions, start=1))
        _LATEST.report = None
        try:
            return check(*functions, quiet=quiet, **kwargs)
        except Fail as fail:
            reason = str(fail)
        except SystemExit:
            reason = "your code called exit(); return a value instead"
        except Exception as error:  # noqa: BLE001 - shown as the verdict, never as a traceback
            reason = f"the check could not run your function: {type(error).__name__}: {_said(error)}"
        report = _LATEST.report or Report(f"rl.check.{check.__name__}")  # the criteria so far, if any
        report.criteria.append(Criterion("the check can run your function", 1, False, reason))
        return show(report, quiet)

    return guarded


def _not_a_function(k, given):
    def stand_in(*args, **kwargs):
        raise TypeError(f"argument {k} must be your function, got {type(given).__name__} {_shown(given)}")

    return stand_in


for _name in list(__all__):
    _check = globals()[_name]
    if inspect.isfunction(_check) and "quiet" in inspect.signature(_check).parameters:
        globals()[_name] = _guarded(_check)
del _name, _check
