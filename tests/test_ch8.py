"""Chapter 8: the closing comparison's verdicts (the chapter's table) follow the rule on one value
per run, and its figure draws what the comparison holds."""

import numpy as np
import pytest

from rlbook import figures

R = figures.replication


@pytest.fixture(scope="module")
def small():
    return figures.closing_comparison(
        ("maze-15x15", "thesis-cliff"), runs=3, episodes={"maze-15x15": 20, "thesis-cliff": 30}
    )


class Fake:
    """A run result made by hand: total reward and steps per run spread over ``episodes`` episodes,
    ``per_step`` value updates per real step."""

    def __init__(self, rewards, steps, per_step=1, episodes=4):
        rewards, steps = np.asarray(rewards, dtype=float), np.asarray(steps, dtype=np.int64)
        self.runs, self.episodes = rewards.size, episodes
        self.reward = np.repeat(rewards[:, None] / episodes, episodes, axis=1)
        self.steps = np.repeat(steps[:, None] // episodes, episodes, axis=1)
        self.updates = per_step * self.steps


SPREAD = np.array([-2.0, -1, 0, 1, 2])


def made(problem, rewards, *, steps=None, per_step=None):
    """A closing comparison on one ``problem`` made by hand: {member: mean total reward} (runs spread
    by SPREAD around it); ``steps`` {member: mean total steps}; every member is its family's best."""
    members = [m for family in figures.FAMILIES.values() for m in family]
    steps = steps or {}
    per_step = per_step or {}
    results = {
        m: Fake(rewards.get(m, -1000) + SPREAD, steps.get(m, 400) + 10 * SPREAD, per_step.get(m, 1)) for m in members
    }
    best = {f: ms[0] for f, ms in figures.FAMILIES.items()}
    return figures.ClosingComparison((problem,), {problem: 4}, 5, 0, 100, {problem: best}, {problem: results}, {})


def levels(rows):
    return {r.finding.split(" (chapter")[0]: r.verdict.level for r in rows}


def test_the_closing_study_is_registered_and_states_its_scale(small):
    study = R.study_of("closing")
    assert study.experiment is figures.closing_comparison and study.findings is figures.closing_findings
    table = figures.verdicts("closing", small)
    assert table.judged == "preview" and "**Preview**" in table.markdown()
    assert table.scale.startswith("3 runs per member and problem from seed 0 (picked on seed 100)")
    assert "maze-15x15 20, thesis-cliff 30" in table.scale
    rows = R.evaluate("closing", small)
    assert len(rows) == 5 and all(isinstance(r, figures.Finding) and r.kind == "course" for r in rows)
    for r in rows:  # every row compares families: Compared evidence, the verdict by the rule
        compared = [e for e in r.evidence if isinstance(e, R.Compared)]
        assert compared or "hill" in r.verdict.why, r.finding
        if compared:
            assert r.verdict.level == R.by_rule(*compared).level, r.finding


def test_the_stored_closing_row_on_sarsa_says_what_its_interval_says():
    (row,) = [r for r in figures.verdicts("closing").rows if r["claim"].startswith("SARSA earns more")]
    (e,) = row["evidence"]
    assert e["type"] == "difference" and e["runs_a"] == e["runs_b"] == 10
    expected = "yes" if e["low"] > 0 else "no" if e["high"] < 0 else "not shown"
    assert row["verdict"] == expected


@pytest.mark.parametrize(
    "sarsa, verdict", [(-900, "yes"), (-1100, "no"), (-1001, "not shown")]
)  # against Q-learning's -1000 (runs spread by ±2)
def test_sarsa_against_q_learning_on_the_cliff_follows_the_interval(sarsa, verdict):
    cmp = made("thesis-cliff", {"Q-learning": -1000, "SARSA": sarsa})
    assert (
        levels(figures.closing_findings(cmp))["SARSA earns more online reward than Q-learning on the cliff"] == verdict
    )


def test_the_family_verdicts_follow_the_rule():
    rewards = {"Dyna-Q(10)": -500, "SARSA(0.9)": -800, "SARSA(-1, 4)": -800, "Q-learning": -1000}
    rows = levels(figures.closing_findings(made("maze-15x15", rewards, per_step={"Dyna-Q(10)": 11, "SARSA(0.9)": 30})))
    assert rows["model-based learning is more data-efficient than direct RL"] == "yes"
    assert rows["eligibility traces speed up learning over one-step methods"] == "yes"
    assert rows["planning costs more computation per step"] == "partly"  # more than one-step, fewer than traces
    assert rows["the sigmoidal credit assignment learns fastest when its lambda is steep enough"] == "not shown"
    rewards = {"Dyna-Q(10)": -1200, "SARSA(0.9)": -1000.5, "Q-learning": -1000}
    rows = levels(figures.closing_findings(made("maze-15x15", rewards)))
    assert rows["model-based learning is more data-efficient than direct RL"] == "no"
    assert rows["eligibility traces speed up learning over one-step methods"] == "not shown"
    # the goal-only reward of the Dyna maze: every run earns the same, so the steps decide
    same = {m: 50 for fam in figures.FAMILIES.values() for m in fam}
    cmp = made("sutton-dyna-maze", same, steps={"Dyna-Q(10)": 2000, "SARSA(0.9)": 2000, "Q-learning": 5000})
    for r in cmp.results["sutton-dyna-maze"].values():
        r.reward[:] = 50 / r.episodes
    rows = figures.closing_findings(cmp)
    trace = next(r for r in rows if r.finding.startswith("eligibility"))
    assert trace.evidence[0].metric == "total real steps" and trace.verdict.level == "yes"


def test_the_closing_figure_shows_steps_where_every_reward_is_the_same():
    cmp = made("sutton-dyna-maze", {m: 50 for fam in figures.FAMILIES.values() for m in fam})
    for r in cmp.results["sutton-dyna-maze"].values():
        r.reward[:] = 50 / r.episodes
    fig = figures.fig_closing(cmp)
    assert fig.axes[1].get_ylabel() == "accumulated real steps"
    assert "95% interval of the mean over 5 runs" in fig._suptitle.get_text()
    import matplotlib.pyplot as plt

    plt.close("all")
