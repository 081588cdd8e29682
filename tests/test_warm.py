"""The warm-up (`python -m rlbook.warmup`, run by `make lab`; `python -m rlbook.fast.warm` is its
first name): one task per learner with kernels (its loop serves every built-in strategy), and the
DP sweeps, over a process pool."""

from __future__ import annotations

import pytest

import rlbook as rl
from rlbook import warmup as warm
from rlbook.parts import registered

pytest.importorskip("numba")  # the tasks read the kernels' table of strategies


def test_the_tasks_are_every_learner_with_kernels_once_then_dp():
    from rlbook.fast.explore import _kinds

    work = warm.tasks()
    learners = {e.part for e in registered("learner") if e.has_kernel and e.part.__module__.startswith("rlbook.")}
    strategies = {e.part for e in registered("strategy") if e.has_kernel and e.part.__module__.startswith("rlbook.")}
    assert strategies <= set(_kinds())  # every strategy of rlbook's is in the shared table
    assert work[-1] == (None, None)
    loops = work[:-1]
    assert len(loops) == len(set(loops)) == len(learners) == 12
    assert {learner for learner, _ in loops} == learners and {s for _, s in loops} == {rl.EpsilonGreedy}


def test_jobs_come_from_the_argument_or_the_environment(monkeypatch):
    monkeypatch.setenv("RLBOOK_WARM_JOBS", "3")
    assert warm._jobs(None) == 3 and warm._jobs(1) == 1
    with pytest.raises(ValueError, match="jobs must be at least 1"):
        warm._jobs(0)
