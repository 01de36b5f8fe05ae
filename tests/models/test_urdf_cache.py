"""A URDF robot is parsed once per content of its file (``UrdfRobot.build`` hands out
clones of the parsed model, ``available_joints`` keeps the joint names), and the Panda's
URDF path is looked up once: every run of a sweep builds the same robot several times."""

import shutil

import numpy as np
import pytest

import flexjoint.models.robots as robots
from flexjoint import _core
from flexjoint.errors import ParameterError
from flexjoint.models import UrdfRobot


@pytest.fixture
def counted(monkeypatch):
    """Counts the calls of the core's URDF parsers (the caches emptied first)."""
    robots._URDF_LINKS.clear()
    robots._URDF_JOINTS.clear()
    calls = {"make_urdf_link": 0, "urdf_joint_names": 0}
    for name in calls:
        real = getattr(_core, name)

        def wrapper(*args, _real=real, _name=name):
            calls[_name] += 1
            return _real(*args)

        monkeypatch.setattr(_core, name, wrapper)
    yield calls
    robots._URDF_LINKS.clear()
    robots._URDF_JOINTS.clear()


def _state(seed=4):
    rng = np.random.default_rng(seed)
    return rng.uniform(-2, 2, 7), rng.uniform(-3, 3, 7), rng.uniform(-30, 30, 7)


def test_building_the_same_robot_parses_its_urdf_once(counted):
    links = UrdfRobot.panda()
    a, b = links.build(), links.build()
    assert counted["make_urdf_link"] == 1
    assert a is not b  # each build its own native model (its own workspace)
    q, dq, tau = _state()
    # a clone computes exactly what a model parsed afresh computes
    fresh = _core.make_urdf_link(
        links.path, list(links.joints), np.asarray(links.gravity_vector), links.dynamics
    )
    want = np.asarray(fresh.forward_dynamics(q, dq, tau))
    assert np.array_equal(np.asarray(a.forward_dynamics(q, dq, tau)), want)
    assert np.array_equal(np.asarray(b.forward_dynamics(q, dq, tau)), want)
    # a different joint set, gravity or backend is another model
    UrdfRobot(links.path, links.joints[:3]).build()
    UrdfRobot(links.path, links.joints, (0.0, 0.0, -1.62)).build()
    UrdfRobot(links.path, links.joints, dynamics="pinocchio").build()
    assert counted["make_urdf_link"] == 1 + 1 + 3  # the cached one, `fresh`, three others


def test_an_edited_urdf_is_parsed_again(tmp_path, counted):
    src = UrdfRobot.panda()
    path = tmp_path / "panda.urdf"
    shutil.copy(src.path, path)
    robot = UrdfRobot(str(path), src.joints)
    q, dq, tau = _state(5)
    before = np.asarray(robot.build().forward_dynamics(q, dq, tau))
    assert np.array_equal(np.asarray(robot.build().forward_dynamics(q, dq, tau)), before)
    assert counted["make_urdf_link"] == 1
    text = path.read_text()  # a heavier third link: the same path, new content
    i = text.index('<link name="panda_link3"')
    j = text.index('<mass value="', i) + len('<mass value="')
    k = text.index('"', j)
    path.write_text(text[:j] + str(2 * float(text[j:k])) + text[k:])
    after = np.asarray(robot.build().forward_dynamics(q, dq, tau))
    assert counted["make_urdf_link"] == 2
    assert not np.array_equal(after, before)


def test_joint_names_of_a_file_are_read_once(tmp_path, counted):
    src = UrdfRobot.panda()
    UrdfRobot(src.path, src.joints)
    UrdfRobot(src.path, src.joints[:2])
    assert counted["urdf_joint_names"] == 1
    names = UrdfRobot.available_joints(src.path)
    names.append("not a joint")  # the caller's copy
    assert "not a joint" not in UrdfRobot.available_joints(src.path)
    path = tmp_path / "copy.urdf"
    shutil.copy(src.path, path)  # another file (meshes resolve relative to it)
    assert UrdfRobot.available_joints(str(path)) == UrdfRobot.available_joints(src.path)
    assert counted["urdf_joint_names"] == 2


def test_a_bad_urdf_is_refused_every_time(tmp_path, counted):
    path = tmp_path / "bad.urdf"
    path.write_text("<robot name='x'><link name='a'/>")
    for _ in range(2):
        with pytest.raises(ValueError, match="robot.urdf"):
            UrdfRobot.available_joints(str(path))
    assert counted["urdf_joint_names"] == 2  # failures are not kept


def test_panda_urdf_path_is_looked_up_once(monkeypatch):
    monkeypatch.setattr(robots, "_PANDA_URDF", None)
    calls = []
    real = robots._find_panda_urdf
    monkeypatch.setattr(robots, "_find_panda_urdf", lambda: calls.append(1) or real())
    p = robots.panda_urdf_path()
    assert robots.panda_urdf_path() == p and p.is_file()
    assert len(calls) == 1


def test_a_urdf_removed_after_the_description_is_refused_in_one_line(tmp_path, counted):
    src = UrdfRobot.panda()
    path = tmp_path / "panda.urdf"
    shutil.copy(src.path, path)
    robot = UrdfRobot(str(path), src.joints)
    path.unlink()
    with pytest.raises(
        ParameterError, match=r"robot\.urdf: got .*panda\.urdf', expected a readable"
    ):
        robot.build()


def test_a_missing_urdf_file_gives_one_error_not_a_wrapped_one(tmp_path):
    # the readable-file check names the field once; it is not re-wrapped as a parse error
    with pytest.raises(ParameterError) as e:
        UrdfRobot.available_joints(str(tmp_path / "gone.urdf"))
    msg = str(e.value)
    assert msg.count("robot.urdf") == 1 and "expected a readable URDF file" in msg
    assert "Pinocchio can parse" not in msg


def test_a_urdf_path_that_is_no_regular_file_is_refused_without_reading_it():
    # /dev/zero never ends: hashing it must not start
    with pytest.raises(ParameterError, match=r"robot\.urdf: got '/dev/zero', expected a regular"):
        UrdfRobot.available_joints("/dev/zero")
