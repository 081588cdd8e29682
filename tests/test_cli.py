"""The rlbook command."""

import pytest

import rlbook as rl
from rlbook.cli import main


def test_problems_lists_the_library(capsys):
    assert main(["problems"]) == 0
    assert capsys.readouterr().out.split() == rl.problems.names()


def test_show_prints_a_map_that_builds_the_same_world(capsys):
    assert main(["show", "sutton-dyna-maze"]) == 0
    text = capsys.readouterr().out
    assert rl.GridWorld.from_text(text).n_states == rl.problems.load("sutton-dyna-maze").n_states


def test_show_reads_a_problem_file_as_the_simulator_saves_it(tmp_path, capsys):
    # issue 21: `rlbook show` took library names only.
    from rlbook.widgets.simulator import SimulatorModel

    model = SimulatorModel(rl.GridWorld.from_text("S..#\n...G", name="mine"))
    model.paint(0, 1, "#")
    txt, _ = model.save_problem(tmp_path / "mine")
    for given in (txt, tmp_path / "mine"):  # NAME.txt, or the stem
        assert main(["show", str(given)]) == 0
        assert capsys.readouterr().out.strip() == "S#.#\n...G"
    (tmp_path / "plain.txt").write_text("S.\n.G\n")  # a map alone
    assert main(["show", str(tmp_path / "plain.txt")]) == 0
    assert capsys.readouterr().out.strip() == "S.\n.G"
    (tmp_path / "bad.txt").write_text("S..\n...\n")  # no goal: refused with the world's reason
    assert main(["show", str(tmp_path / "bad.txt")]) == 2
    assert "terminal cell" in one_line_error(capsys)
    assert main(["show", str(tmp_path / "missing.txt")]) == 2
    assert "no problem file" in one_line_error(capsys)


def test_unknown_names_fail_with_a_message(capsys):
    assert main(["show", "no-such-maze"]) == 2
    assert "sutton-cliff" in capsys.readouterr().err


