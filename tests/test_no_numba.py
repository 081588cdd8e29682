"""rlbook without numba (a browser's Python has none): everything imports and runs on the reference
backend, the numbers are numba's to the last bit, it says so once, an explicit ``backend="numba"``
is refused clearly, and chapter 1 executes at its light sizes.

numba is hidden in subprocesses by a ``sitecustomize`` module on PYTHONPATH that refuses to import
``numba`` and ``llvmlite``; a Jupyter kernel started from such a process inherits PYTHONPATH, so it
has no numba either. The parent process has numba and computes the twins' numbers to compare with.
Also the sizing rules of ``rlbook/scale.py`` (``rl.sized``, ``is_light``, ``RLBOOK_LIGHT``).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import rlbook as rl
from rlbook import scale

ROOT = Path(__file__).resolve().parent.parent
CHAPTER = ROOT / "chapters" / "01-introduction.ipynb"

HIDE_NUMBA = '''
import sys


class _NoNumba:
    """Refuse numba and llvmlite, as a Python without them would."""

    def find_spec(self, name, path=None, target=None):
        if name.partition(".")[0] in ("numba", "llvmlite"):
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)
        return None


sys.meta_path.insert(0, _NoNumba())
'''

# The worlds and agents both processes run: a slippery cliff (so DP sums over several outcomes).
SETUP = """
import numpy as np
import rlbook as rl

world = rl.problems.load("sutton-cliff")
slippery = world.replace(slip=[2, 10, 76, 10, 2])
agents = {
    "Q": rl.QLearning(alpha=0.5, gamma=1.0, explore=rl.EpsilonGreedy(0.1)),
    "SARSA": rl.Sarsa(alpha=0.5, gamma=1.0, explore=rl.EpsilonGreedy(0.1)),
    "Q(lambda)": rl.QLambda(alpha=0.3, gamma=0.95, lam=0.8, explore=rl.Boltzmann(0.5)),
}
"""

# What the subprocess computes with numba hidden, on backend="auto", saved for the parent.
NO_NUMBA_SCRIPT = (
    SETUP
    + """
import json, os, sys, warnings
out, report = sys.argv[1], {}
try:
    import numba  # noqa: F401
    report["numba_importable"] = True
except ImportError:
    report["numba_importable"] = False
import rlbook.check, rlbook.figures, rlbook.plot, rlbook.widgets  # noqa: F401  the chapters' imports
from rlbook import fast, scale

report["fast_numba"], report["cache_dir"] = fast.NUMBA, fast.CACHE_DIR
report["numba_cache_env"] = os.environ.get("NUMBA_CACHE_DIR")
report["is_light"], report["numba_available"] = scale.is_light(), scale.numba_available()
arrays = {}
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")  # every warning issued is recorded: the once-only rule is rlbook's
    report["sized"] = rl.sized(30, light=3)
    for _ in range(2):
        res = rl.run(world, agents["Q"], episodes=60, runs=3, seed=7)
    report["run_backend"] = res.backend
    for key in ("steps", "reward", "updates", "truncated", "Q"):
        arrays[f"run.{key}"] = getattr(res, key)
    cmp = rl.compare(world, agents, episodes=40, runs=2, seed=3, n_jobs=-1)
    report["compare_backends"] = sorted({r.backend for _, r in cmp.items()})
    for name, r in cmp.items():
        arrays[f"compare.{name}.steps"], arrays[f"compare.{name}.Q"] = r.steps, r.Q
    vi = rl.value_iteration(slippery, gamma=0.9, residual=1e-9)
    pi = rl.policy_iteration(slippery, gamma=0.9, residual=1e-9)
    ev = rl.policy_evaluation(slippery, pi.policy, gamma=0.9, residual=1e-9)
    for name, r in (("vi", vi), ("pi", pi), ("ev", ev)):
        arrays[f"{name}.V"], arrays[f"{name}.policy"] = r.V, r.policy
        arrays[f"{name}.sweeps"] = np.array(r.sweeps)
    arrays["td0.V"] = rl.td0(slippery, pi.policy, alpha=0.1, gamma=0.9, episodes=30, seed=5).V
    arrays["horizon.V"] = rl.finite_horizon(slippery, horizon=8).V
