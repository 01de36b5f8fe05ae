import math

import control
import numpy as np
import pytest
from fj_design_helpers import coeffs, response

from flexjoint.design.qfilter import (
    KIM_ORDERS,
    binomial_q,
    butterworth_q,
    c_from_q,
    check_q,
    kim_gains,
    kim_inner_controller,
    kim_nominal_plant,
    kim_q,
    lead_max_phase,
    q_from_c,
    q_from_spec,
)
from flexjoint.errors import ParameterError

W = np.logspace(-2, 4, 300)


def same_tf(a, b, rtol=1e-9):
    ra, rb = response(a, W), response(b, W)
    return np.allclose(ra, rb, rtol=rtol, atol=1e-12 * np.max(np.abs(rb)))


# ---------------------------------------------------------------- binomial
def test_q20_and_q31_match_spec_formulas():
    tau = 0.2
    s = control.tf("s")
    q20 = 1 / ((tau * s) ** 2 + 2 * tau * s + 1)
    q31 = (3 * tau * s + 1) / ((tau * s) ** 3 + 3 * (tau * s) ** 2 + 3 * tau * s + 1)
    assert same_tf(binomial_q(2, 0, tau), q20)
    assert same_tf(binomial_q(3, 1, tau), q31)


@pytest.mark.parametrize("m", range(1, 8))
def test_binomial_all_valid_orders(m):
    for n in range(m):
        q = binomial_q(m, n, 0.05)
        num, den = coeffs(q)
        assert len(den) - len(num) == m - n
        assert abs(np.polyval(num, 0) / np.polyval(den, 0) - 1) < 1e-12
        assert np.allclose(np.roots(den), -20.0, rtol=2e-2)  # all poles at -1/tau
        # the first n+1 coefficients of 1 - Q vanish: |1 - Q| ~ (tau w)^(n+1) at low frequency
        w = 1e-3
        s_low = abs(1 - response(q, np.array([w]))[0])
        assert s_low == pytest.approx(math.comb(m, n + 1) * (0.05 * w) ** (n + 1), rel=1e-2)


@pytest.mark.parametrize("m,n", [(2, 2), (1, 3), (0, 0)])
def test_binomial_rejects_m_le_n(m, n):
    with pytest.raises(ParameterError, match="expected"):
        binomial_q(m, n, 0.1)


@pytest.mark.parametrize("tau", [0.0, -0.1, float("nan"), "x"])
def test_binomial_rejects_bad_tau(tau):
    with pytest.raises(ParameterError, match="tau"):
        binomial_q(2, 0, tau)


def test_binomial_rejects_non_integer_order():
    with pytest.raises(ParameterError):
        binomial_q(2.5, 0, 0.1)
    with pytest.raises(ParameterError):
        binomial_q(True, 0, 0.1)


def test_printed_q20_typo_is_rejected():
    # Lee & Jung eq. (15)/(20) as printed: constant 2 -> Q(0) = 1/2
    printed = control.tf([1.0], [0.04, 0.4, 2.0])
    with pytest.raises(ParameterError, match=r"Q\(0\): got 0.5"):
        check_q(printed)


def test_check_q_rejects_unstable_and_improper():
    with pytest.raises(ParameterError, match="stable"):
        check_q(control.tf([-1.0], [1.0, -1.0]))
    with pytest.raises(ParameterError, match="proper"):
        check_q(control.tf([1.0, 1.0], [1.0]))
    with pytest.raises(ParameterError, match="continuous"):
        check_q(control.tf([1.0], [1.0, 0.0], 0.01))


# ---------------------------------------------------------------- Butterworth
@pytest.mark.parametrize("order", range(1, 7))
def test_butterworth(order):
    tau = 0.02
    q = butterworth_q(order, tau)
    num, den = coeffs(q)
    assert len(den) - 1 == order and len(num) == 1
    assert abs(response(q, np.array([0.0]))[0] - 1) < 1e-12
    assert abs(response(q, np.array([1 / tau]))[0]) == pytest.approx(1 / math.sqrt(2), rel=1e-9)
    poles = np.roots(den)
    assert np.allclose(np.abs(poles), 1 / tau, rtol=1e-8)
    assert np.all(poles.real < 0)
    # maximally flat: |Q|^2 = 1/(1 + (w tau)^(2N))
    w = np.array([0.3, 3.0]) / tau
    assert np.allclose(np.abs(response(q, w)) ** 2, 1 / (1 + (w * tau) ** (2 * order)), rtol=1e-9)


