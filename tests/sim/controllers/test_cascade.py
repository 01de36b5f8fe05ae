"""Le-Tien & Albu-Schaeffer controllers on the native engine: python-control reference
of the linear joint, integrators, the paper's claims, the 7-DOF Panda, bad input."""

from dataclasses import replace

import control
import numpy as np
import pytest

from flexjoint.errors import ParameterError
from flexjoint.models import (
    Constant,
    Drive,
    FlexibleJointRobot,
    Friction,
    InertiaLinks,
    Quintic,
    Step,
)
from flexjoint.sim.controllers.cascade import (
    CascadeInner,
    CascadeOuter,
    FrictionObserver,
    LuGreCompensation,
    MotorPID,
    StateFeedback,
    letien_controller,
)
from flexjoint.sim.simulate import simulate

J, K, M = 0.6322, 7743.0, 0.3405  # Table I
H12 = 1.0 / 12000.0
PAPER_POLES = dict(p=2.0, w1=95.0, xi1=0.76, w2=180.0, xi2=0.61)  # Table III, joint 1


def linear_joint():
    return FlexibleJointRobot(InertiaLinks((M,)), Drive(J, K))


def _testbed():
    return FlexibleJointRobot(InertiaLinks((M,)), Drive(J, K), Friction.letien(1))


# ---- python-control reference of the linear joint ------------------------------------


def reference_system(blocks):
    """Continuous closed loop in X = (xi, theta, dtheta, q, dq) for q_d = 0, written from
    the control laws with ideal derivatives (no sampling, no filters)."""
    outer, inner = blocks
    Kq, Lam = float(np.ravel(outer.Kq)[0]), float(np.ravel(outer.Lambda)[0])
    I = np.eye(5)
    xi, th, dth, q, dq = I
    ddq = K * (th - q) / M  # link: M q'' = tau_s
    dddq = K * (dth - dq) / M
    tau_s, dtau_s = K * (th - q), K * (dth - dq)
    if outer.setpoint:
        tau_d = dtau_d = ddtau_d = np.zeros(5)
    else:  # tau_d = M ddq_r + Kq s, e_q = -q
        tau_d = -M * Lam * dq - Kq * (dq + Lam * q)
        dtau_d = -M * Lam * ddq - Kq * (ddq + Lam * dq)
        ddtau_d = -M * Lam * dddq - Kq * (dddq + Lam * ddq)
    th_d, dth_d, ddth_d = tau_d / K, dtau_d / K, ddtau_d / K
    e, de = th_d - th, dth_d - dth
    g = lambda name: float(np.ravel(getattr(inner, name))[0])  # noqa: E731
    if isinstance(inner, MotorPID):
        u = tau_d + g("KP") * e + g("KI") * xi + g("KD") * de
    elif isinstance(inner, StateFeedback):
        u = tau_d + g("KP") * e - g("KD") * dth + g("KT") * (tau_d - tau_s) - g("KS") * dtau_s
    else:
        u = (
            J * ddth_d
            + tau_d
            + g("KP") * e
            + g("KD") * de
            + g("KT") * (tau_d - tau_s)
            + g("KS") * (dtau_d - dtau_s)
            + (g("KI") * xi if inner.integrators else 0)
        )
    A = np.vstack([e, dth, (u - tau_s) / J, dq, ddq])
    return control.ss(A, np.zeros((5, 1)), np.eye(5), np.zeros((5, 1)))


@pytest.mark.parametrize("number", [1, 2, 3, 4])
def test_linear_joint_matches_python_control(number):
    robot = linear_joint()
    blocks = letien_controller(
        number, robot, poles=PAPER_POLES, Lambda=2.0, friction_compensation=False
    )
    x0 = 0.02
    r = simulate(robot, blocks, 1.0, h=H12, q0=[x0], log_every=12)
    sys = reference_system(blocks)
    ref = control.initial_response(sys, T=r.t, X0=[0, x0, 0, x0, 0])
    th_ref, q_ref = ref.outputs[1], ref.outputs[3]
    assert np.max(np.abs(r.theta[:, 0] - th_ref)) < 0.02 * x0
    assert np.max(np.abs(r.q[:, 0] - q_ref)) < 0.02 * x0
    assert abs(q_ref[-1]) < 0.5 * x0 or number == 2  # the reference itself moves


