"""Gain design of the Le-Tien & Albu-Schaeffer cascade: pole placement, Lyapunov check,
Table III."""

import numpy as np
import pytest

from flexjoint.design.cascade_gains import (
    LETIEN_TABLE_III,
    CascadeGains,
    check_lyapunov,
    closed_loop_matrix,
    design_cascade,
    lyapunov_matrices,
    place_cascade_poles,
)
from flexjoint.errors import ParameterError

J, K, M = 0.6322, 7743.0, 0.3405  # Table I


def physical_closed_loop(J, K, M, Kq, Lam, g):
    """5th-order joint closed loop in (int e, e, e', e_q, e_q'), written from the
    equations of motion (independent of the module's eq. 32 matrix)."""
    KP, KI, KD, KT, KS = g.as_tuple()
    A = np.zeros((5, 5))
    A[0, 1] = A[1, 2] = A[3, 4] = 1.0
    # J e'' + KD e' + KP e + KI x + (1+KT) K (e - e_q) + KS K (e' - e_q') = 0
    A[2] = np.array([-KI, -KP - (1 + KT) * K, -KD - KS * K, (1 + KT) * K, KS * K]) / J
    # M (e_q'' + Lam e_q') + Kq (e_q' + Lam e_q) = K (e - e_q)
    A[4] = np.array([0.0, K, 0.0, -K - Kq * Lam, -M * Lam - Kq]) / M
    return A


POLES = [
    dict(p=2.0, w1=95.0, xi1=0.76, w2=180.0, xi2=0.61),
    dict(p=5.0, w1=60.0, xi1=0.9, w2=200.0, xi2=0.5),
    dict(p=10.0, w1=120.0, xi1=0.7, w2=160.0, xi2=0.7),
]


@pytest.mark.parametrize("poles", POLES)
@pytest.mark.parametrize("Kq,Lam", [(5.0, 2.0), (5.0, 5.0), (2.0, 10.0)])
def test_pole_placement_gives_requested_poles(poles, Kq, Lam):
    g = place_cascade_poles(J, K, M, Kq, Lam, **poles)
    got = np.sort_complex(np.linalg.eigvals(physical_closed_loop(J, K, M, Kq, Lam, g)))
    p, w1, x1, w2, x2 = (poles[k] for k in ("p", "w1", "xi1", "w2", "xi2"))
    want = np.concatenate(
        [[-p], np.roots([1, 2 * x1 * w1, w1**2]), np.roots([1, 2 * x2 * w2, w2**2])]
    )
    want = np.sort_complex(want)
    assert np.max(np.abs(got - want) / np.abs(want)) < 1e-6
    # the module's eq. (32) matrix has the same spectrum
    A32 = closed_loop_matrix(J, K, M, Kq, Lam, g)
    assert np.max(np.abs(np.sort_complex(np.linalg.eigvals(A32)) - want) / np.abs(want)) < 1e-6


def test_lyapunov_identity_matches_hessian():
    """dV/dt = -z^T H z: A^T P + P A = -2 T^T H T with V, z built independently."""
    Kq, Lam = 5.0, 2.0
    g = place_cascade_poles(J, K, M, Kq, Lam, **POLES[0])
    KP, KI, KD, KT, KS = g.as_tuple()
    A = physical_closed_loop(J, K, M, Kq, Lam, g)
    x, e, de = np.eye(5)[0], np.eye(5)[1], np.eye(5)[2]
    s = np.array([0, 0, 0, Lam, 1.0])
    et = np.array([0, K, 0, -K, 0])
    o = np.outer
    P = (
        J * o(de, de)
        + J * Lam * (o(e, de) + o(de, e))
        + (KP + KD * Lam) * o(e, e)
        + KI * (o(x, e) + o(e, x))
        + KI * Lam * o(x, x)
        + (1 + KT) * M * o(s, s)
        + (1 + KT + KS * Lam) / K * o(et, et)
    )
    T = np.vstack([de, e, s, et])
    H = lyapunov_matrices(J, K, Kq, Lam, g)
    lhs = A.T @ P + P @ A
    assert np.max(np.abs(lhs + 2 * T.T @ H @ T)) < 1e-9 * np.max(np.abs(lhs))
    chk = check_lyapunov(J, K, Kq, Lam, g)
    assert chk.ok
    # when the check passes, P > 0 and H > 0 indeed
    assert np.min(np.linalg.eigvalsh((P + P.T) / 2)) > 0
    assert np.min(np.linalg.eigvalsh(H)) > 0


def test_lyapunov_check_rejects_violation_of_18():
    Kq, Lam = 5.0, 2.0
    g = place_cascade_poles(J, K, M, Kq, Lam, **POLES[0])
    bad = CascadeGains(g.KP, 2.0 * g.KI, g.KD, g.KT, g.KS)  # K_I too large for (18)
    chk = check_lyapunov(J, K, Kq, Lam, bad)
    assert not chk.ok
    name, value, margin = chk.conditions[0]
    assert name.startswith("(18)") and value < 0 and margin < 0
    assert chk.failed()[0][0].startswith("(18)")
    # and a design whose integrator pole is too fast for Lambda raises when checked
    from flexjoint.models import Drive, FlexibleJointRobot, InertiaLinks

    robot = FlexibleJointRobot(InertiaLinks((M,)), Drive(J, K))
    fast = dict(p=40.0, w1=95.0, xi1=0.76, w2=180.0, xi2=0.61)
    with pytest.raises(ParameterError, match=r"\(18\)"):
        design_cascade(robot, Kq=5.0, Lambda=2.0, poles=fast, checked=True)
    d = design_cascade(robot, Kq=5.0, Lambda=2.0, poles=fast, checked=False)
    assert not d.check.ok


