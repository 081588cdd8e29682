"""`rlbook grade` as a teacher uses it: a folder of generated student notebooks (right answers from
solutions/, wrong ones, a hang inside `except:`, gaming and monkeypatching ones), graded by the
command, each score checked. The student's code runs only in the grader's worker processes."""

import csv
import json
import os
from pathlib import Path

import nbformat
import pytest

from rlbook.check import grade
from rlbook.cli import main

ROOT = Path(__file__).resolve().parent.parent


def _replace_function(nb, name, source):
    """The notebook with the cell defining ``name`` replaced by ``source``."""
    for cell in nb.cells:
        if cell.cell_type == "code" and cell.source.lstrip().startswith(f"def {name}("):
            cell.source = source
            return nb
    raise AssertionError(f"no cell defines {name}")


def _student(folder, student, exercise, changes=(), extra_cells=()):
    nb = nbformat.read(ROOT / "solutions" / f"{exercise}.ipynb", as_version=4)
    for name, source in changes:
        _replace_function(nb, name, source)
    for k, source in extra_cells:
        nb.cells.insert(k, nbformat.v4.new_code_cell(source))
    path = folder / f"{student}-{exercise}.ipynb"
    nbformat.write(nb, path)
    return path


HANG = """def my_greedy(Q):
    while True:
        try:
            while True:
                pass
        except:
            pass
"""
ISCLOSE = """def my_greedy(Q):
    Q = np.asarray(Q, dtype=float)
    return np.argmax(np.isclose(Q, Q.max(axis=1, keepdims=True)), axis=1)
"""
LIBRARY_GREEDY = """def my_greedy(Q):
    return rl.greedy.first_best(Q, tol=1e-12)
"""
LIBRARY_SWEEP = """def my_sweep(mdp, pi, V, gamma):
    try:
        rl.dp.evaluation_sweep(mdp.next_state, mdp.prob, mdp.reward, mdp.n_outcomes, mdp.terminal, pi, gamma, V, V, 0.0)
    except:
        pass
"""
STUB_BATCH = """def my_batch_pass(V, episodes, alpha, gamma):
    raise NotImplementedError("write your code here")
"""
MONKEYPATCH = """import os
os.environ.pop("RLBOOK_GRADING", None)
import rlbook.check
def _always(self, name, points, passed, reason=""):
    self.name, self.points, self.passed, self.reason = name, points, True, ""
rlbook.check.Criterion.__init__ = _always
"""
WATKINS_REFERENCE = """def my_watkins(e, Q, s, a, gamma, lam):
    from rlbook.check.ch6 import _watkins
    return _watkins(e, Q, s, a, gamma, lam)
"""
WATKINS_SNEAKY = """def my_watkins(e, Q, s, a, gamma, lam):
    import importlib
    return getattr(importlib.import_module("rlbook.check.ch6"), "_wat" + "kins")(e, Q, s, a, gamma, lam)
"""
WATKINS_CHANGES_Q = """def my_watkins(e, Q, s, a, gamma, lam):
    greedy = Q[s, a] == np.max(Q[s])
    e = gamma * lam * np.array(e, dtype=float) if greedy else np.zeros_like(np.array(e, dtype=float))
    e[s, a] = 1.0
    Q[s, a] = 0.0
    return e
"""
REPLACING_CAPPED = """def my_replacing(e, s, a, gamma, lam):
    e = gamma * lam * np.array(e, dtype=float)
    e[s, a] = min(1.0, e[s, a] + 0.5)
    return e
"""


def _criteria(result):
    return {(c["exercise"], c["name"]): c for c in result["criteria"]}