def test_integrators_remove_steady_error_under_constant_load():
    robot = linear_joint()
    load = {0: Constant(4.0)}  # motor-side constant torque (friction-like)
    errs = {}
    for number in (3, 4):
        r = simulate(
            robot,
            letien_controller(number, robot, friction_compensation=False),
            2.0,
            h=H12,
            external_torque_motor=load,
            log_every=12,
        )
        errs[number] = abs(r.q[-1, 0])
    assert errs[3] > 1e-4  # ~ load / K_P
    assert errs[4] < 1e-3 * errs[3]


# ---- the paper's claims on the joint-1 testbed ------------------------------------------


def coarse_lugre():
    """'Coarse' friction model of the compensation: Coulomb, static and viscous levels
    30 % too low (bristle parameters and load dependence exact)."""
    f = Friction.letien(1)
    return replace(f, f_c=0.7 * f.f_c, f_s=0.7 * f.f_s, f_v=0.7 * f.f_v)


def test_letien_ptp_controller5_best_controller4_steady_error():
    robot = _testbed()
    stats = {}
    for number in (3, 4, 5):
        blocks = letien_controller(
            number, robot, friction_model=coarse_lugre(), poles=PAPER_POLES, Lambda=2.0
        )
        r = simulate(robot, blocks, 1.5, h=H12, reference=Quintic(0.0, 1.0, 0.0, 0.5), log_every=12)
        e = np.abs(r.q_d[:, 0] - r.theta[:, 0])
        after = r.t >= 1.0
        stats[number] = (e[after].mean(), e[-1])
    # (5) has the smallest error after the move and at the end; (4) keeps an error
    assert stats[5][1] < stats[4][1] < stats[3][1]
    assert stats[5][0] < stats[4][0] < stats[3][0]
    assert stats[4][1] > 5 * stats[5][1]
    assert stats[5][1] < 5e-6


def torque_oscillation(r, t0=0.0, t1=0.5, window_s=0.01):
    """RMS of tau_s minus its moving average over `window_s` on [t0, t1] [Nm]: the
    oscillatory part of the link torque (the joint mode is at ~30 Hz)."""
    dt = r.t[1] - r.t[0]
    w = max(1, int(round(window_s / dt)))
    tau = r.tau_s[:, 0]
    smooth = np.convolve(tau, np.ones(w) / w, mode="same")
    sel = (r.t >= t0 + window_s) & (r.t <= t1)
    return float(np.sqrt(np.mean((tau - smooth)[sel] ** 2)))


def test_letien_step_pid_oscillates_more_than_cascade():
    robot = _testbed()
    osc = {}
    for number in (1, 2, 4):
        blocks = letien_controller(
            number, robot, poles=PAPER_POLES, Lambda=2.0, friction_compensation=False
        )
        r = simulate(robot, blocks, 0.6, h=H12, reference=Step(np.deg2rad(2.0)), log_every=3)
        # after the first 50 ms (the step's own transient): measured 0.30 / 0.043 / 0.015 Nm
        osc[number] = torque_oscillation(r, t0=0.05)
    assert osc[1] > 5.0 * osc[4]
    assert osc[1] > 5.0 * osc[2]


# ---- 7-DOF Panda -----------------------------------------------------------------------


@pytest.fixture(scope="module")
def panda():
    from flexjoint.models.presets import panda_fjr

    return panda_fjr()


def panda_coarse(robot):
    return [replace(f, f_c=0.7 * f.f_c, f_s=0.7 * f.f_s, f_v=0.7 * f.f_v) for f in robot.friction]


