"""Chapter 2: the findings and verdicts of figs 2.3 and 2.5-2.8 (rlbook/figures/ch2.py), the rows the
chapter's verdict tables and the replication report share. Each verdict must follow the numbers:
the real runs give the chapter's verdicts, and data made to contradict a claim does not get "yes"."""

import dataclasses
import math

import numpy as np
import pytest

from rlbook.figures import ch2, replication

pytestmark = pytest.mark.usefixtures("close_figures")  # tests/conftest.py


@pytest.fixture(scope="module")
def experiment():
    return ch2.residual_experiment(episodes=100)


@pytest.fixture(scope="module")
def comparison():
    return ch2.dp_comparison(episodes=100)


def levels(rows):
    return [row.verdict.level for row in rows]


def kinds(rows):
    return [row.kind for row in rows]


def test_every_finding_has_a_kind_and_exact_evidence(experiment, comparison):
    """Dynamic programming and the batch example are deterministic: every row is an exact check,
    with the numbers it compared; the course's own checks are kind "course", never tallied."""
    study = ch2.ResidualStudy(
        experiment,
        readings=[{"goal": 100.0, "start": "random", "matches": dict.fromkeys("abcd", True)}],
        robustness=ch2.residual_robustness(seeds=range(1, 2), residuals=(math.inf, 1.0, 0.1, 1e-3)),
    )
    every = [
        *ch2.optimality_findings(),
        *ch2.residual_findings(study),
        *ch2.dp_comparison_findings(comparison),
        *ch2.batch_findings(),
    ]
    for row in every:
        assert row.kind in replication.KINDS, row.finding
        assert row.evidence and all(isinstance(e, replication.Exact) for e in row.evidence), row.finding
        assert row.verdict.why or row.verdict.level == "yes", row.finding
    assert kinds(ch2.optimality_findings()) == ["thesis", "course"]
    assert kinds(ch2.residual_findings(study))[-2:] == ["course", "course"]  # the reading, the other mazes
    assert kinds(ch2.batch_findings()) == ["thesis", "thesis", "book"]
    # No templated text: a verdict says what it found.
    assert not any("0 %" in row.verdict.why or "100 %" in row.verdict.why for row in every)


def test_every_chapter_2_figure_has_findings_with_the_study_the_recipes_draw():
    for number in ("2.3", "2.5", "2.6", "2.7", "2.8"):
        assert number in replication.BY_FIGURE, number
    assert replication.study_of("2.5") is replication.study_of("2.6")
    assert replication.study_of("2.5").experiment is ch2.residual_study
    assert replication.study_of("2.7").thesis_scale == {"episodes": 100}
    assert replication.study_of("2.3").experiment is None and replication.study_of("2.8").experiment is None


def test_the_optimality_models_switch_where_the_algebra_says():
    rows = ch2.optimality_findings()
    assert levels(rows) == ["yes", "yes"]
    assert rows[0].evidence[0].values["discounted: picks"] == "+10"
    switches = ch2._discount_switches(ch2.optimality_example())
    # 2 g^2 = 10 g^5 at g^3 = 0.2; 10 g^5 = 11 g^6 at g = 10/11 (the loops' discounted worths)
    assert switches == pytest.approx([0.2 ** (1 / 3), 10 / 11], abs=1e-5)
    assert "0.585, 0.909" in rows[1].measured


def test_residual_findings_give_the_chapters_verdicts(experiment):
    robust = ch2.residual_robustness(seeds=range(1, 3), residuals=(math.inf, 1.0, 0.1, 1e-3))
    study = ch2.ResidualStudy(experiment, robustness=robust)
    rows = ch2.residual_findings(study)
    assert len(rows) == 9  # eight claims, the ranking on 2 other mazes (no readings given)
    assert levels(rows) == ["yes", "yes", "yes", "partly", "yes", "partly", "yes", "yes", "yes"]
    assert "res 0.1 stops at 8" == rows[1].measured
    assert rows[1].evidence[0].values == {"res 0.1: last iteration": 8}
    assert "on 2 of 2 other mazes" in rows[2].measured
    # A bare experiment (no sensitivity runs) gives the eight claims alone.
    assert len(ch2.residual_findings(experiment)) == 8


def _replace(experiment, label, **changes):
    out = dict(experiment)
    out[label] = dataclasses.replace(experiment[label], **changes)
    return out


