"""The app's --out folder under the output-folder rule: saving into a folder of the user's
is refused (the status line says so, nothing is written) unless --force, which writes
only the app's own files; ``flexjoint app --out`` refuses such a folder at start."""

from __future__ import annotations

import os

from bokeh.document import Document

from flexjoint.app import server
from flexjoint.app.server import Designer


def test_saving_into_a_users_folder_is_refused_then_forced(tmp_path):
    mine = tmp_path / "designs"
    mine.mkdir()
    (mine / "design.json").write_text('{"mine": true}\n')
    d = Designer(Document(), mine)
    d._save_json()
    assert "--force" in d.status.text
    assert (mine / "design.json").read_text() == '{"mine": true}\n'
    assert sorted(os.listdir(mine)) == ["design.json"]
    d = Designer(Document(), mine, force=True)
    (mine / "notes.txt").write_text("keep")
    d._save_json()
    d._save_toml()
    assert "saved" in d.status.text
    # never replaced, even with --force: the save takes the next free name
    assert (mine / "design.json").read_text() == '{"mine": true}\n'
    assert (mine / "notes.txt").read_text() == "keep"
    assert sorted(os.listdir(mine)) == [
        ".flexjoint",
        "design-2.json",
        "design.json",
        "notes.txt",
        "scenario.toml",
    ]
    assert sorted(os.listdir(tmp_path)) == ["designs"]


def test_the_apps_own_folder_takes_every_save(tmp_path):
    from flexjoint._io import check_output_dir, read_marker

    out = tmp_path / "saved"
    d = Designer(Document(), out)
    d._save_json()
    d._save_toml()
    d._save_json()  # again: a new numbered file, the first one kept
    assert sorted(os.listdir(out)) == [
        ".flexjoint",
        "design-2.json",
        "design.json",
        "scenario.toml",
    ]
    assert read_marker(out)["entries"] == ["design-2.json", "design.json", "scenario.toml"]
    check_output_dir(out)  # the app's own folder: a later start takes it without --force


def test_app_refuses_a_users_folder_at_start(tmp_path, capsys, monkeypatch):
    from flexjoint.cli import main

    served = []
    monkeypatch.setattr(server, "serve", lambda *a, **k: served.append(k) or 0)
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "x.txt").write_text("x")
    assert main(["app", "--no-browser", "--port", "0", "--out", str(mine)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--force" in err
    assert served == []  # refused before serving
    assert main(["app", "--no-browser", "--port", "0", "--out", str(mine), "--force"]) == 0
    assert served and served[0]["force"] is True