def test_butterworth_bad_order():
    with pytest.raises(ParameterError, match="order"):
        butterworth_q(0, 0.1)


# ---------------------------------------------------------------- Kim & Chung
@pytest.mark.parametrize("Dn", [0.01, 0.0, 3.0])
@pytest.mark.parametrize("tau", [0.002, 0.01, 0.2])
def test_remark1_gives_exactly_q31(Dn, tau):
    Bn = 2.3
    Pn = kim_nominal_plant(Bn, Dn)
    C = kim_inner_controller("3-1", tau, Bn, Dn)
    Q = q_from_c(C, Pn)
    qn, qd = coeffs(Q)
    bn, bd = coeffs(binomial_q(3, 1, tau))
    assert len(qd) == 4 and len(qn) == 2  # the PI zero cancelled the plant pole
    assert np.allclose(qn, bn, rtol=1e-9) and np.allclose(qd, bd, rtol=1e-9)
    assert same_tf(kim_q("3-1", tau, Bn, Dn), binomial_q(3, 1, tau))


def test_remark1_lead_parameters():
    g = kim_gains("3-1", 0.2, 2.3, 0.01)
    assert g.alpha == pytest.approx(1 / 9, rel=1e-15)
    assert g.alpha == pytest.approx(
        (1 - math.sin(math.radians(g.phi_max_deg))) / (1 + math.sin(math.radians(g.phi_max_deg))),
        rel=1e-12,
    )
    assert round(g.phi_max_deg, 2) == 53.13
    assert g.omega_max == pytest.approx(1 / 0.2, rel=1e-12)
    assert (
        g.KL == pytest.approx(2.3 / (3 * 0.04))
        and g.T == pytest.approx(0.6)
        and g.TI == pytest.approx(230.0)
    )
    # the lead's phase at 1/tau really is its maximum, 53.13 deg
    lead = control.tf([g.T, 1], [g.alpha * g.T, 1])
    w = np.logspace(-1, 2, 20001)
    ph = np.degrees(np.angle(response(lead, w)))
    assert np.max(ph) == pytest.approx(g.phi_max_deg, abs=1e-4)
    assert w[np.argmax(ph)] == pytest.approx(1 / 0.2, rel=1e-3)
    assert lead_max_phase(1 / 9) == pytest.approx(math.degrees(math.asin(0.8)))


@pytest.mark.parametrize("tau", [0.005, 0.1])
def test_remark2_first_order(tau):
    Bn, Dn = 2.3, 0.01
    g = kim_gains("1", tau, Bn, Dn)
    assert g.KP == pytest.approx(Dn / Bn)
    C = kim_inner_controller("1", tau, Bn, Dn)
    Q = q_from_c(C, kim_nominal_plant(Bn, Dn))
    gg = g.k / Bn
    assert same_tf(Q, control.tf([gg], [1, gg]))
    assert gg == pytest.approx(1 / tau)
    assert same_tf(kim_q("1", tau, Bn, Dn), Q)


def test_remark2_general_pd_gives_2_1_order():
    # any k, K_P: C = k (s + K_P) gives a 2-1 order Q = k(s+KP)/(Bn s^2 + (Dn+k) s + k KP)
    Bn, Dn, k, KP = 2.3, 0.01, 40.0, 7.0
    Q = q_from_c(control.tf([k, k * KP], [1]), kim_nominal_plant(Bn, Dn))
    num, den = coeffs(Q)
    assert len(num) == 2 and len(den) == 3
    assert np.allclose(den, np.array([Bn, Dn + k, k * KP]) / Bn)


@pytest.mark.parametrize("order", ["2-1", "3-2"])
@pytest.mark.parametrize("Dn", [0.0, 0.01, 1.0])
def test_kim_closed_forms_match_q_from_c(order, Dn):
    Bn, tau = 2.3, 0.01
    Q = q_from_c(kim_inner_controller(order, tau, Bn, Dn), kim_nominal_plant(Bn, Dn))
    assert same_tf(Q, kim_q(order, tau, Bn, Dn), rtol=1e-8)
    poles = np.roots(coeffs(Q)[1])
    assert np.allclose(poles, -1 / tau, rtol=1e-3)
    if Dn == 0.0:
        m, n = (2, 1) if order == "2-1" else (3, 2)
        assert same_tf(Q, binomial_q(m, n, tau), rtol=1e-8)


