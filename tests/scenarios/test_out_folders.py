"""``flexjoint run`` and ``flexjoint reproduce`` never delete, move or overwrite what they
did not write: a file or a folder of the user's given as ``--out`` is refused (one line,
exit 2) before anything runs; ``--force`` replaces only flexjoint's entries; a folder
flexjoint wrote is replaced by the newer result, keeping files the user put in it."""

from __future__ import annotations

import os

import pytest

from fj_toml import tiny_scenario
from flexjoint.cli import main

TINY = tiny_scenario()

COMMANDS = {
    "run": lambda sc, out: ["run", sc, "--out", out],
    "reproduce": lambda sc, out: ["reproduce", sc, "--out", out, "--jobs", "1"],
}


@pytest.fixture
def tiny(tmp_path):
    p = tmp_path / "tiny.toml"
    p.write_text(TINY)
    return str(p)


def _snapshot(folder):
    return {
        os.path.relpath(os.path.join(d, n), folder): open(os.path.join(d, n), "rb").read()
        for d, _, names in os.walk(folder)
        for n in names
    }


@pytest.mark.parametrize("cmd", COMMANDS)
def test_a_folder_of_the_users_is_refused_and_kept(tmp_path, tiny, cmd, capsys):
    mine = tmp_path / "thesis"
    mine.mkdir()
    (mine / "chapter1.tex").write_text("months of work")
    (mine / "report.html").write_text("the user's own report")
    before = _snapshot(tmp_path)
    assert main(COMMANDS[cmd](tiny, str(mine))) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "thesis" in err and "--force" in err, err
    assert "Traceback" not in err
    assert _snapshot(tmp_path) == before


@pytest.mark.parametrize("cmd", COMMANDS)
def test_the_working_directory_is_refused(tmp_path, tiny, cmd, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    before = _snapshot(tmp_path)
    assert main(COMMANDS[cmd](tiny, ".")) == 2
    assert "--force" in capsys.readouterr().err
    assert _snapshot(tmp_path) == before  # the scenario being read is still there


@pytest.mark.parametrize("cmd", COMMANDS)
def test_a_file_is_refused_and_kept(tmp_path, tiny, cmd, capsys):
    f = tmp_path / "results"
    f.write_text("not a folder")
    assert main(COMMANDS[cmd](tiny, str(f))) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "expected a folder" in err, err
    assert sorted(os.listdir(tmp_path)) == ["results", "tiny.toml"]
    assert f.read_text() == "not a folder"


@pytest.mark.parametrize("cmd", COMMANDS)
def test_force_replaces_only_flexjoints_entries(tmp_path, tiny, cmd, capsys):
    mine = tmp_path / "mine"
    (mine / "data").mkdir(parents=True)
    (mine / "data" / "raw.csv").write_text("t,x\n")
    (mine / "notes.txt").write_text("keep")
    assert main(COMMANDS[cmd](tiny, str(mine)) + ["--force"]) == 0
    assert (mine / "notes.txt").read_text() == "keep"
    assert (mine / "data" / "raw.csv").read_text() == "t,x\n"
    assert (mine / "report.html").is_file() and (mine / ".flexjoint").is_file()
    # the folder is flexjoint's now (with the user's files): the next run needs no --force
    assert main(COMMANDS[cmd](tiny, str(mine))) == 0
    assert (mine / "notes.txt").read_text() == "keep"
    assert not [n for n in os.listdir(tmp_path) if n.startswith(".")]
    assert not [n for n in os.listdir(mine) if n.startswith(".flexjoint-")]


def test_a_previous_result_is_replaced_and_user_files_in_it_kept(tmp_path, tiny, capsys):
    out = tmp_path / "res"
    assert main(["run", tiny, "--out", str(out)]) == 0
    (out / "figures" / "stale.png").write_bytes(b"from an older run")
    assert main(["run", tiny, "--out", str(out)]) == 0
    # figures/ is flexjoint's entry: replaced as a whole (the stale figure is gone)
    assert not (out / "figures" / "stale.png").exists()
    (out / "my-notes.md").write_text("what I saw")
    assert main(["run", tiny, "--out", str(out)]) == 0
    assert (out / "my-notes.md").read_text() == "what I saw"
    assert sorted(os.listdir(tmp_path)) == ["res", "tiny.toml"]


def test_the_default_folders_work_together(tmp_path, tiny, capsys, monkeypatch):
    """`run` into results/<name>, `reproduce` into results, `run` again: no --force
    needed, because every folder involved is flexjoint's (a reproduce marks its scenario
    folders too); a file of the user's in results/ stays."""
    monkeypatch.chdir(tmp_path)
    assert main(["run", tiny]) == 0
    assert (tmp_path / "results" / "tiny" / ".flexjoint").is_file()
    assert main(["reproduce", tiny, "--jobs", "1"]) == 0
    (tmp_path / "results" / "README.txt").write_text("my notes on these results")
    assert main(["run", tiny]) == 0
    assert main(["reproduce", tiny, "--jobs", "1"]) == 0
    assert (tmp_path / "results" / "README.txt").read_text() == "my notes on these results"
    assert sorted(os.listdir(tmp_path / "results")) == [
        ".flexjoint",
        "README.txt",
        "claims.json",
        "metrics.json",
        "report.html",
        "tiny",
    ]
