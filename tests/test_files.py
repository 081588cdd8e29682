"""Nothing lost: results, problems and Simulator sessions are written atomically, load back exactly,
give the same bytes when saved twice (but for the CPU times and the backend), and a truncated,
foreign or pickled file is refused with a clear error (issue 12, parts 2-3)."""

import io
import json
import os
import pickle
import re
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

import rlbook as rl
from rlbook.files import atomic_write
from rlbook.results import volatile_entries
from rlbook.widgets.simulator.model import world_options

ROOT = Path(__file__).resolve().parents[1]
MAZE = "S...#\n.##.#\n...#.\n#....\n....G"


def world():
    return rl.GridWorld(MAZE, name="files maze")


def results(seed=3):
    """A result with every kind of record: episode records and per-step series (PS)."""
    return rl.run(
        world(), rl.PrioritizedSweeping(n_planning=3), episodes=6, runs=2, seed=seed, step_records=True, progress=False
    )


def comparison(seed=3):
    agents = {"Q": rl.QLearning(), "Dyna": rl.DynaQ(n_planning=2), "PS": rl.PrioritizedSweeping(n_planning=2)}
    return rl.compare(world(), agents, episodes=5, runs=2, seed=seed, progress=False)


def entries(path) -> dict:
    """Entry name -> (uncompressed bytes, the entry's raw bytes in the archive, its header fields)."""
    with zipfile.ZipFile(path) as z:
        return {i.filename: (z.read(i), i.date_time, i.compress_type, i.CRC) for i in z.infolist()}


def zero_cpu(result):
    result.cpu_time = np.zeros_like(result.cpu_time)
    return result


def old_save(path, result):
    """A file as rlbook wrote it before its own zip writer: np.savez_compressed, timestamps of the
    save, the backend inside the metadata."""
    arrays, meta = result._payload()
    meta = {"kind": "RunResult", **meta}
    np.savez_compressed(path, **arrays, meta=np.array(json.dumps(meta)))


# -- identical bytes ---------------------------------------------------------------------------------
def test_saving_the_same_results_twice_gives_the_same_bytes(tmp_path):
    res = results()
    first = res.save(tmp_path / "a").read_bytes()
    time.sleep(2.1)  # a zip timestamp has 2-second resolution: a stamped save would now differ
    assert res.save(tmp_path / "b").read_bytes() == first
    with zipfile.ZipFile(tmp_path / "b.npz") as z:
        assert {i.date_time for i in z.infolist()} == {(1980, 1, 1, 0, 0, 0)}
        assert {i.compress_type for i in z.infolist()} == {zipfile.ZIP_DEFLATED}
        names = z.namelist()
    # Fixed order: the metadata, the records, the measured CPU time and the backend last.
    assert names[0] == "meta.npy" and names[-2:] == ["cpu_time.npy", "volatile.npy"]
    assert volatile_entries(names) == ["cpu_time.npy", "volatile.npy"]
    assert "backend" not in json.loads(str(np.load(tmp_path / "b.npz")["meta"]))


def test_two_equal_computations_differ_only_in_the_volatile_entries(tmp_path):
    a, b = results(), results()
    assert not np.array_equal(a.cpu_time, b.cpu_time) or a.cpu_time.sum() == 0  # measured, so it differs
    ea, eb = entries(a.save(tmp_path / "a")), entries(b.save(tmp_path / "b"))
    assert ea.keys() == eb.keys()
    stable = [n for n in ea if n not in volatile_entries(ea)]
    assert len(stable) == len(ea) - 2 and "step/queue_length/values.npy" in stable
    assert all(ea[n] == eb[n] for n in stable)
    # With the CPU time zeroed, the whole files are equal byte for byte.
    assert zero_cpu(a).save(tmp_path / "a").read_bytes() == zero_cpu(b).save(tmp_path / "b").read_bytes()


def test_the_backend_is_kept_out_of_the_compared_part(tmp_path):
    numba = rl.run(world(), rl.Sarsa(), episodes=5, runs=2, seed=1, backend="numba", progress=False)
    reference = rl.run(world(), rl.Sarsa(), episodes=5, runs=2, seed=1, backend="reference", progress=False)
    assert numba.backend != reference.backend
    ea, eb = entries(numba.save(tmp_path / "n")), entries(reference.save(tmp_path / "r"))
    assert [n for n in ea if ea[n] != eb[n]] == ["cpu_time.npy", "volatile.npy"]
    assert rl.RunResult.load(tmp_path / "r.npz").backend == "reference"


