"""Lee & Jung time-constant bounds (flexjoint.design.bounds)."""

import math
import warnings

import control
import pytest

from flexjoint.design import DesignWarning
from flexjoint.design.bounds import check_tau_bounds, plant_natural_frequency, tau_bounds
from flexjoint.errors import ParameterError


def test_one_wheel_tau_bounds_computed_from_plant(pn_onewheel):
    w = plant_natural_frequency(pn_onewheel, convention="lee_jung")
    b = tau_bounds(0.01, w)
    assert f"{b.lower:.2f}" == "0.01"
    assert f"{b.upper:.2f}" == "1.13"  # eq. (19)
    assert math.floor(b.f_n * 100) / 100 == 0.88  # eq. (18) prints 0.88 (0.886 truncated)
    assert w == pytest.approx(5.57)  # eq. (17)
    assert b.contains(0.2) and not b.contains(1.2) and not b.contains(0.005)


def test_physical_natural_frequency(pn_onewheel):
    w = plant_natural_frequency(pn_onewheel)
    assert w == pytest.approx(math.sqrt(5.57))
    assert tau_bounds(0.01, w).upper == pytest.approx(2 * math.pi / math.sqrt(5.57))
    assert tau_bounds(0.01, w, rule="bandwidth").upper == pytest.approx(1 / math.sqrt(5.57))
    # a plant with an integrator has no natural-frequency bound
    assert (
        tau_bounds(0.002, plant_natural_frequency(control.tf([1], [2.3, 0.01, 0]))).upper
        == math.inf
    )


def test_tau_bound_warnings_quote_the_bound():
    b = tau_bounds(0.01, 5.57)
    with pytest.warns(DesignWarning, match=r"below the sampling bound 0\.01 s"):
        assert not check_tau_bounds(0.005, b)
    with pytest.warns(DesignWarning, match=r"1\.128"):
        assert not check_tau_bounds(2.0, b)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert check_tau_bounds(0.2, b)


def test_tau_bounds_errors():
    with pytest.raises(ParameterError, match="Ts"):
        tau_bounds(0.0, 5.0)
    with pytest.raises(ParameterError, match="omega_n"):
        tau_bounds(0.01, -1.0)
    with pytest.raises(ParameterError, match="tau"):
        check_tau_bounds(-0.1, tau_bounds(0.01, 5.0))
