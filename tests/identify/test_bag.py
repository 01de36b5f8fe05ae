"""ROS 2 bags read through rosbags (flexjoint.identify.bag); every bag here is written
by rosbags' own Writer, in both storage formats."""

import numpy as np
import pytest

from flexjoint.identify.bag import bag_joint_names, read_bag
from flexjoint.identify.data import DataError

pytest.importorskip("rosbags")
from fj_bags import NAMES, TS, write_bag  # noqa: E402
from fj_bags import js as _js  # noqa: E402
from rosbags.rosbag2 import StoragePlugin  # noqa: E402


def _stamps(n=400, seed=0):
    rng = np.random.default_rng(seed)
    return 100.0 + np.cumsum(rng.uniform(0.004, 0.006, n))


@pytest.mark.parametrize("plugin", [StoragePlugin.SQLITE3, StoragePlugin.MCAP])
def test_joint_state_columns(tmp_path, plugin):
    t = _stamps()
    msgs = [
        (tk, _js(tk, [0.1 * tk, np.sin(tk), 3.0], [1.0, np.cos(tk), 0.0], [0.5, 2 * tk, 1.0]))
        for tk in t
    ]
    bag = write_bag(tmp_path / "b", {"/joint_states": msgs}, plugin)
    log = read_bag(bag, "/joint_states", joint="j2")
    assert log.joint == "j2" and log.names == NAMES
    c = log.columns
    assert np.allclose(c["t"], t - t[0], atol=2e-9)  # header stamps, from 0
    assert np.allclose(c["theta"], np.sin(t)) and np.allclose(c["dtheta"], np.cos(t))
    assert np.allclose(c["u"], 2 * t)
    assert log.stamps["uneven"] and 0.0039 < log.stamps["min_step_s"] < 0.0042
    assert bag_joint_names(bag, "/joint_states") == NAMES
    assert read_bag(bag, "/joint_states", joint=0).columns["theta"][5] == pytest.approx(0.1 * t[5])


def test_joint_torque_from_another_topic(tmp_path):
    t = _stamps()
    t_jts = np.arange(t[0] - 0.01, t[-1] + 0.01, 0.001)
    main = [(tk, _js(tk, [0.0, tk, 0.0], eff=[0.0, 1.0, 0.0])) for tk in t]
    jts = [(tk, _js(tk, [0.0, 0.0, 0.0], eff=[0.0, 3.0 * tk, 0.0])) for tk in t_jts]
    bag = write_bag(tmp_path / "b", {"/joint_states": main, "/jts": jts})
    log = read_bag(bag, "/joint_states", joint="j2", columns={"tau_s": "/jts"})
    assert np.allclose(log.columns["tau_s"], 3.0 * t, rtol=1e-9)
    assert "dtheta" not in log.columns  # no velocities recorded


def _one_line(e, start):
    s = str(e.value)
    assert "\n" not in s and s.startswith(start), s


def test_bad_bags_are_one_line(tmp_path):
    t = _stamps(50)
    bag = write_bag(tmp_path / "b", {"/joint_states": [(tk, _js(tk, [0, 0, 0])) for tk in t]})
    with pytest.raises(DataError) as e:
        read_bag(bag, "/joint_state", joint="j1")
    _one_line(e, f"{bag}: topic: got '/joint_state', expected one of /joint_states")
    assert "did you mean '/joint_states'" in str(e.value)
    with pytest.raises(DataError) as e:
        read_bag(bag, "/joint_states", joint="j9")
    _one_line(e, f"{bag}: topic /joint_states: joint: got 'j9'")
    with pytest.raises(DataError) as e:
        read_bag(bag, "/joint_states")  # three joints: which?
    _one_line(e, f"{bag}: topic /joint_states: got 3 joints")
    with pytest.raises(DataError) as e:
        read_bag(tmp_path / "nothing", "/joint_states")
    _one_line(e, f"{tmp_path / 'nothing'}: got no such file")
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"\x00" * 100)
    with pytest.raises(DataError) as e:
        read_bag(junk, "/joint_states")
    _one_line(e, f"{junk}: got a file rosbags cannot read")
    with pytest.raises(DataError) as e:
        read_bag(bag, "/joint_states", joint="j1", columns={"q": "/x"})
    _one_line(e, f"{bag}: column: got 'q'")


def test_stamps_going_back_refused(tmp_path):
    t = list(_stamps(20))
    t[10] = t[8]  # received 10th (by its bag time), right after the 9th: the same stamp
    bag = write_bag(tmp_path / "b", {"/js": [(tk, _js(tk, [0, 0, 0])) for tk in t]})
    with pytest.raises(DataError) as e:
        read_bag(bag, "/js", joint="j1")
    _one_line(e, f"{bag}: topic /js, message 10: got header stamp")


def test_wrong_message_type_refused(tmp_path):
    F64 = TS.types["std_msgs/msg/Float64"]
    bag = write_bag(tmp_path / "b", {"/js": (F64.__msgtype__, [(1.0, F64(data=1.0))])})
    with pytest.raises(DataError) as e:
        read_bag(bag, "/js")
    _one_line(e, f"{bag}: topic /js: got messages of type std_msgs/msg/Float64")


def test_changing_joint_names_and_sizes_refused(tmp_path):
    t = _stamps(10)
    msgs = [(tk, _js(tk, [0, 0, 0])) for tk in t]
    msgs[4] = (t[4], _js(t[4], [0, 0], names=["j1", "j2"]))
    bag = write_bag(tmp_path / "b", {"/js": msgs})
    with pytest.raises(DataError) as e:
        read_bag(bag, "/js", joint="j1")
    _one_line(e, f"{bag}: topic /js, message 5: got joints")
    msgs = [(tk, _js(tk, [0, 0, 0], eff=[1.0, 2.0])) for tk in t]
    bag2 = write_bag(tmp_path / "b2", {"/js": msgs})
    with pytest.raises(DataError) as e:
        read_bag(bag2, "/js", joint="j1")
    _one_line(e, f"{bag2}: topic /js, message 1, effort: got 2 values")


def test_non_finite_position_named(tmp_path):
    t = _stamps(10)
    msgs = [(tk, _js(tk, [0, np.nan if k == 3 else 0.0, 0])) for k, tk in enumerate(t)]
    bag = write_bag(tmp_path / "b", {"/js": msgs})
    with pytest.raises(DataError) as e:
        read_bag(bag, "/js", joint="j2")
    _one_line(e, f"{bag}:/js, position of j2, message 4: got nan")