def test_a_comparison_saved_twice_gives_the_same_bytes_and_loads_back_exactly(tmp_path):
    one, two = comparison(), comparison()
    assert one.save(tmp_path / "c").read_bytes() == one.save(tmp_path / "d").read_bytes()
    e1, e2 = entries(tmp_path / "c.npz"), entries(two.save(tmp_path / "e"))
    assert all(e1[n] == e2[n] for n in e1 if n not in volatile_entries(e1))
    for name in two:
        zero_cpu(one[name]), zero_cpu(two[name])
    assert one.save(tmp_path / "c").read_bytes() == two.save(tmp_path / "e").read_bytes()
    back = rl.Comparison.load(tmp_path / "c.npz")
    assert back == one and back.names() == ["Q", "Dyna", "PS"]
    assert [back[n].backend for n in back] == [one[n].backend for n in one]


# -- loading back exactly, and old files ---------------------------------------------------------------
def test_a_result_loads_back_bit_for_bit(tmp_path):
    res = results()
    res.extra = {"note": "x", "iterations": 4, "nested": {"b": [1, 2], "a": 0.1}}
    back = rl.RunResult.load(res.save(tmp_path / "r"))
    assert back == res
    for name in ("steps", "reward", "cpu_time", "updates", "truncated", "Q"):
        assert getattr(back, name).dtype == getattr(res, name).dtype
        assert getattr(back, name).tobytes() == getattr(res, name).tobytes()
    assert list(back.episode_records) == ["real_updates", "planning_updates"]
    assert np.array_equal(back.step_series("queue_length", 1), res.step_series("queue_length", 1))
    assert back.extra == res.extra and back.backend == res.backend


def test_files_written_the_old_way_still_load(tmp_path):
    res = results()
    old_save(tmp_path / "old.npz", res)
    with zipfile.ZipFile(tmp_path / "old.npz") as z:
        assert "volatile.npy" not in z.namelist()
    assert rl.RunResult.load(tmp_path / "old.npz") == res
    cmp = comparison()
    arrays, meta = cmp.payload()
    np.savez_compressed(tmp_path / "oldc.npz", **arrays, meta=np.array(json.dumps({"kind": "Comparison", **meta})))
    assert rl.Comparison.load(tmp_path / "oldc.npz") == cmp


