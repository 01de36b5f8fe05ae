import matplotlib

matplotlib.use("Agg")

import control
import pytest


@pytest.fixture
def pn_onewheel():
    """Lee & Jung eq. (12), right-hand side as printed (rounded)."""
    return control.tf([0.095], [1.0, 0.0, -5.57])


@pytest.fixture
def pn_kim():
    """Kim & Chung nominal motor, Bn = 2.3 kg m^2, Dn = 0.01 N m s/rad."""
    return control.tf([1.0], [2.3, 0.01, 0.0])
