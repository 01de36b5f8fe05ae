"""Signal terms from scenario tables: the per-joint fields are the schema's (typed a
number or one per joint listed), and each kind of term becomes the model of its name
with its fields as keywords."""

import typing

import pytest

from flexjoint.models import Constant, Pulse, Quintic, Ramp, Sine, Step, Table
from flexjoint.scenarios import build
from flexjoint.scenarios import schema as S
from flexjoint.scenarios.errors import ScenarioError

PER_JOINT = {
    S.ConstantTerm: ("value",),
    S.StepTerm: ("amplitude",),
    S.PulseTerm: ("amplitude",),
    S.SineTerm: ("amplitude", "offset"),
    S.QuinticTerm: ("y0", "y1"),
    S.RampTerm: ("slope",),
    S.TableTerm: (),
}


def test_the_per_joint_fields_are_those_typed_so():
    kinds = typing.get_args(typing.get_args(S.SignalTerm)[0])
    assert set(kinds) == set(PER_JOINT)
    for term, fields in PER_JOINT.items():
        assert S.per_joint_fields(term) == fields


@pytest.mark.parametrize(
    "table, first, second",
    [
        ({"kind": "constant", "value": [1.0, 2.0]}, Constant(1.0), Constant(2.0)),
        ({"kind": "step", "amplitude": [1.0, 2.0], "t0": 0.5}, Step(1.0, 0.5), Step(2.0, 0.5)),
        (
            {"kind": "pulse", "amplitude": [1.0, 2.0], "t_on": 0.1, "t_off": 0.3},
            Pulse(1.0, 0.1, 0.3),
            Pulse(2.0, 0.1, 0.3),
        ),
        (
            {"kind": "sine", "amplitude": 1.0, "freq_hz": 2.0, "offset": [0.5, 0.25]},
            Sine(1.0, 2.0, offset=0.5),
            Sine(1.0, 2.0, offset=0.25),
        ),
        (
            {"kind": "quintic", "t0": 0.0, "t1": 1.0, "y0": [0.0, 1.0], "y1": 2.0},
            Quintic(0.0, 1.0, 0.0, 2.0),
            Quintic(0.0, 1.0, 1.0, 2.0),
        ),
        ({"kind": "ramp", "slope": [1.0, -1.0]}, Ramp(1.0), Ramp(-1.0)),
    ],
)
def test_each_kind_takes_each_joints_value(table, first, second):
    term = S.SignalsModel(reference=[{**table, "joint": [0, 1]}]).reference[0]
    got = [build._term_signal(term, pos, 2, "f.toml", "signals.reference.0") for pos in (0, 1)]
    assert [repr(g) for g in got] == [repr(first), repr(second)]


def test_a_table_term_and_a_wrong_count_of_values():
    term = S.SignalsModel(reference=[{"kind": "table", "t": [0, 1], "y": [0, 2]}]).reference[0]
    table = build._term_signal(term, 0, 1, "f.toml", "w")
    assert isinstance(table, Table) and (table.t, table.y) == ((0.0, 1.0), (0.0, 2.0))
    term = S.SignalsModel(reference=[{"kind": "step", "amplitude": [1.0, 2.0, 3.0]}]).reference[0]
    with pytest.raises(ScenarioError, match=r"w\.amplitude.*got 3 values, expected 2"):
        build._term_signal(term, 0, 2, "f.toml", "w")