def test_residual_verdicts_follow_the_numbers(experiment):
    one = experiment["one sweep (res=inf)"]
    # One sweep earning the most: "a small residual earns more" must fail.
    rich = _replace(experiment, "one sweep (res=inf)", reward=np.full(one.episodes, 1000.0))
    assert ch2.residual_findings(rich)[4].verdict.level == "no"
    # A final policy that is not optimal: "even one sweep converges" must fail.
    worse = _replace(experiment, "res=1", optimal=False)
    assert ch2.residual_findings(worse)[0].verdict.level == "no"
    # Residual 0.1 stopping at 20 iterations instead of 7: no longer within 2.
    small = experiment["res=0.1"]
    slow = _replace(experiment, "res=0.1", sweeps=np.ones(20, dtype=np.int64))
    assert ch2.residual_findings(slow)[1].verdict.level == "partly"
    assert small.iterations == 8


def test_the_readings_row_counts_the_chosen_readings_matches():
    readings = [
        {"goal": 100.0, "start": "random", "matches": {"a": True, "b": True, "c": False, "d": True}},
        {"goal": 1.0, "start": "random", "matches": {"a": True, "b": False, "c": False, "d": False}},
    ]
    study = ch2.ResidualStudy(ch2.residual_experiment(episodes=10), readings=readings)
    row = ch2.residual_findings(study)[-1]
    assert row.finding.startswith("the course's reading reproduces") and row.kind == "course"
    assert row.verdict == replication.partly("3 of 4")
    assert "goal 1 as printed: random start 1 of 4" in row.measured


def test_value_iteration_findings_follow_which_agent_wins(comparison):
    rows = ch2.dp_comparison_findings(comparison)
    assert levels(rows) == ["yes", "partly"]
    assert "only in goal-first order" in rows[1].verdict.why
    swapped = {
        "value iteration": comparison["policy iteration"],
        "policy iteration": comparison["value iteration"],
        "value iteration, goal-first sweep": comparison["policy iteration, goal-first sweep"],
        "policy iteration, goal-first sweep": comparison["value iteration, goal-first sweep"],
    }
    rows = ch2.dp_comparison_findings(swapped)
    assert levels(rows) == ["no", "partly"]


def test_batch_findings_are_exact_and_fail_on_other_values(monkeypatch):
    assert levels(ch2.batch_findings()) == ["yes", "yes", "yes"]
    real = ch2.batch_td_mc

    def biased(**kwargs):
        data = real(**kwargs)
        data["Monte Carlo"] = dataclasses.replace(data["Monte Carlo"], V=data["Monte Carlo"].V + 0.5)
        return data

    monkeypatch.setattr(ch2, "batch_td_mc", biased)
    assert levels(ch2.batch_findings()) == ["no", "yes", "yes"]


def test_the_studies_run_at_a_small_scale():
    study = replication.study_of("2.5").run(episodes=12, mazes=1)
    assert isinstance(study, ch2.ResidualStudy) and study.episodes == 12 and len(study.robustness) == 1
    table = replication.verdicts("2.5", study)
    assert table.scale == "12 episodes" and "100 episodes" in table.caption()
    assert table.caption().startswith("**Preview**")
    assert all(row["verdict"] in replication.LEVELS and row["kind"] in replication.KINDS for row in table.rows)
    assert replication.study_of("2.7").run(episodes=12)["value iteration"].episodes == 12


def test_the_store_holds_every_chapter_2_finding_judged_at_the_thesis_scale():
    for number in ("2.3", "2.5", "2.7", "2.8"):
        table = replication.verdicts(number)
        assert table.judged == "thesis" and table.caption().startswith(
            ("Judged at the thesis's scale", "Exact (no sampling)")
        )
        assert all(row["evidence"] and row["kind"] in replication.KINDS for row in table.rows)
    assert replication.verdicts("2.5").scale == "100 episodes"
    assert replication.verdicts("2.8").scale == "exact (no sampling)"
    assert [r["kind"] for r in replication.verdicts("2.8").rows] == ["thesis", "thesis", "book"]


def test_the_recipes_draw_a_residual_study(experiment, comparison):
    study = ch2.ResidualStudy(experiment)
    for recipe in (ch2.fig_2_5, ch2.fig_2_6):
        assert recipe(study).axes
    assert ch2.fig_2_7(comparison).axes
