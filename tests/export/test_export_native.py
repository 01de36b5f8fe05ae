"""``flexjoint export c`` of a scenario with a compiled controller never loads its shared
object (native code, run only with --allow-native by the commands that run one): the
other variant is exported, the compiled one refused in one line, and no marker appears."""

from __future__ import annotations

import pytest

from fj_native import PREFIX, marker, marker_library
from flexjoint.cli import main as cli_main

SCENARIO = f"""
name = "native-export"
title = "a compiled PD, then a motor PD"
duration = 0.5
[robot]
kind = "inertia"
J = [1.0]
[drive]
B = 2.3
K = 2e4
[[variants]]
name = "compiled"
[[variants.controllers]]
kind = "compiled"
library = "libmk.so"
prefix = "{PREFIX}"
[[variants]]
name = "pd"
[[variants.controllers]]
kind = "motor_pd"
"""


def test_export_c_never_loads_a_compiled_controller(tmp_path, capsys):
    so = marker_library(tmp_path)
    path = tmp_path / "s.toml"
    path.write_text(SCENARIO)

    assert cli_main(["export", "c", str(path), "--out", str(tmp_path / "a")]) == 0
    err = capsys.readouterr().err
    assert "variant pd" in err  # the first variant that can be generated
    assert (tmp_path / "a" / "native_export_pd.c").exists()
    assert (
        cli_main(["export", "c", str(path), "--variant", "pd", "--out", str(tmp_path / "b")]) == 0
    )
    capsys.readouterr()
    assert not marker(so).exists()

    code = cli_main(
        ["export", "c", str(path), "--variant", "compiled", "--out", str(tmp_path / "c")]
    )
    err = capsys.readouterr().err.strip()
    assert code == 2 and "\n" not in err and "Traceback" not in err, err
    assert err.startswith(
        "flexjoint export: error: native-export variant compiled: compiled: got 'a compiled "
        "block', expected one of the block kinds flexjoint generates C for (a compiled "
        "controller is C already; its library is not loaded)"
    ), err
    assert not (tmp_path / "c").exists()
    assert not marker(so).exists()


def test_recording_refuses_a_compiled_controller_not_opted_in(tmp_path):
    from flexjoint.errors import ParameterError
    from flexjoint.export.vectors import record
    from flexjoint.models import Drive, FlexibleJointRobot, InertiaLinks
    from flexjoint.sim import CompiledController, MotorPD

    so = marker_library(tmp_path)
    robot = FlexibleJointRobot(InertiaLinks((1.0,)), Drive(B=2.3, K=2e4))
    lazy = CompiledController(library=str(so), prefix=PREFIX)
    with pytest.raises(ParameterError, match=r"compiled\.library: .*allow_native=True"):
        record([lazy, MotorPD()], 1, robot, ticks=10)
    assert not marker(so).exists()
    rec = record(
        [CompiledController(library=str(so), prefix=PREFIX, allow_native=True)], 0, robot, ticks=10
    )
    assert rec.ticks == 10 and marker(so).exists()
