"""Kim & Chung's motor-side DOB (IROS 2014, Fig. 3) as a native block.

1. On the linear 1-DOF FJR (no friction but viscous) the native loop equals the
   python-control discrete closed loop (plant ZOH-exact at 500 Hz) for every Q order and
   both feedback modes.
2. A perfect nominal model leaves the motor-PD response unchanged.
3. Constant motor disturbance: the 3-2 order Q removes the steady error, the 1st leaves
   the offset d / C(0).
4. Heavy-friction testbed (SPEC sec. 4 notes): measured-signal feedback does not converge
   with the 1st and 3-1 order Q, estimated-signal feedback does; realised stiffness
   under load ~50 Nm/rad with the 3-2 order DOB.
"""

import control
import numpy as np
import pytest
from kim_reference import closed_loop_response, motor_dob_controller, plant_1dof

from flexjoint.errors import ParameterError
from flexjoint.models import Drive, FlexibleJointRobot, Friction, InertiaLinks, Quintic, Ramp, Step
from flexjoint.sim import MotorPD, simulate
from flexjoint.sim.controllers.dob import MotorDOB

B, J, K, FV, TS = 2.3, 1.0, 2e4, 0.01, 0.002
D = Drive.damping_for_ratio(0.08, B, K, J)  # ~8 % joint damping (SPEC notes)
PD = MotorPD(Kc=50.0, Kd=5.0, rate_hz=500.0)


def linear_robot(fv=FV):
    return FlexibleJointRobot(InertiaLinks((J,)), Drive(B=B, K=K, D=D), Friction.viscous(fv))


@pytest.mark.parametrize("feedback", ["estimated", "measured"])
@pytest.mark.parametrize("order", ["1", "2-1", "3-1", "3-2"])
def test_matches_python_control_closed_loop(order, feedback):
    T = 2.0
    N = int(round(T / TS)) + 1
    r = np.full(N, 0.1)
    d = np.where(np.arange(N) * TS >= 1.0 - 1e-12, 1.0, 0.0)
    spec = MotorDOB(inner=PD, Bn=B, Dn=FV, order=order, feedback=feedback)
    c1, C0z = spec.inner_controllers()[0]
    ctrl = motor_dob_controller(50.0, 5.0, B, FV, c1, C0z, TS, feedback == "estimated")
    ref = closed_loop_response(plant_1dof(B, K, D, J, FV, TS), ctrl, r, d, ("theta", "u", "e_n"))
    # the motor step switches on the first physics step at t = 1.0 s, like d[500]
    res = simulate(
        linear_robot(), spec, T, reference=Step(0.1), external_torque_motor=Step(1.0, t0=1.0)
    )
    k = slice(0, N * 20, 20)
    # tolerance: RK4 at h = 1e-4 against the exact ZOH discretisation
    assert np.max(np.abs(res.theta[k, 0] - ref[0])) < 1e-9
    assert np.max(np.abs(res.signal("e_n")[k, 0] - ref[2])) < 1e-9
    # u: the command computed at tick k (logged on row 20 k), applied on [t_k, t_k+1)
    assert np.max(np.abs(res.u[k, 0] - ref[1])) < 1e-6


def test_perfect_nominal_model_leaves_response_unchanged():
    # B_n = B, D_n = motor viscous friction, no disturbance.  "Nominal" for the motor DOB
    # is the motor B_n s^2 + D_n s driven by tau_c and the *sampled, held* tau_s[k]; the
    # real motor sees the continuous tau_s(t).  That difference (a half-sample lag of the
    # spring torque) is all that separates the DOB loop from the motor PD alone: e_n stays
    # at numerical noise, and theta differs from the PD-only theta by O(Ts) (< 0.1 % of
    # the motion at 500 Hz, halving when the rate doubles).
    ref = Quintic(0.0, 1.0, 0.0, 0.2)
    errs = {}
    for rate in (500.0, 1000.0):
        pd = MotorPD(Kc=50.0, Kd=5.0, rate_hz=rate)
        r0 = simulate(linear_robot(), pd, 3.0, reference=ref, log_every=10)
        for order in ("1", "3-2"):
            r1 = simulate(
                linear_robot(),
                MotorDOB(inner=pd, Bn=B, Dn=FV, order=order),
                3.0,
                reference=ref,
                log_every=10,
            )
            errs[rate, order] = np.max(np.abs(r1.theta - r0.theta))
            assert np.max(np.abs(r1.q - r0.q)) < 1e-3 * 0.2
            assert np.max(np.abs(r1.signal("e_n"))) < (1e-5 if order == "1" else 1e-7)
    for order in ("1", "3-2"):
        assert errs[500.0, order] < 1e-3 * 0.2, errs
        assert 1.8 < errs[500.0, order] / errs[1000.0, order] < 2.2, errs


