"""Sensor-noise gains (flexjoint.design.noise)."""

import math

import numpy as np
import pytest
from fj_design_helpers import response

from flexjoint.design.discretization import discretize
from flexjoint.design.noise import noise_gain
from flexjoint.design.qfilter import binomial_q


def test_noise_gain_q20_vs_q31(pn_onewheel):
    g20 = noise_gain(pn_onewheel, binomial_q(2, 0, 0.2), Ts=0.01)
    g31 = noise_gain(pn_onewheel, binomial_q(3, 1, 0.2), Ts=0.01)
    c20 = noise_gain(pn_onewheel, binomial_q(2, 0, 0.2))
    c31 = noise_gain(pn_onewheel, binomial_q(3, 1, 0.2))
    assert f"{c20.torque_hf:.4g}" == "263.2" and f"{c31.torque_hf:.4g}" == "789.5"
    assert c31.torque_hf / c20.torque_hf == pytest.approx(3.0)
    assert g31.torque_rms > 2.5 * g20.torque_rms
    assert g31.output_peak > 1.0 > g20.output_peak - 1e-12  # Q31 overshoots in |T|, Q20 does not
    # discrete RMS of white noise through the filter = sqrt(sum h^2): check against Parseval
    Qd = discretize(binomial_q(2, 0, 0.2), 0.01)
    w = np.linspace(0, math.pi / 0.01, 200001)
    parseval = math.sqrt(np.trapezoid(np.abs(response(Qd, w)) ** 2, w) / (math.pi / 0.01))
    assert g20.output_rms == pytest.approx(parseval, rel=1e-4)
