"""``make bench``: measure the performance budgets (README, "Budgets") and write a report:
``work/BENCHMARKS.md`` by default, the tracked ``BENCHMARKS.md`` with ``--record``
(``make bench RECORD=1``).

    .venv/bin/python benchmarks/run.py            (the Makefile sets NUMBA_CACHE_DIR and MPLBACKEND)

Sections: (1) steps per second of every learner on both backends, (2) the fast Q-learning against
the C reference in ../shared/bench, compiled and run in this same script, (3) a plain-Python
Q-learning for context, (4) cold and cached numba start-up, (5) peak memory of a large run,
(6) slider latency of the chapter demos. Benchmarks are never tests: a time means little on a
shared machine, so budgets are reported PASS/FAIL here and never asserted.
"""

from __future__ import annotations

import datetime
import json
import os
import platform
import random
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np

import rlbook as rl

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "BENCHMARKS.md"
C_NAME = "qlearning_cliff.c"


def find_c_reference():
    """The C reference program, where CI and developers have it: ``$RLBOOK_C_BENCH`` (a file or a
    folder), else a ``shared/bench`` folder beside the checkout or one of its parents."""
    env = os.environ.get("RLBOOK_C_BENCH")
    candidates = [Path(env)] if env else []
    candidates += [p / "shared" / "bench" for p in (ROOT.parent, *ROOT.parent.parents)]
    for c in candidates:
        path = c / C_NAME if c.is_dir() else c
        if path.is_file():
            return path
    return None


C_SOURCE = find_c_reference()

C_RATIO_BUDGET = 0.5  # fast Q-learning / C, steps per second
C_RATIO_GOAL = 0.8  # issue 11: the public call single-threaded, wall time
OUTSIDE_GOAL = 0.05  # issue 11: time outside the episodes, share of the call
CORES_GOAL, CORES_C_GOAL = 1.8, 1.5  # issue 11: n_jobs=-1 on 2 cores against one core, and against C
SARSA_MAZE_BUDGET = 10.0  # issue 11: SARSA(0.9), random-100x100, 100 episodes x 10 runs, seconds
REFERENCE_BUDGET = 100_000  # reference one-step learners, steps per second
COLD_BUDGET, CACHED_BUDGET = 20.0, 2.0  # seconds
MEMORY_BUDGET = 200.0  # MB
RECOMPUTE_BUDGET, REDRAW_BUDGET = 0.050, 0.150  # seconds

WORLDS = ("sutton-cliff", "maze-15x15")


def learners():
    """Every learner the benchmarks time, with the settings of the cliff walk (S&B Example 6.6)."""
    return {
        "SARSA, epsilon-greedy 0.1": rl.Sarsa(alpha=0.5, gamma=1.0, explore=rl.EpsilonGreedy(0.1)),
        "Q-learning, epsilon-greedy 0.1": rl.QLearning(alpha=0.5, gamma=1.0, explore=rl.EpsilonGreedy(0.1)),
        "Q-learning, greedy": rl.QLearning(alpha=0.5, gamma=1.0, explore=rl.Greedy()),
        "Q-learning, uniform": rl.QLearning(alpha=0.5, gamma=1.0, explore=rl.Uniform()),
    }


def family_learners():
    """One representative per learner family, with a representative strategy each (section 7)."""
    eps = rl.EpsilonGreedy(0.1)
    return {
        "SARSA, epsilon-greedy": rl.Sarsa(alpha=0.2, gamma=0.99, explore=eps),
        "Q-learning, Boltzmann T=1": rl.QLearning(alpha=0.2, gamma=0.99, explore=rl.Boltzmann(1.0)),
        "Q-learning, Max-Boltzmann": rl.QLearning(alpha=0.2, gamma=0.99, explore=rl.MaxBoltzmann(0.5, 15.0)),
        "Q-learning, frequency-based": rl.QLearning(
            alpha=0.2, gamma=0.99, explore=rl.FrequencyBased(explore_episodes=50)
        ),
        "SARSA(0.9), replacing": rl.SarsaLambda(alpha=0.2, gamma=0.99, lam=0.9, explore=eps),
        "Q(0.9), accumulating": rl.QLambda(alpha=0.2, gamma=0.99, lam=0.9, trace="accumulating", explore=eps),
        "SARSA(-1, 4), sigmoidal": rl.SarsaLambdaTheta(alpha=0.2, gamma=0.99, lam=-1.0, theta=4.0, explore=eps),
        "Q(-1, 4), sigmoidal": rl.QLambdaTheta(alpha=0.2, gamma=0.99, lam=-1.0, theta=4.0, explore=eps),
        "Dyna-Q, N=10": rl.DynaQ(alpha=0.2, gamma=0.99, n_planning=10, explore=eps),
        "Prioritized Sweeping, N=10": rl.PrioritizedSweeping(alpha=0.2, gamma=0.99, n_planning=10, explore=eps),
    }


def verdict(ok: bool) -> str:
    return "PASS" if ok else "FAIL"


def fmt_rate(x: float) -> str:
    return f"{x / 1e6:.2f} M" if x >= 1e6 else f"{x / 1e3:.0f} k"


def log(message: str) -> None:
    print(message, flush=True)


# -- machine ---------------------------------------------------------------------------------------


def machine() -> dict:
    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import numba

    gcc = shutil.which("gcc")
    gcc_version = (
        subprocess.run([gcc, "-dumpfullversion"], capture_output=True, text=True).stdout.strip() if gcc else "none"
    )
    try:
        commit = (
            subprocess.run(
                ["git", "-C", str(ROOT), "describe", "--always", "--dirty"], capture_output=True, text=True, timeout=10
            ).stdout.strip()
            or "unknown"
        )
    except (OSError, subprocess.SubprocessError):
        commit = "unknown"
    return {
        "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "cpu": cpu,
        "cores": f"{os.cpu_count()} logical, {len(os.sched_getaffinity(0))} usable",
        "load": " ".join(f"{x:.2f}" for x in os.getloadavg()),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "numba": numba.__version__,
        "gcc": gcc_version,
        "platform": platform.platform(),
        "commit": commit,
    }


# -- (1) steps per second --------------------------------------------------------------------------


