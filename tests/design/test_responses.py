"""S, T and the rejection bandwidth (flexjoint.design.responses)."""

import math

import numpy as np
import pytest
from fj_design_helpers import response

from flexjoint.design.discretization import discretize
from flexjoint.design.qfilter import binomial_q, butterworth_q, kim_q
from flexjoint.design.responses import (
    complementary_sensitivity,
    frequency_response,
    rejection_bandwidth,
    sensitivity,
)
from flexjoint.errors import ParameterError

W = np.logspace(-3, 4, 20000)


@pytest.mark.parametrize(
    "Q",
    [
        binomial_q(2, 0, 0.2),
        binomial_q(3, 1, 0.2),
        butterworth_q(3, 0.1),
        kim_q("3-2", 0.01, 2.3, 0.01),
    ],
)
def test_s_plus_t_is_one(Q):
    s = frequency_response(sensitivity(Q), W)
    t = frequency_response(complementary_sensitivity(Q), W)
    assert np.allclose(s + t, 1.0, atol=1e-9)
    assert abs(s[0]) < 1e-2 and abs(t[-1]) < 0.05


def test_sensitivity_discrete():
    Qd = discretize(binomial_q(2, 0, 0.2), 0.01)
    S = sensitivity(Qd)
    assert S.dt == 0.01
    w = np.logspace(-2, 2, 50)
    assert np.allclose(frequency_response(S, w) + frequency_response(Qd, w), 1.0)


def test_rejection_bandwidth():
    for tau in (0.01, 0.2, 1.0):
        assert rejection_bandwidth(binomial_q(1, 0, tau)) == pytest.approx(1 / tau, rel=1e-9)
    wb = [rejection_bandwidth(binomial_q(2, 0, t)) for t in (0.01, 0.05, 0.2, 1.13)]
    assert all(a > b for a, b in zip(wb, wb[1:]))  # Lee & Jung Fig. 8: smaller tau, wider band
    for Q in (binomial_q(2, 0, 0.2), binomial_q(3, 1, 0.2)):
        w = rejection_bandwidth(Q)
        assert abs(1 - response(Q, np.array([w]))[0]) == pytest.approx(1 / math.sqrt(2), rel=1e-9)
        lower = np.logspace(-3, math.log10(w) - 1e-6, 200)
        assert np.all(np.abs(1 - response(Q, lower)) < 1 / math.sqrt(2))
    # Q31 rejects more at low frequency (1 - Q31 ~ 3 (tau s)^2) -> wider band than Q20
    assert rejection_bandwidth(binomial_q(3, 1, 0.2)) > rejection_bandwidth(binomial_q(2, 0, 0.2))
    assert rejection_bandwidth(binomial_q(2, 0, 0.2), level_db=-20) < rejection_bandwidth(
        binomial_q(2, 0, 0.2)
    )
    with pytest.raises(ParameterError):
        rejection_bandwidth(binomial_q(2, 0, 0.2), level_db=3)


def test_q20_rejection_bandwidth_closed_form():
    # |1 - Q20(j w)| = 1/sqrt(2)  <=>  (w tau)^4 + 6 (w tau)^2 - 1 = 0
    tau = 0.2
    x = math.sqrt(-3 + math.sqrt(10))
    assert rejection_bandwidth(binomial_q(2, 0, tau)) == pytest.approx(x / tau, rel=1e-10)