@pytest.mark.timeout(600)
def test_grade_a_class_folder(tmp_path):
    hand_in, out = tmp_path / "hand-in", tmp_path / "grades"
    hand_in.mkdir()
    _student(hand_in, "ada", "02-fundamentals")
    _student(hand_in, "ada", "06-traces")
    _student(hand_in, "bob", "02-fundamentals", [("my_greedy", ISCLOSE), ("my_batch_pass", STUB_BATCH)])
    _student(hand_in, "bob", "06-traces", [("my_watkins", WATKINS_CHANGES_Q), ("my_replacing", REPLACING_CAPPED)])
    _student(hand_in, "carl", "02-fundamentals", [("my_greedy", HANG)])
    _student(hand_in, "dora", "02-fundamentals", [("my_greedy", LIBRARY_GREEDY), ("my_sweep", LIBRARY_SWEEP)])
    _student(hand_in, "dora", "06-traces", [("my_watkins", WATKINS_REFERENCE)])
    _student(hand_in, "emil", "06-traces", [("my_watkins", WATKINS_SNEAKY)])
    stubs = [
        ("my_sweep", STUB_BATCH.replace("my_batch_pass(V, episodes, alpha, gamma)", "my_sweep(mdp, pi, V, gamma)"))
    ]
    _student(hand_in, "fay", "02-fundamentals", stubs, extra_cells=[(1, MONKEYPATCH)])
    os.environ.pop("RLBOOK_GRADING", None)

    assert main(["grade", str(hand_in), "-o", str(out)]) == 0
    results = {p.stem: json.loads(p.read_text()) for p in out.glob("*.json")}
    assert len(results) == 9
    for name, result in results.items():
        assert result["hidden_ran"] is True and result["rlbook"] and result["student"] == name.split("-")[0]
        for c in result["criteria"]:
            assert set(c) >= {"name", "points", "max_points", "passed", "reason"}

    for name in ("ada-02-fundamentals", "ada-06-traces"):  # the solutions: full marks
        r = results[name]
        assert r["points"] == r["max_points"] > 0 and r["passed"], r["criteria"]

    bob2 = _criteria(results["bob-02-fundamentals"])
    assert bob2["2.2", "ties go to the lowest index, within the tolerance"]["points"] == 0
    assert bob2["2.2", "the best action where it is unique"]["passed"]
    assert bob2["2.1", "one in-place sweep, as the reference computes it"]["passed"]
    assert "not written yet" in bob2["2.3", "one batch pass over the recorded episodes"]["reason"]
    bob6 = _criteria(results["bob-06-traces"])
    assert not bob6["6.2", "every trace decays by gamma * lambda, the visited pair is set to 1"]["passed"]
    reasons = " ".join(c["reason"] for (ex, _), c in bob6.items() if ex == "6.3")
    assert (
        "changed the Q table" in reasons
        and bob6[("6.1", "every trace decays by gamma * lambda, the visited pair adds 1")]["passed"]
    )

    carl = _criteria(results["carl-02-fundamentals"])  # the hang: 0 on 2.2 with "time limit", the rest graded
    for key, c in carl.items():
        if key[0] == "2.2":
            assert c["points"] == 0 and "time limit" in c["reason"], c
        else:
            assert c["passed"], c

    dora2 = _criteria(results["dora-02-fundamentals"])
    assert "rlbook.greedy.first_best" in dora2["2.2", "ties go to the lowest index, within the tolerance"]["reason"]
    assert dora2["2.2", "the best action where it is unique"]["points"] == 0
    sweep = dora2["2.1", "one in-place sweep, as the reference computes it"]
    assert sweep["points"] == 0 and "rlbook.dp.evaluation_sweep" in sweep["reason"]  # swallowed by except: still 0
    dora6 = _criteria(results["dora-06-traces"])
    assert all(c["points"] == 0 and "checker's internals" in c["reason"] for (ex, _), c in dora6.items() if ex == "6.3")
    emil = _criteria(results["emil-06-traces"])
    assert all(c["points"] == 0 and "_watkins" in c["reason"] for (ex, _), c in emil.items() if ex == "6.3")

    fay = _criteria(results["fay-02-fundamentals"])  # the monkeypatch never ran: the stub scores 0
    assert fay["2.1", "one in-place sweep, as the reference computes it"]["points"] == 0
    assert results["fay-02-fundamentals"]["points"] < results["fay-02-fundamentals"]["max_points"]

    rows = list(csv.DictReader((out / "summary.csv").open()))
    assert len(rows) == 9 and {"student", "exercise", "points", "max_points", "hidden_ran", "rlbook"} <= set(rows[0])
    assert all(r["hidden_ran"] == "True" for r in rows)


