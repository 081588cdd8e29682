"""Compile, once, the kernels the chapters use, so that a student's first run is not a compile.

``make lab`` (and ``rlbook lab``) run ``python -m rlbook.warmup`` before they start JupyterLab.
The kernels are cached on disk (``rlbook/fast/__init__.py``); a stamp in the cache folder
(``STAMP``), which is keyed by the package's sources, records that this folder is warm, so later
starts skip the work (``rl.doctor`` reads it too). Without numba there is nothing to compile: it
says so and exits 0 (the chapters then run on the reference backend). ``python -m rlbook.fast.warm``
is this command's first name and runs it too.

The work is one task per learner (each compiles that learner's run loop, which serves every
built-in strategy) and one for the DP sweeps. A task compiles through the public calls
(``rl.run`` and the DP functions on a tiny world), so it compiles exactly the signatures a chapter
will ask for; that is why this module stands above ``run.py`` and ``dp.py`` and not in
``rlbook/fast``. The tasks run on a process pool over the cores (``RLBOOK_WARM_JOBS``, default all;
1 compiles in this process), all writing to the one on-disk cache, which numba writes through
temporary files and renames. A bar counts the loops compiled and estimates the time left from them.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np

from . import dp
from .explore import EpsilonGreedy
from .fast import CACHE_DIR, NUMBA
from .parts import registered
from .run import run
from .worlds.grid import GridWorld

STAMP = Path(CACHE_DIR) / "warm.stamp" if NUMBA else None


def tasks() -> list:
    """``(learner, strategy)`` classes, one per compiled run loop, then ``(None, None)``: the DP sweeps.

    The built-in strategies share one loop per learner (``Builtin`` in ``rlbook/fast/explore.py``),
    so each learner needs one task, with any built-in strategy; a strategy of rlbook's with its own
    workspace type would need one per learner."""
    from .fast.explore import _kinds  # needs numba: asked only when there is something to compile

    def own(kind):
        return [e.part for e in registered(kind) if e.has_kernel and e.part.__module__.startswith("rlbook.")]

    separate = [s for s in own("strategy") if s not in _kinds()]
    return [(learner, strategy) for learner in own("learner") for strategy in [EpsilonGreedy, *separate]] + [
        (None, None)
    ]


def compile_task(learner, strategy) -> None:
    """Compile (or load) one learner's run loop (with ``strategy``) on a tiny world; ``(None, None)``: the DP sweeps."""
    world = GridWorld.from_text("S.\n.G", name="warm-up")
    if learner is None:
        dp.value_iteration(world, gamma=0.9)
        dp.policy_evaluation(world, np.zeros(world.n_states, dtype=np.int64), gamma=0.9)
    else:
        run(world, learner(explore=strategy()), episodes=1, backend="numba", progress=False)


def _jobs(jobs) -> int:
    if jobs is None:
        text = os.environ.get("RLBOOK_WARM_JOBS", "").strip()
        jobs = int(text) if text else (os.cpu_count() or 1)
    if int(jobs) < 1:
        raise ValueError(f"jobs must be at least 1, got {jobs!r}")
    return int(jobs)


def warm(jobs=None, progress=False) -> float:
    """Compile (or load) the run loop of every registered learner that has kernels (one serves every
    built-in strategy), and the DP sweeps, on ``jobs`` processes (default: ``RLBOOK_WARM_JOBS`` or
    every core); ``progress``: a bar of the loops done. Returns the seconds it took."""
    t0 = time.perf_counter()
    work = tasks()
    jobs = min(_jobs(jobs), len(work))
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(work), desc="compiling kernels", unit="part", file=sys.stderr)
    try:
        if jobs == 1:
            for learner, strategy in work:
                compile_task(learner, strategy)
                if bar is not None:
                    bar.update(1)
        else:
            import multiprocessing
            from concurrent.futures import ProcessPoolExecutor, as_completed

            # spawn: a fresh interpreter per worker, the same on every platform
            context = multiprocessing.get_context("spawn")
            with ProcessPoolExecutor(max_workers=jobs, mp_context=context) as pool:
                futures = [pool.submit(compile_task, learner, strategy) for learner, strategy in work]
                for future in as_completed(futures):
                    future.result()  # a failed compile stops the warm-up with its error
                    if bar is not None:
                        bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    return time.perf_counter() - t0


def main() -> int:
    if not NUMBA:
        print("numba missing: nothing to warm (the chapters run on the reference backend)", flush=True)
        return 0
    if STAMP.exists():
        return 0
    jobs = min(_jobs(None), len(tasks()))
    print(
        f"Compiling the course's kernels once (numba), {len(tasks())} parts on {jobs} process"
        f"{'es' if jobs > 1 else ''}; later starts load them from the cache ...",
        flush=True,
    )
    seconds = warm(jobs, progress=True)
    STAMP.parent.mkdir(parents=True, exist_ok=True)
    STAMP.write_text(f"warmed in {seconds:.1f} s on {jobs} processes\n")
    print(f"Done in {seconds:.0f} s; later starts skip this.", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
