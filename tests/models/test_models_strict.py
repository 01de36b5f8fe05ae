"""Model parameters take numbers only: ``Drive(B="2.3")``, a bool or a string anywhere a
number goes, is refused with one line naming the field; numpy scalars are numbers."""

import math

import numpy as np
import pytest

from flexjoint.errors import ParameterError
from flexjoint.models import Drive, Friction, InertiaLinks, Sensors, Step, Table


@pytest.mark.parametrize(
    "kw, field",
    [
        ({"B": "2.3", "K": 2e4}, "drive.B"),
        ({"B": 2.3, "K": "2e4"}, "drive.K"),
        ({"B": 2.3, "K": 2e4, "D": True}, "drive.D"),
        ({"B": 2.3, "K": 2e4, "tau_max": "50"}, "drive.tau_max"),
        ({"B": 2.3, "K": 2e4, "tau_max": True}, "drive.tau_max"),
    ],
)
def test_drive_refuses_strings_and_bools(kw, field):
    with pytest.raises(ParameterError, match=rf"^{field}: got "):
        Drive(**kw)


def test_drive_takes_numpy_scalars_and_ints():
    d = Drive(B=np.float64(2.3), K=np.int64(20000), D=0, tau_max=np.float32(50.0))
    assert (d.B, d.K, d.D, d.tau_max) == (2.3, 20000.0, 0.0, 50.0)
    assert all(type(x) is float for x in (d.B, d.K, d.D, d.tau_max))
    assert Drive(B=1, K=1).tau_max == math.inf


def test_friction_sensors_links_signals_refuse_strings():
    with pytest.raises(ParameterError, match=r"^friction.f_c: got '1.0'"):
        Friction("coulomb", f_c="1.0")
    with pytest.raises(ParameterError, match=r"^friction.f_s: got True"):
        Friction("stribeck", f_c=1.0, f_s=True)
    with pytest.raises(ParameterError, match=r"^sensors.tau_bias: got '0.1'"):
        Sensors(tau_bias="0.1")
    with pytest.raises(ParameterError, match=r"^sensors.tau_bias: got True"):
        Sensors(tau_bias=True)
    with pytest.raises(ParameterError, match=r"^robot.J: got \('1.0',\)"):
        InertiaLinks(("1.0",))
    with pytest.raises(ParameterError, match=r"^robot.J"):
        InertiaLinks((True,))
    with pytest.raises(ParameterError, match=r"^step.amplitude: got '1'"):
        Step("1")
    with pytest.raises(ParameterError, match=r"^table.t: got \['0', '1'\]"):
        Table(["0", "1"], [0.0, 1.0])
    assert Friction("coulomb", f_c=np.float32(1.5)).f_c == 1.5


def test_integer_arguments_of_the_model_constructors():
    with pytest.raises(ParameterError, match=r"^joint: got True, expected an integer 1..7"):
        Friction.letien(True)
    with pytest.raises(ParameterError, match=r"^joint: got 2.0, expected an integer 1..7"):
        Friction.letien(2.0)
    assert Friction.letien(np.int64(2)) == Friction.letien(2)
    with pytest.raises(ParameterError, match=r"^counts_per_rev: got '1024', expected a positive"):
        Sensors.encoder_counts("1024")
    with pytest.raises(ParameterError, match=r"^gear_ratio: got '100'"):
        Sensors.encoder_counts(1024, "100")
    s = Sensors.encoder_counts(np.int32(1000), gear_ratio=np.float64(100.0))
    assert s.theta_resolution == pytest.approx(2 * math.pi / 1e5)
