"""The warm-up (`python -m rlbook.fast.warm`, run by `make lab`): one task per learner x strategy
pair with kernels, and the DP sweeps, over a process pool."""

from __future__ import annotations

import pytest

from rlbook.parts import registered

warm = pytest.importorskip("rlbook.fast.warm")


def test_the_tasks_are_every_pair_with_kernels_once_then_dp():
    work = warm.tasks()
    learners = {e.part for e in registered("learner") if e.has_kernel and e.part.__module__.startswith("rlbook.")}
    strategies = {e.part for e in registered("strategy") if e.has_kernel and e.part.__module__.startswith("rlbook.")}
    assert work[-1] == (None, None)
    pairs = work[:-1]
    assert len(pairs) == len(set(pairs)) == len(learners) * len(strategies)
    assert {learner for learner, _ in pairs} == learners and {s for _, s in pairs} == strategies


def test_jobs_come_from_the_argument_or_the_environment(monkeypatch):
    monkeypatch.setenv("RLBOOK_WARM_JOBS", "3")
    assert warm._jobs(None) == 3 and warm._jobs(1) == 1
    with pytest.raises(ValueError, match="jobs must be at least 1"):
        warm._jobs(0)
