"""The 1-DOF FJR with load-dependent LuGre friction against an independent SciPy reference.

The reference right-hand side is written here from SPEC section 1 (not taken from the
core): Spong's model with joint damping, LuGre on the motor side with Stribeck level and
load term, an external link torque pulse and an open-loop motor torque.  The open-loop
torque is sampled by a controller (edges between grid points: the engine switches at the
next tick); the external pulse is a continuous-time signal, which the engine evaluates at
the RK4 stage times, so its edges are placed on grid points (k h exactly, in floating
point), where the integration has no error from the jump.  The reference is integrated
piecewise between the switching times with Radau at rtol 1e-11.
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import flexjoint as fj
from flexjoint.models import Drive, FlexibleJointRobot, Friction, InertiaLinks, Pulse, Step
from flexjoint.sim import OpenLoop

H = 1e-4
T = 0.6
# Kim & Chung testbed-like: B = 2.3 kg m^2, link J = 1.0 kg m^2, K = 2e4 Nm/rad,
# LuGre F_c = 12 Nm, F_s = 14 Nm (SPEC section 4 notes), plus load dependence f_l.
BASE = dict(B=2.3, J=1.0, K=2e4, D=10.0, fc=12.0, fs=14.0, vs=0.05, fl=0.05, fv=0.5)
# switching times of the motor torque steps (between grid points) and of the link pulse
# (on grid points of both h = 1e-4 and 2e-4: 2000 * 1e-4 == 0.2 exactly in floating point)
T_M1, T_M2, T_P_ON, T_P_OFF = 0.050013, 0.300013, 0.2, 0.4
TM1, TM2, TP = 30.0, -80.0, 15.0


def rhs(t, x, tau_m, tau_ext, p):
    q, dq, th, v, z = x
    tau_s = p["K"] * (th - q) + p["D"] * (v - dq)
    g = p["fc"] + p["fl"] * abs(tau_s) + (p["fs"] - p["fc"]) * math.exp(-((v / p["vs"]) ** 2))
    dz = v - p["s0"] * abs(v) * z / g
    tau_f = -(p["s0"] * z + p["s1"] * dz + p["fv"] * v)
    return [dq, (tau_s + tau_ext) / p["J"], v, (tau_m + tau_f - tau_s) / p["B"], dz]


def reference(p, h=H, duration=T):
    """Radau solution on the grid k h, inputs switching at the first grid point >= edge."""
    sw = {name: math.ceil(e / h) * h for name, e in (("m1", T_M1), ("m2", T_M2))}
    sw.update(on=T_P_ON, off=T_P_OFF)
    bps = sorted([0.0, duration, *sw.values()])
    grid = np.arange(int(round(duration / h)) + 1) * h
    x = np.zeros(5)
    out = np.zeros((grid.size, 5))
    for a, b in zip(bps[:-1], bps[1:]):
        mid = 0.5 * (a + b)
        tau_m = (TM1 if mid > sw["m1"] else 0.0) + (TM2 if mid > sw["m2"] else 0.0)
        tau_e = TP if sw["on"] < mid < sw["off"] else 0.0
        ks = np.nonzero((grid >= a - 1e-9) & (grid <= b + 1e-9))[0]
        sol = solve_ivp(
            rhs,
            (a, b),
            x,
            method="Radau",
            rtol=1e-11,
            atol=1e-13,
            t_eval=np.clip(grid[ks], a, b),
            args=(tau_m, tau_e, p),
        )
        assert sol.success
        out[ks] = sol.y.T
        x = sol.y[:, -1]
    return out


def engine(p, integrator, h=H):
    robot = FlexibleJointRobot(
        InertiaLinks((p["J"],)),
        Drive(B=p["B"], K=p["K"], D=p["D"]),
        Friction.lugre(
            f_c=p["fc"],
            f_s=p["fs"],
            v_s=p["vs"],
            f_l=p["fl"],
            f_v=p["fv"],
            sigma0=p["s0"],
            sigma1=p["s1"],
        ),
    )
    r = fj.simulate(
        robot,
        OpenLoop(rate_hz=1.0 / h),
        T,
        h=h,
        integrator=integrator,
        feedforward=Step(TM1, T_M1) + Step(TM2, T_M2),
        external_torque_link=Pulse(TP, T_P_ON, T_P_OFF),
    )
    return r, np.column_stack([r.q[:, 0], r.dq[:, 0], r.theta[:, 0], r.dtheta[:, 0], r.z[:, 0]])


def params(sigma0):
    p = dict(BASE, s0=sigma0)
    p["s1"] = 2 * 0.3 * math.sqrt(sigma0 * p["B"])  # 30 % of critical bristle damping
    return p


@pytest.fixture(scope="module", params=[5e3, 1e5], ids=["sigma0=5e3", "sigma0=1e5"])
def case(request):
    p = params(request.param)
    return p, reference(p)


def _rel_err(Y, X):
    """Max error per state, relative to the state's peak magnitude."""
    return np.abs(Y - X).max(axis=0) / np.abs(X).max(axis=0)


