"""The estimators' numerical kernels: the discretisation comes from the design layer and
is exact for its signal class; the least squares and the pseudo-inverse are plain
linear algebra."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import lfilter

from flexjoint.identify.forms import form, model_response, simulate_output, zoh_model
from flexjoint.identify.numerics import discrete_tf, lstsq, pinv_sym


def test_zoh_of_a_lag_is_the_exact_step_response():
    a, Ts = 3.0, 0.02
    b, den = discrete_tf([2.0], [1.0, a], Ts, "zoh")
    e = math.exp(-a * Ts)
    assert np.allclose(b, [0.0, 2.0 / a * (1.0 - e)], rtol=1e-12, atol=0.0)
    assert np.allclose(den, [1.0, -e], rtol=1e-12)


def test_foh_is_exact_for_a_ramp_input():
    # y' = -y + u with u = t from y(0) = 0: y = t - 1 + exp(-t), exactly at the samples
    Ts = 0.05
    b, a = discrete_tf([1.0], [1.0, 1.0], Ts, "foh")
    t = np.arange(200) * Ts
    y = lfilter(b, a, t)
    assert np.allclose(y, t - 1.0 + np.exp(-t), rtol=0.0, atol=1e-12)


def test_the_motor_model_is_the_design_layers_zoh():
    import control

    from flexjoint.design.discretization import discretize

    Ts, Bn, Dn = 1e-3, 0.07, 0.3
    b, a = zoh_model(form("motor"), [Bn, Dn], Ts)
    ref = discretize(control.tf([1.0], [Bn, Dn, 0.0]), Ts, "zoh")
    assert b.size == a.size == 3 and b[0] == 0.0
    assert np.array_equal(b[1:], np.asarray(ref.num[0][0], float))
    assert np.array_equal(a, np.asarray(ref.den[0][0], float))
    # at low frequency the response is the continuous 1/(Bn s^2 + Dn s)
    w = np.array([0.5, 2.0])
    G = model_response(form("motor"), [Bn, Dn], w, Ts)
    assert np.allclose(G, 1.0 / (Bn * (1j * w) ** 2 + Dn * 1j * w), rtol=2e-3)


def test_simulated_output_fits_the_initial_conditions():
    rng = np.random.default_rng(4)
    Ts, f, p = 1e-3, form("tf", 0, 1), [3.0, 2.0]
    w = np.repeat(rng.standard_normal(400), 5)
    b, a = zoh_model(f, p, Ts)
    y = lfilter(b, a, w) + 0.7 * (1.0 - 3.0 * Ts) ** np.arange(w.size)  # a free response
    assert np.allclose(simulate_output(f, p, w, y, Ts, offset=False), y, atol=1e-3)


def test_least_squares_and_the_pseudo_inverse():
    rng = np.random.default_rng(5)
    X = rng.standard_normal((500, 3)) * [1.0, 1e3, 1e-3]
    p = np.array([0.5, -2.0, 40.0])
    est, H = lstsq(X, X @ p)
    assert np.allclose(est, p, rtol=1e-9)
    assert np.allclose(pinv_sym(H) @ H, np.eye(3), atol=1e-9)


def test_a_bad_period_is_refused_by_the_design_layer():
    with pytest.raises(ValueError, match="Ts"):
        discrete_tf([1.0], [1.0, 1.0], -1.0)
