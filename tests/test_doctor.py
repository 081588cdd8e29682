"""rlbook doctor / rl.doctor(): one line per check, "ok" or "fix: ...", exit 1 when something needs fixing.

Each test starts from a healthy environment (the fixture below pins what the checks look at) and
breaks one thing, the way a student's machine breaks it."""

import importlib

import pytest

import rlbook as rl
from rlbook.cli import main

# The module (rl.doctor and `from rlbook import doctor` are the function).
doc = importlib.import_module("rlbook.diagnose")

REAL_VERSION = doc.installed_version


@pytest.fixture
def healthy(tmp_path, monkeypatch):
    """A warm, writable cache, every front end present at the version its package speaks, no
    MPLBACKEND, the versions of the checkout's constraints.txt installed."""
    cache = tmp_path / "cache"
    cache.mkdir()
    (cache / "warm.stamp").write_text("warm\n")
    versions = {}
    monkeypatch.setattr(doc, "installed_version", lambda name: versions.get(name, REAL_VERSION(name)))
    monkeypatch.setattr(doc, "numba_importable", lambda: True)
    monkeypatch.setattr(doc, "numba_cache", lambda: (cache, (cache / "warm.stamp").exists()))
    fronts = {doc.WIDGETS_FRONT_END: "5.0.16", doc.IPYMPL_FRONT_END: "0.12.0"}
    monkeypatch.setattr(doc, "labextension_version", lambda name: fronts.get(name))
    monkeypatch.setattr(doc, "_ipympl_js_semver", lambda: "^0.12")
    monkeypatch.setattr(doc, "notebook_backend", lambda: None)
    monkeypatch.delenv("MPLBACKEND", raising=False)
    pins = tmp_path / "constraints.txt"
    pins.write_text("# pins\n" + "".join(f"{n}=={REAL_VERSION(n)}\n" for n in ("numpy", "matplotlib", "tqdm")))
    monkeypatch.setattr(doc, "checkout_constraints", lambda: pins)
    return dict(cache=cache, versions=versions, fronts=fronts, pins=pins)


def line(diagnosis, name):
    (found,) = [str(c) for c in diagnosis.checks if c.name == name]
    return found


def test_a_healthy_environment_is_all_ok_and_exits_0(healthy, capsys):
    d = rl.doctor()
    assert d.ok and [c.name for c in d.checks] == [
        "python",
        "versions",
        "numba",
        "numba cache",
        "ipywidgets",
        "widget front end",
        "ipympl",
        "ipympl front end",
        "matplotlib backend",
    ]
    assert all(" ok (" in str(c) for c in d.checks)
    assert main(["doctor"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert len(out) == len(d.checks) + 1 and out[-1] == "Ready for a lesson."


def test_rl_doctor_stays_the_function_after_its_module_is_imported(healthy):
    # The module is rlbook.diagnose, not rlbook.doctor, so importing it never shadows rl.doctor.
    assert rl.doctor is doc.doctor and rl.doctor().ok


def test_missing_numba_says_the_chapters_still_run(healthy, monkeypatch, capsys):
    monkeypatch.setattr(doc, "numba_importable", lambda: False)
    d = doc.doctor()
    assert not d.ok and [c.name for c in d.fixes] == ["numba"]
    assert "reference backend" in line(d, "numba") and "pip install 'numba>=0.68,<0.69'" in line(d, "numba")
    assert main(["doctor"]) == 1
    assert "1 thing to fix" in capsys.readouterr().out


def test_a_cold_cache_asks_for_warm_and_an_unwritable_one_for_another_folder(healthy, tmp_path, monkeypatch):
    (healthy["cache"] / "warm.stamp").unlink()
    assert "python -m rlbook.warmup" in line(doc.doctor(), "numba cache")
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    monkeypatch.setattr(doc, "numba_cache", lambda: (blocker / "cache", False))  # cannot be made under a file
    text = line(doc.doctor(), "numba cache")
    assert "fix:" in text and "not writable" in text and "NUMBA_CACHE_DIR" in text


def test_widget_front_end_missing_or_of_the_wrong_version(healthy):
    healthy["fronts"].pop(doc.WIDGETS_FRONT_END)
    text = line(doc.doctor(), "widget front end")
    assert "fix:" in text and "sliders show as text" in text
    healthy["fronts"][doc.WIDGETS_FRONT_END] = "5.0.16"
    healthy["versions"]["jupyterlab_widgets"] = "1.1.1"  # ipywidgets 7's front end
    text = line(doc.doctor(), "widget front end")
    wanted = [r for r in doc.requirements("ipywidgets") if r.startswith("jupyterlab_widgets")][0]
    assert "jupyterlab_widgets 1.1.1 does not match" in text and wanted.split("jupyterlab_widgets")[1] in text
    healthy["versions"]["ipywidgets"] = None
    assert "ipywidgets is not installed" in line(doc.doctor(), "ipywidgets")


def test_ipympl_front_end_missing_or_too_old(healthy):
    healthy["fronts"][doc.IPYMPL_FRONT_END] = "0.11.3"
    text = line(doc.doctor(), "ipympl front end")
    assert "jupyter-matplotlib 0.11.3 does not speak" in text and "^0.12" in text
    healthy["fronts"].pop(doc.IPYMPL_FRONT_END)
    assert "extension is missing" in line(doc.doctor(), "ipympl front end")


def test_caret_ranges_as_npm_reads_them():
    assert doc._caret_matches("^0.12", "0.12.7") and not doc._caret_matches("^0.12", "0.13.0")
    assert doc._caret_matches("^1.2", "1.9.0") and not doc._caret_matches("^1.2", "2.0.0")


def test_agg_backend_is_a_fix_in_the_shell_and_in_a_notebook(healthy, monkeypatch):
    monkeypatch.setenv("MPLBACKEND", "Agg")
    text = line(doc.doctor(), "matplotlib backend")
    assert "MPLBACKEND=Agg" in text and "unset it" in text
    monkeypatch.setenv("MPLBACKEND", "module://matplotlib_inline.backend_inline")
    assert doc.doctor().ok
    monkeypatch.setattr(doc, "notebook_backend", lambda: "agg")
    assert "%matplotlib inline" in line(doc.doctor(), "matplotlib backend")
    monkeypatch.setattr(doc, "notebook_backend", lambda: "module://ipympl.backend_nbagg")
    assert doc.doctor().ok


def test_versions_against_the_checkouts_pins(healthy):
    healthy["pins"].write_text("numpy==0.0.1\nselenium==9.9.9\n")
    healthy["versions"]["selenium"] = None  # a test tool that is not installed is no lesson's problem
    text = line(doc.doctor(), "versions")
    assert text.startswith("versions") and f"numpy {REAL_VERSION('numpy')} (tested with 0.0.1)" in text
    assert "selenium" not in text and "pip install -c constraints.txt" in text


def test_versions_against_the_packages_ranges_outside_a_checkout(healthy, monkeypatch):
    monkeypatch.setattr(doc, "checkout_constraints", lambda: None)
    assert " ok (within the ranges" in line(doc.doctor(), "versions")
    healthy["versions"]["numba"] = "0.70.0"
    healthy["versions"]["tqdm"] = None
    text = line(doc.doctor(), "versions")
    assert "numba 0.70.0 (needs <0.69,>=0.68)" in text and "tqdm is missing" in text


def test_too_old_a_python(healthy, monkeypatch):
    monkeypatch.setattr(doc, "requires_python", lambda: ">=3.99")
    assert "the course needs Python >=3.99" in line(doc.doctor(), "python")