def steps_per_second(world, agent, backend, min_seconds, repeats, episodes=200, max_steps=None):
    """Best-of-``repeats`` steps per second of ``rl.run`` (wall clock, everything included), with
    the number of runs grown until one call takes ``min_seconds``. Also returns the rate inside
    the episodes (steps / recorded episode time), which leaves out the Python around the kernels."""
    cap = {} if max_steps is None else {"max_steps": max_steps}
    rl.run(world, agent, episodes=1, backend=backend, **cap)  # compile, or load from the cache, first
    runs = 1
    while True:
        t0 = time.perf_counter()
        res = rl.run(world, agent, episodes=episodes, runs=runs, seed=0, backend=backend, **cap)
        seconds = time.perf_counter() - t0
        if seconds >= min_seconds or runs >= 4096:
            break
        runs = min(4096, max(2 * runs, int(runs * min_seconds / max(seconds, 1e-6) * 1.2)))
    best, episodes_rate = seconds, res.steps.sum() / float(res.cpu_time.sum())
    for _ in range(repeats - 1):
        t0 = time.perf_counter()
        res = rl.run(world, agent, episodes=episodes, runs=runs, seed=0, backend=backend, **cap)
        best = min(best, time.perf_counter() - t0)
        episodes_rate = max(episodes_rate, res.steps.sum() / float(res.cpu_time.sum()))
    steps = int(res.steps.sum())
    return {
        "runs": runs,
        "episodes": episodes,
        "steps": steps,
        "wall": steps / best,
        "episodes_rate": float(episodes_rate),
        "truncated": float(res.truncated.mean()),
    }


def section_learners():
    rows = []
    for world_name in WORLDS:
        world = rl.problems.load(world_name)
        for name, agent in learners().items():
            fast = steps_per_second(world, agent, "numba", min_seconds=0.3, repeats=3)
            ref = steps_per_second(world, agent, "reference", min_seconds=0.4, repeats=2)
            rows.append((world_name, name, fast, ref))
            log(f"  {world_name:13s} {name:32s} numba {fmt_rate(fast['wall'])}/s  reference {fmt_rate(ref['wall'])}/s")
    return rows


# -- (7) every learner family, (8) traces and lambda, (9) planning ----------------------------------

FAMILY_WORLDS = ("sutton-cliff", "maze-15x15", "random-100x100")


def section_families():
    rows = []
    for world_name in FAMILY_WORLDS:
        world = rl.problems.load(world_name)
        episodes = 20 if world_name == "random-100x100" else 100
        for name, agent in family_learners().items():
            fast = steps_per_second(world, agent, "numba", min_seconds=0.3, repeats=2, episodes=episodes)
            # The reference's first episodes on the big maze are long: cap them so the section stays short.
            big = world_name == "random-100x100"
            ref = steps_per_second(
                world,
                agent,
                "reference",
                min_seconds=0.3,
                repeats=1,
                episodes=1 if big else 10,
                max_steps=20_000 if big else None,
            )
            rows.append((world_name, name, fast, ref))
            log(f"  {world_name:15s} {name:30s} numba {fmt_rate(fast['wall'])}/s  reference {fmt_rate(ref['wall'])}/s")
    return rows


def section_lambda():
    """Cost per step against lambda (the active traces), in the same run as one-step SARSA."""
    world = rl.problems.load("maze-15x15")
    rows = []
    base = steps_per_second(world, rl.Sarsa(alpha=0.2, gamma=0.99), "numba", min_seconds=0.3, repeats=3)
    rows.append(("one-step SARSA", base["wall"], 1.0, base["wall"]))
    for lam in (0.0, 0.5, 0.8, 0.9, 0.95, 0.99):
        agent = rl.SarsaLambda(alpha=0.2, gamma=0.99, lam=lam, trace="replacing")
        fast = steps_per_second(world, agent, "numba", min_seconds=0.3, repeats=3)
        res = rl.run(world, agent, episodes=100, runs=4, seed=0)
        active = float(np.average(res.episode_records["active_traces"], weights=res.steps))
        rows.append((f"SARSA(lambda={lam:g})", fast["wall"], active, base["wall"]))
    return rows


def python_dyna_q(episodes, runs, n_planning, seed=0, alpha=0.1, gamma=0.95, epsilon=0.1, max_steps=10_000):
    """Dyna-Q on Sutton & Barto's Dyna maze as one would first write it: dicts, lists, random.Random."""
    grid = ["       #G", "  #    # ", "S #    # ", "  #      ", "     #   ", "         "]
    rows, cols = len(grid), len(grid[0])
    moves = [(-1, 0), (0, 1), (1, 0), (0, -1)]
    rnd = random.Random(seed)
    steps = 0
    for _ in range(runs):
        Q = {(r, c): [0.0] * 4 for r in range(rows) for c in range(cols)}
        model, states, taken = {}, [], {}  # taken: state -> actions tried there, in order
        for _ in range(episodes):
            r, c = 2, 0
            for _ in range(max_steps):
                q = Q[(r, c)]
                if rnd.random() < epsilon:
                    a = rnd.randrange(4)
                else:
                    best = max(q)
                    a = rnd.choice([i for i in range(4) if q[i] == best])
                nr, nc = r + moves[a][0], c + moves[a][1]
                if not (0 <= nr < rows and 0 <= nc < cols) or grid[nr][nc] == "#":
                    nr, nc = r, c
                reward = 1.0 if grid[nr][nc] == "G" else 0.0
                done = reward == 1.0
                q[a] += alpha * ((reward if done else reward + gamma * max(Q[(nr, nc)])) - q[a])
                if ((r, c), a) not in model:
                    if (r, c) not in taken:
                        states.append((r, c))
                        taken[(r, c)] = []
                    taken[(r, c)].append(a)
                model[((r, c), a)] = (reward, (nr, nc), done)
                for _ in range(n_planning):
                    ps = states[rnd.randrange(len(states))]
                    pa = rnd.choice(taken[ps])
                    pr, pn, pd = model[(ps, pa)]
                    pq = Q[ps]
                    pq[pa] += alpha * ((pr if pd else pr + gamma * max(Q[pn])) - pq[pa])
                steps += 1
                r, c = nr, nc
                if done:
                    break
    return steps


def section_planning():
    world = rl.problems.load("sutton-dyna-maze")
    rows = []
    for n in (5, 10, 50):
        for name, agent in (
            ("Dyna-Q", rl.DynaQ(alpha=0.1, gamma=0.95, n_planning=n)),
            ("Prioritized Sweeping", rl.PrioritizedSweeping(alpha=0.1, gamma=0.95, n_planning=n)),
        ):
            out = {}
            for backend, episodes in (("numba", 50), ("reference", 5)):
                rate = steps_per_second(world, agent, backend, min_seconds=0.3, repeats=1, episodes=episodes)
                res = rl.run(world, agent, episodes=episodes, runs=2, seed=0, backend=backend)
                planned = float(res.episode_records["planning_updates"].sum()) / max(1, int(res.steps.sum()))
                out[backend] = (rate["wall"], rate["wall"] * planned)
            rows.append((name, n, out))
    t0 = time.perf_counter()
    steps = python_dyna_q(episodes=50, runs=2, n_planning=50)
    python_rate = steps / (time.perf_counter() - t0)
    return {"rows": rows, "python_dyna50": python_rate}


