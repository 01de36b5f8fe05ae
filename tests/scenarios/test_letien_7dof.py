"""letien-7dof: the Panda FJR preset, the static initial deflection, Kq = "auto" and the
coarse LuGre model reach the simulation as written in the scenario file."""

import numpy as np
import pytest

from flexjoint.models import presets
from flexjoint.scenarios import build, load

NAME = "letien-7dof"


@pytest.fixture(scope="module")
def sc():
    return load(NAME)


def test_robot_is_the_panda_preset(sc):
    rb, ref = build.robot(sc), presets.panda_fjr()
    assert [d.B for d in rb.drives] == list(presets.PANDA_B)
    assert [d.K for d in rb.drives] == list(presets.PANDA_K)
    assert [d.D for d in rb.drives] == [0.0] * 7
    assert [d.tau_max for d in rb.drives] == list(presets.PANDA_TAU_MAX)
    assert tuple(rb.friction) == tuple(ref.friction)
    assert rb.friction[4].f_c == pytest.approx(0.25 * 4.6, rel=0.05)  # Table II row 5, quartered


def test_starts_at_ready_pose_at_rest(sc, shipped_runs):
    q0 = np.array(presets.PANDA_READY)
    np.testing.assert_array_equal(sc.model.q0, q0)
    ref = sc.model.signals.reference[0]
    np.testing.assert_array_equal(ref.y0, q0)  # the reference starts where the arm is
    rb = build.robot(sc)
    K = np.array(presets.PANDA_K)
    g = rb.links.gravity(q0)
    qq, th = build.initial_state(sc)
    np.testing.assert_allclose(th, q0 + g / K, rtol=0, atol=1e-15)
    # K (theta0 - q0) holds the links against gravity: tau_s(0) = g(q0)
    res = shipped_runs[NAME].results["c5-observer"]
    np.testing.assert_allclose(res.tau_s[0], g, atol=1e-9)
    assert np.max(np.abs(g)) > 10.0  # the deflection matters (shoulder ~ -28 Nm)


def test_outer_gains_auto_and_coarse_lugre(sc):
    var = sc.model.variants[sc.variants.index("c4-cascade-int")]
    specs = build.controllers(sc, var)
    outer = specs[0]
    # docs/controllers-letien.md: K_q = (2.72, 2.88, 4.31, 4.99, 0.257, 0.299, 0.085)
    np.testing.assert_allclose(outer.Kq, (2.72, 2.88, 4.31, 4.99, 0.257, 0.299, 0.085), rtol=0.01)
    np.testing.assert_allclose(outer.Lambda, 5.0)
    fm = specs[1].friction.friction
    for f, true in zip(fm, build.robot(sc).friction):
        assert f.f_c == pytest.approx(0.7 * true.f_c) and f.f_v == pytest.approx(0.7 * true.f_v)
        assert f.f_s == pytest.approx(0.7 * true.f_s)
        assert f.sigma0 == true.sigma0 and f.sigma1 == true.sigma1 and f.f_l == true.f_l


def test_no_saturation_and_reported_accuracy(sc, shipped_runs):
    r = shipped_runs[NAME]
    tau_max = np.array(presets.PANDA_TAU_MAX)
    for v, res in r.results.items():
        assert np.all(np.abs(res.u) < 0.5 * tau_max), v
    m = r.metrics
    # the measurements quoted by the preset's author (RMS |q_d - q| over all joints)
    assert m["c1-pid.joint_rms"] == pytest.approx(4.7e-4, rel=0.05)
    assert m["c4-cascade-int.joint_rms"] == pytest.approx(1.0e-4, rel=0.05)
    assert m["c5-observer.joint_rms"] == pytest.approx(3.0e-5, rel=0.05)
    assert (
        0 < m["c5-observer.cart_rms"] < m["c4-cascade-int.cart_rms"] < m["c1-pid.cart_rms"] < 1e-3
    )


def test_preset_options_and_friction_table_override(sc):
    from flexjoint.models import Friction

    damped = build.robot(
        sc.with_overrides({"robot.damping_ratio": 0.05, "robot.torque_limits": False})
    )
    assert all(d.D > 0 and d.tau_max == float("inf") for d in damped.drives)
    assert [d.K for d in damped.drives] == list(presets.PANDA_K)
    # an explicit [friction] table replaces the preset's friction; the drives stay
    bare = build.robot(sc.with_overrides({"friction.kind": "none"}))
    assert all(f == Friction() for f in bare.friction)
    assert [d.B for d in bare.drives] == list(presets.PANDA_B)
