import math

import control
import numpy as np
import pytest
import scipy.signal as ss
from fj_design_helpers import coeffs, response

from flexjoint.design import DesignWarning
from flexjoint.design.discretization import discretize
from flexjoint.design.dob import (
    C_METHODS,
    discretize_dob,
    discretize_inner_controller,
    discretize_motor_dob,
    dob_filters,
    split_derivative,
)
from flexjoint.design.qfilter import binomial_q, butterworth_q, kim_inner_controller, kim_q
from flexjoint.design.realization import coeffs_dict, to_discrete_ss, to_sos
from flexjoint.design.specs import METHODS
from flexjoint.errors import ParameterError

# Lee & Jung eq. (22) and (23), as printed
EQ22 = (["263.2", "-526.1", "262.8"], ["1", "-1.902", "0.9048"])
EQ23 = (["789.5", "-2354", "2338", "-774.3"], ["1", "-2.854", "2.715", "-0.8607"])


def printed(values):
    return [f"{v:.4g}" for v in values]


@pytest.mark.parametrize("q,expected", [((2, 0), EQ22), ((3, 1), EQ23)])
def test_lee_jung_eq22_eq23_reproduced(pn_onewheel, q, expected):
    d = discretize_dob(pn_onewheel, binomial_q(*q, 0.2), 0.01, "zoh")
    c = coeffs_dict(d.pn_inv_q)
    assert printed(c["num"]) == expected[0]
    assert printed(c["den"]) == expected[1]


@pytest.mark.parametrize("method", ["tustin", "matched", "foh", "backward_euler"])
def test_other_methods_do_not_reproduce_eq22(pn_onewheel, method):
    d = discretize_dob(pn_onewheel, binomial_q(2, 0, 0.2), 0.01, method)
    c = coeffs_dict(d.pn_inv_q)
    assert (printed(c["num"]), printed(c["den"])) != EQ22


def test_unrounded_plant_does_not_reproduce_eq22():
    # 1/(10.5 s^2 - 58.5) has gain 0.0952 (not 0.095): leading coefficient 262.5, not 263.2
    d = discretize_dob(control.tf([1.0], [10.5, 0.0, -58.5]), binomial_q(2, 0, 0.2), 0.01, "zoh")
    assert printed(coeffs_dict(d.pn_inv_q)["num"])[0] == "262.5"


FILTERS = {
    "Q20": lambda: binomial_q(2, 0, 0.2),
    "Q31": lambda: binomial_q(3, 1, 0.2),
    "butter3": lambda: butterworth_q(3, 0.05),
    "PninvQ31": lambda: (
        dob_filters(control.tf([0.095], [1, 0, -5.57]), binomial_q(3, 1, 0.2)).pn_inv_q
    ),
    # lead pole 3/tau = 60 rad/s, well below Nyquist (1571 rad/s at Ts = 0.002)
    "kim31_C": lambda: kim_inner_controller("3-1", 0.05, 2.3, 0.01),
}
# relative error allowed below 2 % of Nyquist (ZOH/matched: half-sample delay ~ w Ts / 2 = 0.03)
TOL = {
    "zoh": 0.1,
    "foh": 0.01,
    "tustin": 0.01,
    "matched": 0.05,
    "backward_euler": 0.06,
    "forward_euler": 0.06,
}


@pytest.mark.parametrize("name", sorted(FILTERS))
@pytest.mark.parametrize("method", METHODS)
def test_discrete_matches_continuous_below_nyquist(name, method):
    sys_c = FILTERS[name]()
    Ts = 0.002 if name == "kim31_C" else 0.01
    w = np.logspace(-1, math.log10(0.02 * math.pi / Ts), 200)
    sys_d = discretize(sys_c, Ts, method)
    hc, hd = response(sys_c, w), response(sys_d, w)
    # relative error, floored at 10 % of the largest gain (relative errors next to a zero
    # of the response, e.g. s^2 - 5.57 of Pn^-1 Q, are meaningless)
    err = np.max(np.abs(hd - hc) / (np.abs(hc) + 0.1 * np.max(np.abs(hc))))
    assert err < TOL[method], err
    # and far from matching near Nyquist for the delay-type methods is allowed: just stay finite
    assert np.all(np.isfinite(response(sys_d, np.array([0.99 * math.pi / Ts]))))


