"""Principle 9: every run can be stopped, every size is bounded at the door, and a solver that
hits its cap says why.

The interrupt tests start a child Python, warm its kernels up (compilation cannot be
interrupted), start a call that would run for hours, send SIGINT as Jupyter's interrupt button
does, and check that the call raises KeyboardInterrupt within 2 s and that the same process can
then run again.
"""

import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import rlbook as rl
from rlbook.dp import NonConvergenceWarning

# A corridor whose goal a greedy agent with a wall-first tie never... a loop: the only action
# bumps into the wall, so an episode never ends before max_steps.
LOOP = "S#G"

CHILD = textwrap.dedent("""
    import signal, sys, time
    # A run started with SIGINT ignored (nohup, `make test &` in a script) hands that on to this child,
    # and Python then installs no KeyboardInterrupt handler. A terminal or a Jupyter kernel does: so here.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    import numpy as np
    import rlbook as rl

    which = sys.argv[1]
    loop = rl.MDP(np.array([[[1.0, 0.0]], [[0.0, 1.0]]]), np.zeros((2, 1, 2)),
                  terminal=np.array([False, True]), max_steps=10**9)
    big = rl.problems.load("random-100x100")

    def call(warm):
        n = 3 if warm else 10**9
        if which == "run":
            rl.run(loop, rl.QLearning(), episodes=1, max_steps=n, backend="numba")
        elif which == "run-threads":
            rl.run(loop, rl.Sarsa(), episodes=2, runs=4, max_steps=n, n_jobs=2, backend="numba")
        elif which == "compare":
            rl.compare(loop, {"a": rl.QLearning(), "b": rl.Sarsa()}, episodes=1, max_steps=n, backend="numba")
        elif which == "reference":
            rl.run(loop, rl.QLearning(), episodes=1, max_steps=n, backend="reference")
        elif which == "value_iteration":
            rl.value_iteration(big, gamma=1.0 if not warm else 0.5, residual=1e-300 if not warm else 1.0,
                               max_sweeps=10**12 if not warm else 2)
        elif which == "policy_evaluation":
            rl.policy_evaluation(big, np.zeros(big.n_states, dtype=np.int64), gamma=1.0,
                                 residual=1e-300 if not warm else 10.0, max_sweeps=10**12 if not warm else 1)

    call(warm=True)
    print("ready", flush=True)
    try:
        call(warm=False)
    except KeyboardInterrupt:
        t = time.perf_counter()
        call(warm=True)  # the process is still usable
        print("interrupted", flush=True)
    else:
        print("finished", flush=True)
""")


@pytest.mark.parametrize(
    "which", ["run", "run-threads", "compare", "reference", "value_iteration", "policy_evaluation"]
)
def test_sigint_stops_a_call_within_a_second(which, tmp_path):
    script = tmp_path / "child.py"
    script.write_text(CHILD)
    child = subprocess.Popen(
        [sys.executable, str(script), which],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=os.environ | {"PYTHONUNBUFFERED": "1"},
    )
    try:
        assert child.stdout.readline().strip() == "ready", child.stderr.read()
        time.sleep(0.5)  # well inside the endless call
        sent = time.perf_counter()
        child.send_signal(signal.SIGINT)
        out, err = child.communicate(timeout=30)
        elapsed = time.perf_counter() - sent
    finally:
        child.kill()
    assert out.strip() == "interrupted", err
    assert child.returncode == 0
    assert elapsed < 2.0, f"took {elapsed:.2f} s to stop and run again"


def test_sizes_are_bounded_at_the_door():
    world = rl.problems.load("sutton-cliff")
    with pytest.raises(
        ValueError,
        match=r"max_steps must be an integer in \[1, 2\*\*62\], got 2\*\*63|"
        r"max_steps must be an integer in \[1, 2\*\*62\], got 9223372036854775808",
    ):
        rl.run(world, rl.QLearning(), episodes=1, max_steps=2**63)
    with pytest.raises(ValueError, match="max_steps"):
        rl.GridWorld.from_text("SG", max_steps=2**63)
    with pytest.raises(ValueError, match="max_sweeps"):
        rl.value_iteration(world, gamma=0.9, max_sweeps=2**63)
    with pytest.raises(ValueError, match=r"runs x episodes = .* records would take over 4 GiB"):
        rl.run(world, rl.QLearning(), episodes=10**6, runs=10**6)
    with pytest.raises(ValueError, match="step_records"):
        rl.run(world, rl.QLearning(), episodes=1, runs=10**4, step_records=10**8)


def test_dense_tables_refuse_huge_requests():
    mdp = rl.problems.load("random-100x100").to_mdp()  # 7,520 states: 3.4 GiB dense
    with pytest.raises(ValueError, match=r"dense tables .* would need \d+\.\d GiB, over the 1 GiB limit"):
        mdp.dense()
    with pytest.raises(ValueError, match="GiB"):
        _ = mdp.P
    small = rl.problems.load("sutton-cliff").to_mdp()
    P, R = small.dense()
    assert P.shape == (48, 4, 48) and np.allclose(P.sum(axis=2), 1.0)


def improper_chain():
    """State 0 -> 1 -> 2 (terminal) with action 0; action 1 stays put. Cost 1 a step."""
    P = np.zeros((3, 2, 3))
    P[0, 0, 1] = P[1, 0, 2] = P[2, :, 2] = 1.0
    P[0, 1, 0] = P[1, 1, 1] = 1.0
    return rl.MDP(P, -np.ones((3, 2, 3)), terminal=np.array([False, False, True]))


def test_non_convergence_warns_with_the_cause():
    mdp = improper_chain()
    with pytest.warns(
        NonConvergenceWarning,
        match=r"with gamma = 1, the policy never reaches a terminal state "
        r"from 2 state\(s\)",
    ):
        res = rl.policy_evaluation(mdp, np.ones(3, dtype=np.int64), gamma=1.0, max_sweeps=40)
    assert not res.converged
    with pytest.warns(NonConvergenceWarning, match=r"raise max_sweeps or the residual"):
        rl.value_iteration(rl.problems.load("maze-15x15"), gamma=0.99, residual=1e-12, max_sweeps=3)
    with pytest.warns(NonConvergenceWarning, match=r"policy_iteration stopped after max_iterations=1"):
        rl.policy_iteration(rl.problems.load("maze-15x15"), gamma=0.9, max_iterations=1)
    # A proper policy at gamma = 1 converges, silently.
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert rl.policy_evaluation(mdp, np.zeros(3, dtype=np.int64), gamma=1.0).converged
