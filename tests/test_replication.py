"""The findings framework (rlbook/figures/replication.py): one method for the chapters' verdict
tables and REPORT.md, and a report that covers every figure the thesis asks for."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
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

        def samples(self):
            """One total per run for A and B: B's noise around 0, A's shifted by ``gap``."""
            noise = np.random.default_rng(7).normal(0.0, 1.0, size=(2, self.runs))
            return noise[0] + self.gap, noise[1]

    def experiment(runs, episodes, gap=1.0):
        return Data(runs, episodes, gap)

    @R.findings("99.1", experiment=experiment, thesis_scale=dict(runs=20, episodes=1000), reading="goal read as 100")
    def toy_findings(data):
        a, b = data.samples()
        e = R.compared("A", a, "B", b, expect="higher", metric="total reward", episodes=f"all {data.episodes}")
        return [
            R.Finding("A beats B", thesis="A ahead (fig 99.1)", measured=e.text, verdict=R.by_rule(e), evidence=e),
            R.Finding(
                "our map has 5 cells",
                thesis="the course's drawing",
                measured="5 cells",
                verdict=R.yes(),
                kind="course",
                evidence=R.Exact({"cells": 5}, against="the map drawn in the chapter"),
            ),
        ]

    return Data


def _toy_figure(data):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    ax.set_xlabel("episode")
    ax.set_ylabel("gap")
    ax.plot([0, 1], [0, getattr(data, "gap", 0.0)])
    return fig


def test_verdicts_follow_the_rule_and_a_light_scale_is_a_preview(toy_study):
    ahead = R.verdicts("99.1", toy_study(runs=30, episodes=50, gap=3.0))
    behind = R.verdicts("99.1", toy_study(runs=30, episodes=50, gap=-3.0))
    unsure = R.verdicts("99.1", toy_study(runs=4, episodes=50, gap=0.0))
    assert ahead.levels("thesis") == ["yes"]
    assert behind.levels("thesis") == ["no"]
    assert unsure.levels("thesis") == ["not shown"]
    evidence = ahead.rows[0]["evidence"][0]
    assert evidence["type"] == "difference" and evidence["low"] > 0 and evidence["runs_a"] == 30
    md = unsure.markdown()
    assert "**Preview** at this chapter's scale (4 runs x 50 episodes): not a verdict" in md
    assert "20 runs x 1,000 episodes" in md and "goal read as 100" in md
    assert "**not shown at this scale**" in md and R.RULE in md


def test_course_checks_stand_apart_and_never_say_reproduced(toy_study):
    table = R.verdicts("99.1", toy_study(runs=30, episodes=50, gap=3.0))
    md, caption = table.markdown().rsplit("\n\n", 1)  # the caption states the rule for both
    thesis_part, course_part = md.split("The course's own checks")
    assert "**reproduced**" in thesis_part and "our map has 5 cells" not in thesis_part
    assert "our map has 5 cells" in course_part and "**holds**" in course_part
    assert "reproduced" not in course_part.replace("not tallied as reproductions", "")


def test_the_rule_on_several_comparisons():
    rng = np.random.default_rng(0)
    low, high = rng.normal(0, 1, 40), rng.normal(5, 1, 40)
    up = R.compared("a", high, "b", low, expect="higher", metric="m", episodes="all")
    down = R.compared("a", low, "b", high, expect="higher", metric="m", episodes="all")
    tie = R.compared("a", low, "b", low + rng.normal(0, 0.01, 40), expect="higher", metric="m", episodes="all")
    assert (up.level, down.level, tie.level) == ("yes", "no", "not shown")
    assert R.by_rule(up, up).level == "yes"
    assert R.by_rule(up, down).level == "partly" and R.by_rule(up, tie).level == "partly"
    assert R.by_rule(down, tie).level == "no" and R.by_rule(tie).level == "not shown"
    # "lower" flips the direction: a's lower values are what the thesis expects.
    assert R.compared("a", low, "b", high, expect="lower", metric="m", episodes="all").level == "yes"
    with pytest.raises(ValueError, match="expect must be"):
        R.compared("a", low, "b", high, expect="more", metric="m", episodes="all")


def test_the_store_round_trips_merges_and_feeds_the_chapters(toy_study, tmp_path, monkeypatch):
    study = R.study_of("99.1")
    data, found = R.judge_study(study, overrides={"runs": 30})
    assert data.runs == 30 and [e["kind"] for e in found] == ["thesis", "course"]
    assert all(e["runs"] == 30 and e["episodes"] == 1000 for e in found)
    path = R.write_store(tmp_path / "verdicts.json", found + [dict(found[0], study="other.x", figure="2.3")])
    assert [e["study"] for e in R.read_store(path)] == ["other.x", study.name, study.name]  # thesis order
    R.write_store(path, [dict(found[0], verdict="no")], merge=True)  # replaces that study only
    kept = R.read_store(path)
    assert [(e["study"], e["verdict"]) for e in kept] == [("other.x", "yes"), (study.name, "no")]
    assert path.read_text() == R.store_text(kept)  # written exactly as store_text writes it
    monkeypatch.setattr(R, "STORE", path)
    table = R.verdicts("99.1")
    assert table.judged == "thesis" and "Judged at the thesis's scale (30 runs x 1,000 episodes)" in table.markdown()
    assert table.levels() == ["no"]
    monkeypatch.setattr(R, "STORE", tmp_path / "missing.json")
    with pytest.raises(FileNotFoundError, match="rlbook figures --all --store"):
        R.verdicts("99.1")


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
    with pytest.raises(TypeError, match="yes\\(\\), partly\\(\\), no\\(\\) or not_shown\\(\\)"):
        R.Finding("a", "b", "c", verdict="yes")
    with pytest.raises(ValueError, match="kind must be one of thesis, book, course"):
        R.Finding("a", "b", "c", verdict=R.yes(), kind="ours")
    with pytest.raises(TypeError, match="evidence must be Compared or Exact"):
        R.Finding("a", "b", "c", verdict=R.yes(), evidence=({"gap": 1},))
    with pytest.raises(ValueError, match="no registered findings"):
        R.verdicts("99.9")


def test_the_report_draws_the_figure_from_the_data_of_its_findings(toy_study, tmp_path):
    path = R.write_report(tmp_path, numbers=["99.1"], overrides={"runs": 3, "episodes": 5}, progress=False)
    text = path.read_text()
    assert (tmp_path / "fig-99.1.png").stat().st_size > 1000
    assert "![figure 99.1](fig-99.1.png)" in text
    # The overrides reach the experiment, and the report states the scale it ran at.
    assert "3 runs x 5 episodes" in text and "20 runs x 1,000 episodes" in text
    # Only the thesis finding is tallied; the course's check is counted apart.
    assert "| 99.1 | 1 | 1 reproduced | course: 1 holds |" in text and "**Thesis findings: 1** (1 reproduced)" in text
    stored = R.read_store(tmp_path / "verdicts.json")
    assert [(e["claim"], e["kind"], e["runs"]) for e in stored] == [
        ("A beats B", "thesis", 3),
        ("our map has 5 cells", "course", 3),
    ]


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