@pytest.mark.parametrize(
    "method,order", [("zoh", 1), ("matched", 2), ("backward_euler", 1), ("tustin", 2), ("foh", 2)]
)
def test_discretisation_error_converges(method, order):
    # matched is 2nd order here: Pn^-1 Q is biproper, so the first-order errors of the
    # pole and zero maps cancel in the DC gain matching
    sys_c = FILTERS["PninvQ31"]()
    w = np.logspace(-1, 0.5, 50)

    def err(Ts):
        hd, hc = response(discretize(sys_c, Ts, method), w), response(sys_c, w)
        return np.max(np.abs(hd - hc) / (np.abs(hc) + 0.1 * np.max(np.abs(hc))))

    ratio = err(0.01) / err(0.0025)
    assert ratio == pytest.approx(4.0**order, rel=0.25)


def test_tustin_prewarp_exact_at_frequency():
    Q = binomial_q(3, 1, 0.05)
    Ts, f = 0.01, 12.0
    Qd = discretize(Q, Ts, "tustin", prewarp_hz=f)
    w = np.array([2 * math.pi * f])
    assert abs(response(Qd, w)[0] - response(Q, w)[0]) < 1e-10
    plain = discretize(Q, Ts, "tustin")
    assert abs(response(plain, w)[0] - response(Q, w)[0]) > 1e-3


def test_dc_gain_preserved(pn_onewheel):
    for method in METHODS:
        Qd = discretize(binomial_q(3, 1, 0.2), 0.01, method)
        num, den = coeffs(Qd)
        assert np.polyval(num, 1.0) / np.polyval(den, 1.0) == pytest.approx(1.0, rel=1e-9), method


def test_matched_maps_poles_and_zeros():
    Q = binomial_q(3, 1, 0.2)
    Qd = discretize(Q, 0.01, "matched")
    num, den = coeffs(Qd)
    assert np.allclose(np.roots(den), math.exp(-5 * 0.01), rtol=1e-4)
    zeros = np.sort(np.roots(num).real)
    assert zeros[0] == pytest.approx(-1.0) and zeros[1] == pytest.approx(math.exp(-0.01 / 0.6))


def test_discretize_errors(pn_onewheel):
    Q = binomial_q(2, 0, 0.2)
    with pytest.raises(ParameterError, match="Ts"):
        discretize(Q, 0.0)
    with pytest.raises(ParameterError, match="Ts"):
        discretize(Q, -0.01)
    with pytest.raises(ParameterError, match="method"):
        discretize(Q, 0.01, "bilinear-ish")
    with pytest.raises(ParameterError, match="Nyquist"):
        discretize(Q, 0.01, "tustin", prewarp_hz=60.0)
    with pytest.raises(ParameterError, match="prewarp_hz"):
        discretize(Q, 0.01, "zoh", prewarp_hz=5.0)
    with pytest.raises(ParameterError, match="improper"):
        discretize(control.tf([1.0, 1.0], [1.0]), 0.01, "zoh")
    with pytest.raises(ParameterError, match="continuous"):
        discretize(control.tf([1.0], [1.0, 0.5], 0.01), 0.01)


# ---------------------------------------------------------------- dob_filters
def test_dob_filters_onewheel(pn_onewheel):
    f = dob_filters(pn_onewheel, binomial_q(2, 0, 0.2))
    num, den = coeffs(f.pn_inv_q)
    assert np.allclose(num, 25.0 / 0.095 * np.array([1.0, 0.0, -5.57]))
    assert np.allclose(den, [1.0, 10.0, 25.0])
    assert (f.rel_degree_pn, f.rel_degree_q) == (2, 2)
    s = response(f.sensitivity, np.array([0.0, 3.0]))
    assert abs(s[0]) < 1e-12


def test_dob_improper_rejected(pn_onewheel):
    with pytest.raises(ParameterError, match="relative degree >= 2"):
        dob_filters(pn_onewheel, binomial_q(1, 0, 0.2))
    with pytest.raises(ParameterError, match="relative degree >= 2"):
        dob_filters(pn_onewheel, binomial_q(3, 2, 0.2))


def test_dob_q0_not_one_rejected(pn_onewheel):
    with pytest.raises(ParameterError, match=r"Q\(0\)"):
        dob_filters(pn_onewheel, control.tf([1.0], [0.04, 0.4, 2.0]))


