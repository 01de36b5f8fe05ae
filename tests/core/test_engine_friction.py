"""LuGre in the engine: steady sliding friction is the Stribeck curve with load term;
pre-sliding displacement is F / sigma0 below breakaway, without chattering."""

import math

import numpy as np
import pytest

import flexjoint as fj
from flexjoint.models import (
    Constant,
    Drive,
    FlexibleJointRobot,
    Friction,
    InertiaLinks,
    Quintic,
    Ramp,
)
from flexjoint.sim import MotorPD

FC, FS, VS, FL, FV = 12.0, 14.0, 0.05, 0.1, 0.8


def stribeck(v, tau_s):
    """Steady LuGre friction (dz/dt = 0), written from SPEC section 1."""
    g = FC + FL * abs(tau_s) + (FS - FC) * math.exp(-((v / VS) ** 2))
    return -(g * math.copysign(1.0, v) + FV * v)


def robot(sigma0):
    return FlexibleJointRobot(
        InertiaLinks((1.0,)),
        Drive(B=2.3, K=2e4, D=10.0),
        Friction.lugre(
            f_c=FC,
            f_s=FS,
            v_s=VS,
            f_l=FL,
            f_v=FV,
            sigma0=sigma0,
            sigma1=0.6 * math.sqrt(sigma0 * 2.3),
        ),
    )


@pytest.mark.parametrize("v", [0.02, 0.05, 0.2, 1.0, -0.3])
def test_steady_sliding_friction_is_the_stribeck_curve(v):
    # stiff velocity-tracking PD on the motor, ramp reference theta_d = v t; a constant
    # link load of -6 Nm makes the steady joint torque 6 Nm (load term f_l |tau_s|).
    r = fj.simulate(
        robot(5e3),
        MotorPD(Kc=2e4, Kd=600.0, rate_hz=10000.0, track_velocity=True),
        3.0,
        reference=Ramp(v),
        external_torque_link=Constant(-6.0 * np.sign(v)),
        log_every=10,
    )
    tail = slice(-50, None)
    assert np.allclose(r.dtheta[tail, 0], v, rtol=1e-6)
    tau_s = r.tau_s[-1, 0]
    assert tau_s == pytest.approx(6.0 * np.sign(v), rel=1e-4)
    np.testing.assert_allclose(r.tau_f[tail, 0], stribeck(v, tau_s), rtol=1e-6)


@pytest.mark.parametrize("integrator", ["rk4", "semi_implicit"])
@pytest.mark.parametrize("sigma0", [5e3, 1e5])
@pytest.mark.parametrize("loading", ["ramp", "step"])
def test_presliding_below_breakaway(integrator, sigma0, loading):
    F = 0.5 * FC  # constant motor torque below breakaway (FS = 14 Nm)
    load = Quintic(0.0, 1.0, 0.0, F) if loading == "ramp" else Constant(F)
    r = fj.simulate(robot(sigma0), [], 2.0, integrator=integrator, external_torque_motor=load)
    # at rest the bristles carry the load: sigma0 z = F (the link follows the motor,
    # tau_s -> 0)
    assert r.z[-1, 0] == pytest.approx(F / sigma0, rel=1e-4)
    assert abs(r.tau_s[-1, 0]) < 1e-3
    theta_end = r.theta[-1, 0]
    if loading == "ramp":
        # slow, smooth (quintic) loading is quasi-static: dz/dtheta = 1 - sigma0 z / g  =>  the pre-sliding
        # displacement is theta = -(g / sigma0) ln(1 - F / g) with g = f_s at v = 0,
        # which is F / sigma0 to first order in F / g (here 1.30 F / sigma0)
        expected = -(FS / sigma0) * math.log(1.0 - F / FS)
        assert theta_end == pytest.approx(expected, rel=1e-2)
        assert F / sigma0 < theta_end < 1.4 * F / sigma0
    else:
        # a sudden load overshoots into a larger (still elastic) displacement
        assert F / sigma0 < theta_end < 4 * F / sigma0
    # no chattering at zero velocity: after the transient the velocity is tiny and its
    # envelope decays (it does not oscillate in sign with growing amplitude)
    v = r.dtheta[:, 0]
    k1, k2 = int(1.2 / 1e-4), int(1.6 / 1e-4)
    peak = np.abs(v).max()
    late, later = np.abs(v[k1:k2]).max(), np.abs(v[k2:]).max()
    assert late < 1e-2 * peak and late < 2e-5, (late, peak)
    assert later < 0.5 * late, (later, late)
