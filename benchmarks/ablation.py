"""``make ablation``: what each piece of low-level machinery in the kernels buys on ``rl.run``.

For every piece (hand-written LLVM IR in ``rlbook/fast/core.py``, ``_nrt=False`` on the run loop,
the vectorised SeedSequence in ``rlbook/run.py``) a copy of the package is made with that piece
replaced by the plain way of writing it; the copy and the package as it is are then timed in
alternated pairs of fresh processes (each with its own warm numba cache), on the call of
BENCHMARKS.md section 2: Q-learning and SARSA on sutton-cliff, 500 episodes x 2000 runs, one
thread, CPU time of the process (less disturbed by other work on a shared machine than wall time;
the call runs in one thread). A piece stays only where it saves at least 3 % of that call (issue 18); the report gives
the median ratio plain / as-is over the pairs, so 1.10 means the plain version is 10 % slower.

    .venv/bin/python benchmarks/ablation.py [--pairs N] [--only NAME ...] [--record]

``--record`` (``make ablation RECORD=1``) writes the table into BENCHMARKS.md's section 14, which
``make bench`` keeps as it is.

Each copy must give the same steps as the package (the pieces change speed, never numbers); the
script stops if one does not.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BUDGET = 0.03

# Each variant appends plain code to one module of the copy: the names it rebinds are looked up
# when the kernels compile, after the module has run, so the appended definition is the one used.
VARIANTS = {
    "nonnegative (llvm.assume on indices)": (
        "fast/core.py",
        """
        @njit(cache=True, nogil=True, inline="always")
        def nonnegative(x):
            return x
        """,
    ),
    "cycle counter (rdtsc per episode)": (
        "fast/core.py",
        """
        cycle_count = clock_ns  # one clock_gettime per episode instead
        """,
    ),
    "private stream copy (stream_of / stream_save)": (
        "fast/core.py",
        """
        @intrinsic
        def stream_of(typingctx, state):  # the row itself, no copy on the stack
            def codegen(context, builder, signature, args):
                stream = cgutils.create_struct_proxy(signature.return_type)(context, builder)
                stream.state = args[0]
                return stream._getvalue()

            return stream_type(state), codegen


        @njit(cache=True, nogil=True, inline="always")
        def stream_save(stream, state):
            return None
        """,
    ),
    "PCG64 step in LLVM IR (i128)": (
        "fast/core.py",
        """
        _M32 = np.uint64(0xFFFFFFFF)
        _S32 = np.uint64(32)
        _MUL_LO, _MUL_HI = np.uint64(_PCG_MULTIPLIER & _MASK64), np.uint64(_PCG_MULTIPLIER >> 64)


        @njit(cache=True, nogil=True, inline="always")
        def _pcg64_next(state):  # the same step in 64-bit words
            lo, hi = state[0], state[1]
            a0, a1, b0, b1 = lo & _M32, lo >> _S32, _MUL_LO & _M32, _MUL_LO >> _S32
            p00, p01, p10, p11 = a0 * b0, a0 * b1, a1 * b0, a1 * b1
            mid = (p00 >> _S32) + (p01 & _M32) + (p10 & _M32)
            prod_hi = p11 + (p01 >> _S32) + (p10 >> _S32) + (mid >> _S32) + lo * _MUL_HI + hi * _MUL_LO
            prod_lo = (p00 & _M32) | (mid << _S32)
            new_lo = prod_lo + state[2]
            new_hi = prod_hi + state[3] + (np.uint64(1) if new_lo < prod_lo else np.uint64(0))
            state[0], state[1] = new_lo, new_hi
            x = new_hi ^ new_lo
            rot = new_hi >> np.uint64(58)
            return (x >> rot) | (x << ((np.uint64(0) - rot) & np.uint64(63)))
        """,
    ),
    "vectorised SeedSequence (seed_streams)": (
        "run.py",
        """
        def seed_streams(seed, runs):  # one SeedSequence child and one PCG64 per run
            out = np.empty((runs, 4), dtype=np.uint64)
            for r, child in enumerate(np.random.SeedSequence(seed).spawn(runs)):
                pcg = np.random.PCG64(child).state["state"]
                mask = (1 << 64) - 1
                out[r] = [pcg["state"] & mask, pcg["state"] >> 64, pcg["inc"] & mask, pcg["inc"] >> 64]
            return out
        """,
    ),
    "_nrt=False on the run loop": ("fast/loop.py", None),  # a text edit, below
}

CHILD = """
import json, sys, time
import rlbook as rl
world = rl.problems.load("sutton-cliff")
agents = {
    "Q-learning": rl.QLearning(alpha=0.5, gamma=1.0, explore=rl.EpsilonGreedy(0.1)),
    "SARSA": rl.Sarsa(alpha=0.5, gamma=1.0, explore=rl.EpsilonGreedy(0.1)),
}
seed = int(sys.argv[1])
out = {}
for name, agent in agents.items():
    rl.run(world, agent, episodes=10, runs=2)  # load the kernels
    best, steps = float("inf"), None
    for k in range(3):
        t0 = time.process_time()
        res = rl.run(world, agent, episodes=500, runs=2000, seed=seed + k)
        best = min(best, time.process_time() - t0)
        steps = int(res.steps.sum()) if steps is None else steps
    out[name] = {"seconds": best, "steps": steps}