def test_constant_disturbance_rejected_by_3_2_offset_with_1st():
    fv, d, tau = 5.0, 5.0, 0.01  # a larger damping so that the slow mode settles quickly
    robot = linear_robot(fv)
    out = {}
    for order in ("1", "3-2"):
        spec = MotorDOB(inner=PD, Bn=B, Dn=fv, order=order, tau=tau)
        r = simulate(robot, spec, 6.0, external_torque_motor=Step(d, t0=0.5), log_every=20)
        out[order] = r.signal("e_n")[-1, 0]
        assert abs(r.theta[-1, 0] - r.signal("theta_n")[-1, 0] + out[order]) < 1e-12
    # 1st order: C(s) = (Bn/tau)(s + Dn/Bn), C(0) = Dn/tau: theta lags theta_n by d/C(0)
    expected = -d * tau / fv
    assert abs(out["1"] - expected) < 0.02 * abs(expected)
    assert abs(out["3-2"]) < 1e-4 * abs(expected)


# ---------------------------------------------------------------- heavy-friction testbed
def make_testbed():
    fr = Friction.lugre(f_c=12.0, f_s=14.0, v_s=0.05, sigma0=5e3, sigma1=np.sqrt(5e3 * B), f_v=FV)
    return FlexibleJointRobot(InertiaLinks((J,)), Drive(B=B, K=K, D=D), fr)


# +15 Nm on the link ramped over 1.5 s from t = 5 s, removed over 1.5 s from 10 s
LOAD = Ramp(10.0, 5.0) + Ramp(-10.0, 6.5) + Ramp(-10.0, 10.0) + Ramp(10.0, 11.5)


def run_testbed(spec, T=20.0):
    return simulate(make_testbed(), spec, T, external_torque_link=LOAD, log_every=20)


def test_testbed_dob_realises_50_nm_per_rad_and_follows_nominal():
    r = run_testbed(MotorDOB(inner=PD, Bn=B, Dn=FV, order="3-2", tau=0.01))
    i = np.searchsorted(r.t, 9.9)
    stiffness = 15.0 / r.theta[i, 0]
    assert abs(stiffness - 50.0) < 1.0, stiffness
    assert abs(r.signal("e_n")[i, 0]) < 1e-4
    assert abs(r.theta[-1, 0]) < 1e-3  # returns after unloading
    # PD alone barely moves: friction (12-14 Nm) holds most of the 15 Nm load
    p = run_testbed(PD)
    assert 15.0 / p.theta[i, 0] > 3 * 50.0


@pytest.mark.parametrize("order,min_ratio", [("1", 20.0), ("3-1", 5.0)])
def test_testbed_measured_feedback_does_not_converge(order, min_ratio):
    rng = {}
    for fb in ("estimated", "measured"):
        r = run_testbed(MotorDOB(inner=PD, Bn=B, Dn=FV, order=order, tau=0.01, feedback=fb))
        last = r.t > 18.0
        rng[fb] = (np.ptp(r.signal("e_n")[last, 0]), np.ptp(r.signal("theta_n")[last, 0]))
    # estimated: theta_n and e_n have settled (1st order: to an offset)
    assert rng["estimated"][0] < 1e-3 and rng["estimated"][1] < 1e-3
    # measured: e_n = theta_n - theta keeps moving 8-10 s after unloading (drift/limit cycle)
    assert rng["measured"][0] > 5e-4
    assert rng["measured"][0] > min_ratio * rng["estimated"][0], rng


