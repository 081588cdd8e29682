"""The kernel-interface redesign changed no number: records and Q pinned from main at a8f4bd9
(``tests/make_golden.py`` wrote them, before the redesign) are reproduced by both backends."""

import json
from pathlib import Path

import pytest
from make_golden import case_result

GOLDEN = json.loads((Path(__file__).parent / "data" / "golden.json").read_text())


@pytest.mark.parametrize("backend", ["numba", "reference"])
@pytest.mark.parametrize("entry", GOLDEN, ids=lambda g: "-".join(map(str, g["case"][:3])))
def test_golden_values_unchanged(entry, backend):
    got = case_result(*entry["case"], backend=backend)
    for key in ("steps", "reward", "updates", "truncated", "Q_sha", "Q_sum"):
        assert got[key] == entry[key], key
