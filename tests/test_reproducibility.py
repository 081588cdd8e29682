"""Reproducibility across processes (issue 12, part 2): the same call gives the same numbers in two
fresh Python processes, on either backend, serial or spread over cores, in every deterministic
record (steps, rewards, updates, truncation, the extra records) and in Q; the files they save are
the same bytes but for the CPU times and the backend; and a chapter experiment (the thesis's
fig 5.2, SARSA against Q-learning on the cliff) reproduces the same way.

Each process runs ``WORKLOAD`` and writes every record to one .npz. The two processes get different
hash seeds (``PYTHONHASHSEED``), so an order that depended on hashing would show.
"""

import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from rlbook.results import volatile_entries

ROOT = Path(__file__).resolve().parents[1]

WORKLOAD = r"""
import sys
from pathlib import Path
import numpy as np
import rlbook as rl

out = Path(sys.argv[1])
world = rl.GridWorld("S....#\n.##..#\n...#..\n#.....\n.o.#.G", slip=[0.05, 0.1, 0.7, 0.1, 0.05], name="repro")
agents = {
    "QLearning": rl.QLearning(alpha=0.3, explore=rl.EpsilonGreedy(0.2)),
    "Sarsa": rl.Sarsa(explore=rl.Boltzmann(T=0.5)),
    "SarsaLambda": rl.SarsaLambda(lam=0.8),
    "DynaQ": rl.DynaQ(n_planning=3),
    "PrioritizedSweeping": rl.PrioritizedSweeping(n_planning=3),
}
CONFIGS = {"numba-serial": ("numba", 1), "numba-cores": ("numba", -1), "reference": ("reference", 1)}
records = {}
for config, (backend, n_jobs) in CONFIGS.items():
    cmp = rl.compare(world, agents, episodes=12, runs=3, seed=11, backend=backend, n_jobs=n_jobs,
                     step_records=True, progress=False)
    cmp.save(out / f"{config}.npz")
    for name, res in cmp.items():
        for key in ("steps", "reward", "updates", "truncated", "Q"):
            records[f"{config}/{name}/{key}"] = getattr(res, key)
        for key, values in res.episode_records.items():
            records[f"{config}/{name}/episode/{key}"] = values
        for key, (values, count, cut) in res.step_records.items():
            records[f"{config}/{name}/step/{key}"] = values
            records[f"{config}/{name}/step/{key}/count"] = count
            records[f"{config}/{name}/step/{key}/cut"] = cut

# A chapter experiment at a small scale: fig 5.2's study (SARSA and Q-learning on the cliff).
data = rl.figures.replication.study_of("5.2").run(runs=3, episodes=50)
data.comparison.save(out / "fig5.2.npz")
for name, res in data.comparison.items():
    for key in ("steps", "reward", "updates", "truncated", "Q"):
        records[f"fig5.2/{name}/{key}"] = getattr(res, key)
for name, falls in data.falls.items():
    records[f"fig5.2/{name}/falls"] = np.asarray(falls)

# rl.sweep (when it exists): the default pool of spawned processes and a thread pool, on a grid
# that holds the QLearning agent above (epsilon 0.2), whose records must be those of rl.compare.
if hasattr(rl, "sweep"):
    from concurrent.futures import ThreadPoolExecutor

    for label, executor in (("sweep-pool", None), ("sweep-threads", ThreadPoolExecutor(2))):
        swept = rl.sweep(world, {"QLearning": agents["QLearning"]}, grid={"explore.epsilon": [0.05, 0.2]},
                         episodes=12, runs=3, seed=11, executor=executor, progress=False)
        for (name, point), res in swept.results.items():
            for key in ("steps", "reward", "updates", "truncated", "Q"):
                records[f"{label}/{name}@{point[0]}/{key}"] = getattr(res, key)
np.savez(out / "records.npz", **records)
"""


