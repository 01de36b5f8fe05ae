"""PD outer loop on the nominal plant (flexjoint.design.outer_loop)."""

import control
import numpy as np
import pytest

from flexjoint.design.outer_loop import pd_outer_loop


def test_lee_jung_pd_gains_do_not_stabilise():
    Pn = control.tf([1.0], [10.5, 0.0, -58.5])
    r = pd_outer_loop(Pn, 4.0, 0.4)
    assert not r.stable
    chi = np.array([10.5, 0.4, 4.0 - 58.5])
    assert np.allclose(np.sort(r.poles.real), np.sort(np.roots(chi).real))
    assert max(r.poles.real) == pytest.approx(2.26, abs=0.01)
    assert r.kp_min == pytest.approx(58.5) and r.kd_min == pytest.approx(0.0)
    assert "UNSTABLE" in r.message and "58.5" in r.message
    assert pd_outer_loop(Pn, 100.0, 20.0).stable
    assert not pd_outer_loop(Pn, 58.0, 20.0).stable
