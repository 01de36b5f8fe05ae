"""A sweep whose override adds a compiled controller to a shipped scenario loads its
shared object (native code) only with --allow-native / allow_native=True: without it the
sweep is refused before any run, in one line naming the library and the flag, and the
library's constructor never runs; with it the run loads and runs the controller."""

from __future__ import annotations

import pytest

from fj_native import PREFIX, marker, marker_library
from flexjoint.cli import main as cli_main
from flexjoint.scenarios import ScenarioError
from flexjoint.sweep import load_sweep, run_sweep


def _sweep_file(tmp_path, so) -> str:
    path = tmp_path / "native.toml"
    path.write_text(
        f"""
name = "native-override"
scenario = "letien-step"
[overrides]
"variants.0.controllers" = [{{ kind = "compiled", library = "{so}", prefix = "{PREFIX}" }}]
"""
    )
    return str(path)


def test_a_sweep_override_cannot_add_a_compiled_controller_without_the_flag(tmp_path, capsys):
    so = marker_library(tmp_path / "lib")
    sweep = _sweep_file(tmp_path, so)
    out = tmp_path / "out"
    with pytest.raises(
        ScenarioError,
        match=r"variants\.0\.controllers\.0\.library: got '.*libmk\.so', expected an explicit "
        r"opt-in .*--allow-native",
    ):
        run_sweep(load_sweep(sweep), str(out), workers=1, progress=False, figures=False)
    assert not out.exists()
    code = cli_main(
        ["sweep", sweep, "--out", str(out), "--workers", "1", "--quiet", "--no-figures"]
    )
    err = capsys.readouterr().err.strip()
    assert code == 2 and "\n" not in err and "Traceback" not in err, err
    assert err.startswith("flexjoint sweep: error: ") and "--allow-native" in err, err
    assert str(so) in err
    assert not marker(so).exists() and not out.exists()


def test_with_the_flag_the_sweep_runs_the_compiled_controller(tmp_path, capsys):
    so = marker_library(tmp_path / "lib")
    out = tmp_path / "out"
    code = cli_main(
        [
            "sweep",
            _sweep_file(tmp_path, so),
            "--out",
            str(out),
            "--workers",
            "1",
            "--quiet",
            "--no-figures",
            "--allow-native",
            "--json",
        ]
    )
    captured = capsys.readouterr()
    assert code == 0, captured.err
    assert '"ok": 1' in captured.out and '"failed": 0' in captured.out, captured.out
    assert marker(so).exists()  # loaded by the worker that ran it


def test_reproduce_run_needs_the_flag_too(tmp_path):
    from flexjoint.sweep import reproduce_run

    so = marker_library(tmp_path / "lib")
    spec = load_sweep(_sweep_file(tmp_path, so))
    with pytest.raises(ScenarioError, match=r"controllers\.0\.library: .*--allow-native"):
        reproduce_run(spec, 0)
    assert not marker(so).exists()
    rec = reproduce_run(spec, 0, allow_native=True)  # in this process
    assert rec["status"] == "ok" and marker(so).exists()
