"""Small-gain margins: multiplicative uncertainty and delay (flexjoint.design.robustness)."""

import math

import control
import numpy as np
import pytest
from fj_design_helpers import response

from flexjoint.design.qfilter import binomial_q, butterworth_q
from flexjoint.design.responses import rejection_bandwidth
from flexjoint.design.robustness import delay_effect, robust_stability_margin
from flexjoint.errors import ParameterError

W = np.logspace(-3, 4, 20000)


def test_robust_stability_margin_constant_weight():
    Q20 = binomial_q(2, 0, 0.2)
    r = robust_stability_margin(Q20, 0.5)
    assert r.peak == pytest.approx(0.5, rel=1e-9) and r.robust and r.margin == pytest.approx(2.0)
    assert not robust_stability_margin(Q20, 1.5).robust
    Q31 = binomial_q(3, 1, 0.2)
    peak31 = np.max(np.abs(response(Q31, W)))
    r31 = robust_stability_margin(Q31, 0.8)
    assert r31.peak == pytest.approx(0.8 * peak31, rel=1e-6) and not r31.robust


def test_robust_stability_margin_dynamic_weight():
    Wt = control.tf([0.05, 0.1], [0.005, 1.0])
    for Q in (binomial_q(2, 0, 0.2), binomial_q(3, 1, 0.05), butterworth_q(4, 0.02)):
        r = robust_stability_margin(Q, Wt)
        ref = np.max(np.abs(response(Q, W) * response(Wt, W)))
        assert r.peak == pytest.approx(ref, rel=1e-4)
        assert abs(
            response(Q, np.array([r.omega_peak]))[0] * response(Wt, np.array([r.omega_peak]))[0]
        ) == pytest.approx(r.peak, rel=1e-9)
    with pytest.raises(ParameterError, match="proper"):
        robust_stability_margin(binomial_q(2, 0, 0.2), control.tf([1, 0], [1]))


def test_delay_effect():
    Q = binomial_q(2, 0, 0.2)
    e0 = delay_effect(Q, 0.0)
    assert e0.peak == 0.0 and e0.robust
    peaks = [delay_effect(Q, d).peak for d in (0.001, 0.01, 0.1)]
    assert peaks[0] < peaks[1] < peaks[2]
    e = delay_effect(Q, 0.01)
    w = np.logspace(-3, 4, 200000)
    for f, ok in ((0.99, True), (1.01, False)):
        d = e.max_delay * f
        assert (np.max(np.abs((np.exp(-1j * w * d) - 1) * response(Q, w))) < 1) == ok
    assert e.phase_lag_deg_at_bandwidth == pytest.approx(
        math.degrees(rejection_bandwidth(Q) * 0.01)
    )
    # a faster Q tolerates less delay
    assert delay_effect(binomial_q(2, 0, 0.02), 0.0).max_delay < e.max_delay
    assert not delay_effect(binomial_q(2, 0, 0.02), 0.1).robust
    with pytest.raises(ParameterError, match="delay"):
        delay_effect(Q, -0.01)
