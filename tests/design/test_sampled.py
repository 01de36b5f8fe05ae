"""``flexjoint.design.sampled``: the sampled loop is the blocks' equations on the ZOH plant
(checked against a direct transcription of ``MotorDOB::step`` / ``ClassicDOB::step``), its
poles say what the simulation does, and the margins are python-control's."""

import control
import numpy as np
import pytest
from scipy.linalg import expm

from flexjoint.design import q_from_spec
from flexjoint.design.dob import discretize_dob, discretize_motor_dob
from flexjoint.design.qfilter import kim_inner_controller
from flexjoint.design.realization import to_discrete_ss
from flexjoint.design.sampled import (
    classic_dob_loop,
    interval_vertices,
    margins,
    motor_dob_loop,
    pd_loop,
)
from flexjoint.errors import ParameterError

MOTOR = control.tf([1.0], [2.3, 0.01, 0.0])
STICK = control.tf([0.095], [1.0, 0.0, -5.57])


def _zoh_physical(B, D, Ts):
    """ZOH of ``B w' = -D w + u``, ``th' = w`` in the state ``[th, w]`` (independent of
    the module: scipy's expm)."""
    M = np.zeros((3, 3))
    M[0, 1] = 1.0
    M[1, 1] = -D / B
    M[1, 2] = 1.0 / B
    E = expm(M * Ts)
    return E[:2, :2], E[:2, 2]


def _motor_filters(tau, Ts=0.002):
    return discretize_motor_dob(kim_inner_controller("3-2", tau, 2.3, 0.01), Ts)


def test_pd_loop_poles_are_the_state_feedback_of_the_zoh_plant():
    Ts, Kc, Kd = 0.002, 50.0, 5.0
    Ad, Bd = _zoh_physical(2.3, 0.01, Ts)
    expected = np.linalg.eigvals(Ad - np.outer(Bd, [Kc, Kd]))
    got = pd_loop(MOTOR, Kc, Kd, Ts).poles
    np.testing.assert_allclose(np.sort_complex(got), np.sort_complex(expected), atol=1e-10)


def _simulate_motor_dob(tau, steps, x0, Ts=0.002, Kc=50.0, Kd=5.0):
    """MotorDOB::step with MotorPD inside (estimated feedback), transcribed line by line,
    on the plant stepped by its exact ZOH; returns the commands."""
    c1, C0z = _motor_filters(tau, Ts)
    Ac, Bc, Cc, Dc = (np.atleast_2d(np.asarray(m, float)) for m in to_discrete_ss(C0z))
    Ad, Bd = _zoh_physical(2.3, 0.01, Ts)
    x = np.array(x0, float)  # the real motor [theta, dtheta]
    xn = x.copy()  # the nominal motor starts where the real one is
    xc = np.zeros(Ac.shape[0])
    out = []
    for _ in range(steps):
        th, dth = x
        tau_c = -Kc * xn[0] - Kd * xn[1]
        e, de = xn[0] - th, xn[1] - dth
        tau_a = float((Cc @ xc).ravel()[0] + Dc.ravel()[0] * e) + c1 * de
        xc = Ac @ xc + Bc.ravel() * e
        u = tau_c + tau_a
        xn = Ad @ xn + Bd * tau_c
        x = Ad @ x + Bd * u
        out.append(u)
    return np.array(out)


@pytest.mark.parametrize("tau", [0.01, 0.004])
def test_motor_dob_loop_runs_the_blocks_equations(tau):
    c1, C0z = _motor_filters(tau)
    loop = motor_dob_loop(MOTOR, 2.3, 0.01, c1, C0z, 50.0, 5.0, 0.002)
    expected = _simulate_motor_dob(tau, 400, [0.1, -0.2])
    # the same run from the loop's matrices: the plant's canonical state for [0.1, -0.2]
    A, B, C, _ = (
        np.asarray(m, float) for m in control.ssdata(control.tf2ss([1.0], [2.3, 0.01, 0.0]))
    )
    xp = np.linalg.solve(np.vstack([C, C @ A]), [0.1, -0.2])
    X = np.zeros(loop.F.shape[0])
    X[: len(xp)] = xp
    X[len(xp) : len(xp) + 2] = [0.1, -0.2]  # the nominal motor
    got = []
    Acl = loop.F + np.outer(loop.G, loop.H)
    for _ in range(400):
        got.append(loop.H @ X)
        X = Acl @ X
    np.testing.assert_allclose(got, expected, rtol=1e-7, atol=1e-9 * np.max(np.abs(expected)))


def test_the_open_loop_response_is_the_state_space_l():
    loop = motor_dob_loop(MOTOR, 2.3, 0.01, *_motor_filters(0.01), 50.0, 5.0, 0.002)
    w = np.logspace(0, 3, 50)
    z = np.exp(1j * w * 0.002)
    expected = [complex(loop.open_loop(zz)) for zz in z]
    np.testing.assert_allclose(loop.response(w), expected, rtol=1e-6)


def test_motor_dob_poles_say_what_the_simulation_does():
    # the shipped testbed's DOB diverges in the simulation at tau = 2.5 ms (Ts = 2 ms)
    assert motor_dob_loop(MOTOR, 2.3, 0.01, *_motor_filters(0.01), 50.0, 5.0, 0.002).stable
    bad = motor_dob_loop(MOTOR, 2.3, 0.01, *_motor_filters(0.0025), 50.0, 5.0, 0.002)
    assert not bad.stable and bad.radius > 1.5
    # broken at the PD's output instead: the same closed loop
    outer = motor_dob_loop(MOTOR, 2.3, 0.01, *_motor_filters(0.0025), 50.0, 5.0, 0.002, at="outer")
    np.testing.assert_allclose(np.sort_complex(outer.poles), np.sort_complex(bad.poles), atol=1e-9)


