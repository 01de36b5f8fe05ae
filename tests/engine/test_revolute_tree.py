"""flexjoint's revolute-tree dynamics (the default for URDF robots with revolute joints)
against Pinocchio on the 7-DOF Panda, and the backend option's errors."""

import numpy as np
import pytest

import flexjoint as fj
from flexjoint.errors import ParameterError
from flexjoint.models import Drive, FlexibleJointRobot, UrdfRobot

import dataclasses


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
        a_pin = pin.forward_dynamics(q, dq, tau)
        np.testing.assert_allclose(native.forward_dynamics(q, dq, tau), a_pin,
                                   rtol=1e-11, atol=1e-11 * np.abs(a_pin).max())
        t_pin = pin.inverse_dynamics(q, dq, ddq)
        np.testing.assert_allclose(native.inverse_dynamics(q, dq, ddq), t_pin,
                                   rtol=1e-11, atol=1e-11 * np.abs(t_pin).max())
        # and against the mass-matrix form  M ddq + C dq + g
        M, C, g = pin.mass_matrix(q), pin.coriolis_matrix(q, dq), pin.gravity(q)
        np.testing.assert_allclose(native.inverse_dynamics(q, dq, ddq), M @ ddq + C @ dq + g,
                                   rtol=1e-10, atol=1e-10)


def test_native_and_pinocchio_runs_agree():
    drives = Drive(B=0.5, K=3000.0, D=1.0)
    runs = []
    for dyn in ("native", "pinocchio"):
        links = dataclasses.replace(UrdfRobot.panda(), dynamics=dyn)
        runs.append(fj.simulate(FlexibleJointRobot(links, drives), [], 0.2, h=1e-4,
                                q0=[0.0, -0.5, 0.0, -2.0, 0.0, 1.5, 0.7]))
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
            np.testing.assert_allclose(native.computed_torque(q, dq, v, a, grav), want,
                                       rtol=1e-10, atol=1e-10 * np.abs(want).max())
            np.testing.assert_allclose(pin.computed_torque(q, dq, v, a, grav), want,
                                       rtol=1e-12, atol=1e-12 * np.abs(want).max())
        np.testing.assert_allclose(native.gravity(q), g, rtol=1e-11, atol=1e-11)
