"""Energy conservation of the passive 2-DOF planar FJR, and Pinocchio link dynamics
against the closed-form planar arm."""

import math

import numpy as np
import pytest

import flexjoint as fj
from flexjoint.models import Drive, FlexibleJointRobot, PlanarArm2, UrdfRobot

ARM = dict(m1=1.2, m2=0.8, l1=0.5, l2=0.4, lc1=0.22, lc2=0.17, I1=0.03, I2=0.015, g=9.81)


def closed_form(q, dq):
    """Mass matrix, Coriolis matrix (Christoffel) and gravity of the planar arm, written
    here from the textbook formulas (q1 from the horizontal x axis, gravity along -y)."""
    a = ARM
    c2, s2 = math.cos(q[1]), math.sin(q[1])
    M11 = (
        a["I1"]
        + a["I2"]
        + a["m1"] * a["lc1"] ** 2
        + a["m2"] * (a["l1"] ** 2 + a["lc2"] ** 2 + 2 * a["l1"] * a["lc2"] * c2)
    )
    M12 = a["I2"] + a["m2"] * (a["lc2"] ** 2 + a["l1"] * a["lc2"] * c2)
    M22 = a["I2"] + a["m2"] * a["lc2"] ** 2
    M = np.array([[M11, M12], [M12, M22]])
    hh = -a["m2"] * a["l1"] * a["lc2"] * s2
    C = np.array([[hh * dq[1], hh * (dq[0] + dq[1])], [-hh * dq[0], 0.0]])
    c1, c12 = math.cos(q[0]), math.cos(q[0] + q[1])
    g = a["g"] * np.array(
        [
            (a["m1"] * a["lc1"] + a["m2"] * a["l1"]) * c1 + a["m2"] * a["lc2"] * c12,
            a["m2"] * a["lc2"] * c12,
        ]
    )
    V = a["g"] * (
        (a["m1"] * a["lc1"] + a["m2"] * a["l1"]) * math.sin(q[0])
        + a["m2"] * a["lc2"] * math.sin(q[0] + q[1])
    )
    return M, C, g, V


def test_passive_planar_fjr_conserves_energy():
    drives = [Drive(B=0.4, K=800.0), Drive(B=0.2, K=500.0)]
    robot = FlexibleJointRobot(PlanarArm2(**ARM), drives)
    r = fj.simulate(robot, [], 10.0, h=1e-4, q0=[0.4, -0.7], theta0=[0.45, -0.6], log_every=10)
    B = np.array([0.4, 0.2])
    K = np.array([800.0, 500.0])
    E = np.empty(len(r))
    for k in range(len(r)):
        M, _, _, V = closed_form(r.q[k], r.dq[k])
        E[k] = (
            0.5 * r.dq[k] @ M @ r.dq[k]
            + V
            + 0.5 * np.sum(B * r.dtheta[k] ** 2)
            + 0.5 * np.sum(K * (r.theta[k] - r.q[k]) ** 2)
        )
    assert r.t[-1] == pytest.approx(10.0)
    assert np.ptp(r.q[:, 0]) > 0.5  # the arm really swings
    drift = np.abs(E - E[0]).max() / abs(E[0])
    assert drift < 1e-6, drift  # measured ~1e-9


URDF = """<?xml version="1.0"?>
<robot name="planar2">
  <link name="base"/>
  <link name="link1">
    <inertial><origin xyz="{lc1} 0 0"/><mass value="{m1}"/>
      <inertia ixx="{I1}" ixy="0" ixz="0" iyy="{I1}" iyz="0" izz="{I1}"/></inertial>
  </link>
  <link name="link2">
    <inertial><origin xyz="{lc2} 0 0"/><mass value="{m2}"/>
      <inertia ixx="{I2}" ixy="0" ixz="0" iyy="{I2}" iyz="0" izz="{I2}"/></inertial>
  </link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="link1"/>
    <origin xyz="0 0 0"/><axis xyz="0 0 1"/><limit lower="-10" upper="10" effort="100" velocity="100"/></joint>
  <joint name="j2" type="revolute"><parent link="link1"/><child link="link2"/>
    <origin xyz="{l1} 0 0"/><axis xyz="0 0 1"/><limit lower="-10" upper="10" effort="100" velocity="100"/></joint>
</robot>
"""


@pytest.fixture(scope="module")
def models(tmp_path_factory):
    path = tmp_path_factory.mktemp("urdf") / "planar2.urdf"
    path.write_text(URDF.format(**ARM))
    pin = UrdfRobot(
        str(path), ("j1", "j2"), gravity_vector=(0.0, -9.81, 0.0), dynamics="pinocchio"
    ).build()
    native = UrdfRobot(
        str(path), ("j1", "j2"), gravity_vector=(0.0, -9.81, 0.0), dynamics="native"
    ).build()
    cf = PlanarArm2(**ARM).build()
    return pin, native, cf


def test_pinocchio_equals_closed_form(models):
    """Both URDF backends (Pinocchio's ABA/RNEA and flexjoint's revolute tree) against
    the textbook formulas."""
    pin, native, cf = models
    rng = np.random.default_rng(1)
    for _ in range(20):
        q, dq, ddq = rng.uniform(-3, 3, 2), rng.uniform(-4, 4, 2), rng.uniform(-10, 10, 2)
        M, C, g, V = closed_form(q, dq)
        for lm in (pin, native, cf):
            np.testing.assert_allclose(lm.mass_matrix(q), M, rtol=1e-12, atol=1e-12)
            np.testing.assert_allclose(lm.coriolis_matrix(q, dq), C, rtol=1e-10, atol=1e-12)
            np.testing.assert_allclose(lm.gravity(q), g, rtol=1e-12, atol=1e-12)
            tau = M @ ddq + C @ dq + g
            np.testing.assert_allclose(lm.inverse_dynamics(q, dq, ddq), tau, rtol=1e-10, atol=1e-10)
            np.testing.assert_allclose(lm.forward_dynamics(q, dq, tau), ddq, rtol=1e-9, atol=1e-9)
        # potential energies agree up to a constant (Pinocchio's reference height)
    qa, qb = rng.uniform(-3, 3, 2), rng.uniform(-3, 3, 2)
    dV_pin = pin.potential_energy(qa) - pin.potential_energy(qb)
    dV_cf = closed_form(qa, dq)[3] - closed_form(qb, dq)[3]
    assert dV_pin == pytest.approx(dV_cf, rel=1e-10, abs=1e-12)


def test_pinocchio_fjr_run_equals_closed_form_run(models, tmp_path):
    path = tmp_path / "planar2.urdf"
    path.write_text(URDF.format(**ARM))
    drives = Drive(B=0.3, K=600.0, D=0.5)
    r_pin = fj.simulate(
        FlexibleJointRobot(UrdfRobot(str(path), ("j1", "j2"), (0.0, -9.81, 0.0)), drives),
        [],
        0.5,
        q0=[0.2, 0.3],
    )
    r_cf = fj.simulate(FlexibleJointRobot(PlanarArm2(**ARM), drives), [], 0.5, q0=[0.2, 0.3])
    np.testing.assert_allclose(r_pin.q, r_cf.q, atol=1e-9)
    np.testing.assert_allclose(r_pin.tau_s, r_cf.tau_s, atol=1e-6)
