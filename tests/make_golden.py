"""Write tests/data/golden.json: records and Q checksums pinned from a known-good main.

Run it only deliberately (``python tests/make_golden.py``), when a change of numbers is intended
and explained; ``tests/test_golden.py`` compares every later version against the stored file.
"""

import hashlib
import json
from pathlib import Path

import numpy as np
from helpers import random_mdp

import rlbook as rl

OUT = Path(__file__).parent / "data" / "golden.json"

CASES = [  # (world, learner, strategy, params, episodes, runs, seed)
    ("sutton-cliff", "QLearning", "EpsilonGreedy(0.1)", dict(alpha=0.5, gamma=1.0), 60, 3, 0),
    ("sutton-cliff", "Sarsa", "EpsilonGreedy(0.1)", dict(alpha=0.5, gamma=1.0), 60, 3, 0),
    ("sutton-cliff", "QLearning", "Greedy()", dict(alpha=0.5, gamma=1.0), 40, 2, 7),
    ("maze-15x15", "Sarsa", "EpsilonGreedy(0.2)", dict(alpha=0.3, gamma=0.95, q0=1.0), 30, 2, 3),
    ("maze-15x15", "QLearning", "Uniform()", dict(alpha=0.1, gamma=0.9), 10, 2, 5),
    ("hidden-goal", "QLearning", "EpsilonGreedy(0.3)", dict(alpha=0.2, gamma=0.99), 25, 2, 11),
    ("random-3", "Sarsa", "Greedy()", dict(alpha=0.4, gamma=0.9), 40, 3, 2),
]


def world_of(name):
    return random_mdp(int(name.split("-")[1])) if name.startswith("random-") else rl.problems.load(name)


def digest(array) -> str:
    return hashlib.sha256(np.ascontiguousarray(array).tobytes()).hexdigest()[:16]


def case_result(world, learner, strategy, params, episodes, runs, seed, backend):
    agent = getattr(rl, learner)(explore=eval(strategy, {"rl": rl, **vars(rl)}), **params)
    res = rl.run(world_of(world), agent, episodes=episodes, runs=runs, seed=seed, backend=backend)
    return {
        "steps": res.steps.tolist(),
        "reward": res.reward.tolist(),
        "updates": res.updates.tolist(),
        "truncated": res.truncated.astype(int).tolist(),
        "Q_sha": digest(res.Q),
        "Q_sum": float(res.Q.sum()),
    }


def main():
    out = []
    for case in CASES:
        fast = case_result(*case, backend="numba")
        ref = case_result(*case, backend="reference")
        assert fast == ref, case
        out.append({"case": case, **fast})
    OUT.write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {len(out)} cases to {OUT}")


if __name__ == "__main__":
    main()