print(json.dumps(out))
"""


def make_copy(tmp: Path, name: str | None) -> Path:
    """A copy of the package (as-is when ``name`` is None) under ``tmp``; returns its parent folder."""
    base = tmp / (name or "as-is").split(" ")[0].strip("_")
    shutil.copytree(ROOT / "rlbook", base / "rlbook", ignore=shutil.ignore_patterns("__pycache__"))
    if name is None:
        return base
    module, code = VARIANTS[name]
    path = base / "rlbook" / module
    text = path.read_text()
    if code is None:
        assert text.count("_nrt=False") >= 1, "the run loop no longer sets _nrt=False"
        text = text.replace("_nrt=False", "_nrt=True")
    else:
        text += "\n\n# -- ablation: the plain version --\n" + textwrap.dedent(code)
    path.write_text(text)
    return base


def time_copy(base: Path, seed: int) -> dict:
    env = dict(os.environ, PYTHONPATH=str(base), NUMBA_CACHE_DIR=str(base / "cache"), RLBOOK_PROGRESS="0")
    env.setdefault("NUMBA_DISABLE_INTEL_SVML", "1")
    done = subprocess.run(
        [sys.executable, "-c", CHILD, str(seed)], env=env, capture_output=True, text=True, check=False, cwd=base
    )
    if done.returncode != 0:
        raise SystemExit(f"{base.name}: the timing child failed:\n{done.stderr[-3000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--pairs", type=int, default=6)
    parser.add_argument("--only", nargs="*", help="variants whose name starts with one of these words")
    parser.add_argument("--record", action="store_true", help="write the table into BENCHMARKS.md")
    args = parser.parse_args()
    names = [n for n in VARIANTS if not args.only or any(n.startswith(o) for o in args.only)]
    rows = []
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        as_is = make_copy(tmp, None)
        time_copy(as_is, 0)  # compile the package's kernels into its cache once
        for name in names:
            plain = make_copy(tmp, name)
            time_copy(plain, 0)
            ratios = {"Q-learning": [], "SARSA": []}
            for i in range(args.pairs):
                a, b = time_copy(as_is, i), time_copy(plain, i)
                for learner, r in ratios.items():
                    if a[learner]["steps"] != b[learner]["steps"]:
                        raise SystemExit(f"{name}: the plain version changed the steps of {learner}")
                    r.append(b[learner]["seconds"] / a[learner]["seconds"])
            row = {k: (statistics.median(v), min(v), max(v)) for k, v in ratios.items()}
            rows.append((name, row))
            print(f"{name}: " + "; ".join(f"{k} {m:.3f} ({lo:.2f}-{hi:.2f})" for k, (m, lo, hi) in row.items()))
    lines = [f"| piece | plain / as-is, Q-learning | SARSA | pays >= {BUDGET:.0%}? |", "|---|---:|---:|---|"]
    for name, row in rows:
        q, s = row["Q-learning"], row["SARSA"]
        keep = max(q[0], s[0]) >= 1 + BUDGET
        lines.append(
            f"| {name} | {q[0]:.3f} ({q[1]:.2f}-{q[2]:.2f}) | {s[0]:.3f} ({s[1]:.2f}-{s[2]:.2f}) | "
            f"{'keep' if keep else 'remove'} |"
        )
    print("\n" + "\n".join(lines))
    if args.record:
        record(lines, args.pairs)


def record(lines, pairs) -> None:
    """Replace BENCHMARKS.md's ablation section (between its markers) with this run's table."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from run import ABLATION_END, ABLATION_START, OUT, machine

    info = machine()
    section = "\n".join(
        [
            ABLATION_START,
            "## 14. What each piece of low-level machinery buys (issue 18)",
            "",
            f"`make ablation` (`benchmarks/ablation.py`), {datetime.datetime.now(datetime.UTC):%Y-%m-%d}, "
            f"commit {info['commit']}, load {info['load']}: each piece replaced by its plain version in a copy of "
            f"the package, timed against the package as it is in {pairs} alternated pairs of fresh processes "
            "(CPU time of the process; Q-learning and SARSA on sutton-cliff, 500 episodes x 2000 runs, one "
            "thread). Median ratio plain / as-is, with the pairs' range. A piece stays where it saves at least 3 % "
            "of the call for either learner; each kept piece says so in a comment at its definition.",
            "",
            *lines,
            "",
            "Not timed, because nothing plainer does the same: the monotonic clock read inside compiled code "
            "(`clock_ns`: nopython code has no clock) and the atomic loads and adds on the control array (numba "
            "has none; without them the stop flag could stay in a register for the whole loop).",
            "",
            "Removed: the exec-generated copy code for a workspace's arrays (`restore`, `keep_final` in "
            "`rlbook/fast/loop.py`), now a recursion over the workspace tuple that numba unrolls at compile time "
            "(once per run, not a speed piece).",
            ABLATION_END,
        ]
    )
    old = OUT.read_text()
    if ABLATION_START in old and ABLATION_END in old:
        old = old[: old.index(ABLATION_START)].rstrip("\n") + old[old.index(ABLATION_END) + len(ABLATION_END) :]
    OUT.write_text(old.rstrip("\n") + "\n\n" + section + "\n")


if __name__ == "__main__":
    main()