def section_browser(repeats=3):
    """Key press to the first changed canvas pixels, every chapter's sliders (benchmarks/browser.py)."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    try:
        from browser import measure
    except ImportError as exc:  # selenium missing
        return {"missing": f"{type(exc).__name__}: {exc}"}
    return measure(repeats=repeats)


def report_browser(result) -> list:
    lines = ["## 10. Slider to visible change, in a real browser", ""]
    if "missing" in result:
        return lines + [f"Not measured: {result['missing']}.", ""]
    lines.append(
        f"JupyterLab in headless Chromium (`benchmarks/browser.py`): from the key press on a slider to the first "
        f"change of the panel's canvas pixels, {result['moves']} moves. Budget: {result['budget_ms']:.0f} ms median."
    )
    lines.append("")
    lines.append(f"**Median {result['median_ms']:.0f} ms: {verdict(result['ok'])}** (load {result['load']}).")
    lines.append("")
    return lines


# -- (2) against the C reference -------------------------------------------------------------------

C_EPISODES, C_RUNS = 500, 2000  # the one method from now on: this size, median of alternated pairs


def section_c(repeats=5):
    """Alternate the C program and ``rl.run`` (Q-learning, then SARSA) ``repeats`` times; report the
    median over the pairs of ours / C, each pair measured back to back on the same machine load."""
    world = rl.problems.load("sutton-cliff")
    agents = {
        "Q-learning": rl.QLearning(alpha=0.5, gamma=1.0, explore=rl.EpsilonGreedy(0.1)),
        "SARSA": rl.Sarsa(alpha=0.5, gamma=1.0, explore=rl.EpsilonGreedy(0.1)),
    }
    gcc = shutil.which("gcc")
    if gcc is None or C_SOURCE is None:
        return {
            "error": "gcc not found"
            if gcc is None
            else f"the C reference ({C_NAME}) was not found; set RLBOOK_C_BENCH to its file or folder"
        }
    with tempfile.TemporaryDirectory() as tmp:
        exe = Path(tmp) / "qlearning_cliff"
        subprocess.run([gcc, "-O2", "-march=native", "-o", str(exe), str(C_SOURCE)], check=True)
        for agent in agents.values():
            rl.run(world, agent, episodes=10, runs=2)  # warm: compile or load the kernels
        pairs = {name: [] for name in agents}
        c_rates, ours = [], {name: {"wall": [], "episodes_rate": [], "outside": []} for name in agents}
        c_out = None
        for i in range(repeats):
            for name, agent in agents.items():
                out = json.loads(
                    subprocess.run(
                        [str(exe), str(C_EPISODES), str(C_RUNS)], capture_output=True, text=True, check=True
                    ).stdout
                )
                c_out = out
                c_rates.append(out["steps_per_s"])
                t0 = time.perf_counter()
                res = rl.run(world, agent, episodes=C_EPISODES, runs=C_RUNS, seed=i)
                seconds = time.perf_counter() - t0
                steps = int(res.steps.sum())
                o = ours[name]
                o["wall"].append(steps / seconds)
                o["episodes_rate"].append(steps / float(res.cpu_time.sum()))
                o["outside"].append(1.0 - float(res.cpu_time.sum()) / seconds)
                o.update(steps=steps, mean_reward=float(res.reward.mean()))
                pairs[name].append((steps / seconds) / out["steps_per_s"])
    med = statistics.median
    summary = {
        name: {
            "wall": med(o["wall"]),
            "episodes_rate": med(o["episodes_rate"]),
            "outside": med(o["outside"]),
            "steps": o["steps"],
            "mean_reward": o["mean_reward"],
        }
        for name, o in ours.items()
    }
    return {
        "c": c_out,
        "c_rate": med(c_rates),
        "ours": summary,
        "ratio": med(pairs["Q-learning"]),
        "ratio_range": (min(pairs["Q-learning"]), max(pairs["Q-learning"])),
        "sarsa_ratio": med(pairs["SARSA"]),
        "repeats": repeats,
    }


def c_missing():
    """Why the C reference cannot run here, or None when gcc and the source are both found."""
    if shutil.which("gcc") is None:
        return "gcc not found"
    if C_SOURCE is None:
        return f"the C reference ({C_NAME}) was not found; set RLBOOK_C_BENCH to its file or folder"
    return None


def run_c(exe):
    """One run of the C program at the section-2 size: its JSON line."""
    out = subprocess.run([str(exe), str(C_EPISODES), str(C_RUNS)], capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


CORES_EPISODES, CORES_RUNS = 25_000, 20  # a 20-run sweep, each run long enough to outweigh the set-up


def section_cores(repeats=5):
    """``n_jobs=1`` against ``n_jobs=-1`` against the single-threaded C, alternated; medians of the
    pairs. Also the CPU seconds per wall second of the all-cores call: near the core count when the
    threads really ran at once, lower when the machine was busy with other work."""
    missing = c_missing()
    if missing:
        return {"error": missing}
    world = rl.problems.load("sutton-cliff")
    agent = rl.QLearning(alpha=0.5, gamma=1.0, explore=rl.EpsilonGreedy(0.1))
    for n_jobs in (1, -1):
        rl.run(world, agent, episodes=10, runs=2, n_jobs=n_jobs)  # warm
    rates = {"one": [], "all": [], "c": [], "c2": []}
    pairs = {"all/one": [], "all/c": [], "one/c": [], "c2/c": []}
    busy = []
    identical = True
    with tempfile.TemporaryDirectory() as tmp:
        exe = Path(tmp) / "qlearning_cliff"
        subprocess.run([shutil.which("gcc"), "-O2", "-march=native", "-o", str(exe), str(C_SOURCE)], check=True)
        for i in range(repeats):
            c_rate = run_c(exe)["steps_per_s"]
            # Two copies of the C program at once: how well the machine itself runs two cores.
            both = [
                subprocess.Popen([str(exe), str(C_EPISODES), str(C_RUNS)], stdout=subprocess.PIPE) for _ in range(2)
            ]
            two = [json.loads(proc.communicate()[0]) for proc in both]
            rates["c2"].append(sum(o["steps"] for o in two) / max(o["seconds"] for o in two))
            out = {}
            for key, n_jobs in (("one", 1), ("all", -1)):
                t0, cpu0 = time.perf_counter(), time.process_time()
                res = rl.run(world, agent, episodes=CORES_EPISODES, runs=CORES_RUNS, seed=i, n_jobs=n_jobs)
                wall = time.perf_counter() - t0
                out[key] = (int(res.steps.sum()) / wall, (time.process_time() - cpu0) / wall, res)
            identical &= bool(np.array_equal(out["one"][2].Q, out["all"][2].Q))
            rates["c"].append(c_rate)
            rates["one"].append(out["one"][0])
            rates["all"].append(out["all"][0])
            busy.append(out["all"][1])
            pairs["all/one"].append(out["all"][0] / out["one"][0])
            pairs["all/c"].append(out["all"][0] / c_rate)
            pairs["one/c"].append(out["one"][0] / c_rate)
            pairs["c2/c"].append(rates["c2"][-1] / c_rate)
    med = statistics.median
    return {
        "rates": {k: med(v) for k, v in rates.items()},
        "pairs": {k: (med(v), min(v), max(v)) for k, v in pairs.items()},
        "cpu_per_wall": med(busy),
        "identical": identical,
        "cores": os.cpu_count() or 1,
        "repeats": repeats,
    }


PLANNING_STEPS = (1, 2, 5, 10, 20, 50, 100)


def section_planning_cost():
    """Cost per real step against n_planning (numba, Dyna maze), with the cost per planning update
    over one-step Q-learning with the same parameters (N = 0)."""
    world = rl.problems.load("sutton-dyna-maze")
    q = steps_per_second(world, rl.QLearning(alpha=0.1, gamma=0.95), "numba", min_seconds=0.3, repeats=3, episodes=50)
    base = 1e9 / q["wall"]
    rows = [("Q-learning", 0, base, 0.0, None, 1.0)]
    for name, cls in (("Dyna-Q", rl.DynaQ), ("Prioritized Sweeping", rl.PrioritizedSweeping)):
        for n in PLANNING_STEPS:
            agent = cls(alpha=0.1, gamma=0.95, n_planning=n)
            rate = steps_per_second(world, agent, "numba", min_seconds=0.3, repeats=3, episodes=50)
            res = rl.run(world, agent, episodes=50, runs=2, seed=0)
            planned = float(res.episode_records["planning_updates"].sum()) / max(1, int(res.steps.sum()))
            step_ns = 1e9 / rate["wall"]
            update_ns = (step_ns - base) / planned if planned > 0 else None
            rows.append((name, n, step_ns, planned, update_ns, step_ns / base))
    return rows


def section_sarsa_maze():
    """SARSA(lambda=0.9) on random-100x100 (8 actions, slip), 100 episodes x 10 runs: wall seconds."""
    world = rl.problems.load("random-100x100")
    agent = rl.SarsaLambda(lam=0.9)
    rl.run(world, agent, episodes=1, runs=1, max_steps=100)  # compile or load first
    out = {"agent": repr(agent)}
    for key, n_jobs in (("one", 1), ("all", -1)):
        t0, cpu0 = time.perf_counter(), time.process_time()
        res = rl.run(world, agent, episodes=100, runs=10, seed=0, n_jobs=n_jobs, progress=False)
        out[key], out[key + "_cpu"] = time.perf_counter() - t0, time.process_time() - cpu0
    out["steps"] = int(res.steps.sum())
    return out


def report_scale(cores, planning_cost, sarsa_maze) -> list:
    lines = []
    add = lines.append
    add("## 11. All cores")
    add("")
    if "error" in cores:
        add(f"Not measured: {cores['error']}.")
        add("")
    else:
        r, p = cores["rates"], cores["pairs"]
        add(
            f"Q-learning on sutton-cliff as in section 2, a sweep of {CORES_RUNS} runs x {CORES_EPISODES:,} "
            f"episodes, `n_jobs=1` then `n_jobs=-1` ({cores['cores']} cores), each pair after one run of the "
            f"C program; medians of the {cores['repeats']} triples, ratios pair by pair. The C program uses "
            "one core; we may use all."
        )
        add("")
        add("| | steps/s (median) | ratio (pairs) | goal |")
        add("|---|---:|---:|---|")
        add(f"| C reference, one core | {fmt_rate(r['c'])} | | |")
        lo_hi = f"{p['one/c'][1]:.2f}-{p['one/c'][2]:.2f}"
        add(f"| rlbook, `n_jobs=1` | {fmt_rate(r['one'])} | {p['one/c'][0]:.2f}x C ({lo_hi}) | |")
        ok_one, ok_c = p["all/one"][0] >= CORES_GOAL, p["all/c"][0] >= CORES_C_GOAL
        add(
            f"| rlbook, `n_jobs=-1` | {fmt_rate(r['all'])} | {p['all/one'][0]:.2f}x one core "
            f"({p['all/one'][1]:.2f}-{p['all/one'][2]:.2f}) | >= {CORES_GOAL}x: {verdict(ok_one)} |"
        )
        add(
            f"| | | {p['all/c'][0]:.2f}x C ({p['all/c'][1]:.2f}-{p['all/c'][2]:.2f}) | "
            f">= {CORES_C_GOAL}x: {verdict(ok_c)} |"
        )
        add("")
        c2 = p["c2/c"]
        add(
            f"Identical numbers on one core and on all: {'yes' if cores['identical'] else 'NO'}. The all-cores "
            f"call used {cores['cpu_per_wall']:.2f} CPU seconds per wall second (the kernels release the GIL; "
            f"the part below {cores['cores']} is the serial set-up, the wait for the last run, and any other work "
            "on the machine). Two copies of the C program run at once reached "
            f"{c2[0]:.2f}x one copy ({c2[1]:.2f}-{c2[2]:.2f}): "
            "the machine's own ceiling for two cores. The runs are handed out one at a time from a shared "
            "counter, so the threads stay balanced whatever the runs' lengths, and each worker counts its "
            "episodes in its own cache line of the control array (`rlbook/workers.py`): when the counters "
            "shared one line, that line moved between the cores after every episode, and `n_jobs=-1` ran "
            "1.81x one core instead of 1.88x (medians of 7 alternated pairs, the same sweep, 2026-12-14)."
        )
        add("")
    add("## 12. Cost per step against n_planning")
    add("")
    add(
        "Numba, Sutton & Barto's Dyna maze, 50 episodes, alpha 0.1, gamma 0.95, epsilon-greedy 0.1: wall "
        "time per real step; *updates/step*: planning updates per real step (fewer than N for Prioritized "
        "Sweeping when its queue runs dry); *ns per update*: the extra time per planning update over one-step "
        "Q-learning (N = 0)."
    )
    add("")
    add("| learner | N | ns per real step | updates/step | ns per update | vs Q-learning |")
    add("|---|---:|---:|---:|---:|---:|")
    for name, n, step_ns, planned, update_ns, rel in planning_cost:
        upd = "" if update_ns is None else f"{update_ns:.0f}"
        add(f"| {name} | {n} | {step_ns:.0f} | {planned:.1f} | {upd} | {rel:.1f}x |")
    add("")
    add("## 13. SARSA(0.9) on the 100x100 maze")
    add("")
    one, every = sarsa_maze["one"], sarsa_maze["all"]
    add(
        f"`{sarsa_maze['agent']}` on random-100x100 (8 actions, slip), 100 episodes x 10 runs "
        f"({sarsa_maze['steps']:,} steps): **{one:.1f} s** on one core ({sarsa_maze['one_cpu']:.1f} CPU s), "
        f"{every:.1f} s with `n_jobs=-1` (budget {SARSA_MAZE_BUDGET:.0f} s wall, one core): "
        f"{verdict(one < SARSA_MAZE_BUDGET)}."
    )
    add("")
    return lines


# -- (3) plain Python ------------------------------------------------------------------------------


def python_qlearning_cliff(episodes, runs, seed=0, alpha=0.5, gamma=1.0, epsilon=0.1, max_steps=10_000):
    """Q-learning on the 4x12 cliff the way one would first write it: a dict of lists, no numpy."""
    rows, cols = 4, 12
    moves = [(-1, 0), (1, 0), (0, -1), (0, 1)]
    rnd = random.Random(seed)
    steps = 0
    for _ in range(runs):
        Q = {(r, c): [0.0, 0.0, 0.0, 0.0] for r in range(rows) for c in range(cols)}
        for _ in range(episodes):
            r, c = rows - 1, 0
            for _ in range(max_steps):
                q = Q[(r, c)]
                if rnd.random() < epsilon:
                    a = rnd.randrange(4)
                else:
                    best = max(q)
                    a = rnd.choice([i for i in range(4) if q[i] == best])
                nr = min(max(r + moves[a][0], 0), rows - 1)
                nc = min(max(c + moves[a][1], 0), cols - 1)
                reward = -1.0
                if nr == rows - 1 and 0 < nc < cols - 1:  # the cliff: -100 and back to the start
                    reward, nr, nc = -100.0, rows - 1, 0
                done = nr == rows - 1 and nc == cols - 1
                target = reward if done else reward + gamma * max(Q[(nr, nc)])
                q[a] += alpha * (target - q[a])
                steps += 1
                r, c = nr, nc
                if done:
                    break
    return steps


def section_python(repeats=3):
    best = 0.0
    for i in range(repeats):
        t0 = time.perf_counter()
        steps = python_qlearning_cliff(episodes=500, runs=5, seed=i)
        best = max(best, steps / (time.perf_counter() - t0))
    return {"rate": best}


# -- (4) compile time ------------------------------------------------------------------------------

STARTUP = textwrap.dedent("""
    import json, time
    t0 = time.perf_counter()
    import rlbook as rl
    t1 = time.perf_counter()
    world = rl.problems.load("sutton-cliff")
    for agent in (rl.Sarsa(explore=rl.EpsilonGreedy(0.1)), rl.QLearning(explore=rl.EpsilonGreedy(0.1))):
        rl.run(world, agent, episodes=2, runs=1)
    t2 = time.perf_counter()
    rl.value_iteration(world, gamma=0.9)
    rl.policy_iteration(world, gamma=0.9)
    t3 = time.perf_counter()
    print(json.dumps({"import": t1 - t0, "learners": t2 - t1, "dp": t3 - t2, "total": t3 - t0}))
