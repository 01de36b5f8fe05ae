"""The classic DOB with realization="sos": both filters as cascades of second-order
sections (the kernel cpp/kernels/fj_classic_dob_sos.h).  The transfer functions are the
state-space form's, so in double precision the closed loop is the same to rounding."""

import control
import numpy as np
import pytest
import scipy.signal as sig

from flexjoint import _core
from flexjoint.design.qfilter import binomial_q
from flexjoint.errors import ParameterError
from flexjoint.models import Drive, FlexibleJointRobot, InvertedStick, Sine, Step
from flexjoint.sim import MotorPD, simulate
from flexjoint.sim.blocks import from_table
from flexjoint.sim.controllers.dob import ClassicDOB, _classic_dob_sections, delta_cascade

TS = 0.01
PN = control.tf([0.095], [1.0, 0.0, -5.57])
STICK = InvertedStick.one_wheel()
ROBOT = FlexibleJointRobot(
    STICK, Drive(B=0.01, K=1e6, D=Drive.damping_for_ratio(0.5, 0.01, 1e6, STICK.inertia))
)
PD = MotorPD(Kc=150.0, Kd=30.0, rate_hz=1 / TS)


def dob(mn, tau, realization, **kw):
    return ClassicDOB(
        outer=PD, Pn=PN, Q=binomial_q(mn[0], mn[1], tau), realization=realization, **kw
    )


# the bound grows with the Q order: two realisations of the same transfer function, whose
# sensitivity to rounding grows with the multiplicity of its poles (measured: Q20 4e-13,
# Q31 6e-12 (tustin) and 1.8e-11 (zoh), Q41 2.4e-10, Q62 3.7e-7, of the peak)
@pytest.mark.parametrize(
    ("mn", "tau", "method", "output", "rtol"),
    [
        ((2, 0), 0.05, "zoh", "q", 1e-12),
        ((3, 1), 0.05, "tustin", "q", 2e-11),
        ((3, 1), 0.05, "zoh", "q", 5e-11),
        ((6, 2), 0.2, "zoh", "theta", 1e-6),
    ],
)
def test_sections_equal_the_state_space_form_in_closed_loop(mn, tau, method, output, rtol):
    runs = {}
    for realization in ("ss", "sos"):
        spec = dob(mn, tau, realization, method=method, output=output)
        runs[realization] = simulate(
            ROBOT,
            spec,
            5.0,
            reference=Step(0.05),
            external_torque_link=Sine(5.0, 0.5),
            log_every=10,
        )
    a, b = runs["ss"], runs["sos"]
    assert np.max(np.abs(a.q)) > 1e-3 and np.max(np.abs(a.u)) > 1.0
    for x, y in ((a.q, b.q), (a.u, b.u), (a.signal("d_hat"), b.signal("d_hat"))):
        assert np.max(np.abs(x - y)) <= rtol * np.max(np.abs(x))
    assert not np.array_equal(a.u, b.u)  # another realisation: not the same arithmetic


def test_lower_gives_the_sections_of_the_designed_filters():
    spec = dob((6, 2), 0.2, "sos")
    low = spec.lower(ROBOT)
    assert low.realization == "sos" and low.link
    pq, qz = spec.filters
    impulse = np.zeros(200)
    impulse[0] = 1.0
    for rows, sysd in ((low.pnq[0], pq), (low.q[0], qz)):
        assert len(rows) == 3 and all(len(r) == 5 for r in rows)  # order 6: three biquads
        num, den = sysd.num[0][0], sysd.den[0][0]
        want = sig.lfilter(np.concatenate([np.zeros(len(den) - len(num)), num]), den, impulse)
        # back to z^-1: b0, b1 - 2 b0, b2 - b1 + b0 over 1, a1 - 2, a2 - a1 + 1
        sos = np.array(
            [
                [b0, b1 - 2 * b0, b2 - b1 + b0, 1.0, a1 - 2, a2 - a1 + 1]
                for b0, b1, b2, a1, a2 in rows
            ]
        )
        peak = np.max(np.abs(want))
        np.testing.assert_allclose(sig.sosfilt(sos, impulse), want, rtol=0, atol=1e-8 * peak)
        np.testing.assert_allclose(delta_cascade(rows, impulse), want, rtol=0, atol=1e-8 * peak)
        # the poles near z = 1 as small delta coefficients: 1 + a1 + a2 of the z-form
        assert all(0 < r[4] < 0.01 and 0 < r[3] < 0.2 for r in rows)
    assert np.prod([r[0] for r in low.q[0]]) == 0.0  # ZOH: Q(z) strictly proper
    native = spec.build(ROBOT)
    assert native.realization == "sos" and dob((2, 0), 0.2, "ss").build(ROBOT).realization == "ss"


def test_sections_are_designed_once_per_content():
    _classic_dob_sections.cache_clear()
    a, b = dob((4, 1), 0.2, "sos"), dob((4, 1), 0.2, "sos")
    assert a.lower(ROBOT).q[0] == b.lower(ROBOT).q[0]
    assert _classic_dob_sections.cache_info().misses == 1
    assert dob((4, 1), 0.2, "ss").lower(ROBOT).realization == "ss"
    assert _classic_dob_sections.cache_info().misses == 1  # "ss" needs no sections


def test_the_table_round_trips_the_realization():
    spec = ClassicDOB(outer=PD, Pn=PN, Q="Q31", tau=0.05, realization="sos")
    table = spec.to_table()
    assert table["realization"] == "sos"
    back = from_table(table)
    assert back.realization == "sos" and back.lower(ROBOT) == spec.lower(ROBOT)


def test_bad_realization_names_the_field():
    with pytest.raises(ParameterError) as e:
        ClassicDOB(outer=PD, Pn=PN, Q="Q31", tau=0.05, realization="biquad")
    msg = str(e.value)
    assert msg.startswith("classic_dob.realization: got 'biquad'"), msg
    assert "sos" in msg and "\n" not in msg


@pytest.mark.parametrize(
    ("pnq", "q", "what"),
    [
        ([[1.0, 2.0, 1.0, 2.0]], [[0.0, 0.5, 0.5, 1.5, 0.5]], "rows of 5"),
        ([[1.0, 2.0, 1.0, 2.0, 1.0]], [[1.0, 2.0, 1.0, 2.0, 1.0]], "feedthrough D = 1"),
        ([[float("nan"), 2.0, 1.0, 2.0, 1.0]], [[0.0, 0.5, 0.5, 1.5, 0.5]], "finite"),
    ],
)
def test_the_core_refuses_bad_sections(pnq, q, what):
    with pytest.raises(ValueError, match=what):
        _core.ClassicDOB.sections(PD.build(ROBOT), pnq, q, True)