def test_table_iii_row_1_is_reproduced():
    """Read as (K_I, K_P, K_D, K_T, K_S, K_q, Lambda), Table III row 1 is the pole
    placement for p = 2, w1 = 95.15 (xi 0.761), w2 = 179.6 (xi 0.608) on Table I."""
    KI, KP, KD, KT, KS, Kq, Lam = LETIEN_TABLE_III[0]
    g = place_cascade_poles(
        J, K, M, Kq, Lam, p=1.9957, w1=95.155, xi1=0.76090, w2=179.635, xi2=0.60762
    )
    np.testing.assert_allclose(g.as_tuple(), (KP, KI, KD, KT, KS), rtol=2e-3)
    for row in LETIEN_TABLE_III[:1]:
        KI, KP, KD, KT, KS, Kq, Lam = row
        assert check_lyapunov(J, K, Kq, Lam, CascadeGains(KP, KI, KD, KT, KS)).ok


def test_bad_input():
    with pytest.raises(ParameterError, match="J"):
        place_cascade_poles(-1.0, K, M, 5, 2, **POLES[0])
    with pytest.raises(ParameterError, match="poles.w1"):
        place_cascade_poles(J, K, M, 5, 2, p=2, w1=-3, xi1=0.7, w2=100, xi2=0.7)
    with pytest.raises(ParameterError, match="poles -> K"):
        # far too slow poles for this joint: negative gains
        place_cascade_poles(J, K, M, 5, 2, p=2, w1=5, xi1=0.7, w2=8, xi2=0.7)
    from flexjoint.models import Drive, FlexibleJointRobot, InertiaLinks

    robot = FlexibleJointRobot(InertiaLinks((M, M)), Drive(J, K))
    with pytest.raises(ParameterError, match="Kq"):
        design_cascade(robot, Kq=[1.0, 2.0, 3.0])
    with pytest.raises(ParameterError, match="Lambda"):
        design_cascade(robot, Lambda=-1.0)
    with pytest.raises(ParameterError, match=r"poles\[0\]"):
        design_cascade(robot, poles=[{"p": 1}, {"p": 1}])


def test_default_poles_are_table_iii_on_table_i():
    from flexjoint.design.cascade_gains import default_poles

    P = default_poles(J, K, M, Lambda=2.0)
    assert P["p"] == 2.0
    np.testing.assert_allclose([P["w1"], P["w2"]], [95.155, 179.635], rtol=1e-4)


def test_minimal_Kq_on_table_i_is_near_table_iii():
    """The Lyapunov-minimal K_q of joint 1 (Lambda = 2, Table III poles) is 1.42 Nm s/rad,
    below the paper's K_q = 5 (Table III keeps a factor ~3.5); below it a condition fails."""
    from flexjoint.design.cascade_gains import minimal_Kq

    P = dict(p=2.0, w1=95.155, xi1=0.7609, w2=179.635, xi2=0.6076)
    kq = minimal_Kq(J, K, M, 2.0, P, margin=1.0)
    assert 1.0 < kq < 5.0
    g_lo = place_cascade_poles(J, K, M, 0.9 * kq, 2.0, **P)
    assert not check_lyapunov(J, K, 0.9 * kq, 2.0, g_lo).ok
    with pytest.raises(ParameterError, match="Kq"):
        from flexjoint.models import Drive, FlexibleJointRobot, InertiaLinks

        design_cascade(FlexibleJointRobot(InertiaLinks((M,)), Drive(J, K)), Kq="fast")


def test_panda_preset_design_auto():
    """Per-joint design on the Panda preset: positive gains, every Lyapunov condition,
    poles far below the 3 kHz Nyquist rate, discrete closed loop stable at 3 kHz."""
    import scipy.linalg as sl

    from flexjoint.models.presets import PANDA_MODE_HZ, panda_fjr

    robot = panda_fjr()
    d = design_cascade(robot, Kq="auto", Lambda=5.0)
    assert d.check.ok
    for k in ("KP", "KI", "KD", "KT", "KS", "Kq"):
        assert np.all(getattr(d, k) > 0)
    Ts = 1.0 / 3000.0
    for i, drv in enumerate(robot.drives):
        w0 = np.sqrt(drv.K * (1 / drv.B + 1 / d.M[i]))
        np.testing.assert_allclose(w0 / (2 * np.pi), PANDA_MODE_HZ[i], rtol=0.02)
        assert d.poles[i]["w2"] * Ts < 0.1  # w2 << pi / Ts
        A = closed_loop_matrix(drv.B, drv.K, d.M[i], d.Kq[i], d.Lambda[i], d.joint(i))
        assert np.max(np.abs(np.linalg.eigvals(sl.expm(A * Ts)))) < 1.0