def run_workload(folder: Path, hash_seed: int, *args):
    folder.mkdir()
    env = dict(
        os.environ,
        NUMBA_CACHE_DIR=str(ROOT / ".numba_cache"),
        MPLBACKEND="Agg",
        RLBOOK_PROGRESS="0",
        PYTHONHASHSEED=str(hash_seed),
    )
    done = subprocess.run(
        [sys.executable, "-c", WORKLOAD, str(folder), *args],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    with np.load(folder / "records.npz", allow_pickle=False) as data:
        return {k: data[k] for k in data.files}


@pytest.fixture(scope="module")
def two_processes(tmp_path_factory):
    base = tmp_path_factory.mktemp("repro")
    return base, run_workload(base / "one", 1), run_workload(base / "two", 2)


def test_two_fresh_processes_give_the_same_numbers(two_processes):
    _, one, two = two_processes
    assert one.keys() == two.keys()
    configs = {k.split("/")[0] for k in one} - {"sweep-pool", "sweep-threads"}
    assert configs == {"numba-serial", "numba-cores", "reference", "fig5.2"}
    for key in one:
        assert one[key].dtype == two[key].dtype, key
        assert one[key].tobytes() == two[key].tobytes(), key  # bit for bit, NaN-safe
    # Every kind of record took part: extra episode records and per-step series included.
    assert "numba-serial/DynaQ/episode/planning_updates" in one
    assert "reference/PrioritizedSweeping/step/queue_length/count" in one
    assert one["numba-serial/PrioritizedSweeping/step/queue_length/count"].sum() > 0
    assert [v.shape for k, v in one.items() if k.startswith("fig5.2/") and k.endswith("/steps")] == [(3, 50)] * 2


def test_backends_and_cores_agree_exactly(two_processes):
    _, one, _ = two_processes
    serial = {k.split("/", 1)[1]: v for k, v in one.items() if k.startswith("numba-serial/")}
    assert len(serial) > 30
    for config in ("numba-cores", "reference"):
        for key, value in serial.items():
            other = one[f"{config}/{key}"]
            assert other.tobytes() == value.tobytes() and other.dtype == value.dtype, (config, key)


def test_the_records_are_not_trivial(two_processes):
    # A check of equality on records that never vary would prove nothing: the runs differ.
    _, one, _ = two_processes
    steps = one["numba-serial/QLearning/steps"]
    assert steps.shape == (3, 12) and len({tuple(r) for r in steps}) == 3
    assert not np.array_equal(one["numba-serial/QLearning/Q"], one["numba-serial/Sarsa/Q"])
    falls = [k for k in one if k.startswith("fig5.2/") and k.endswith("/falls")]
    assert len(falls) == 2 and sum(int(one[k].sum()) for k in falls) > 0


def test_the_saved_files_are_the_same_bytes_but_for_cpu_time_and_backend(two_processes):
    base, _, _ = two_processes
    for name in ("numba-serial.npz", "numba-cores.npz", "reference.npz", "fig5.2.npz"):
        with zipfile.ZipFile(base / "one" / name) as a, zipfile.ZipFile(base / "two" / name) as b:
            assert a.namelist() == b.namelist()
            stable = [n for n in a.namelist() if n not in volatile_entries(a.namelist())]
            assert len(stable) > 5
            for entry in stable:
                assert a.read(entry) == b.read(entry), (name, entry)
                assert a.getinfo(entry).CRC == b.getinfo(entry).CRC
    # Across backends the compared part is the same too; only the volatile entries say which ran.
    with zipfile.ZipFile(base / "one" / "numba-serial.npz") as a, zipfile.ZipFile(base / "one" / "reference.npz") as b:
        stable = [n for n in a.namelist() if n not in volatile_entries(a.namelist())]
        assert all(a.read(n) == b.read(n) for n in stable)
        backends = [
            json.loads(str(np.load(f, allow_pickle=False)["volatile"]))["backends"] for f in (a.fp.name, b.fp.name)
        ]
        assert set(backends[0]) == {"numba"} and set(backends[1]) == {"reference"}


def test_sweep_executors_reproduce_across_processes_and_equal_run(two_processes):
    _, one, _ = two_processes
    if not any(k.startswith("sweep-") for k in one):
        pytest.skip("rlbook has no rl.sweep yet")
    for label in ("sweep-pool", "sweep-threads"):
        for key in ("steps", "reward", "updates", "truncated", "Q"):
            at = one[f"{label}/QLearning@0.2/{key}"]
            assert at.tobytes() == one[f"numba-serial/QLearning/{key}"].tobytes(), (label, key)
            assert one[f"{label}/QLearning@0.05/{key}"].tobytes() == one[f"sweep-pool/QLearning@0.05/{key}"].tobytes()
    assert not np.array_equal(one["sweep-pool/QLearning@0.05/steps"], one["sweep-pool/QLearning@0.2/steps"])