""")


def run_child(code, env=None):
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=ROOT)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"benchmark subprocess failed:\n{proc.stderr[-2000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1]) | {"process": wall}


def _warm_up(jobs, cache, edit=None):
    """CPU seconds (this child and its workers, user + system) and wall seconds of
    ``python -m rlbook.warmup`` on ``jobs`` processes with the cache folder ``cache``."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    env = dict(os.environ, NUMBA_CACHE_DIR=cache, RLBOOK_WARM_JOBS=str(jobs))
    subprocess.run([sys.executable, "-m", "rlbook.warmup"], env=env, cwd=ROOT, check=True, capture_output=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"cpu": cpu, "wall": wall, "jobs": jobs}


def section_compile():
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        cold = run_child(STARTUP, env)
        cached = run_child(STARTUP, env)
    with tempfile.TemporaryDirectory() as cache:
        warm_one = _warm_up(1, cache)  # every kernel, cold, in one process: the CPU it costs
    with tempfile.TemporaryDirectory() as cache:
        warm_all = _warm_up(os.cpu_count() or 1, cache)  # as `make lab` runs it: over the cores
    return {"cold": cold, "cached": cached, "warm_one": warm_one, "warm_all": warm_all}


# -- (5) memory ------------------------------------------------------------------------------------

MEMORY = textwrap.dedent("""
    import json, resource, sys
    import rlbook as rl
    extra = {}
    if sys.argv[1:] == ["numba"]:
        rl.run(rl.problems.load("sutton-cliff"), rl.QLearning(), episodes=1)
    elif sys.argv[1:] == ["run"]:
        world = rl.problems.load("random-100x100")
        agent = rl.QLearning(alpha=0.2, gamma=0.99, explore=rl.EpsilonGreedy(0.1))
        res = rl.run(world, agent, episodes=100, runs=100, seed=0)
        extra = {"steps": int(res.steps.sum()), "Q_MB": res.Q.nbytes / 2**20, "n_states": world.n_states}
    print(json.dumps({"maxrss_MB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, **extra}))
""")