PANDA_SIGNS = (1, 1, -1, -1, 1, 1, 1)


def panda_run(robot, number, duration=1.0, amp=0.3, q0=None, **kw):
    """Quintic of amp [rad] on every joint in 0.8 s from q0 (default the Franka ready pose),
    theta0 at the static deflection; Kq = "auto" (Lyapunov-minimal outer gains)."""
    from flexjoint.models.presets import PANDA_READY

    q0 = np.array(PANDA_READY if q0 is None else q0, dtype=float)
    K = np.array([d.K for d in robot.drives])
    ref = [Quintic(0.0, 0.8, q0[i], q0[i] + amp * s) for i, s in enumerate(PANDA_SIGNS)]
    blocks = letien_controller(number, robot, friction_model=panda_coarse(robot), Kq="auto", **kw)
    return simulate(
        robot,
        blocks,
        duration,
        h=H12,
        reference=ref,
        q0=q0,
        theta0=q0 + robot.links.gravity(q0) / K,
        log_every=12,
    )


@pytest.mark.parametrize("number", [1, 2, 3, 4, 5])
def test_panda_runs_deterministically(panda, number):
    runs = [panda_run(panda, number) for _ in range(2)]
    for r in runs:
        assert np.all(np.isfinite(r.q)) and np.all(np.isfinite(r.u))
    np.testing.assert_array_equal(runs[0].q, runs[1].q)
    np.testing.assert_array_equal(runs[0].u, runs[1].u)
    # no actuator saturation, and at the goal (2 mrad; the set-point controller 2 lags more)
    tau_max = np.array([d.tau_max for d in panda.drives])
    assert np.all(np.abs(runs[0].u) < tau_max)
    assert np.max(np.abs(runs[0].q_d[-1] - runs[0].q[-1])) < (3e-2 if number == 2 else 2e-3)


def saturated_fraction(robot, r):
    """Fraction of logged samples in which some joint's command is at its limit."""
    tau_max = np.array([d.tau_max for d in robot.drives])
    return float(np.mean(np.any(np.abs(r.u) >= 0.999 * tau_max, axis=1)))


def test_panda_cascade_through_collinear_q2_zero(panda):
    """Start at q2 = 0 (joints 1 and 3 collinear: their anti-phase mode has ~0.04 kg m^2 of
    link inertia, 157 Hz).  With dtau_d from the model (default) controllers 3-5 do not
    saturate and track as well as from the ready pose (measured: saturated 0 %, RMS
    |q_d - q| (3) 2.6e-4, (4) 1.0e-4, (5) 3.0e-5 rad, peak |u|/tau_max 0.29 for (4)).
    The old filtered differences of tau_d at 1 kHz saturate here (measured 9.9 % for (4))."""
    from flexjoint.models.presets import PANDA_READY

    q0 = np.array(PANDA_READY)
    q0[1] = 0.0
    limits = {3: 5e-4, 4: 2e-4, 5: 6e-5}
    for number, lim in limits.items():
        r = panda_run(panda, number, duration=1.2, q0=q0)
        assert saturated_fraction(panda, r) < 0.01
        assert float(np.sqrt(np.mean((r.q_d - r.q) ** 2))) < lim
    old = panda_run(panda, 4, duration=1.2, q0=q0, derivatives="difference")
    assert saturated_fraction(panda, old) > 0.05


def panda_oscillation(r, window_s=0.01):
    """Per joint: RMS of tau_s minus its `window_s` moving average [Nm] (the link-side
    oscillation), over the whole run minus one window at either end."""
    dt = r.t[1] - r.t[0]
    w = max(1, int(round(window_s / dt)))
    kern = np.ones(w) / w
    osc = np.array(
        [
            r.tau_s[:, j] - np.convolve(r.tau_s[:, j], kern, mode="same")
            for j in range(r.tau_s.shape[1])
        ]
    ).T
    sel = (r.t >= window_s) & (r.t <= r.t[-1] - window_s)
    return np.sqrt(np.mean(osc[sel] ** 2, axis=0))