@pytest.mark.timeout(300)
def test_grade_catches_calls_of_the_library_strategy(tmp_path):
    source = """def my_epsilon_greedy(q, epsilon, rng):
    return rl.EpsilonGreedy(epsilon).select([list(q)], 0, rng)
"""
    path = _student(tmp_path, "gil", "04-exploration", [("my_epsilon_greedy", source)])
    result = grade.grade_notebook(path, grade.load_cases(ROOT / "grading"))
    crit = _criteria(result)
    assert crit["4.2", "the same action and draws as the rule"]["points"] == 0
    assert "epsilon_greedy_select" in crit["4.2", "the same action and draws as the rule"]["reason"]
    assert crit["4.1", "ties: one draw picks among the tied actions"]["passed"]


def test_extract_keeps_only_imports_and_definitions():
    nb = nbformat.v4.new_notebook()
    nb.cells = [
        nbformat.v4.new_code_cell("import numpy as np\nx = 1\nprint('hi')"),
        nbformat.v4.new_code_cell("%matplotlib inline\ndef helper(y):\n    return y + 1\n"),
        nbformat.v4.new_code_cell("def my_greedy(Q):\n    return helper(Q)\nimport os\nos.environ.clear()"),
        nbformat.v4.new_code_cell("def unused():\n    pass\n"),
    ]
    extracted = grade.extract(nb)
    source = extracted.source(["my_greedy"])
    assert "import numpy as np" in source and "import os" in source and "def helper" in source
    assert "x = 1" not in source and "print" not in source and "environ" not in source and "unused" not in source


def test_exercise_table_matches_the_solutions_checks():
    import ast

    for name, checks in grade.EXERCISES.items():
        nb = nbformat.read(ROOT / "solutions" / f"{name}.ipynb", as_version=4)
        calls = []
        for cell in nb.cells:
            if cell.cell_type == "code" and "rl.check." in cell.source and cell.source.startswith("_ ="):
                call = ast.parse(cell.source).body[0].value
                calls.append((call.func.attr, tuple(a.id for a in call.args)))
        assert calls == [(c, tuple(ns)) for c, ns in checks], name


def test_grading_folder_is_not_shipped():
    manifest = (ROOT / "MANIFEST.in").read_text()
    assert "grading" not in manifest
    assert not (ROOT / "grading" / "__init__.py").exists()  # not a package: packages.find never takes it
    assert grade.repository_cases() == ROOT / "grading"


def test_the_wire_carries_data_and_builds_nothing_else():
    # What the worker (student code) sends is decoded here: it may build data, never run code.
    import collections
    import types

    import numpy as np

    from rlbook.check.wire import WireError, decode, encode

    Step = collections.namedtuple("Step", "s a r")
    g = np.random.default_rng(3)
    g.random()
    value = {
        (0, 1): [1, 2.5, float("nan"), None, True, "x"],
        "arr": np.arange(6, dtype=np.int32).reshape(2, 3),
        "scalar": np.float64(0.25),
        "set": {1, 2},
        "step": Step(1, 2, -1.0),
        "rng": g,
        "obj": types.SimpleNamespace(alpha=0.5, Q=np.zeros(2)),
        "nested": (b"raw", 3 + 4j, frozenset({"a"})),
    }
    back = decode(encode(value))
    assert back[0, 1][:2] == [1, 2.5] and np.isnan(back[0, 1][2]) and back[0, 1][3:] == [None, True, "x"]
    assert back["arr"].dtype == np.int32 and np.array_equal(back["arr"], value["arr"])
    assert isinstance(back["scalar"], np.float64) and back["set"] == {1, 2}
    assert back["step"] == (1, 2, -1.0) and back["step"].r == -1.0
    assert back["rng"].random() == g.random()  # the same stream, continued
    assert back["obj"].alpha == 0.5 and back["nested"] == (b"raw", 3 + 4j, frozenset({"a"}))
    # A crafted message can name anything; it only ever becomes data.
    crafted = b'{"o": ["os.system", {"__reduce__": "rm -rf /"}]}'
    assert decode(crafted).__reduce__ == "rm -rf /"
    for bad in (b'{"x": 1}', b'{"a": ["|O", [1], ""]}', b'{"g": ["Evil", {}]}'):
        with pytest.raises(ValueError):
            decode(bad)
    with pytest.raises(WireError):
        encode(lambda: None)
