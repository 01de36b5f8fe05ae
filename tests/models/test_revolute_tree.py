"""flexjoint's revolute-tree dynamics (the default for URDF robots with revolute joints)
against Pinocchio on the 7-DOF Panda, and the backend option's errors."""

import dataclasses

import numpy as np
import pytest

import flexjoint as fj
from flexjoint.errors import ParameterError
from flexjoint.models import Drive, FlexibleJointRobot, UrdfRobot


def assert_close(got, want, tol):
    """Equal to ``tol`` relative, per entry and against the largest entry of ``want``."""
    np.testing.assert_allclose(got, want, rtol=tol, atol=tol * np.abs(want).max())


@pytest.fixture(scope="module")
def panda():
    links = UrdfRobot.panda()
    assert links.dynamics == "auto"
    native = links.build()
    pin = dataclasses.replace(links, dynamics="pinocchio").build()
    return native, pin


def test_native_dynamics_equal_pinocchio_on_panda(panda):
    native, pin = panda
    rng = np.random.default_rng(3)
    for _ in range(100):
        q, dq = rng.uniform(-2.5, 2.5, 7), rng.uniform(-3, 3, 7)
        tau, ddq = rng.uniform(-40, 40, 7), rng.uniform(-20, 20, 7)
        assert_close(native.forward_dynamics(q, dq, tau), pin.forward_dynamics(q, dq, tau), 1e-11)
        assert_close(native.inverse_dynamics(q, dq, ddq), pin.inverse_dynamics(q, dq, ddq), 1e-11)
        # and against the mass-matrix form  M ddq + C dq + g
        M, C, g = pin.mass_matrix(q), pin.coriolis_matrix(q, dq), pin.gravity(q)
        np.testing.assert_allclose(
            native.inverse_dynamics(q, dq, ddq), M @ ddq + C @ dq + g, rtol=1e-10, atol=1e-10
        )


def test_native_and_pinocchio_runs_agree():
    drives = Drive(B=0.5, K=3000.0, D=1.0)
    runs = []
    for dyn in ("native", "pinocchio"):
        links = dataclasses.replace(UrdfRobot.panda(), dynamics=dyn)
        runs.append(
            fj.simulate(
                FlexibleJointRobot(links, drives),
                [],
                0.2,
                h=1e-4,
                q0=[0.0, -0.5, 0.0, -2.0, 0.0, 1.5, 0.7],
            )
        )
    assert np.ptp(runs[0].q, axis=0).max() > 1e-3  # the unpowered arm sags and swings
    np.testing.assert_allclose(runs[0].q, runs[1].q, atol=1e-10)


PRISMATIC = """<?xml version="1.0"?>
<robot name="slider">
  <link name="base"/>
  <link name="cart"><inertial><origin xyz="0 0 0"/><mass value="2.0"/>
    <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <joint name="slide" type="prismatic"><parent link="base"/><child link="cart"/>
    <origin xyz="0 0 0"/><axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="100" velocity="1"/></joint>
</robot>
"""


def test_non_revolute_joint_falls_back_or_errors(tmp_path):
    path = tmp_path / "slider.urdf"
    path.write_text(PRISMATIC)
    auto = UrdfRobot(str(path), ("slide",)).build()  # Pinocchio behind the scenes
    assert auto.forward_dynamics(np.zeros(1), np.zeros(1), np.array([4.0]))[0] == pytest.approx(2.0)
    with pytest.raises(ParameterError, match="robot.dynamics"):
        UrdfRobot(str(path), ("slide",), dynamics="native").build()


def test_unknown_dynamics_backend():
    with pytest.raises(ParameterError, match=r"robot.dynamics.*'fast'.*'auto'"):
        UrdfRobot(UrdfRobot.panda().path, UrdfRobot.panda().joints, dynamics="fast")


def test_native_computed_torque_equals_matrix_form(panda):
    """M a + C(q,dq) v (+ g) by the Slotine-Li recursion against Pinocchio's M, C, g."""
    native, pin = panda
    rng = np.random.default_rng(5)
    for _ in range(100):
        q, dq = rng.uniform(-2.5, 2.5, 7), rng.uniform(-3, 3, 7)
        v, a = rng.uniform(-3, 3, 7), rng.uniform(-20, 20, 7)
        M, C, g = pin.mass_matrix(q), pin.coriolis_matrix(q, dq), pin.gravity(q)
        for grav in (True, False):
            want = M @ a + C @ v + (g if grav else 0.0)
            assert_close(native.computed_torque(q, dq, v, a, grav), want, 1e-10)
            assert_close(pin.computed_torque(q, dq, v, a, grav), want, 1e-12)
        np.testing.assert_allclose(native.gravity(q), g, rtol=1e-11, atol=1e-11)


