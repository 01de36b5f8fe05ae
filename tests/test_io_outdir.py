"""The output-folder rule (flexjoint._io.output_dir): flexjoint never deletes, moves or
overwrites what it did not write; its folders carry a marker and are replaced as a whole
or entry by entry; an interrupted swap is completed or rolled back by the next run."""

from __future__ import annotations

import json
import os

import pytest

from flexjoint import _io
from flexjoint._io import MARKER, check_output_dir, output_dir, read_marker, recover
from flexjoint.errors import ParameterError


def _write(stage, files: dict) -> None:
    for rel, text in files.items():
        p = os.path.join(stage, rel)
        os.makedirs(os.path.dirname(p), exist_ok=True)
        with open(p, "w") as fh:
            fh.write(text)


def _tree(root) -> dict:
    out = {}
    for d, _, names in os.walk(root):
        for n in names:
            p = os.path.join(d, n)
            out[os.path.relpath(p, root)] = open(p).read() if n != MARKER else "<marker>"
    return out


def _leftovers(parent) -> list:
    found = []
    for d, dirs, names in os.walk(parent):
        found += [os.path.join(d, n) for n in dirs + names if "flexjoint-" in n]
    return found


@pytest.fixture(params=["exchange", "renames"])
def swap(request, monkeypatch):
    """Every test runs with renameat2(RENAME_EXCHANGE) and with the two-rename fallback."""
    if request.param == "renames":
        monkeypatch.setattr(_io, "_exchange", lambda a, b: False)
    return request.param


def test_a_new_folder_gets_the_result_and_a_marker(tmp_path, swap):
    out = tmp_path / "res"
    with output_dir(out, command="run") as stage:
        _write(stage, {"a.json": "1", "sub/b.txt": "2"})
    assert _tree(out) == {"a.json": "1", "sub/b.txt": "2", MARKER: "<marker>"}
    m = read_marker(out)
    assert m["command"] == "run" and m["entries"] == ["a.json", "sub"] and m["version"]
    assert _leftovers(tmp_path) == []


def test_a_file_is_refused_and_kept(tmp_path, swap):
    f = tmp_path / "results"
    f.write_text("my data")
    with pytest.raises(ParameterError, match=r"^--out: got '.*results', expected a folder"):
        with output_dir(f, command="run", force=True) as stage:
            _write(stage, {"a": "1"})
    assert f.read_text() == "my data" and os.listdir(tmp_path) == ["results"]


def test_a_foreign_folder_is_refused_before_anything_is_written(tmp_path, swap):
    out = tmp_path / "mine"
    _write(out, {"thesis.tex": "x", "a.json": "user's"})
    ran = []
    with pytest.raises(ParameterError) as e:
        with output_dir(out, command="run"):
            ran.append(1)
    assert not ran
    msg = str(e.value)
    assert msg.startswith("--out: got ") and "mine" in msg and "--force" in msg and "\n" not in msg
    assert _tree(out) == {"thesis.tex": "x", "a.json": "user's"}
    assert _leftovers(tmp_path) == []


def test_force_replaces_only_flexjoints_entries(tmp_path, swap):
    out = tmp_path / "mine"
    _write(out, {"thesis.tex": "x", "a.json": "user's", "keep/me.txt": "y"})
    with output_dir(out, command="export", force=True) as stage:
        _write(stage, {"a.json": "new", "b.c": "new"})
    assert _tree(out) == {
        "thesis.tex": "x",
        "keep/me.txt": "y",
        "a.json": "new",
        "b.c": "new",
        MARKER: "<marker>",
    }
    # from now on the folder is flexjoint's (with the user's files in it): no --force needed
    with output_dir(out, command="export") as stage:
        _write(stage, {"b.c": "newer"})
    assert _tree(out) == {
        "thesis.tex": "x",
        "keep/me.txt": "y",
        "b.c": "newer",
        MARKER: "<marker>",
    }  # a.json was flexjoint's (its marker listed it) and is not in the new result
    assert _leftovers(tmp_path) == []