def test_dob_non_minimum_phase_rejected():
    with pytest.raises(ParameterError, match="minimum-phase"):
        dob_filters(control.tf([-1.0, 2.0], [1.0, 3.0, 2.0]), binomial_q(2, 1, 0.1))
    with pytest.raises(ParameterError, match="minimum-phase"):
        dob_filters(control.tf([1.0, 0.0], [1.0, 3.0, 2.0]), binomial_q(2, 1, 0.1))  # zero at 0


def test_dob_allow_improper_for_kim(pn_kim):
    Q = kim_q("3-2", 0.01, 2.3, 0.01)
    with pytest.raises(ParameterError, match="improper"):
        dob_filters(pn_kim, Q)
    f = dob_filters(pn_kim, Q, allow_improper=True)
    assert f.rel_degree_q == 1
    d = discretize_dob(pn_kim, Q, 0.002, "tustin", allow_improper=True)
    assert d.method == "tustin+backward_euler"
    w = np.logspace(0, 1, 20)
    hc, hd = response(f.pn_inv_q, w), response(d.pn_inv_q, w)
    assert np.max(np.abs(hd - hc) / np.abs(hc)) < 0.05


def test_discretize_dob_warns_below_sampling_bound(pn_onewheel):
    with pytest.warns(DesignWarning, match=r"0\.01 s"):
        discretize_dob(pn_onewheel, binomial_q(2, 0, 0.005), 0.01, tau=0.005)


def test_exact_method_kim(pn_kim):
    Q = binomial_q(3, 1, 0.02)
    Ts = 0.002
    with pytest.warns(DesignWarning, match="unit circle"):  # sampling zero at -0.999997
        d = discretize_dob(pn_kim, Q, Ts, "exact")
    # by construction Pn(z) * (Pn^-1 Q)(z) = Q_zoh(z)
    w = np.logspace(-1, math.log10(0.9 * math.pi / Ts), 50)
    lhs = response(d.pn, w) * response(d.pn_inv_q, w)
    assert np.allclose(lhs, response(d.q, w), rtol=1e-6)
    # Pn(z) is the exact ZOH equivalent: its step response equals the continuous one at the samples
    t = np.arange(40) * Ts
    _, yc = control.step_response(pn_kim, t)
    _, yd = control.step_response(d.pn, t)
    assert np.allclose(np.squeeze(yd), np.squeeze(yc), rtol=1e-6, atol=1e-12)
    # and the position filter still follows the continuous one at low frequency
    wl = np.logspace(0, 1, 10)
    f = dob_filters(pn_kim, Q)
    assert np.max(np.abs(response(d.pn_inv_q, wl) / response(f.pn_inv_q, wl) - 1)) < 0.05


def test_exact_method_warns_on_unit_circle_zero(pn_onewheel):
    with pytest.warns(DesignWarning, match="unit circle"):
        discretize_dob(pn_onewheel, binomial_q(2, 0, 0.2), 0.01, "exact")


def test_exact_method_rejects_unstable_sampling_zeros():
    Pn = control.tf([1.0], [1.0, 3.0, 3.0, 1.0])  # relative degree 3: a sampling zero near -3.7
    with pytest.raises(ParameterError, match="sampling zeros"):
        discretize_dob(Pn, binomial_q(3, 0, 0.1), 0.01, "exact")


# ---------------------------------------------------------------- inner controller
def test_inner_controller_pd_backward_euler():
    k, KP, Ts = 23.0, 0.1 / 23.0, 0.002
    C = control.tf([k, k * KP], [1.0])
    Cz = discretize_inner_controller(C, Ts)
    num, den = coeffs(Cz)
    # tau_a[k] = k((e[k]-e[k-1])/Ts + KP e[k])  ->  (k/Ts + k KP) - (k/Ts) z^-1
    assert np.allclose(num, [k / Ts + k * KP, -k / Ts]) and np.allclose(den, [1.0, 0.0])
    with pytest.raises(ParameterError, match="backward_euler"):
        discretize_inner_controller(C, Ts, "tustin")
    Cf = discretize_inner_controller(C, Ts, "tustin", derivative_tau=0.001)
    w = np.array([1.0, 10.0])
    assert np.allclose(response(Cf, w), response(C, w), rtol=0.02)