BRANCHED = """<?xml version="1.0"?>
<robot name="branched">
  <link name="base"/>
  {links}
  <joint name="ja" type="revolute"><parent link="base"/><child link="a"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/><axis xyz="0 0 1"/>{lim}</joint>
  <joint name="jb" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="0.1 0 0.2" rpy="0.3 -0.2 0.5"/><axis xyz="0 1 0"/>{lim}</joint>
  <joint name="je" type="revolute"><parent link="b"/><child link="e"/>
    <origin xyz="0 0.25 0" rpy="0 0.4 0"/><axis xyz="1 0 0"/>{lim}</joint>
  <joint name="jc" type="revolute"><parent link="a"/><child link="c"/>
    <origin xyz="-0.1 0.05 0.2" rpy="-0.6 0 0.1"/><axis xyz="1 1 0"/>{lim}</joint>
  <joint name="jd" type="revolute"><parent link="c"/><child link="d"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/><axis xyz="0 0 -1"/>{lim}</joint>
</robot>
"""
LINK = """<link name="{n}"><inertial><origin xyz="{c}" rpy="0.2 0.1 -0.3"/><mass value="{m}"/>
  <inertia ixx="{i}" ixy="0.001" ixz="-0.002" iyy="{j}" iyz="0.0005" izz="{k}"/></inertial></link>"""


def test_branched_tree_with_mixed_axes_equals_pinocchio(tmp_path):
    """Two branches off one body, joint axes along x, y, z, -z and an unaligned axis,
    rotated joint origins and inertias: the tree must still equal Pinocchio."""
    links = "\n".join(
        LINK.format(n=n, c=c, m=m, i=0.02 + 0.01 * k, j=0.03, k=0.025)
        for k, (n, c, m) in enumerate(
            [
                ("a", "0.01 0.02 0.1", 3.0),
                ("b", "0.05 0.1 0", 1.5),
                ("e", "0 0.1 0.02", 0.7),
                ("c", "0 -0.02 0.15", 1.2),
                ("d", "0.03 0 0.1", 0.9),
            ]
        )
    )
    lim = '<limit lower="-3" upper="3" effort="100" velocity="10"/>'
    path = tmp_path / "branched.urdf"
    path.write_text(BRANCHED.format(links=links, lim=lim))
    joints = ("ja", "jb", "je", "jc", "jd")
    native = UrdfRobot(str(path), joints, dynamics="native").build()
    pin = UrdfRobot(str(path), joints, dynamics="pinocchio").build()
    rng = np.random.default_rng(11)
    for _ in range(50):
        q, dq, v = rng.uniform(-2, 2, 5), rng.uniform(-3, 3, 5), rng.uniform(-3, 3, 5)
        tau, a = rng.uniform(-10, 10, 5), rng.uniform(-10, 10, 5)
        for got, want in (
            (native.forward_dynamics(q, dq, tau), pin.forward_dynamics(q, dq, tau)),
            (native.inverse_dynamics(q, dq, a), pin.inverse_dynamics(q, dq, a)),
            (native.computed_torque(q, dq, v, a), pin.computed_torque(q, dq, v, a)),
            (native.gravity(q), pin.gravity(q)),
        ):
            assert_close(got, want, 1e-10)


MASSLESS = """<?xml version="1.0"?>
<robot name="m">
  <link name="base"/>
  <link name="a"><inertial><origin xyz="0.1 0 0"/><mass value="1.0"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="tool"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="a"/><child link="tool"/><origin xyz="0.2 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
</robot>
"""


@pytest.mark.parametrize("dynamics", ["auto", "pinocchio"])
def test_joint_moving_no_mass_is_refused_by_name(tmp_path, dynamics):
    path = tmp_path / "massless.urdf"
    path.write_text(MASSLESS)
    with pytest.raises(
        ParameterError, match=r"robot.joints: got 'j2', expected .*'j2' moves no mass"
    ):
        UrdfRobot(str(path), ("j1", "j2"), dynamics=dynamics).build()
    # the massive joint alone (j2 locked) is fine
    one = UrdfRobot(str(path), ("j1",), dynamics=dynamics).build()
    assert one.forward_dynamics(np.zeros(1), np.zeros(1), np.ones(1))[0] > 0
