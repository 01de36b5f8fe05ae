"""Bad input: a block that cannot be generated, a filter that is not a discrete proper
one, an unknown precision, a bad prefix, an output folder that cannot be written.  Each is
one ParameterError/OSError naming the cause, and nothing is left in the output folder."""

from __future__ import annotations

import os

import control
import pytest

from flexjoint.errors import ParameterError
from flexjoint.export import export_c, export_filter
from flexjoint.export.c import write_files
from flexjoint.models import Drive, FlexibleJointRobot, InertiaLinks
from flexjoint.scenarios import build, load
from flexjoint.sim import OpenLoop, PythonController
from flexjoint.sim.blocks import MotorPD
from flexjoint.sim.controllers import CascadeOuter, GravityCompPD, MotorDOB

ROBOT = FlexibleJointRobot(InertiaLinks((1.0,)), Drive(B=2.3, K=2e4))


def _python():
    return PythonController(fn=lambda bus: None, rate_hz=500.0)


@pytest.mark.parametrize(
    ("controller", "name", "why"),
    [
        (_python(), "python", "Python callback"),
        (MotorDOB(inner=_python(), Bn=2.3), "python", "cannot be generated"),
        (CascadeOuter(), "cascade_outer", "M, C and g"),
        (OpenLoop(), "open_loop", "no arithmetic"),
        ([MotorPD(), MotorPD()], "controllers", "one controller block"),
    ],
)
def test_a_block_that_cannot_be_generated_is_named_with_the_reason(tmp_path, controller, name, why):
    out = tmp_path / "out"
    with pytest.raises(ParameterError) as e:
        export_c(controller, ROBOT, out)
    assert e.value.name == name and why in str(e.value)
    assert "\n" not in str(e.value)
    assert not out.exists() and os.listdir(tmp_path) == []


def test_gravity_of_a_urdf_robot_is_not_generated(tmp_path):
    panda = build.robot(load("letien-7dof"))
    with pytest.raises(ParameterError, match=r"gravity_comp_pd\.model: .*URDF robot"):
        export_c(GravityCompPD(), panda, tmp_path / "out")
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize(
    ("tf", "why"),
    [
        (control.tf([1.0], [0.1, 1.0]), "discrete filter (dt > 0)"),
        (control.tf([1.0, 2.0, 3.0], [1.0, -0.5], 0.01), "proper (causal)"),
        (control.tf([1.0], [1.0, -0.5], True), "sample period"),
        ("Q31", "control.TransferFunction"),
    ],
)
def test_a_filter_must_be_discrete_and_proper(tmp_path, tf, why):
    with pytest.raises(ParameterError) as e:
        export_filter(tf, "lp", tmp_path / "out")
    assert e.value.name == "lp" and why in str(e.value)
    assert os.listdir(tmp_path) == []


def test_unknown_precision_and_bad_prefix(tmp_path):
    with pytest.raises(ParameterError, match=r"^precision: got 'half', expected 'double' or"):
        export_c(MotorPD(), ROBOT, tmp_path / "a", precision="half")
    with pytest.raises(ParameterError, match=r"^precision: got"):
        export_filter(
            control.tf([1.0], [1.0, -0.5], 0.01), "lp", tmp_path / "b", precision="single"
        )
    for bad in ("9lives", "int", "a b", "x__y", "a" * 41, ""):
        with pytest.raises(ParameterError, match=r"^prefix: got .*C identifier"):
            export_c(MotorPD(), ROBOT, tmp_path / "c", prefix=bad)
    assert os.listdir(tmp_path) == []


def test_an_output_folder_that_cannot_be_written(tmp_path):
    a_file = tmp_path / "file.txt"
    a_file.write_text("keep")
    with pytest.raises(ParameterError, match=r"^out_dir: got .*file.txt'?, expected a folder"):
        export_c(MotorPD(), ROBOT, a_file)
    with pytest.raises(NotADirectoryError) as e:
        export_c(MotorPD(), ROBOT, a_file / "sub")
    assert e.value.filename == str(a_file)
    with pytest.raises(FileNotFoundError):
        export_c(MotorPD(), ROBOT, tmp_path / "no" / "such" / "dir")
    assert sorted(os.listdir(tmp_path)) == ["file.txt"] and a_file.read_text() == "keep"


def test_nothing_half_written_when_writing_fails(tmp_path):
    out = tmp_path / "out"
    with pytest.raises(FileNotFoundError):  # the second file cannot be created
        write_files({"a.h": "/* a */\n", "missing/b.c": "/* b */\n"}, out)
    assert os.listdir(tmp_path) == []  # no output folder, no temporary folder
    out.mkdir()
    (out / "a.h").write_text("old")  # not flexjoint's: replaced only with force=True
    with pytest.raises(ParameterError, match="^out_dir: .*--force"):
        write_files({"a.h": "/* new */\n", "b.c": "/* b */\n"}, out)
    with pytest.raises(FileNotFoundError):
        write_files({"a.h": "/* new */\n", "missing/b.c": "/* b */\n"}, out, force=True)
    assert os.listdir(tmp_path) == ["out"] and os.listdir(out) == ["a.h"]
    assert (out / "a.h").read_text() == "old"
    paths = write_files({"a.h": "/* new */\n", "b.c": "/* b */\n"}, out, force=True)
    assert sorted(p.name for p in paths) == ["a.h", "b.c"]
    assert (out / "a.h").read_text() == "/* new */\n" and os.listdir(tmp_path) == ["out"]
