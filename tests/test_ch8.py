"""Chapter 8: the closing comparison's verdicts (the chapter's table) follow its numbers."""

import pytest

from rlbook import figures


@pytest.fixture(scope="module")
def small():
    return figures.closing_comparison(
        ("maze-15x15", "thesis-cliff"), runs=3, episodes={"maze-15x15": 20, "thesis-cliff": 30}
    )


class Ranked:
    """A comparison whose summary's ranks and updates say what a test wants."""

    def __init__(self, cmp, change):
        self.cmp, self.change = cmp, change

    def __getattr__(self, name):
        return getattr(self.cmp, name)

    def summary(self):
        s = self.cmp.summary()
        self.change(s)
        return s


def levels(rows):
    return {r.finding.split(" (chapter")[0]: r.verdict.level for r in rows}


def test_the_closing_study_is_registered_and_states_its_scale(small):
    study = figures.replication.study_of("closing")
    assert study.experiment is figures.closing_comparison and study.findings is figures.closing_findings
    table = figures.verdicts("closing", small)
    assert table.scale.startswith("3 runs per member and problem from seed 0 (picked on seed 100)")
    assert "maze-15x15 20, thesis-cliff 30" in table.scale
    assert len(table.rows) == 5 and all(isinstance(r, figures.Finding) for r in table.rows)


def test_the_closing_verdicts_follow_the_ranks(small):
    s = small.summary()
    rows = levels(figures.closing_findings(small))
    first = sum(s[p]["planning"]["rank"] == 1 for p in small.problems)
    expected = "yes" if first == 2 else "partly" if first else "no"
    assert rows["model-based learning is more data-efficient than direct RL"] == expected
    cliff = small.results["thesis-cliff"]
    sarsa_more = cliff["SARSA"].reward.sum(axis=1).mean() > cliff["Q-learning"].reward.sum(axis=1).mean()
    assert rows["SARSA earns more online reward than Q-learning on the cliff"] == ("yes" if sarsa_more else "partly")

    def planning_last(s):
        for p in s:
            s[p]["planning"]["rank"] = 4
            s[p]["planning"]["total_updates"] = 0.5 * s[p]["planning"]["total_steps"]

    rows = levels(figures.closing_findings(Ranked(small, planning_last)))
    assert rows["model-based learning is more data-efficient than direct RL"] == "no"
    assert rows["planning costs more computation per step"] == "no"
    # without the hill the sigmoidal claim cannot be judged, and says so
    assert rows["the sigmoidal credit assignment learns fastest when its lambda is steep enough"] == "partly"

    def planning_first(s):
        for p in s:
            s[p]["planning"]["rank"] = 1

    rows = levels(figures.closing_findings(Ranked(small, planning_first)))
    assert rows["model-based learning is more data-efficient than direct RL"] == "yes"
