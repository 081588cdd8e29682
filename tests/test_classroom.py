"""The classroom pieces: the course shipped in the wheel, `rlbook lab`, the student bundle, the
verdict record and its export, and the Binder files."""

import csv
import importlib
import importlib.util
import io
import json
import os
import shutil
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path

import pytest

import rlbook as rl
from rlbook import cli
from rlbook.cli import main

ROOT = Path(__file__).resolve().parent.parent
CHAPTERS = sorted(p.name for p in (ROOT / "chapters").glob("*.ipynb"))
EXERCISES = sorted(p.name for p in (ROOT / "exercises").glob("*.ipynb"))


# -- the course as package data --------------------------------------------------------------------
def _copy_source(dst: Path) -> None:
    """What a wheel is built from (a copy: building in the shared checkout would write build/ there)."""
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "_course")
    for name in ("rlbook", "chapters", "exercises", "solutions"):
        shutil.copytree(ROOT / name, dst / name, ignore=ignore)
    for name in ("pyproject.toml", "setup.py", "MANIFEST.in", "README.md", "constraints.txt"):
        shutil.copy(ROOT / name, dst / name)


def test_the_wheel_ships_every_chapter_and_exercise_and_no_solution(tmp_path):
    src, out = tmp_path / "src", tmp_path / "wheels"
    _copy_source(src)
    # Without the wheel package an old setuptools cannot build a wheel offline; pip's isolated
    # build then fetches a current setuptools from the configured index.
    offline = importlib.util.find_spec("wheel") is not None or importlib.util.find_spec(
        "setuptools.command.bdist_wheel"
    )
    command = [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", str(src), "-w", str(out)]
    if offline:
        command.insert(5, "--no-build-isolation")
    done = subprocess.run(command, capture_output=True, text=True, timeout=600)
    if done.returncode and not offline and "No matching distribution" in done.stderr:
        pytest.skip("no wheel package here and no index to fetch setuptools from")
    assert done.returncode == 0, done.stderr[-2000:]
    (wheel,) = out.glob("rlbook-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    course = sorted(n for n in names if n.startswith("rlbook/_course/"))
    assert course == sorted(
        ["rlbook/_course/README.md"]
        + [f"rlbook/_course/chapters/{n}" for n in CHAPTERS]
        + [f"rlbook/_course/exercises/{n}" for n in EXERCISES]
    )
    assert not [n for n in names if "solutions" in n]
    with zipfile.ZipFile(wheel) as z:
        assert z.read(f"rlbook/_course/exercises/{EXERCISES[0]}") == (ROOT / "exercises" / EXERCISES[0]).read_bytes()


def test_the_course_is_found_in_the_checkout_then_in_the_package(tmp_path, monkeypatch):
    assert cli.course_folder() == ROOT  # running from this clone
    installed = tmp_path / "site-packages" / "rlbook"
    for name in ("chapters", "exercises"):
        (installed / "_course" / name).mkdir(parents=True)
    (installed / "_course" / "README.md").write_text("readme")
    monkeypatch.setattr(cli, "__file__", str(installed / "cli.py"))
    assert cli.course_folder() == installed / "_course"
    shutil.rmtree(installed / "_course")
    with pytest.raises(ValueError, match="course notebooks are not installed"):
        cli.course_folder()


# -- rlbook lab ------------------------------------------------------------------------------------
def test_lab_print_only_copies_the_course_and_keeps_a_students_work(tmp_path, capsys):
    folder = tmp_path / "course"
    assert main(["lab", str(folder), "--print-only"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == f"copied {len(CHAPTERS) + len(EXERCISES)} notebooks into {folder}"
    assert out[1].split()[:3] == [sys.executable, "-m", "jupyterlab"] and str(folder) in out[1]
    assert sorted(p.name for p in (folder / "chapters").iterdir()) == CHAPTERS
    assert sorted(p.name for p in (folder / "exercises").iterdir()) == EXERCISES
    mine = folder / "exercises" / EXERCISES[0]
    mine.write_text("my answers")
    (folder / "chapters" / CHAPTERS[-1]).unlink()  # deleted by mistake: copied again
    assert main(["lab", str(folder), "--print-only"]) == 0
    out = capsys.readouterr().out
    assert mine.read_text() == "my answers"
    assert f"kept {mine} (already there: your work is not overwritten)" in out
    assert "copied 1 notebook into" in out
    assert (folder / "chapters" / CHAPTERS[-1]).read_bytes() == (ROOT / "chapters" / CHAPTERS[-1]).read_bytes()


def test_lab_starts_jupyterlab_there_without_mplbackend(tmp_path, monkeypatch):
    calls = []

    def fake_call(command, env):
        calls.append((command, env))
        return 0

    monkeypatch.setattr(cli.subprocess, "call", fake_call)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.chdir(tmp_path)
    assert main(["lab", "--no-browser"]) == 0
    (warm, warm_env), (lab, lab_env) = calls
    assert warm == [sys.executable, "-m", "rlbook.warmup"]  # compiled first, as make lab does
    assert lab[:4] == [sys.executable, "-m", "jupyterlab", cli.DEFAULT_LAB] and "--no-browser" in lab
    assert "MPLBACKEND" not in lab_env and "MPLBACKEND" not in warm_env
    assert (tmp_path / cli.DEFAULT_LAB / "exercises" / EXERCISES[0]).is_file()
    calls.clear()
    assert main(["lab", "--no-warm"]) == 0
    assert [c[0][2] for c in calls] == ["jupyterlab"]


def test_lab_into_a_file_is_one_line(tmp_path, capsys):
    (tmp_path / "f").write_text("")
    assert main(["lab", str(tmp_path / "f"), "--print-only"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "it is a file" in err


# -- the student bundle ----------------------------------------------------------------------------
@pytest.fixture(scope="module")
def bundle(tmp_path_factory):
    """`rlbook bundle` once for this module's tests (it builds the wheel): the zip and what it printed."""
    import contextlib

    folder = tmp_path_factory.mktemp("bundle")
    out, printed = folder / "course.zip", io.StringIO()
    with contextlib.redirect_stdout(printed):
        code = main(["bundle", str(out)])
    assert code == 0
    return out, printed.getvalue()


def _wheel_of(zipped):
    (name,) = [n for n in zipped.namelist() if n.endswith(".whl")]
    return name, zipfile.ZipFile(io.BytesIO(zipped.read(name)))


def test_bundle_has_every_exercise_the_wheel_and_a_students_readme(bundle):
    from packaging.requirements import Requirement

    out, printed = bundle
    assert printed.strip() == str(out)
    with zipfile.ZipFile(out) as z:
        names = z.namelist()
        assert sorted(n for n in names if n.startswith("rlbook-course/exercises/")) == [
            f"rlbook-course/exercises/{n}" for n in EXERCISES
        ]
        assert sorted(n for n in names if n.startswith("rlbook-course/chapters/")) == [
            f"rlbook-course/chapters/{n}" for n in CHAPTERS
        ]
        assert not [n for n in names if "solution" in n.lower() or "grading" in n.lower()]
        for name in names:
            if name.endswith(".ipynb"):
                assert b"### BEGIN SOLUTION" not in z.read(name), name
        wheel_name, wheel = _wheel_of(z)
        assert wheel_name == f"rlbook-course/rlbook-{rl.__version__}-py3-none-any.whl"
        assert not [n for n in wheel.namelist() if "solutions" in n]
        readme = z.read("rlbook-course/README.md").decode()
        requirements = z.read("rlbook-course/requirements.txt").decode()
    assert len(names) == len(CHAPTERS) + len(EXERCISES) + 3
    assert list(out.parent.iterdir()) == [out]  # no temporary file left behind
    # The README speaks to students: install, open, check; none of the developers' tools.
    for said in ("python3 -m venv", "pip install -r requirements.txt", "rlbook lab", "jupyter lab", "rl.check"):
        assert said in readme, said
    for developer in (
        "make lab",
        "make test",
        "make exercises",
        "solutions/",
        "RLBOOK_GRADING",
        "grading/",
        "pytest",
        "nbval",
    ):
        assert developer not in readme, developer
    # requirements.txt installs the wheel from the bundle, then rlbook's runtime dependencies.
    lines = [line for line in requirements.splitlines() if line.strip() and not line.startswith("#")]
    assert lines[0] == f"./rlbook-{rl.__version__}-py3-none-any.whl"
    import tomllib

    declared = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]
    listed = {Requirement(line).name: Requirement(line).specifier for line in lines[1:]}
    assert listed == {Requirement(r).name: Requirement(r).specifier for r in declared}


def test_bundle_ships_a_given_wheel_and_refuses_one_with_solutions(bundle, tmp_path, capsys):
    with zipfile.ZipFile(bundle[0]) as z:
        name, _ = _wheel_of(z)
        wheel = tmp_path / Path(name).name
        wheel.write_bytes(z.read(name))
    out = tmp_path / "again.zip"
    assert main(["bundle", str(out), "--wheel", str(wheel)]) == 0
    with zipfile.ZipFile(out) as z:
        assert z.read(name) == wheel.read_bytes()
    capsys.readouterr()
    bad = tmp_path / "bad" / wheel.name
    bad.parent.mkdir()
    shutil.copy(wheel, bad)
    with zipfile.ZipFile(bad, "a") as z:
        z.writestr("grading/hidden.py", "")
    assert main(["bundle", str(tmp_path / "bad.zip"), "--wheel", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "grading/hidden.py" in err and not (tmp_path / "bad.zip").exists()
    assert main(["bundle", str(tmp_path / "no.zip"), "--wheel", str(tmp_path / "missing.whl")]) == 2
    assert "not an rlbook wheel" in capsys.readouterr().err


# -- the verdict record and its export -------------------------------------------------------------
@pytest.fixture
def fresh_record():
    rl.check.clear_history()
    yield
    rl.check.clear_history()


def _right_sweep(mdp, pi, V, gamma):
    from rlbook.dp import evaluation_sweep

    evaluation_sweep(mdp.next_state, mdp.prob, mdp.reward, mdp.n_outcomes, mdp.terminal, pi, gamma, V, V, 0.0)


def _stub(mdp, pi, V, gamma):
    raise NotImplementedError


def test_every_shown_verdict_is_recorded(fresh_record, capsys):
    assert not rl.check.evaluation_sweep(_stub, quiet=True).passed
    assert rl.check.evaluation_sweep(_right_sweep).passed
    assert "2/2 points" in capsys.readouterr().out
    first, second = rl.check.history()
    assert (first["exercise"], first["score"], first["total"], first["passed"]) == ("2.1", 0, 2, False)
    assert first["failing"] == ["one in-place sweep, as the reference computes it"]
    assert (second["score"], second["passed"], second["failing"], second["hidden"]) == (2, True, [], 2)


def test_export_json_and_csv_per_student_and_exercise(fresh_record, tmp_path):
    report = rl.check.Report("Exercise 9.1 - made up")
    report.criteria.append(rl.check.Criterion("a", 3, True))
    report.criteria.append(rl.check.Criterion("b", 1, False, "wrong"))
    rl.check.show(report, quiet=True)
    rl.check.evaluation_sweep(_stub, quiet=True)
    report.criteria[1].passed = False
    report.criteria[0].passed = False
    rl.check.show(report, quiet=True)  # a worse second try: best keeps the first
    path = rl.check.export(tmp_path / "ada.json", student=" ada ")
    payload = json.loads(path.read_text())
    assert payload["student"] == "ada" and payload["format"] == "rlbook-verdicts/1"
    rows = {r["exercise"]: r for r in payload["exercises"]}
    assert list(rows) == ["9.1", "2.1"]
    assert (rows["9.1"]["score"], rows["9.1"]["best"], rows["9.1"]["attempts"], rows["9.1"]["total"]) == (0, 3, 2, 4)
    assert rows["9.1"]["failing"] == ["a", "b"]
    table = list(csv.DictReader(io.StringIO(rl.check.export(tmp_path / "ada.CSV", student="ada").read_text())))
    assert [(r["student"], r["exercise"], r["score"], r["best"], r["failing"]) for r in table] == [
        ("ada", "9.1", "0", "3", "a; b"),
        ("ada", "2.1", "0", "0", "one in-place sweep, as the reference computes it"),
    ]
    with pytest.raises(ValueError, match="path must end in .json or .csv"):
        rl.check.export(tmp_path / "ada.txt", student="ada")
    with pytest.raises(ValueError, match="student must be a non-empty name"):
        rl.check.export(tmp_path / "x.json", student="  ")


def _export(folder, student, verdicts):
    """A student's export written through the real record: ``verdicts`` is [(exercise, score, total)]."""
    rl.check.clear_history()
    for exercise, score, total in verdicts:
        report = rl.check.Report(f"Exercise {exercise} - x")
        report.criteria.append(rl.check.Criterion("all", total, score == total))
        rl.check.show(report, quiet=True)
    folder.mkdir(parents=True, exist_ok=True)
    return rl.check.export(folder / f"{student}.json", student=student)


def test_verdicts_collects_a_class_into_one_csv(fresh_record, tmp_path, capsys):
    hand_in = tmp_path / "hand-in"
    _export(hand_in / "group-b", "bob", [("1.2", 0, 2), ("1.1", 3, 3)])
    _export(hand_in, "ada", [("10.1", 1, 1), ("2.1", 0, 2), ("2.1", 2, 2)])
    out = tmp_path / "summary.csv"
    assert main(["verdicts", str(hand_in), "-o", str(out)]) == 0
    assert capsys.readouterr().out.strip() == str(out)
    rows = list(csv.DictReader(out.open()))
    assert list(rows[0]) == list(importlib.import_module("rlbook.check.export").COLUMNS)
    assert [(r["student"], r["exercise"], r["score"], r["total"], r["passed"], r["attempts"]) for r in rows] == [
        ("ada", "2.1", "2", "2", "True", "2"),
        ("ada", "10.1", "1", "1", "True", "1"),  # 10.1 after 2.1: numbers, not strings
        ("bob", "1.1", "3", "3", "True", "1"),
        ("bob", "1.2", "0", "2", "False", "1"),
    ]
    (hand_in / "notes.json").write_text('{"not": "an export"}')  # stray files: skipped with a warning
    (hand_in / "broken.json").write_text("{broken")
    assert main(["verdicts", str(hand_in), "-o", str(out)]) == 0
    err = capsys.readouterr().err
    assert "notes.json is not a verdict export" in err and "not JSON" in err
    assert len(list(csv.DictReader(out.open()))) == 4


def test_verdicts_merge_names_files_and_hidden_cases(fresh_record, tmp_path, capsys, monkeypatch):
    hand_in = tmp_path / "hand-in"
    _export(hand_in / "monday", "Bob", [("1.1", 3, 3), ("1.1", 1, 3)])
    _export(hand_in / "tuesday", " bob ", [("1.1", 2, 3)])
    rl.check.clear_history()
    report = rl.check.Report("Exercise 2.2 - x")
    report.criteria.append(rl.check.Criterion("all", 2, True))
    report.hidden = 2  # passed, but two hidden cases did not run
    rl.check.show(report, quiet=True)
    rl.check.export(hand_in / "ada.json", student="ada")
    out = tmp_path / "summary.csv"
    assert main(["verdicts", str(hand_in), "-o", str(out)]) == 0
    rows = {(r["student"], r["exercise"]): r for r in csv.DictReader(out.open())}
    assert set(rows) == {("bob", "1.1"), ("ada", "2.2")}
    bob = rows["bob", "1.1"]
    assert (bob["best"], bob["attempts"], bob["score"]) == ("3", "3", "0")  # the latest, best and attempts of both
    assert bob["hidden_ran"] == "True" and bob["version"] == rl.__version__ and bob["grading"] == "False"
    ada = rows["ada", "2.2"]
    assert (ada["score"], ada["passed"], ada["hidden_ran"]) == ("2", "False", "False")


# -- Binder and make ---------------------------------------------------------------------------------
def test_binder_installs_the_package_with_the_pins_and_warms_the_cache():
    post = ROOT / "binder" / "postBuild"
    assert os.access(post, os.X_OK)
    assert subprocess.run(["bash", "-n", str(post)], capture_output=True).returncode == 0
    commands = [line.strip() for line in post.read_text().splitlines() if line.strip() and not line.startswith("#")]
    assert "python -m pip install --no-cache-dir -c constraints.txt ." in commands
    assert commands[-1] == "python -m rlbook.warmup"
    requirements = (ROOT / "binder" / "requirements.txt").read_text().splitlines()
    constraint = [line.split()[1] for line in requirements if line.startswith("-c ")]
    assert [(ROOT / "binder" / c).resolve() for c in constraint] == [ROOT / "constraints.txt"]
    runtime = (ROOT / "binder" / "runtime.txt").read_text().strip()
    assert runtime.startswith("python-") and tuple(map(int, runtime[7:].split("."))) >= (3, 11)


def test_make_bundle_runs_the_command():
    if shutil.which("make") is None:
        pytest.skip("no make")
    done = subprocess.run(["make", "-n", "bundle"], cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 0 and "rlbook bundle rlbook-course.zip" in done.stdout


# -- hidden cases outside the package, and the bundle installed as a student would ---------------------
# Pieces of the hidden cases moved to grading/hidden.py (their seeds and parameters), compared with
# whitespace taken out: none may appear in the package a student installs.
HIDDEN_PIECES = (
    "[21, 22, 23, 24, 25]",
    "[11, 12, 13, 14]",
    '("maze-15x15", 0.5, 0.95, EpsilonGreedy(0.2), 3, 2)',
    '("sutton-dyna-maze", 30, 4, 2, {})',
    '("sutton-dyna-maze", 20, 4, 2, {})',
    "MaxBoltzmann(0.6, 15.0)",
    "_trace_cases(161, 3)",
    "_trace_cases(162, 3)",
    '_watkins_cases(163, 2, "tied")',
    '165, 2, "exploratory"',
    "(random_mdp(5), 0.5, 4)",
    "_rows(3, 60)",
    "_rows(6, 80)",
    "_rows(8, 80)",
    "(100 + k) for k in range(20)",
    "ties[::-1]",
    "size=(9, 8)",
    "(3, 6), (6, 4), (2, 7), (5, 4)",
    "(20, 9, -0.9), (10, 12, 0.3)",
    "g.integers(1, 60)",
    "g.integers(1, 80)",
    "[0.1 * k for k in range(5)]",
    "(25, 6, 3.0), (7, 30, 0.25), (4, 5, 8.0)",
    "(8, 8, 2.0), (3, 20, 5.0)",
    "(3, 3, 1.0), (20, 20, 1.0)",
)


def _squeezed(text):
    return "".join(text.split())


def test_the_wheel_holds_no_grader_folder_and_no_hidden_case(bundle):
    grader = _squeezed((ROOT / "grading" / "hidden.py").read_text())
    pieces = [_squeezed(p) for p in HIDDEN_PIECES]
    assert all(p in grader for p in pieces)  # the pieces are those of the grader's cases
    with zipfile.ZipFile(bundle[0]) as z:
        _, wheel = _wheel_of(z)
    names = wheel.namelist()
    assert not [n for n in names if n.startswith("grading/") or n.endswith("hidden.py") or "/grading/" in n]
    sources = [n for n in names if n.startswith("rlbook/check/") and n.endswith(".py")]  # where the checks live
    assert "rlbook/check/ch7.py" in sources
    for name in sources:
        text = _squeezed(wheel.read(name).decode())
        found = [p for p, q in zip(HIDDEN_PIECES, pieces) if q in text]
        assert not found, f"{name} holds hidden cases: {found}"


def test_every_check_announces_its_hidden_cases_and_grading_holds_them(monkeypatch):
    """The package's checks hold only visible cases and, per criterion, the number of hidden ones;
    grading/hidden.py holds at least that many for each (and nothing for a criterion that does not
    exist)."""
    import inspect

    import rlbook.check as rc
    from rlbook.check.grade import EXERCISES, load_cases

    announced = {}
    real = rc.criterion

    def recording(report, name, points, cases, run_case):
        announced[rc._exercise_of(report.title), name] = cases[1]
        return real(report, name, points, cases, run_case)

    for module in {
        inspect.getmodule(getattr(rc, check).__wrapped__) for checks in EXERCISES.values() for check, _ in checks
    }:
        monkeypatch.setattr(module, "criterion", recording)

    def stub(*args, **kwargs):
        raise NotImplementedError

    monkeypatch.delenv("RLBOOK_GRADING", raising=False)
    for checks in EXERCISES.values():
        for check, names in checks:
            report = getattr(rc, check)(*[stub] * len(names), quiet=True)
            assert not report.passed
    inline = {k: v for k, v in announced.items() if not isinstance(v, int) and len(v)}
    assert not inline, f"hidden cases inline in the package: {sorted(inline)}"
    cases = load_cases(ROOT / "grading")
    assert set(cases) <= set(announced), set(cases) - set(announced)
    short = {
        k: (n, len(cases.get(k, []))) for k, n in announced.items() if isinstance(n, int) and len(cases.get(k, [])) < n
    }
    assert not short, f"grading/hidden.py holds fewer hidden cases than announced: {short}"
    assert sum(n for n in announced.values() if isinstance(n, int)) > 300


def _site_folders():
    import site

    folders = list(site.getsitepackages()) + [site.getusersitepackages()]
    return [f for f in folders if Path(f).is_dir()]


@pytest.mark.timeout(600)
def test_the_bundle_installs_into_a_fresh_venv_and_checks_an_exercise(bundle, tmp_path):
    """As a student: unzip, make a venv, pip install -r requirements.txt from the folder, run a check.
    The venv sees this environment's packages (a .pth file) so that numba and the rest need no
    network (pip runs with --no-index); rlbook itself is installed from the bundle's wheel."""
    import importlib.util

    import nbformat

    from rlbook.check.grade import extract

    if importlib.util.find_spec("venv") is None or importlib.util.find_spec("ensurepip") is None:
        pytest.skip("this Python has no venv/ensurepip module to make a virtual environment with")
    with zipfile.ZipFile(bundle[0]) as z:
        z.extractall(tmp_path)
    course, venv = tmp_path / "rlbook-course", tmp_path / "venv"
    made = subprocess.run([sys.executable, "-m", "venv", str(venv)], capture_output=True, text=True, timeout=300)
    if made.returncode:
        pytest.skip(f"python -m venv fails here: {made.stderr.strip()[-300:]}")
    python = venv / ("Scripts/python.exe" if os.name == "nt" else "bin/python")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "RLBOOK_GRADING", "PYTHONHOME")}
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "numba-cache")
    purelib = subprocess.run(
        [str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        capture_output=True, text=True, env=env, check=True,
    ).stdout.strip()  # fmt: skip
    (Path(purelib) / "_rlbook_test_site.pth").write_text("".join(f"{f}\n" for f in _site_folders()))
    install = [str(python), "-m", "pip", "install", "--no-index", "--quiet", "-r", "requirements.txt"]
    done = subprocess.run(install, cwd=course, capture_output=True, text=True, env=env, timeout=400)
    if done.returncode and "No module named pip" in done.stderr:
        pytest.skip("the new venv has no pip")
    assert done.returncode == 0, done.stderr[-2000:]
    # A solution's function, as the student's notebook defines it, checked by the installed rlbook.
    solution = nbformat.read(ROOT / "solutions" / "02-fundamentals.ipynb", as_version=4)
    script = extract(solution).source(["my_greedy"]) + textwrap.dedent(
        """
        import importlib.util, json, os
        import rlbook
        report = rlbook.check.greedy_policy(my_greedy)
        os.environ["RLBOOK_GRADING"] = "1"  # no grading/ in a student's install: the hidden cases cannot run
        graded = rlbook.check.greedy_policy(my_greedy, quiet=True)
        print(json.dumps(dict(
            file=rlbook.__file__, passed=report.passed, score=report.score, total=report.total,
            hidden=report.hidden, graded_hidden=graded.hidden, grading=importlib.util.find_spec("grading") is not None,
            cases=str(rlbook.check.grade.repository_cases()),
        )))
        """
    )
    ran = subprocess.run([str(python), "-c", script], cwd=course, capture_output=True, text=True, env=env, timeout=300)
    assert ran.returncode == 0, ran.stderr[-2000:]
    text, result = ran.stdout, json.loads(ran.stdout.strip().splitlines()[-1])
    assert Path(result["file"]).resolve().is_relative_to(venv.resolve())  # the bundle's wheel, not this checkout
    assert "PASS  ties go to the lowest index" in text and "2 more checks are hidden" in text
    assert (result["passed"], result["score"], result["total"], result["hidden"]) == (True, 3, 3, 2)
    assert (result["graded_hidden"], result["grading"], result["cases"]) == (2, False, "None")
    # The course opens from the folder: rlbook lab keeps the bundle's notebooks and would start JupyterLab.
    rlbook = venv / ("Scripts/rlbook.exe" if os.name == "nt" else "bin/rlbook")
    lab = subprocess.run(
        [str(rlbook), "lab", ".", "--print-only", "--no-warm"], cwd=course, capture_output=True, text=True, env=env
    )
    assert lab.returncode == 0 and "copied 0 notebooks" in lab.stdout, lab.stderr
    assert lab.stdout.strip().splitlines()[-1].split()[1:3] == ["-m", "jupyterlab"]