def test_own_folder_replaced_whole_and_user_files_added_later_kept(tmp_path, swap):
    out = tmp_path / "res"
    with output_dir(out, command="run") as stage:
        _write(stage, {"old.json": "1", "figs/f.png": "p"})
    ino = os.stat(out).st_ino
    with output_dir(out, command="run") as stage:
        _write(stage, {"new.json": "2"})
    assert _tree(out) == {"new.json": "2", MARKER: "<marker>"}
    assert os.stat(out).st_ino != ino  # swapped as a whole
    (out / "notes.txt").write_text("mine")
    with output_dir(out, command="run") as stage:
        _write(stage, {"new.json": "3", "figs/g.png": "q"})
    assert _tree(out) == {
        "new.json": "3",
        "figs/g.png": "q",
        "notes.txt": "mine",
        MARKER: "<marker>",
    }
    assert _leftovers(tmp_path) == []


def test_an_error_in_the_body_changes_nothing(tmp_path, swap):
    out = tmp_path / "res"
    with output_dir(out, command="run") as stage:
        _write(stage, {"a": "1"})
    before = _tree(out)
    with pytest.raises(RuntimeError):
        with output_dir(out, command="run") as stage:
            _write(stage, {"a": "2"})
            raise RuntimeError("simulation failed")
    assert _tree(out) == before and _leftovers(tmp_path) == []
    with pytest.raises(KeyboardInterrupt):
        with output_dir(tmp_path / "other", command="run") as stage:
            raise KeyboardInterrupt
    assert sorted(os.listdir(tmp_path)) == ["res"]


def test_the_working_directory_is_refused_and_with_force_kept(tmp_path, monkeypatch, swap):
    monkeypatch.chdir(tmp_path)
    _write(tmp_path, {"scenario.toml": "the user's scenario"})
    with pytest.raises(ParameterError, match="--force"):
        with output_dir(".", command="run"):
            pass
    with output_dir(".", command="run", force=True) as stage:
        _write(stage, {"report.html": "r"})
    assert _tree(tmp_path) == {
        "scenario.toml": "the user's scenario",
        "report.html": "r",
        MARKER: "<marker>",
    }
    assert os.getcwd() == str(tmp_path) and _leftovers(tmp_path) == []


def test_a_symlink_to_a_folder_is_followed_and_kept(tmp_path, swap):
    real = tmp_path / "real"
    real.mkdir()
    link = tmp_path / "link"
    link.symlink_to(real)
    for text in ("1", "2"):
        with output_dir(link, command="run") as stage:
            _write(stage, {"a": text})
    assert link.is_symlink() and _tree(real) == {"a": "2", MARKER: "<marker>"}
    assert sorted(os.listdir(tmp_path)) == ["link", "real"]


def test_an_empty_folder_is_used_in_place(tmp_path, swap):
    out = tmp_path / "empty"
    out.mkdir()
    ino = os.stat(out).st_ino
    with output_dir(out, command="run") as stage:
        _write(stage, {"a": "1"})
    assert os.stat(out).st_ino == ino and _tree(out) == {"a": "1", MARKER: "<marker>"}


@pytest.mark.parametrize(
    "marker",
    [
        "not json",
        json.dumps({"command": "run", "entries": ["../outside"]}),
        json.dumps({"command": "run", "entries": "thesis.tex"}),
        json.dumps(["run"]),
    ],
)
def test_a_marker_from_outside_is_not_trusted(tmp_path, marker):
    out = tmp_path / "mine"
    _write(out, {"thesis.tex": "x", MARKER: marker})
    assert read_marker(out) is None
    with pytest.raises(ParameterError, match="--force"):
        check_output_dir(out)
    assert (out / "thesis.tex").read_text() == "x"