def test_figure_writes_a_png(tmp_path, capsys):
    out = tmp_path / "f.png"
    assert main(["figure", "2.8", "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert main(["figure", "9.9"]) == 2
    assert "2.8" in capsys.readouterr().err


@pytest.mark.timeout(300)
def test_figure_makes_a_missing_folder_as_figures_does(tmp_path, capsys):
    out = tmp_path / "new" / "dir" / "x.png"
    assert main(["figure", "2.8", "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert capsys.readouterr().out.strip() == str(out)
    # A folder that cannot be made (a file is in the way) is still one line, not a traceback.
    (tmp_path / "a-file").write_text("not a folder")
    assert main(["figure", "2.8", "--out", str(tmp_path / "a-file" / "x.png")]) == 2
    err = capsys.readouterr().err
    assert "cannot write" in err and "a-file" in err and "Traceback" not in err


# The commands that need no kernel and no plot (and --help) import neither numba nor matplotlib:
# under load numba alone took 6 s to import (issue 21). Run as the console entry runs main.
LIGHT_CHILD = """
import sys
from rlbook.cli import main
try:
    status = main(sys.argv[1:])
except SystemExit as stop:
    status = stop.code
print(status, " ".join(m for m in ("numba", "matplotlib") if m in sys.modules))
"""


@pytest.mark.timeout(180)
@pytest.mark.parametrize("argv", [["--help"], ["problems"], ["show", "sutton-cliff"], ["figure", "--help"]])
def test_light_commands_do_not_import_numba(argv):
    import subprocess
    import sys

    proc = subprocess.run([sys.executable, "-c", LIGHT_CHILD, *argv], capture_output=True, text=True, timeout=150)
    assert proc.returncode == 0, proc.stderr[-2000:]
    last = proc.stdout.strip().splitlines()[-1].split()
    assert last == ["0"], f"rlbook {' '.join(argv)} imported {last[1:]}"


def test_help_is_plain_text_and_figures_are_listed(capsys):
    import pytest

    with pytest.raises(SystemExit):
        main(["--help"])
    text = capsys.readouterr().out
    assert "``" not in text and "rlbook figure 2.8" in text
    assert main(["figures"]) == 0
    assert "2.8" in capsys.readouterr().out


# -- the whole replication -------------------------------------------------------------------------
import os  # noqa: E402

from rlbook import cli  # noqa: E402

PNG = b"\x89PNG\r\n\x1a\n"


def one_line_error(capsys):
    err = capsys.readouterr().err
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("rlbook: "), err
    return lines[0]


def test_figures_only_quick_writes_the_subset_and_a_report_that_says_its_scale(tmp_path, capsys):
    out = tmp_path / "new" / "report"  # made, parents and all
    assert main(["figures", "--only", "2.3, 2.8", "--quick", "-o", str(out)]) == 0
    captured = capsys.readouterr()
    assert captured.out.strip() == str(out / "REPORT.md")
    assert "2/2" in captured.err  # the progress bar ran to its end
    assert sorted(p.name for p in out.iterdir()) == ["REPORT.md", "fig-2.3.png", "fig-2.8.png", "verdicts.json"]
    assert (out / "fig-2.3.png").read_bytes()[:8] == PNG
    report = (out / "REPORT.md").read_text()
    assert "**Not at the thesis's scale.**" in report and "episodes = 20, runs = 2" in report
    assert cli.QUICK_NOTE in report
    assert "## Figure 2.3" in report and "## Figure 2.8" in report and "## Figure 2.5" not in report
    assert "It covers figures 2.3, 2.8 only." in report


def test_a_full_scale_report_makes_no_scale_warning(tmp_path):
    path = rl.figures.write_report(tmp_path, numbers=["2.3"], progress=False)
    text = path.read_text()
    assert "Not at the thesis's scale" not in text and "## Figure 2.3" in text
    noted = rl.figures.write_report(tmp_path, numbers=["2.3"], progress=False, note="a  word\nfrom the lead")
    assert "\na word from the lead\n" in noted.read_text()


def test_figures_without_options_still_lists(capsys):
    assert main(["figures"]) == 0
    listed = [line.split()[0] for line in capsys.readouterr().out.splitlines()]
    assert listed == list(rl.figures.listing())


@pytest.mark.parametrize(
    "argv, words",
    [
        (["figures", "--all", "-o", "/proc/rlbook-x"], ["cannot write to /proc/rlbook-x"]),
        (["figures", "--only", "2.3,9.9", "-o", "{tmp}/out"], ["no recipe or findings for figure 9.9", "2.8"]),
        (["figures", "--only", ",", "-o", "{tmp}/out"], ["--only needs figure numbers"]),
        (["figures", "--all", "--only", "2.3"], ["--all or --only, not both"]),
        (["figures", "-o", "{tmp}/out"], ["go with --all or --only"]),
        (["figures", "--all", "-o", "{tmp}/a-file"], ["it is a file", "must be a folder"]),
        (["figure", "9.9"], ["no recipe for figure '9.9'", "2.8"]),
        (["figure", "2.8", "-o", "/proc/x.png"], ["cannot write /proc/x.png"]),
        (["figure", "2.8", "-o", "{tmp}"], ["it is a folder"]),
        (["bundle", "{tmp}/b.txt"], ["must end in .zip"]),
        (["bundle", "{tmp}/a-file/b.zip"], ["cannot write", "a-file"]),
        (["verdicts", "{tmp}/missing", "-o", "{tmp}/s.csv"], ["folder must be a folder of verdict exports"]),
        (["verdicts", "{tmp}"], ["required: -o/--out"]),
        (["no-such-command"], ["invalid choice", "--help"]),
        (["show", "no-such-maze"], ["sutton-cliff", "or give a problem file"]),
    ],
)
def test_every_error_is_one_line_and_a_nonzero_exit(tmp_path, capsys, argv, words):
    (tmp_path / "a-file").write_text("not a folder")
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    assert main(argv) == 2
    line = one_line_error(capsys)
    for word in words:
        assert word in line
    assert not (tmp_path / "out").exists()  # failed before writing anything


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() == 0, reason="root may write anywhere")
def test_a_folder_without_permission_is_one_line(tmp_path, capsys):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        assert main(["figures", "--only", "2.3", "-o", str(locked)]) == 2
        assert "Permission denied" in one_line_error(capsys)
        assert main(["figure", "2.8", "-o", str(locked / "f.png")]) == 2
        assert "Permission denied" in one_line_error(capsys)
    finally:
        locked.chmod(0o700)


def test_a_refused_write_is_one_line_even_for_root(tmp_path, monkeypatch, capsys):
    # root passes permission bits, so the refusal is simulated where the probe writes
    def refuse(*args, **kwargs):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(cli.tempfile, "TemporaryFile", refuse)
    assert main(["figures", "--only", "2.3", "-o", str(tmp_path)]) == 2
    assert one_line_error(capsys) == f"rlbook: cannot write to {tmp_path}: Permission denied"
    assert main(["bundle", str(tmp_path / "b.zip")]) == 2
    assert one_line_error(capsys) == f"rlbook: cannot write {tmp_path / 'b.zip'}: Permission denied"
    assert list(tmp_path.iterdir()) == []


def test_interrupt_and_os_errors_are_one_line(monkeypatch, capsys):
    def interrupted(args):
        raise KeyboardInterrupt

    def disk_full(args):
        raise OSError(28, "No space left on device", "/data/out.png")

    monkeypatch.setattr(cli, "_problems", interrupted)
    assert main(["problems"]) == 130
    assert one_line_error(capsys) == "rlbook: interrupted"
    monkeypatch.setattr(cli, "_problems", disk_full)
    assert main(["problems"]) == 1
    assert one_line_error(capsys) == "rlbook: /data/out.png: No space left on device"


def test_a_broken_recipe_is_reported_and_the_others_still_drawn(tmp_path, monkeypatch, capsys):
    def broken(*args, **kwargs):
        raise AttributeError("'Comparison' object has no attribute 'world'")

    monkeypatch.setitem(rl.figures.FIGURES, "2.5", broken)
    monkeypatch.setenv("RLBOOK_PROGRESS", "0")
    assert main(["figures", "--only", "2.3,2.5,2.8", "--quick", "-o", str(tmp_path)]) == 1
    line = one_line_error(capsys)
    assert line.startswith("rlbook: figure 2.5") and "AttributeError" in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["REPORT.md", "fig-2.3.png", "fig-2.8.png", "verdicts.json"]
    report = (tmp_path / "REPORT.md").read_text()
    assert "| 2.5 | - | failed |" in report and "**Failed**: AttributeError" in report


def test_an_unexpected_error_is_one_line_unless_debugging(monkeypatch, capsys):
    def bug(args):
        raise RuntimeError("a bug\nover two lines")

    monkeypatch.setattr(cli, "_problems", bug)
    assert main(["problems"]) == 1
    assert (
        one_line_error(capsys)
        == "rlbook: internal error, RuntimeError: a bug over two lines (RLBOOK_DEBUG=1 shows the traceback)"
    )
    monkeypatch.setenv("RLBOOK_DEBUG", "1")
    with pytest.raises(RuntimeError):
        main(["problems"])
