"""The elementary signal terms declare each field once, with its check, unit and name in
the core's term: the checks run from those declarations (the message names
``<kind>.<field>``) and the core term is made from them."""

import dataclasses

import numpy as np
import pytest

from flexjoint.errors import ParameterError
from flexjoint.models.signals import Pulse, Ramp, Sine, Step

VALID = {
    Step: dict(amplitude=2.0, t0=0.5),
    Pulse: dict(amplitude=2.0, t_on=0.5, t_off=1.5, ramp=0.25),
    Sine: dict(amplitude=2.0, freq_hz=3.0, phase=0.1, offset=0.3, t0=0.5),
    Ramp: dict(slope=2.0, t0=0.5),
}
CHECKED = {
    Step: ["amplitude", "t0"],
    Pulse: ["amplitude", "t_on", "ramp"],  # t_off: after t_on + ramp, checked by Pulse
    Sine: ["amplitude", "freq_hz", "phase", "offset", "t0"],
    Ramp: ["slope", "t0"],
}


def _checked(cls):
    return [f.name for f in dataclasses.fields(cls) if f.metadata.get("check") is not None]


@pytest.mark.parametrize("cls", list(VALID))
def test_each_declared_field_is_checked_by_name(cls):
    assert _checked(cls) == CHECKED[cls]
    kind = cls.__name__.lower()
    for name in CHECKED[cls]:
        with pytest.raises(ParameterError, match=rf"^{kind}\.{name}: got 'x', expected"):
            cls(**{**VALID[cls], name: "x"})


@pytest.mark.parametrize("cls", list(VALID))
def test_the_core_term_carries_every_declared_field(cls):
    term = cls(**VALID[cls])._term()
    for f in dataclasses.fields(cls):
        assert getattr(term, f.metadata["core"]) == pytest.approx(VALID[cls][f.name])


def test_the_terms_values():
    t = np.array([0.0, 0.5, 1.0, 2.0])
    assert Step(**VALID[Step]).evaluate(t)[:, 0].tolist() == [0.0, 2.0, 2.0, 2.0]
    assert Ramp(**VALID[Ramp]).evaluate(t)[:, 0].tolist() == [0.0, 0.0, 1.0, 3.0]
    assert Pulse(**VALID[Pulse]).evaluate(t)[:, 0].tolist() == [0.0, 0.0, 2.0, 0.0]
    y = Sine(**VALID[Sine]).evaluate(t)[:, 0]
    expected = 2.0 * np.sin(2 * np.pi * 3.0 * (t[1:] - 0.5) + 0.1) + 0.3
    np.testing.assert_allclose(y[1:], expected, rtol=1e-12, atol=1e-12)
    with pytest.raises(ParameterError, match=r"^pulse\.t_off: got 0\.6, expected a time after"):
        Pulse(**{**VALID[Pulse], "t_off": 0.6})