# Linux carries a process's peak RSS across fork and exec into ru_maxrss, so a child started from
# this (by now large) process would report at least our own peak. Each measured child is therefore
# started by a small launcher process, whose own peak is far below anything measured.
LAUNCHER = "import subprocess, sys; sys.exit(subprocess.run(sys.argv[1:]).returncode)"


def section_memory():
    def child(arg):
        t0 = time.perf_counter()
        proc = subprocess.run(
            [sys.executable, "-c", LAUNCHER, sys.executable, "-c", MEMORY, arg],
            capture_output=True,
            text=True,
            cwd=ROOT,
        )
        if proc.returncode != 0:
            raise RuntimeError(f"memory subprocess failed:\n{proc.stderr[-2000:]}")
        return json.loads(proc.stdout.strip().splitlines()[-1]) | {"process": time.perf_counter() - t0}

    return {"baseline": child("import"), "numba": child("numba"), "run": child("run")}


# -- (6) slider latency ----------------------------------------------------------------------------


def section_sliders(repeats=5):
    try:
        # benchmarks/sliders.py, next to this file (found however the script is started)
        sys.path.insert(0, str(Path(__file__).resolve().parent))
        from sliders import BENCHMARK_DEMOS as demos
    except Exception as exc:  # noqa: BLE001 - any import failure means: not available here
        return {"missing": f"benchmarks/sliders.py cannot be imported ({type(exc).__name__}: {exc})"}
    rows = []
    for name, demo in demos.items():
        times = [demo() for _ in range(repeats)]
        rows.append((name, statistics.median(t[0] for t in times), statistics.median(t[1] for t in times)))
        log(f"  {name}: recompute {rows[-1][1] * 1e3:.1f} ms, redraw {rows[-1][2] * 1e3:.1f} ms")
    return {"rows": rows, "repeats": repeats}


# -- report ----------------------------------------------------------------------------------------