def test_reference_exercises_the_friction_regimes(case):
    p, X = case
    v = X[:, 3]
    # sticks before the first torque step, slides both ways, reverses
    assert np.all(v[: int(0.05 / H)] == 0.0)
    assert v.max() > 1.5 and v.min() < -1.5
    tau_s = p["K"] * (X[:, 2] - X[:, 0]) + p["D"] * (X[:, 3] - X[:, 1])
    assert np.abs(tau_s).max() > 20.0  # load term f_l |tau_s| matters (> 1 Nm)


def test_rk4_matches_reference(case):
    p, X = case
    r, Y = engine(p, "rk4")
    assert Y.shape == X.shape and np.all(np.isfinite(Y))
    err = _rel_err(Y, X)
    # measured (h = 1e-4), relative to each state's peak: q, dq, theta, dtheta
    # 1.5e-7..2.9e-7 and z 6e-6 (sigma0 5e3); 2.2e-6..3.0e-6 and z 4.4e-5 (sigma0 1e5)
    tol = 1e-6 if p["s0"] < 1e4 else 1e-5
    assert err[:4].max() < tol and err[4] < 20 * tol, err
    # logged friction torque equals the reference's tau_f at the logged state
    tf = [-(p["s0"] * x[4] + p["s1"] * rhs(0, x, 0, 0, p)[4] + p["fv"] * x[3]) for x in Y[::50]]
    np.testing.assert_allclose(r.tau_f[::50, 0], tf, rtol=1e-9, atol=1e-9)


def test_semi_implicit_matches_reference_loosely(case):
    p, X = case
    _, Y = engine(p, "semi_implicit")
    assert np.all(np.isfinite(Y))
    err = _rel_err(Y[:, :4], X[:, :4])
    # first-order method: measured ~5e-4 relative at h = 1e-4
    assert err.max() < 3e-3, err
    # the bristle never exceeds its bound g_max / sigma0 (no overshoot, however stiff)
    g_max = p["fs"] + p["fl"] * 200.0
    assert np.abs(Y[:, 4]).max() < g_max / p["s0"]


def test_rk4_converges_at_fourth_order_away_from_kinks():
    """Before the first velocity reversal the solution is smooth: halving h divides the
    error by ~16 (fourth order), also with a stiff bristle (a0 h ~ 1)."""
    p = params(1e5)
    errs = []
    for h in (2e-4, 1e-4):
        X = reference(p, h=h, duration=T)
        _, Y = engine(p, "rk4", h=h)
        k = int(round(0.29 / h))  # before the reversal and the -80 Nm step
        errs.append(np.abs(Y[:k, 3] - X[:k, 3]).max())
    assert errs[0] / errs[1] > 8.0, errs