# -- refused clearly -----------------------------------------------------------------------------------
def test_a_truncated_file_is_refused_at_any_length(tmp_path):
    data = results().save(tmp_path / "r").read_bytes()
    for cut in sorted({1, 4, 30, 100, *range(0, len(data), max(1, len(data) // 23)), len(data) - 1}):
        (tmp_path / "t.npz").write_bytes(data[:cut])
        with pytest.raises(ValueError, match=r"t\.npz"):
            rl.RunResult.load(tmp_path / "t.npz")


def test_a_damaged_entry_is_refused(tmp_path):
    path = results().save(tmp_path / "r")
    data = bytearray(path.read_bytes())
    start = data.index(b"Q.npy") + 40  # inside the compressed Q table
    data[start : start + 8] = b"\xff" * 8
    path.write_bytes(bytes(data))
    with pytest.raises(ValueError, match="r.npz"):
        rl.RunResult.load(path)


def test_a_pickled_file_is_refused_and_never_unpickled(tmp_path):
    marker = tmp_path / "unpickled"

    class Payload:
        def __reduce__(self):
            return (Path.touch, (marker,))

    (tmp_path / "plain.npz").write_bytes(pickle.dumps(Payload()))
    with pytest.raises(ValueError, match="not a result file of rlbook") as info:
        rl.RunResult.load(tmp_path / "plain.npz")
    assert "pickle" not in str(info.value).replace(str(tmp_path), "")  # it never suggests allow_pickle=True
    # An .npz whose metadata entry is an object array (pickled inside the archive).
    buffer = io.BytesIO()
    np.lib.format.write_array(buffer, np.array([Payload()], dtype=object), allow_pickle=True)
    with zipfile.ZipFile(tmp_path / "obj.npz", "w") as z:
        z.writestr("meta.npy", buffer.getvalue())
    os.link(tmp_path / "obj.npz", tmp_path / "obj.session.npz")
    for load in (rl.RunResult.load, rl.Comparison.load, rl.widgets.simulator.SimulatorModel().load_session):
        with pytest.raises(ValueError, match="not a result file of rlbook: it holds Python objects") as info:
            load(tmp_path / ("obj.session.npz" if "session" in load.__name__ else "obj.npz"))
        assert "pickle" not in str(info.value).replace(str(tmp_path), "")
    assert not marker.exists()


def test_foreign_and_inconsistent_archives_are_refused(tmp_path):
    cases = {
        "list.npz": {"meta": np.array(json.dumps([1, 2]))},
        "other.npz": {"meta": np.array(json.dumps({"kind": "Something"}))},
        "empty.npz": {"meta": np.array(json.dumps({"kind": "RunResult"}))},
        "badvolatile.npz": {
            "meta": np.array(json.dumps({"kind": "Comparison", "names": ["a"], "results": [{}]})),
            "volatile": np.array(json.dumps({"backends": ["numba", "numba"]})),
        },
        "notdict.npz": {"meta": np.array(json.dumps({"kind": "Comparison", "names": ["a"], "results": [3]}))},
    }
    for name, arrays in cases.items():
        np.savez(tmp_path / name, **arrays)
    for name, load, pattern in [
        ("list.npz", rl.RunResult.load, "holds a list, not a RunResult"),
        ("other.npz", rl.RunResult.load, "holds a Something, not a RunResult"),
        ("empty.npz", rl.RunResult.load, "not a complete RunResult file: missing 'steps'"),
        ("badvolatile.npz", rl.Comparison.load, "backend per result"),
        ("notdict.npz", rl.Comparison.load, "not a complete Comparison file"),
    ]:
        with pytest.raises(ValueError, match=pattern):
            load(tmp_path / name)


def test_no_pickle_anywhere_in_the_library():
    sources = {p: p.read_text() for p in (ROOT / "rlbook").rglob("*.py")}
    for path, text in sources.items():
        code = "\n".join(line.split("#")[0] for line in text.splitlines())
        assert not re.search(r"^\s*(import|from)\s+(c?pickle|dill|joblib|shelve|marshal)\b", code, re.M), path
        assert "allow_pickle=True" not in code, path
        for call in re.findall(r"np\.load\([^)]*\)", code):
            assert "allow_pickle=False" in call, (path, call)


# -- atomic writes ---------------------------------------------------------------------------------------
def test_atomic_write_refuses_bad_arguments_clearly(tmp_path):
    with pytest.raises(TypeError, match="data must be bytes"):
        atomic_write(tmp_path / "x", 3)
    with pytest.raises(TypeError, match="path must be a str"):
        atomic_write(3, b"")
    with pytest.raises(ValueError, match="does not exist"):
        atomic_write(tmp_path / "no" / "x", b"")
    with pytest.raises(ValueError, match="is a folder"):
        atomic_write(tmp_path, b"")


def test_a_failing_writer_keeps_the_old_file_and_leaves_no_temporary(tmp_path):
    path = atomic_write(tmp_path / "f.bin", b"old")

    def writer(f):
        f.write(b"new, half")
        raise KeyboardInterrupt  # even an interrupt (BaseException) cleans up

    with pytest.raises(KeyboardInterrupt):
        atomic_write(path, writer)
    assert path.read_bytes() == b"old" and [p.name for p in tmp_path.iterdir()] == ["f.bin"]
    os.chmod(path, 0o600)
    atomic_write(path, "new")
    assert path.read_text() == "new" and path.stat().st_mode & 0o777 == 0o600  # the mode is kept


KILL_SAVE = r"""
import os, sys, time
import numpy as np
import rlbook.files as files
import rlbook as rl
mode, path = sys.argv[1], sys.argv[2]
if mode == "writer":
    def slow(f):
        for _ in range(10**6):
            f.write(b"x" * 65536)
            f.flush()
            print("writing", flush=True)
            time.sleep(0.01)
    files.atomic_write(path, slow)
else:
    # The real save of a large result, stopped at the fsync before the rename.
    def hang(fd):
        print("writing", flush=True)
        time.sleep(600)
    files.os.fsync = hang
    steps = np.arange(400 * 2000).reshape(400, 2000)
    res = rl.RunResult(steps=steps, reward=-steps * 1.0, cpu_time=np.zeros(steps.shape), updates=steps,
                       truncated=steps % 7 == 0, Q=np.random.default_rng(0).random((400, 300, 4)))
    res.save(path)
"""


@pytest.mark.parametrize("mode", ["writer", "save"])
def test_a_save_killed_midway_leaves_the_old_file_intact(tmp_path, mode):
    target = tmp_path / "result.npz"
    old = results()
    old.save(target)
    before = target.read_bytes()
    env = dict(os.environ, NUMBA_CACHE_DIR=str(ROOT / ".numba_cache"), MPLBACKEND="Agg")
    child = subprocess.Popen(
        [sys.executable, "-c", KILL_SAVE, mode, str(target)], stdout=subprocess.PIPE, env=env, cwd=ROOT
    )
    try:
        for _ in range(3 if mode == "writer" else 1):  # a few chunks into the write
            assert child.stdout.readline() == b"writing\n"
        child.send_signal(signal.SIGKILL)
        assert child.wait(30) == -signal.SIGKILL
    finally:
        child.kill()
        child.stdout.close()
    assert target.read_bytes() == before
    assert rl.RunResult.load(target) == old
    leftovers = [p for p in tmp_path.iterdir() if p != target]
    assert len(leftovers) == 1 and leftovers[0].name.startswith(".result.npz.") and leftovers[0].suffix == ".tmp"
    assert leftovers[0].stat().st_size > 0  # the kill came mid-write: only the hidden temporary is partial
    # The next save removes the dead writer's temporary, but never a live writer's.
    live = tmp_path / f".result.npz.{os.getppid()}.abc.tmp"
    live.write_bytes(b"partial")
    old.save(target)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["result.npz", live.name])


# -- problems and Simulator sessions ----------------------------------------------------------------------
def simulator():
    sim = rl.widgets.Simulator(world(), episodes=5, runs=2, seed=4)
    sim.add_agent("QLearning", "Q fast", alpha=0.5)
    sim.add_agent("DynaQ", n_planning=2, explore="Boltzmann")
    sim.add_agent("PolicyIteration", residual=float("inf"))
    sim.set_slip([0.1, 0.1, 0.6, 0.1, 0.1])
    sim.paint(0, 2, "teleport", to=(4, 0), reward=-2.0)
    sim.paint(1, 4, "wind", strength=2)
    return sim


def test_a_session_saves_and_loads_back_exactly(tmp_path):
    sim = simulator()
    sim.run()
    path = sim.save_session(tmp_path / "lesson")
    assert path.name == "lesson.session.npz" and sim.status.startswith("saved the session (3 agents, 3 results)")
    assert sim.save_session(tmp_path / "again").read_bytes() == path.read_bytes()
    other = rl.widgets.Simulator()
    loaded = other.load_session(tmp_path / "lesson")
    assert other.status.startswith("loaded the session"), other.status
    assert loaded == sim.results  # bit for bit, CPU times included
    assert other.model.world.text == sim.model.world.text
    assert world_options(other.model.world) == world_options(sim.model.world)  # slip, wind, teleports ...
    assert {n: s.to_json() for n, s in other.model.agents.items()} == {
        n: s.to_json() for n, s in sim.model.agents.items()
    }
    assert (other.model.episodes, other.model.runs, other.model.seed) == (5, 2, 4)
    assert (other.w_episodes.value, other.w_runs.value, other.w_seed.value) == (5, 2, 4)
    # Running the loaded session again gives the same numbers.
    again = other.run()
    for name in again:
        assert np.array_equal(again[name].Q, sim.results[name].Q)
        assert np.array_equal(again[name].steps, sim.results[name].steps)


def test_a_session_without_results_saves_too_and_the_buttons_do_it(tmp_path):
    sim = simulator()
    sim.w_path.value = str(tmp_path / "plan")
    sim.w_save_session.click()
    assert (tmp_path / "plan.session.npz").exists() and sim.status.startswith("saved the session (3 agents, 0 results)")
    other = rl.widgets.Simulator()
    other.w_path.value = str(tmp_path / "plan.session.npz")
    other.w_load_session.click()
    assert other.status.startswith("loaded the session") and len(other.results) == 0
    assert list(other.model.agents) == ["Q fast", "DynaQ", "PolicyIteration"]
    assert [n for _, n in other.w_agent_list.options] == ["Q fast", "DynaQ", "PolicyIteration"]


def test_a_bad_session_is_refused_and_changes_nothing(tmp_path):
    sim = simulator()
    sim.run()
    path = sim.save_session(tmp_path / "s")
    data = path.read_bytes()
    other = rl.widgets.Simulator()
    state = (other.model.world.text, dict(other.model.agents), other.model.episodes)

    def refused(pattern):
        assert other.load_session(tmp_path / "s") is None
        assert other.status.startswith("ValueError") and re.search(pattern, other.status), other.status
        assert (other.model.world.text, dict(other.model.agents), other.model.episodes) == state

    path.write_bytes(data[: len(data) // 3])
    refused("not a result file of rlbook")
    sim.save_results(tmp_path / "s")  # results, not a session
    os.replace(tmp_path / "s.npz", path)
    refused("holds a Comparison, not a SimulatorSession")
    with zipfile.ZipFile(io.BytesIO(data)) as z:
        arrays = {n.removesuffix(".npy"): np.load(io.BytesIO(z.read(n))) for n in z.namelist()}
    meta = json.loads(str(arrays["meta"]))
    for change, pattern in [
        (lambda m: m["session"]["agents"][0]["params"].update(alpha=7.0), "alpha"),
        (lambda m: m["session"]["agents"].append(m["session"]["agents"][0]), "two agents"),
        (lambda m: m["session"].update(episodes=-3), "episodes"),
        (lambda m: m["session"].update(format=99), "format 1"),
        (lambda m: m["session"]["problem"].update(map=m["session"]["problem"]["map"].replace("S", ".")), "start"),
        (lambda m: m["session"].update(agents=[]), "does not have"),
    ]:
        changed = json.loads(json.dumps(meta))
        change(changed)
        np.savez(path, **{**arrays, "meta": np.array(json.dumps(changed))})
        refused(pattern)


def test_a_problem_saves_and_loads_back_exactly(tmp_path):
    sim = simulator()
    txt, js = sim.save_problem(tmp_path / "p")
    other = rl.widgets.Simulator()
    other.load_problem_file(tmp_path / "p")
    a, b = sim.model.world, other.model.world
    assert a.text == b.text and world_options(a) == world_options(b) and world_options(a)["teleports"]
    assert np.array_equal(a.to_mdp().P, b.to_mdp().P)
    js.write_text(js.read_text()[:40])
    assert other.load_problem_file(tmp_path / "p") is None and "not complete JSON" in other.status


# -- the README's promises -------------------------------------------------------------------------------
def test_the_guarantees_name_tests_that_exist():
    readme = (ROOT / "README.md").read_text()
    section = readme.split("\n## Guarantees\n", 1)[1].split("\n## ", 1)[0]
    promises = [p for p in section.split("\n- ")[1:]]
    assert len(promises) == 7  # determinism, backends, bounds, stopping, validation, files, no pickle
    for promise in promises:
        named = re.findall(r"`tests/(\w+\.py)::(\w+)`", promise)
        assert named, promise[:60]
        for file, test in named:
            source = (ROOT / "tests" / file).read_text()
            assert re.search(rf"^def {test}\(", source, re.M), f"{file}::{test} does not exist"
    assert "constraints.txt" in section and "Linux x86-64" in section


@pytest.mark.timeout(60)
def test_the_makefile_names_only_files_that_exist():
    # issue 21: its comments cited a DESIGN.md that is not in the repository.
    text = (ROOT / "Makefile").read_text()
    named = set(re.findall(r"(?<![\w/.-])((?:[\w-]+/)*[\w-]+\.(?:md|py|cfg|toml|txt|json))\b", text))
    written = {"requirements.txt", "work/BENCHMARKS.md"}  # what its rules write
    missing = sorted(n for n in named - written if not (ROOT / n).exists())
    assert not missing, f"the Makefile names files that are not in the repository: {missing}"


@pytest.mark.timeout(60)
def test_the_readme_names_the_browser_prerequisite_and_an_honest_test_time():
    # issue 21: without Chromium the browser test is skipped, and the README never said so, nor
    # mentioned `make browser`; its fresh-clone time (10.4-11.2 min) did not hold (21 min under load).
    readme = " ".join((ROOT / "README.md").read_text().split())
    browser_rule = (ROOT / "Makefile").read_text().split("\nbrowser:", 1)[1].split("\n\n", 1)[0]
    assert "apt-get install -y chromium chromium-driver" in browser_rule  # what the README promises
    assert "`chromium` with its `chromium-driver`" in readme and "Run `make browser` once first" in readme
    assert "10.4-11.2" not in readme
    assert "depends on the machine" in readme and "15-27 minutes" in readme