def test_panda_letien_7dof_claims(panda):
    """SPEC letien-7dof on the Panda preset (measured: RMS |q_d - q| over all joints
    (1) 4.7e-4, (4) 1.0e-4, (5) 3.0e-5 rad; tau_s oscillation, max over joints: (1) 0.0172,
    (4) 0.0168 Nm -- on this smooth move the 10 ms residual is mostly the trajectory's own
    curvature, so "far less oscillation" is NOT reproduced here, only "not more")."""
    res = {n: panda_run(panda, n, duration=1.2) for n in (1, 4, 5)}
    rms = {n: float(np.sqrt(np.mean((r.q_d - r.q) ** 2))) for n, r in res.items()}
    osc = {n: panda_oscillation(r) for n, r in res.items()}
    assert rms[4] < 5e-3
    assert rms[4] <= 1.5 * rms[1]  # (4) matches (here: beats) the PID's accuracy
    assert rms[5] < 0.5 * rms[4]  # (5) the friction observer strongly reduces errors
    assert np.max(osc[4]) <= np.max(osc[1])  # (4) no more link oscillation than the PID


# ---- logging and bad input -----------------------------------------------------------------


def test_logged_signals():
    robot = _testbed()
    r = simulate(
        robot, letien_controller(5, robot), 0.2, h=H12, reference=Quintic(0.0, 0.2, 0.0, 0.1)
    )
    for name in (
        "0.cascade_outer.tau_d",
        "0.cascade_outer.theta_d",
        "1.cascade_inner.xi",
        "1.cascade_inner.tau_f_hat",
        "1.cascade_inner.e_theta",
        "1.cascade_inner.e_tau",
    ):
        assert name in r.signals and r.signals[name].shape == r.q.shape
    # the observer's estimate follows the plant friction
    fhat, tf = r.signal("tau_f_hat")[:, 0], r.tau_f[:, 0]
    assert np.max(np.abs(fhat[-200:] - tf[-200:])) < 0.2 * np.max(np.abs(tf))


def test_bad_input():
    robot = _testbed()
    with pytest.raises(ParameterError, match="cascade_inner.KP"):
        simulate(robot, [CascadeInner(KP=[1.0, 2.0])], 0.01, h=H12)
    with pytest.raises(ParameterError, match="cascade_inner.KD"):
        simulate(robot, [CascadeInner(KD=-1.0)], 0.01, h=H12)
    with pytest.raises(ParameterError, match="cascade_outer.Kq"):
        simulate(robot, [CascadeOuter(Kq=0.0), CascadeInner()], 0.01, h=H12)
    with pytest.raises(ParameterError, match="cascade_inner.rate_hz"):
        CascadeInner(rate_hz=2500.0, outer_rate_hz=1000.0)
    with pytest.raises(ParameterError, match=r"^letien\.inner_rate_hz: got 1000\.0, expected an"):
        letien_controller(4, robot, outer_rate_hz=3000.0, inner_rate_hz=1000.0)
    with pytest.raises(ParameterError, match=r"^letien\.outer_rate_hz: .* dividing the inner"):
        letien_controller(4, robot, outer_rate_hz=1000.0, inner_rate_hz=2500.0)
    with pytest.raises(ParameterError, match=r"^letien\.number: got 6, expected"):
        letien_controller(6, robot)
    with pytest.raises(ParameterError, match=r"^letien\.gains: .*\(18\)"):
        letien_controller(4, robot, Lambda=2.0, poles=dict(PAPER_POLES, p=40.0))
    with pytest.raises(ParameterError, match="cascade_inner.friction"):
        CascadeInner(friction="lugre")
    with pytest.raises(ParameterError, match="lugre_compensation.friction"):
        LuGreCompensation(friction=[1, 2])
    with pytest.raises(ParameterError, match="friction_observer.bandwidth_hz"):
        FrictionObserver(bandwidth_hz=-1.0)
    with pytest.raises(ParameterError, match="cascade_outer.diff_cutoff_hz"):
        CascadeOuter(diff_cutoff_hz=600.0)
    with pytest.raises(ParameterError, match="cascade_outer.derivatives"):
        CascadeOuter(derivatives="analytic")
    with pytest.raises(ParameterError, match="motor_pid.KP"):
        simulate(robot, [MotorPID(KP=-5.0)], 0.01, h=H12)