report["warnings"] = [[w.category.__name__, str(w.message), os.path.basename(w.filename)] for w in caught]

refusals = {
    "run": lambda: rl.run(world, agents["Q"], episodes=1, backend="numba"),
    "compare": lambda: rl.compare(world, agents, episodes=1, backend="numba"),
    "value_iteration": lambda: rl.value_iteration(slippery, gamma=0.9, backend="numba"),
    "policy_iteration": lambda: rl.policy_iteration(slippery, gamma=0.9, backend="numba"),
    "policy_evaluation": lambda: rl.policy_evaluation(slippery, pi.policy, gamma=0.9, backend="numba"),
    "rl.fast.loop": lambda: rl.fast.loop,
}
report["refusals"] = {}
for name, call in refusals.items():
    try:
        call()
        report["refusals"][name] = None
    except Exception as error:
        report["refusals"][name] = [type(error).__name__, isinstance(error, ImportError), str(error)]
np.savez(out + ".npz", **arrays)
with open(out + ".json", "w") as f:
    json.dump(report, f)
"""
)

# Execute a chapter with nbconvert's ExecutePreprocessor; its kernel inherits the hidden numba.
EXECUTE_SCRIPT = """
import json, sys
import nbformat
from nbconvert.preprocessors import ExecutePreprocessor