def report_more(families, lambdas, planning) -> list:
    lines = []
    add = lines.append
    add("## 7. Every learner family, both backends")
    add("")
    add(
        "`rl.run` wall-clock steps per second (numba: 100 episodes on the cliff and the 15x15 maze, 20 on the "
        "100x100 maze, runs grown to 0.3 s; reference: 10 episodes on the cliff and the 15x15 maze, 1 episode "
        "capped at 20,000 steps on the 100x100 maze). alpha 0.2, gamma 0.99."
    )
    add("")
    add("| world | learner | numba | reference | numba / reference |")
    add("|---|---|---:|---:|---:|")
    for world, name, fast, ref in families:
        add(
            f"| {world} | {name} | {fmt_rate(fast['wall'])} | {fmt_rate(ref['wall'])} "
            f"| {fast['wall'] / ref['wall']:.0f}x |"
        )
    add("")
    add("## 8. Trace cost against lambda")
    add("")
    add(
        "SARSA(lambda), replacing traces, maze-15x15, numba, against one-step SARSA in the same run. "
        "*active traces*: the mean number of traces a step updates (`episode_records['active_traces']`, "
        "weighted by steps; cutoff 1e-8)."
    )
    add("")
    add("| learner | steps/s | active traces | cost per step vs one-step SARSA |")
    add("|---|---:|---:|---:|")
    for name, rate, active, base in lambdas:
        add(f"| {name} | {fmt_rate(rate)} | {active:.1f} | {base / rate:.1f}x |")
    add("")
    add("## 9. Planning")
    add("")
    add(
        "Sutton & Barto's Dyna maze, alpha 0.1, gamma 0.95, epsilon-greedy 0.1: real steps per second and "
        "planning updates per second (numba 50 episodes, reference 5)."
    )
    add("")
    add(
        "| learner | N | numba real steps/s | numba planning updates/s | reference real steps/s | "
        "reference planning updates/s |"
    )
    add("|---|---:|---:|---:|---:|---:|")
    for name, n, out in planning["rows"]:
        (fr, fp), (rr, rp) = out["numba"], out["reference"]
        add(f"| {name} | {n} | {fmt_rate(fr)} | {fmt_rate(fp)} | {fmt_rate(rr)} | {fmt_rate(rp)} |")
    add("")
    dyna50 = next(out["numba"][0] for name, n, out in planning["rows"] if name == "Dyna-Q" and n == 50)
    add(
        f"Dyna-Q with N = 50 written in plain Python (`python_dyna_q`: dicts, `random.Random`): "
        f"{fmt_rate(planning['python_dyna50'])} real steps/s; the numba Dyna-Q is "
        f"{dyna50 / planning['python_dyna50']:.0f}x faster in the same run."
    )
    add("")
    return lines