def _stick_filters(den=(1.0, 0.0, -5.57), Ts=0.01):
    d = discretize_dob(control.tf([0.095], list(den)), q_from_spec("Q20", 0.2), Ts, "zoh")
    return d.pn_inv_q, d.q


def test_classic_dob_loop_runs_the_blocks_equations():
    Ts, Kc, Kd = 0.01, 70.0, 10.0
    pq, qz = _stick_filters()
    loop = classic_dob_loop(STICK, pq, qz, Kc, Kd, Ts, velocity="difference")
    Ap, Bp, Cp, Dp = (np.atleast_2d(np.asarray(m, float)) for m in to_discrete_ss(pq))
    Aq, Bq, Cq, Dq = (np.atleast_2d(np.asarray(m, float)) for m in to_discrete_ss(qz))
    # the stick in physical coordinates [q, dq]: q'' = 5.57 q + 0.095 u
    M = np.zeros((3, 3))
    M[0, 1], M[1, 0], M[1, 2] = 1.0, 5.57, 0.095
    E = expm(M * Ts)
    Ad, Bd = E[:2, :2], E[:2, 2]
    x, xp, xq, yprev = np.array([0.05, 0.0]), np.zeros(Ap.shape[0]), np.zeros(Aq.shape[0]), 0.0
    expected = []
    for _ in range(300):
        y = x[0]
        dy = (y - yprev) / Ts
        v = -Kc * y - Kd * dy
        py = float((Cp @ xp).ravel()[0] + Dp.ravel()[0] * y)
        xp = Ap @ xp + Bp.ravel() * y
        dq = Dq.ravel()[0]
        u = (v - py + float((Cq @ xq).ravel()[0])) / (1.0 - dq)
        xq = Aq @ xq + Bq.ravel() * u
        x = Ad @ x + Bd * u
        yprev = y
        expected.append(u)
    A, B, C, _ = (
        np.asarray(m, float) for m in control.ssdata(control.tf2ss([0.095], [1.0, 0.0, -5.57]))
    )
    X = np.zeros(loop.F.shape[0])
    X[:2] = np.linalg.solve(np.vstack([C, C @ A]), [0.05, 0.0])
    got = []
    Acl = loop.F + np.outer(loop.G, loop.H)
    for _ in range(300):
        got.append(loop.H @ X)
        X = Acl @ X
    np.testing.assert_allclose(got, expected, rtol=1e-7, atol=1e-9 * np.max(np.abs(expected)))
    assert loop.stable


def test_an_unstable_nominal_plant_is_an_unstable_sampled_loop():
    # Pn = 0.095/(s^2 - 50): the PD 70/10 cannot hold it (0.095 * 70 < 50)
    Pn = control.tf([0.095], [1.0, 0.0, -50.0])
    pq, qz = _stick_filters((1.0, 0.0, -50.0))
    assert not classic_dob_loop(Pn, pq, qz, 70.0, 10.0, 0.01, velocity="difference").stable
    assert not pd_loop(Pn, 70.0, 10.0, 0.01).stable
    assert pd_loop(STICK, 70.0, 10.0, 0.01).stable


def test_interval_vertices_scale_each_nonzero_coefficient():
    v = interval_vertices([1.0], [2.3, 0.01, 0.0], (0.8, 1.2))
    assert len(v) == 4
    dens = sorted(tuple(np.round(sys.den[0][0], 12)) for _, sys in v)
    assert dens[0] == pytest.approx((1.84, 0.008, 0.0)) and dens[-1] == pytest.approx(
        (2.76, 0.012, 0.0)
    )
    assert interval_vertices([1.0], [1.0, 2.0], (1.0, 1.0)) == []
    with pytest.raises(ParameterError, match="^interval: got"):
        interval_vertices([1.0], [1.0, 2.0], (1.2, 0.8))


@pytest.mark.parametrize(
    "L",
    [
        control.tf([4.0], [1.0, 2.0, 1.0, 0.0]),
        control.tf([0.5], [1.0, 2.0, 1.0, 0.0]),
        control.tf([10.0, 1.0], [1.0, 1.0, 0.0, 0.0]),
    ],
)
def test_margins_are_python_controls(L):
    w = np.logspace(-2, 2, 4000)
    m = margins(w, L(1j * w))
    gm, pm, sm, wpc, wgc, _ = control.stability_margins(L)
    assert m["gm"] == pytest.approx(gm, rel=1e-4) if np.isfinite(gm) else m["gm"] == np.inf
    assert m["pm"] == pytest.approx(pm, abs=1e-3)
    assert m["w_gc"] == pytest.approx(wgc, rel=1e-4)
    assert m["sm"] == pytest.approx(sm, rel=1e-3)


def test_bad_loops_are_one_line_errors():
    with pytest.raises(ParameterError, match="^plant: got .*expected a strictly proper plant"):
        pd_loop(control.tf([1.0, 1.0], [1.0, 2.0]), 1.0, 1.0, 0.01)
    with pytest.raises(ParameterError, match="^velocity: got"):
        pd_loop(MOTOR, 1.0, 1.0, 0.01, velocity="guess")
    with pytest.raises(ParameterError, match="^Kc: got '1'"):
        pd_loop(MOTOR, "1", 1.0, 0.01)
    with pytest.raises(ParameterError, match="^at: got"):
        motor_dob_loop(MOTOR, 2.3, 0.01, *_motor_filters(0.01), 50.0, 5.0, 0.002, at="middle")
