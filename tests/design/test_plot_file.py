"""``flexjoint design ... --plot FILE``: an existing file that is not a plot flexjoint
wrote is refused (one line, exit 2, unchanged) unless ``--force``; a plot flexjoint
wrote (its metadata says so, PNG and PDF alike) is replaced; the write is atomic."""

from __future__ import annotations

import os

import pytest

from flexjoint.cli import main

QF = ["design", "qfilter", "--q", "butterworth:2", "--tau", "0.1", "--ts", "0.01"]


def test_a_users_file_is_refused_then_forced(tmp_path, capsys):
    mine = tmp_path / "figure.png"
    mine.write_bytes(b"\x89PNG my own figure")
    assert main(QF + ["--plot", str(mine)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--plot" in err and "--force" in err, err
    assert mine.read_bytes() == b"\x89PNG my own figure"
    assert main(QF + ["--plot", str(mine), "--force"]) == 0
    assert mine.stat().st_size > 1000 and os.listdir(tmp_path) == ["figure.png"]


@pytest.mark.parametrize("name", ["bode.png", "bode.pdf"])
def test_a_plot_flexjoint_wrote_is_replaced(tmp_path, capsys, name):
    plot = tmp_path / name
    assert main(QF + ["--plot", str(plot)]) == 0
    first = plot.read_bytes()
    assert main(["design", "qfilter", "--q", "binomial:3,0", "--tau", "0.1", "--ts", "0.01",
                 "--plot", str(plot)]) == 0  # fmt: skip
    assert plot.read_bytes() != first and os.listdir(tmp_path) == [name]