@pytest.mark.parametrize(
    "order,method",
    [("3-1", "tustin"), ("3-1", "matched"), ("3-2", "backward_euler"), ("2-1", "backward_euler")],
)
def test_inner_controller_kim_matches(order, method):
    C = kim_inner_controller(order, 0.01, 2.3, 0.01)
    Cz = discretize_inner_controller(C, 0.002, method)
    w = np.logspace(-1, 1, 30)
    assert np.max(np.abs(response(Cz, w) / response(C, w) - 1)) < 0.02


# ---------------------------------------------------------------- hand-off
def _simulate(A, B, C, D, u):
    x = np.zeros((A.shape[0], 1))
    y = np.empty_like(u)
    for k, uk in enumerate(u):
        y[k] = (C @ x + D * uk).item()
        x = A @ x + B * uk
    return y


HANDOFF = {
    "Q20z": lambda: discretize(binomial_q(2, 0, 0.2), 0.01),
    "PninvQ31z": lambda: (
        discretize_dob(control.tf([0.095], [1, 0, -5.57]), binomial_q(3, 1, 0.2), 0.01).pn_inv_q
    ),
    "kim32_Cz": lambda: discretize_inner_controller(
        kim_inner_controller("3-2", 0.01, 2.3, 0.01), 0.002
    ),
    "kim31_Cz": lambda: discretize_inner_controller(
        kim_inner_controller("3-1", 0.01, 2.3, 0.01), 0.002, "tustin"
    ),
    "butter6": lambda: discretize(butterworth_q(6, 0.05), 0.01, "tustin"),
}


@pytest.mark.parametrize("name", sorted(HANDOFF))
def test_to_discrete_ss_reproduces_filter(name):
    sysd = HANDOFF[name]()
    A, B, C, D = to_discrete_ss(sysd)
    num, den = coeffs(sysd)
    assert A.shape == (len(den) - 1, len(den) - 1)
    assert B.shape == (A.shape[0], 1) and C.shape == (1, A.shape[0]) and D.shape == (1, 1)
    u = np.random.default_rng(1).standard_normal(400)
    b = np.concatenate([np.zeros(len(den) - len(num)), num])
    y_ref = ss.lfilter(b, den, u)
    y = _simulate(A, B, C, D, u)
    assert np.allclose(y, y_ref, rtol=1e-7, atol=1e-9 * np.max(np.abs(y_ref)))
    assert np.allclose(np.real(np.poly(np.linalg.eigvals(A))), den, rtol=1e-8, atol=1e-10)


def test_to_discrete_ss_balanced_and_minimal():
    sysd = discretize(binomial_q(3, 1, 0.2), 0.01)
    A, B, C, D = to_discrete_ss(sysd)
    import scipy.linalg as sla

    Wc = sla.solve_discrete_lyapunov(A, B @ B.T)
    Wo = sla.solve_discrete_lyapunov(A.T, C.T @ C)
    assert np.allclose(Wc, Wo, atol=1e-7 * np.max(np.abs(Wc)))
    assert np.allclose(Wc, np.diag(np.diag(Wc)), atol=1e-7 * np.max(np.abs(Wc)))
    # well conditioned: the balanced A has norm ~ 1 (the canonical form of this filter has ~3)
    assert np.linalg.norm(A, 2) < 1.5
    # common factor (z - 0.5) removed: state dimension equals the reduced denominator order
    red = control.tf(
        np.polymul([1.0, -0.5], [0.2, 0.1]), np.polymul([1.0, -0.5], [1.0, -0.9]), 0.01
    )
    A2, *_ = to_discrete_ss(red)
    assert A2.shape == (1, 1) and A2[0, 0] == pytest.approx(0.9)
    Ad, Bd, Cd, Dd = to_discrete_ss(control.tf([3.0], [2.0], 0.01))
    assert Ad.shape == (0, 0) and Dd[0, 0] == pytest.approx(1.5)


def test_to_discrete_ss_errors():
    with pytest.raises(ParameterError, match="discrete"):
        to_discrete_ss(binomial_q(2, 0, 0.2))
    with pytest.raises(ParameterError, match="proper"):
        to_discrete_ss(control.tf([1.0, 0.0, 0.0], [1.0, -0.5], 0.01))


