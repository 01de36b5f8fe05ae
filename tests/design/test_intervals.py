"""Largest tau for an interval plant (flexjoint.design.intervals)."""

import math

import control
import pytest

from flexjoint.design.intervals import max_tau_for_interval_plant
from flexjoint.design.qfilter import binomial_q
from flexjoint.errors import ParameterError


def _closed_loop_poles(Pn, Q, P, K):
    """Independent check with python-control algebra: classic DOB + outer K."""
    PiQ = control.minreal(Q / Pn, verbose=False)
    Cy = control.minreal((K + PiQ) / (1 - Q), verbose=False)
    return control.poles(control.feedback(P * Cy, 1))


def test_max_tau_interval_plant_onewheel():
    Pn = control.tf([1.0], [10.5, 0.0, -58.5])
    K = control.tf([20.0, 100.0], [1.0])  # stabilises Pn (Kp > 58.5) but not a0 = -150
    box = [(8.0, 13.0), 0.0, (-150.0, -58.5)]
    r = max_tau_for_interval_plant("binomial:2,0", Pn, [1.0], box, controller=K)
    assert 0.05 < r.tau_max < 0.5 and r.n_plants == 4 + 4 * 3
    for f, expect_stable in ((0.98, True), (1.02, False)):
        tau = r.tau_max * f
        worst = max(
            max(
                _closed_loop_poles(
                    Pn, binomial_q(2, 0, tau), control.tf([1.0], [a2, 0.0, a0]), K
                ).real
            )
            for a2 in (8.0, 13.0)
            for a0 in (-150.0, -58.5)
        )
        assert (worst < 0) == expect_stable
    # a narrower box admits a larger tau
    r2 = max_tau_for_interval_plant(
        "binomial:2,0", Pn, [1.0], [(8.0, 13.0), 0.0, (-100.0, -58.5)], controller=K
    )
    assert r2.tau_max > r.tau_max


def test_max_tau_interval_plant_kim_unbounded_and_errors(pn_kim):
    r = max_tau_for_interval_plant(
        "kim:3-1", pn_kim, [1.0], [(0.5, 10.0), (0.0, 0.5), 0.0], Bn=2.3, Dn=0.01
    )
    assert r.tau_max == math.inf
    # Q30 (relative degree 3) on a relative-degree-2 plant: unstable when Bn/B > 9 for every tau
    with pytest.raises(ParameterError, match="stable"):
        max_tau_for_interval_plant("binomial:3,0", pn_kim, [1.0], [(0.2, 1.0), (0.0, 0.5), 0.0])
    # unstable nominal plant without an outer controller
    with pytest.raises(ParameterError, match="outer controller"):
        max_tau_for_interval_plant(
            "binomial:2,0", control.tf([1.0], [10.5, 0, -58.5]), [1.0], [(10.0, 11.0), 0.0, -58.5]
        )
    with pytest.raises(ParameterError, match="not containing 0"):
        max_tau_for_interval_plant("binomial:2,0", pn_kim, [1.0], [(-1.0, 1.0), 0.0, 0.0])
    with pytest.raises(ParameterError, match="pairs"):
        max_tau_for_interval_plant("binomial:2,0", pn_kim, [1.0], [(2.0, 1.0), 0.0, 0.0])


def test_q30_fast_dynamics_condition(pn_kim):
    # boundary-layer polynomial s^3 + 3 s^2 + 3 s + Bn/B: Hurwitz iff Bn/B < 9
    ok = max_tau_for_interval_plant(
        "binomial:3,0", pn_kim, [1.0], [(2.3 / 8.5, 3.0), 0.01, 0.0], tau_search=(1e-3, 1.0)
    )
    assert ok.tau_max == math.inf
    with pytest.raises(ParameterError):
        max_tau_for_interval_plant(
            "binomial:3,0", pn_kim, [1.0], [(2.3 / 9.5, 3.0), 0.01, 0.0], tau_search=(1e-3, 1.0)
        )
