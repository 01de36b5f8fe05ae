"""Classic DOB (Lee & Jung, Fig. 7) around an outer PD on a rigid plant.

The rigid plant is a flexible-joint robot with a very stiff, damped drive and a small
motor inertia (B = 0.01 kg m^2, K = 1e6 Nm/rad: joint mode ~1.6 kHz, 300 times the loop
bandwidth), y = the link angle q.
"""

import control
import numpy as np
import pytest

from flexjoint.design.qfilter import binomial_q
from flexjoint.design.realization import to_discrete_ss
from flexjoint.errors import ParameterError
from flexjoint.models import Drive, FlexibleJointRobot, InertiaLinks, InvertedStick, Sine, Step
from flexjoint.sim import MotorPD, simulate
from flexjoint.sim.controllers.dob import ClassicDOB

TS = 0.01
BM, KJ = 0.01, 1e6


def stiff_drive(J):
    return Drive(B=BM, K=KJ, D=Drive.damping_for_ratio(0.5, BM, KJ, J))


def reference_loop(Jt, Kp, Kd, pq, qz, r, d):
    """python-control: rigid plant 1/(Jt s^2) (ZOH) with u + d, outer PD on y, DOB with
    the algebraic loop through D_q solved exactly (as documented for the block)."""
    P = control.c2d(
        control.ss([[0, 1], [0, 0]], [[0, 0], [1 / Jt, 1 / Jt]], np.eye(2), np.zeros((2, 2))),
        TS,
        "zoh",
    )
    P = control.ss(P.A, P.B, P.C, P.D, TS, inputs=["u", "d"], outputs=["y", "dy"])
    Ap, Bp, Cp, Dp = (np.atleast_2d(m) for m in to_discrete_ss(pq))
    Aq, Bq, Cq, Dq = (np.atleast_2d(m) for m in to_discrete_ss(qz))
    dp, dq = float(Dp[0, 0]), float(Dq[0, 0])
    n_p, n_q = Ap.shape[0], Aq.shape[0]
    # u = g * (v - py + qx), v = -Kp (y - r) - Kd dy, py = Cp xp + dp y, qx = Cq xq
    g = 1.0 / (1.0 - dq)
    ux = g * np.hstack([-Cp.ravel(), Cq.ravel()])
    uw = g * np.array([-Kp - dp, -Kd, Kp])  # w = [y, dy, r]
    A = np.zeros((n_p + n_q, n_p + n_q))
    Bw = np.zeros((n_p + n_q, 3))
    A[:n_p, :n_p] = Ap
    Bw[:n_p, 0] = Bp.ravel()
    A[n_p:, n_p:] = Aq
    A[n_p:, :] += np.outer(Bq.ravel(), ux)
    Bw[n_p:, :] = np.outer(Bq.ravel(), uw)
    Kc = control.ss(
        A, Bw, ux.reshape(1, -1), uw.reshape(1, -1), TS, inputs=["y", "dy", "r"], outputs=["u"]
    )
    cl = control.interconnect([P, Kc], inplist=["r", "d"], outlist=["y", "u"])
    resp = control.forced_response(cl, np.arange(len(r)) * TS, np.vstack([r, d]))
    return resp.outputs


@pytest.mark.parametrize("method", ["zoh", "tustin"])
@pytest.mark.parametrize("mn", [(2, 0), (3, 1)])
def test_matches_python_control_closed_loop(method, mn):
    J, Kp, Kd = 10.5, 200.0, 40.0
    Jt = J + BM
    Pn = control.tf([1.0], [Jt, 0.0, 0.0])
    Q = binomial_q(mn[0], mn[1], 0.2)
    spec = ClassicDOB(outer=MotorPD(Kc=Kp, Kd=Kd, rate_hz=1 / TS), Pn=Pn, Q=Q, method=method)
    pq, qz = spec.filters
    T = 3.0
    N = int(round(T / TS)) + 1
    r = np.full(N, 0.1)
    d = np.where(np.arange(N) * TS >= 1.0 - 1e-12, 5.0, 0.0)
    ref = reference_loop(Jt, Kp, Kd, pq, qz, r, d)
    robot = FlexibleJointRobot(InertiaLinks((J,)), stiff_drive(J))
    res = simulate(robot, spec, T, reference=Step(0.1), external_torque_link=Step(5.0, t0=1.0))
    k = slice(0, N * 100, 100)
    # tolerance: the stiff joint against the rigid model; the PD reads the motor angle,
    # theta = q + tau_s / K, off by |u| / K ~ 1e-5 rad here
    assert np.max(np.abs(res.q[k, 0] - ref[0])) < 3e-5
    assert np.max(np.abs(res.u[k, 0] - ref[1])) < 1e-2  # Kp * 3e-5 + Kd * (rate error)
    # the DOB removes the constant disturbance: y returns to the reference
    assert abs(res.q[-1, 0] - 0.1) < 1e-3
    dh = res.signal("d_hat")[:, 0]
    assert abs(dh[-1] - 5.0) < 0.05  # d_hat -> the disturbance (u = v - d_hat)