def report(info, learners_rows, c, python, compile_, memory, sliders, seconds, more=()) -> str:
    lines = []
    add = lines.append
    add("# Benchmarks")
    add("")
    add(
        f"Written by `make bench` (`benchmarks/run.py`) on {info['date']}, in {seconds:.0f} s. "
        "The machine may be shared and loaded: absolute rates move between runs; the ratios measured "
        "within this run (C against ours, alternating) are what to compare."
    )
    add("")
    add("## Machine")
    add("")
    add("| | |")
    add("|---|---|")
    for key in ("cpu", "cores", "load", "platform", "python", "numpy", "numba", "gcc", "commit"):
        add(f"| {key} | {info[key]} |")
    add("")

    # Budgets first: the headline.
    add('## Budgets (README, "Budgets")')
    add("")
    add("| budget | target | measured | |")
    add("|---|---|---|---|")
    if "error" in c:
        add(
            f"| fast Q-learning on sutton-cliff vs C | >= {C_RATIO_BUDGET}x | not measured: {c['error']} "
            "| not measured |"
        )
    else:
        add(
            f"| fast Q-learning on sutton-cliff vs C | >= {C_RATIO_BUDGET}x | {c['ratio']:.2f}x "
            f"median of {c['repeats']} alternated pairs, {C_EPISODES} episodes x {C_RUNS} runs "
            f"({fmt_rate(c['ours']['Q-learning']['wall'])} vs {fmt_rate(c['c_rate'])} steps/s) "
            f"| {verdict(c['ratio'] >= C_RATIO_BUDGET)} |"
        )
    slowest_ref = min((ref["wall"], f"{w}, {n}") for w, n, _, ref in learners_rows)
    add(
        f"| reference one-step learners | >= {REFERENCE_BUDGET // 1000}k steps/s | slowest "
        f"{fmt_rate(slowest_ref[0])} ({slowest_ref[1]}) | {verdict(slowest_ref[0] >= REFERENCE_BUDGET)} |"
    )
    cold, cached = compile_["cold"]["total"], compile_["cached"]["total"]
    add(
        f"| cold numba compilation (chapter 2 kernels) | < {COLD_BUDGET:.0f} s | {cold:.1f} s | "
        f"{verdict(cold < COLD_BUDGET)} |"
    )
    add(
        f"| start-up from the on-disk cache | < {CACHED_BUDGET:.0f} s | {cached:.2f} s | "
        f"{verdict(cached < CACHED_BUDGET)} |"
    )
    run_mb, base_mb = memory["run"]["maxrss_MB"], memory["baseline"]["maxrss_MB"]
    add(
        f"| peak memory, random-100x100, 100 runs x 100 episodes | < {MEMORY_BUDGET:.0f} MB | "
        f"{run_mb - base_mb:.0f} MB above `import rlbook` ({run_mb:.0f} MB for the whole process) | "
        # Strict reading: the whole process, numba's compiler (about 120 MB) included.
        f"{verdict(run_mb < MEMORY_BUDGET)}"
        f"{'' if run_mb < MEMORY_BUDGET else ' (the run alone passes)' if run_mb - base_mb < MEMORY_BUDGET else ''} |"
    )
    if "missing" in sliders:
        add(
            f"| slider recompute / redraw | < {RECOMPUTE_BUDGET * 1e3:.0f} / {REDRAW_BUDGET * 1e3:.0f} ms | "
            "not yet available | - |"
        )
    else:
        worst_c = max(sliders["rows"], key=lambda r: r[1])
        worst_d = max(sliders["rows"], key=lambda r: r[2])
        add(
            f"| slider recompute | < {RECOMPUTE_BUDGET * 1e3:.0f} ms | slowest {worst_c[1] * 1e3:.1f} ms "
            f"({worst_c[0]}) | {verdict(worst_c[1] < RECOMPUTE_BUDGET)} |"
        )
        add(
            f"| slider redraw | < {REDRAW_BUDGET * 1e3:.0f} ms | slowest {worst_d[2] * 1e3:.1f} ms "
            f"({worst_d[0]}) | {verdict(worst_d[2] < REDRAW_BUDGET)} |"
        )
    add("")

    add("## 1. Steps per second, both backends")
    add("")
    add(
        "`rl.run(world, agent, episodes=200, runs=R, seed=0)` with R grown until a call takes 0.3 s "
        "(numba) or 0.4 s (reference); best of 3 (numba) or 2 (reference). *wall* counts everything "
        "`rl.run` does (seeding, set-up, Python between chunks); *in episodes* divides by the episode "
        "times recorded inside the loop. Learners use alpha 0.5, gamma 1."
    )
    add("")
    add(
        "| world | learner | numba, wall | numba, in episodes | reference, wall | numba / reference "
        "| steps (numba, runs) | truncated |"
    )
    add("|---|---|---:|---:|---:|---:|---:|---:|")
    for world, name, fast, ref in learners_rows:
        add(
            f"| {world} | {name} | {fmt_rate(fast['wall'])} | {fmt_rate(fast['episodes_rate'])} | "
            f"{fmt_rate(ref['wall'])} | {fast['wall'] / ref['wall']:.0f}x | {fast['steps']:,} ({fast['runs']}) | "
            f"{fast['truncated']:.0%} |"
        )
    add("")
    add(
        "maze-15x15: 167 states, 8 actions, slip [2, 5, 86, 5, 2] %. *truncated*: episodes stopped at "
        "max_steps (10,000). The uniform learner scans no Q row and its episodes are thousands of steps "
        "long (so the per-episode and per-call costs vanish), hence its higher rate."
    )
    add("")

    add("## 2. Fast Q-learning against the C reference")
    add("")
    if "error" in c:
        add(f"Not measured: {c['error']}.")
    else:
        q, s = c["ours"]["Q-learning"], c["ours"]["SARSA"]
        add(
            f"`{C_NAME}` (the project's C reference, found at `{C_SOURCE}`) compiled with "
            "`gcc -O2 -march=native` into a temporary "
            f"directory and run as `qlearning_cliff {C_EPISODES} {C_RUNS}`, each run followed at once by "
            f"`rl.run(sutton-cliff, agent, episodes={C_EPISODES}, runs={C_RUNS})` (agent: QLearning or Sarsa, "
            "alpha=0.5, gamma=1, EpsilonGreedy(0.1)); the ratio is taken pair by pair and the median of the "
            f"{c['repeats']} pairs is reported (the one method used here from now on). C times its loop only; "
            "ours is the wall time of the whole public call."
        )
        add("")
        add("| | steps/s (median) | steps | mean episode reward |")
        add("|---|---:|---:|---:|")
        add(
            f"| C reference (specialised, xorshift128+) | {fmt_rate(c['c_rate'])} | {c['c']['steps']:,} | "
            f"{c['c']['mean_episode_reward']:.2f} |"
        )
        add(f"| rlbook numba Q-learning, wall | {fmt_rate(q['wall'])} | {q['steps']:,} | {q['mean_reward']:.2f} |")
        add(f"| rlbook numba Q-learning, in episodes | {fmt_rate(q['episodes_rate'])} | | |")
        add(
            f"| rlbook numba SARSA, wall (not a budget) | {fmt_rate(s['wall'])} | {s['steps']:,} | "
            f"{s['mean_reward']:.2f} |"
        )
        add("")
        lo, hi = c["ratio_range"]
        add(
            f"**Ratio {c['ratio']:.2f}x (pairs {lo:.2f}-{hi:.2f}; budget >= {C_RATIO_BUDGET}x): "
            f"{verdict(c['ratio'] >= C_RATIO_BUDGET)}; issue 11's goal >= {C_RATIO_GOAL}x: "
            f"{verdict(c['ratio'] >= C_RATIO_GOAL)}.** SARSA: {c['sarsa_ratio']:.2f}x. Time outside the "
            f"episodes (seeding, set-up, threads): {q['outside'] * 100:.1f} % of the call (goal < "
            f"{OUTSIDE_GOAL * 100:.0f} %: {verdict(q['outside'] < OUTSIDE_GOAL)})."
        )
        add("")
        add(
            "The trade-off of compiling once per learner (issue 18): the eight built-in strategies reach the "
            "loop as one named tuple and a switch on their kind picks the code at each action, so a learner's "
            "loop serves them all. Kept inline in the step (`forceinline`), the switch costs a predicted "
            "branch: against the tree before the change, the same 4 x 500 x 2000 Q-learning call timed in "
            "alternated pairs of whole processes (8 pairs, 2026-12-22) took 1.01x the time (median, pairs "
            "0.83-1.32). Left a call, it passed the whole tuple at every step and ran at 0.2-0.3x the C program."
        )
        add("")
        add(
            "The one-step learners share one episode function, `one_step_episode`, around each learner's "
            "target (issue 18): SARSA's and Q-learning's compiled steps are the same instructions as their "
            "hand-written episodes were (20 episodes x 20 runs x 20,000 of each on the cliff, CPU time in "
            "the process, 8 alternated pairs against the tree before: median 1.01x; SARSA needed one "
            "`nonnegative` hint on its next action to get there, 1.04x without). Tried and dropped: one "
            "shared loop for the four built-in one-step learners, their kind switched at run time as the "
            "strategies' is. It saves three loop compiles of a cold start (about 20 CPU s) but ran SARSA "
            "and Q-learning 15-17 % slower (5 alternated pairs each, 20,000 x 60 on the cliff)."
        )
        add("")
        add(
            "Where the rest goes: the C program hard-codes the 4x12 grid and uses xorshift128+; the kernel "
            "reads the general outcome tables (any world, slip, start distribution), draws NumPy's PCG64 "
            "stream (bit-identical to the reference backend), records five numbers and a clock reading per "
            "episode and polls the stop flag. `rl.run` derives every run's PCG64 state from the SeedSequence "
            "at once, in numpy (`seed_streams`: 0.3 ms for 2000 runs, where one Generator per run took "
            "21 ms, 5 % of the call), and makes one kernel call per worker thread for all runs. "
            "Profiled with `perf` (cpu-clock samples mapped onto the loop's machine code): numba's "
            "negative-index wraparound on every state and action index (a shift, a mask and an add on the "
            "step's critical path; removed with an `llvm.assume` that they are >= 0) cost 14 %; the episode "
            "left as a call passing ~120 words of arguments per episode cost 6 % (now inlined for the "
            "one-step learners); reading `clock_gettime` (25-50 ns) after every episode of ~20 steps 10 % "
            "(now the cycle counter per episode, turned into seconds with two clock readings per run); keeping "
            "the PCG64 state in registers (a private copy on the stack) 2 %. "
            "What remains is the step's chain of dependent loads, state -> Q row -> greedy action -> "
            "next_state table -> next state, where C computes the next cell arithmetically, and the "
            "128-bit multiply of PCG64 against xorshift128+."
        )
    add("## 3. Plain Python, for context")
    add("")
    add(
        f"Q-learning on the cliff as one would first write it (`python_qlearning_cliff` in "
        f"`benchmarks/run.py`: a dict of lists, `random.Random`, no numpy), 500 episodes x 5 runs: "
        f"**{fmt_rate(python['rate'])} steps/s**."
    )
    if "error" not in c:
        add(
            f"The numba kernel is {c['ours']['Q-learning']['wall'] / python['rate']:.0f}x faster, "
            f"the C reference {c['c_rate'] / python['rate']:.0f}x."
        )
    add("")

    add("## 4. numba start-up")
    add("")
    add(
        "A subprocess imports rlbook and runs one tiny `rl.run` per learner (SARSA, Q-learning) and one "
        "`value_iteration` and `policy_iteration` (chapter 2's kernels), first with an empty temporary "
        "`NUMBA_CACHE_DIR` (cold: everything compiles), then again with that cache filled."
    )
    add("")
    add("| | import rlbook | learner kernels | DP kernels | total | process wall |")
    add("|---|---:|---:|---:|---:|---:|")
    for label, key in (("cold", "cold"), ("cached", "cached")):
        t = compile_[key]
        add(
            f"| {label} | {t['import']:.2f} s | {t['learners']:.2f} s | {t['dp']:.2f} s | {t['total']:.2f} s | "
            f"{t['process']:.2f} s |"
        )
    add("")
    w1, wa = compile_["warm_one"], compile_["warm_all"]
    add(
        f"The whole warm-up (`python -m rlbook.warmup`, what `make lab` runs first: every learner's run "
        f"loop, one per learner for all eight built-in strategies, and the DP sweeps), cold: "
        f"{w1['cpu']:.0f} CPU s in one process ({w1['wall']:.0f} s wall); on {wa['jobs']} processes "
        f"{wa['wall']:.0f} s wall ({wa['cpu']:.0f} CPU s). Before the strategies shared one loop per "
        f"learner (issue 18), 65 learner x strategy loops compiled: about 570 CPU s."
    )
    add("")

    add("## 5. Peak memory")
    add("")
    r = memory["run"]
    add(
        f"`ru_maxrss` of subprocesses. The run: Q-learning (alpha 0.2, gamma 0.99, epsilon-greedy 0.1) "
        f"on random-100x100 ({r['n_states']:,} states, 8 actions, slip), 100 runs x 100 episodes, "
        f"{r['steps']:,} steps in {r['process']:.1f} s; the Q tables it returns take {r['Q_MB']:.0f} MB."
    )
    add("")
    add("| process | peak RSS |")
    add("|---|---:|")
    add(f"| `import rlbook` only (baseline) | {memory['baseline']['maxrss_MB']:.0f} MB |")
    add(
        "| `import rlbook` + one tiny run (numba and its compiler loaded; context) "
        f"| {memory['numba']['maxrss_MB']:.0f} MB |"
    )
    add(f"| the run | {r['maxrss_MB']:.0f} MB |")
    add(f"| the run minus the baseline | {r['maxrss_MB'] - memory['baseline']['maxrss_MB']:.0f} MB |")
    add("")

    add("## 6. Slider latency")
    add("")
    if "missing" in sliders:
        add(f"not yet available ({sliders['missing']}).")
    else:
        add(
            f"Each demo in `BENCHMARK_DEMOS` of `benchmarks/sliders.py` returns (recompute, redraw) seconds "
            f"for a series of slider moves; the median of {sliders['repeats']} calls is shown. Budgets: recompute "
            f"< {RECOMPUTE_BUDGET * 1e3:.0f} ms, redraw < {REDRAW_BUDGET * 1e3:.0f} ms."
        )
        add("")
        add("| demo | recompute | redraw | |")
        add("|---|---:|---:|---|")
        for name, comp, draw in sliders["rows"]:
            add(
                f"| {name} | {comp * 1e3:.1f} ms | {draw * 1e3:.1f} ms | "
                f"{verdict(comp < RECOMPUTE_BUDGET and draw < REDRAW_BUDGET)} |"
            )
    add("")
    lines.extend(more)
    return "\n".join(lines)


