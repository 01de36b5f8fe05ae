"""``flexjoint identify plan --out``: a file or a folder of the user's is refused (one line,
exit 2, nothing changed); ``--force`` writes only the plan's three files into it."""

from __future__ import annotations

import os

from flexjoint.cli import main

PLAN = ["identify", "plan", "prbs", "--duration", "1"]


def test_a_folder_of_the_users_is_refused_then_forced(tmp_path, capsys):
    mine = tmp_path / "rig"
    mine.mkdir()
    (mine / "scenario.toml").write_text("the user's own scenario")
    (mine / "calibration.csv").write_text("1,2\n")
    assert main(PLAN + ["--out", str(mine)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "rig" in err and "--force" in err, err
    assert (mine / "scenario.toml").read_text() == "the user's own scenario"
    assert sorted(os.listdir(mine)) == ["calibration.csv", "scenario.toml"]
    assert main(PLAN + ["--out", str(mine), "--force"]) == 0
    # --force: the plan's files replace their namesakes, nothing else changes
    assert (mine / "calibration.csv").read_text() == "1,2\n"
    assert sorted(os.listdir(mine)) == [
        ".flexjoint",
        "calibration.csv",
        "plan.json",
        "scenario.toml",
        "signal.csv",
    ]
    assert sorted(os.listdir(tmp_path)) == ["rig"]


def test_a_file_is_refused_and_kept(tmp_path, capsys):
    f = tmp_path / "plan"
    f.write_text("x")
    assert main(PLAN + ["--out", str(f)]) == 2
    assert "expected a folder" in capsys.readouterr().err
    assert f.read_text() == "x" and os.listdir(tmp_path) == ["plan"]


def test_a_plan_folder_is_replaced_by_the_next_plan(tmp_path, capsys):
    out = tmp_path / "plan"
    assert main(PLAN + ["--out", str(out)]) == 0
    first = (out / "plan.json").read_text()
    assert main(["identify", "plan", "chirp", "--duration", "1", "--out", str(out)]) == 0
    assert (out / "plan.json").read_text() != first and os.listdir(tmp_path) == ["plan"]