def test_kim_3_2_is_pid():
    C = kim_inner_controller("3-2", 0.01, 2.3, 0.01)
    num, den = coeffs(C)
    g = kim_gains("3-2", 0.01, 2.3, 0.01)
    assert np.allclose(den, [1.0, 0.0])
    assert np.allclose(num, g.k * np.array([1.0, g.KP, g.KI]))


@pytest.mark.parametrize("order", KIM_ORDERS)
def test_round_trip_c_q_c(order):
    Bn, Dn, tau = 2.3, 0.01, 0.01
    Pn = kim_nominal_plant(Bn, Dn)
    C = kim_inner_controller(order, tau, Bn, Dn)
    C2 = c_from_q(q_from_c(C, Pn), Pn)
    assert same_tf(C, C2, rtol=1e-7)
    assert len(coeffs(C2)[1]) == len(coeffs(C)[1])  # no spurious pole-zero pairs left


@pytest.mark.parametrize("spec", ["binomial:2,0", "binomial:3,1", "binomial:4,2", "butterworth:3"])
def test_round_trip_q_c_q(spec, pn_onewheel):
    Q = q_from_spec(spec, 0.2)
    Q2 = q_from_c(c_from_q(Q, pn_onewheel), pn_onewheel)
    assert same_tf(Q, Q2, rtol=1e-7)


def test_round_trip_random_pid():
    rng = np.random.default_rng(3)
    Pn = control.tf([1.0], [1.5, 0.2, 0.0])
    for _ in range(5):
        kp, ki, kd = rng.uniform(1, 50, 3)
        C = control.tf([kd, kp, ki], [1.0, 0.0])
        assert same_tf(c_from_q(q_from_c(C, Pn), Pn), C, rtol=1e-7)


def test_c_from_q_rejects_q_equal_one(pn_kim):
    with pytest.raises(ParameterError, match="different from 1"):
        c_from_q(control.tf([1.0], [1.0]), pn_kim)


@pytest.mark.parametrize(
    "spec,kw",
    [
        ("binomial:2,0", {}),
        ("binomial:3,1", {}),
        ("binomial:5,3", {}),
        ("Q41", {}),
        ("butterworth:1", {}),
        ("butterworth:4", {}),
        ("kim:1", {"Bn": 2.3, "Dn": 0.01}),
        ("kim:2-1", {"Bn": 2.3, "Dn": 0.01}),
        ("kim:3-1", {"Bn": 2.3, "Dn": 0.01}),
        ("kim:3-2", {"Bn": 2.3, "Dn": 0.01}),
    ],
)
def test_q_at_zero_is_one_for_every_family(spec, kw):
    for tau in (0.003, 0.2, 1.0):
        Q = q_from_spec(spec, tau, **kw)
        assert abs(response(Q, np.array([0.0]))[0] - 1) < 1e-12
        check_q(Q)


@pytest.mark.parametrize(
    "bad", ["binomial:3", "binomial:a,b", "foo:1", "kim", "butterworth:x", "Q2"]
)
def test_q_from_spec_errors(bad):
    with pytest.raises(ParameterError, match="q"):
        q_from_spec(bad, 0.1)


def test_kim_input_errors():
    with pytest.raises(ParameterError, match="Bn"):
        kim_q("3-1", 0.1, 0.0, 0.01)
    with pytest.raises(ParameterError, match="Dn"):
        kim_q("3-1", 0.1, 2.3, -0.5)
    with pytest.raises(ParameterError, match="order"):
        kim_q("4-1", 0.1, 2.3, 0.01)
    with pytest.raises(ParameterError, match="tau < 2 Bn/Dn"):
        kim_q("2-1", 10.0, 2.3, 1.0)
    with pytest.raises(ParameterError, match="Bn/Dn"):
        q_from_spec("kim:3-1", 0.1)


def test_q_family_from_a_spec_or_a_callable():
    from flexjoint.design.qfilter import q_family

    make = q_family("Q31", "family")
    for got, want in zip(coeffs(make(0.2)), coeffs(binomial_q(3, 1, 0.2)), strict=True):
        np.testing.assert_array_equal(got, want)
    kim = q_family("kim:2-1", "family", 2.3, 0.01)
    want_kim = coeffs(q_from_spec("kim:2-1", 0.05, 2.3, 0.01))
    for got, want in zip(coeffs(kim(0.05)), want_kim, strict=True):
        np.testing.assert_array_equal(got, want)

    def mine(tau):
        return binomial_q(2, 0, tau)

    assert q_family(mine, "family") is mine
    with pytest.raises(ParameterError, match=r"^q_family: got 3, expected a Q spec string"):
        q_family(3, "q_family")  # type: ignore[arg-type]