ABLATION_START, ABLATION_END = "<!-- ablation: benchmarks/ablation.py -->", "<!-- /ablation -->"


def kept_ablation() -> str:
    """The machinery ablation section of the tracked BENCHMARKS.md, kept as it is: it takes half an
    hour, so ``make ablation RECORD=1`` (benchmarks/ablation.py) writes it, not this script."""
    old = OUT.read_text() if OUT.exists() else ""
    if ABLATION_START not in old or ABLATION_END not in old:
        return ""
    return "\n" + old[old.index(ABLATION_START) : old.index(ABLATION_END) + len(ABLATION_END)] + "\n"


def main():
    start = time.perf_counter()
    info = machine()
    log(f"rlbook benchmarks on {info['cpu']} ({info['cores']})")
    log("(1) steps per second")
    learners_rows = section_learners()
    log("(2) against the C reference")
    c = section_c()
    if "error" not in c:
        log(f"  ratio {c['ratio']:.2f}x")
    log("(3) plain Python")
    python = section_python()
    log("(4) numba start-up")
    compile_ = section_compile()
    log(f"  cold {compile_['cold']['total']:.1f} s, cached {compile_['cached']['total']:.2f} s")
    log("(5) peak memory")
    memory = section_memory()
    log(f"  run {memory['run']['maxrss_MB']:.0f} MB, baseline {memory['baseline']['maxrss_MB']:.0f} MB")
    log("(6) slider latency")
    sliders = section_sliders()
    if "missing" in sliders:
        log(f"  not yet available: {sliders['missing']}")
    log("(7) every learner family")
    families = section_families()
    log("(8) traces against lambda")
    lambdas = section_lambda()
    log("(9) planning")
    planning = section_planning()
    log("(10) slider to visible change in a real browser")
    browser = section_browser()
    log("(11) all cores")
    cores = section_cores()
    log("(12) cost per step against n_planning")
    planning_cost = section_planning_cost()
    log("(13) SARSA(0.9) on the 100x100 maze")
    sarsa_maze = section_sarsa_maze()
    more = (
        report_more(families, lambdas, planning)
        + report_browser(browser)
        + report_scale(cores, planning_cost, sarsa_maze)
    )
    text = report(info, learners_rows, c, python, compile_, memory, sliders, time.perf_counter() - start, more)
    text += kept_ablation()
    out = OUT if "--record" in sys.argv[1:] else ROOT / "work" / "BENCHMARKS.md"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text)
    log(
        f"wrote {out.relative_to(ROOT)} in {time.perf_counter() - start:.0f} s"
        + ("" if out == OUT else " (make bench RECORD=1 updates the tracked BENCHMARKS.md)")
    )


if __name__ == "__main__":
    main()
