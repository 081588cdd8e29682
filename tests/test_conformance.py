"""One suite for every registered part (DESIGN.md principle 8), as scikit-learn's
``parametrize_with_checks`` runs one suite on every estimator: ``rlbook.testing``'s checks, one test
per part and check.

The parts are read from the registry once rlbook and the toy parts of ``tests/toy_parts.py`` are
imported, in registration order: rlbook's own and the toy ones, whatever else other test modules
may have registered. Every pair is run once: each learner with every strategy of the suite (both
backends identical, terminal values stay 0, runs independent of run count, threads and chunking);
each strategy alone (parameters, repr, draws). The checks themselves are tested in
``tests/test_testing.py``.
"""

import pytest
import toy_parts

import rlbook as rl
from rlbook.testing import parametrize_with_checks

pytestmark = pytest.mark.timeout(600)  # a check is seconds; a cold compile of a learner's loop a minute

SUITE = [
    e.part
    for e in rl.registered()
    if (e.part.__module__.startswith("rlbook.") and not e.part.__module__.startswith("rlbook.check"))
    or e.part.__module__ == toy_parts.__name__
]
STRATEGIES = [p for p in SUITE if rl.parts.entry(p).role == "strategy"]


def partners(part):
    """A learner's paired checks run with every strategy of the suite; a strategy's pairs are those."""
    return STRATEGIES if rl.parts.entry(part).role == "learner" else ()


def test_the_suite_is_every_built_in_part_and_the_toy_ones():
    names = [p.__name__ for p in SUITE]
    assert len(names) == len(set(names))
    assert {"Sarsa", "QLearning", "DynaQ", "SarsaLambda", "EpsilonGreedy", "ErrorBased"} <= set(names)
    assert {"VisitQ", "LeastTried", "Coin"} <= set(names)
    for module in {p.__module__ for p in SUITE}:
        assert module.startswith("rlbook.") or module == "toy_parts", module
    # registration order, the same in every process (pytest-xdist's workers must collect the same tests)
    assert SUITE.index(rl.EpsilonGreedy) < SUITE.index(toy_parts.LeastTried)
    assert SUITE.index(rl.Sarsa) < SUITE.index(toy_parts.VisitQ)


@parametrize_with_checks(SUITE, partners=partners)
def test_part(part, check):
    check(part)