@pytest.mark.parametrize("cls", [MotorPID, CascadeInner, StateFeedback])
def test_motor_level_blocks_share_one_build_and_one_set_of_gain_checks(cls):
    """MotorPID and CascadeInner (and StateFeedback) are one base's: the same build()
    hands the lowered gains and options to the native block of the kind, and every
    gain of the table of signs is a lowered gain whose negative value is refused by
    name."""
    from flexjoint.sim.controllers.cascade import _MotorLevelBlock

    assert issubclass(cls, _MotorLevelBlock)
    assert cls.build is _MotorLevelBlock.build
    robot = _testbed()
    spec = cls(KI=1.0)
    assert type(spec.build(robot)).__name__ == cls._NATIVE
    params = spec.lower(robot).params
    for key, _unit in cls._GAIN_UNITS:
        assert key in params
        with pytest.raises(ParameterError, match=rf"^{cls().name}\.{key}: got -1\.0"):
            cls(**{key: -1.0})


# ---- one API: LetienController (letien_controller is its shorthand) -----------------------


@pytest.mark.parametrize(
    "kw",
    [
        {"number": 0},
        {"number": 4, "inner_rate_hz": 500.0},
        {"number": 4, "outer_rate_hz": 700.0},
        {"number": 4, "Kq": "minimal"},
        {"number": 4, "Lambda": -1.0},
        {"number": 4, "diff_cutoff_hz": -1.0},
        {"number": 4, "observer_bandwidth_hz": 0.0},
        {"number": 4, "poles": {"p": 1.0}},
        {"number": 4, "poles": [dict(PAPER_POLES, xi1=-0.5)]},
        {"number": 4, "lugre_scale_params": ("f_c",)},
    ],
)
def test_one_set_of_checks(kw):
    """The shorthand, the class and a scenario table refuse alike, in the same words."""
    from flexjoint.sim.blocks import from_table
    from flexjoint.sim.controllers import LetienController

    with pytest.raises(ParameterError) as by_class:
        LetienController(**kw)
    kw = dict(kw)
    number = kw.pop("number")
    with pytest.raises(ParameterError) as by_function:
        letien_controller(number, _testbed(), **kw)
    assert str(by_function.value) == str(by_class.value)
    assert str(by_class.value).startswith("letien.")
    with pytest.raises(ParameterError) as by_table:
        from_table({"kind": "letien", "number": number, **kw}, "letien")
    assert str(by_table.value) == str(by_class.value)


def test_shorthand_is_the_class():
    from flexjoint.sim.controllers import LetienController

    robot = _testbed()
    kw = dict(poles=PAPER_POLES, Lambda=2.0, diff_cutoff_hz=0.0, derivatives="difference")
    mine = letien_controller(4, robot, **kw)
    theirs = LetienController(number=4, **kw).blocks(robot)
    assert [type(b) for b in mine] == [CascadeOuter, CascadeInner]
    for a, b in zip(mine, theirs):
        for f in ("KP", "KI", "KD", "KT", "KS", "Kq", "Lambda"):
            if hasattr(a, f):
                np.testing.assert_array_equal(getattr(a, f), getattr(b, f))
    assert mine[0].diff_cutoff_hz == 0.0  # plain backward differences, as CascadeOuter allows
    # one table of poles per joint is the same design as one for all
    per_joint = LetienController(number=4, poles=[PAPER_POLES], Lambda=2.0).blocks(robot)
    np.testing.assert_array_equal(per_joint[1].KP, mine[1].KP)
