"""simulate() and the block descriptions take numbers and integers only, and bound what the
engine counts in a C int or must allocate: one ParameterError line naming the argument,
never a TypeError from the native call, an OverflowError or a MemoryError."""

import numpy as np
import pytest

from flexjoint.errors import ParameterError
from flexjoint.models import Drive, FlexibleJointRobot, InertiaLinks
from flexjoint.sim import MotorPD, simulate
from flexjoint.sim.blocks import period_steps
from flexjoint.sim.simulate import MAX_RUN_STEPS, check_run_size

ROBOT = FlexibleJointRobot(InertiaLinks((1.0,)), Drive(B=2.3, K=2e4, D=17.0))
PD = MotorPD(Kc=50.0, Kd=5.0, rate_hz=500.0)


@pytest.mark.parametrize(
    "kw, expected",
    [
        ({"duration": "1"}, r"^duration: got '1', expected a positive number \[s\]$"),
        ({"duration": True}, r"^duration: got True, expected a positive number \[s\]$"),
        ({"h": "1e-4"}, r"^h: got '1e-4', expected a positive number \[s\]$"),
        ({"log_every": True}, r"^log_every: got True, expected an integer in \[1, "),
        ({"log_every": 2.0}, r"^log_every: got 2.0, expected an integer in \[1, "),
        ({"log_every": 2**31}, r"^log_every: got 2147483648, expected an integer in \[1, "),
        ({"seed": True}, r"^seed: got True, expected an integer in \[0, 2\^64\)$"),
        ({"seed": 2**64}, r"^seed: got 18446744073709551616, expected an integer in \[0, 2\^64\)$"),
        ({"seed": -1}, r"^seed: got -1, expected an integer in \[0, 2\^64\)$"),
        ({"sensor_delay": True}, r"^sensor_delay: got True, expected an integer in \[0, "),
        ({"sensor_delay": 2**31}, r"^sensor_delay: got 2147483648, expected an integer in "),
        ({"state_bound": "1e6"}, r"^state_bound: got '1e6', expected a positive number$"),
        ({"q0": "0.1"}, r"^q0: got '0.1', expected 1 numbers \[rad\]$"),
        (
            {"h": 1e-300},
            r"^h: got 1e-300, expected a physics step giving at most 4611686018427387904 ",
        ),
    ],
)
def test_simulate_refuses_with_one_line(kw, expected):
    args = {"duration": 0.01, **kw}
    with pytest.raises(ParameterError, match=expected):
        simulate(ROBOT, PD, **args)


def test_largest_seed_and_numpy_integers_run():
    r = simulate(ROBOT, PD, 0.01, seed=2**64 - 1, log_every=np.int64(2), sensor_delay=np.int32(1))
    assert r.meta["seed"] == 2**64 - 1 and len(r) == 51


def test_a_delay_longer_than_the_run_is_refused():
    # 0.01 s at 500 Hz: 5 sensor samples
    simulate(ROBOT, PD, 0.01, sensor_delay=5)
    with pytest.raises(ParameterError, match=r"^sensor_delay: got 6, expected a delay of at most"):
        simulate(ROBOT, PD, 0.01, sensor_delay=6)


def test_a_log_too_large_is_refused_before_anything_is_allocated():
    # 1e8 samples of one joint: refused at once by the core's log budget (no 9 GB
    # allocation), one line naming duration, h and log_every
    with pytest.raises(ParameterError, match=r"^duration: got 10000.0, expected a run whose"):
        simulate(ROBOT, PD, 1e4, h=1e-4)
    assert check_run_size(1e4, 1e-4, 100, 1) == 10**8
    assert check_run_size(1.0, 1e-4, 1, 7) == 10**4
    with pytest.raises(ParameterError, match=r"^h: got"):
        check_run_size(1.0, 1.0 / (MAX_RUN_STEPS * 4), 10**6, 1)


def test_period_steps_of_extreme_rates_is_one_line():
    with pytest.raises(ParameterError, match=r"^c.rate_hz: got 1e-300, expected a rate whose"):
        period_steps(1e-300, 1e-300, "c")  # rate * h underflows to 0
    with pytest.raises(ParameterError, match=r"^c.rate_hz: got 1e-10, expected a rate whose"):
        period_steps(1e-10, 1e-4, "c")  # a period of 1e14 steps


@pytest.mark.parametrize(
    "kw, field",
    [
        ({"Kc": "50"}, "motor_pd.Kc"),
        ({"Kd": "5"}, "motor_pd.Kd"),
        ({"Kd": ["5", 5.0]}, "motor_pd.Kd"),
        ({"Kc": np.array(["50"])}, "motor_pd.Kc"),
        ({"rate_hz": "500"}, "motor_pd.rate_hz"),
    ],
)
def test_block_gains_and_rates_refuse_strings(kw, field):
    with pytest.raises(ParameterError, match=rf"^{field}: got "):
        MotorPD(**kw)


def test_block_gains_take_numpy_numbers():
    pd = MotorPD(Kc=np.float32(50.0), Kd=np.array([5, 6]), rate_hz=np.int64(500))
    assert pd.rate_hz == 500.0


def _numeric_fields():
    """``(kind, field)`` of every float or int field of every block description."""
    import dataclasses
    import typing

    import flexjoint.sim.controllers  # noqa: F401  (registers the papers' blocks)
    from flexjoint.sim.blocks import BLOCK_KINDS, _number_type

    out = []
    for kind, cls in sorted(BLOCK_KINDS.items()):
        if kind == "compiled":  # needs a shared object first (tests/sim/test_compiled.py)
            continue
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):
            if f.init and _number_type(hints.get(f.name)) is not None:
                out.append((kind, f.name))
    return out


@pytest.mark.parametrize("kind, field", _numeric_fields())
@pytest.mark.parametrize("bad", ["1", True])
def test_every_numeric_field_of_every_block_refuses_strings_and_bools(kind, field, bad):
    from flexjoint.sim.blocks import BLOCK_KINDS

    cls = BLOCK_KINDS[kind]
    base = {k: MotorPD(rate_hz=1000.0) for k in getattr(cls, "nested_fields", ())}
    if kind == "motor_dob":
        base["Bn"] = 2.3
    with pytest.raises(ParameterError) as e:
        cls(**base, **{field: bad})
    assert e.value.name.endswith(f".{field}") or e.value.name == field, str(e.value)
    assert e.value.value == bad, str(e.value)


def test_flags_and_joint_keys_are_not_numbers_or_strings():
    from flexjoint.models import Step

    with pytest.raises(ParameterError, match=r"^raise_on_divergence: got 'no', expected True or"):
        simulate(ROBOT, PD, 0.01, raise_on_divergence="no")
    with pytest.raises(ParameterError, match=r"^reference joint: got True, expected a joint index"):
        simulate(ROBOT, PD, 0.01, reference={True: Step(0.1)})
    r = simulate(ROBOT, PD, 0.01, reference={np.int64(0): Step(0.1)}, raise_on_divergence=False)
    assert r.q_d[-1, 0] == 0.1
