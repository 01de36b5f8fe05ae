"""`flexjoint identify BAG --topic T --joint NAME --model friction`: a ROS 2 bag written
by rosbags' own Writer from the independent generator's logs (jittered stamps, a torque
offset, no plateaus) to a friction model, held-out logs choosing it."""

import json

import numpy as np
import pytest

pytest.importorskip("rosbags")
from fj_bags import joint_bag  # noqa: E402
from fj_motion_rig import Truth, generate  # noqa: E402

from flexjoint.cli import main  # noqa: E402

TRUTH = Truth()


@pytest.fixture(scope="module")
def bags(tmp_path_factory):
    d = tmp_path_factory.mktemp("bags")
    out = []
    for i, log in enumerate(generate([201, 202], duration=20.0)):
        idle = {"t": log["t"], "u": np.zeros_like(log["u"]), "theta": np.zeros_like(log["u"])}
        out.append(str(joint_bag(d / f"run{i}", [idle, log], ["base", "shoulder"])))
    return out


def test_bag_to_friction_model_with_held_out_choice(bags, capsys):
    args = ["identify", bags[0], "--topic", "/joint_states", "--joint", "shoulder"]
    args += ["--model", "friction", "--delay", "1", "--validate", bags[1], "--json"]
    assert main(args) == 0
    out = json.loads(capsys.readouterr().out)
    e = out["estimates"]
    assert e["f_c"] == pytest.approx(TRUTH.f_c, rel=0.05)
    assert e["f_v"] == pytest.approx(TRUTH.f_v, rel=0.05)
    assert abs(e["bias"] - TRUTH.bias) < 0.01
    assert out["info"]["choice"].startswith("smallest held-out RMS")
    assert out["info"]["stamps"]["uneven"] is True
    assert "[friction]" in out["toml"]


def test_text_output_prints_the_model_table(bags, capsys):
    args = ["identify", bags[0], "--topic", "/joint_states", "--joint", "shoulder"]
    assert main(args + ["--model", "friction", "--delay", "1", "--validate", bags[1]]) == 0
    text = capsys.readouterr().out
    assert "rms_in_sample" in text and "chosen by smallest held-out RMS" in text
    assert "  bias " in text


@pytest.mark.parametrize(
    "extra, start",
    [
        (["--joint", "wrist"], "flexjoint identify: error: "),
        (["--joint", "shoulder", "--column", "q=/x"], "flexjoint identify: error: --column: got"),
    ],
)
def test_bag_errors_are_one_line(bags, capsys, extra, start):
    args = ["identify", bags[0], "--topic", "/joint_states", "--model", "friction", *extra]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.startswith(start) and err.count("\n") == 1, err


def test_a_bag_needs_its_topic(bags, capsys):
    assert main(["identify", bags[0], "--joint", "shoulder", "--model", "friction"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("flexjoint identify: error: --topic: got None, expected the JointState")


def test_topic_on_a_csv_and_validate_on_motor_are_refused(tmp_path, capsys):
    p = tmp_path / "a.csv"
    rows = "\n".join(f"{k * 1e-3},0,0" for k in range(300))
    p.write_text("t,u,theta\n" + rows + "\n")
    assert main(["identify", str(p), "--topic", "/js", "--model", "friction"]) == 2
    assert "--topic: got '/js', expected a ROS 2 bag as FILE" in capsys.readouterr().err
    assert main(["identify", str(p), "--model", "motor", "--validate", str(p)]) == 2
    assert "--validate: got --model motor" in capsys.readouterr().err


def test_all_joints_of_a_bag_in_one_table(bags, capsys):
    args = ["identify", bags[0], "--topic", "/joint_states", "--joint", "all"]
    assert main(args + ["--model", "friction", "--delay", "1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) == {"base", "shoulder"}
    assert out["shoulder"]["estimates"]["f_c"] == pytest.approx(TRUTH.f_c, rel=0.05)
    assert out["base"]["estimates"]["f_c"] is None  # a joint that never moves: not determined
    assert main(args + ["--model", "friction", "--delay", "1"]) == 0
    text = capsys.readouterr().out
    assert "shoulder" in text.splitlines()[-1] and "f_c" in text.splitlines()[1]


def test_read_all_joints_in_one_pass(bags):
    from flexjoint.identify.bag import read_bag_joints

    logs = read_bag_joints(bags[0], "/joint_states")
    assert [g.joint for g in logs] == ["base", "shoulder"]
    assert np.all(logs[0].columns["theta"] == 0.0) and np.ptp(logs[1].columns["theta"]) > 1.0
