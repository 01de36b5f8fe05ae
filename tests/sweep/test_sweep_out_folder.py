"""A sweep's results folder under the output-folder rule: a folder of this sweep is
resumed; a file, a non-empty folder of the user's and a folder another flexjoint command
wrote are refused with one line and left as they were (no run is started)."""

from __future__ import annotations

import os

import pytest

from flexjoint.cli import main
from flexjoint.sweep import SweepError, load_sweep
from flexjoint.sweep.store import RunStore

SWEEP = (
    'name = "tiny"\ntitle = "two taus"\nscenario = "kim2014-testbed"\nseed = 1\n'
    '[[vary]]\nfield = "variants.dob.controllers.0.tau"\ngrid = [0.01, 0.02]\n'
)


@pytest.fixture
def spec(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text(SWEEP)
    return load_sweep(str(p))


def test_a_sweeps_own_folder_is_reopened(tmp_path, spec):
    out = tmp_path / "sw"
    RunStore(out, spec).open()
    (out / "notes.txt").write_text("mine")
    RunStore(out, spec).open()  # resumed, not refused
    assert (out / "notes.txt").read_text() == "mine" and (out / "sweep.json").is_file()


@pytest.mark.parametrize("what", ["users-folder", "run-folder", "file"])
def test_other_folders_and_files_are_refused_and_kept(tmp_path, spec, what, capsys):
    out = tmp_path / "o"
    if what == "file":
        out.write_text("data")
    elif what == "users-folder":
        out.mkdir()
        (out / "thesis.tex").write_text("x")
    else:  # a folder `flexjoint identify plan` wrote: flexjoint's, but not a sweep's
        assert main(["identify", "plan", "prbs", "--duration", "1", "--out", str(out)]) == 0
    before = sorted(os.listdir(out)) if out.is_dir() else out.read_text()
    with pytest.raises(SweepError, match=r"^--out: got "):
        RunStore(out, spec).open()
    assert (sorted(os.listdir(out)) if out.is_dir() else out.read_text()) == before
    assert sorted(os.listdir(tmp_path)) == ["o", "s.toml"]
    capsys.readouterr()
    assert main(["sweep", str(tmp_path / "s.toml"), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--out" in err, err
