"""Motor-side controllers of Kim & Chung: PD + gravity compensation (eq. 43) and inertia
reshaping (eq. 42), against python-control closed loops, on the 2-DOF planar arm, the
heavy-friction testbed, and deterministically on the 7-DOF Panda (every block of this
family)."""

import numpy as np
import pytest
from kim_reference import closed_loop_response, pd_controller, plant_1dof

from flexjoint.errors import ParameterError
from flexjoint.models import (
    Drive,
    FlexibleJointRobot,
    Friction,
    InertiaLinks,
    PlanarArm2,
    Quintic,
    Ramp,
    Step,
    UrdfRobot,
)
from flexjoint.sim import MotorPD, simulate
from flexjoint.sim.controllers.dob import ClassicDOB, MotorDOB
from flexjoint.sim.controllers.motor import GravityCompPD, InertiaReshaping

B, J, K, FV, TS = 2.3, 1.0, 2e4, 0.01, 0.002
D = Drive.damping_for_ratio(0.08, B, K, J)
PD = MotorPD(Kc=50.0, Kd=5.0, rate_hz=500.0)


def linear_robot():
    return FlexibleJointRobot(InertiaLinks((J,)), Drive(B=B, K=K, D=D), Friction.viscous(FV))


@pytest.mark.parametrize(
    "spec,r_factor",
    [
        (GravityCompPD(Kc=50.0, Kd=5.0), 1.0),  # no gravity: the motor PD
        (InertiaReshaping(inner=PD, B_theta=B / 4), 4.0),
        (InertiaReshaping(inner=GravityCompPD(Kc=50.0, Kd=5.0), B_theta=B / 2), 2.0),
    ],
)
def test_matches_python_control_closed_loop(spec, r_factor):
    T = 2.0
    N = int(round(T / TS)) + 1
    r = np.full(N, 0.1)
    d = np.where(np.arange(N) * TS >= 1.0 - 1e-12, 2.0, 0.0)
    ref = closed_loop_response(
        plant_1dof(B, K, D, J, FV, TS), pd_controller(50.0, 5.0, TS, r_factor), r, d
    )
    res = simulate(
        linear_robot(), spec, T, reference=Step(0.1), external_torque_motor=Step(2.0, t0=1.0)
    )
    k = slice(0, N * 20, 20)
    assert np.max(np.abs(res.theta[k, 0] - ref[0])) < 1e-9
    assert np.max(np.abs(res.u[k, 0] - ref[1])) < 1e-6


def test_inertia_reshaping_logs_tau_c_and_r():
    res = simulate(
        linear_robot(),
        InertiaReshaping(inner=PD, B_theta=B / 4),
        0.5,
        reference=Step(0.1),
        log_every=20,
    )
    assert np.all(res.signal("r") == 4.0)
    tau_c = res.signal("tau_c")[:, 0]
    # with log_every = 20 = the block period, row i holds the tick's tau_s and command
    assert np.max(np.abs(res.u[:, 0] - (4.0 * tau_c - 3.0 * res.tau_s[:, 0]))) < 1e-9
    assert "0.inertia_reshaping.motor_pd.e_theta" in res.signals


def test_testbed_inertia_reshaping_realises_about_60():
    fr = Friction.lugre(f_c=12.0, f_s=14.0, v_s=0.05, sigma0=5e3, sigma1=np.sqrt(5e3 * B), f_v=FV)
    robot = FlexibleJointRobot(InertiaLinks((J,)), Drive(B=B, K=K, D=D), fr)
    load = Ramp(10.0, 5.0) + Ramp(-10.0, 6.5)  # +15 Nm on the link, ramped over 1.5 s
    r = simulate(
        robot,
        InertiaReshaping(inner=PD, B_theta=B / 4),
        10.0,
        external_torque_link=load,
        log_every=20,
    )
    stiffness = 15.0 / r.theta[np.searchsorted(r.t, 9.9), 0]
    # friction / r = 12 / 4 Nm still opposes the load: K_real = 15 / ((15 - 3) / 50) = 62.5
    # while sliding; Kim & Chung report ~60, an independent prototype 59.
    assert 55.0 < stiffness < 66.0, stiffness


def test_gravity_comp_pd_planar_arm_converges_to_qd():
    arm = PlanarArm2()
    drive = Drive(B=0.5, K=2000.0, D=Drive.damping_for_ratio(0.1, 0.5, 2000.0, 0.1))
    robot = FlexibleJointRobot(arm, drive, Friction.viscous(0.5))
    qd = np.array([0.2, 0.0])
    r = simulate(
        robot,
        GravityCompPD(Kc=100.0, Kd=10.0),
        6.0,
        reference=[Step(0.2), Step(0.0)],
        q0=[0.0, 0.0],
        log_every=50,
    )
    assert np.max(np.abs(r.q[-1] - qd)) < 1e-5
    theta_d = qd + arm.gravity(qd) / 2000.0
    assert np.allclose(r.signal("theta_d")[-1], theta_d, rtol=0, atol=1e-12)
    assert np.allclose(r.signal("g_d")[-1], arm.gravity(qd), rtol=0, atol=1e-12)
    assert np.max(np.abs(r.theta[-1] - theta_d)) < 1e-5


