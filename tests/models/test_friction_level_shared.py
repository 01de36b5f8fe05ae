"""One implementation of the LuGre level g(v, tau_s) = f_c + f_l |tau_s| + (f_s - f_c)
exp(-(v/v_s)^2): flexjoint.models.Friction evaluates the core's (friction.hpp), and the
plant integrates with that same g.  These tests fail if the Python side, the plant's hot
path or the documented formula drift apart."""

import numpy as np
import pytest

from flexjoint import _core
from flexjoint.models import Friction

FR = Friction.lugre(f_c=12.0, f_s=14.0, v_s=0.05, f_l=0.05, f_v=0.5, sigma0=1e5, sigma1=300.0)
V = np.concatenate([np.linspace(-0.4, 0.4, 81), [-1e-9, 0.0, 1e-9, 3.0, -30.0]])
TAU = np.linspace(-40.0, 25.0, V.size)


def documented_level(f, v, tau_s):
    """docs/engine.md, written out independently."""
    return f.f_c + f.f_l * np.abs(tau_s) + (f.f_s - f.f_c) * np.exp(-((v / f.v_s) ** 2))


def test_python_level_is_the_core_level():
    got = FR.level(V, TAU)
    assert np.array_equal(got, np.asarray(_core.friction_level(FR.to_core(), V, TAU)))
    np.testing.assert_allclose(got, documented_level(FR, V, TAU), rtol=1e-15, atol=0)
    assert isinstance(FR.level(V[5], TAU[5]), float) and FR.level(V[5], TAU[5]) == got[5]
    assert FR.level(np.zeros((2, 3))).shape == (2, 3)  # broadcasting, tau_s = 0


@pytest.mark.parametrize("kind", ["none", "viscous", "coulomb", "stribeck", "lugre"])
def test_steady_state_is_the_core_law(kind):
    f = Friction(
        kind,
        f_v=0.5,
        f_c=12.0,
        f_s=14.0,
        v_s=0.05,
        f_l=0.05,
        sigma0=1e5 if kind == "lugre" else 0.0,
    )
    got = f.steady_state(V, TAU)
    g = documented_level(f, V, TAU)
    want = {"none": 0.0 * V, "viscous": -f.f_v * V, "lugre": -(g * np.sign(V) + f.f_v * V)}.get(
        kind, -(f.f_v * V + g * np.tanh(V / f.v_eps))
    )
    np.testing.assert_allclose(got, want, rtol=1e-14, atol=1e-14)
    assert isinstance(f.steady_state(V[7], TAU[7]), float)
    assert f.steady_state(V[7], TAU[7]) == got[7]


def test_plant_integrates_with_the_same_level():
    """The plant's LuGre rate a = sigma0 |v| / g (its hot path: 1/v_s precomputed, the
    Stribeck tail skipped) read back through the right-hand side dz/dt = v - a z."""
    drive = _core.DriveParams()
    drive.B, drive.K, drive.D = 2.3, 2e4, 10.0
    sens = _core.SensorParams()
    sim = _core.Simulator(
        _core.make_inertia_link(np.ones(1)),
        [drive],
        [FR.to_core()],
        [sens],
        1e-4,
        _core.Integrator.rk4,
        1,
        1e6,
        0,
        0,
    )
    z = 1e-4
    for v, tau_s in zip(V, TAU):
        if v == 0.0:
            continue
        q = 0.1
        theta = q + (tau_s - drive.D * v) / drive.K  # dq = 0: tau_s = K (theta - q) + D v
        x = np.array([q, 0.0, theta, v, z])
        dz = sim.derivative(x, np.zeros(1), np.zeros(1), np.zeros(1))[4]
        a = (v - dz) / z
        g_plant = FR.sigma0 * abs(v) / a
        tau_exact = drive.K * (theta - q) + drive.D * v
        assert g_plant == pytest.approx(FR.level(v, tau_exact), rel=1e-12), (v, tau_s)