def test_to_sos_cascade():
    sysd = discretize(butterworth_q(5, 0.05), 0.01, "tustin")
    sos = to_sos(sysd)
    assert sos.shape == (3, 6)
    num, den = coeffs(sysd)
    u = np.random.default_rng(2).standard_normal(300)
    b = np.concatenate([np.zeros(len(den) - len(num)), num])
    assert np.allclose(ss.sosfilt(sos, u), ss.lfilter(b, den, u), atol=1e-10)


# ---------------------------------------------------------------- the motor-DOB inner controller
@pytest.mark.parametrize("order", ["1", "2-1", "3-1", "3-2"])
def test_split_derivative_recombines(order):
    C = kim_inner_controller(order, 0.01, 2.3, 0.01)
    c1, C0 = split_derivative(C)
    w = np.logspace(-1, 4, 50)
    assert np.allclose(c1 * 1j * w + response(C0, w), response(C, w), rtol=1e-12)
    n0, d0 = coeffs(C0)
    assert len(n0) <= len(d0)  # C0 proper
    assert (c1 == 0.0) == (order == "3-1")


def test_split_derivative_errors():
    with pytest.raises(ParameterError, match=r"^C: .*single derivative"):
        split_derivative(control.tf([1.0, 2.0, 3.0], [1.0]))
    with pytest.raises(ParameterError, match=r"^c: .*continuous-time"):
        split_derivative(control.tf([1.0, 2.0], [1.0, 0.5], 0.01), name="c")
    with pytest.raises(ParameterError, match="finite coefficients"):
        split_derivative(control.tf([math.nan, 1.0], [1.0, 1.0]))


@pytest.mark.parametrize("method", C_METHODS)
@pytest.mark.parametrize("order", ["1", "2-1", "3-1", "3-2"])
def test_discretize_motor_dob(order, method):
    C = kim_inner_controller(order, 0.01, 2.3, 0.01)
    c1, C0z = discretize_motor_dob(C, 0.002, method)
    c1_ref, C0 = split_derivative(C)
    assert c1 == c1_ref and C0z.dt == 0.002
    n0, d0 = coeffs(C0)
    if len(n0) == len(d0) == 1:  # PD: the same gain for every method
        assert coeffs_dict(C0z) == {"num": [n0[0]], "den": [1.0]}
    else:
        assert coeffs_dict(C0z) == coeffs_dict(discretize(C0, 0.002, method))
    # the proper 3-1 controller: C0 = C, as discretize_inner_controller gives it
    if order == "3-1":
        assert coeffs_dict(C0z) == coeffs_dict(discretize_inner_controller(C, 0.002, method))


def test_discretize_motor_dob_prewarp_and_errors():
    C = kim_inner_controller("3-2", 0.01, 2.3, 0.01)
    _, plain = discretize_motor_dob(C, 0.002, "tustin")
    _, warped = discretize_motor_dob(C, 0.002, "tustin", prewarp_hz=10.0)
    assert coeffs_dict(plain) != coeffs_dict(warped)
    with pytest.raises(ParameterError, match=r"^motor_dob\.order\.prewarp_hz: "):
        discretize_motor_dob(C, 0.002, "zoh", prewarp_hz=10.0, name="motor_dob.order")
    with pytest.raises(ParameterError, match="method"):
        discretize_motor_dob(C, 0.002, "exact")
    with pytest.raises(ParameterError, match="Ts"):
        discretize_motor_dob(C, 0.0)


@pytest.mark.parametrize(
    ("num", "den"),
    [
        ([0.1], [1.0, -0.9]),  # strictly proper: one sample of delay
        ([0.2, 0.1], [1.0, -1.2, 0.5]),  # relative degree 1, second order
        ([0.05], [1.0, -1.5, 0.7, -0.1]),  # relative degree 3: a delay section added
        ([1.0, 0.5], [1.0, -1.5, 0.56]),  # proper, no delay
    ],
)
def test_to_sos_keeps_the_delay(num, den):
    import control
    import scipy.signal as sig

    from flexjoint.design.realization import to_sos

    sos = to_sos(control.tf(num, den, 0.01))
    impulse = np.zeros(40)
    impulse[0] = 1.0
    want = sig.lfilter(np.r_[np.zeros(len(den) - len(num)), num], den, impulse)
    np.testing.assert_allclose(sig.sosfilt(sos, impulse), want, rtol=1e-10, atol=1e-12)
