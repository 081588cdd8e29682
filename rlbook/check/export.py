"""A record of the checks' verdicts, and their plain export for a teacher.

Every check that reports (``show``) adds its verdict to this process's record. A student ends a
session with ``rl.check.export("verdicts-ada.json", student="ada")`` (JSON or CSV, by the file's
suffix): one entry per exercise, with its latest score, its best score and the number of attempts.
A teacher gathers the students' JSON files into one folder and runs ``rlbook verdicts FOLDER -o
summary.csv`` (:func:`collect`), one row per student and exercise.
"""

from __future__ import annotations

import csv
import datetime
import io
import json
import re
from pathlib import Path

FORMAT = "rlbook-verdicts/1"  # marks an export file, so collect() can tell one from other JSON
COLUMNS = (
    "student",
    "exercise",
    "title",
    "score",
    "total",
    "passed",
    "best",
    "attempts",
    "hidden",
    "hidden_ran",
    "grading",
    "version",
    "failing",
    "time",
)

_RECORD: list = []  # one dict per report shown in this process, oldest first
_EXERCISE = re.compile(r"Exercise (\d+(?:\.\d+)*)")


def record(report) -> None:
    """Add ``report`` (a check's :class:`~rlbook.check.Report`) to the record (``show`` calls this)."""
    from . import grading

    match = _EXERCISE.search(report.title)
    _RECORD.append(
        {
            "exercise": match.group(1) if match else report.title,
            "title": report.title,
            "score": report.score,
            "total": report.total,
            "passed": report.passed,
            "hidden": report.hidden,
            "failing": [c.name for c in report.criteria if not c.passed],
            "grading": grading(),
            "time": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        }
    )


def history() -> list:
    """Every verdict recorded in this process, oldest first (copies)."""
    return [dict(entry) for entry in _RECORD]


def clear_history() -> None:
    """Forget the recorded verdicts (a new session on the same kernel)."""
    _RECORD.clear()


def summary(entries=None) -> list:
    """Per exercise, in the order first attempted: the latest verdict, plus ``best`` (the highest
    score) and ``attempts``."""
    out: dict = {}
    for entry in _RECORD if entries is None else entries:
        key = entry["exercise"]
        best = max(entry["score"], out[key]["best"]) if key in out else entry["score"]
        attempts = out[key]["attempts"] + 1 if key in out else 1
        out[key] = {**entry, "best": best, "attempts": attempts}
    return list(out.values())


def _student(student) -> str:
    if not isinstance(student, str) or not student.strip():
        raise ValueError(f"student must be a non-empty name such as 'ada', got {student!r}")
    return student.strip()


def _rows(student, rows) -> list:
    return [{"student": student, **row, "failing": "; ".join(map(str, row.get("failing", [])))} for row in rows]


def _csv_text(rows) -> str:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=COLUMNS, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buffer.getvalue()


def _write(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    tmp.replace(path)  # atomic: a teacher never collects half a file


def export(path, *, student) -> Path:
    """Write this session's verdicts for ``student`` to ``path``: JSON (``.json``, what ``rlbook
    verdicts`` collects) or CSV (``.csv``), one entry per exercise. Returns the path."""
    from .. import __version__

    student = _student(student)
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".json", ".csv"):
        raise ValueError(f"path must end in .json or .csv, got {str(path)!r}")
    rows = summary()
    if suffix == ".json":
        payload = {"format": FORMAT, "student": student, "rlbook": __version__, "exercises": rows}
        text = json.dumps(payload, indent=1) + "\n"
    else:
        text = _csv_text(_rows(student, rows))
    _write(path, text)
    return path


def _read(path: Path) -> tuple:
    try:
        payload = json.loads(path.read_text())
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        raise ValueError(f"{path} is not a verdict export (rl.check.export): not JSON ({err})") from None
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise ValueError(f"{path} is not a verdict export (rl.check.export writes one with format {FORMAT!r})")
    try:
        student = _student(payload.get("student"))
    except ValueError as err:
        raise ValueError(f"{path}: {err}") from None
    exercises = payload.get("exercises", [])
    if not isinstance(exercises, list):
        raise ValueError(f"{path} is not a verdict export: its exercises are not a list")
    return student, exercises, str(payload.get("rlbook", ""))


def _name(student) -> str:
    """A student's name as the table keys it: trimmed, inner spaces collapsed, case-folded."""
    return " ".join(student.split()).casefold()


def collect(folder, warn=None) -> list:
    """The rows of every student's JSON export under ``folder`` (searched recursively), sorted by
    student and exercise. Names are normalised ("Bob " and "bob" are one student); a student's
    exercise exported in several files keeps the latest verdict, with the best score and the
    attempts of all of them. A file that is not an export is skipped, with ``warn(text)``.
    ``passed`` holds only where the hidden cases ran (``hidden_ran``: none were left hidden)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise ValueError(f"folder must be a folder of verdict exports, got {str(folder)!r}")
    files = sorted(folder.rglob("*.json"))
    if not files:
        raise ValueError(f"no .json files in {folder}: students write them with rl.check.export('NAME.json', ...)")
    merged: dict = {}
    read = 0
    for path in files:
        try:
            student, exercises, version = _read(path)
            exercises = [row for row in exercises if isinstance(row, dict) and "exercise" in row]
        except ValueError as err:
            if warn is not None:
                warn(f"skipped {err}")
            continue
        read += 1
        for row in exercises:
            row = {**row, "version": version}
            key = (_name(student), str(row["exercise"]))
            if key in merged:
                old = merged[key]
                best = max(_number(old.get("best", old.get("score"))), _number(row.get("best", row.get("score"))))
                attempts = int(_number(old.get("attempts", 1))) + int(_number(row.get("attempts", 1)))
                if str(row.get("time", "")) < str(old.get("time", "")):
                    row = old
                row = {**row, "best": int(best) if best == int(best) else best, "attempts": attempts}
            merged[key] = row
    if not read:
        raise ValueError(f"no verdict exports in {folder}: students write them with rl.check.export('NAME.json', ...)")
    order = sorted(merged, key=lambda key: (key[0], _exercise_order(key[1])))
    rows = []
    for key in order:
        row = dict(merged[key])
        row["hidden_ran"] = int(_number(row.get("hidden", 0))) == 0
        row["grading"] = bool(row.get("grading", False))
        row["passed"] = bool(row.get("passed")) and row["hidden_ran"]
        row.setdefault("failing", [])
        rows += _rows(key[0], [row])
    return rows


def _number(x) -> float:
    try:
        return float(x)
    except (TypeError, ValueError):
        return 0.0


def _exercise_order(exercise):
    parts = str(exercise).split(".")
    return (0, tuple(int(p) for p in parts)) if all(p.isdigit() for p in parts) else (1, (str(exercise),))


def write_summary(folder, out, warn=None) -> Path:
    """:func:`collect` ``folder`` into the CSV file ``out`` (one row per student and exercise)."""
    out = Path(out)
    _write(out, _csv_text(collect(folder, warn=warn)))
    return out


__all__ = ["export", "history", "clear_history", "summary", "collect", "write_summary"]
