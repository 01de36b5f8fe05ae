"""Fields declared with their rule (flexjoint.models._fields): the sensors' checks and
their hand-over to the core come from the declarations, in the order of the fields."""

import dataclasses

import pytest

from flexjoint.errors import ParameterError, check_finite, check_nonnegative
from flexjoint.models import Sensors
from flexjoint.models._fields import check_fields, checked

RULES = {
    "theta_resolution": (check_nonnegative, "rad"),
    "q_resolution": (check_nonnegative, "rad"),
    "theta_noise": (check_nonnegative, "rad"),
    "q_noise": (check_nonnegative, "rad"),
    "tau_noise": (check_nonnegative, "Nm"),
    "tau_bias": (check_finite, "Nm"),
}


def test_the_sensors_fields_carry_their_rules():
    declared = {
        f.name: (f.metadata["check"], f.metadata["unit"])
        for f in dataclasses.fields(Sensors)
        if f.metadata.get("check")
    }
    assert declared == RULES


@pytest.mark.parametrize("name", list(RULES))
def test_each_sensor_field_is_refused_by_name(name):
    check, unit = RULES[name]
    bad = -1.0 if check is check_nonnegative else float("inf")
    with pytest.raises(ParameterError, match=rf"^sensors\.{name}: got .*\[{unit}\]$"):
        Sensors(**{name: bad})


def test_the_core_gets_every_field():
    values = dict(
        theta_resolution=1e-4,
        q_resolution=2e-4,
        theta_noise=3e-4,
        q_noise=4e-4,
        tau_noise=0.5,
        tau_bias=-0.25,
        exact_velocity=False,
    )
    core = Sensors(**values).to_core()
    assert {k: getattr(core, k) for k in values} == values


def test_checks_run_in_the_order_of_the_fields():
    @dataclasses.dataclass(frozen=True)
    class Two:
        a: float = checked(check_nonnegative, "s")
        b: float = checked(check_finite, "m")
        c: str = checked(None, note="the class checks it")

        def __post_init__(self):
            check_fields(self, "two")

    assert Two(1, 2, "x") == Two(1.0, 2.0, "x")
    with pytest.raises(ParameterError, match=r"^two\.a: got -1"):
        Two(-1, "not a number", "x")
    with pytest.raises(ParameterError, match=r"^two\.b: got 'y'"):
        Two(1, "y", "x")
    assert dataclasses.fields(Two)[2].metadata["note"] == "the class checks it"
