"""The committed verdict store (rlbook/figures/verdicts.json) is what a fresh replication at the
thesis's scale gives, number for number: nbval for the report. Each study is re-computed apart, so
that the studies spread over the test workers; `rlbook figures --all --store` rewrites the store."""

from __future__ import annotations

import json

import pytest

from rlbook.figures import replication as R

STORED = R.read_store() if R.STORE.exists() else []


def test_the_store_holds_every_registered_study_and_nothing_else():
    assert R.STORE.exists(), "no verdict store: run `rlbook figures --all --store`"
    assert sorted({e["study"] for e in STORED}) == sorted(R.STUDIES)
    assert R.STORE.read_text() == R.store_text(STORED), "the store is not in store_text's form"


def test_every_entry_has_a_kind_a_verdict_and_its_evidence():
    for e in STORED:
        where = f"{e['figure']}: {e['claim']}"
        assert e["kind"] in R.KINDS and e["verdict"] in R.LEVELS, where
        assert e["claim"] and e["measured"], where
        for item in e["evidence"]:
            assert item["type"] in ("difference", "exact"), where
            if item["type"] == "difference":
                # the verdict rule, re-applied to the stored interval
                assert item["runs_a"] >= 2 and item["runs_b"] >= 2, where
                decided = item["low"] > 0 or item["high"] < 0
                expected = "not shown" if not decided else ("yes" if (item["low"] > 0) == (
                    item["thesis expects a's to be"] == "higher") else "no")  # fmt: skip
                assert item["result"] == expected, where
        sampled = e["runs"] is not None and e["runs"] > 1
        if sampled and e["kind"] == "thesis" and any(i["type"] == "difference" for i in e["evidence"]):
            results = [i["result"] for i in e["evidence"] if i["type"] == "difference"]
            if all(r == "yes" for r in results):
                assert e["verdict"] == "yes", where
            elif "yes" not in results:
                assert e["verdict"] != "yes", f"{where}: 'reproduced' without a decided comparison"


@pytest.mark.parametrize("name", sorted(R.STUDIES))
def test_a_fresh_replication_gives_the_stored_numbers(name, monkeypatch):
    monkeypatch.setenv("RLBOOK_PROGRESS", "0")
    study = R.STUDIES[name]
    _, fresh = R.judge_study(study)
    stored = [e for e in STORED if e["study"] == name]
    # Through JSON, as the store was written: floats compare exactly (repr round-trips).
    assert json.loads(json.dumps(fresh, ensure_ascii=False)) == stored
