"""The rlbook command."""

import rlbook as rl
from rlbook.cli import main


def test_problems_lists_the_library(capsys):
    assert main(["problems"]) == 0
    assert capsys.readouterr().out.split() == rl.problems.names()


def test_show_prints_a_map_that_builds_the_same_world(capsys):
    assert main(["show", "sutton-dyna-maze"]) == 0
    text = capsys.readouterr().out
    assert rl.GridWorld.from_text(text).n_states == rl.problems.load("sutton-dyna-maze").n_states


def test_unknown_names_fail_with_a_message(capsys):
    assert main(["show", "no-such-maze"]) == 2
    assert "sutton-cliff" in capsys.readouterr().err


def test_figure_writes_a_png(tmp_path, capsys):
    out = tmp_path / "f.png"
    assert main(["figure", "2.8", "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert main(["figure", "9.9"]) == 2
    assert "2.8" in capsys.readouterr().err


def test_figure_to_a_missing_folder_is_a_message_not_a_traceback(tmp_path, capsys):
    assert main(["figure", "2.8", "--out", str(tmp_path / "missing" / "x.png")]) == 2
    err = capsys.readouterr().err
    assert "cannot write" in err and "does not exist" in err and "Traceback" not in err


def test_help_is_plain_text_and_figures_are_listed(capsys):
    import pytest

    with pytest.raises(SystemExit):
        main(["--help"])
    text = capsys.readouterr().out
    assert "``" not in text and "rlbook figure 2.8" in text
    assert main(["figures"]) == 0
    assert "2.8" in capsys.readouterr().out
