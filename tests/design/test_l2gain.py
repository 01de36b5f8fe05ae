"""L2 gain of Kim & Chung's PD/PID inner controller (flexjoint.design.l2gain)."""

import math

import control
import numpy as np
import pytest
from fj_design_helpers import response

from flexjoint.design.l2gain import l2_gain
from flexjoint.design.qfilter import kim_gains
from flexjoint.errors import ParameterError


@pytest.mark.parametrize("gamma", [0.25, 0.5, 2.0])
@pytest.mark.parametrize("tau", [0.01, 0.1])
def test_l2_gain_first_order_equals_gamma(gamma, tau):
    Bn, Dn = 2.3, 0.01
    r = l2_gain("1", tau, Bn, Dn, gamma)
    assert r.k == pytest.approx(Bn / tau) and r.K == pytest.approx(Bn / tau - 1 / gamma**2)
    assert r.gain == pytest.approx(gamma, rel=1e-6) and r.satisfied
    # w -> e: B s^2 + (D + k) s + k KP with KP = D/B: DC gain 1/(k KP)
    assert r.gain_w_to_e == pytest.approx(1 / (r.k * Dn / Bn), rel=1e-6)
    # a heavier state weight breaks the criterion, a lighter one leaves margin
    assert not l2_gain("1", tau, Bn, Dn, gamma, S=1.2 * r.S).satisfied
    lighter = l2_gain("1", tau, Bn, Dn, gamma, S=0.5 * r.S)
    assert lighter.satisfied and lighter.gain < gamma


def test_l2_gain_independent_check():
    # build the closed loop with python-control and compare the H-inf norm on a grid
    Bn, Dn, tau, gamma = 2.3, 0.01, 0.01, 0.5
    B, D = 3.0, 0.2
    r = l2_gain("3-2", tau, Bn, Dn, gamma, B=B, D=D)
    g = kim_gains("3-2", tau, Bn, Dn)
    # e/w = s / (B s^3 + (D + k) s^2 + k KP s + k KI)
    ew = control.tf([1.0, 0.0], [B, D + g.k, g.k * g.KP, g.k * g.KI])
    w = np.logspace(-3, 5, 100000)
    assert r.gain_w_to_e == pytest.approx(np.max(np.abs(response(ew, w))), rel=1e-5)
    v = np.array([g.KI, g.KP, 1.0])
    # z = [S^1/2 x; R^1/2 a], x = [ie, e, de] = [1/s, 1, s] e, a = k v.x
    X = np.vstack([response(ew, w) / (1j * w), response(ew, w), response(ew, w) * 1j * w])
    quad = np.real(np.einsum("iw,ij,jw->w", X.conj(), r.S, X)) + r.R * np.abs(g.k * (v @ X)) ** 2
    assert r.gain == pytest.approx(math.sqrt(np.max(quad)), rel=1e-4)


def test_l2_gain_errors():
    with pytest.raises(ParameterError, match="Remarks 2-3"):
        l2_gain("3-1", 0.01, 2.3, 0.01, 1.0)
    k = 2.3 / 0.1
    with pytest.raises(ParameterError, match="gamma >="):
        l2_gain("1", 0.1, 2.3, 0.01, 0.5 / math.sqrt(k))
    with pytest.raises(ParameterError, match="S"):
        l2_gain("1", 0.1, 2.3, 0.01, 1.0, S=np.eye(3))