def test_one_wheel_robot_rejects_sinusoidal_disturbance():
    # Lee & Jung: 10.5 q'' - 58.5 sin q = tau + d, Pn = 0.095/(s^2 - 5.57), Ts = 0.01,
    # d = 5 sin(pi t).  Their PD (Kp = 4, Kd = 0.4) cannot stabilise 10.5 s^2 - 58.5
    # (Kp < 58.5); a stabilising PD is used here.  At their tau = 0.2 the binomial Q
    # hardly acts at 0.5 Hz (|1 - Q20(j pi)| = 0.94), so tau = 0.05 (inside their bounds
    # 0.01 < tau < 1.13 s): |1 - Q20| = 0.31, |1 - Q31| = 0.07 at j pi.
    stick = InvertedStick.one_wheel()
    robot = FlexibleJointRobot(stick, stiff_drive(stick.inertia))
    pd = MotorPD(Kc=150.0, Kd=30.0, rate_hz=1 / TS)
    Pn = control.tf([0.095], [1.0, 0.0, -5.57])
    dist = Sine(5.0, 0.5)
    base = simulate(robot, pd, 10.0, external_torque_link=dist, log_every=100)
    w = base.t > 5.0
    rms_pd = np.sqrt(np.mean(base.q[w, 0] ** 2))
    ratio = {}
    for mn in ((2, 0), (3, 1)):
        spec = ClassicDOB(outer=pd, Pn=Pn, Q=binomial_q(mn[0], mn[1], 0.05))
        r = simulate(robot, spec, 10.0, external_torque_link=dist, log_every=100)
        ratio[mn] = np.sqrt(np.mean(r.q[w, 0] ** 2)) / rms_pd
        assert set(r.signals) >= {"0.classic_dob.d_hat", "0.classic_dob.v", "0.classic_dob.y"}
    assert ratio[2, 0] < 0.3 and ratio[3, 1] < 0.05, ratio


def test_given_discrete_filters_equal_designed_ones():
    Pn = control.tf([1.0], [10.51, 0.0, 0.0])
    a = ClassicDOB(outer=MotorPD(Kc=200.0, Kd=40.0, rate_hz=100.0), Pn=Pn, Q=binomial_q(2, 0, 0.2))
    pq, qz = a.filters
    b = ClassicDOB(outer=MotorPD(Kc=200.0, Kd=40.0, rate_hz=100.0), pn_inv_q_z=pq, q_z=qz)
    robot = FlexibleJointRobot(InertiaLinks((10.5,)), stiff_drive(10.5))
    ra = simulate(robot, a, 1.0, reference=Step(0.1), log_every=100)
    rb = simulate(robot, b, 1.0, reference=Step(0.1), log_every=100)
    assert np.array_equal(ra.q, rb.q)


PD100 = MotorPD(Kc=200.0, Kd=40.0, rate_hz=100.0)
PN = control.tf([1.0], [10.5, 0.0, 0.0])
Q20 = binomial_q(2, 0, 0.2)


@pytest.mark.parametrize(
    "kw,field",
    [
        (dict(Pn=PN, Q=control.tf([1.0], [0.2, 1.0])), "classic_dob."),  # improper Pn^-1 Q
        (dict(Pn=PN, Q=control.tf([1.0], [0.04, -0.4, 1.0])), "classic_dob."),  # unstable Q
        (dict(Pn=PN, Q=Q20, method="spline"), "classic_dob.method"),
        (dict(Pn=PN, Q=Q20, output="z"), "classic_dob.output"),
        (dict(Pn=PN, Q=Q20, rate_hz=200.0), "classic_dob.rate_hz"),
        (dict(Pn=None, Q=Q20), "classic_dob.Pn"),
        (dict(Pn=control.tf([1.0], [1.0, 0.0, 0.0], 0.01), Q=Q20), "classic_dob.Pn"),
        (
            dict(
                pn_inv_q_z=control.tf([1.0], [1.0, -0.5], 0.02),
                q_z=control.tf([0.5], [1.0, -0.5], 0.01),
            ),
            "classic_dob.pn_inv_q_z",
        ),
        (
            dict(
                pn_inv_q_z=control.tf([1.0], [1.0, -1.5], 0.01),
                q_z=control.tf([0.5], [1.0, -0.5], 0.01),
            ),
            "classic_dob.pn_inv_q_z",
        ),
        (dict(pn_inv_q_z=control.tf([1.0], [1.0, -0.5], 0.01)), "classic_dob.q_z"),
        (
            dict(
                pn_inv_q_z=control.tf([1.0], [1.0, -0.5], 0.01),
                q_z=control.tf([1.0, 0.0], [1.0, -0.5], 0.01),
            ),
            "classic_dob.q_z",
        ),  # D = 1
    ],
)
def test_bad_input_names_the_field(kw, field):
    with pytest.raises(ParameterError) as e:
        ClassicDOB(outer=PD100, **kw)
    msg = str(e.value)
    assert msg.startswith(field), msg
    assert "\n" not in msg


def test_continuous_input_with_unspecified_period_is_rejected():
    with pytest.raises(ParameterError) as e:
        ClassicDOB(outer=PD100, Pn=control.tf([1.0], [10.5, 0.0, 0.0], True), Q=Q20)
    msg = str(e.value)
    assert msg.startswith("classic_dob.Pn:") and "continuous-time" in msg, msg


@pytest.mark.parametrize("bad", ["pn_inv_q_z", "q_z"])
def test_direct_filter_with_unspecified_period_is_rejected(bad):
    kw = dict(
        pn_inv_q_z=control.tf([1.0], [1.0, -0.5], 0.01), q_z=control.tf([0.5], [1.0, -0.5], 0.01)
    )
    kw[bad] = control.tf(kw[bad].num[0][0], kw[bad].den[0][0], True)
    with pytest.raises(ParameterError) as e:
        ClassicDOB(outer=PD100, **kw)
    msg = str(e.value)
    assert msg.startswith(f"classic_dob.{bad}:"), msg
    assert "sample period" in msg and "dt = 0" not in msg, msg
    assert "\n" not in msg