def test_gravity_comp_pd_wrong_model_leaves_error():
    robot = FlexibleJointRobot(PlanarArm2(), Drive(B=0.5, K=2000.0, D=10.0), Friction.viscous(0.5))
    wrong = GravityCompPD(Kc=100.0, Kd=10.0, model=PlanarArm2(m2=0.5))
    r = simulate(robot, wrong, 6.0, reference=[Step(0.2), Step(0.0)], log_every=50)
    assert np.max(np.abs(r.q[-1] - [0.2, 0.0])) > 1e-3


# ------------------------------------------------------------------ 7-DOF Panda, all blocks
def panda_specs():
    import control as ct

    gc = GravityCompPD(Kc=200.0, Kd=20.0, rate_hz=1000.0)
    pn = ct.tf([1.0], [1.0, 0.0, 0.0])
    return {
        "gravity_comp_pd": gc,
        "inertia_reshaping": InertiaReshaping(inner=gc, B_theta=0.25),
        "motor_dob_estimated": MotorDOB(inner=gc, Bn=0.5, Dn=2.0, order="3-2", tau=0.01),
        "motor_dob_measured": MotorDOB(
            inner=gc, Bn=0.5, Dn=2.0, order="3-1", tau=0.01, feedback="measured"
        ),
        "classic_dob": ClassicDOB(
            outer=gc, Pn=pn, Q=ct.tf([1.0], [0.01**2, 2 * 0.01, 1.0]), output="theta"
        ),
    }


@pytest.mark.parametrize("key", list(panda_specs()))
def test_panda_runs_deterministically(key):
    links = UrdfRobot.panda()
    drive = Drive(B=0.5, K=5000.0, D=20.0)
    robot = FlexibleJointRobot(
        links, drive, Friction.lugre(f_c=1.0, sigma0=500.0, sigma1=5.0, f_v=2.0)
    )
    spec = panda_specs()[key]
    ref = [Quintic(0.0, 1.0, 0.0, 0.2 * (-1) ** j) for j in range(7)]
    a = simulate(robot, spec, 1.0, reference=ref, log_every=50)
    b = simulate(robot, spec, 1.0, reference=ref, log_every=50)
    assert np.all(np.isfinite(a.q)) and np.all(np.isfinite(a.u))
    assert np.array_equal(a.q, b.q) and np.array_equal(a.u, b.u)
    for name in a.signals:
        assert np.array_equal(a.signals[name], b.signals[name])
    assert np.max(np.abs(a.q[-1] - 0.2 * (-1) ** np.arange(7))) < 0.2


# ---------------------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    "make,field",
    [
        (lambda: GravityCompPD(Kc=-1.0, Kd=5.0), "gravity_comp_pd.Kc"),
        (lambda: GravityCompPD(Kc=50.0, Kd=[5.0, -1.0]), "gravity_comp_pd.Kd"),
        (lambda: GravityCompPD(Kc=50.0, Kd=5.0, rate_hz=0.0), "gravity_comp_pd.rate_hz"),
        (lambda: GravityCompPD(Kc=50.0, Kd=5.0, model="arm"), "gravity_comp_pd.model"),
        (lambda: InertiaReshaping(inner=PD, B_theta=0.0), "inertia_reshaping.B_theta"),
        (lambda: InertiaReshaping(inner=PD, B_theta=-1.0), "inertia_reshaping.B_theta"),
        (lambda: InertiaReshaping(inner=PD), "inertia_reshaping.B_theta"),
        (lambda: InertiaReshaping(inner=PD, B_theta=1.0, B=-2.0), "inertia_reshaping.B"),
        (
            lambda: InertiaReshaping(inner=PD, B_theta=1.0, rate_hz=1000.0),
            "inertia_reshaping.rate_hz",
        ),
        (lambda: InertiaReshaping(inner="pd", B_theta=1.0), "inertia_reshaping.inner"),
    ],
)
def test_bad_input_names_the_field(make, field):
    with pytest.raises(ParameterError) as e:
        make()
    assert str(e.value).startswith(field + ":"), str(e.value)
    assert "\n" not in str(e.value)


def test_bad_sizes_at_build():
    robot = linear_robot()
    with pytest.raises(ParameterError, match="^gravity_comp_pd.Kc:"):
        simulate(robot, GravityCompPD(Kc=[1.0, 2.0], Kd=5.0), 0.1)
    with pytest.raises(ParameterError, match="^gravity_comp_pd.model:"):
        simulate(robot, GravityCompPD(Kc=50.0, Kd=5.0, model=PlanarArm2()), 0.1)
    with pytest.raises(ParameterError, match="^inertia_reshaping.B_theta:"):
        simulate(robot, InertiaReshaping(inner=PD, B_theta=[1.0, 1.0]), 0.1)


def test_rate_is_inherited():
    assert InertiaReshaping(inner=MotorPD(rate_hz=1000.0), B_theta=1.0).rate_hz == 1000.0
    assert (
        InertiaReshaping(inner=MotorPD(rate_hz=1000.0), B_theta=1.0, rate_hz=1000.0).rate_hz
        == 1000.0
    )