source, out, cwd = sys.argv[1:4]
nb = nbformat.read(source, as_version=4)
ExecutePreprocessor(timeout=600, kernel_name="python3").preprocess(nb, {"metadata": {"path": cwd}})
nbformat.write(nb, out)
"""


def _hidden_env(folder: Path) -> dict:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "sitecustomize.py").write_text(HIDE_NUMBA)
    env = {k: v for k, v in os.environ.items() if k not in ("RLBOOK_LIGHT", "NUMBA_CACHE_DIR")}
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(folder), env.get("PYTHONPATH", "")) if p)
    env.update(MPLBACKEND="Agg", RLBOOK_PROGRESS="0")
    return env


def _run(args, env, timeout=300):
    done = subprocess.run(args, env=env, cwd=ROOT, capture_output=True, text=True, timeout=timeout)
    assert done.returncode == 0, f"{args[:3]} failed ({done.returncode}):\n{done.stdout}\n{done.stderr[-4000:]}"
    return done


@pytest.fixture(scope="module")
def hidden(tmp_path_factory):
    return _hidden_env(tmp_path_factory.mktemp("no_numba"))


@pytest.fixture(scope="module")
def no_numba(hidden, tmp_path_factory):
    """What the subprocess without numba computed: (report dict, arrays)."""
    out = str(tmp_path_factory.mktemp("no_numba_out") / "result")
    _run([sys.executable, "-c", NO_NUMBA_SCRIPT, out], hidden)
    with open(out + ".json") as f:
        report = json.load(f)
    with np.load(out + ".npz") as data:
        arrays = {k: data[k] for k in data.files}
    return report, arrays


def test_the_subprocess_really_has_no_numba(no_numba):
    report, _ = no_numba
    assert report["numba_importable"] is False
    assert report["numba_available"] is False and report["fast_numba"] is False
    # The numba cache set-up in rlbook/fast/__init__.py did not run.
    assert report["cache_dir"] is None and report["numba_cache_env"] is None


def test_auto_runs_the_reference_with_numbas_numbers(no_numba):
    report, arrays = no_numba
    assert report["run_backend"] == "reference" and report["compare_backends"] == ["reference"]
    ns = {}
    exec(SETUP, ns)
    world, slippery, agents = ns["world"], ns["slippery"], ns["agents"]
    res = rl.run(world, agents["Q"], episodes=60, runs=3, seed=7, backend="numba")
    assert res.backend == "numba"
    expected = {f"run.{key}": getattr(res, key) for key in ("steps", "reward", "updates", "truncated", "Q")}
    cmp = rl.compare(world, agents, episodes=40, runs=2, seed=3, n_jobs=-1, backend="numba")
    for name, r in cmp.items():
        expected[f"compare.{name}.steps"], expected[f"compare.{name}.Q"] = r.steps, r.Q
    vi = rl.value_iteration(slippery, gamma=0.9, residual=1e-9, backend="numba")
    pi = rl.policy_iteration(slippery, gamma=0.9, residual=1e-9, backend="numba")
    ev = rl.policy_evaluation(slippery, pi.policy, gamma=0.9, residual=1e-9, backend="numba")
    for name, r in (("vi", vi), ("pi", pi), ("ev", ev)):
        expected[f"{name}.V"], expected[f"{name}.policy"], expected[f"{name}.sweeps"] = r.V, r.policy, r.sweeps
    # Prediction and the other optimality models are plain numpy either way: they run, and agree.
    expected["td0.V"] = rl.td0(slippery, pi.policy, alpha=0.1, gamma=0.9, episodes=30, seed=5).V
    expected["horizon.V"] = rl.finite_horizon(slippery, horizon=8).V
    assert sorted(arrays) == sorted(expected)
    for key, value in expected.items():
        np.testing.assert_array_equal(arrays[key], value, err_msg=key)
    # The runs learnt something: equal numbers of a run that did nothing would prove little.
    assert arrays["run.steps"][:, -10:].mean() < arrays["run.steps"][:, :3].mean()
    assert np.count_nonzero(arrays["vi.V"]) > 0.9 * len(arrays["vi.V"]) - 2


def test_it_says_so_once_across_many_calls(no_numba):
    report, _ = no_numba
    ours = [w for w in report["warnings"] if w[0] == "ReferenceBackendWarning"]
    assert len(ours) == 1, report["warnings"]
    _, message, filename = ours[0]
    assert "numba is not installed" in message and "reference backend" in message and "pip install numba" in message
    # Issued by the first call, rl.sized, and pointed at the caller's code, not at rlbook's.
    assert filename == "<string>"
    assert report["sized"] == 3 and report["is_light"] is True
    assert [w for w in report["warnings"] if w[0] != "ReferenceBackendWarning"] == []


@pytest.mark.parametrize(
    "call", ["run", "compare", "value_iteration", "policy_iteration", "policy_evaluation", "rl.fast.loop"]
)
def test_explicit_numba_is_refused_clearly(no_numba, call):
    report, _ = no_numba
    refusal = report["refusals"][call]
    assert refusal is not None, f"{call}(backend='numba') ran without numba"
    _, is_import_error, message = refusal
    assert is_import_error
    assert "needs numba, which is not installed" in message
    assert "pip install numba" in message and "backend='reference'" in message


@pytest.mark.parametrize("module", ["rlbook.warmup", "rlbook.fast.warm"])  # the command, and its first name
def test_make_warm_has_nothing_to_do(hidden, module):
    done = _run([sys.executable, "-m", module], hidden, timeout=60)
    assert done.stdout.strip().startswith("numba missing: nothing to warm")


def test_chapter_1_executes_without_numba_at_light_sizes(hidden, tmp_path):
    out = tmp_path / "executed.ipynb"
    _run([sys.executable, "-c", EXECUTE_SCRIPT, str(CHAPTER), str(out), str(CHAPTER.parent)], hidden, timeout=600)
    import nbformat

    nb = nbformat.read(out, as_version=4)
    code = [c for c in nb.cells if c.cell_type == "code"]
    errors = [o for c in code for o in c.outputs if o.output_type == "error"]
    assert errors == [], [f"{e.ename}: {e.evalue}" for e in errors]
    stderr = "".join(o.text for c in code for o in c.outputs if o.output_type == "stream" and o.name == "stderr")
    assert stderr.count("ReferenceBackendWarning") == 1, stderr[:2000]
    stdout = "".join(o.text for c in code for o in c.outputs if o.output_type == "stream" and o.name == "stdout")
    # The no-numba detection itself picked the light sizes (RLBOOK_LIGHT is unset in the kernel).
    assert "shortest greedy paths (of 10) after episodes (50, 1000)" in stdout
    assert "of 5 runs" in stdout


# -- rl.sized and is_light (rlbook/scale.py), in this process (numba importable) -----------------------
def test_sized_follows_rlbook_light(monkeypatch):
    assert scale.numba_available() is True
    monkeypatch.delenv("RLBOOK_LIGHT", raising=False)
    assert scale.is_light() is False and rl.sized(20, light=3) == 20
    for value, light, size in (("1", True, 3), (" 1 ", True, 3), ("0", False, 20), ("", False, 20)):
        monkeypatch.setenv("RLBOOK_LIGHT", value)
        assert scale.is_light() is light, value
        assert rl.sized(20, light=3) == size, value
    # Any object: sizes, tuples of checkpoints, ranges of seeds.
    monkeypatch.setenv("RLBOOK_LIGHT", "1")
    assert rl.sized((50, 2000), light=(50,)) == (50,) and rl.sized(range(5), light=range(2)) == range(2)


def test_forced_light_sizes_with_numba_say_nothing(monkeypatch):
    monkeypatch.setenv("RLBOOK_LIGHT", "1")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert rl.sized(20, light=3) == 3
        res = rl.run(rl.problems.load("sutton-cliff"), rl.QLearning(alpha=0.5, gamma=1.0), episodes=2)
    assert res.backend == "numba"
    assert [w for w in caught if issubclass(w.category, rl.ReferenceBackendWarning)] == []


@pytest.mark.parametrize("value", ["yes", "true", "2", "light"])
def test_a_bad_rlbook_light_is_one_clear_error(monkeypatch, value):
    monkeypatch.setenv("RLBOOK_LIGHT", value)
    with pytest.raises(ValueError, match=rf"RLBOOK_LIGHT must be 0 .* or 1 .*, or unset; got '{value}'"):
        rl.sized(20, light=3)


def test_sized_takes_light_by_keyword_only():
    with pytest.raises(TypeError):
        rl.sized(20, 3)


def test_auto_is_the_dp_default_and_picks_numba_here():
    # Same values as explicit numba (and as the reference: the twins are bit-identical).
    mdp = rl.problems.load("sutton-cliff")
    auto = rl.value_iteration(mdp, gamma=0.9)
    for backend in ("numba", "reference"):
        np.testing.assert_array_equal(auto.V, rl.value_iteration(mdp, gamma=0.9, backend=backend).V)
    with pytest.raises(ValueError, match="backend must be one of 'auto', 'numba', 'reference', got 'gpu'"):
        rl.value_iteration(mdp, gamma=0.9, backend="gpu")


# -- every chapter without numba: minutes each on the reference backend, so opt-in ---------------------
EVERY_CHAPTER = sorted((ROOT / "chapters").glob("*.ipynb"))


@pytest.mark.skipif(
    os.environ.get("RLBOOK_NO_NUMBA_CHAPTERS") != "1",
    reason="set RLBOOK_NO_NUMBA_CHAPTERS=1 to execute every chapter with numba hidden (about 20 minutes)",
)
@pytest.mark.parametrize("chapter", EVERY_CHAPTER, ids=[p.stem for p in EVERY_CHAPTER])
def test_every_chapter_executes_without_numba(hidden, tmp_path, chapter):
    out = tmp_path / "executed.ipynb"
    _run([sys.executable, "-c", EXECUTE_SCRIPT, str(chapter), str(out), str(chapter.parent)], hidden, timeout=1200)
    import nbformat

    nb = nbformat.read(out, as_version=4)
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs if o.output_type == "error"]
    assert errors == [], [f"{e.ename}: {e.evalue}" for e in errors]