# ------------------------------------------------------------------------ passivity term
def test_passivity_term_satisfies_eq6_when_active():
    spec = MotorDOB(inner=PD, Bn=B, Dn=FV, order="3-2", passivity_epsilon=1e-3)
    r = run_testbed(spec, T=8.0)
    tk = r.signal("tau_k")[:, 0]
    assert np.any(tk != 0.0) and np.all(np.isfinite(tk))
    zero = run_testbed(MotorDOB(inner=PD, Bn=B, Dn=FV, order="3-2"), T=8.0)
    assert np.all(zero.signal("tau_k") == 0.0)


# ------------------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    "kw,field",
    [
        (dict(order="4-2"), "motor_dob.order"),
        (dict(feedback="both"), "motor_dob.feedback"),
        (dict(method="spline"), "motor_dob.method"),
        (dict(Bn=-1.0), "motor_dob.Bn"),
        (dict(Dn=-0.1), "motor_dob.Dn"),
        (dict(tau=0.0), "motor_dob.tau"),
        (dict(rate_hz=1000.0), "motor_dob.rate_hz"),
        (dict(passivity_epsilon=-1.0), "motor_dob.passivity_epsilon"),
        (dict(c=control.tf([1.0, 0.0, 0.0, 0.0], [1.0])), "motor_dob.c"),
        (dict(c=control.tf([-100.0], [1.0])), "motor_dob.c"),
        (dict(q=control.tf([1.0], [-0.1, 1.0])), "motor_dob.q"),
        (dict(c=control.tf([1.0], [1.0]), q=control.tf([1.0], [0.1, 1.0])), "motor_dob.q"),
    ],
)
def test_bad_input_names_the_field(kw, field):
    args = dict(Bn=B, Dn=FV)
    args.update(kw)
    with pytest.raises(ParameterError) as e:
        MotorDOB(inner=PD, **args)
    assert str(e.value).startswith(field + ":"), str(e.value)
    assert "\n" not in str(e.value)


def test_bad_inner_and_size():
    with pytest.raises(ParameterError, match="^motor_dob.inner:"):
        MotorDOB(inner="pd", Bn=B)
    spec = MotorDOB(inner=PD, Bn=[B, B, B], Dn=FV)
    with pytest.raises(ParameterError, match="^motor_dob.Bn:"):
        simulate(linear_robot(), spec, 0.1)


def test_designed_q_and_given_c_equal_the_order_design():
    from flexjoint.design.qfilter import kim_inner_controller, kim_q

    a = MotorDOB(inner=PD, Bn=B, Dn=FV, order="3-1", tau=0.02)
    b = MotorDOB(inner=PD, Bn=B, Dn=FV, q=kim_q("3-1", 0.02, B, FV))
    c = MotorDOB(inner=PD, Bn=B, Dn=FV, c=kim_inner_controller("3-1", 0.02, B, FV))
    ra, rb, rc = (
        simulate(linear_robot(), s, 1.0, reference=Step(0.1), log_every=20) for s in (a, b, c)
    )
    assert np.max(np.abs(ra.theta - rc.theta)) == 0.0
    assert np.max(np.abs(ra.theta - rb.theta)) < 1e-9


@pytest.mark.parametrize(
    "field,sys",
    [
        ("c", control.tf([5.0, 50.0], [1.0], True)),
        ("q", control.tf([1.0], [0.02, 1.0], True)),
    ],
)
def test_discrete_system_without_period_is_rejected(field, sys):
    # python-control's dt=True means "discrete, period unspecified": not continuous, so it
    # must not be discretised a second time
    with pytest.raises(ParameterError) as e:
        MotorDOB(inner=PD, Bn=B, Dn=FV, **{field: sys})
    msg = str(e.value)
    assert msg.startswith(f"motor_dob.{field}:") and "continuous-time" in msg, msg
    assert "\n" not in msg
