"""The findings framework (rlbook/figures/replication.py): one method for the chapters' verdict
tables and REPORT.md, and a report that covers every figure the thesis asks for."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

import rlbook as rl
from rlbook.figures import replication as R

EXPERIMENTS = Path(__file__).resolve().parents[2] / "shared" / "thesis" / "EXPERIMENTS.md"


@pytest.fixture
def toy_study(monkeypatch):
    """A registered toy study for figure 99.1 whose verdict follows its data, removed afterwards."""
    monkeypatch.setattr(R, "STUDIES", dict(R.STUDIES))
    monkeypatch.setattr(R, "BY_FIGURE", dict(R.BY_FIGURE))
    monkeypatch.setitem(rl.figures.FIGURES, "99.1", lambda data=None: _toy_figure(data))

    @dataclasses.dataclass
    class Data:
        runs: int
        episodes: int
        gap: float

    def experiment(runs, episodes, gap=1.0):
        return Data(runs, episodes, gap)

    @R.findings("99.1", experiment=experiment, thesis_scale=dict(runs=20, episodes=1000), reading="goal read as 100")
    def toy_findings(data):
        return [
            R.Finding(
                "A beats B",
                thesis="A ahead (fig 99.1)",
                measured=f"gap {data.gap:+.1f}",
                verdict=R.judge(data.gap > 0, otherwise=R.no("B ahead")),
            )
        ]

    return Data


def _toy_figure(data):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    ax.set_xlabel("episode")
    ax.set_ylabel("gap")
    ax.plot([0, 1], [0, getattr(data, "gap", 0.0)])
    return fig


def test_verdicts_follow_the_data_and_state_both_scales(toy_study):
    good = R.verdicts("99.1", toy_study(runs=3, episodes=50, gap=2.0))
    bad = R.verdicts("99.1", toy_study(runs=3, episodes=50, gap=-1.0))
    assert [r.verdict.level for r in good.rows] == ["yes"]
    assert [r.verdict.level for r in bad.rows] == ["no"]
    md = bad.markdown()
    assert "3 runs x 50 episodes" in md and "20 runs x 1,000 episodes" in md
    assert "goal read as 100" in md and "**no**: B ahead" in md


def test_a_study_runs_at_the_thesis_scale_unless_told(toy_study):
    study = R.study_of("99.1")
    assert (study.run().runs, study.run().episodes) == (20, 1000)
    assert study.run(runs=2).runs == 2


def test_bad_registrations_and_rows_are_refused(toy_study):
    with pytest.raises(ValueError, match="already has findings"):
        R.findings("99.1")(lambda data: [])
    with pytest.raises(ValueError, match="at least one figure"):
        R.findings()
    with pytest.raises(ValueError, match="level must be one of"):
        R.Verdict("maybe")
    with pytest.raises(TypeError, match="yes\\(\\), partly\\(\\) or no\\(\\)"):
        R.Finding("a", "b", "c", verdict="yes")
    with pytest.raises(ValueError, match="no registered findings"):
        R.verdicts("99.9")


def test_the_report_draws_the_figure_from_the_data_of_its_findings(toy_study, tmp_path):
    path = R.write_report(tmp_path, numbers=["99.1"], overrides={"runs": 2, "episodes": 5}, progress=False)
    text = path.read_text()
    assert (tmp_path / "fig-99.1.png").stat().st_size > 1000
    assert "![figure 99.1](fig-99.1.png)" in text
    # The overrides reach the experiment, and the report states the scale it ran at.
    assert "2 runs x 5 episodes" in text and "20 runs x 1,000 episodes" in text
    assert "| 99.1 | 1 | 1 reproduced |" in text


@pytest.mark.skipif(not EXPERIMENTS.is_file(), reason=f"{EXPERIMENTS} is not beside this checkout")
def test_the_figure_list_matches_the_thesis_brief():
    assert list(R.THESIS_FIGURES) == R.expected_figures(EXPERIMENTS)


def test_every_thesis_figure_has_a_recipe_and_findings():
    missing_recipes = [n for n in R.THESIS_FIGURES if n not in rl.figures.FIGURES]
    missing_findings = [n for n in R.THESIS_FIGURES if n not in R.BY_FIGURE]
    assert not missing_recipes, f"no recipe: {missing_recipes}"
    assert not missing_findings, f"no findings: {missing_findings}"


def test_every_study_takes_the_scale_keys_it_declares():
    """The report's overrides reach an experiment only through the keys of its thesis scale."""
    import inspect

    for study in R.STUDIES.values():
        if study.experiment is None:
            continue
        accepted = inspect.signature(study.experiment).parameters
        takes_any = any(p.kind is p.VAR_KEYWORD for p in accepted.values())
        for key in study.thesis_scale:
            assert takes_any or key in accepted, f"{study.name}: the experiment does not take {key!r}"
