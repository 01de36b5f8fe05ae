"""``flexjoint.design.nyquist``: the indented contour's encirclement count equals
python-control's ``nyquist_response(...).count``, and ``Z = N + P`` equals the closed-loop
poles outside the stable region, found independently from the characteristic polynomial."""

import control
import numpy as np
import pytest

from flexjoint.design import discretize, q_from_spec
from flexjoint.design.dob import discretize_dob, discretize_motor_dob
from flexjoint.design.nyquist import nyquist_data
from flexjoint.design.qfilter import kim_inner_controller
from flexjoint.design.sampled import classic_dob_loop, motor_dob_loop
from flexjoint.errors import ParameterError

MOTOR = control.tf([1.0], [2.3, 0.01, 0.0])


def _motor_loop(tau):
    c1, C0z = discretize_motor_dob(kim_inner_controller("3-2", tau, 2.3, 0.01), 0.002)
    return motor_dob_loop(MOTOR, 2.3, 0.01, c1, C0z, 50.0, 5.0, 0.002).open_loop


def _stick_loop(a):
    Pn = control.tf([0.095], [1.0, 0.0, -a])
    d = discretize_dob(Pn, q_from_spec("Q20", 0.2), 0.01, "zoh")
    return classic_dob_loop(Pn, d.pn_inv_q, d.q, 70.0, 10.0, 0.01, velocity="difference").open_loop


#: loops python-control counts right: integrators, a double integrator with a zero, an
#: unstable open loop, a conditionally unstable one, undamped modes, sampled loops
COMPARED = {
    "1/(s(s+1))": control.tf([1.0], [1.0, 1.0, 0.0]),
    "20/(s(s+1)(s+2))": control.tf([20.0], [1.0, 3.0, 2.0, 0.0]),
    "(s+0.5)/(s^2(s+1))": control.tf([1.0, 0.5], [1.0, 1.0, 0.0, 0.0]),
    "2/(s-1)": control.tf([2.0], [1.0, -1.0]),
    "0.5/(s-1)": control.tf([0.5], [1.0, -1.0]),
    "1/((s^2+1)(s+1))": control.tf([1.0], [1.0, 1.0, 1.0, 1.0]),
    "(s+1)/(s(s^2+4))": control.tf([1.0, 1.0], [1.0, 0.0, 4.0, 0.0]),
    "motor DOB tau 10 ms": _motor_loop(0.01),
    "motor DOB tau 2.5 ms": _motor_loop(0.0025),
}
#: sampled loops with a simple integrator at z = 1, which python-control 0.10.2 counts one
#: off (-1 for the stable 4/(s(s+1)), whose closed-loop poles have |z| = 0.961): compared
#: with the closed-loop poles only
ROOTS_ONLY = {
    "zoh 4/(s(s+1))": discretize(control.tf([4.0], [1.0, 1.0, 0.0]), 0.1, "zoh"),
    "zoh 40/(s(s+1))": discretize(control.tf([40.0], [1.0, 1.0, 0.0]), 0.1, "zoh"),
}


def _unstable_closed_loop_poles(L) -> int:
    """Closed-loop poles of L/(1 + L) outside the stable region, from den + num."""
    tf = control.tf(L)
    num, den = np.asarray(tf.num[0][0], float), np.asarray(tf.den[0][0], float)
    chi = np.polyadd(den, num)
    r = np.roots(chi)
    if tf.isdtime(strict=True):
        return int(np.sum(np.abs(r) > 1.0 + 1e-9))
    return int(np.sum(r.real > 1e-9))


@pytest.mark.parametrize("name", list(COMPARED))
def test_count_is_python_controls(name):
    L = COMPARED[name]
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        expected = control.nyquist_response(L).count
    d = nyquist_data(L)
    assert d.count == expected
    assert d.closed_loop_unstable == _unstable_closed_loop_poles(L)


@pytest.mark.parametrize("name", list(ROOTS_ONLY))
def test_z_counts_the_unstable_closed_loop_poles_of_sampled_integrators(name):
    d = nyquist_data(ROOTS_ONLY[name])
    assert d.open_loop_unstable == 0 and np.allclose(d.indented, [1.0])
    assert d.closed_loop_unstable == _unstable_closed_loop_poles(ROOTS_ONLY[name])
    assert d.closed_loop_unstable == (0 if name.startswith("zoh 4/") else 2)


@pytest.mark.parametrize("a", [5.57, 50.0])
def test_z_counts_the_unstable_closed_loop_poles_of_the_stick_dob(a):
    # an open-loop unstable sampled loop (P = 1, the stick); python-control's count is
    # not compared here: the closed loop itself is the reference
    d = nyquist_data(_stick_loop(a))
    assert d.open_loop_unstable == 1
    assert d.closed_loop_unstable == _unstable_closed_loop_poles(_stick_loop(a))
    assert d.stable == (a == 5.57)


def test_indentation_and_scaling_of_a_loop_with_integrators():
    L = control.tf([1.0, 0.5], [1.0, 1.0, 0.0, 0.0])  # a double integrator
    d = nyquist_data(L, max_magnitude=20.0)
    assert d.indented.size == 2 and np.all(np.abs(d.indented) < 1e-9)
    # the contour bends to the right of s = 0, never through it
    near = np.abs(d.contour) < 2e-4
    assert np.any(near) and np.min(np.abs(d.contour)) == pytest.approx(1e-4, rel=1e-6)
    assert np.all(d.contour.real[near] >= -1e-15)
    # far out, |L| reaches 1e8; the drawn curve stays within 1.25 times the ring
    assert np.max(np.abs(d.response)) > 1e7
    assert np.max(np.abs(d.scaled)) <= 1.25 * 20.0 + 1e-9
    np.testing.assert_array_equal(d.far, np.abs(d.response) > 20.0)
    np.testing.assert_allclose(d.scaled[~d.far], d.response[~d.far])
    # the angle of a compressed point is kept
    np.testing.assert_allclose(np.angle(d.scaled[d.far]), np.angle(d.response[d.far]))


def test_a_discrete_loop_is_evaluated_on_the_unit_circle():
    L = ROOTS_ONLY["zoh 4/(s(s+1))"]
    d = nyquist_data(L)
    assert d.dt == 0.1 and np.max(np.abs(d.omega)) == pytest.approx(np.pi / 0.1)
    r = np.abs(d.contour)
    assert np.all(r >= 1.0 - 1e-12) and np.sum(r > 1.0 + 1e-12) > 0  # bent outside at z = 1
    assert np.isclose(r, 1.0).sum() > 0.9 * r.size


def test_bad_loops_are_one_line_errors():
    with pytest.raises(ParameterError, match="^L: got 'abc'"):
        nyquist_data("abc")
    with pytest.raises(ParameterError, match="^L: got .*expected a proper open loop"):
        nyquist_data(control.tf([1.0, 0.0, 0.0], [1.0, 1.0]))
    with pytest.raises(ParameterError, match="^max_magnitude: got -1"):
        nyquist_data(control.tf([1.0], [1.0, 1.0]), max_magnitude=-1)
    with pytest.raises(ParameterError, match="^omega_limits: got"):
        nyquist_data(control.tf([1.0], [1.0, 1.0]), omega_limits=(2.0, 1.0))
