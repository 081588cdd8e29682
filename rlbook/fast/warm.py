"""Compile, once, the kernels the chapters use, so that a student's first run is not a compile.

``make lab`` runs ``python -m rlbook.fast.warm`` before it starts JupyterLab. The kernels are
cached on disk (``rlbook/fast/__init__.py``); a stamp in the cache folder, which is keyed by the
package's sources, records that this folder is warm, so later starts skip the work. Without numba
there is nothing to compile: it says so and exits 0 (the chapters then run on the reference backend).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from . import CACHE_DIR, NUMBA

STAMP = Path(CACHE_DIR) / "warm.stamp" if NUMBA else None


def warm() -> float:
    """Compile (or load) the run loop for every registered learner with every registered strategy
    that have kernels, and the DP sweeps; returns the seconds it took."""
    import numpy as np

    from .. import dp
    from ..parts import registered
    from ..run import run
    from ..worlds.grid import GridWorld

    t0 = time.perf_counter()
    world = GridWorld.from_text("S.\n.G", name="warm-up")
    learners = [e.part for e in registered("learner") if e.has_kernel and e.part.__module__.startswith("rlbook.")]
    strategies = [e.part for e in registered("strategy") if e.has_kernel and e.part.__module__.startswith("rlbook.")]
    for learner in learners:
        for strategy in strategies:
            run(world, learner(explore=strategy()), episodes=1, backend="numba", progress=False)
    dp.value_iteration(world, gamma=0.9)
    dp.policy_evaluation(world, np.zeros(world.n_states, dtype=np.int64), gamma=0.9)
    return time.perf_counter() - t0


def main() -> int:
    if not NUMBA:
        print("numba missing: nothing to warm (the chapters run on the reference backend)", flush=True)
        return 0
    if STAMP.exists():
        return 0
    print("Compiling the course's kernels once (numba); this takes a minute the first time ...", flush=True)
    seconds = warm()
    STAMP.parent.mkdir(parents=True, exist_ok=True)
    STAMP.write_text(f"warmed in {seconds:.1f} s\n")
    print(f"Done in {seconds:.0f} s; later starts skip this.", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