def test_recover_puts_the_only_copy_back_under_the_name(tmp_path):
    """Killed between "out -> old" and "new -> out" of the two-rename fallback, or by
    flexjoint 0.1 between its two renames: the copy goes back, never deleted."""
    dead = _dead_pid()
    old = tmp_path / f".res.flexjoint-old-{dead}-abcd"
    _write(old, {"a": "old", MARKER: json.dumps({"command": "run", "entries": ["a"]})})
    partial = tmp_path / f".res.flexjoint-new-{dead}-beef"  # no marker: not complete
    _write(partial, {"a": "half"})
    recover(tmp_path / "res")
    assert _tree(tmp_path / "res") == {"a": "old", MARKER: "<marker>"}
    assert sorted(os.listdir(tmp_path)) == ["res"]
    # complete new copy (its marker is written last): rolled forward
    done = tmp_path / f".r2.flexjoint-new-{dead}-cafe"
    _write(done, {"a": "new", MARKER: json.dumps({"command": "run", "entries": ["a"]})})
    old2 = tmp_path / f".r2.flexjoint-old-{dead}-f00d"
    _write(old2, {"a": "old", MARKER: json.dumps({"command": "run", "entries": ["a"]})})
    recover(tmp_path / "r2")
    assert _tree(tmp_path / "r2")["a"] == "new" and sorted(os.listdir(tmp_path)) == ["r2", "res"]
    # flexjoint 0.1 moved the previous folder (or the user's file) aside: put it back
    legacy = tmp_path / f".r3.old-{dead}-0123abcd"
    legacy.write_text("the user's file")
    recover(tmp_path / "r3")
    assert (tmp_path / "r3").read_text() == "the user's file"


def test_a_live_writers_staging_is_left_alone(tmp_path):
    mine = tmp_path / f".res.flexjoint-new-{os.getpid()}-abcd"
    _write(mine, {"a": "being written"})
    recover(tmp_path / "res")
    assert mine.is_dir() and not (tmp_path / "res").exists()


def _dead_pid() -> int:
    import subprocess
    import sys

    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def test_a_parent_we_may_not_write_still_takes_a_result_into_its_own_folder(
    tmp_path, swap, monkeypatch
):
    out = tmp_path / "res"
    with output_dir(out, command="run") as stage:
        _write(stage, {"a": "1"})
    mkdir = os.mkdir

    def no_sibling(path, *a, **k):  # what a read-only parent does (also as root)
        if os.path.basename(path).startswith(".res.flexjoint-"):
            raise PermissionError(13, "Permission denied", path)
        return mkdir(path, *a, **k)

    monkeypatch.setattr(os, "mkdir", no_sibling)
    with output_dir(out, command="run") as stage:
        _write(stage, {"a": "2"})
    assert _tree(out) == {"a": "2", MARKER: "<marker>"} and _leftovers(tmp_path) == []


def test_a_journal_from_outside_deletes_nothing(tmp_path):
    out = tmp_path / "mine"
    _write(out, {"thesis.tex": "x", "a.txt": "y"})
    dead = _dead_pid()
    st = os.lstat(out / "a.txt")
    crafted = [
        {"stage": "../etc", "hold": ".flexjoint-old-1-ab", "entries": {}, "remove": {}},
        # no staging or holding folder: not a swap flexjoint was doing
        {
            "stage": f".flexjoint-new-{dead}-ab",
            "hold": f".flexjoint-old-{dead}-ab",
            "entries": {},
            "remove": {"thesis.tex": [st.st_dev, st.st_ino]},
        },
    ]
    for j in crafted:
        (out / ".flexjoint-journal").write_text(json.dumps(j))
        recover(out)
        assert (out / "thesis.tex").read_text() == "x" and (out / "a.txt").read_text() == "y"
    # with the folders, a removal still needs the very inode the journal recorded
    (out / f".flexjoint-new-{dead}-ab").mkdir()
    (out / f".flexjoint-old-{dead}-ab").mkdir()
    (out / ".flexjoint-journal").write_text(json.dumps(crafted[1]))
    recover(out)
    assert (out / "thesis.tex").read_text() == "x" and (out / "a.txt").read_text() == "y"
    assert sorted(os.listdir(out)) == ["a.txt", "thesis.tex"]
